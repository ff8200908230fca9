"""The evaluation studies (SPEC §10): statistics against scipy and hand values, the
agreement counts of Fig. 6 on hand-built decisions, paired seeds, tiny runs of every study
with their output structure, and resuming a stopped or killed study."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from physics import Table
from planner.experiments.game_studies import GAME_STUDIES, game_seed
from planner.experiments.options import PlanCost, StudyOptions
from planner.experiments.runner import Task, code_stamp, read_checkpoint, run_tasks
from planner.experiments.state_studies import agreement, random_state
from planner.experiments.stats import (
    binomial_half,
    indicators,
    paired_test,
    proportion,
    significance,
    ttest,
    wilson,
)
from planner.experiments.studies import STUDIES, run_study
from planner.human.model import HumanModel
from planner.human.personas import persona_model
from planner.shots.probability import PocketProbabilityMap
from workers import LocalBackend

ROOT = Path(__file__).resolve().parents[3]
TINY = PlanCost(samples=2, candidates=2, intensities=(1.0,), safeties=1, placements=1, node_budget=0)


def tiny(**kw) -> StudyOptions:
    return StudyOptions(**{"games": 2, "max_depth": 1, "cost": TINY, **kw})


def without_run(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in ("run", "figure")}


# -- statistics ----------------------------------------------------------------------------


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (25, 89), (34, 67), (89, 89), (1, 1), (500, 1000)])
def test_wilson_matches_scipy(k, n):
    ci = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_wilson_hand_values():
    z2 = 1.959963984540054**2
    # k = 0: the interval is [0, z²/(n + z²)]
    assert wilson(0, 10) == pytest.approx((0.0, z2 / (10 + z2)))
    # symmetric about 1/2 at k = n/2, and k ↔ n − k mirrors it
    lo, hi = wilson(20, 40)
    assert lo + hi == pytest.approx(1.0)
    assert wilson(7, 30)[0] == pytest.approx(1 - wilson(23, 30)[1])
    assert wilson(0, 0) == (0.0, 1.0)
    for bad in ((-1, 3), (4, 3), (1.5, 3)):
        with pytest.raises(ValueError, match="k ≤ n"):
            wilson(*bad)


def test_ttest_is_students_pooled_test():
    a = np.array([1, 0, 1, 1, 0, 1, 1, 1.0])
    b = np.array([0, 0, 1, 0, 0, 1, 0.0])
    n1, n2 = len(a), len(b)
    sp2 = ((n1 - 1) * a.var(ddof=1) + (n2 - 1) * b.var(ddof=1)) / (n1 + n2 - 2)
    t = (a.mean() - b.mean()) / math.sqrt(sp2 * (1 / n1 + 1 / n2))
    p = 2 * stats.t.sf(abs(t), n1 + n2 - 2)
    res = ttest(a, b)
    assert res["t"] == pytest.approx(t)
    assert res["p"] == pytest.approx(p)
    assert res["diff"] == pytest.approx(a.mean() - b.mean())
    # constant equal samples: undefined, not a crash or a NaN in the JSON
    assert ttest(np.zeros(5), np.zeros(5)) == {"t": None, "p": None, "diff": 0.0}


def test_paper_fig10_counts_are_significant():
    """The paper's robot strokes, 25/89 at depth 0 and 34/67 at depth 2: significant (Fig. 10)."""
    res = ttest(indicators(34, 67), indicators(25, 89))
    assert 0.001 < res["p"] < 0.01
    assert significance(res["p"]) == "**"


def test_paired_test_is_exact_mcnemar():
    a = [1, 1, 1, 0, 1, 0, 1, 1, 1, 1]
    b = [0, 1, 0, 0, 0, 0, 1, 0, 0, 1]
    res = paired_test(a, b)
    assert (res["a_only"], res["b_only"]) == (5, 0)
    assert res["p"] == pytest.approx(2 * 0.5**5)
    assert paired_test([1, 0], [1, 0])["p"] == 1.0
    assert binomial_half(5, 5) == pytest.approx(2 * 0.5**5)
    assert proportion(3, 4)["rate"] == 0.75 and proportion(0, 0)["rate"] is None
    with pytest.raises(ValueError, match="one length"):
        paired_test([1, 0], [1])


def test_significance_stars():
    assert [significance(p) for p in (0.0005, 0.005, 0.02, 0.2, None)] == ["***", "**", "*", "n.s.", "n/a"]


# -- Fig. 6 agreement ----------------------------------------------------------------------


def test_agreement_regions_by_hand():
    keys = [
        ["a", "a", "a"],  # all agree: one decision in 111
        ["a", "a", "b"],  # 0 = 1: 110 and 001
        ["a", "b", "a"],  # 0 = 2: 101 and 010
        ["b", "a", "a"],  # 1 = 2: 011 and 100
        ["a", "b", "c"],  # none: 100, 010, 001
    ]
    res = agreement(keys)
    assert res["venn"] == {"100": 2, "010": 2, "110": 1, "001": 2, "101": 1, "011": 1, "111": 1}
    assert res["patterns"] == {"all": 1, "01": 1, "02": 1, "12": 1, "none": 1}
    assert res["pairs"] == {"01": 2, "02": 2, "12": 2}
    with pytest.raises(ValueError, match="three decisions"):
        agreement([["a", "a"]])


def test_random_states_come_from_play_and_repeat():
    table = Table.preset("8ft")
    a, b = random_state(table, 5), random_state(table, 5)
    assert not a.over and not a.is_break
    assert np.array_equal(a.balls.positions, b.balls.positions, equal_nan=True)
    assert len({random_state(table, s).balls.positions.tobytes() for s in range(1, 6)}) == 5


def test_game_with_a_rounding_thin_aad_completes(backend):
    """fig7 game 107 (rack 54, human breaks) met an AAD with θu < θl by 3e-6 rad under the
    robot's reach; Ps of an empty AAD is 0 and the game plays to its end."""
    task = next(t for t in GAME_STUDIES["fig7"].tasks(StudyOptions(games=108))
                if t.key == "without-repositioning/rational/107")
    from planner.shots.probability import pocket_probability_within

    assert pocket_probability_within(2.4064925, 2.4064895, 2.40649, 0.004, np.array([[0.0, 3.0]])) == 0.0
    row = task.payload.run(backend)
    assert row["winner"] in (0, 1) or row["draw"]


# -- paired seeds --------------------------------------------------------------------------


def test_arms_are_paired_and_starts_alternate():
    options = tiny(games=6)
    for spec in GAME_STUDIES.values():
        tasks = spec.tasks(options)
        by_index = {}
        for t in tasks:
            by_index.setdefault(t.index, set()).add((t.payload.seed, t.payload.breaker))
        assert all(len(v) == 1 for v in by_index.values()), spec.name
        assert [game_seed(options, i) for i in range(4)] == [(1, 0), (1, 1), (2, 0), (2, 1)]
        assert sum(t.payload.breaker for t in tasks) * 2 == len(tasks)


def test_deep_games_limit_only_the_deep_arms():
    tasks = GAME_STUDIES["fig8"].tasks(StudyOptions(games=4, deep_games=2, cost=TINY))
    counts = {}
    for t in tasks:
        counts[t.group] = counts.get(t.group, 0) + 1
    assert counts == {"deceived/d0": 4, "without-repositioning/d0": 4, "deceived/d1": 4,
                      "without-repositioning/d1": 4, "deceived/d2": 2, "without-repositioning/d2": 2}


def test_bad_options_name_the_field():
    with pytest.raises(ValueError, match="StudyOptions.games"):
        StudyOptions(games=0)
    with pytest.raises(ValueError, match="StudyOptions.max_depth"):
        StudyOptions(max_depth=7)
    with pytest.raises(ValueError, match="PlanConfig.samples"):
        PlanCost(samples=0).config()


# -- tiny runs of every study --------------------------------------------------------------


@pytest.fixture(scope="module")
def backend():
    return LocalBackend()


@pytest.mark.parametrize("name", sorted(GAME_STUDIES))
def test_game_study_structure(name, backend, tmp_path):
    summary = run_study(name, tiny(), tmp_path, LocalBackend, progress=False, backend=backend)
    folder = tmp_path / name
    assert json.loads((folder / "summary.json").read_text())["study"] == name
    assert (folder / f"{name}.png").stat().st_size > 1000
    assert summary["complete"] and summary["tasks"]["finished"] == summary["tasks"]["total"]
    arms = summary["arms"]
    assert len(read_checkpoint(folder / "checkpoint.jsonl")) == 2 * len(arms)
    for a in arms:
        assert a["games"] == 2
        assert a["robot_wins"] + a["opponent_wins"] + a["draws"] == 2
        lo, hi = a["win"]["ci95"]
        assert 0 <= lo <= (a["win"]["rate"]) <= hi <= 1
        assert 0 <= a["successful_strokes"]["k"] <= a["successful_strokes"]["n"]
    assert len(summary["comparisons"]) == len(arms) * (len(arms) - 1) // 2
    assert any(c["primary"] for c in summary["comparisons"])
    for c in summary["comparisons"]:
        assert c["paired_games"] == 2 and (c["p"] is None or 0 <= c["p"] <= 1)
    if name == "fig10":
        assert summary["strokes"]["paper"]["depth 0"]["k"] == 25
    if name == "greedy":
        assert "p_vs_half" in arms[0]


def test_fig6_structure(backend, tmp_path):
    options = StudyOptions(games=2, max_depth=2, cost=TINY)
    summary = run_study("fig6", options, tmp_path, LocalBackend, progress=False, backend=backend)
    assert set(summary["scenarios"]) == {"ignoring", "including"}
    for s in summary["scenarios"].values():
        assert s["states"] == 2
        assert sum(s["shot"]["patterns"].values()) == 2
        # every state puts between one and three decisions into the regions
        assert 2 <= sum(s["shot"]["venn"].values()) <= 6
        assert s["shot"]["patterns"]["all"] >= s["stroke"]["patterns"]["all"]
    assert (tmp_path / "fig6" / "fig6.png").exists()


def test_predictive_equals_minimax_below_depth_two(backend, tmp_path):
    """At depth 1 no human node is expanded: the two modes plan alike, and the paired arms
    play the very same games."""
    summary = run_study("modes", tiny(games=2), tmp_path, LocalBackend, progress=False, backend=backend)
    rows = read_checkpoint(tmp_path / "modes" / "checkpoint.jsonl")
    for i in range(2):
        a, b = rows[f"minimax/d1/{i}"], rows[f"predictive/d1/{i}"]
        assert {k: a[k] for k in ("winner", "strokes", "robot_successful")} == \
               {k: b[k] for k in ("winner", "strokes", "robot_successful")}
    assert summary["comparisons"][0]["paired_a_only"] == summary["comparisons"][0]["paired_b_only"] == 0


def test_modes_against_the_human_like_opponent(backend, tmp_path):
    """--opponent human-like: both modes play a HumanLike with the given truth, on the
    same racks; the default study is unchanged (its games keep their fingerprints)."""
    truth = HumanModel(gamma=0.2, fp=PocketProbabilityMap(0.3, 0.3))
    options = tiny(games=2, opponent="human-like", opponent_model=truth)
    arms = GAME_STUDIES["modes"].arms(options)
    assert [a.opponent for a in arms] == ["human-like", "human-like"]
    assert all(type(a.agents(backend)[1]).__name__ == "HumanLike" and a.truth == truth for a in arms)
    plain = {t.key: t.fingerprint for t in GAME_STUDIES["modes"].tasks(tiny(games=2))}
    assert all(plain[t.key] != t.fingerprint for t in GAME_STUDIES["modes"].tasks(options))
    summary = run_study("modes", options, tmp_path, LocalBackend, progress=False, backend=backend, plot=False)
    assert summary["complete"] and all(a["games"] == 2 for a in summary["arms"])
    assert summary["options"]["opponent"] == "human-like"
    with pytest.raises(ValueError, match="StudyOptions.opponent must be 'model-human' or a persona"):
        tiny(opponent="greedy")


def test_arms_filter_runs_only_the_named_arms(backend, tmp_path):
    """--arms: only those arms are played, on the very games of the whole study; the
    study's stated comparisons stay primary where both arms ran."""
    picked = ("without-repositioning/minimax", "without-repositioning/rational")
    part = run_study("fig7", tiny(arms=picked), tmp_path / "part", LocalBackend, progress=False, backend=backend,
                     plot=False)
    assert [a["name"] for a in part["arms"]] == list(picked)
    assert len(part["comparisons"]) == 1 and part["comparisons"][0]["primary"]
    rows = read_checkpoint(tmp_path / "part" / "fig7" / "checkpoint.jsonl")
    assert sorted({r["group"] for r in rows.values()}) == sorted(picked)
    whole = run_study("fig7", tiny(), tmp_path / "whole", LocalBackend, progress=False, backend=backend, plot=False)
    by_name = {a["name"]: a for a in whole["arms"]}
    for arm in part["arms"]:
        assert without_run(arm) == without_run(by_name[arm["name"]])
    with pytest.raises(ValueError, match="arms: fig7 has no arm 'nonsense'; its arms: without-repositioning/minimax"):
        GAME_STUDIES["fig7"].tasks(tiny(arms=("nonsense",)))
    with pytest.raises(ValueError, match="StudyOptions.arms must be a non-empty tuple"):
        tiny(arms="without-repositioning/minimax")
    # the rest of the study resumes onto the subset's rows: only the other arms' games are new
    rest = run_study("fig7", tiny(), tmp_path / "part", LocalBackend, progress=False, backend=backend, plot=False,
                     resume=True)
    assert rest["run"]["new_tasks"] == 2 * (len(rest["arms"]) - len(picked))
    assert without_run(rest) == without_run(whole) | {"code": rest["code"]}


def test_fig10_with_one_arm_has_no_stroke_test(backend, tmp_path):
    summary = run_study("fig10", tiny(arms=("d0",)), tmp_path, LocalBackend, progress=False, backend=backend,
                        plot=False)
    assert [a["name"] for a in summary["arms"]] == ["d0"] and summary["strokes"] is None


def test_planner_human_reaches_the_model_human_arms_only():
    fitted = HumanModel(gamma=0.3, fp=PocketProbabilityMap(0.5, 0.4))
    options = tiny(planner_human=fitted)
    for name in ("fig7", "fig8", "modes", "fig10"):
        assert all(a.robot.human == fitted for a in GAME_STUDIES[name].arms(options))
    greedy = {a.name: a for a in GAME_STUDIES["greedy"].arms(options)}
    assert greedy["planner-vs-human"].robot.human == fitted
    assert greedy["planner-vs-greedy"].robot.human != fitted  # the greedy opponent keeps its own model
    # the model is part of every game's fingerprint: a checkpoint never mixes two models
    plain = {t.key: t.fingerprint for t in GAME_STUDIES["fig7"].tasks(tiny())}
    assert all(plain[t.key] != t.fingerprint for t in GAME_STUDIES["fig7"].tasks(options))
    assert options.to_dict()["planner_human"]["fp"]["slope"] == 0.5


def test_fig7p_arms_differ_only_in_the_belief(backend):
    """fig7p: three arms against the named persona, with the reach and repositioning, in
    minimax mode; the feature arm believes the given fit, the geometric arm the given
    geometric fit (default: the feature fit without weaknesses), the truth arm the persona."""
    feature = persona_model("short-reach", HumanModel(gamma=0.3))
    geometric = HumanModel(gamma=0.3, fp=PocketProbabilityMap(0.5, 0.4))
    options = tiny(opponent="short-reach", planner_human=feature, geometric_human=geometric)
    arms = GAME_STUDIES["fig7p"].arms(options)
    assert [a.name for a in arms] == ["short-reach/feature", "short-reach/geometric", "short-reach/truth"]
    assert [a.robot.human for a in arms] == [feature, geometric, persona_model("short-reach")]
    assert {(a.opponent, a.robot.opponent_mode, a.robot.kinematic_mode.value) for a in arms} == \
        {("short-reach", "minimax", "with-repositioning")}
    opponent = arms[0].agents(backend)[1]
    assert type(opponent).__name__ == "HumanLike" and opponent.model == persona_model("short-reach")
    assert GAME_STUDIES["fig7p"].primary(arms) == [(arms[0].name, arms[1].name), (arms[2].name, arms[1].name)]
    plain = GAME_STUDIES["fig7p"].arms(tiny(planner_human=feature))
    assert plain[0].opponent == "rail-shy" and plain[1].robot.human == replace(feature, weaknesses=())
    assert options.to_dict()["geometric_human"]["fp"]["slope"] == 0.5
    with pytest.raises(ValueError, match="StudyOptions.geometric_human must be a HumanModel"):
        tiny(geometric_human="flat")


def test_fig7p_comparisons_name_the_persona(backend, tmp_path):
    summary = run_study("fig7p", tiny(games=2, opponent="cut-weak"), tmp_path, LocalBackend, progress=False,
                        backend=backend, plot=False)
    assert summary["complete"] and [a["opponent"] for a in summary["arms"]] == ["cut-weak"] * 3
    assert {c["persona"] for c in summary["comparisons"]} == {"cut-weak"}
    assert [(c["a"], c["b"]) for c in summary["comparisons"] if c["primary"]] == \
        [("cut-weak/feature", "cut-weak/geometric"), ("cut-weak/truth", "cut-weak/geometric")]


# -- checkpoints ---------------------------------------------------------------------------


def test_stopped_study_resumes_to_the_uninterrupted_result(backend, tmp_path):
    options = tiny(games=2)
    whole = run_study("greedy", options, tmp_path / "whole", LocalBackend, progress=False, backend=backend,
                      plot=False)
    part = run_study("greedy", options, tmp_path / "split", LocalBackend, progress=False, backend=backend,
                     stop_after=4, plot=False)
    assert not part["complete"] and part["tasks"]["finished"] == 4
    with pytest.raises(ValueError, match="--resume"):
        run_study("greedy", options, tmp_path / "split", LocalBackend, progress=False, backend=backend)
    done = run_study("greedy", options, tmp_path / "split", LocalBackend, progress=False, backend=backend,
                     resume=True, plot=False)
    assert done["run"]["new_tasks"] == 2
    assert without_run(done) == without_run(whole)
    # processes give the same result too
    pooled = run_study("greedy", options, tmp_path / "pool", LocalBackend, jobs=2, progress=False, plot=False)
    assert without_run(pooled) == without_run(whole)


class _Square:
    def __init__(self, x: int) -> None:
        self.x = x

    def __repr__(self) -> str:
        return f"_Square({self.x})"

    def run(self, backend) -> dict:
        return {"value": self.x * self.x}


class _Flaky(_Square):
    """Raises until the file ``fixed`` exists (a bug, then its fix)."""

    def __init__(self, x: int, fixed: Path) -> None:
        super().__init__(x)
        self.fixed = fixed

    def __repr__(self) -> str:
        return f"_Flaky({self.x})"

    def run(self, backend) -> dict:
        if not self.fixed.exists():
            raise ValueError(f"bug at {self.x}")
        return super().run(backend)


def test_failed_task_is_recorded_reported_and_retried(tmp_path):
    path, fixed = tmp_path / "c.jsonl", tmp_path / "fixed"
    tasks = [Task("t/0", "t", 0, _Square(0)), Task("t/1", "t", 1, _Flaky(1, fixed)), Task("t/2", "t", 2, _Square(2))]
    first = run_tasks(tasks, path, LocalBackend, progress=False)
    assert not first.complete and sorted(first.rows) == ["t/0", "t/2"]
    assert first.errors == {"t/1": "ValueError: bug at 1"}
    fixed.touch()
    second = run_tasks(tasks, path, LocalBackend, progress=False)
    assert second.new == 1 and second.complete and not second.errors
    assert second.rows["t/1"]["value"] == 1


def test_cut_off_line_is_dropped_and_changed_config_refused(tmp_path):
    path = tmp_path / "c.jsonl"
    tasks = [Task(f"t/{i}", "t", i, _Square(i)) for i in range(4)]
    run_tasks(tasks[:2], path, LocalBackend, progress=False)
    with path.open("a") as f:
        f.write('{"key": "t/2", "val')  # a kill in the middle of a write
    report = run_tasks(tasks, path, LocalBackend, progress=False)
    assert report.new == 2 and report.complete
    assert [r["value"] for r in report.rows.values()] == [0, 1, 4, 9]
    assert len(path.read_text().splitlines()) == 4
    with pytest.raises(ValueError, match="another configuration"):
        run_tasks([Task("t/1", "t", 1, _Square(5))], path, LocalBackend, progress=False)


def test_rows_of_other_code_are_refused(tmp_path):
    """A row carries the stamp of the physics/planner sources it was played with; resuming
    with other code (or onto rows without a stamp) is an error, not a silent mix."""
    path = tmp_path / "c.jsonl"
    tasks = [Task(f"t/{i}", "t", i, _Square(i)) for i in range(3)]
    run_tasks(tasks[:2], path, LocalBackend, progress=False, code="aaaa")
    assert {r["code"] for r in read_checkpoint(path).values()} == {"aaaa"}
    assert run_tasks(tasks, path, LocalBackend, progress=False, code="aaaa").new == 1
    with pytest.raises(ValueError, match=r"row 't/0' was made with other code \(physics/planner sources aaaa ≠ bbbb\)"):
        run_tasks(tasks, path, LocalBackend, progress=False, code="bbbb")
    unstamped = tmp_path / "old.jsonl"
    run_tasks(tasks[:1], unstamped, LocalBackend, progress=False)
    with pytest.raises(ValueError, match="other code"):
        run_tasks(tasks, unstamped, LocalBackend, progress=False, code="aaaa")


def test_code_stamp_follows_the_sources(tmp_path):
    for package in ("physics", "planner"):
        (tmp_path / package).mkdir()
        (tmp_path / package / "a.py").write_text("x = 1\n")
    first = code_stamp(tmp_path)
    (tmp_path / "planner" / "README.md").write_text("not code")
    assert code_stamp(tmp_path) == first
    (tmp_path / "physics" / "a.py").write_text("x = 2\n")
    second = code_stamp(tmp_path)
    assert second != first
    (tmp_path / "planner" / "search").mkdir()  # the planner's subpackages are code the games run …
    (tmp_path / "planner" / "search" / "b.py").write_text("y = 1\n")
    third = code_stamp(tmp_path)
    assert third != second
    (tmp_path / "planner" / "search" / "breaks.json").write_text("{}")  # … and so is its data …
    fourth = code_stamp(tmp_path)
    assert fourth != third
    third = fourth
    (tmp_path / "planner" / "experiments").mkdir()  # … its studies' bookkeeping is not
    (tmp_path / "planner" / "experiments" / "c.py").write_text("z = 1\n")
    assert code_stamp(tmp_path) == third
    assert code_stamp() == code_stamp(ROOT)


@pytest.mark.slow
def test_killed_cli_study_resumes(tmp_path):
    """A real ``robopool experiment`` killed (SIGKILL) after its first games continues with
    --resume to the summary of an uninterrupted run."""
    args = [sys.executable, "-m", "services.cli", "experiment", "greedy", "--games", "4", "--samples", "2",
            "--candidates", "2", "--intensities", "1", "--safeties", "1", "--placements", "1", "--node-budget", "0",
            "--no-plot"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run([*args, "--out", str(tmp_path / "whole")], cwd=ROOT, env=env, check=True, capture_output=True)
    checkpoint = tmp_path / "killed" / "greedy" / "checkpoint.jsonl"
    proc = subprocess.Popen([*args, "--out", str(tmp_path / "killed")], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and proc.poll() is None:
            if checkpoint.exists() and len(checkpoint.read_bytes().splitlines()) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the study finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    left = len(read_checkpoint(checkpoint))
    assert 2 <= left < 12
    subprocess.run([*args, "--out", str(tmp_path / "killed"), "--resume"], cwd=ROOT, env=env, check=True,
                   capture_output=True)
    whole = json.loads((tmp_path / "whole" / "greedy" / "summary.json").read_text())
    resumed = json.loads((tmp_path / "killed" / "greedy" / "summary.json").read_text())
    strip = lambda s: {k: v for k, v in without_run(s).items() if k != "provenance"}
    assert strip(resumed) == strip(whole)
    argv = resumed["provenance"]["argv"]  # the command as typed, no folder of this machine's repository
    assert argv[:3] == ["robopool", "experiment", "greedy"] and not any(str(ROOT) in a for a in argv)


def test_every_study_is_registered():
    assert sorted(STUDIES) == ["fig10", "fig6", "fig7", "fig7h", "fig7p", "fig8", "greedy", "modes"]
