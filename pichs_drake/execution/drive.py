"""The vehicle's part of the execution: its body in the world, the corridor it drives (the widest
there is), what it touches, and where idle robots park out of its way."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import shapely
from scipy import ndimage
from shapely.ops import substring

from pichs_drake.errors import ParkingError, UnreachableError
from pichs_drake.execution.config import VEHICLE, ExecConfig
from pichs_drake.modes.transit import TransitConfig, TransitPath, TransitPlanner
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Robot, Scene
from pichs_drake.wccg.graph import WCCG


def with_vehicle(scene: Scene) -> Scene:
    """The scene plus the vehicle as a drivable disk body, parked outside the room (left of it)."""
    R = scene.vehicle.radius
    park = (-R - 1.0, 0.5 * scene.workspace.size[1], 0.0)
    return replace(scene, robots=scene.robots + (Robot(VEHICLE, R, park, max_speed=1.0, max_force=400.0),))


def widest_corridor(scene: Scene, lo_m: float, hi_m: float, tol_m: float = 0.01):
    """(margin, corridor query) for the widest corridor W + 2 margin with lo_m <= margin <= hi_m
    (bisection to tol_m over the WCCG's connectivity), or (0, None) when even lo_m has none. A
    shortest corridor hugs the obstacles it passes; its margin is the vehicle's room at the corners."""
    def query(m):
        q = WCCG(scene, scene.vehicle.width + 2 * m).query(corridor=True)
        return q if q.connected and q.corridor else None

    best = query(lo_m)
    if best is None:
        return 0.0, None
    top = query(hi_m)
    if top is not None:
        return hi_m, top
    a, b = lo_m, hi_m  # connected at a, not at b
    while b - a > tol_m:
        m = 0.5 * (a + b)
        q = query(m)
        if q is not None:
            a, best = m, q
        else:
            b = m
    return a, best


def drive_corridor(obs: Scene, cfg: ExecConfig, goal_margin_m: float):
    """(margin [m], corridor query) the vehicle follows in `obs`: the widest corridor W + 2 margin
    with lo <= margin <= drive_margin_max_m, lo = min(drive_margin_m, goal_margin_m) (the search's
    goal guarantees a corridor goal_margin_m wider on each side, so the drive never asks for more);
    when none is that wide, (0, the W-wide corridor query) (connected or not: a clearing that ended
    closed is recorded, not driven)."""
    margin, roomy = widest_corridor(obs, min(cfg.drive_margin_m, goal_margin_m), cfg.drive_margin_max_m)
    if roomy is not None:
        return margin, roomy
    return 0.0, WCCG(obs).query(corridor=True)


def in_the_way(obs: Scene, corridor: list[tuple[float, float]], margin_m: float) -> dict[str, float]:
    """The robots of `obs` closer than (vehicle radius + their radius + margin_m) to the corridor's
    centre line: {name: that distance [m]}, in the scene's robot order."""
    line = shapely.LineString(corridor)
    R = obs.vehicle.radius
    out = {}
    for r in obs.robots:
        d = line.distance(shapely.Point(r.pose[:2]))
        if d < R + r.radius + margin_m:
            out[r.name] = d
    return out


MOVED_NEARER_M = 1e-3  # [m] an obstacle counts as come into the corridor once this much nearer than when it was recorded


def corridor_clearances(obs: Scene, corridor: list[tuple[float, float]]) -> dict[str, float]:
    """{obstacle: its distance from the corridor's centre line less the vehicle's radius [m]} in
    `obs` (exact footprints): what `obstacle_near` compares with once things may have moved (the
    corridor's own margin is the clearance graph's, a millimetre or so off these)."""
    return dict(_clearances(obs, shapely.LineString(corridor)))


def _clearances(obs: Scene, line):
    """(obstacle, its distance from `line` less the vehicle's radius [m]) for every obstacle of `obs`."""
    R = obs.vehicle.radius
    return ((o.name, float(line.distance(geo.footprint(o))) - R) for o in obs.obstacles)


def obstacle_near(obs: Scene, corridor: list[tuple[float, float]], clear_m: float, from_W=None,
                  before: dict[str, float] | None = None) -> str | None:
    """The first obstacle of `obs` nearer the corridor's centre line than the vehicle's radius plus
    clear_m, or None. `from_W` (the vehicle's centre) given: only the corridor's rest, from its point
    nearest from_W on, counts (None once the vehicle stands in its goal disk or at the line's end).
    `before` (`corridor_clearances` when the corridor was recorded) given: only an obstacle that has
    also come MOVED_NEARER_M nearer than it was then counts (one that stood there all along, a fixed
    one, is the corridor's own)."""
    line = shapely.LineString(corridor)
    if from_W is not None:
        if math.dist(from_W, obs.vehicle.goal) <= obs.vehicle.goal_radius:
            return None
        line = substring(line, line.project(shapely.Point(from_W)), line.length)
        if line.length <= 1e-6:
            return None
    return next((name for name, d in _clearances(obs, line)
                 if d < clear_m and (before is None or d < before.get(name, math.inf) - MOVED_NEARER_M)), None)


def corridor_from(obs: Scene, c_W, lo_m: float, hi_m: float):
    """(margin, corridor query) of the widest corridor W + 2 margin (lo_m <= margin <= hi_m:
    `widest_corridor`) from the point c_W (where the vehicle stands) to its goal; (0, None) when none."""
    here = replace(obs, vehicle=replace(obs.vehicle, start=(float(c_W[0]), float(c_W[1]))))
    return widest_corridor(here, lo_m, hi_m)


def vehicle_touch(obs: Scene, c_W) -> str | None:
    """The first obstacle or robot of `obs` that the vehicle's disk, centred at c_W, touches (its
    footprint, a robot's disk of its radius), or None."""
    R = obs.vehicle.radius
    disk = shapely.Point(c_W).buffer(R, quad_segs=32)
    for o in obs.obstacles:
        if disk.distance(geo.footprint(o)) <= 0.0:
            return o.name
    for r in obs.robots:
        if math.dist(c_W, r.pose[:2]) <= R + r.radius:
            return r.name
    return None


def plan_parking(obs: Scene, corridor: list[tuple[float, float]], movers, clearance_m: float,
                 transit: TransitConfig, spots: int = 8,
                 avoid: tuple = ()) -> dict[str, TransitPath]:
    """Paths that take the robots `movers` (names, in order) off the vehicle's swept corridor: each
    to a free 10 cm grid cell at least (vehicle radius + robot radius + clearance_m) from its
    centre line, clear of the other robots (where they stand, and where those before it park).
    A robot tries the `spots` nearest cells, those in its own free-space component first (a free
    pocket behind a fixed obstacle is near, but no path reaches it), until one has a collision-free
    path; cells within 10 cm of an `avoid` entry (name, x, y) of that robot (a spot it did not
    reach before) are not tried. Raises ParkingError naming the robot that cannot get clear."""
    planner = TransitPlanner(obs, transit)
    line = shapely.LineString(corridor)
    R, m = obs.vehicle.radius, transit.margin_m
    X, Y = obs.workspace.size
    gx, gy = np.meshgrid(np.arange(0.1, X, 0.1), np.arange(0.1, Y, 0.1))
    cells = np.column_stack([gx.ravel(), gy.ravel()])
    off_line = shapely.distance(shapely.points(cells), line)
    goals: dict[str, np.ndarray] = {}
    paths: dict[str, TransitPath] = {}
    for name in movers:
        r = obs.robot(name)
        need = R + r.radius + clearance_m
        where = {q.name: np.asarray(goals.get(q.name, q.pose[:2]), float) for q in obs.robots if q.name != name}
        free = planner.clear(cells, r.radius + m, [(c, obs.robot(k).radius + m) for k, c in where.items()])
        labels, _ = ndimage.label(free.reshape(gx.shape))  # 4-connected free cells
        labels = labels.ravel()
        near = np.argsort(np.hypot(*(cells - np.array(r.pose[:2])).T))
        own = next((labels[k] for k in near[:50] if labels[k]), 0)  # the component the robot stands in
        ok = free & (off_line >= need)
        for _, ax, ay in (a for a in avoid if a[0] == name):
            ok &= np.hypot(cells[:, 0] - ax, cells[:, 1] - ay) > 0.1
        cand = [k for k in near if ok[k]]
        cand = sorted(cand, key=lambda k: labels[k] != own)[:spots]  # stable: nearest first within each group
        others = [(c, obs.robot(k).radius) for k, c in where.items()]
        for k in cand:
            try:
                paths[name] = planner.plan(name, cells[k], others)
            except UnreachableError:
                continue
            goals[name] = cells[k]
            break
        else:
            why = (f"no free spot {need:.2f} m from its centre line" if not cand else
                   f"no collision-free path to any of the {len(cand)} nearest spots {need:.2f} m from its centre line")
            raise ParkingError(f"{name} cannot get clear of the vehicle's corridor ({why})")
    return paths
