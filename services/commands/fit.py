"""``robopool fit``: fit a human model (SPEC §7) from a stroke log and/or the two
experiment files, and write it as JSON with the Fig. 4 / Fig. 5 style plots.

File formats: docs/human-data.md.  Nothing is written unless every input reads and
fits cleanly, and a player's log of fewer than ``--min-pots`` strokes (150) is refused
(``services.fit_quality``); the summary carries the standard errors of fp's line and, when
the strokes carry their features, the weaknesses found ("cue ball on a cushion: pot chance
× 0.52 [0.44, 0.61] (180 strokes)").
"""

from __future__ import annotations

import argparse
import json

from services.fit_quality import MIN_POTS, fp_standard_errors, require_pots


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fit", help="fit the human model from stroke logs and experiment files")
    p.add_argument("--strokes", help="stroke log (JSON Lines): fp and, from recorded decisions, γh")
    p.add_argument("--experiments", help="folder with experiment1.jsonl and experiment2.jsonl: κh")
    p.add_argument("--out", required=True, help="output folder (model.json and PNG plots)")
    p.add_argument("--player", help="whose strokes to fit when the log holds several players")
    p.add_argument("--seed", type=int, default=0, help="seed of the κh optimiser and bootstrap")
    p.add_argument("--maxiter", type=int, default=60, help="generations of the κh optimiser per stage")
    p.add_argument("--threads", type=int, default=1, help="simulation threads for the γh fit")
    p.add_argument("--no-gamma", action="store_true", help="skip the γh fit (no simulations)")
    p.add_argument("--no-features", action="store_true",
                   help="the geometric model only: do not look for weaknesses by stroke feature")
    p.add_argument("--min-pots", type=int, default=MIN_POTS,
                   help=f"fewest strokes of the player to fit fp from (default {MIN_POTS}: services.fit_quality)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at module level: every CLI start builds every parser, and these pull in scipy
    from planner.human.data.experiments import load_experiments
    from planner.human.data.strokes import load_strokes
    from planner.human.fit import fit_human_model, write_fit
    from workers import LocalBackend

    if not (args.strokes or args.experiments):
        raise ValueError("give --strokes FILE, --experiments DIR or both")
    if args.maxiter < 1:
        raise ValueError(f"--maxiter must be ≥ 1, got {args.maxiter}")
    strokes = load_strokes(args.strokes) if args.strokes else None
    if strokes is not None:
        player = args.player or (strokes.players[0] if len(strokes.players) == 1 else None)
        if player is not None:
            require_pots(len(strokes.for_player(player).strokes), f"{args.strokes}: player {player!r}", args.min_pots)
    experiments = load_experiments(args.experiments) if args.experiments else None
    backend = None if args.no_gamma else LocalBackend(args.threads)
    fit = fit_human_model(strokes=strokes, experiments=experiments, backend=backend, player=args.player,
                          seed=args.seed, maxiter=args.maxiter, features=not args.no_features)
    written = write_fit(fit, args.out)
    summary = {"model": fit.model.to_dict(), "player": fit.player, "notes": list(fit.notes),
               "files": {k: str(v) for k, v in written.items()}}
    if fit.difficulty is not None:
        summary["kappa_winner"] = fit.difficulty.winner
    if fit.pocket is not None:
        summary["pearson"] = fit.pocket.pearson_table()
        summary["fp_standard_errors"] = fp_standard_errors(strokes.for_player(fit.player), fit.model)
    if fit.gamma is not None:
        summary["gamma_interval"] = list(fit.gamma.interval)
    if fit.features is not None:
        summary["weaknesses"] = fit.features.describe()
    print(json.dumps(summary, indent=2))
    return 0
