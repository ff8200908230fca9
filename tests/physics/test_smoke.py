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


def test_a_roll_that_runs_out_a_rounding_error_early_does_not_divide_by_zero():
    """Found by the modes study (game 94): a post-break cluster where a rolling ball's speed
    was clamped to 0 a rounding error before its stop event, and the next event's advance
    divided by that speed (numba raised ZeroDivisionError and the game died).  The stroke
    now completes like any other, within every invariant."""
    balls = {0: (1.4639662344076063, 0.21792999784810324), 1: (0.17455791737432375, 0.04369496865380829),
             2: (1.6768586468090665, 0.5588855541777572), 3: (1.775020678997893, 0.6269302604724328),
             4: (1.825883904417707, 0.5300337823737574), 5: (1.7278415284888897, 0.5279960418992315),
             6: (1.8256660148954413, 0.5874063882134272), 7: (1.8274445426913926, 0.468201412911944),
             8: (1.7760687766126368, 0.5589167470692552), 9: (1.777517894652542, 0.4994683281415812),
             10: (1.7276777177649754, 0.5898222173801709), 12: (1.8891588632365524, 0.557918871389674),
             13: (1.8756716229739074, 0.6166419143035262), 14: (1.8780500067956438, 0.49844357607420653),
             15: (1.8280324821030842, 0.648289299950507)}
    state = TableState.from_positions(balls)
    stroke = np.array([[0.8672103222906943, 0.2613800277009056, 0.0, 0.0]])
    batch = simulate_batch(Table.preset("8ft"), state, stroke, check=True)
    assert not batch.capped[0] and batch.n_events[0] > 100
    assert (batch.violations[0] < 1e-9).all()
