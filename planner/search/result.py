"""What a plan returns: the root's strokes ranked by Q (``PlanResult``, ``Suggestion``) and
what the tree cost (``TreeStats``)."""

from __future__ import annotations

from dataclasses import dataclass

from physics import Stroke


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
        """JSON with the wire's names (services' ``SuggestionOut``): ``ball`` is
        ``target_ball``, ``placement`` is ``cue_ball``."""
        s = self.stroke
        return {
            "stroke": {"angle": s.angle, "impulse": s.impulse, "side": s.side, "top": s.top},
            "q": self.q, "ps": self.ps, "target_ball": self.ball, "pocket": self.pocket, "kind": self.kind,
            "cue_ball": None if self.placement is None else list(self.placement),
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
