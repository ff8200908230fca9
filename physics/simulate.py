"""Public entry points: ``simulate`` (one stroke, optionally recorded) and
``simulate_batch`` (many strokes in one compiled call)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .engine import (
    N_BALLS,
    V_ENERGY,
    V_NONFINITE,
    V_OUTSIDE,
    V_OVERLAP,
    batch_parallel,
    batch_serial,
    sample_states,
    shot_recorded,
)
from .events import EVENT_NAMES
from .params import DEFAULT_PARAMS, Params
from .state import CUE, Stroke, TableState, validate_state, validate_strokes
from .table import Table


@dataclass(frozen=True)
class CushionHits:
    """Balls that touched a cushion or jaw before / after the cue ball's first contact."""

    before: tuple[int, ...]
    after: tuple[int, ...]

    @classmethod
    def from_masks(cls, before: int, after: int) -> CushionHits:
        return cls(_bits(before), _bits(after))


def _bits(mask: int) -> tuple[int, ...]:
    return tuple(b for b in range(N_BALLS) if mask >> b & 1)


@dataclass(frozen=True)
class Event:
    time: float
    kind: str
    balls: tuple[int, ...]  # the ball(s) involved
    other: int | None  # cushion / jaw / pocket index for rail events


@dataclass(frozen=True, eq=False)
class ShotResult:
    """What one stroke did. ``final`` holds the resting positions (NaN when pocketed)."""

    pocketed: list[tuple[int, int]]
    first_contact: int | None
    cushion_hits: CushionHits
    final: TableState
    n_events: int
    capped: bool
    violations: np.ndarray  # [overlap m, outside m, relative energy rise, non-finite]
    events: list[Event] = field(default_factory=list)
    _rec: tuple | None = field(default=None, repr=False)
    _params: np.ndarray | None = field(default=None, repr=False)

    @property
    def cushion_after_contact(self) -> bool:
        return bool(self.cushion_hits.after)

    @property
    def duration(self) -> float:
        """Seconds from the stroke until the last ball came to rest (the last event).
        Only a recorded shot knows it: raises ValueError otherwise (it used to read 0)."""
        if self._rec is None:
            raise ValueError("duration needs a result simulated with record=True")
        return self.events[-1].time if self.events else 0.0

    def trajectory(self, dt: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
        """Sampled positions for drawing: (times (T,), positions (T, 16, 2))."""
        if self._rec is None:
            raise ValueError("trajectory() needs a result simulated with record=True")
        if not dt > 0:
            raise ValueError(f"dt must be positive, got {dt!r}")
        rec_t, rec_state, n_rec = self._rec
        times = np.arange(0.0, rec_t[n_rec - 1] + dt, dt)
        return times, sample_states(rec_t, rec_state, n_rec, times, self._params)


@dataclass(frozen=True, eq=False)
class BatchResult:
    """K strokes' outcomes as arrays (ball ids index the second axis)."""

    final_positions: np.ndarray  # (K, 16, 2), NaN off the table
    pocket_of: np.ndarray  # (K, 16) int8: pocket id, −1 if the ball was not pocketed
    pocket_order: np.ndarray  # (K, 16) int8: pocketed ball ids in order, −1 padded
    first_contact: np.ndarray  # (K,) int8: first ball the cue ball hit, −1 none
    cushion_before: np.ndarray  # (K,) int32 bit masks of balls on a cushion before first contact
    cushion_after: np.ndarray  # (K,) int32 ... after first contact
    n_events: np.ndarray  # (K,) int32
    capped: np.ndarray  # (K,) bool: the event cap ended the shot
    violations: np.ndarray  # (K, 4) only filled with check=True

    def __len__(self) -> int:
        return self.first_contact.shape[0]

    @classmethod
    def concat(cls, parts: list[BatchResult]) -> BatchResult:
        """Join batches in order (for backends that split a batch into chunks)."""
        if not parts:
            raise ValueError("concat needs at least one batch")
        names = [f.name for f in dataclasses.fields(cls)]
        return cls(**{n: np.concatenate([getattr(p, n) for p in parts]) for n in names})

    def take(self, rows: np.ndarray | slice) -> BatchResult:
        """The sub-batch of the given rows."""
        return BatchResult(**{f.name: getattr(self, f.name)[rows] for f in dataclasses.fields(self)})

    @property
    def pocketed(self) -> np.ndarray:
        """(K, 16) bool: ball was pocketed."""
        return self.pocket_of >= 0

    def result(self, k: int) -> ShotResult:
        order = [int(b) for b in self.pocket_order[k] if b >= 0]
        fc = int(self.first_contact[k])
        return ShotResult(
            pocketed=[(b, int(self.pocket_of[k, b])) for b in order],
            first_contact=None if fc < 0 else fc,
            cushion_hits=CushionHits.from_masks(int(self.cushion_before[k]), int(self.cushion_after[k])),
            final=TableState(self.final_positions[k]),
            n_events=int(self.n_events[k]),
            capped=bool(self.capped[k]),
            violations=self.violations[k],
        )


def _geometry_args(table: Table, params: Params):
    g = table.geometry(params.radius)
    return g.cushions, g.jaws, g.pockets, g.mouths, g.length, g.width


def simulate(
    table: Table,
    state: TableState,
    stroke: Stroke,
    params: Params = DEFAULT_PARAMS,
    record: bool = False,
) -> ShotResult:
    """Simulate one stroke of the cue ball from a resting state.

    With ``record=True`` the result carries every event and supports ``trajectory``.
    Invariants are checked along the way either way (``violations``).
    """
    validate_state(table, state, params)
    strokes = validate_strokes(stroke.as_array()[None, :])
    if not record:
        return simulate_batch(table, state, strokes, params, check=True).result(0)
    prm = params.to_array()
    rows = params.event_cap + 1
    pos, pk, od, ne, fc, bm, am, cp, viol, rec_t, rec_kind, rec_ab, rec_state = shot_recorded(
        state.positions, strokes[0], prm, *_geometry_args(table, params), params.event_cap, rows
    )
    n_rec = min(ne + 1, rows)
    events = []
    for n in range(n_rec):
        kind = EVENT_NAMES[rec_kind[n]]
        a, b = int(rec_ab[n, 0]), int(rec_ab[n, 1])
        balls = (a, b) if kind == "ball" else (a,)
        other = b if kind in ("cushion", "jaw", "pocket") else None
        events.append(Event(float(rec_t[n]), kind, balls, other))
    order = [int(b) for b in od if b >= 0]
    return ShotResult(
        pocketed=[(b, int(pk[b])) for b in order],
        first_contact=None if fc < 0 else int(fc),
        cushion_hits=CushionHits.from_masks(int(bm), int(am)),
        final=TableState(pos),
        n_events=int(ne),
        capped=bool(cp),
        violations=viol,
        events=events,
        _rec=(rec_t[:n_rec].copy(), rec_state[:n_rec].copy(), n_rec),
        _params=prm,
    )


def simulate_batch(
    table: Table,
    state: TableState | np.ndarray,
    strokes: np.ndarray,
    params: Params = DEFAULT_PARAMS,
    *,
    start_index: np.ndarray | None = None,
    check: bool = False,
    threads: int = 1,
    validate: bool = True,
) -> BatchResult:
    """Simulate K strokes (rows [angle, impulse, side, top]) in one compiled call.

    ``state`` is one TableState, or an (S, 16, 2) array of start positions with
    ``start_index`` (K,) choosing each stroke's start (the planner's tree levels).
    ``threads > 1`` splits the strokes over numba threads; results are identical.
    ``check`` records invariant violations per stroke (slower; for tests and fuzzing).
    ``validate=False`` skips input checks for callers that built the inputs themselves.
    """
    if isinstance(state, TableState):
        if validate:
            validate_state(table, state, params)
        starts = state.positions[None, :, :]
    else:
        starts = np.ascontiguousarray(state, dtype=np.float64)
        if starts.ndim != 3 or starts.shape[1:] != (N_BALLS, 2):
            raise ValueError(f"start positions must have shape (S, 16, 2), got {starts.shape}")
        if validate:
            for s in range(starts.shape[0]):
                try:
                    validate_state(table, TableState(starts[s]), params)
                except ValueError as err:
                    raise ValueError(f"start state {s}: {err}") from None
    strokes = validate_strokes(strokes) if validate else np.ascontiguousarray(strokes, dtype=np.float64)
    K = strokes.shape[0]
    if start_index is None:
        if starts.shape[0] != 1:
            raise ValueError("start_index is required when several start states are given")
        start_index = np.zeros(K, np.int64)
    else:
        start_index = np.ascontiguousarray(start_index, dtype=np.int64)
        if start_index.shape != (K,):
            raise ValueError(f"start_index must have shape ({K},), got {start_index.shape}")
        if K and (start_index.min() < 0 or start_index.max() >= starts.shape[0]):
            raise ValueError("start_index refers to a start state that does not exist")
    if validate and np.isnan(starts[start_index, CUE, 0]).any():
        raise ValueError("ball 0 (the cue ball) must be on the table in every start state")
    prm = params.to_array()
    kernel = batch_parallel if threads > 1 else batch_serial
    nchunks = max(1, min(K, threads))
    out = kernel(starts, start_index, strokes, prm, *_geometry_args(table, params), params.event_cap, check, nchunks)
    final, pocket_of, order, first, before, after, n_events, capped, viol = out
    return BatchResult(final, pocket_of, order, first, before, after, n_events, capped.astype(bool), viol)


VIOLATION_NAMES = {V_OVERLAP: "overlap", V_OUTSIDE: "outside", V_ENERGY: "energy", V_NONFINITE: "nonfinite"}
