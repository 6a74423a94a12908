"""Gaps from the corridor the fixed obstacles leave, for when the WCCG's frontier gaps name no
movable obstacle.

A movable obstacle jammed in a slot between fixed obstacles, or sitting inside a corridor, can
border no frontier gap: it touches the fixed sides (one component with them), or the blocked
region around it reaches no face. Yet it is what blocks the way: with every movable obstacle
removed a corridor exists (else the scene is infeasible), and the movable obstacles that intrude
on that corridor's band are the ones to push. Each becomes a `CorridorGap`: a frontier gap between
it and the nearest fixed side (a fixed obstacle or a wall side), whose "away" direction is off the
corridor, so its intents are off the corridor and, at +-90 degrees, along it (out of the slot,
down the corridor, through the door: `escape.py` gives those pushes their goals). Its far side is
a point of the corridor past the obstacle, where the presearch prices what lies beyond.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.wccg.corridor import corridor_polyline
from pichs_drake.wccg.graph import Bridge, FrontierGap

SAMPLE_M = 0.05  # [m] spacing of the corridor points tried as a gap's far and near sides


@dataclass(frozen=True)
class CorridorGap(FrontierGap):
    """A movable obstacle in the band of the fixed obstacles' corridor (`route`), as a gap between
    it and its nearest fixed side; `away` (unit, world) points off the corridor at the obstacle."""

    away: tuple[float, float] = (1.0, 0.0)
    route: tuple[tuple[float, float], ...] = ()


def fixed_corridor(scene: Scene, width: float) -> list[tuple[float, float]] | None:
    """The corridor polyline `width` wide among the fixed obstacles alone, or None when they close
    every corridor."""
    return corridor_polyline(scene.fixed_only(), width)


def corridor_gaps(scene: Scene, width: float) -> list[CorridorGap]:
    """One CorridorGap per movable obstacle that comes closer than width/2 to the fixed obstacles'
    corridor (in order along it); [] when there is no such corridor."""
    route = fixed_corridor(scene, width)
    if route is None:
        return []
    line = shapely.LineString(route)
    L = line.length
    r = 0.5 * width
    size = scene.workspace.size
    fixed = [o for o in scene.obstacles if not o.movable]
    samples = np.array([line.interpolate(s).coords[0] for s in np.arange(0.0, L + SAMPLE_M, SAMPLE_M)])
    out = []
    for o in scene.obstacles:
        fp = geo.footprint(o)
        if not o.movable or fp.distance(line) >= r:
            continue
        sh = geo.shape2d(o)
        # where along the corridor the obstacle is, and which way is off it
        s0 = line.project(shapely.Point(o.pose[:2]))
        a, b = np.array(line.interpolate(max(0.0, s0 - 0.01)).coords[0]), np.array(line.interpolate(min(L, s0 + 0.01)).coords[0])
        t = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
        n = np.array([-t[1], t[0]])
        off = np.asarray(o.pose[:2]) - np.array(line.interpolate(s0).coords[0])
        away = n if float(off @ n) >= 0.0 else -n
        # the corridor's points the obstacle's disk-wide band leaves free, before and after it
        clear = np.array([geo.distance(sh, geo.disk(p, r)) >= 0.0 for p in samples])
        along = np.arange(len(samples)) * SAMPLE_M
        before = np.nonzero(clear & (along < s0))[0]
        after = np.nonzero(clear & (along > s0))[0]
        start_side = samples[before[-1]] if len(before) else np.asarray(scene.vehicle.start, float)
        beyond_side = samples[after[0]] if len(after) else np.asarray(scene.vehicle.goal, float)
        other, d, pa, pb = _nearest_fixed_side(sh, fixed, size)
        br = Bridge(between=(o.name, other), obstacles=(o.name, other), width=d,
                    points=(tuple(map(float, pa)), tuple(map(float, pb))), movable=(o.name,))
        out.append((s0, CorridorGap(bridge=br, start_side=tuple(map(float, start_side)),
                                    beyond_side=tuple(map(float, beyond_side)), beyond_face=None,
                                    away=(float(away[0]), float(away[1])), route=tuple(map(tuple, route)))))
    return [g for _, g in sorted(out, key=lambda sg: sg[0])]


def _nearest_fixed_side(sh: geo.Shape2d, fixed, size) -> tuple[str, float, np.ndarray, np.ndarray]:
    """(name, clearance [m], closest point on the shape, on the side) of the fixed obstacle or wall
    side ("wall:<side>") nearest to a shape."""
    dw = geo.wall_distances(sh, size)
    k = int(np.argmin(dw))
    ax, sign = k % 2, (-1.0 if k < 2 else 1.0)  # left/bottom: the least coordinate; right/top: the largest
    pa = sh.core_W[int(np.argmax(sign * sh.core_W[:, ax]))].copy()
    pa[ax] += sign * sh.rho
    pb = pa.copy()
    pb[ax] = 0.0 if k < 2 else size[ax]
    best = (f"{geo.WALL}:{geo.SIDES[k]}", float(dw[k]), pa, pb)
    for f in fixed:
        d, p, q = geo.closest_points(sh, geo.shape2d(f))
        if d < best[1]:
            best = (f.name, float(d), p, q)
    return best
