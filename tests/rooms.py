"""Small valid rooms of varied shapes, seeded, for the property test of the planner (tests only).

Each room is one of five layouts: a wall across the room built of pieces (some touching, some a
hair apart) with one or two doorways; a corridor between two fixed blocks; a slot between two fixed
obstacles; fixed pillars of every shape; or an open room. One to four movable obstacles (boxes,
cylinders, convex polygons), some placed in a doorway, a corridor or a slot, jammed (touching its
sides) or with a little to spare. The vehicle's start and goal disks and the robots are placed
free by the scenario rules' own test (`batch.disk_overlaps`); every room is checked by
`parse_scene` (a draw it refuses is drawn again).
"""
from __future__ import annotations

import math

import numpy as np

from pichs_drake.errors import ScenarioError
from pichs_drake.scene import batch as gb
from pichs_drake.scene.format import parse_scene
from pichs_drake.scene.model import Obstacle

LAYOUTS = ("wall", "corridor", "slot", "pillars", "open")


def random_room(seed: int):
    """The room of `seed` (a Scene), valid by the scenario rules."""
    rng = np.random.default_rng([seed, 1111])
    for _ in range(200):
        d = _draw(rng, LAYOUTS[seed % len(LAYOUTS)], seed)
        if d is None:
            continue
        try:
            return parse_scene(d, f"room-{seed}")
        except ScenarioError:
            continue
    raise RuntimeError(f"no valid room for seed {seed}")


def _box(name, x, y, sx, sy, th=0.0, movable=True, mass=5.0):
    return {"name": name, "shape": "box", "size": [round(sx, 4), round(sy, 4)], "pose": [round(x, 4), round(y, 4), th],
            "movable": movable, "mass": mass}


def _movable(rng, name, x, y, scale=1.0):
    """A movable obstacle of a random shape at (x, y), sized by `scale`."""
    kind = rng.choice(["box", "box", "cylinder", "polygon"])
    mass = round(float(rng.uniform(2.0, 15.0)), 2)
    th = round(float(rng.uniform(-math.pi, math.pi)), 3)
    if kind == "box":
        return _box(name, x, y, scale * rng.uniform(0.3, 0.8), scale * rng.uniform(0.3, 0.7), th, mass=mass)
    if kind == "cylinder":
        return {"name": name, "shape": "cylinder", "radius": round(scale * float(rng.uniform(0.15, 0.35)), 4),
                "pose": [round(x, 4), round(y, 4), 0.0], "mass": mass, "movable": True}
    return _polygon(rng, name, x, y, scale * rng.uniform(0.2, 0.4), th, True, mass)


def _polygon(rng, name, x, y, r, th, movable, mass=5.0):
    n = int(rng.integers(3, 7))
    ang = np.linspace(0, 2 * math.pi, n, endpoint=False) + rng.uniform(-0.2, 0.2, n) * (2 * math.pi / n)
    verts = [[round(r * math.cos(a), 4), round(r * math.sin(a), 4)] for a in ang]
    return {"name": name, "shape": "polygon", "vertices": verts, "pose": [round(x, 4), round(y, 4), th],
            "movable": movable, "mass": mass}


def _plug(rng, name, cx, cy, depth, width, along_x: bool):
    """A box in a passage of `width` across (centred at cx, cy): jammed, a hair or a little to spare."""
    spare = float(rng.choice([0.0, 0.0, 0.01, 0.05, 0.15]))
    w = max(0.1, width - 2 * spare)
    d = float(rng.uniform(0.3, min(0.8, max(0.31, depth + 0.4))))
    sx, sy = (d, w) if along_x else (w, d)
    return _box(name, cx, cy, sx, sy, 0.0, mass=round(float(rng.uniform(2.0, 10.0)), 2))


def _draw(rng, layout: str, seed: int) -> dict | None:
    X, Y = round(float(rng.uniform(3.5, 6.5)), 2), round(float(rng.uniform(2.5, 5.0)), 2)
    W = round(float(rng.uniform(0.5, 0.9)), 2)
    obs: list[dict] = []
    k = 0

    def nm(prefix):
        nonlocal k
        k += 1
        return f"{prefix}{k}"

    if layout == "wall":  # a wall across x = xw in pieces, with one or two doorways
        xw, t = float(rng.uniform(0.4, 0.6)) * X, float(rng.uniform(0.1, 0.3))
        n_doors = int(rng.integers(1, 3))
        widths = rng.uniform(W - 0.1, W + 0.6, n_doors)
        # doorway centres along y, kept apart
        ys = np.sort(rng.uniform(0.1 * Y + widths.max() / 2, 0.9 * Y - widths.max() / 2, n_doors))
        if n_doors == 2 and ys[1] - ys[0] < widths.sum() / 2 + 0.3:
            n_doors, ys, widths = 1, ys[:1], widths[:1]
        y0 = 0.0
        for yc, wd in zip(ys, widths):
            _pieces(rng, obs, nm, xw, t, y0, yc - wd / 2)
            if rng.uniform() < 0.85:
                obs.append(_plug(rng, nm("m"), xw, yc, t, wd, True))
            y0 = yc + wd / 2
        _pieces(rng, obs, nm, xw, t, y0, Y)
    elif layout in ("corridor", "slot"):  # two fixed blocks along x with a passage between them
        L = float(rng.uniform(0.8, 2.5)) if layout == "corridor" else float(rng.uniform(0.2, 0.7))
        wc = float(rng.uniform(W - 0.05, W + 0.4))
        xc, yc = float(rng.uniform(0.4, 0.6)) * X, float(rng.uniform(0.35, 0.65)) * Y
        obs.append(_box(nm("f"), xc, (yc - wc / 2) / 2, L, yc - wc / 2, movable=False))
        top = Y - (yc + wc / 2)
        obs.append(_box(nm("f"), xc, Y - top / 2, L, top, movable=False))
        if rng.uniform() < 0.9:
            off = float(rng.uniform(-0.4, 0.4)) * L
            obs.append(_plug(rng, nm("m"), xc + off, yc, L, wc, True))
    elif layout == "pillars":
        for _ in range(int(rng.integers(2, 7))):
            x, y = rng.uniform(0.25 * X, 0.8 * X), rng.uniform(0.1 * Y, 0.9 * Y)
            kind = rng.choice(["box", "cylinder", "polygon"])
            if kind == "box":
                obs.append(_box(nm("f"), x, y, rng.uniform(0.2, 1.5), rng.uniform(0.1, 1.0),
                                round(float(rng.uniform(-1.6, 1.6)), 3), movable=False))
            elif kind == "cylinder":
                obs.append({"name": nm("f"), "shape": "cylinder", "radius": round(float(rng.uniform(0.1, 0.4)), 4),
                            "pose": [round(x, 4), round(y, 4), 0.0], "movable": False, "mass": 10.0})
            else:
                obs.append(_polygon(rng, nm("f"), x, y, rng.uniform(0.2, 0.6), 0.0, False))
    column = layout in ("open", "pillars") and rng.uniform() < 0.7  # across the room, in the vehicle's way
    n_mov = int(rng.integers(3 if column else 1, 5)) - sum(o.get("movable", True) for o in obs)
    xm = float(rng.uniform(0.4, 0.6)) * X
    obs = _drop_overlaps(obs, X, Y)
    for i in range(max(0, n_mov)):
        name = nm("m")
        for _ in range(30):  # a place that overlaps nothing placed before
            if column:
                x, y = xm + rng.uniform(-0.4, 0.4), (i + rng.uniform(0.1, 0.9)) * Y / n_mov
            else:
                x, y = rng.uniform(0.3 * X, 0.85 * X), rng.uniform(0.15 * Y, 0.85 * Y)
            kept = _drop_overlaps(obs + [_movable(rng, name, x, y, 1.3 if column else 1.0)], X, Y)
            if len(kept) > len(obs):
                obs = kept
                break
    if not any(o.get("movable", True) for o in obs):
        return None
    ends = _free_points(rng, obs, X, Y, W / 2, 2, ((0.05, 0.3), (0.7, 0.95)))
    if ends is None:
        return None
    start, goal = ends
    r_rob = round(float(rng.uniform(0.12, 0.18)), 3)
    n_rob = int(rng.integers(1, 3))
    keep = [{"name": "_s", "shape": "cylinder", "radius": W / 2 + 1e-3, "pose": [start[0], start[1], 0.0]},
            {"name": "_g", "shape": "cylinder", "radius": W / 2 + 1e-3, "pose": [goal[0], goal[1], 0.0]}]
    pts = _free_points(rng, obs + keep, X, Y, r_rob + 0.03, n_rob, ((0.02, 0.35),), apart=2 * r_rob + 0.05)
    if pts is None:
        return None
    robots = [{"name": f"r{i}", "radius": r_rob, "pose": [round(p[0], 4), round(p[1], 4), 0.0]}
              for i, p in enumerate(pts)]
    return {"name": f"room-{seed}-{layout}", "workspace": {"size": [X, Y]},
            "vehicle": {"width": W, "start": [round(start[0], 4), round(start[1], 4)],
                        "goal": [round(goal[0], 4), round(goal[1], 4)]},
            "robots": robots, "obstacles": obs}


def _pieces(rng, obs, nm, x, t, y0, y1):
    """Fixed wall pieces covering x +- t/2, y0..y1: one to three, touching or a hair apart."""
    if y1 - y0 < 0.02:
        return
    n = int(rng.integers(1, 4))
    cuts = np.sort(rng.uniform(y0, y1, n - 1)) if n > 1 else np.array([])
    edges = [y0, *cuts.tolist(), y1]
    for a, b in zip(edges, edges[1:]):
        gap = float(rng.choice([0.0, 0.0, 0.002]))
        if b - a - gap < 0.02:
            continue
        obs.append(_box(nm("w"), x, (a + b - gap) / 2, t, b - a - gap, movable=False))


def _shapes(obs):
    objs = []
    for o in obs:
        kw = {k: (tuple(map(tuple, v)) if k == "vertices" else tuple(v) if isinstance(v, list) else v)
              for k, v in o.items() if k in ("size", "vertices", "radius")}
        objs.append(Obstacle(name=o["name"], shape=o["shape"], pose=tuple(o["pose"]), movable=o.get("movable", True),
                             **kw))
    return objs


def _drop_overlaps(obs, X, Y):
    """The obstacles in order, without those that overlap an earlier one or leave the room."""
    from pichs_drake.scene import geometry as geo

    kept, shapes = [], []
    for o, ob in zip(obs, _shapes(obs)):
        sh = geo.shape2d(ob)
        if geo.overlapping(float(geo.wall_distances(sh, (X, Y)).min())):
            continue
        if any(geo.overlapping(geo.distance(sh, q)) for q in shapes):
            continue
        kept.append(o)
        shapes.append(sh)
    return kept


def _free_points(rng, obs, X, Y, r, n, bands, apart=0.0, tries=300):
    """n points whose disks of radius r are free (batch.disk_overlaps), each in one of the x bands
    (fractions of X) in turn, at least `apart` from each other; None if none found."""
    arrays = gb.obstacle_arrays(_shapes(obs)) if obs else None
    out = []
    for i in range(n):
        lo, hi = bands[min(i, len(bands) - 1)]
        for _ in range(tries):
            p = np.array([rng.uniform(max(r, lo * X), max(r, hi * X)), rng.uniform(r, Y - r)])
            if gb.disk_overlaps(arrays, (X, Y), [p], r)[0] != gb.FREE:
                continue
            if any(math.dist(p, q) < apart for q in out):
                continue
            out.append(p)
            break
        else:
            return None
    return out
