"""Benchmarks print the configuration they ran with (bench/report.py): every option,
defaults included, and the objects built from them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_a_benchmark_prints_its_configuration(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "leaves.py"), "--leaves", "300", "--states", "5",
                          "--repeat", "1"], cwd=tmp_path, capture_output=True, text=True, check=True, timeout=600)
    report = json.loads(out.stdout)
    assert report["config"]["args"] == {"leaves": 300, "states": 5, "repeat": 1, "seed": 0, "targets": "solids"}
    assert report["leaves"] == 300 and report["robot_us_per_leaf"] > 0 and len(report["digest"]) == 40


def test_plan_config_round_trips_to_json():
    sys.path.insert(0, str(ROOT))
    from bench.report import jsonable
    from planner.search import PlanConfig

    cfg = PlanConfig(depth=2, opponent_mode="predictive", intensities=(1.0,))
    data = json.loads(json.dumps(jsonable({"robot": cfg})))["robot"]
    assert data["depth"] == 2 and data["opponent_mode"] == "predictive" and data["intensities"] == [1.0]
    assert data["human"]["gamma"] == cfg.human.gamma and data["params"]["ball_ball"] == cfg.params.ball_ball.value
