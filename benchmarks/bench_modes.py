"""Benchmark: pushing-mode generation for one (obstacle, intent), 2 robots.

    python benchmarks/bench_modes.py [--cases 200]

Fresh: candidates, reachability, screening and exact selection (solve_mode); each result goes into
a ModeTable. Hit: then, scene by scene, a lookup with its repair LP for an intent 3 degrees from
each stored one. Obstacles of the nominal suite (seeds 0-9), random intent directions with rotation
rates in +-0.3 rad/s.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.modes.solve import solve_mode
from pichs_drake.modes.table import ModeTable


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    scenes = [generate("nominal", s) for s in range(10)]
    solve_mode(scenes[0], scenes[0].obstacles[0], np.array([0.3, 0.0, 0.0]))  # warm up kernels and solvers
    fresh, hit = [], []
    table = ModeTable()
    misses = 0
    cases = []
    for k in range(a.cases):  # phase 1: fresh solves fill the table
        s = scenes[k % len(scenes)]
        o = s.obstacles[int(rng.integers(len(s.obstacles)))]
        ang, w = rng.uniform(-math.pi, math.pi), rng.uniform(-0.3, 0.3)
        v = np.array([0.3 * math.cos(ang), 0.3 * math.sin(ang), w])
        t0 = time.perf_counter()
        try:
            m = solve_mode(s, o, v)
        except Exception:
            continue
        fresh.append(time.perf_counter() - t0)
        table.insert(s, o, m)
        cases.append((s, o, np.array([0.3 * math.cos(ang + 0.05), 0.3 * math.sin(ang + 0.05), w])))
    cases.sort(key=lambda c: id(c[0]))  # phase 2: lookups, scene by scene as a search would ask
    for s, o, v2 in cases:
        t0 = time.perf_counter()
        got = table.lookup(s, o, v2)
        if got is None:
            misses += 1
        else:
            hit.append(time.perf_counter() - t0)
    f, h = 1e3 * np.array(fresh), 1e3 * np.array(hit)
    print(f"fresh solve: {len(f)} cases, median {np.median(f):.2f} ms, p90 {np.percentile(f, 90):.2f} ms")
    print(f"table hit:   {len(h)} cases ({misses} lookups missed), median {np.median(h):.3f} ms, "
          f"p90 {np.percentile(h, 90):.3f} ms")


if __name__ == "__main__":
    main()
