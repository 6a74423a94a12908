"""Benchmark: how much of a plan's robot transit can overlap the pushes before it.

    python benchmarks/bench_overlap.py [--suite dense30] [--seeds 0-9] [--robots 4] [--json FILE]

Plans (PICHS, no execution) each generated scene with the team size given and reports, per plan:
its pushes, stages (concurrent pushes), pushes marked `ahead` (their robots travel while the stage
before runs), the predicted time with and without that overlap, and the structural limit: of the
consecutive push pairs, how many would let the second push's robots wait at their pre-contact
poses clear of the first one's sweep (`concurrent.waits_clear` with the robots' identity ignored:
what any assignment of idle robots could get), and why the others cannot (the first push moves the
second's obstacle, or the second's pre-contact disks lie in the first's swept region).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def analyse(scene, res, margin_m: float) -> dict:
    from dataclasses import replace

    from pichs_drake.search.concurrent import push_sweep, task_precontact_W, waits_clear
    from pichs_drake.search.plan import plan_time_s

    states = [scene]
    for t in res.plan:
        states.append(states[-1].with_poses(t.predicted["poses"]))
    moved = blocked = free = 0
    for k in range(len(res.plan) - 1):
        a, b = res.plan[k], res.plan[k + 1]
        w = push_sweep(states[k], states[k + 1], a)
        if b.obstacle in w.moved:
            moved += 1
            continue
        anyone = replace(w, robots=frozenset())  # whatever robots pushed: only the bodies and the sweep count
        if waits_clear(states[k + 1], [anyone], b.obstacle, task_precontact_W(b), margin_m):
            free += 1
        else:
            blocked += 1
    seq = sum(float(t.predicted.get("time_s") or 0.0) for t in res.plan)
    transit = sum(float(t.predicted.get("transit_s") or 0.0) for t in res.plan)
    return {"pushes": len(res.plan), "stages": len({t.stage for t in res.plan}), "ahead": sum(t.ahead for t in res.plan),
            "plan_time_s": round(plan_time_s(res.plan), 3), "sequential_s": round(seq, 3),
            "transit_s": round(transit, 3), "pairs": max(len(res.plan) - 1, 0), "pairs_obstacle_moved": moved,
            "pairs_disk_in_sweep": blocked, "pairs_could_overlap": free}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--suite", default="dense30")
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    lo, _, hi = a.seeds.partition("-")
    seeds = range(int(lo), int(hi or lo) + 1)
    from pichs_drake.apps.generate import generate
    from pichs_drake.search.pichs import Pichs

    out = []
    for seed in seeds:
        s = generate(a.suite, seed, robots=a.robots)
        planner = Pichs(s)
        t0 = time.perf_counter()
        res = planner.plan()
        row = {"scene": s.name, "robots": len(s.robots), "status": res.status,
               "planning_s": round(time.perf_counter() - t0, 2)}
        if res.status == "success":
            row.update(analyse(s, res, planner.cfg.concurrent_margin_m))
        out.append(row)
        print(json.dumps(row), flush=True)
    done = [r for r in out if r["status"] == "success"]
    if done:
        tot = {k: sum(r[k] for r in done) for k in ("pushes", "ahead", "pairs", "pairs_obstacle_moved",
                                                    "pairs_disk_in_sweep", "pairs_could_overlap")}
        share = statistics.median(r["transit_s"] / r["sequential_s"] for r in done if r["sequential_s"] > 0)
        print(f"{len(done)} plans: {tot['pushes']} pushes, {tot['ahead']} ahead; of {tot['pairs']} consecutive "
              f"pairs {tot['pairs_obstacle_moved']} move the next obstacle, {tot['pairs_disk_in_sweep']} have the "
              f"next robots' disks in the sweep, {tot['pairs_could_overlap']} could overlap; transit share of the "
              f"predicted time (median) {share:.2f}")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
