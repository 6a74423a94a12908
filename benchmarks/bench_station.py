"""Benchmark: the Drake world's accuracy and speed.

    python benchmarks/bench_station.py

1. Slide distance of a box launched at 1 m/s against v^2 / (2 mu g), at 2, 5 and 10 ms steps.
2. Wall time of 3 s simulated with every obstacle of a generated nominal (15) and dense30 (30)
   scene sliding at 0.3 m/s, at 5 and 10 ms steps.
"""
from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import Simulator

from pichs_drake.apps.generate import generate
from pichs_drake.scene.model import Obstacle, Robot, Scene, Vehicle, Workspace
from pichs_drake.world.station import StationConfig, make_station, stop_distance


def slide(dt: float) -> float:
    scene = Scene(name="slide", workspace=Workspace((6.0, 4.0)), vehicle=Vehicle(1.0, (0.6, 3.4), (5.4, 3.4)),
                  robots=(Robot("r0", 0.18, (0.4, 0.4, 0.0)),),
                  obstacles=(Obstacle("b", "box", (2.0, 2.0, 0.0), size=(0.6, 0.4)),))
    st = make_station(scene, StationConfig(time_step_s=dt))
    ctx = st.create_context()
    st.set_obstacle_velocity(ctx, "b", (1.0, 0.0, 0.0))
    Simulator(st.diagram, ctx).AdvanceTo(1.5)
    return st.obstacle_poses(ctx)["b"][0] - 2.0


def speed(suite: str, k: int, dt: float) -> float:
    scene = generate(suite, 0, obstacles=k)
    st = make_station(scene, StationConfig(time_step_s=dt))
    ctx = st.create_context()
    rng = np.random.default_rng(0)
    for o in scene.obstacles:
        a = rng.uniform(0, 2 * np.pi)
        st.set_obstacle_velocity(ctx, o.name, (0.3 * np.cos(a), 0.3 * np.sin(a), 0.0))
    sim = Simulator(st.diagram, ctx)
    t0 = time.perf_counter()
    sim.AdvanceTo(3.0)
    return time.perf_counter() - t0


def main() -> None:
    ref = stop_distance(1.0, 0.4)
    for dt in (0.002, 0.005, 0.01):
        d = slide(dt)
        print(f"slide at {1e3 * dt:4.1f} ms: {d:.4f} m vs {ref:.4f} m predicted ({100 * (d / ref - 1):+.1f} %)")
    for suite, k in (("nominal", 15), ("dense30", 30)):
        for dt in (0.005, 0.01):
            print(f"{suite} {k} obstacles, 3 s simulated at {1e3 * dt:.0f} ms: {speed(suite, k, dt):.2f} s wall")


if __name__ == "__main__":
    main()
