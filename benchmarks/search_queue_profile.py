"""Where a PICHS search spends its budget: every node it pops (time, f, chi, h = f - chi, depth)
and every rollout (the search's trace), for one generated scene, planning only.

    python benchmarks/search_queue_profile.py --suite density8x8 --obstacles 45 --seed 0 --json F

Prints the pops by depth, the least h popped at each depth and, on success, the plan's nodes in
the order they were popped; --json writes the pops and the trace. Data of this kind:
docs/data/clutter45_search_profile_a7c45a6.txt.
"""
from __future__ import annotations

import argparse
import collections
import heapq
import json
import time
import types
from dataclasses import replace

from pichs_drake.apps import controllers as C
from pichs_drake.apps.generate import generate
from pichs_drake.search import pichs as P


def profile(suite: str, seed: int, obstacles: int | None, time_limit_s: float) -> tuple[object, list[dict]]:
    """(SearchResult, pops) of one planning-only search, the search module's heappop wrapped (a
    measurement only: the search itself is unchanged)."""
    pops: list[dict] = []
    t0 = [0.0]

    def heappop(h):
        n = heapq.heappop(h)
        if hasattr(n, "chi") and hasattr(n, "gaps"):  # a search node (the reserve holds tuples)
            pops.append({"t": round(time.perf_counter() - t0[0], 2), "f": round(n.f, 2), "chi": round(n.chi, 2),
                         "h": round(n.f - n.chi, 2), "d": len(n.plan), "k": n.k, "nid": n.nid, "goal": n.gaps is None})
        return n

    cs = C.ControllerSet.load()
    planner = P.Pichs(generate(suite, seed, obstacles=obstacles), replace(cs.search, time_limit_s=time_limit_s),
                      eval_cfg=cs.evalsim)
    saved = P.heapq
    P.heapq = types.SimpleNamespace(heappush=heapq.heappush, heappop=heappop)
    try:
        t0[0] = time.perf_counter()
        res = planner.plan()
    finally:
        P.heapq = saved
    return res, pops


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="density8x8")
    ap.add_argument("--obstacles", type=int, default=45)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=100.0)
    ap.add_argument("--json")
    a = ap.parse_args()
    res, pops = profile(a.suite, a.seed, a.obstacles, a.time_limit)
    print(f"{res.status}: {res.sim_calls} rollouts, {res.expansions} expansions, {len(res.plan)} pushes, "
          f"{res.planning_time_s:.1f} s")
    print("pops by depth:", sorted(collections.Counter(p["d"] for p in pops).items()))
    least: dict[int, float] = {}
    for p in pops:
        least[p["d"]] = min(least.get(p["d"], float("inf")), p["h"])
    print("least h popped at each depth:", {k: round(v, 1) for k, v in sorted(least.items())})
    parent = {t["child"]: t["node"] for t in res.trace if t["child"] is not None}
    goal = [p for p in pops if p["goal"]]
    if goal:
        path = [goal[0]["nid"]]
        while path[-1] in parent:
            path.append(parent[path[-1]])
        first: dict[int, tuple[int, dict]] = {}
        for i, p in enumerate(pops):
            first.setdefault(p["nid"], (i, p))
        print("the plan's nodes (pop index, f, chi, h, depth):")
        for n in reversed(path):
            i, p = first[n]
            print(f"  {i:4d} f {p['f']:8.2f} chi {p['chi']:7.2f} h {p['h']:8.2f} depth {p['d']}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"pops": pops, "trace": res.trace}, f, default=str)


if __name__ == "__main__":
    main()
