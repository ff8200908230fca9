"""``sim-robot --through-images``: the simulated camera renders each table and publishes
what perception/ reads in the frame (render → detect → plan → execute), here with an
in-process bridge on real loopback Zenoh sessions; every published table is the true one as
the detector measured it."""

from __future__ import annotations

import numpy as np
from bridge_peers import TINY_TUNING, Collector, endpoint, free_port, loopback, session

from services import schemas as s
from services.bridge import Bridge, InProcessPlanner, Keys, PerceptionState
from services.sim_robot import SimRobotConfig, run_game
from workers import LocalBackend

TABLE_ID = "sim-images"
CAP = 6


def test_a_game_through_images_publishes_the_tables_the_detector_reads():
    port = free_port()
    keys = Keys.of(TABLE_ID)
    backend = LocalBackend()
    options = s.PlanOptions(depth=1, seed=7, time_budget_s=120.0)
    with session(loopback(endpoint(port))) as bz:
        seen = Collector(bz, keys.state, PerceptionState)
        bridge = Bridge(bz, keys, InProcessPlanner(backend, tuning=TINY_TUNING), options).start()
        try:
            with session(loopback(connect=(endpoint(port),))) as sz:
                record = run_game(sz, SimRobotConfig(table_id=TABLE_ID, seed=3, stroke_cap=CAP, stroke_timeout_s=120.0,
                                                     through_images=True), backend)
            seen.wait_for(lambda m: m.over is not None)
        finally:
            bridge.close()
    assert record.draw or record.winner is not None
    robot_turns = [t for t in record.strokes if t.player == 0]
    assert robot_turns and all(t.executed is not None for t in robot_turns)  # each answered by the bridge
    states = [m.state for m in seen.items if m.state is not None]
    assert len(states) == len(record.strokes)
    named = errors = 0
    for state, turn in zip(states, record.strokes, strict=True):
        truth = turn.state_before
        got = {b.id: (b.x, b.y) for b in state.balls}
        assert set(got) <= set(truth)
        named += len(got)
        for b, xy in got.items():
            e = float(np.hypot(*(np.array(xy) - truth[b])))
            assert 0 < e < 0.003  # measured, not copied
            errors += 1
    assert named >= 0.95 * sum(len(t.state_before) for t in record.strokes)
