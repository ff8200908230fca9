"""A long study moves onto newer code only when replays of its tasks on that code play the
same games (bench/restamp_checkpoint.py), and then resumes there without redoing a task."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from bench.restamp_checkpoint import read_rows, restamp
from planner.experiments.runner import Task, run_tasks
from workers import LocalBackend

BEHAVIOUR = {"shift": 0}  # what "the code" does: a changed game under the same configuration


@dataclass(frozen=True)
class Game:
    seed: int

    def run(self, backend) -> dict:
        return {"winner": (self.seed * 7 + BEHAVIOUR["shift"]) % 2, "strokes": 10 + self.seed, "seconds": 0.1}


def tasks(n: int = 4) -> list[Task]:
    return [Task(f"{arm}/{i}", arm, i, Game(10 * a + i)) for a, arm in enumerate(("model", "rational"))
            for i in range(n)]


def by_group_first(ts: list[Task]) -> list[Task]:
    return [t for t in ts if t.index == 0]


@pytest.fixture(autouse=True)
def same_code():
    BEHAVIOUR["shift"] = 0
    yield
    BEHAVIOUR["shift"] = 0


def test_replayed_games_move_the_study_and_it_resumes_on_the_new_code(tmp_path):
    study = tmp_path / "study.jsonl"
    run_tasks(tasks()[:6], study, LocalBackend, progress=False, code="old")  # 6 of 8 finished
    replay = tmp_path / "replay.jsonl"
    run_tasks(by_group_first(tasks()), replay, LocalBackend, progress=False, code="new")
    with pytest.raises(ValueError, match="other code"):  # as it stands the study refuses the new code
        run_tasks(tasks(), study, LocalBackend, progress=False, code="new")
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "restamp_checkpoint.py"), str(study), str(replay)],
                         capture_output=True, text=True, check=True, timeout=120)
    report = json.loads(out.stdout)
    assert report["rows_rewritten"] == 6 and report["code"] == "new" and report["code_before"] == "old"
    assert report["compared"] == ["model/0", "rational/0"] and report["groups"] == ["model", "rational"]
    rows = read_rows(study)
    assert {r["code"] for r in rows} == {"new"} and all(r["code_before"] == ["old"] for r in rows)
    done = run_tasks(tasks(), study, LocalBackend, progress=False, code="new")
    assert done.new == 2 and len(done.rows) == 8  # only the two unfinished tasks ran
    newer = tmp_path / "newer.jsonl"  # a second move keeps the whole history
    run_tasks(by_group_first(tasks()), newer, LocalBackend, progress=False, code="newer")
    rows, report = restamp(read_rows(study), read_rows(newer))
    assert report["rows_rewritten"] == 8 and report["code_before"] == "new"
    first = {t.key for t in tasks()[:6]}
    assert all(r["code_before"] == (["old", "new"] if r["key"] in first else ["new"]) for r in rows)


def test_a_game_that_plays_differently_keeps_the_study_where_it_is(tmp_path):
    study = tmp_path / "study.jsonl"
    run_tasks(tasks(), study, LocalBackend, progress=False, code="old")
    BEHAVIOUR["shift"] = 1  # the new code changes the games
    replay = tmp_path / "replay.jsonl"
    run_tasks(by_group_first(tasks()), replay, LocalBackend, progress=False, code="new")
    before = study.read_text()
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "restamp_checkpoint.py"), str(study), str(replay)],
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode != 0
    assert "task 'model/0' plays differently on the new code: ['winner']" in out.stderr
    assert study.read_text() == before  # nothing rewritten


def test_every_arm_must_be_replayed_on_one_stamp(tmp_path):
    study = tmp_path / "study.jsonl"
    run_tasks(tasks(), study, LocalBackend, progress=False, code="old")
    rows = read_rows(study)
    replay = tmp_path / "replay.jsonl"
    run_tasks([tasks()[0]], replay, LocalBackend, progress=False, code="new")
    with pytest.raises(ValueError, match=r"no replayed task of group\(s\) \['rational'\]"):
        restamp(rows, read_rows(replay))
    other = [dict(r, code="newer") if r["key"] == "rational/0" else r for r in rows if r["index"] == 0]
    with pytest.raises(ValueError, match="not one code stamp"):
        restamp(rows, [dict(r, code="new") if r["key"] == "model/0" else r for r in other])
    with pytest.raises(ValueError, match="no finished task"):
        restamp(rows, [])


def test_a_dry_run_writes_nothing_and_other_stamps_or_unfinished_replays_are_refused(tmp_path):
    study = tmp_path / "study.jsonl"
    run_tasks(tasks()[:3] + tasks()[4:7], study, LocalBackend, progress=False, code="old")
    replay = tmp_path / "replay.jsonl"
    run_tasks(by_group_first(tasks()), replay, LocalBackend, progress=False, code="new")
    before = study.read_text()
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "restamp_checkpoint.py"), str(study), str(replay),
                          "--dry-run"], capture_output=True, text=True, check=True, timeout=120)
    assert json.loads(out.stdout)["dry_run"] and json.loads(out.stdout)["rows_rewritten"] == 6
    assert study.read_text() == before
    rows = read_rows(study)
    third = [dict(r, code="other") if r["key"] == "model/2" else r for r in rows]
    with pytest.raises(ValueError, match=r"also holds rows of code \['other'\]"):
        restamp(third, read_rows(replay))
    late = tmp_path / "late.jsonl"  # a replay of a task the study has not finished
    run_tasks([tasks()[3], tasks()[4]], late, LocalBackend, progress=False, code="new")
    with pytest.raises(ValueError, match="'model/3' is not finished in the study"):
        restamp(rows, read_rows(late))
    unstamped = [{k: v for k, v in r.items() if k != "code"} for r in rows]
    with pytest.raises(ValueError, match="carry no code stamp"):
        restamp(unstamped, read_rows(replay))
