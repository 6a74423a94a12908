"""Benchmark: rooms unlike the project's generators, planned and executed.

    python benchmarks/bench_foreign_rooms.py [--seeds 0-23] [--time-limit 40] [--json FILE] [--scenes-dir DIR]

Each seed draws a room of its own kind (not apps/generate.py's): 6-10 x 4-8 m, W 0.8 / 1.0 / 1.2 m, a
wall across it in fixed pieces of 0.5-1.5 m with one or two doorways (W + 0.2 to W + 0.8 wide), most
of them plugged by a movable door, 4-13 movable boxes, cylinders and convex polygons of 3-35 kg
scattered on both sides, and 2-4 robots of radius 0.15-0.22 m with force limits of 60-120 N, all
placed along the start wall. Draws the scenario validator refuses are retried; a seed with no valid
room is reported as such. Every room is run as `pichs plan` runs it (`apps.plan.run_plan`: PICHS,
executed in the 5 ms world, replans) with the time limit given; a crash is reported with its
traceback instead of stopping the sweep. `--scenes-dir` writes each room as a scenario file.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

ROBOTS_Y_MARGIN_M = 0.4  # [m] robots are spread along the start wall this far from its ends


def _robots(rng, Y: float, n: int) -> list[dict]:
    return [{"name": f"r{j}", "radius": float(rng.uniform(0.15, 0.22)),
             "pose": [0.3 + 0.05 * j, float(ROBOTS_Y_MARGIN_M + j * (Y - 2 * ROBOTS_Y_MARGIN_M) / max(n - 1, 1)), 0.0],
             "max_force": float(rng.uniform(60.0, 120.0))} for j in range(n)]


def _room(X: float, Y: float, W: float, obstacles: list, robots: list) -> dict:
    R = W / 2
    return {"name": "foreign", "workspace": {"size": [X, Y]},
            "vehicle": {"width": W, "start": [R + 0.1, Y / 2], "goal": [X - R - 0.1, Y / 2]},
            "robots": robots, "obstacles": obstacles}


def _wall(rng, X: float, Y: float, W: float) -> list[dict]:
    """A wall across the room in fixed pieces, with one or two doorways, most plugged by a door."""
    xw = float(rng.uniform(0.35, 0.65) * X)
    out, y = [], 0.0

    def piece(y0: float, y1: float) -> None:
        nonlocal y
        while y < y1 - 0.05:
            seg = min(float(rng.uniform(0.5, 1.5)), y1 - y)
            out.append({"name": f"w{len(out)}", "shape": "box", "size": [0.2, seg], "pose": [xw, y + seg / 2, 0.0],
                        "movable": False})
            y += seg

    for d in sorted(rng.uniform(0.8, Y - 0.8, size=int(rng.integers(1, 3)))):
        w = float(rng.uniform(W + 0.2, W + 0.8))
        piece(y, d - w / 2)
        if rng.random() < 0.8:
            out.append({"name": f"door{len(out)}", "shape": "box", "size": [0.3, w - 0.1], "pose": [xw, float(d), 0.0],
                        "mass": float(rng.uniform(4.0, 15.0))})
        y = max(y, float(d) + w / 2)
    piece(y, Y)
    return out


def _movable(rng, X: float, Y: float, name: str) -> dict | None:
    x, y, th = float(rng.uniform(0.5, X - 0.5)), float(rng.uniform(0.5, Y - 0.5)), float(rng.uniform(-3.0, 3.0))
    mass = float(rng.uniform(3.0, 35.0))
    kind = rng.choice(["box", "cylinder", "polygon"], p=[0.5, 0.2, 0.3])
    if kind == "box":
        return {"name": name, "shape": "box", "size": [float(rng.uniform(0.3, 0.9)), float(rng.uniform(0.3, 0.9))],
                "pose": [x, y, th], "mass": mass}
    if kind == "cylinder":
        return {"name": name, "shape": "cylinder", "radius": float(rng.uniform(0.15, 0.35)), "pose": [x, y, th],
                "mass": mass}
    import shapely

    n = int(rng.integers(3, 7))
    a, r = np.sort(rng.uniform(0.0, 2 * math.pi, n)), rng.uniform(0.2, 0.45, n)
    hull = shapely.MultiPoint([(float(q * math.cos(t)), float(q * math.sin(t))) for q, t in zip(r, a)]).convex_hull
    if hull.geom_type != "Polygon":
        return None
    return {"name": name, "shape": "polygon", "vertices": [[float(p[0]), float(p[1])] for p in list(hull.exterior.coords)[:-1]],
            "pose": [x, y, th], "mass": mass}


def draw(seed: int):
    """The room of `seed` (a Scene), or None when no valid one was drawn."""
    from pichs_drake.errors import PichsError
    from pichs_drake.scene.format import parse_scene

    rng = np.random.default_rng(1000 + seed)
    X, Y = float(rng.uniform(6.0, 10.0)), float(rng.uniform(4.0, 8.0))
    W = float(rng.choice([0.8, 1.0, 1.2]))
    k = int(rng.integers(4, 14))
    obstacles = _wall(rng, X, Y, W)
    placed = tries = 0
    while placed < k and tries < 400:
        tries += 1
        o = _movable(rng, X, Y, f"o{placed}")
        if o is None:
            continue
        try:
            parse_scene(_room(X, Y, W, obstacles + [o], _robots(rng, Y, 2)))
        except PichsError:
            continue
        obstacles.append(o)
        placed += 1
    n = int(rng.integers(2, 5))
    for _ in range(200):
        try:
            return replace(parse_scene(_room(X, Y, W, obstacles, _robots(rng, Y, n))), name=f"foreign-{seed:03d}")
        except PichsError:
            continue
    return None


def main() -> None:
    from bench_rollout import parse_seeds

    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0-23")
    ap.add_argument("--time-limit", type=float, default=40.0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--scenes-dir", default=None)
    a = ap.parse_args()
    from pichs_drake.apps import controllers
    from pichs_drake.apps.plan import RunOptions, run_plan
    from pichs_drake.scene.format import save_scene

    cs = controllers.ControllerSet.load()
    rows = []
    for seed in parse_seeds(a.seeds):
        s = draw(seed)
        if s is None:
            rows.append({"seed": seed, "status": "no valid room"})
            print(json.dumps(rows[-1]), flush=True)
            continue
        if a.scenes_dir:
            Path(a.scenes_dir).mkdir(parents=True, exist_ok=True)
            save_scene(s, Path(a.scenes_dir) / f"{s.name}.yaml")
        t0 = time.perf_counter()
        try:
            rep = run_plan(s, RunOptions(time_limit_s=a.time_limit, controllers=cs))
            row = {k: rep.get(k) for k in ("status", "pushes", "sim_calls", "planning_time_s", "replans",
                                           "execution_reason", "vehicle_reached_goal", "vehicle_touched")}
        except Exception as e:  # a crash is the finding: report it, go on
            row = {"status": "crash", "error": repr(e), "traceback": traceback.format_exc()[-2000:]}
        row.update(seed=seed, scene=s.name, robots=len(s.robots), obstacles=len(s.obstacles),
                   movable=sum(o.movable for o in s.obstacles), wall_s=round(time.perf_counter() - t0, 2))
        rows.append(row)
        print(json.dumps(row), flush=True)
    rooms = [r for r in rows if r["status"] != "no valid room"]
    ok = [r for r in rooms if r.get("vehicle_reached_goal")]
    crashes = [r for r in rooms if r["status"] == "crash"]
    print(f"{len(rooms)} rooms: the vehicle reached its goal in {len(ok)} ({sum(r['status'] == 'already_clear' for r in rooms)} "
          f"already clear), {len(crashes)} crashes; not reached: "
          + ", ".join(f"{r['scene']} ({r['status']})" for r in rooms if not r.get("vehicle_reached_goal")))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
