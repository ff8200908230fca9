"""Personas (SPEC §7.4): simulated opponents with a planted weakness the geometry of the
shot does not show — the ground truths the feature fit must recover and the studies play.
Each is the plain human-like opponent's model with weaknesses added, Ph = fp(κh) · m(f),
m the product of the factors that apply (``HumanModel.weaknesses``):

- ``human-like``: none (the studies' opponent, SPEC §10);
- ``rail-shy``: the cue ball within two ball diameters of a cushion: × 0.5;
- ``short-reach``: the cue ball more than 0.7 m from the edge the player stands at (along
  the stroke line, ``planner.shots.features``: no edge nearer lets them play the stroke):
  × 0.6;
- ``cut-weak``: the pot chance falling faster with the cut than κh says: × 0.6 from a
  30° cut, × 0.4 from 45° (two steps: one weakness per step; with × 0.75 for the first,
  the fit found it in only 19 of 30 synthetic 1000-stroke logs);
- ``never-safe``: a choice flaw, no execution weakness: it always attempts a pot, however
  hard (``planner.agents.HumanLike.always_pot``).
"""

from __future__ import annotations

import math
from dataclasses import replace

from planner.human.model import HumanModel, RailWeakness, Weakness

REACH = 0.7  # m: past this a player needs a bridge
CUT_STEPS = (math.radians(30.0), math.radians(45.0))

PERSONA_WEAKNESSES: dict[str, tuple[Weakness, ...]] = {
    "human-like": (),
    "rail-shy": (RailWeakness(0.5),),
    "short-reach": (Weakness("cue_back", REACH, math.inf, 0.6, "cue ball out of reach"),),
    "cut-weak": (Weakness("cut", CUT_STEPS[0], CUT_STEPS[1], 0.6, "cut of 30–45°"),
                 Weakness("cut", CUT_STEPS[1], math.inf, 0.4, "cut beyond 45°")),
    "never-safe": (),
}
PERSONAS = tuple(PERSONA_WEAKNESSES)
ALWAYS_POT = frozenset({"never-safe"})


def persona_model(name: str, base: HumanModel | None = None) -> HumanModel:
    """The ground truth of persona ``name``: ``base`` (default ``HumanModel()``, the paper's
    player one) with the persona's weaknesses."""
    if name not in PERSONA_WEAKNESSES:
        raise ValueError(f"unknown persona {name!r}; choose one of {PERSONAS}")
    base = base or HumanModel()
    return replace(base, weaknesses=tuple(base.weaknesses) + PERSONA_WEAKNESSES[name])
