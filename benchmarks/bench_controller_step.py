"""Benchmark: the per-step Python of a rollout — the robots' drive (every plant step) and the push
controller's horizon prediction (every control period), closed form against the recursion.

    python benchmarks/bench_controller_step.py [--repeats 5000]
"""
from __future__ import annotations

import argparse
import timeit

import numpy as np

from pichs_drake.control import tuning
from pichs_drake.control.push_mpc import PushController, PushMpcConfig
from pichs_drake.scene.format import load_scene
from pichs_drake.world.station import StationConfig, make_station


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5000)
    n = ap.parse_args().repeats
    rng = np.random.default_rng(0)
    st = make_station(load_scene("models/scenarios/nominal.yaml"), StationConfig())
    x = rng.normal(size=st.plant.num_multibody_states()) * 0.3
    cmd = rng.normal(size=(len(st.scene.robots), 3)) * 0.4
    us = timeit.timeit(lambda: st.drive.forces(x, cmd), number=n) / n * 1e6
    print(f"drive forces ({len(st.scene.robots)} robots): {us:.1f} us a call")
    c = PushController(tuning.box_scene((0.6, 1.0), robots=2), PushMpcConfig())
    G = rng.normal(size=(3, 4))
    xo = np.array([0.1, -0.05, 0.2])
    ref = np.array([0.0, 0.0, 0.1, 0.3, 0.05, 0.2])
    for name, f in (("closed form", c._prediction_const), ("recursion", c._prediction_loop)):
        us = timeit.timeit(lambda: f(xo, ref, G), number=n) / n * 1e6
        print(f"horizon prediction, {name} (H = {c.cfg.horizon}, 2 contacts): {us:.0f} us")


if __name__ == "__main__":
    main()
