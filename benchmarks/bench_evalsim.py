"""Benchmark: EvalSim wall time per rollout on 15-obstacle nominal scenes.

    python benchmarks/bench_evalsim.py [--scenes 5]

For each scene: the narrowest frontier gap with a movable obstacle, its best intent (Part 3) and
the rollout (transit check, push, settle) at the rollout step (10 ms). Prints the median and the
outcomes. The diagram is built once per scene; its build time is reported separately.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from pichs_drake import contacts as ct
from pichs_drake.errors import PichsError
from pichs_drake.evalsim import EvalSim
from pichs_drake.generate import generate
from pichs_drake.intents import best_modes_for_gap
from pichs_drake.mode_report import assign_robots
from pichs_drake.wccg import WCCG


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=5)
    a = ap.parse_args()
    walls, builds, outcomes = [], [], []
    for seed in range(a.scenes):
        s = generate("nominal", seed, obstacles=15)
        t0 = time.perf_counter()
        ev = EvalSim(s)
        builds.append(time.perf_counter() - t0)
        for g in WCCG(s).query(corridor=False).frontier_gaps[:3]:
            if not g.movable:
                continue
            name = g.movable[0]
            o = s.obstacle(name)
            other = g.bridge.obstacles[1] if g.bridge.obstacles[0] == name else g.bridge.obstacles[0]
            try:
                best = best_modes_for_gap(s, o, g)
            except PichsError:
                continue
            if not best:
                continue
            it, mode = best[0]
            c = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B), 0.18, 0.03)
            res = ev.rollout(name, it.twist_W, mode, assign_robots(s, c), (name, other))
            walls.append(res.wall_ms)
            outcomes.append((s.name, name, res.success, res.reason, res.simulated))
    w = np.array(walls)
    print(f"{len(w)} rollouts: median {np.median(w):.0f} ms, p90 {np.percentile(w, 90):.0f} ms; "
          f"diagram build median {1e3 * np.median(builds):.0f} ms")
    for o in outcomes:
        print("  ", *o)


if __name__ == "__main__":
    main()
