"""Benchmark: pushing-mode generation for one (obstacle, intent), for a team of 2, 3 or 4 robots.

    python benchmarks/bench_modes.py [--cases 200] [--robots 2 3 4] [--clock wall|cpu] [--json FILE]

Fresh: candidates, reachability, screening and exact selection (solve_mode); each result goes into
a ModeTable. Hit: then, scene by scene, a lookup with its repair LP for an intent 3 degrees from
each stored one. Obstacles of the nominal suite (seeds 0-9; with `--robots K` the suite's scenes
drawn for a team of K, `generate(..., robots=K)`), random intent directions with rotation rates in
+-0.3 rad/s. One line per team size, and how many robots the modes use. `--clock cpu` times with
this thread's CPU time (a shared machine's other load then does not count); `--json` writes the
per-case times.
"""
from __future__ import annotations

import argparse
import collections
import json
import math
import time

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.errors import InfeasibleModeError
from pichs_drake.modes.solve import solve_mode
from pichs_drake.modes.table import ModeTable


def bench(n_robots: int, cases: int, clock=time.perf_counter) -> tuple[np.ndarray, np.ndarray, int, collections.Counter]:
    """(fresh solve times [ms], hit times [ms], missed lookups, {contacts in a mode: count}) for a team of `n_robots`."""
    rng = np.random.default_rng(0)
    scenes = [generate("nominal", s, robots=None if n_robots == 2 else n_robots) for s in range(10)]
    for o in scenes[0].obstacles:  # warm up kernels and solvers
        try:
            solve_mode(scenes[0], o, np.array([0.3, 0.0, 0.0]))
        except InfeasibleModeError:
            continue
    fresh, hit, sizes = [], [], collections.Counter()
    table = ModeTable()
    misses = 0
    todo = []
    for k in range(cases):  # phase 1: fresh solves fill the table
        s = scenes[k % len(scenes)]
        o = s.obstacles[int(rng.integers(len(s.obstacles)))]
        ang, w = rng.uniform(-math.pi, math.pi), rng.uniform(-0.3, 0.3)
        v = np.array([0.3 * math.cos(ang), 0.3 * math.sin(ang), w])
        t0 = clock()
        try:
            m = solve_mode(s, o, v)
        except InfeasibleModeError:
            continue
        fresh.append(clock() - t0)
        sizes[len(m.contacts)] += 1
        table.insert(s, o, m)
        todo.append((s, o, np.array([0.3 * math.cos(ang + 0.05), 0.3 * math.sin(ang + 0.05), w])))
    todo.sort(key=lambda c: id(c[0]))  # phase 2: lookups, scene by scene as a search would ask
    for s, o, v2 in todo:
        t0 = clock()
        got = table.lookup(s, o, v2)
        if got is None:
            misses += 1
        else:
            hit.append(clock() - t0)
    return 1e3 * np.array(fresh), 1e3 * np.array(hit), misses, sizes


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--robots", type=int, nargs="+", default=[2], help="team sizes (1-8)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    ap.add_argument("--json", help="write the per-case times [ms] here")
    a = ap.parse_args()
    clock = time.thread_time if a.clock == "cpu" else time.perf_counter
    out = []
    print("| robots | fresh cases | fresh median (ms) | fresh p90 (ms) | hits | hit median (ms) | hit p90 (ms) "
          "| missed | contacts used (1/2/3/4) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in a.robots:
        f, h, misses, sizes = bench(n, a.cases, clock)
        out.append({"robots": n, "clock": a.clock, "fresh_ms": f.tolist(), "hit_ms": h.tolist(), "missed": misses,
                    "contacts_used": dict(sizes)})
        used = "/".join(str(sizes.get(k, 0)) for k in range(1, 5))
        print(f"| {n} | {len(f)} | {np.median(f):.2f} | {np.percentile(f, 90):.2f} | {len(h)} | "
              f"{np.median(h):.3f} | {np.percentile(h, 90):.3f} | {misses} | {used} |", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh)


if __name__ == "__main__":
    main()
