"""Property tests over random legal states and strokes (SPEC §2.3 invariants)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from physics import Params, Stroke, Table, TableState, simulate, simulate_batch, validate_state
from physics.engine import V_ENERGY, V_NONFINITE, V_OUTSIDE, V_OVERLAP

TABLE = Table.preset("8ft")
P = Params()
R = P.radius


def random_state(seed: int, n_balls: int) -> TableState:
    """Balls scattered uniformly over the cloth, none overlapping, none in a pocket or jaw."""
    rng = np.random.default_rng(seed)
    pos: dict[int, tuple[float, float]] = {}
    ids = [0, *rng.choice(np.arange(1, 16), size=n_balls - 1, replace=False)]
    for ball in ids:
        for _ in range(1000):
            xy = (rng.uniform(R, TABLE.length - R), rng.uniform(R, TABLE.width - R))
            trial = {**pos, int(ball): xy}
            try:
                validate_state(TABLE, TableState.from_positions(trial))
            except ValueError:
                continue
            pos = trial
            break
    return TableState.from_positions(pos)


strokes = st.tuples(
    st.floats(-math.pi, math.pi),
    st.floats(0.01, 1.4),
    st.floats(-0.45, 0.45),
    st.floats(-0.45, 0.45),
)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 16), stroke=strokes)
def test_invariants_hold_after_every_event(seed, n, stroke):
    state = random_state(seed, n)
    res = simulate_batch(TABLE, state, np.array([stroke]), check=True)
    v = res.violations[0]
    assert v[V_NONFINITE] == 0
    assert v[V_OVERLAP] <= 1e-9
    assert v[V_OUTSIDE] <= 1e-9
    assert v[V_ENERGY] <= 1e-12
    assert not res.capped[0]
    final = res.final_positions[0]
    on = ~np.isnan(final[:, 0])
    assert (on | res.pocketed[0]).sum() == len(state.on_table)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 16), stroke=strokes)
def test_same_input_same_output_bit_for_bit(seed, n, stroke):
    state = random_state(seed, n)
    a = simulate(TABLE, state, Stroke(*stroke))
    b = simulate(TABLE, state, Stroke(*stroke))
    assert a.final.positions.tobytes() == b.final.positions.tobytes()
    assert a.pocketed == b.pocketed and a.n_events == b.n_events


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 16), stroke=strokes)
def test_mirrored_table_gives_mirrored_outcome(seed, n, stroke):
    state = random_state(seed, n)
    angle, impulse, side, top = stroke
    pos = state.positions.copy()
    pos[:, 0] = TABLE.length - pos[:, 0]
    mirrored = TableState(pos)
    a = simulate(TABLE, state, Stroke(angle, impulse, side, top))
    b = simulate(TABLE, mirrored, Stroke(math.pi - angle, impulse, -side, top))
    pocket_mirror = {0: 2, 1: 1, 2: 0, 3: 5, 4: 4, 5: 3}
    # Chaotic multi-ball shots amplify the 1e-16 rounding of L − x; compare what is robust.
    if a.n_events <= 12:
        assert [(ball, pocket_mirror[p]) for ball, p in a.pocketed] == b.pocketed
        fa = a.final.positions.copy()
        fa[:, 0] = TABLE.length - fa[:, 0]
        assert np.allclose(fa, b.final.positions, atol=1e-7, equal_nan=True)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(2, 16), k=st.integers(1, 40))
def test_batch_equals_one_by_one(seed, n, k):
    state = random_state(seed, n)
    rng = np.random.default_rng(seed)
    s = np.column_stack(
        [rng.uniform(-math.pi, math.pi, k), rng.uniform(0.02, 1.0, k), rng.uniform(-0.3, 0.3, k), rng.uniform(-0.3, 0.3, k)]
    )
    batch = simulate_batch(TABLE, state, s)
    threaded = simulate_batch(TABLE, state, s, threads=2)
    for name in ("final_positions", "pocket_of", "pocket_order", "first_contact", "cushion_after", "n_events"):
        assert np.array_equal(getattr(batch, name), getattr(threaded, name), equal_nan=True)
    for i in range(k):
        one = simulate(TABLE, state, Stroke(*s[i]))
        assert one.final.positions.tobytes() == batch.final_positions[i].tobytes()
        assert one.pocketed == batch.result(i).pocketed
        assert one.first_contact == batch.result(i).first_contact
        assert one.cushion_hits == batch.result(i).cushion_hits


def test_multi_start_batch_matches_single_start_batches():
    states = [random_state(s, 6) for s in range(4)]
    rng = np.random.default_rng(0)
    s = np.column_stack([rng.uniform(-3, 3, 20), rng.uniform(0.05, 0.8, 20), np.zeros(20), np.zeros(20)])
    idx = rng.integers(0, 4, 20)
    starts = np.stack([st_.positions for st_ in states])
    multi = simulate_batch(TABLE, starts, s, start_index=idx)
    for k in range(20):
        single = simulate_batch(TABLE, states[idx[k]], s[k : k + 1])
        assert single.final_positions[0].tobytes() == multi.final_positions[k].tobytes()
