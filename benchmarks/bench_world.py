"""Benchmark: the execution world's cost, wall time per simulated second.

    python benchmarks/bench_world.py [SCENE ...] [--json FILE]

For each scene (default: models/scenarios/nominal.yaml and dense30.yaml) the plan is made first
(not timed), then executed in the 5 ms whole-scene world (`ExecutionRunner.run`: transit, pushes,
replans if any, parking and the vehicle's drive); the wall time of the run, less the wall time of
its replans (planning, not the world), is divided by the simulated time. Replans are counted
separately.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.config import SCENARIOS_DIR
from pichs_drake.execution.runner import ExecutionRunner
from pichs_drake.scene.format import load_scene
from pichs_drake.search.pichs import Pichs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=[str(SCENARIOS_DIR / "nominal.yaml"), str(SCENARIOS_DIR / "dense30.yaml")])
    ap.add_argument("--json", default=None)
    ap.add_argument("--controllers", default=None, metavar="DIR", help="controller set (default: the shipped one)")
    a = ap.parse_args()
    cs = ControllerSet.load(a.controllers)
    rows = []
    for f in a.scenes:
        scene = load_scene(f)
        planner = Pichs(scene, cs.search, eval_cfg=cs.evalsim)
        res = planner.plan()
        replan_wall = [0.0]
        plan = type(planner).plan

        def timed_plan(self, *args, **kw):  # replans inside the run: their wall time is not the world's
            t0 = time.perf_counter()
            try:
                return plan(self, *args, **kw)
            finally:
                replan_wall[0] += time.perf_counter() - t0

        type(planner).plan = timed_plan
        try:
            runner = ExecutionRunner(scene, planner, cs.execution)
            t0 = time.perf_counter()
            ex = runner.run(res)
            wall = time.perf_counter() - t0
        finally:
            type(planner).plan = plan
        world = wall - replan_wall[0]
        row = {"scene": scene.name, "status": ex.status, "simulated_s": round(ex.execution_time_s, 2),
               "wall_s": round(wall, 2), "replan_wall_s": round(replan_wall[0], 2), "replans": ex.replans,
               "world_ms_per_simulated_s": round(1e3 * world / ex.execution_time_s, 1)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
