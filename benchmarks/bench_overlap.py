"""Benchmark: how much of a plan's robot transit can overlap the pushes before it.

    python benchmarks/bench_overlap.py [--suite dense30] [--seeds 0-9] [--robots 4] [--json FILE]

Plans (PICHS, no execution) each generated scene with the team size given and reports, per plan:
its pushes, stages (concurrent pushes), pushes marked `ahead` (their robots travel while the stage
before runs), the predicted time with and without that overlap, and the structural limit: of the
consecutive push pairs, how many would let the second push's robots wait at their pre-contact
poses clear of the first one's sweep (`concurrent.waits_clear` with the robots' identity ignored:
what any assignment of idle robots could get), and why the others cannot (the first push moves the
second's obstacle, or the second's pre-contact disks lie in the first's swept region).

Two bounds on what any schedule of the same pushes could gain (robots' identity ignored):
`critical_path_s`, the plan's time if every push started as soon as the pushes it depends on had
ended (depends: not `concurrent.independent` of it, or their sweeps closer than the concurrent
margin), with unlimited robots; and `staging_s`, the transit time saved if, for every push, the
robots idle during the push before it (any of them, assigned to its contacts in the best order)
travelled meanwhile as far along their transit as stays clear of that push's sweep (robot radius
plus the margin), then went on (`staged_gain_s`).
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


def critical_path_s(states, plan, margin_m: float) -> float:
    """The plan's time with every push started once the pushes it depends on have ended."""
    from dataclasses import replace

    from pichs_drake.search.concurrent import independent, push_sweep

    tasks = [replace(t, robots=()) for t in plan]
    sw = [replace(push_sweep(states[k], states[k + 1], t), robots=frozenset()) for k, t in enumerate(plan)]
    end: list[float] = []
    for j, t in enumerate(plan):
        start = max([end[i] for i in range(j) if not independent(tasks[i], sw[i], tasks[j], sw[j])
                     or sw[i].distance(sw[j]) < margin_m], default=0.0)
        end.append(start + float(t.predicted.get("time_s") or 0.0))
    return max(end, default=0.0)


def clear_prefix_m(path, region, clear_m: float, step_m: float = 0.02) -> float:
    """How far along the polyline `path` ((k, 2) [m]) a disk stays `clear_m` away from `region`."""
    import numpy as np
    import shapely

    done = 0.0
    for a, b in zip(path[:-1], path[1:]):
        seg = float(np.linalg.norm(b - a))
        n = max(int(seg / step_m), 1)
        for i in range(1, n + 1):
            if region.distance(shapely.Point(a + (b - a) * i / n)) < clear_m:
                return done + seg * (i - 1) / n
        done += seg
    return done


def staged_gain_s(planner, states, plan, margin_m: float) -> float:
    """Transit time [s] saved over the plan if robots idle during each push travelled toward the
    next one meanwhile (module docstring), against the plan's own transit of that next push."""
    import itertools

    import numpy as np

    from pichs_drake.errors import UnreachableError
    from pichs_drake.modes import contacts as ct
    from pichs_drake.modes.transit import plan_team_transit
    from pichs_drake.search.concurrent import push_sweep

    speed = planner.evalsim.cfg.transit.speed_mps
    gain = 0.0
    for k in range(1, len(plan)):
        a, b, st = plan[k - 1], plan[k], states[k]
        idle = [r.name for r in st.robots if r.name not in a.robots]
        region = push_sweep(states[k - 1], st, a).region
        best = None
        for team in itertools.permutations(idle, len(b.robots)):
            pre, _ = ct.team_precontact_W(st, st.obstacle(b.obstacle), list(team), [c[0] for c in b.contacts_B],
                                          [c[1] for c in b.contacts_B], planner.mode_cfg.standoff_m)
            try:
                paths = plan_team_transit(st, pre, planner.evalsim.cfg.transit)
            except UnreachableError:
                continue
            left = 0.0
            for r, p in paths.items():
                pts = np.vstack([np.asarray(st.robot(r).pose[:2])[None], p.points])
                ahead = min(clear_prefix_m(pts, region, st.robot(r).radius + margin_m) / speed,
                            float(a.predicted.get("time_s") or 0.0))
                left = max(left, p.start_s + p.time_s - ahead)
            best = left if best is None else min(best, left)
        if best is not None:
            gain += max(0.0, float(b.predicted.get("transit_s") or 0.0) - best)
    return gain


def analyse(scene, res, margin_m: float, planner=None) -> dict:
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
            "pairs_disk_in_sweep": blocked, "pairs_could_overlap": free,
            "critical_path_s": round(critical_path_s(states, res.plan, margin_m), 3),
            "staging_s": None if planner is None else round(staged_gain_s(planner, states, res.plan, margin_m), 3)}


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
            row.update(analyse(s, res, planner.cfg.concurrent_margin_m, planner))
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
        plan_s = sum(r["plan_time_s"] for r in done)
        print(f"bounds over the plans' {plan_s:.1f} s: dependency critical path "
              f"{sum(r['critical_path_s'] for r in done) / plan_s:.3f} of it; staged transit of idle robots saves "
              f"{sum(r['staging_s'] for r in done) / plan_s:.3f} of it")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
