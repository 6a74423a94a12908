"""Benchmark: PICHS planning only (no execution) on generated scenes.

    python benchmarks/bench_search.py [--suite nominal] [--first-seed 0] [--seeds 10] [--weight 4]
                                      [--time-limit 100] [--mpc-period S]

Prints one line per scene and the medians of planning time and simulation calls.
"""
from __future__ import annotations

import argparse
import statistics
from dataclasses import replace

from pichs_drake.apps.generate import generate
from pichs_drake.control.push_mpc import PushMpcConfig
from pichs_drake.evalsim import EvalSimConfig
from pichs_drake.search.pichs import Pichs, SearchConfig


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--suite", default="nominal")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--seeds", type=int, default=10, help="how many seeds, from --first-seed")
    ap.add_argument("--mpc-period", type=float, default=PushMpcConfig().period_s, help="push controller period [s]")
    ap.add_argument("--weight", type=float, default=SearchConfig().heuristic_weight)
    ap.add_argument("--time-limit", type=float, default=100.0)
    a = ap.parse_args()
    rows = []
    ev = EvalSimConfig(mpc=replace(PushMpcConfig(), period_s=a.mpc_period))
    for seed in range(a.first_seed, a.first_seed + a.seeds):
        s = generate(a.suite, seed)
        r = Pichs(s, SearchConfig(time_limit_s=a.time_limit, heuristic_weight=a.weight), eval_cfg=ev).plan()
        rows.append(r)
        print(f"{s.name}: {r.status}, {r.pushes} pushes, {r.sim_calls} sims, {r.expansions} expansions, "
              f"{r.planning_time_s:.2f} s", flush=True)
    ok = sum(r.status in ("success", "already_clear") for r in rows)
    print(f"weight {a.weight:g}, controller {a.mpc_period:g} s: {ok}/{len(rows)} planned; median {statistics.median(r.planning_time_s for r in rows):.2f} s,"
          f" {statistics.median(r.sim_calls for r in rows):g} sims")


if __name__ == "__main__":
    main()
