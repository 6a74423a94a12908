"""Benchmark: Drake's own stepping cost against the number of obstacles (no controller).

    python benchmarks/bench_steptime.py [--step 0.01] [--seconds 5]

A nominal scene (seed 2, 15 obstacles) with its first k obstacles, robots idle, all at rest.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

from pydrake.systems.analysis import Simulator

from pichs_drake.apps.generate import generate
from pichs_drake.world.station import StationConfig, make_station


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--step", type=float, default=0.01)
    ap.add_argument("--seconds", type=float, default=5.0)
    a = ap.parse_args()
    s = generate("nominal", 2, obstacles=15)
    for k in (15, 8, 3, 0):
        st = make_station(replace(s, obstacles=s.obstacles[:k]), StationConfig(time_step_s=a.step))
        sim = Simulator(st.diagram, st.create_context())
        sim.Initialize()
        t = time.perf_counter()
        sim.AdvanceTo(a.seconds)
        per = (time.perf_counter() - t) / (a.seconds / a.step)
        print(f"{k:2d} obstacles: {1e3 * per:.3f} ms a step ({a.step * 1e3:g} ms step)")


if __name__ == "__main__":
    main()
