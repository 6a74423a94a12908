"""Benchmark: the execution world's cost, wall time per simulated second.

    python benchmarks/bench_world.py [SCENE ...] [--generated SUITE:SEED:OBSTACLES ...] [--set key=value ...] [--json FILE]

For each scene (default: models/scenarios/nominal.yaml and dense30.yaml; generated ones by suite,
seed and obstacle count) the plan is made first (not timed), then executed in the 5 ms
whole-scene world (`ExecutionRunner.run`: transit, pushes, replans if any, parking and the
vehicle's drive); the wall time of the run, less the wall time of its replans (planning, not the
world), is divided by the simulated time. Replans are counted separately. Also the CPU time of
the world's own advances (this thread's, inside the runner's steps: the plant, the supervisor and
the controllers; steady when the machine is shared) and of the sleeping obstacles' bookkeeping
(world/sleep.py) per simulated second, and how many obstacles slept on average.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.apps.generate import generate
from pichs_drake.config import SCENARIOS_DIR
from pichs_drake.execution.runner import ExecutionRunner, SimulatedWorld
from pichs_drake.scene.format import load_scene
from pichs_drake.search.pichs import Pichs


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=None)
    ap.add_argument("--generated", nargs="*", default=[], metavar="SUITE:SEED:OBSTACLES",
                    help="generated scenes, e.g. density8x8:0:45")
    ap.add_argument("--json", default=None)
    ap.add_argument("--controllers", default=None, metavar="DIR", help="controller set (default: the shipped one)")
    ap.add_argument("--set", nargs="*", default=[], help="controller settings, key=value (as pichs plan --set), "
                    "e.g. execution.sleep_margin_m=0")
    a = ap.parse_args()
    cs = ControllerSet.load(a.controllers).with_settings(a.set)
    scenes = [load_scene(f) for f in a.scenes or ([] if a.generated else
                                                   [SCENARIOS_DIR / "nominal.yaml", SCENARIOS_DIR / "dense30.yaml"])]
    for g in a.generated:
        suite, seed, n = g.split(":")
        scenes.append(generate(suite, int(seed), obstacles=int(n)))
    acc = {"advance": 0.0, "sleep": 0.0, "asleep": 0, "steps": 0}

    advance, before = ExecutionRunner._advance, SimulatedWorld.before_advance

    def timed_advance(self, step_s):  # the world's own CPU (the sleep's bookkeeping taken out below)
        t0 = time.thread_time()
        advance(self, step_s)
        acc["advance"] += time.thread_time() - t0
        acc["asleep"] += len(self.backend.sleep.asleep) if getattr(self.backend, "sleep", None) else 0
        acc["steps"] += 1

    def timed_before(self, ctx, horizon_s):
        t0 = time.thread_time()
        before(self, ctx, horizon_s)
        dt = time.thread_time() - t0
        acc["sleep"] += dt
        acc["advance"] -= dt

    ExecutionRunner._advance, SimulatedWorld.before_advance = timed_advance, timed_before
    rows = []
    for scene in scenes:
        acc.update(advance=0.0, sleep=0.0, asleep=0, steps=0)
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
        replan_wall[0] = max(replan_wall[0], ex.replan_time_s)  # the planner service's own count (its process)
        world = wall - replan_wall[0]
        row = {"scene": scene.name, "status": ex.status, "simulated_s": round(ex.execution_time_s, 2),
               "wall_s": round(wall, 2), "replan_wall_s": round(replan_wall[0], 2), "replans": ex.replans,
               "world_ms_per_simulated_s": round(1e3 * world / ex.execution_time_s, 1),
               "world_cpu_ms_per_simulated_s": round(1e3 * acc["advance"] / ex.execution_time_s, 1),
               "sleep_cpu_ms_per_simulated_s": round(1e3 * acc["sleep"] / ex.execution_time_s, 1),
               "asleep_mean": round(acc["asleep"] / max(acc["steps"], 1), 1),
               "movable": sum(o.movable for o in scene.obstacles), "clearing_s": ex.clearing_time_s}
        rows.append(row)
        print(json.dumps(row), flush=True)
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
