"""``robopool shots STATE.json``: the candidate shots of the player to move and their
measures (SPEC §4, §5): cut angle θc, distances d1 and d2, expert κ (8) and human κh (15),
the simulated AAD [θl, θu] and θm, Ps (11) of the robot (over its admissible angles,
SPEC §6) and of the human, the human model's Ph = fp(κh), and whether the robot can
reach the stroke.  ``--pot-set`` adds Ps (10) over the simulated pot set.

Text output in degrees; ``--json`` in SI units and radians (null where there is no AAD).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from physics import DEFAULT_PARAMS
from planner.game.skill import HUMAN_DEFAULT, ROBOT_DEFAULT
from planner.human.model import HumanModel
from planner.robot.reach import DEFAULT_PROFILE, admissible_intervals, intersect, reach_measure
from planner.shots.candidates import candidate_shots
from planner.shots.difficulty import expert_difficulty, human_difficulty
from planner.shots.pot_set import pot_set_probability
from planner.shots.simulated_aad import simulated_aad
from services.io import game_from_file, load_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("shots", help="list the candidate shots of the player to move with AAD, κ, κh and Ps")
    p.add_argument("state", help="JSON state file (see services/io.py; groups and to_move optional)")
    p.add_argument("--all", action="store_true", help="also list the unplayable candidates (cut too thin, no window)")
    p.add_argument("--combinations", action="store_true", help="include two-ball combination shots")
    p.add_argument("--pot-set", action="store_true", help="also Ps (10) over the simulated pot set (slower)")
    p.add_argument("--threads", type=int, default=1, help="numba threads per simulation batch")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def shot_table(data: dict, *, everything: bool = False, combinations: bool = False, pot_set: bool = False,
               threads: int = 1) -> dict:
    """The command's result as a JSON-ready dict (radians, metres, N·s)."""
    game = game_from_file(data)
    table, state, params = game.table, game.balls, DEFAULT_PARAMS
    if not state.has(0):
        raise ValueError("state.balls: the cue ball (ball 0) must be on the table to list shots")
    targets = game.targets()
    if not targets:
        raise ValueError("state: the player to move has no ball to play")
    cands = candidate_shots(table, state, targets, params, combinations=combinations)
    aad = simulated_aad(table, state, cands, params, skill=ROBOT_DEFAULT, threads=threads)
    adm = admissible_intervals(table, state, DEFAULT_PROFILE, params)
    ps_robot = aad.pocket_probability(ROBOT_DEFAULT, admissible=adm)
    ps_human = aad.pocket_probability(HUMAN_DEFAULT)
    kappa = expert_difficulty(cands.d1, cands.d2, cands.cut_angle)
    kappa_h = human_difficulty(cands.d1, cands.d2, cands.cut_angle)
    ph = HumanModel().pocket_probability(cands.d1, cands.d2, cands.cut_angle)
    set_robot = set_human = {}
    if pot_set and (~aad.empty).any():
        for skill, name in ((ROBOT_DEFAULT, "robot"), (HUMAN_DEFAULT, "human")):
            ps = pot_set_probability(table, state, cands, aad, skill, params, threads=threads)
            probs = ps.probability(admissible=adm if name == "robot" else None)
            values = dict(zip(ps.rows.tolist(), probs.tolist(), strict=True))
            if name == "robot":
                set_robot = values
            else:
                set_human = values
    rows = np.arange(len(cands)) if everything else np.flatnonzero(cands.playable)
    order = sorted(rows.tolist(), key=lambda k: (-ps_robot[k], int(cands.ball[k]), int(cands.pocket[k])))

    def num(x) -> float | None:
        return None if not math.isfinite(x) else float(x)

    listed = []
    for k in order:
        aim = aad.theta_m[k] if not aad.empty[k] else cands.aim_angle[k]
        reach = len(intersect(np.array([[aim - 1e-9, aim + 1e-9]]), adm)) > 0
        entry = {
            "ball": int(cands.ball[k]),
            "pocket": int(cands.pocket[k]),
            "via": None if cands.via[k] < 0 else int(cands.via[k]),
            "cut": float(cands.cut_angle[k]),
            "d1": float(cands.d1[k]),
            "d2": float(cands.d2[k]),
            "kappa": float(kappa[k]),
            "kappa_h": float(kappa_h[k]),
            "aim": float(cands.aim_angle[k]),
            "theta_m": num(aad.theta_m[k]),
            "theta_l": num(aad.theta_l[k]),
            "theta_u": num(aad.theta_u[k]),
            "impulse": float(aad.impulse[k]),
            "ps_robot": float(ps_robot[k]),
            "ps_human": float(ps_human[k]),
            "ph_human": float(ph[k]),
            "admissible": bool(reach),
            "cue_blocked": bool(cands.cue_blocked[k]),
            "object_blocked": bool(cands.object_blocked[k]),
            "playable": bool(cands.playable[k]),
        }
        if pot_set:
            entry["ps_pot_set_robot"] = set_robot.get(k, 0.0)
            entry["ps_pot_set_human"] = set_human.get(k, 0.0)
        listed.append(entry)
    return {
        "player": game.to_move,
        "targets": list(targets),
        "reach": reach_measure(adm),
        "simulations": aad.n_simulations,
        "candidates": listed,
    }


def describe(result: dict) -> str:
    deg = math.degrees
    head = (
        f"player {result['player']} to move; targets {', '.join(map(str, result['targets']))}; "
        f"robot reach θr {deg(result['reach']):.0f}°; {result['simulations']} simulated strokes"
    )
    columns = (
        f"{'ball':>4} {'via':>3} {'pkt':>3} {'θc°':>6} {'d1 m':>6} {'d2 m':>6} {'κ':>7} {'κh':>6} "
        f"{'θm°':>9} {'θl°':>9} {'θu°':>9} {'Ps rob':>6} {'Ps hum':>6} {'Ph':>5}  reach  blocked"
    )
    lines = [head, columns]
    for c in result["candidates"]:
        if c["theta_m"] is None:
            aad = f"{'-':>9} {'-':>9} {'-':>9}"
        else:
            aad = f"{deg(c['theta_m']):9.3f} {deg(c['theta_l']):9.3f} {deg(c['theta_u']):9.3f}"
        blocked = ",".join(w for w, b in (("cue", c["cue_blocked"]), ("object", c["object_blocked"])) if b) or "-"
        lines.append(
            f"{c['ball']:>4} {'-' if c['via'] is None else c['via']:>3} {c['pocket']:>3} {deg(c['cut']):6.1f} "
            f"{c['d1']:6.3f} {c['d2']:6.3f} {c['kappa']:7.2f} {c['kappa_h']:6.2f} {aad} "
            f"{c['ps_robot']:6.3f} {c['ps_human']:6.3f} {c['ph_human']:5.2f}  {'yes' if c['admissible'] else 'no':>5}  {blocked}"
            + (f"  Ps(10) {c['ps_pot_set_robot']:.3f}/{c['ps_pot_set_human']:.3f}" if "ps_pot_set_robot" in c else "")
        )
    if not result["candidates"]:
        lines.append("(no playable shot)")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.threads < 1:
        raise ValueError(f"--threads must be ≥ 1, got {args.threads}")
    result = shot_table(load_json(args.state), everything=args.all, combinations=args.combinations,
                        pot_set=args.pot_set, threads=args.threads)
    print(json.dumps(result, indent=2) if args.json else describe(result))
    return 0
