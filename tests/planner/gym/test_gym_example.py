"""examples/gym_agents.py runs: a random agent and the planner through the same API."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_the_example_reports_both_agents_win_rates():
    out = subprocess.run([sys.executable, str(ROOT / "examples/gym_agents.py"), "--games", "2", "--depth", "0",
                          "--opponent", "greedy"], capture_output=True, text=True, check=True, cwd=ROOT).stdout
    lines = out.strip().splitlines()
    assert [line.split()[0] for line in lines] == ["random", "planner"]
    for line in lines:
        wins, racks = map(int, re.search(r"won (\d+)/(\d+) racks", line).groups())
        assert racks >= 2 and 0 <= wins <= 2  # two episodes, and any rack the opponent ran out first
