"""fp fitted by maximum likelihood from the human-like opponent's self-play pots (truth
0.30 κh + 0.35, the online-learning tests' opponent), on three disjoint ranges of games
(0…, 100…, 200…), 300 pots each: how far one sample's fit scatters.  Prints one line per
sample as a JSON line: first game, pots, slope, intercept, pot rate.
Usage: python bench/fp_samples.py REPO  (the checkout whose code plays the games)
"""

import json
import sys

root = sys.argv[1]
sys.path.insert(0, root)

import numpy as np

from physics import Table
from planner.agents import HumanLike
from planner.game.agent import Watched
from planner.game.runner import play_game
from planner.game.state import RulesConfig
from planner.human.model import HumanModel
from planner.human.pocket_fit import fit_capped_line_mle
from planner.shots.difficulty import human_difficulty
from planner.shots.probability import PocketProbabilityMap
from services.observations import StrokeWatcher
from services.opponents import stroke_record
from workers import LocalBackend

TRUTH = HumanModel(fp=PocketProbabilityMap(0.30, 0.35))
human = HumanLike(TRUTH, LocalBackend())
out = []
for start in (0, 100, 200):
    sink, game = [], start
    while sum(o.target_ball is not None for o in sink) < 300:
        w = StrokeWatcher(f"g{game}")
        def settle(g, w=w, sink=sink):
            o = w.settle(g)
            if o is not None:
                sink.append(o)
        rec = play_game((Watched(human, before=settle, after=w.watch),) * 2, game, Table.preset("8ft"),
                        rules=RulesConfig(stroke_cap=60))
        settle(rec.final)
        game += 1
    recs = [r for r in (stroke_record("p", o, "8ft") for o in sink) if r is not None]
    kh = human_difficulty(np.array([r.d1 for r in recs]), np.array([r.d2 for r in recs]), np.array([r.theta_c for r in recs]))
    hit = np.array([r.pocketed for r in recs])
    slope, icept = fit_capped_line_mle(kh, hit, (0.3, 0.35))
    out.append({"first_game": start, "pots": len(recs), "slope": round(float(slope), 3),
                "intercept": round(float(icept), 3), "pot_rate": round(float(hit.mean()), 3)})
    print(json.dumps(out[-1]), flush=True)
