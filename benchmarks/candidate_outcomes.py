"""Every rollout of planning-only searches with its candidate's look-ahead class and its mode's
balance, and what came of it: which candidates are worth simulating in clutter.

    python benchmarks/candidate_outcomes.py --suite density8x8 --obstacles 45 --seeds 0 \
        [--set max_sim_calls=300 ...] [--jsonl F]

Per rollout: the look-ahead's travel to open the gap (`dist`, None: opens it in none), walled, the
free widening in steps of partial_widening_m (`room`), an escape, the mode's balance
(`feasible`: the forces balance the floor friction), and the result. The table at the end counts
rollouts and successes by class. (It wraps Pichs._candidates and the pool's map to see them: a
measuring tool, not an interface.)
"""
from __future__ import annotations

import argparse
import collections
import json
import math
import numpy as np

import pichs_drake.search.pichs as P
from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.apps.generate import generate
from pichs_drake.evalsim import pool as poolmod


def _classify(r: dict) -> tuple[str, str]:
    look = ("opens the gap in the look-ahead" if r["dist"] is not None or r["escape"] else "walled" if r["stuck"]
            else "no room (<5 cm free widening)" if r["room"] == 0 else "partial (free widening >= 5 cm)")
    return look, "balanced" if r["feasible"] else "unbalanced"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--suite", default="density8x8")
    ap.add_argument("--obstacles", type=int, default=45)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--set", nargs="*", default=[], help="controller settings, key=value (as pichs plan --set)")
    ap.add_argument("--jsonl", default=None, help="append every rollout here")
    a = ap.parse_args()
    cs = ControllerSet.load().with_settings(a.set)  # checked like `pichs plan --set`
    cfg = cs.search

    attrs, last, rows = {}, {}, []
    key_order = P.modes_in_key_order

    def modes_in_key_order(state, o, intents, keys, *args, **kwargs):
        last["v"] = (intents, keys)
        return key_order(state, o, intents, keys, *args, **kwargs)

    candidates = P.Pichs._candidates

    def _candidates(self, state, name, g, samples, prefer=((), 0.0, None)):
        last.pop("v", None)
        out = candidates(self, state, name, g, samples, prefer)
        if "v" in last:
            intents, keys = last["v"]
            for c in out:
                d, s, r = keys[next(j for j, it in enumerate(intents) if it is c[0])]
                attrs[(id(state), name, tuple(np.round(c[0].twist_W, 9)))] = {
                    "dist": None if not math.isfinite(d) else round(float(d), 3), "stuck": bool(s), "room": -r,
                    "escape": c[4] is not None, "intent": c[0].label, "feasible": bool(c[1].feasible),
                    "robots": len(c[2]), "mass": state.obstacle(name).mass}
        return out

    pool_map = poolmod.RolloutPool.map

    def map_(self, jobs, started=None):
        res = pool_map(self, jobs, started)
        for j, r in zip(jobs, res):
            rows.append({**attrs.get((id(j[0]), j[1], tuple(np.round(j[2], 9))), {}), "obstacle": j[1],
                         "success": r.success, "reason": r.reason, "simulated": r.simulated})
        return res

    P.modes_in_key_order, P.Pichs._candidates, poolmod.RolloutPool.map = modes_in_key_order, _candidates, map_
    for seed in a.seeds:
        res = P.Pichs(generate(a.suite, seed, obstacles=a.obstacles or None), cfg, eval_cfg=cs.evalsim).plan()
        print(json.dumps({"seed": seed, "status": res.status, "t": round(res.planning_time_s, 2),
                          "sims": res.sim_calls, "expansions": res.expansions, "pushes": len(res.plan)}), flush=True)
    if a.jsonl:
        with open(a.jsonl, "a") as f:
            f.writelines(json.dumps(r) + "\n" for r in rows)
    count = collections.defaultdict(lambda: [0, 0])
    for r in rows:
        if "dist" in r:
            count[_classify(r)][0] += 1
            count[_classify(r)][1] += r["success"]
    print(f"{len(rows)} rollouts, {sum(r['success'] for r in rows)} successes; class, mode: rollouts, successes")
    for k, (n, ok) in sorted(count.items()):
        print(f"{k[0]:34s} {k[1]:11s} {n:4d} {ok:3d}")


if __name__ == "__main__":
    main()
