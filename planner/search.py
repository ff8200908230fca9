"""The planner: depth-n expectiminimax over the eight-ball MDP (SPEC §8; paper §II-B, §V).

A tree of game states expanded by simulation, one level at a time: every node of a level
proposes its candidate strokes (``actions``), each candidate is executed K times with the
mover's Gaussian noise (9), and the whole level goes to the ``SimulationBackend`` as one
batch.  Depth n means n simulated levels; the states they reach are leaves valued by
(24)/(25) without further simulation: V = max Ps · Rn on the robot's turn, −max Ph · Rn on
the human's (Rn = 1, or w when the only target is the 8).  Backward induction (26)/(27):
Q(S, a) = mean over samples of R + γ V(S'), γr after robot strokes and γh after human
strokes, R = Rη + Rυ (21)–(23); V = max over robot actions and, at human nodes, by the
opponent mode:

- ``minimax`` — the paper: the human minimises, human leaves use Ph = fp(κh);
- ``predictive`` — the human plays the stroke the human model predicts (SPEC §7);
- ``rational`` — the paper's "without human model": the human minimises and is judged by
  Ps (11) with the human's σθ instead of Ph.

Determinism: the noise of candidate a at the node reached by ``path`` (pairs of action and
sample indices from the root) comes from a Philox stream keyed by (seed, path, a): the same
plan whatever the batching or the backend.

Anytime: with ``time_budget`` the planner deepens iteratively (depth 0, 1, … up to
``depth``), does not start a depth when less time is left than the previous depth took
(a deeper tree costs more), abandons one that overruns the budget, and returns the
deepest completed plan.  Depth 0 always completes.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from physics import CUE, DEFAULT_PARAMS, EIGHT, BatchResult, Params, Stroke, break_stroke

from .actions import (
    KIND_POT,
    Actions,
    Judge,
    best_placements,
    best_probability,
    placement_spots,
    pot_actions,
    safety_actions,
)
from .human_model import HumanModel, choice_terms
from .kinematics import DEFAULT_PROFILE, KinematicMode, RobotProfile, reposition
from .players import ROBOT_DEFAULT, PlayerSkill, noisy_strokes
from .rules import (
    GameState,
    foul_without_shot,
    judge_batch,
    next_state,
    place_cue_ball,
    target_masks,
)
from .shot_grid import GridGeometry

OPPONENT_MODES = ("minimax", "predictive", "rational")
LEAF_BACKOFF = (0.25,)  # m: ball-in-hand spots tried at the leaves (one per target ball)
MAX_BATCH = 1 << 18  # strokes per backend call (results do not depend on it)


@dataclass(frozen=True)
class PlanConfig:
    """Everything a plan depends on (SPEC §8, §9 defaults).

    depth: simulated levels (0 = judge the root's shots by Ps alone).
    candidates: pots kept per node; intensities: factors of each pot's default impulse;
    samples: K noisy executions per (candidate, intensity), raised at a node with few
    candidates to about ``node_budget`` // candidates (0: never raised); safeties: own balls offered
    as legal-contact strokes (two impulses each); placements: ball-in-hand spots tried.
    With the defaults a node costs (8 × 3 + 2 × 2) × 11 ≈ 300 simulations.
    root_simulated_aad: the root's pots aimed and judged by the simulated AAD.
    """

    depth: int = 1
    opponent_mode: str = "minimax"
    kinematic_mode: KinematicMode = KinematicMode.WITHOUT_REPOSITIONING
    seed: int = 0
    time_budget: float | None = None
    w: float = 4.0
    candidates: int = 8
    intensities: tuple[float, ...] = (0.8, 1.0, 1.3)
    samples: int = 11
    node_budget: int = 300
    safeties: int = 2
    placements: int = 3
    suggestions: int = 8
    root_simulated_aad: bool = True
    robot: PlayerSkill = ROBOT_DEFAULT
    human: HumanModel = field(default_factory=HumanModel)
    profile: RobotProfile = DEFAULT_PROFILE
    params: Params = DEFAULT_PARAMS
    max_batch: int = MAX_BATCH

    def __post_init__(self) -> None:
        if not (isinstance(self.depth, int) and 0 <= self.depth <= 4):
            raise ValueError(f"PlanConfig.depth must be an integer in 0..4, got {self.depth!r}")
        if self.opponent_mode not in OPPONENT_MODES:
            raise ValueError(f"PlanConfig.opponent_mode must be one of {OPPONENT_MODES}, got {self.opponent_mode!r}")
        try:
            object.__setattr__(self, "kinematic_mode", KinematicMode(self.kinematic_mode))
        except ValueError:
            modes = [m.value for m in KinematicMode]
            raise ValueError(f"PlanConfig.kinematic_mode must be one of {modes}, got {self.kinematic_mode!r}") from None
        if self.time_budget is not None and not (math.isfinite(self.time_budget) and self.time_budget > 0):
            raise ValueError(f"PlanConfig.time_budget must be a positive number of seconds, got {self.time_budget!r}")
        if not (math.isfinite(self.w) and self.w >= 0):
            raise ValueError(f"PlanConfig.w must be a finite number ≥ 0, got {self.w!r}")
        for name, low in (("candidates", 1), ("samples", 1), ("node_budget", 0), ("safeties", 0), ("placements", 1),
                          ("suggestions", 1), ("max_batch", 1)):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= low):
                raise ValueError(f"PlanConfig.{name} must be an integer ≥ {low}, got {value!r}")
        if not self.intensities or not all(math.isfinite(f) and f > 0 for f in self.intensities):
            raise ValueError(f"PlanConfig.intensities must be positive factors, got {self.intensities!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"PlanConfig.seed must be an integer ≥ 0, got {self.seed!r}")

    @property
    def constrained(self) -> bool:
        """The planner restricts the robot to the angles it can reach."""
        return self.kinematic_mode in (KinematicMode.WITHOUT_REPOSITIONING, KinematicMode.WITH_REPOSITIONING)


@dataclass(frozen=True)
class Suggestion:
    """One root action: the stroke, its Q, its pot probability and intent."""

    stroke: Stroke
    q: float
    ps: float
    ball: int | None
    pocket: int | None
    kind: str  # "pot", "safety", "break", "foul"
    placement: tuple[float, float] | None = None

    def to_dict(self) -> dict:
        s = self.stroke
        return {
            "stroke": {"angle": s.angle, "impulse": s.impulse, "side": s.side, "top": s.top},
            "q": self.q, "ps": self.ps, "ball": self.ball, "pocket": self.pocket, "kind": self.kind,
            "placement": None if self.placement is None else list(self.placement),
        }


@dataclass(frozen=True)
class TreeStats:
    nodes: int
    simulations: int
    batches: int
    seconds: float
    depth: int  # the deepest completed search

    def to_dict(self) -> dict:
        return {"nodes": self.nodes, "simulations": self.simulations, "batches": self.batches,
                "seconds": self.seconds, "depth": self.depth}


@dataclass(frozen=True)
class PlanResult:
    """The chosen root action (``suggestions[0]``) and the runners-up, best first.

    ``foul``: the robot has no reachable stroke (``without-repositioning``): no stroke to
    play, the turn is lost.  ``repositioned``: where ``with-repositioning`` moved the cue
    ball before the stroke.
    """

    suggestions: tuple[Suggestion, ...]
    stats: TreeStats
    player: int
    foul: bool = False
    repositioned: tuple[float, float] | None = None

    @property
    def best(self) -> Suggestion:
        return self.suggestions[0]

    @property
    def stroke(self) -> Stroke:
        return self.best.stroke

    @property
    def q(self) -> float:
        return self.best.q

    @property
    def ps(self) -> float:
        return self.best.ps

    @property
    def ball(self) -> int | None:
        return self.best.ball

    @property
    def pocket(self) -> int | None:
        return self.best.pocket

    @property
    def placement(self) -> tuple[float, float] | None:
        return self.best.placement

    def to_dict(self) -> dict:
        return {
            "player": self.player, "foul": self.foul,
            "repositioned": None if self.repositioned is None else list(self.repositioned),
            "best": self.best.to_dict(), "suggestions": [s.to_dict() for s in self.suggestions],
            "stats": self.stats.to_dict(),
        }


class _Deadline(Exception):
    pass


@dataclass(eq=False)
class _Node:
    game: GameState
    path: tuple[int, ...]
    robot_turn: bool
    stances: list[GameState] = field(default_factory=list)
    placements: list[tuple[float, float] | None] = field(default_factory=list)
    actions: Actions = field(default_factory=Actions.empty)
    rows: np.ndarray | None = None  # level rows, (n_actions, K)
    predicted: int | None = None  # predictive mode: the human's predicted action
    forced: float | None = None  # value of a node without a stroke (robot cannot reach)
    repositioned: tuple[float, float] | None = None
    value: float = 0.0
    q: np.ndarray | None = None
    reward: np.ndarray | None = None  # (n_actions, K) R of each sample
    child_values: np.ndarray | None = None  # (n_actions, K) V of each sample's state
    children: list[_Node] | None = None  # row order: action-major, sample-minor


class _Planner:
    def __init__(self, game: GameState, config: PlanConfig, backend, deadline: float | None) -> None:
        self.root_game = game
        self.cfg = config
        self.backend = backend
        self.deadline = deadline
        self.robot = game.to_move
        p = config.params
        self.table = game.board
        self.geom = GridGeometry.build(self.table, p, config.profile)
        self.robot_judge = Judge("robot", config.robot, constrained=config.constrained, profile=config.profile)
        if config.opponent_mode == "rational":
            self.human_judge = Judge("rational", config.human.skill)
        else:
            self.human_judge = Judge("human", config.human.skill, config.human)
        self.simulations = 0
        self.batches = 0
        self.nodes = 0

    # -- node expansion -------------------------------------------------------------------

    def _check_time(self) -> None:
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise _Deadline

    def _judge(self, robot_turn: bool) -> Judge:
        return self.robot_judge if robot_turn else self.human_judge

    def _skill(self, robot_turn: bool) -> PlayerSkill:
        return self.cfg.robot if robot_turn else self.cfg.human.skill

    def _stance_actions(self, game: GameState, judge: Judge, root: bool) -> Actions:
        cfg = self.cfg
        mask = game.target_mask()
        pots = pot_actions(
            self.table, game.table, mask, judge, cfg.candidates, cfg.intensities, cfg.params,
            simulated=root and cfg.root_simulated_aad,
        )
        safe = safety_actions(self.table, game.table, mask, judge, cfg.safeties, cfg.params)
        return Actions.concat([pots, safe])

    def _prepare(self, node: _Node, root: bool) -> None:
        """Fill the node's stances and candidate actions."""
        self.nodes += 1
        game = node.game
        judge = self._judge(node.robot_turn)
        cfg = self.cfg
        if game.ball_in_hand:
            spots = best_placements(self.table, game.table, game.target_mask(), judge, self.geom, cfg.placements, cfg.params)
            if len(spots) == 0:
                spots = np.array([_fallback_spot(game, judge, cfg)])
            stances = [place_cue_ball(game, (float(x), float(y)), cfg.params) for x, y in spots]
            placements = [(float(x), float(y)) for x, y in spots]
        else:
            stances, placements = [game], [None]
        actions = self._actions(stances, judge, root)
        if (not len(actions) and judge.constrained and not game.ball_in_hand
                and cfg.kinematic_mode == KinematicMode.WITH_REPOSITIONING):
            xy = reposition(self.table, game.table, None, cfg.profile, cfg.params)
            node.repositioned = (float(xy[0]), float(xy[1]))
            stances = [game.replace(table=game.table.with_ball(CUE, xy))]
            actions = self._actions(stances, judge, root)
        node.stances, node.placements, node.actions = stances, placements, actions
        self.simulations += actions.simulations
        if len(actions) == 0:
            node.forced = self._foul_value(game)

    def _actions(self, stances: list[GameState], judge: Judge, root: bool) -> Actions:
        return Actions.concat([self._stance_actions(g, judge, root).with_stance(i) for i, g in enumerate(stances)])

    def _foul_value(self, game: GameState) -> float:
        """γ V of the turn lost without a stroke, the next state valued as a leaf."""
        after, _ = foul_without_shot(game)
        if after.over:
            return 0.0
        v = self._leaf_values(
            after.table.positions[None], np.array([after.groups], np.int8), np.array([after.to_move]),
            np.array([False]), np.array([True]),
        )
        return self._gamma(self._robot_player(game)) * float(v[0])

    def _robot_player(self, game: GameState) -> bool:
        return game.to_move == self.robot

    def _gamma(self, robot_turn: bool) -> float:
        return self.cfg.robot.gamma if robot_turn else self.cfg.human.gamma

    def _samples(self, n_actions: int) -> int:
        """K at a node of n_actions: ``samples``, raised so the node gets about
        ``node_budget`` simulations when it has few actions."""
        return max(self.cfg.samples, self.cfg.node_budget // max(n_actions, 1))

    def _noise(self, path: tuple[int, ...], rows: int) -> np.ndarray:
        """Standard normals (rows, 4) of the node at ``path``: a Philox stream keyed by
        (seed, path), read in (candidate, sample) order."""
        ss = np.random.SeedSequence(self.cfg.seed, spawn_key=path)
        return np.random.Generator(np.random.Philox(ss)).standard_normal((rows, 4))

    def _run(self, starts: np.ndarray, start_index: np.ndarray, strokes: np.ndarray) -> BatchResult:
        parts = []
        step = self.cfg.max_batch
        for lo in range(0, len(strokes), step):
            self._check_time()
            parts.append(self.backend.run(self.table, self.cfg.params, starts, start_index[lo:lo + step],
                                          strokes[lo:lo + step]))
            self.batches += 1
        self.simulations += len(strokes)
        return BatchResult.concat(parts)

    # -- one level ------------------------------------------------------------------------

    def expand(self, nodes: list[_Node], last: bool) -> list[_Node]:
        """Simulate every candidate of ``nodes``; fill their rewards and, on the last level,
        their leaf values; return the child nodes otherwise."""
        starts, index, strokes = [], [], []
        n_start = 0
        live = [n for n in nodes if n.forced is None and len(n.actions)]
        for node in live:
            self._check_time()
            skill = self._skill(node.robot_turn)
            acts = node.actions
            K = self._samples(len(acts))
            planned = np.repeat(acts.strokes, K, axis=0)
            executed = noisy_strokes(planned, skill, self._noise(node.path, len(acts) * K))
            base = sum(len(i) for i in index)
            node.rows = (base + np.arange(len(acts) * K)).reshape(len(acts), K)
            starts.extend(g.table.positions for g in node.stances)
            index.append(n_start + np.repeat(acts.stance, K))
            strokes.append(executed)
            n_start += len(node.stances)
        if not live:
            return []
        batch = self._run(np.stack(starts), np.concatenate(index), np.concatenate(strokes))
        n_rows = len(batch)
        reward = np.zeros(n_rows)
        over = np.zeros(n_rows, bool)
        mover = np.zeros(n_rows, np.int64)
        groups = np.zeros((n_rows, 2), np.int8)
        bih = np.zeros(n_rows, bool)
        children: list[_Node] = []
        r = self.robot
        w = self.cfg.w
        for node in live:
            K = node.rows.shape[1]
            kids: list[_Node | None] = [None] * node.rows.size
            for s, stance in enumerate(node.stances):
                acts_s = np.flatnonzero(node.actions.stance == s)
                rows = node.rows[acts_s].ravel()
                sub = batch.take(rows)
                j = judge_batch(stance, sub)
                pbg = j.pocketed_by_group.astype(np.float64)
                reward[rows] = pbg[:, r] - pbg[:, 1 - r] + w * ((j.winner == r).astype(float) - (j.winner == 1 - r))
                over[rows] = j.over
                me = stance.to_move
                mover[rows] = np.where(j.keeps_turn, me, 1 - me)
                groups[rows] = j.groups
                bih[rows] = j.ball_in_hand_next
                if not last:
                    for k in range(len(rows)):
                        a, sample = int(acts_s[k // K]), k % K
                        child = next_state(stance, sub, j, k, self.cfg.params)
                        kids[a * K + sample] = _Node(child, (*node.path, a, sample), child.to_move == r)
            node.reward = reward[node.rows]
            if not last:
                node.children = kids
                children.extend(kids)
        if last:
            values = np.zeros(n_rows)
            live_rows = ~over
            values[live_rows] = self._leaf_values(
                batch.final_positions[live_rows], groups[live_rows], mover[live_rows], bih[live_rows],
                np.zeros(int(live_rows.sum()), bool),
            )
            for node in live:
                node.child_values = values[node.rows]
        self._after_expand(live, batch)
        return children

    def _after_expand(self, live: list[_Node], batch: BatchResult) -> None:
        """Predictive mode: the human's predicted stroke at each human node (SPEC §7)."""
        if self.cfg.opponent_mode != "predictive":
            return
        mid = min(range(len(self.cfg.intensities)), key=lambda i: abs(self.cfg.intensities[i] - 1.0))
        m = len(self.cfg.intensities)
        for node in live:
            if node.robot_turn:
                continue
            acts = node.actions
            pots = np.flatnonzero((acts.kind == KIND_POT) & (acts.stance == 0))
            pots = pots[(np.arange(len(pots)) % m) == mid]
            if len(pots) == 0:
                continue
            terms = choice_terms(node.stances[0], acts.strokes[pots], acts.prob[pots], self.cfg.human,
                                 self.backend, self.geom, self.cfg.params)
            self.simulations += len(pots)
            node.predicted = int(pots[terms.choose(self.cfg.human.gamma)])

    # -- leaves (24)/(25) -----------------------------------------------------------------

    def _leaf_values(self, positions, groups, mover, bih, force_bih) -> np.ndarray:
        """V of non-terminal leaf states: ±(best pot probability) · Rn."""
        n = len(positions)
        out = np.zeros(n)
        if n == 0:
            return out
        masks = target_masks(positions, groups.astype(np.int64), mover)
        rn = np.where(masks == np.int64(1 << EIGHT), self.cfg.w, 1.0)
        robot_turn = mover == self.robot
        hand = bih | force_bih | np.isnan(positions[:, CUE, 0])
        best = np.zeros(n)
        for turn in (True, False):
            judge = self._judge(turn)
            sel = np.flatnonzero((robot_turn == turn) & ~hand)
            best[sel] = best_probability(judge, self.geom, positions[sel], masks[sel])
            sel = np.flatnonzero((robot_turn == turn) & hand)
            if len(sel):
                owner, spots = placement_spots(self.table, positions[sel], masks[sel], self.cfg.params,
                                               LEAF_BACKOFF, nearest_pocket=True)
                trial = positions[sel][owner].copy()
                trial[:, CUE] = spots
                p = best_probability(judge, self.geom, trial, masks[sel][owner])
                np.maximum.at(best, sel[owner], p)
        sign = np.where(robot_turn, 1.0, -1.0)
        return sign * best * rn

    # -- backward induction (26)/(27) -----------------------------------------------------

    def backup(self, node: _Node) -> float:
        if node.forced is not None:
            node.value = node.forced
            return node.value
        if len(node.actions) == 0:
            node.value = 0.0
            return 0.0
        gamma = self._gamma(node.robot_turn)
        node.q = (node.reward + gamma * node.child_values).mean(axis=1)
        if node.robot_turn:
            node.value = float(node.q.max())
        elif node.predicted is not None:
            node.value = float(node.q[node.predicted])
        else:
            node.value = float(node.q.min())
        return node.value

    def depth0(self, root: _Node) -> None:
        """No simulation: Q = Ps · Rn of each root shot (24)."""
        acts = root.actions
        rn = np.where(acts.ball == EIGHT, self.cfg.w, 1.0)
        root.q = np.where(acts.kind == KIND_POT, acts.prob * rn, 0.0)

    def search(self, depth: int) -> _Node:
        root = _Node(self.root_game, (), True)
        self._prepare(root, root=True)
        if root.forced is not None or depth == 0:
            if root.forced is None:
                self.depth0(root)
            return root
        level = [root]
        for d in range(depth):
            last = d == depth - 1
            children = self.expand(level, last)
            if last:
                break
            level = []
            for kid in children:
                if not kid.game.over:
                    self._check_time()
                    self._prepare(kid, root=False)
                    level.append(kid)
            if not level:
                break
        self._backup_tree(root)
        return root

    def _backup_tree(self, node: _Node) -> float:
        if node.children is not None:
            vals = np.array([0.0 if k.game.over else self._backup_tree(k) for k in node.children])
            node.child_values = vals.reshape(node.rows.shape)
        return self.backup(node)


def _fallback_spot(game: GameState, judge: Judge, cfg: PlanConfig) -> tuple[float, float]:
    """A legal ball-in-hand spot when no straight-in spot is free: the nearest to the head
    spot the player can play from."""
    table = game.board
    head = (table.length / 4.0, table.width / 2.0)
    state = game.table.with_ball(CUE, head)
    return reposition(table, state, None, cfg.profile, cfg.params)


def _result(planner: _Planner, root: _Node, depth: int, started: float) -> PlanResult:
    cfg = planner.cfg
    stats = TreeStats(planner.nodes, planner.simulations, planner.batches, time.perf_counter() - started, depth)
    if root.forced is not None:
        foul = Suggestion(Stroke(0.0, cfg.robot.p_min), root.forced, 0.0, None, None, "foul")
        return PlanResult((foul,), stats, planner.robot, foul=True)
    acts = root.actions
    order = np.argsort(-root.q, kind="stable")[: cfg.suggestions]
    out = []
    for a in order:
        s = acts.strokes[a]
        pot = acts.kind[a] == KIND_POT
        out.append(Suggestion(
            stroke=Stroke(float(s[0]), float(s[1]), float(s[2]), float(s[3])),
            q=float(root.q[a]), ps=float(acts.prob[a]),
            ball=int(acts.ball[a]) if pot else None, pocket=int(acts.pocket[a]) if pot else None,
            kind="pot" if pot else "safety", placement=root.placements[int(acts.stance[a])],
        ))
    return PlanResult(tuple(out), stats, planner.robot, repositioned=root.repositioned)


def plan(game: GameState, config: PlanConfig, backend) -> PlanResult:
    """The stroke for the player to move (the robot), SPEC §8."""
    if game.over:
        raise ValueError("plan: the game is over")
    started = time.perf_counter()
    if game.is_break:
        stroke = break_stroke(game.board, game.table, config.params)
        best = Suggestion(stroke, 0.0, 0.0, None, None, "break")
        return PlanResult((best,), TreeStats(0, 0, 0, time.perf_counter() - started, 0), game.to_move)
    if config.time_budget is None:
        planner = _Planner(game, config, backend, None)
        return _result(planner, planner.search(config.depth), config.depth, started)
    deadline = started + config.time_budget
    done: PlanResult | None = None
    last = 0.0  # seconds the previous depth took
    for depth in range(config.depth + 1):
        began = time.perf_counter()
        if done is not None and began + last > deadline:
            break  # a deeper search costs more than the last one: it cannot fit
        planner = _Planner(game, config, backend, deadline if done is not None else None)
        try:
            root = planner.search(depth)
        except _Deadline:
            break
        done = _result(planner, root, depth, started)
        last = time.perf_counter() - began
    return done


__all__ = ["OPPONENT_MODES", "PlanConfig", "PlanResult", "Suggestion", "TreeStats", "plan"]
