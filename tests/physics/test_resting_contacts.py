"""Sustained (resting) contacts, the end of a slide, and the zero-time backstop.

The shots below were captured by ``bench/fuzz_physics.py`` when they failed: two balls
rolling into each other with no approach speed after an inelastic bounce train (Zeno), a
row of four balls pushed along after the break, a sliding cue ball leaning on an object
ball, a ball whose spin pressed it into a cushion (all ended at the event cap or the
stall backstop), and a slow ball whose slide-to-roll transition raised its energy by
1.6e-12 (relative).  They must now finish within a normal event count, with every
invariant holding.
"""

from __future__ import annotations

import numpy as np
import pytest

from physics import DEFAULT_PARAMS, Stroke, Table, TableState, simulate
from physics.collide import rail_stick, tandem
from physics.engine import STALL_EVENTS, batch_serial, kinetic_energy, run_shot
from physics.events import (
    CONTACT_CLOSING,
    CONTACT_NONE,
    CONTACT_PRESSED,
    CONTACT_RIGID,
    ball_pair_time,
    pair_contact,
    rail_contact,
)
from physics.motion import (
    POCKETED,
    ROLLING,
    SLIDING,
    STATIONARY,
    classify,
    lock_roll,
    segment_duration,
    slip,
)
from physics.params import P_BB_MODEL, P_E_B
from physics.simulate import _geometry_args

TABLE = Table.preset("8ft")
P = DEFAULT_PARAMS
R = P.radius

BREAK_ZENO = (  # rack seed 0, perturbed break: balls 8 and 14 end a bounce train rolling together
    {
        0: (0.3701624111623699, 0.47477481642266794), 1: (1.8751049240772326, 0.5587954135701586),
        2: (1.8254036564415468, 0.5874356880078568), 3: (1.8253993975123866, 0.5301509466576821),
        4: (1.8750438259417934, 0.6735394790187887), 5: (1.8750481425783896, 0.5014418054165883),
        6: (1.8253618989609934, 0.4727436336318677), 7: (1.8750701523394004, 0.6161970489152141),
        8: (1.7757038577406958, 0.5588349865631095), 9: (1.6763622972374885, 0.5587551729231983),
        10: (1.7757263632952405, 0.6161627467933702), 11: (1.726114433663256, 0.5875077003025819),
        12: (1.8750601934039013, 0.4441086849473444), 13: (1.825436289328964, 0.6447889658909574),
        14: (1.7261015760417184, 0.5300758895805535), 15: (1.7757616349100076, 0.5014048083487002),
    },
    (0.052376396500687, 1.5847209117316952, -0.29197991954620833, 0.23638005990850047),
)
BREAK_ROW = (  # rack seed 5, perturbed break: ball 7 pushes the row 1-9-12 along the foot rail
    {
        0: (0.29486450976433104, 0.4447226946162848), 1: (1.875050519462932, 0.5014643043394305),
        2: (1.726065835658748, 0.5301401352157241), 3: (1.7757653338078498, 0.616152843367265),
        4: (1.8253964487230205, 0.587517796816222), 5: (1.8253639783226658, 0.4727524349901307),
        6: (1.825380768886738, 0.5300964918515583), 7: (1.875105643756624, 0.44406299236427305),
        8: (1.7757335638749552, 0.5588328599117881), 9: (1.875087180293611, 0.5588020393687763),
        10: (1.7260632541169825, 0.5874489494883274), 11: (1.6763550443559678, 0.5587894602406077),
        12: (1.8751082218830133, 0.6161901387414546), 13: (1.8254052155552396, 0.644853333671689),
        14: (1.7757570436046088, 0.5014698634202109), 15: (1.8751122756407697, 0.6735153759761862),
    },
    (0.06239711952416081, 0.916972863277647, -0.2930758595822244, 0.10200224509862377),
)
SPIN_LEAN = (  # random 9-ball state: the sliding 7 leans on the spinning cue ball
    {
        0: (0.8913124736841098, 0.9387258344686822), 1: (1.8841829254244162, 0.8941638177041994),
        4: (1.1589024778126253, 0.817115819864237), 5: (1.8995979638772553, 0.5251663242287666),
        7: (1.024171101047815, 0.162374304278554), 12: (0.6126757821026981, 0.25706113051866836),
        13: (1.8762427265096682, 0.6650717221512393), 14: (0.32384330757714147, 0.9474830449298055),
        15: (0.3502848893689234, 0.41656193296562233),
    },
    (-1.4135268569357882, 0.15484588165492025, 0.2889796534369799, 0.2753597028916724),
)

RAIL_PRESS = (  # ball 11 ended sliding along the bottom rail, its spin pressing it in
    {0: (2.1080650486737835, 0.058576126410124135), 7: (2.204978952055417, 0.3540920619887434), 11: (0.140863045717084, 0.029253105291363025)},
    (-1.3253680957377614, 0.4423721782244327, -0.2411063405849556, -0.08763955440042895),
)
SLOW_ROLL = (  # the cue ball's last slide-to-roll, at mm/s, added energy
    {0: (0.33387896082987195, 1.0449313058231988), 5: (0.35559742336327094, 0.7407180975184897)},
    (-2.405374696825604, 0.6248039854352881, -0.3224293011777129, 0.004940141434232414),
)
RAIL_PAIR_CLUSTER = (  # the cue ball into a pair frozen on the bottom rail: after the three-ball impact
    # the pair, its contact ended because ball 4 slid past ball 1 while it was integrated, still
    # closed at the positions put back; 64 impacts at one instant, then the stall backstop
    {0: (1.3205802686674366, 1.089025), 1: (0.4061988188810701, 0.028575), 4: (0.41578532488157605, 0.08491522899050255)},
    (-2.2561013145653384, 0.8, -0.12165627664185857, 0.19279027959032768),
)
CAPTURED = [BREAK_ZENO, BREAK_ROW, SPIN_LEAN, RAIL_PRESS, SLOW_ROLL, RAIL_PAIR_CLUSTER]


@pytest.mark.parametrize("shot", CAPTURED, ids=["zeno-pair", "pushed-row", "spin-lean", "rail-press", "slow-roll",
                                                "rail-pair-cluster"])
def test_captured_cap_shots_now_finish(shot):
    balls, stroke = shot
    res = simulate(TABLE, TableState.from_positions(balls), Stroke(*stroke), record=True)
    assert not res.capped
    assert res.n_events < 500
    overlap, outside, energy, nonfinite = res.violations
    assert overlap <= 1e-9 and outside <= 1e-9 and energy <= 1e-12 and nonfinite == 0
    # Time moves on: few events share an instant (no zero-time train).
    times = np.array([e.time for e in res.events])
    assert (np.diff(times) == 0).sum() < 40


def _pair(v_i, w_i, v_j=(0.0, 0.0), w_j=(0.0, 0.0, 0.0)):
    """Ball 0 at the origin side of ball 1, touching along +x; returns the state arrays."""
    pos = np.full((16, 2), np.nan)
    pos[0] = (1.0, 0.5)
    pos[1] = (1.0 + 2 * R, 0.5)
    vel = np.zeros((16, 2))
    spin = np.zeros((16, 3))
    motion = np.full(16, 4, np.int64)
    vel[0], spin[0] = v_i, w_i
    vel[1], spin[1] = v_j, w_j
    for b in (0, 1):
        motion[b] = STATIONARY
        classify(vel, spin, motion, b, R)
    return pos, vel, spin, motion


def _contact(v_i, w_i, v_j=(0.0, 0.0), w_j=(0.0, 0.0, 0.0)):
    pos, vel, spin, motion = _pair(v_i, w_i, v_j, w_j)
    return pair_contact(pos, vel, spin, motion, 0, 1, P.to_array())


def test_contact_classes():
    # Slip (−0.5, 0) m/s: friction drives ball 0 into ball 1 at μs g while it moves past at 5 cm/s.
    lean = ((0.0, 0.05), (-0.05 / R, 0.5 / R, 0.0))
    assert _contact(*lean) == CONTACT_PRESSED
    # The same lean at 1 m/s past the ball: the paths part faster than friction presses.
    assert _contact((0.0, 1.0), (-1.0 / R, 0.5 / R, 0.0)) == CONTACT_NONE
    assert _contact((0.1, 0.0), (0.0, 0.1 / R, 0.0)) == CONTACT_CLOSING  # rolling straight in
    assert _contact((-0.1, 0.0), (0.0, -0.1 / R, 0.0)) == CONTACT_NONE  # rolling away
    assert _contact((0.0, 0.2), (-0.2 / R, 0.0, 0.0), (0.0, 0.2), (-0.2 / R, 0.0, 5.0)) == CONTACT_RIGID


def test_tandem_conserves_momentum_and_never_adds_energy():
    rng = np.random.default_rng(3)
    prm = P.to_array()
    for _ in range(200):
        vel = rng.normal(0, 0.3, (16, 2))
        spin = rng.normal(0, 10.0, (16, 3))
        motion = np.full(16, SLIDING, np.int64)
        group = rng.permutation(16)
        n = int(rng.integers(2, 6))
        p0 = vel[group[:n]].sum(axis=0)
        w0 = spin[group[:n], :2].sum(axis=0)
        wz0 = spin[:, 2].copy()
        e0 = kinetic_energy(vel, spin, motion, prm)
        tandem(vel, spin, group, n)
        assert np.allclose(vel[group[:n]].sum(axis=0), p0, rtol=0, atol=1e-14)
        assert np.allclose(spin[group[:n], :2].sum(axis=0), w0, rtol=0, atol=1e-12)
        assert np.array_equal(spin[:, 2], wz0)
        assert (vel[group[:n]] == vel[group[0]]).all() and (spin[group[:n], :2] == spin[group[0], :2]).all()
        assert kinetic_energy(vel, spin, motion, prm) <= e0 * (1 + 1e-14)


def test_a_leaning_ball_takes_the_other_along_and_no_impact_follows():
    pos, vel, spin, motion = _pair((0.0, 0.05), (-0.05 / R, 0.5 / R, 0.0))
    assert motion[0] == SLIDING and motion[1] == STATIONARY
    prm = P.to_array()
    tandem(vel, spin, np.array([0, 1]), 2)
    for b in (0, 1):
        classify(vel, spin, motion, b, R)
    assert motion[0] == motion[1] == SLIDING
    assert pair_contact(pos, vel, spin, motion, 0, 1, prm) == CONTACT_RIGID
    seg_end = np.array([segment_duration(vel, spin, motion, b, prm) for b in range(16)])
    assert seg_end[0] == seg_end[1]  # they start rolling at one instant
    assert ball_pair_time(pos, vel, spin, motion, seg_end, 0, 1, 0.0, prm) == np.inf


def test_stall_backstop_ends_a_zero_time_loop_flagged():
    # A resolver that never separates the pair (restitution −1: zero impulse) would loop at
    # one instant for ever; the backstop stops the shot after STALL_EVENTS such events.
    prm = P.to_array()
    prm[P_E_B] = -1.0
    prm[P_BB_MODEL] = 1
    start = np.full((1, 16, 2), np.nan)
    start[0, 0] = (0.5, 0.5)
    start[0, 1] = (0.8, 0.5)
    strokes = np.array([[0.0, 0.17, 0.0, 0.0]])
    out = batch_serial(start, np.zeros(1, np.int64), strokes, prm, *_geometry_args(TABLE, P), P.event_cap, True, 1)
    final, _, _, first, _, _, n_events, capped, _viol = out
    assert capped[0] == 1
    assert first[0] == 1
    assert STALL_EVENTS < n_events[0] < STALL_EVENTS + 10
    assert np.isfinite(final[0, :2]).all()


def _run(pos, vel, spin):
    """run_shot from a given moving state (balls not in ``pos`` are off the table)."""
    motion = np.where(np.isnan(pos[:, 0]), POCKETED, STATIONARY).astype(np.int64)
    for b in np.flatnonzero(motion != POCKETED):
        classify(vel, spin, motion, b, R)
    ws = [np.empty(16), np.empty((16, 16)), np.empty(16), *(np.empty(16, np.int64) for _ in range(6)), np.empty((2, 16))]
    rec = [np.empty(1), np.empty(1, np.int64), np.empty((1, 2), np.int64), np.empty((1, 16, 8))]
    viol = np.zeros(4)
    out = run_shot(pos, vel, spin, motion, P.to_array(), *_geometry_args(TABLE, P), P.event_cap, *ws, *rec, True, viol)
    return out, viol


def test_spin_pressing_a_ball_into_a_cushion_slides_it_along():
    # On the bottom rail, 5e-11 m into its contact band, sliding at 0.5 m/s with spin
    # (ωx > 0) whose cloth friction drives it into the rail.  Before rail contacts were
    # classified this looped at the rail–jaw junction of the side pocket until the backstop.
    pos = np.full((16, 2), np.nan)
    pos[0] = (1.0, R - 5e-11)
    vel = np.zeros((16, 2))
    spin = np.zeros((16, 3))
    vel[0] = (0.5, 0.0)
    spin[0] = (3.0, 0.2 / R, 0.0)
    (n_events, _, before, _, capped), viol = _run(pos, vel, spin)
    assert not capped and n_events < 20
    assert before & 1  # it touched a cushion
    assert viol[0] <= 1e-9 and viol[1] <= 1e-9 and viol[2] <= 1e-12 and viol[3] == 0


@pytest.mark.parametrize(("speed", "off"), [(0.001, 0.01), (0.002, 0.2)])
def test_a_chain_pushed_into_a_cushion_stops_there_as_one(speed, off):
    """The cue ball pushes a ball frozen on the bottom rail, beside a third (a pressed chain
    against the cushion), at 1–2 mm/s with topspin.  Resolved ball by ball, ``tandem`` and
    ``rail_stick`` halved what was left event after event until the stall backstop (6 of
    1080 such shots capped in a sweep of gaps, speeds and offsets); the rail now holds the
    chain."""
    import math

    state = TableState.from_positions({0: (1.5, 3 * R), 1: (1.5, R), 2: (1.5 + 2 * R + 1e-7, R)})
    shot = simulate(TABLE, state, Stroke(-math.pi / 2 + off, P.mass * speed, 0.0, 0.6))
    assert not shot.capped and shot.n_events < 40
    assert (np.asarray(shot.violations) <= 1e-9).all()


def test_rail_stick_holds_the_ball_and_never_adds_energy():
    rng = np.random.default_rng(5)
    prm = P.to_array()
    for _ in range(200):
        a = rng.uniform(-np.pi, np.pi)
        nx, ny = np.cos(a), np.sin(a)
        vel = np.zeros((16, 2))
        spin = np.zeros((16, 3))
        vel[0] = rng.normal(0, 0.5, 2)
        spin[0] = rng.normal(0, 20.0, 3)
        motion = np.full(16, POCKETED, np.int64)
        motion[0] = SLIDING
        e0 = kinetic_energy(vel, spin, motion, prm)
        rail_stick(vel, spin, 0, nx, ny)
        ux, uy = slip(vel, spin, 0, R)
        assert abs(vel[0, 0] * nx + vel[0, 1] * ny) <= 1e-15
        assert abs(ux * nx + uy * ny) <= 1e-12
        assert kinetic_energy(vel, spin, motion, prm) <= e0 * (1 + 1e-14)
        classify(vel, spin, motion, 0, R)
        assert rail_contact(np.zeros((16, 2)), vel, spin, motion, 0, nx, ny, 0.0, prm) != CONTACT_PRESSED


def test_lock_roll_keeps_contact_angular_momentum_and_never_adds_energy():
    rng = np.random.default_rng(6)
    prm = P.to_array()
    for scale in (1e-12, 1e-6, 1.0):
        for _ in range(100):
            vel = np.zeros((16, 2))
            spin = np.zeros((16, 3))
            vel[0] = rng.normal(0, 1e-3, 2)
            spin[0, :2] = (-vel[0, 1] / R, vel[0, 0] / R) + rng.normal(0, scale / R, 2)
            motion = np.full(16, POCKETED, np.int64)
            motion[0] = SLIDING
            e0 = kinetic_energy(vel, spin, motion, prm)
            # L about the contact point, per unit mass: R ẑ × v·… reduces to 5 v + 2 R ω × ẑ.
            L0 = 5 * vel[0] + 2 * R * np.array([spin[0, 1], -spin[0, 0]])
            lock_roll(vel, spin, 0, R)
            motion[0] = ROLLING
            assert np.allclose(7 * vel[0], L0, rtol=0, atol=1e-15 + 1e-14 * np.abs(L0).max())
            assert kinetic_energy(vel, spin, motion, prm) <= e0 * (1 + 1e-15)
