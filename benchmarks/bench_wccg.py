"""Benchmark: WCCG build + query (and incremental update) on generated scenes.

    python benchmarks/bench_wccg.py [--seeds 20] [--repeats 20]

Prints one line per case: median / 90th percentile in milliseconds. Scenes: nominal with 15
obstacles and dense30 (30 obstacles), each at its own W (all blocked, so the frontier gaps are
computed). The corridor is not part of the timed query (only connected scenes need it).
"""
from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.wccg.graph import WCCG


def bench(suite: str, k: int, seeds: int, repeats: int) -> dict[str, np.ndarray]:
    full, update, query = [], [], []
    rng = np.random.default_rng(0)
    for seed in range(seeds):
        scene = generate(suite, seed, obstacles=k)
        WCCG(scene).query(corridor=False)  # warm caches
        for _ in range(repeats):
            t0 = time.perf_counter()
            w = WCCG(scene)
            w.query(corridor=False)
            full.append(time.perf_counter() - t0)
        w = WCCG(scene)
        for _ in range(repeats):
            o = scene.obstacles[int(rng.integers(len(scene.obstacles)))]
            pose = (o.pose[0] + rng.uniform(-0.05, 0.05), o.pose[1] + rng.uniform(-0.05, 0.05), o.pose[2])
            t0 = time.perf_counter()
            w.update({o.name: pose})
            t1 = time.perf_counter()
            w.query(corridor=False)
            t2 = time.perf_counter()
            update.append(t2 - t0)
            query.append(t2 - t1)
    return {"build+query": 1e3 * np.array(full), "update(1 moved)+query": 1e3 * np.array(update),
            "query alone": 1e3 * np.array(query)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=20)
    a = ap.parse_args()
    print(f"# {platform.processor() or platform.machine()}, python {platform.python_version()}, "
          f"{a.seeds} scenes x {a.repeats} repeats")
    for suite, k in (("nominal", 15), ("dense30", 30)):
        for name, t in bench(suite, k, a.seeds, a.repeats).items():
            print(f"{suite:8s} {k:2d} obstacles  {name:22s} median {np.median(t):6.2f} ms   p90 {np.percentile(t, 90):6.2f} ms")


if __name__ == "__main__":
    main()
