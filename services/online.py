"""The human model a plan uses for an opponent (SPEC §7): learned online from the
opponent's stored observations, with no fit call (GitHub issue 13, item 5).

The online model is ``planner.human.online.OnlineHumanModel`` started from the service's
default ``HumanModel()`` and fed every stored observation of the opponent in the order the
service received it (storage rowid order), one at a time:

- a pot observation (``target_ball`` and ``pocket`` given) is first a decision for the γh
  posterior (its options simulated without noise at the table before the stroke, judged
  with the fp of the model so far), then a stroke for fp: κh of the shot (the fit's own
  ghost-ball geometry, ``services.opponents.stroke_record``) and whether the target went
  in without a foul; fp is refitted by MAP with the default fp as ``prior_strokes``
  pseudo-strokes;
- a safety contributes nothing (no pot choice, no difficulty);
- the pots' features (``services.opponents.stroke_record``) feed the online feature fit
  (``OnlineHumanModel``: every ``FEATURE_EVERY`` pots from ``FEATURE_MIN_POTS``), whose
  weaknesses the model then plans with; ``CurrentModel.found`` carries them with their
  evidence for ``GET /v1/opponents/{id}``.

So the model is a function of the ordered observations: the same observations in the same
order give the same model, whenever and however often it is built.

``OpponentModels`` keeps each opponent's online model with the number of observations it
has seen, in memory and in the database, and a background thread applies the new ones as
they are stored (``update_job`` on the models' own executor, ``services.app.model_executor_for``:
the decisions need noise-free simulations on a backend, and a plan slot is never borrowed
for them); ``fit`` runs an explicit fit there too.  So no request rebuilds a model (issue
28: after a restart the first plan naming an opponent of 241 observations rebuilt it
inside its 5 s budget, 5.7 s): a restart loads the stored model, and catches up in the
background on what it had not seen.

Which model a plan uses: the explicit fit (``POST /v1/opponents/{id}/fit``) while it is
the newest, that is while it has seen every stored observation; once another observation
arrives the online model, built from all of them, takes over; the default model while the
opponent has no observation.
"""

from __future__ import annotations

import copy
import logging
import pickle
import threading
import uuid
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from planner.human.model import HumanModel
from planner.human.online import OnlineHumanModel
from planner.shots.difficulty import human_difficulty
from planner.simulation import SimulationBackend
from services import schemas as s
from services.convert import human_model_from, human_model_out, observation_game
from services.fit_quality import MIN_POTS
from services.opponents import fit_job, stroke_record
from services.pool import JOIN_S, Executor
from services.storage import Storage, StoredObservation

DEFAULT, FITTED, ONLINE = "default", "fitted", "online"
STATE_VERSION = 2  # of the stored online models' encoding (2: with the feature records and fit) (``encode``): another version is rebuilt
CATCH_UP_MAX = 32  # a request waits for at most this many observations to be applied (~25 ms each)
STUCK_S = 60.0  # and never longer than this (an update that hangs)
log = logging.getLogger("robopool.online")


def observe(online: OnlineHumanModel, obs: s.ObservationIn, default_table: str) -> bool:
    """Feed one observation to ``online`` (its backend attached); True when it was a pot
    (a decision and a stroke), False for a safety (nothing learnt)."""
    record = stroke_record("", obs, default_table)
    if record is None:
        return False
    game = observation_game(obs, default_table).replace(ball_in_hand=False, is_break=False)
    online.observe_decision(game, record.decision.ball, record.decision.pocket)
    online.observe_outcome(float(human_difficulty(record.d1, record.d2, record.theta_c, online.prior.coeffs)),
                           record.pocketed, record)
    return True


def update_job(backend: SimulationBackend, stop: Any, online: OnlineHumanModel | None,
               bodies: list[dict[str, Any]], default_table: str) -> OnlineHumanModel:
    """``online`` (None: a new model from the default prior) after the observations
    ``bodies`` (stored ``ObservationIn`` bodies, in order), as an executor job
    (``services.pool``).  The model comes back detached from the worker's backend."""
    online = OnlineHumanModel(HumanModel(), backend) if online is None else copy.deepcopy(online)
    online.backend = backend
    try:
        for body in bodies:
            observe(online, s.ObservationIn.model_validate(body), default_table)
    finally:
        online.backend = None
    return online


@dataclass(frozen=True)
class CurrentModel:
    """The model a plan uses for an opponent, and where it came from: ``source`` default,
    fitted or online; ``n_observations`` the observations it has seen (all of the
    opponent's, for online and a current fit); ``n_pots`` the pot observations among them
    (online: the strokes fp was refitted on)."""

    source: str
    model: HumanModel
    n_observations: int
    n_pots: int
    fitted_at: datetime | None = None
    found: tuple[dict[str, Any], ...] = ()  # the weaknesses it plans with (``FoundWeakness.to_dict``)

    def weaknesses_out(self) -> list[s.WeaknessFoundOut]:
        return [s.WeaknessFoundOut(label=f["label"], factor=f["factor"], ci95=f["ci95"], n=f["n"],
                                   pot_rate=f["pot_rate"], summary=f["summary"]) for f in self.found]

    def out(self, opponent_id: str | None) -> s.OpponentModelOut:
        return s.OpponentModelOut(opponent_id=opponent_id, source=self.source, n_observations=self.n_observations,
                                  n_pots=self.n_pots, model=human_model_out(self.model))


@dataclass
class _Entry:
    online: OnlineHumanModel | None = None
    seen: int = 0  # observations applied
    pots: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock)  # one update at a time
    changed: threading.Condition = field(default_factory=threading.Condition)  # notified after each update


def encode(online: OnlineHumanModel) -> bytes:
    """An online model (detached from its backend) as stored: pickled, tagged with
    ``STATE_VERSION`` beside it (the service's own data dir: trusted bytes)."""
    return pickle.dumps(online, protocol=pickle.HIGHEST_PROTOCOL)


class OpponentModels:
    """Each opponent's current model (see the module docstring), kept in memory and in the
    database (``Storage.save_online_model``) with the observation count it was built from,
    and brought up to date by a background thread (``start``): a stored observation
    (``observed``) is applied there, never inside a request.  A request waits for the
    observations stored before it when at most ``CATCH_UP_MAX`` are pending (the robot's
    case: one observation, then a plan); with more (a model being rebuilt after an upgrade)
    it answers at once with the model as far as it has got (its ``n_observations`` says how
    far)."""

    def __init__(self, storage: Storage, executor: Executor, default_table: str) -> None:
        self._storage = storage
        self._executor = executor
        self._table = default_table
        self._lock = threading.Lock()
        self._entries: dict[str, _Entry] = {}
        self._dirty: list[str] = []
        self._wake = threading.Condition()
        self._closed = False
        self._thread: threading.Thread | None = None

    # ------------------------------------------------------------------ the background update

    def start(self) -> None:
        """Start the update thread, and catch up every opponent whose stored model lags its
        observations (a process killed between an observation and its update; a database
        from before models were stored)."""
        self._thread = threading.Thread(target=self._update_loop, name="robopool-online-models", daemon=True)
        self._thread.start()
        for opponent_id in self._storage.lagging_online_models():
            self.observed(opponent_id)

    def close(self) -> None:
        with self._wake:
            self._closed = True
            self._wake.notify_all()
        if self._thread is not None:
            self._thread.join(JOIN_S)

    def observed(self, opponent_id: str) -> None:
        """An observation of ``opponent_id`` was stored: update its model in the background."""
        with self._wake:
            if opponent_id not in self._dirty:
                self._dirty.append(opponent_id)
            self._wake.notify_all()

    def _update_loop(self) -> None:
        while True:
            with self._wake:
                while not self._dirty and not self._closed:
                    self._wake.wait()
                if self._closed:
                    return
                opponent_id = self._dirty.pop(0)
            try:
                self._catch_up(opponent_id)
            except Exception:  # logged; the next observation or restart retries
                log.exception("the online model of opponent %r was not updated", opponent_id)

    def _catch_up(self, opponent_id: str) -> None:
        """Apply the observations stored since the entry's count, and store the result."""
        entry = self._entry(opponent_id)
        with entry.lock:
            new = self._storage.list_observations(opponent_id, start=entry.seen)
            if not new:
                return
            online = self._executor.call(f"online-{uuid.uuid4().hex}", update_job, entry.online,
                                         [o.body for o in new], self._table)
            seen, pots = entry.seen + len(new), len(online.kappa_seen)
            self._storage.save_online_model(opponent_id, seen, pots, STATE_VERSION, encode(online))
            with entry.changed:
                entry.online, entry.seen, entry.pots = online, seen, pots
                entry.changed.notify_all()

    def _entry(self, opponent_id: str) -> _Entry:
        """The opponent's entry, from the stored model the first time it is asked for."""
        with self._lock:
            entry = self._entries.get(opponent_id)
            if entry is None:
                entry = self._entries[opponent_id] = self._restored(opponent_id)
        return entry

    def _restored(self, opponent_id: str) -> _Entry:
        stored = self._storage.get_online_model(opponent_id)
        if stored is None:
            return _Entry()
        if stored.version == STATE_VERSION:
            try:
                online = pickle.loads(stored.state)
                if isinstance(online, OnlineHumanModel) and len(online.kappa_seen) == stored.pots:
                    return _Entry(online, stored.seen, stored.pots)
                raise TypeError(f"not an online model of {stored.pots} pots")
            except Exception as err:  # noqa: BLE001 (a model stored by another version: rebuilt)
                log.warning("the stored online model of %r does not load (%s): rebuilt in the background",
                            opponent_id, err)
        return _Entry()

    # ------------------------------------------------------------------ what requests ask

    def current(self, opponent_id: str | None) -> CurrentModel:
        """The model a plan naming ``opponent_id`` uses (None: the default)."""
        if opponent_id is None:
            return CurrentModel(DEFAULT, HumanModel(), 0, 0)
        n = self._storage.count_observations(opponent_id)
        fitted = self._storage.get_opponent_model(opponent_id)
        if fitted is not None:
            report = fitted.model.get("fit") or {}
            if report.get("n_observations", 0) >= n:
                model = human_model_from(s.HumanModelWire.model_validate(fitted.model["model"]))
                found = tuple((report.get("feature_fit") or {}).get("found", ()))
                return CurrentModel(FITTED, model, n, int(report.get("n_pots", 0)), fitted.fitted_at, found)
        if n == 0:
            return CurrentModel(DEFAULT, HumanModel(), 0, 0)
        return self.online(opponent_id, n)

    def fit(self, opponent_id: str, observations: list[StoredObservation],
            min_pots: int = MIN_POTS) -> tuple[HumanModel, dict[str, Any]]:
        """``services.opponents.fit_opponent`` on the models' executor."""
        return self._executor.call(f"fit-{uuid.uuid4().hex}", fit_job, opponent_id, observations, self._table,
                                   min_pots)

    def online(self, opponent_id: str, stored: int | None = None) -> CurrentModel:
        """The online model over the ``stored`` observations (default: all stored now) once
        the background update has applied them, if at most ``CATCH_UP_MAX`` are pending;
        else the model as far as it has got."""
        stored = self._storage.count_observations(opponent_id) if stored is None else stored
        entry = self._entry(opponent_id)
        with entry.changed:
            if entry.seen < stored:
                self.observed(opponent_id)
                if stored - entry.seen <= CATCH_UP_MAX:
                    entry.changed.wait_for(lambda: entry.seen >= stored, timeout=STUCK_S)
            online, seen, pots = entry.online, entry.seen, entry.pots
        found = () if online is None or online.found is None else tuple(
            f.to_dict() | {"summary": f.describe()} for f in online.found.found)
        return CurrentModel(ONLINE, HumanModel() if online is None else online.model(), seen, pots, found=found)
