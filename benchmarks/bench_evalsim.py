"""Benchmark: EvalSim wall time per rollout on 15-obstacle nominal scenes.

    python benchmarks/bench_evalsim.py [--scenes 5] [--near 0.3]

For each scene: the narrowest frontier gap with a movable obstacle, its best intent (modes/) and
the rollout (transit check, push, settle) at the rollout step (10 ms). Prints the median and the
outcomes. The diagram is built once per scene; its build time is reported separately.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.evalsim import EvalSim, EvalSimConfig
from pichs_drake.evalsim.candidates import frontier_candidates


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=5)
    ap.add_argument("--retries", type=int, default=EvalSimConfig().guard_retries,
                    help="guard retries with the approached obstacles added before the whole scene")
    ap.add_argument("--near", type=float, default=EvalSimConfig().near_m,
                    help="simulate obstacles within this of the push [m]; 0: the whole scene")
    a = ap.parse_args()
    walls, builds, outcomes = [], [], []
    for seed in range(a.scenes):
        s = generate("nominal", seed, obstacles=15)
        t0 = time.perf_counter()
        ev = EvalSim(s, EvalSimConfig(near_m=a.near, guard_retries=a.retries))
        builds.append(time.perf_counter() - t0)
        for name, other, it, mode, robots in frontier_candidates(s, 3, 1):
            res = ev.rollout(name, it.twist_W, mode, robots, (name, other))
            walls.append(res.wall_ms)
            outcomes.append((s.name, name, res.success, res.reason, res.simulated))
    w = np.array(walls)
    print(f"{len(w)} rollouts: median {np.median(w):.0f} ms, p90 {np.percentile(w, 90):.0f} ms; "
          f"diagram build median {1e3 * np.median(builds):.0f} ms; near_m {a.near:g}")
    for o in outcomes:
        print("  ", *o)


if __name__ == "__main__":
    main()
