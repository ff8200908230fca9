"""A simulated table and robot on Zenoh (``robopool sim-robot``, GitHub issue 6): the whole
loop — camera, bridge, planner, robot — without hardware.

The game is ``planner.game.runner.play_game`` between two agents that live at the table:

- ``RemoteRobot`` shows the table to the camera and waits for the bridge's StrokeCommand
  that answers exactly that picture (``state_seq``); the game runner then executes it as the
  world does (``planner.game.runner.execute``: placement, the robot's reach in its kinematic mode,
  its execution noise, physics, rules);
- the model human (``planner.agents.ModelHuman``, SPEC §7) plays its turns with its noise,
  ``Watched`` by the camera: it shows the table before each of the human's strokes and
  reports the stroke itself with the table that follows.

``Camera`` publishes ``PerceptionState`` messages (seq from 0, a new stream per run), and
``GameOver`` once the game ends.  It also reports each human stroke it saw
(``services.observations.StrokeWatcher``) on the observation key, just before the table
that followed it, so a bridge with an opponent id records it and its next plans use the
opponent's updated model.  Observation ids are ``{table}-game{seed}-{stroke}``: a replayed
game reports the same observations.  Same seed, same bridge configuration: the same game.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from physics import Table
from planner.agents import Action, ModelHuman, persona
from planner.game.agent import Watched
from planner.game.runner import GameRecord, play_game
from planner.game.skill import ROBOT_DEFAULT, PlayerSkill
from planner.game.state import GameState, RulesConfig
from planner.human.model import HumanModel
from planner.human.personas import PERSONAS
from planner.robot.reach import KinematicMode
from planner.simulation import SimulationBackend
from services.bridge.wire import (
    GameOver,
    Keys,
    MessageError,
    PerceptionState,
    StrokeCommand,
    decode,
    encode,
)
from services.convert import balls_out, game_to_wire, stroke_from
from services.observations import StrokeWatcher

log = logging.getLogger("robopool.sim_robot")


@dataclass(frozen=True)
class SimRobotConfig:
    """One simulated game: rack ``seed``, the robot as ``robot_player``, ``breaker`` breaks;
    a draw once ``stroke_cap`` strokes are played; the robot reaches in ``kinematic_mode``."""

    table_id: str = "default"
    seed: int = 1
    robot_player: int = 0
    breaker: int = 0
    preset: str = "8ft"
    stroke_cap: int = RulesConfig.stroke_cap
    kinematic_mode: KinematicMode = KinematicMode.WITHOUT_REPOSITIONING
    robot: PlayerSkill = ROBOT_DEFAULT
    human: HumanModel = field(default_factory=HumanModel)
    opponent: str = "model-human"  # or a persona (planner.human.personas), ``human`` its truth
    stroke_timeout_s: float = 120.0  # how long the robot waits for the bridge's stroke
    through_images: bool = False  # the camera publishes what the detector reads in rendered frames (perception.Eye)
    connect_timeout_s: float = 30.0  # how long the camera waits for the bridge to subscribe

    def __post_init__(self) -> None:
        if self.robot_player not in (0, 1) or self.breaker not in (0, 1):
            raise ValueError(f"robot_player and breaker must be 0 or 1, got {self.robot_player!r}, {self.breaker!r}")
        object.__setattr__(self, "kinematic_mode", KinematicMode(self.kinematic_mode))
        if self.opponent != "model-human" and self.opponent not in PERSONAS:
            raise ValueError(f"SimRobotConfig.opponent must be 'model-human' or a persona {PERSONAS}, "
                             f"got {self.opponent!r}")
        for name in ("stroke_timeout_s", "connect_timeout_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"SimRobotConfig.{name} must be > 0 s, got {getattr(self, name)!r}")




class Camera:
    """Publishes what the table looks like on the perception key, and the human's strokes
    that ``watcher`` saw on the observation key."""

    def __init__(self, session: Any, keys: Keys, watcher: StrokeWatcher, eye: Any = None) -> None:
        self._pub = session.declare_publisher(keys.state)
        self.eye = eye  # perception.Eye: publish the balls it reads in a rendered frame, not the true ones
        self._observations = session.declare_publisher(keys.observation)
        self.watcher = watcher
        self._seq = 0

    def wait_for_subscriber(self, timeout_s: float) -> None:
        """Block until someone (the bridge) subscribes to the perception key."""
        deadline = time.monotonic() + timeout_s
        while not self._pub.matching_status.matching:
            if time.monotonic() > deadline:
                raise TimeoutError(f"no subscriber on the perception key after {timeout_s} s: is the bridge running?")
            time.sleep(0.02)

    def _publish(self, **content: Any) -> int:
        seq, self._seq = self._seq, self._seq + 1
        self._pub.put(encode(PerceptionState(seq=seq, stamp=time.time(), **content)))
        return seq

    def _report(self, game: GameState) -> None:
        """Publish the watched human stroke that led to ``game``, if any."""
        observation = self.watcher.settle(game)
        if observation is not None:
            self._observations.put(encode(observation))

    def show(self, game: GameState) -> int:
        """Report the human stroke that led here, then publish the game in progress;
        returns the state message's seq."""
        self._report(game)
        state = game_to_wire(game)
        if self.eye is not None:  # what the detector reads; a state it gets wrong is the bridge's to refuse
            seen, unnamed = self.eye.see(game.balls)
            if unnamed:
                log.info("camera: %d ball(s) seen but not named with certainty", unnamed)
            state = state.model_copy(update={"balls": balls_out(seen)})
        return self._publish(state=state)

    def show_end(self, record: GameRecord) -> int:
        self._report(record.final)
        return self._publish(over=GameOver(winner=record.winner, draw=record.draw, strokes=len(record.strokes)))

    def close(self) -> None:
        self._pub.undeclare()
        self._observations.undeclare()


class Actuation:
    """The robot's controller: receives StrokeCommands, keyed by the state they answer."""

    def __init__(self, session: Any, keys: Keys) -> None:
        self._cond = threading.Condition()
        self._commands: dict[int, StrokeCommand] = {}
        self.rejected = 0
        self._sub = session.declare_subscriber(keys.stroke, self.on_command)

    def on_command(self, sample: Any) -> None:
        try:
            command = decode(StrokeCommand, sample.payload.to_bytes())
        except MessageError as err:
            self.rejected += 1
            log.warning("stroke command rejected: %s", err)
            return
        with self._cond:
            self._commands[command.state_seq] = command
            self._cond.notify_all()

    def wait(self, state_seq: int, timeout_s: float) -> StrokeCommand:
        """The command answering perception message ``state_seq``; TimeoutError if none comes."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while state_seq not in self._commands:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no stroke command for state {state_seq} after {timeout_s} s")
                self._cond.wait(left)
            return self._commands.pop(state_seq)

    def close(self) -> None:
        self._sub.undeclare()


def action_from(command: StrokeCommand) -> Action:
    """The robot's decision in a command: nothing on a foul; else the stroke, from the
    ball-in-hand spot or after the repositioning the plan asks for."""
    p = command.plan
    if p.foul:
        return Action(None)
    return Action(
        stroke_from(p.stroke, ("plan", "stroke")),
        placement=None if p.cue_ball is None else (p.cue_ball[0], p.cue_ball[1]),
        ball=p.target_ball, pocket=p.pocket,
        reposition=None if p.repositioned is None else (p.repositioned[0], p.repositioned[1]),
    )


@dataclass
class RemoteRobot:
    """The robot as a game agent: its decisions come from the bridge over Zenoh."""

    camera: Camera
    actuation: Actuation
    skill: PlayerSkill
    reach: KinematicMode
    timeout_s: float
    name: str = "robot"

    def act(self, game: GameState, seed: int) -> Action:
        return action_from(self.actuation.wait(self.camera.show(game), self.timeout_s))


def run_game(session: Any, config: SimRobotConfig, backend: SimulationBackend) -> GameRecord:
    """Play one game against the bridge of ``config.table_id`` on ``session`` (the caller
    owns the session and the backend, which the model human's choices use)."""
    keys = Keys.of(config.table_id)
    actuation = Actuation(session, keys)  # declared first: the bridge knows it before any state
    eye = None
    if config.through_images:
        from perception import Eye

        eye = Eye(Table.preset(config.preset), config.seed)
    camera = Camera(session, keys, StrokeWatcher(f"{config.table_id}-game{config.seed}"), eye)
    try:
        camera.wait_for_subscriber(config.connect_timeout_s)
        robot = RemoteRobot(camera, actuation, config.robot, config.kinematic_mode, config.stroke_timeout_s)
        player = (ModelHuman(config.human, backend) if config.opponent == "model-human"
                  else persona(config.opponent, backend, truth=config.human))
        human = Watched(player, before=camera.show, after=camera.watcher.watch)
        agents = (robot, human) if config.robot_player == 0 else (human, robot)
        record = play_game(agents, config.seed, Table.preset(config.preset), breaker=config.breaker,
                           rules=RulesConfig(stroke_cap=config.stroke_cap))
        camera.show_end(record)
        return record
    finally:
        camera.close()
        actuation.close()


def summary(record: GameRecord, robot_player: int) -> dict:
    """The game's result for printing: who won, the strokes, the robot's successful strokes
    (pots without a foul, the break excluded) and the stroke log."""
    robot_ok, robot_n = record.successful_share(robot_player)
    return {
        "seed": record.seed, "breaker": record.breaker, "winner": record.winner, "draw": record.draw,
        "robot_player": robot_player, "robot_won": record.winner == robot_player, "strokes": len(record.strokes),
        "robot_successful": [robot_ok, robot_n], "log": record.to_dict()["strokes"],
    }
