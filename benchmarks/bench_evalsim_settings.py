"""Benchmark: would coarser rollout settings buy speed? 10 ms plant step and 50 ms control period
(the defaults) against a 20 ms step, and against a 100 ms control period.

    python benchmarks/bench_evalsim_settings.py [--scenes 5]

Same candidates as bench_evalsim.py; prints the median wall time per rollout of each setting, how
often the verdict matches the default's, and the pushed obstacle's final position difference.
"""
from __future__ import annotations

import argparse

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.control.push_mpc import PushMpcConfig
from pichs_drake.evalsim import EvalSim, EvalSimConfig
from pichs_drake.evalsim.candidates import frontier_candidates


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=5)
    a = ap.parse_args()
    settings = {"default": EvalSimConfig(), "step 20 ms": EvalSimConfig(time_step_s=0.02),
                "control 100 ms": EvalSimConfig(mpc=PushMpcConfig(period_s=0.1))}
    wall = {k: [] for k in settings}
    same = {k: [] for k in settings}
    diff = {k: [] for k in settings}
    for seed in range(a.scenes):
        s = generate("nominal", seed, obstacles=15)
        evs = {k: EvalSim(s, c) for k, c in settings.items()}
        for name, other, it, mode, robots in frontier_candidates(s, 3, 1):
            res = {k: ev.rollout(name, it.twist_W, mode, robots, (name, other)) for k, ev in evs.items()}
            if not res["default"].simulated:
                continue
            p0 = np.array(res["default"].final_poses[name][:2])
            for k, r in res.items():
                wall[k].append(r.wall_ms)
                same[k].append(r.success == res["default"].success)
                diff[k].append(float(np.linalg.norm(np.array(r.final_poses[name][:2]) - p0)))
    for k in settings:
        print(f"{k:>15}: median {np.median(wall[k]):.0f} ms, same verdict {sum(same[k])}/{len(same[k])}, "
              f"position difference median {1e3 * np.median(diff[k]):.0f} mm, max {1e3 * max(diff[k]):.0f} mm")


if __name__ == "__main__":
    main()
