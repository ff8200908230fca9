"""K eight-ball episodes stepped together: the agent's K strokes go through one
``physics.simulate_batch`` call, then the opponents' turns are played (each round of
opponent strokes again one batch) until it is the agent's turn or the game is over.

The single environment is K = 1 of the same code, so one environment and the vectorised
form play identical games for identical seeds.

Execution is ``planner.game.runner.execute``'s: ball-in-hand placement, the player's
reach (``runner.reach``: an unreachable stroke is a foul; ``with-repositioning`` moves the cue ball),
Gaussian noise of the player's skill (9), physics, the rules.  Rewards per SPEC §8 from
the agent's side, summed over its stroke and the opponent's strokes that follow:
+1 per ball of the agent's group pocketed, −1 per ball of the opponent's group, ±w for
a win / loss (21)–(23); with ``reward="win"`` only ±1 for a win / loss.  A draw by the
stroke cap truncates the episode; a win or loss terminates it.

An episode starts at the agent's first turn.  The opponent's strokes before it (its break,
and a run from there) are played at reset: their reward (``opening_reward`` in the reset
info) is added to the first step's, so an episode's return is the whole game's.  A rack
the opponent finishes before the agent moves (a break and run, or the stroke cap) has no
episode: reset draws the next rack and counts it (``racks_skipped``, ``racks_skipped_lost``:
those the opponent won; an evaluation counts them as losses), and gives up after
``MAX_SKIPPED`` in a row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics import DEFAULT_PARAMS, Params, Table, simulate_batch
from planner.agents import Greedy, ModelHuman, RandomLegal, RobotPlanner, persona
from planner.game.agent import Action, Agent
from planner.game.rules import Foul, Verdict, apply_shot, foul_without_shot
from planner.game.runner import reach
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill, noisy_strokes
from planner.game.state import GameState, RulesConfig, new_game, place_cue_ball
from planner.gym.spaces import decode
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS
from planner.robot.reach import DEFAULT_PROFILE, KinematicMode, RobotProfile
from planner.search import PlanConfig
from planner.simulation import LocalBackend, SimulationBackend

OPPONENTS = ("model-human", *PERSONAS, "greedy", "random", "planner")
REWARDS = ("spec", "win")
SEED_BOUND = 2**31
MAX_SKIPPED = 100  # racks in a row the opponent may finish before the agent moves


@dataclass(frozen=True)
class Player:
    """The agent as the executor sees it: its noise and its reach."""

    skill: PlayerSkill
    reach: KinematicMode | None
    name: str = "agent"


def make_opponent(opponent: str | Agent, backend: SimulationBackend, params: Params = DEFAULT_PARAMS) -> Agent:
    """An opponent by name (``OPPONENTS``) or any robopool Agent as given.

    ``model-human``: the simulated human (``ModelHuman`` with the default ``HumanModel``);
    ``human-like``: the studies' opponent (``HumanLike``: it pots with its fp(κh)), and the
    other personas (``planner.human.personas``: rail-shy, short-reach, cut-weak, never-safe); ``greedy``; ``random`` (``RandomLegal``); ``planner``: the planner at depth 1 without
    reach constraints."""
    if not isinstance(opponent, str):
        return opponent
    if opponent == "model-human":
        return ModelHuman(HumanModel(), backend, params)
    if opponent in PERSONAS:
        return persona(opponent, backend, params)
    if opponent == "greedy":
        return Greedy(params=params)
    if opponent == "random":
        return RandomLegal(params=params)
    if opponent == "planner":
        return RobotPlanner(PlanConfig(depth=1, kinematic_mode=KinematicMode.WITHOUT_CONSTRAINTS, params=params),
                            backend, name="planner")
    raise ValueError(f"unknown opponent {opponent!r}; choose one of {OPPONENTS} or pass an Agent")


def play_strokes(games: list[GameState], actions: list[Action], players: list[Agent | Player],
                 normals: np.ndarray, profile: RobotProfile = DEFAULT_PROFILE,
                 params: Params = DEFAULT_PARAMS) -> list[tuple[GameState, Verdict]]:
    """Each game's player to move plays its action (placement, reach, noise from
    ``normals`` (K, 4) standard normal draws, physics, rules); the strokes that reach the
    table are simulated in one ``simulate_batch`` call.  All games share one table."""
    out: list[tuple[GameState, Verdict] | None] = [None] * len(games)
    starts, strokes, rows = [], [], []
    for k, (game, action, player) in enumerate(zip(games, actions, players, strict=True)):
        if game.ball_in_hand:
            if action.placement is None:
                raise ValueError(f"{player.name}: ball in hand but no placement given")
            game = place_cue_ball(game, action.placement, params)
        game, reachable, _ = reach(game, action, player.reach, profile, params)
        if action.stroke is None or not reachable:
            out[k] = foul_without_shot(game, Foul.UNREACHABLE)
            continue
        skill = action.skill or player.skill
        strokes.append(noisy_strokes(action.stroke.as_array()[None], skill, normals[k][None])[0])
        starts.append(game)
        rows.append(k)
    if rows:
        table = starts[0].table
        batch = simulate_batch(table, np.stack([g.balls.positions for g in starts]), np.stack(strokes), params,
                               start_index=np.arange(len(rows)))
        for i, k in enumerate(rows):
            out[k] = apply_shot(starts[i], batch.result(i), params)
    return out


def reward_of(verdict: Verdict, agent: int, w: float, reward: str) -> float:
    """The agent's reward for one stroke's verdict (either player's stroke)."""
    won = (verdict.winner == agent) - (verdict.winner == 1 - agent) if verdict.winner is not None else 0
    if reward == "win":
        return float(won)
    pots = verdict.pocketed_by_group
    return float(pots[agent] - pots[1 - agent] + w * won)


@dataclass
class Episode:
    """One game as an environment sees it: the state, its random stream and counts."""

    game: GameState
    rng: np.random.Generator
    number: int = 0  # strokes played
    opening: float = 0.0  # reward of the opponent's strokes before the agent's first, paid at its first step


class Episodes:
    """K episodes of the agent (player 0) against ``opponent``; see the module docstring."""

    def __init__(self, n: int, opponent: str | Agent = "model-human", table: str | Table = "8ft",
                 reach: str | KinematicMode | None = KinematicMode.WITHOUT_REPOSITIONING,
                 skill: PlayerSkill = ROBOT_DEFAULT, reward: str = "spec", w: float = 4.0,
                 rules: RulesConfig | None = None, profile: RobotProfile = DEFAULT_PROFILE,
                 params: Params = DEFAULT_PARAMS, backend: SimulationBackend | None = None) -> None:
        if n < 1:
            raise ValueError(f"need at least one episode, got {n}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        self.table = table if isinstance(table, Table) else Table.preset(table)
        self.player = Player(skill, None if reach is None else KinematicMode(reach))
        self.backend = backend if backend is not None else LocalBackend()
        self.opponent = make_opponent(opponent, self.backend, params)
        self.reward, self.w = reward, float(w)
        self.rules = rules if rules is not None else RulesConfig()
        self.profile, self.params = profile, params
        self.episodes: list[Episode | None] = [None] * n

    def reset(self, k: int, rng: np.random.Generator, breaker: int | None = None) -> dict:
        """Episode ``k`` anew from ``rng``: a rack, the breaker (random unless given), and
        the opponent's strokes until the agent is to move (racks it finishes first are
        skipped and counted: the module docstring).  Returns the info."""
        skipped = lost = 0
        while True:
            seed = int(rng.integers(SEED_BOUND))
            first = int(rng.integers(2)) if breaker is None else int(breaker)
            ep = Episode(new_game(self.table, seed, first, self.rules, self.params), rng)
            self.episodes[k] = ep
            opening, info = self._opponent_turns([k])
            if not ep.game.over:
                ep.opening = float(opening[0])
                return {"rack_seed": seed, "breaker": first, **info[0], "opening_reward": ep.opening,
                        "racks_skipped": skipped, "racks_skipped_lost": lost}
            skipped += 1
            lost += ep.game.winner == 1
            if skipped >= MAX_SKIPPED:
                self.episodes[k] = None
                raise RuntimeError(f"the opponent finished {skipped} racks in a row before the agent's first "
                                   f"stroke ({lost} won, the rest drawn at the stroke cap "
                                   f"{self.rules.stroke_cap}): no episode to start")

    def step(self, ks: list[int], actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """The agent's stroke in episodes ``ks`` (actions (len(ks), 6)), then the opponent's.
        Returns rewards, terminated, truncated (each (len(ks),)) and the infos."""
        eps = [self._live(k) for k in ks]
        acts = [decode(a, ep.game, self.player.skill, self.params) for a, ep in zip(actions, eps, strict=True)]
        normals = np.stack([ep.rng.standard_normal(4) for ep in eps]) if eps else np.zeros((0, 4))
        played = play_strokes([ep.game for ep in eps], acts, [self.player] * len(eps), normals, self.profile,
                              self.params)
        rewards = np.zeros(len(ks))
        fouls = np.zeros(len(ks), np.int64)
        for i, (ep, (game, verdict)) in enumerate(zip(eps, played, strict=True)):
            ep.game, ep.number = game, ep.number + 1
            rewards[i] = reward_of(verdict, 0, self.w, self.reward) + ep.opening
            ep.opening = 0.0
            fouls[i] = verdict.foul != Foul.NONE
        extra, infos = self._opponent_turns(ks)
        rewards += extra
        for i in range(len(ks)):
            infos[i]["foul"] = int(fouls[i])
        over = [self.episodes[k].game for k in ks]
        truncated = np.array([g.draw for g in over])
        terminated = np.array([g.winner is not None for g in over])
        return rewards, terminated, truncated, infos

    def _live(self, k: int) -> Episode:
        ep = self.episodes[k]
        if ep is None:
            raise RuntimeError("reset the environment before stepping it")
        if ep.game.over:
            raise RuntimeError("the episode is over: reset the environment")
        return ep

    def _opponent_turns(self, ks: list[int]) -> tuple[np.ndarray, list[dict]]:
        """Opponent strokes in rounds until each episode's agent is to move (or it is over)."""
        rewards = np.zeros(len(ks))
        counts = np.zeros(len(ks), np.int64)
        while True:
            due = [i for i, k in enumerate(ks) if not self.episodes[k].game.over and self.episodes[k].game.to_move == 1]
            if not due:
                break
            eps = [self.episodes[ks[i]] for i in due]
            acts = [self.opponent.act(ep.game, int(ep.rng.integers(SEED_BOUND))) for ep in eps]
            normals = np.stack([ep.rng.standard_normal(4) for ep in eps])
            played = play_strokes([ep.game for ep in eps], acts, [self.opponent] * len(eps), normals, self.profile,
                                  self.params)
            for i, ep, (game, verdict) in zip(due, eps, played, strict=True):
                ep.game, ep.number = game, ep.number + 1
                rewards[i] += reward_of(verdict, 0, self.w, self.reward)
                counts[i] += 1
        infos = [{"opponent_strokes": int(counts[i]), "strokes": self.episodes[k].number,
                  "winner": -1 if self.episodes[k].game.winner is None else self.episodes[k].game.winner}
                 for i, k in enumerate(ks)]
        return rewards, infos

    def game(self, k: int) -> GameState:
        """Episode ``k``'s game state now."""
        ep = self.episodes[k]
        if ep is None:
            raise RuntimeError("reset the environment first")
        return ep.game

