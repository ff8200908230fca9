"""The public surface of physics/ works as the README shows."""

import numpy as np
import pytest

from physics import Stroke, Table, TableState, rack, simulate, simulate_batch


def test_readme_example_runs_and_pots_nothing_on_a_straight_push():
    table = Table.preset("8ft")
    state = TableState.from_positions({0: (0.5, 0.56), 1: (1.5, 0.56)})
    res = simulate(table, state, Stroke(angle=0.0, impulse=0.17))
    assert res.first_contact == 1
    assert res.pocketed == []
    assert res.final.positions.shape == (16, 2)
    assert np.isnan(res.final.positions[2:]).all()


def test_batch_of_one_rack():
    table = Table.preset("8ft")
    state = rack(table, seed=1)
    batch = simulate_batch(table, state, np.array([[0.0, 0.5, 0.0, 0.0]]))
    assert batch.final_positions.shape == (1, 16, 2)


def test_duration_is_known_only_for_a_recorded_shot():
    """An unrecorded shot has no events, so it cannot say how long it lasted (it used to
    answer 0.00 s); a recorded one ends at its last event, after the stroke."""
    table = Table.preset("8ft")
    state = rack(table, seed=1)
    stroke = Stroke(0.02, 0.3)
    with pytest.raises(ValueError, match="record=True"):
        _ = simulate(table, state, stroke).duration
    recorded = simulate(table, state, stroke, record=True)
    assert recorded.duration == recorded.events[-1].time > 0


def test_a_pickled_table_leaves_its_geometry_cache_behind():
    """A table travels (to a Ray worker) without its cached kernel arrays: the copy rebuilds
    them, equal and writable (numba compiles kernels again for read-only arrays)."""
    import pickle

    table = Table.preset("8ft")
    geo = table.geometry(0.028575)
    copy = pickle.loads(pickle.dumps(table))
    assert copy == table and hash(copy) == hash(table) and copy._cache == {}
    again = copy.geometry(0.028575)
    assert again.cushions.flags.writeable
    for name in ("cushions", "jaws", "pockets", "mouths"):
        assert np.array_equal(getattr(again, name), getattr(geo, name))
    assert table._cache  # the original keeps its own
