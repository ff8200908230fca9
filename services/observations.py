"""Observations of a human's strokes from the game states around them (SPEC §7 data): what
``robopool sim-robot`` publishes to the bridge for each human stroke, and what the service
stores (``POST /v1/opponents/{id}/observations``).

``StrokeWatcher`` sees the human's decision before the stroke (``watch``: the table with
the cue ball placed, the ball and pocket chosen, the stroke) and the next table the camera
shows (``settle``): the balls that left the table are the pocketed ones, and the stroke was
a foul when the next player has ball in hand (eight-ball gives ball in hand on every foul)
or the game ended with the shooter losing.  The stroke recorded is the one the human aimed:
a camera sees the cue ball's motion, not the player's intent, so the simulated camera
reports the planned stroke rather than the noise the world added to it.  A pot's
observation carries its features (``planner.shots.features``) as the service computes them.
"""

from __future__ import annotations

from dataclasses import dataclass

from physics import CUE
from planner.game.agent import Action
from planner.game.state import GameState, place_cue_ball
from planner.shots.features import played_shot_features
from services import schemas as s
from services.convert import features_out, game_to_wire, stroke_out


@dataclass
class _Pending:
    game: GameState
    action: Action
    observation_id: str


class StrokeWatcher:
    """Turns one player's strokes into ``ObservationIn``; ids are ``{prefix}-{stroke}``
    (the game's stroke number), so a replayed game gives the same observations."""

    def __init__(self, prefix: str) -> None:
        self.prefix = prefix
        self._pending: _Pending | None = None

    def watch(self, game: GameState, action: Action) -> None:
        """The human is about to play ``action`` at ``game`` (the break and a turn with no
        stroke are not observed)."""
        if action.stroke is None or game.is_break:
            self._pending = None
            return
        if game.ball_in_hand:
            game = place_cue_ball(game, action.placement)
        self._pending = _Pending(game, action, f"{self.prefix}-{game.strokes}")

    def settle(self, after: GameState) -> s.ObservationIn | None:
        """The observation of the watched stroke, given the table that followed it; None
        when no stroke is pending."""
        pending, self._pending = self._pending, None
        if pending is None:
            return None
        before, action = pending.game, pending.action
        pocketed = [b for b in before.balls.on_table if not after.balls.has(b)]
        lost = after.over and after.winner is not None and after.winner != before.to_move
        foul = bool(after.ball_in_hand and not after.over) or lost or CUE in pocketed
        state = game_to_wire(before.replace(ball_in_hand=False))
        pot = action.ball is not None and action.pocket is not None
        features = None
        if pot:
            features = played_shot_features(before.table, before.balls, action.ball, action.pocket,
                                            action.stroke.angle, action.stroke.impulse)
        return s.ObservationIn(
            observation_id=pending.observation_id, state=state,
            target_ball=action.ball if pot else None, pocket=action.pocket if pot else None,
            stroke=stroke_out(action.stroke), outcome=s.Outcome(pocketed=[int(b) for b in pocketed], foul=foul),
            features=None if features is None else features_out(features))
