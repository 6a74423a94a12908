"""Seeded random scenes for the benchmark suites (the paper's distributions).

Each suite is a `SuiteSpec`. A scene is drawn obstacle by obstacle: some uniformly over the middle of
the room, the others inside the region through which the vehicle could still pass, so the clutter
ends up blocking. A scene is accepted only when it is valid (the scenario rules) and blocked with a
margin: even a vehicle `BLOCK_MARGIN_M` narrower than W finds no corridor. The vehicle's start and
goal disks and the robots are free by the scenario rules' own test (`batch.disk_overlaps`, through
`parse_scene`, the final word; the clearance graph uses it too), with margins on top: obstacles
keep GOAL_CLEARANCE_M off the vehicle's disks and ROBOT_CLEARANCE_M off the robots, robots keep
apart (`geo.overlapping`). The same (suite, seed, obstacles) always gives the same file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import shapely
from shapely.geometry import Point

from pichs_drake.errors import InputError, ScenarioError
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.format import parse_scene, scene_to_dict
from pichs_drake.scene.model import Obstacle, Physics, Robot, Scene, Vehicle, Workspace
from pichs_drake.wccg.corridor import free_polygon
from pichs_drake.wccg.graph import WCCG

# A generated scene stays blocked for a vehicle this much narrower than W [m].
BLOCK_MARGIN_M = 0.04
# Smallest clearance between generated obstacles, and between obstacles and the start/goal disks [m].
OBSTACLE_GAP_M = 0.03
GOAL_CLEARANCE_M = 0.10
ROBOT_CLEARANCE_M = 0.25  # no obstacle this close to a robot's disk [m]


@dataclass(frozen=True)
class Kind:
    """One family of obstacles: shape, size ranges [m], mass range [kg], relative frequency."""

    shape: str
    size_x: tuple[float, float]  # box extent x, or cylinder radius, or polygon circumradius
    size_y: tuple[float, float]  # box extent y (unused for cylinders / polygons)
    mass: tuple[float, float]
    weight: float


@dataclass(frozen=True)
class SuiteSpec:
    """One benchmark suite's distribution: room size [m], obstacle counts and kinds, team size, W and robot limits."""

    room: tuple[float, float]  # [m]
    obstacles: tuple[int, ...]  # allowed counts; the seed picks one unless --obstacles is given
    kinds: tuple[Kind, ...]
    robots: int = 2
    width: float = 1.0  # [m] W
    robot_radius: float = 0.18  # [m]
    robot_max_force: float = 80.0  # [N]
    fixed_fraction: float = 0.0  # share of obstacles that are fixed (racks, pillars)
    count_range: tuple[int, int] = (3, 25)  # --obstacles accepted: fewer rarely block, more rarely fit


PALLET = Kind("box", (1.1, 1.25), (0.75, 0.85), (15.0, 25.0), 0.25)
HALF_PALLET = Kind("box", (0.7, 0.9), (0.5, 0.65), (10.0, 18.0), 0.35)
CARTON = Kind("box", (0.4, 0.65), (0.3, 0.5), (4.0, 12.0), 0.40)

SUITES: dict[str, SuiteSpec] = {
    "nominal": SuiteSpec(room=(8.0, 5.0), obstacles=tuple(range(10, 16)), kinds=(PALLET, HALF_PALLET, CARTON)),
    "dense30": SuiteSpec(room=(8.0, 5.0), obstacles=(30,), count_range=(5, 50), kinds=(
        Kind("box", (0.4, 0.8), (0.3, 0.6), (5.0, 15.0), 0.7),
        Kind("cylinder", (0.18, 0.3), (0, 0), (5.0, 12.0), 0.15),
        Kind("polygon", (0.3, 0.45), (0, 0), (5.0, 12.0), 0.15))),
    "density8x8": SuiteSpec(room=(8.0, 8.0), obstacles=(15, 30, 45), count_range=(8, 45), kinds=(
        Kind("box", (0.5, 0.9), (0.4, 0.7), (20.0, 30.0), 0.8),
        Kind("cylinder", (0.2, 0.35), (0, 0), (20.0, 30.0), 0.1),
        Kind("polygon", (0.35, 0.55), (0, 0), (20.0, 30.0), 0.1))),
    "hardware": SuiteSpec(room=(5.0, 6.0), obstacles=(6,), width=0.8, count_range=(3, 12), kinds=(
        Kind("box", (0.9, 1.2), (0.6, 0.8), (5.0, 12.0), 1.0),)),
}

MAX_ATTEMPTS = 400
PLACEMENT_TRIES = 250  # candidate poses per obstacle before an attempt is abandoned


def _short_axis(room: tuple[float, float]) -> int:
    """0 when start and goal face each other across x (the short sides are x = 0 and x = X)."""
    return 0 if room[0] >= room[1] else 1


def _draw_obstacle(rng: np.random.Generator, kind: Kind, name: str, xy: np.ndarray, mass_scale: float = 1.0
                   ) -> Obstacle:
    th = float(rng.uniform(-math.pi, math.pi))
    mass = round(float(rng.uniform(*kind.mass)) * mass_scale, 2)
    pose = (round(float(xy[0]), 4), round(float(xy[1]), 4), round(th, 4))
    if kind.shape == "box":
        size = (round(float(rng.uniform(*kind.size_x)), 3), round(float(rng.uniform(*kind.size_y)), 3))
        return Obstacle(name=name, shape="box", pose=pose, mass=mass, size=size)
    if kind.shape == "cylinder":
        return Obstacle(name=name, shape="cylinder", pose=pose, mass=mass,
                        radius=round(float(rng.uniform(*kind.size_x)), 3))
    n = int(rng.integers(3, 7))
    r = float(rng.uniform(*kind.size_x))
    # Keep angular gaps below pi so the centre stays inside; then it is convex and CCW by construction.
    ang = np.linspace(0, 2 * math.pi, n, endpoint=False) + rng.uniform(-0.25, 0.25, n) * (2 * math.pi / n)
    verts = tuple((round(r * math.cos(a), 4), round(r * math.sin(a), 4)) for a in ang)
    return Obstacle(name=name, shape="polygon", pose=pose, mass=mass, vertices=verts)


def passable(scene: Scene, width: float, grown: shapely.Geometry | None = None) -> shapely.Geometry | None:
    """The piece of the free region holding both start and goal, or None when they are apart."""
    free = free_polygon(scene, width, margin=0.0, grown=grown, quad_segs=geo.QUAD_SEGS)
    s, g = Point(scene.vehicle.start), Point(scene.vehicle.goal)
    for piece in getattr(free, "geoms", [free]):
        if piece.covers(s):
            return piece if piece.covers(g) else None
    return None


def robots_reach_start(scene: Scene, margin_m: float = 0.02) -> bool:
    """Every robot can travel (its disk plus margin_m clear) to the vehicle's start region: a team
    walled in elsewhere could never start clearing."""
    for r in scene.robots:
        w = WCCG(scene, 2 * r.radius + margin_m)
        if w.face_ids(np.array([r.pose[:2]]), ref=np.asarray(scene.vehicle.start))[0] != 0:
            return False
    return True


def generate(suite: str, seed: int, obstacles: int | None = None, robots: int | None = None) -> Scene:
    """A valid, blocked scene of `suite` for `seed` (raises InputError for unknown suites/counts);
    `robots` sets the team size in the same room: the suite's scene for the seed with its first
    robots kept and further ones placed by `with_team` (so teams of 2, 3 and 4 are compared on the
    same obstacles)."""
    if suite not in SUITES:
        raise InputError(f"unknown suite {suite!r} (choose from {', '.join(SUITES)})")
    spec = SUITES[suite]
    if robots is not None:
        if not 1 <= robots <= 8:
            raise InputError(f"robots must be between 1 and 8, got {robots}")
        base = generate(suite, seed, obstacles)
        return base if robots == len(base.robots) else with_team(base, int(robots), seed, spec)
    lo, hi = spec.count_range
    if obstacles is not None and not (lo <= obstacles <= hi):
        raise InputError(f"--obstacles must be between {lo} and {hi} for the {suite} suite, got {obstacles}")
    rng = np.random.default_rng([seed, sum(map(ord, suite))])
    k = int(obstacles) if obstacles is not None else int(rng.choice(spec.obstacles))
    for attempt in range(MAX_ATTEMPTS):
        scene = _attempt(spec, rng, k, f"{suite}-{seed:03d}")
        if scene is not None:
            return scene
    raise InputError(f"could not draw a valid blocked {suite} scene with {k} obstacles for seed {seed} "
                     f"in {MAX_ATTEMPTS} attempts")


def _attempt(spec: SuiteSpec, rng: np.random.Generator, k: int, name: str) -> Scene | None:
    X, Y = spec.room
    ax = _short_axis(spec.room)
    L, S = (X, Y) if ax == 0 else (Y, X)  # long and short extent
    W = spec.width
    u = round(float(rng.uniform(0.3 * S, 0.7 * S)), 3)
    v = round(float(rng.uniform(0.3 * S, 0.7 * S)), 3)
    a0, a1 = round(0.5 * W + 0.1, 3), round(L - 0.5 * W - 0.1, 3)

    def xy(along: float, across: float) -> tuple[float, float]:
        return (along, across) if ax == 0 else (across, along)

    vehicle = Vehicle(width=W, start=xy(a0, u), goal=xy(a1, v))
    robots = _place_robots(spec, rng, vehicle, xy, S)
    if robots is None:
        return None
    base = Scene(name=name, workspace=Workspace(spec.room), vehicle=vehicle, robots=tuple(robots),
                 obstacles=(), physics=Physics())
    keep_out = [Point(vehicle.start).buffer(0.5 * W + GOAL_CLEARANCE_M),
                Point(vehicle.goal).buffer(0.5 * W + GOAL_CLEARANCE_M)]
    keep_out += [Point(r.pose[:2]).buffer(r.radius + ROBOT_CLEARANCE_M) for r in robots]
    keep_out_u = shapely.union_all(keep_out)
    weights = np.array([kd.weight for kd in spec.kinds])
    weights /= weights.sum()
    placed: list[Obstacle] = []
    fps: list[shapely.Geometry] = []
    n_fixed = int(round(spec.fixed_fraction * k))
    r_test = 0.5 * (W - BLOCK_MARGIN_M)
    # Few obstacles must mostly go where the vehicle would pass, or they rarely block it.
    p_corridor = 0.65 if k >= 25 else 0.9
    grown = shapely.Polygon()
    lo = 1.0 + 0.5 * W
    for i in range(k):
        kind = spec.kinds[int(rng.choice(len(spec.kinds), p=weights))]
        region = None
        if rng.uniform() < p_corridor:
            region = passable(base, W - BLOCK_MARGIN_M, grown)
        for _ in range(PLACEMENT_TRIES):
            if region is not None and not region.is_empty:
                minx, miny, maxx, maxy = region.bounds
                p = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
                if not region.contains(Point(p)):
                    continue
            else:
                p = np.array(xy(rng.uniform(lo, L - lo), rng.uniform(0.2, S - 0.2)))
            o = _draw_obstacle(rng, kind, f"o{i}", p)
            if i < n_fixed:
                o = replace(o, movable=False)
            fp = geo.footprint(o)
            minx, miny, maxx, maxy = fp.bounds
            if minx < 0.0 or miny < 0.0 or maxx > X or maxy > Y:
                continue
            if fp.intersects(keep_out_u) or (fps and shapely.distance(fp, fps).min() < OBSTACLE_GAP_M):
                continue
            placed.append(o)
            fps.append(fp)
            grown = grown.union(fp.buffer(r_test, quad_segs=geo.QUAD_SEGS))
            break
        else:
            return None
    scene = replace(base, obstacles=tuple(placed))
    if passable(scene, W - BLOCK_MARGIN_M, grown) is not None:
        return None
    if not robots_reach_start(scene):
        return None
    try:  # the scenario rules are the final word; re-parse what we would write
        return parse_scene(scene_to_dict(scene), name)
    except ScenarioError:
        return None


def with_team(scene: Scene, robots: int, seed: int, spec: SuiteSpec) -> Scene:
    """`scene` with a team of `robots`: its first robots kept, further ones placed by
    `_place_robots` (seeded by `seed` alone, so larger teams extend smaller ones), also
    ROBOT_CLEARANCE_M off every obstacle; every robot must still reach the start region.
    InputError when no such team fits."""
    X, Y = scene.workspace.size
    ax = _short_axis((X, Y))

    def xy(along: float, across: float) -> tuple[float, float]:
        return (along, across) if ax == 0 else (across, along)

    rng = np.random.default_rng([seed, 17])  # not the team size: a team of 4 is the team of 3 and one more
    team = _place_robots(spec, rng, scene.vehicle, xy, Y if ax == 0 else X, count=robots,
                         kept=scene.robots[:robots], fps=[geo.footprint(o) for o in scene.obstacles], tries=2000)
    if team is None:
        raise InputError(f"{scene.name}: no room for a team of {robots} robots by the start wall")
    out = replace(scene, robots=tuple(team))
    if not robots_reach_start(out):
        raise InputError(f"{scene.name}: a team of {robots} robots cannot all reach the start region")
    return parse_scene(scene_to_dict(out), scene.name)


def _place_robots(spec: SuiteSpec, rng: np.random.Generator, vehicle: Vehicle, xy, S: float,
                  count: int | None = None, kept=(), fps=(), tries: int = 200) -> list[Robot] | None:
    """`count` robots (default the suite's team): those `kept`, then more in the strip by the
    start wall, off the vehicle's start disk, off each other and ROBOT_CLEARANCE_M off the
    footprints `fps`; None when one does not fit in `tries` draws."""
    out: list[Robot] = list(kept)
    r = spec.robot_radius
    for i in range(len(out), spec.robots if count is None else count):
        for _ in range(tries):
            p = np.array(xy(rng.uniform(r + 0.05, 1.6), rng.uniform(r + 0.05, S - r - 0.05)))
            if geo.overlapping(math.dist(p, vehicle.start) - vehicle.radius - r - 0.05):
                continue
            if any(geo.overlapping(math.dist(p, q.pose[:2]) - 2 * r - 0.1) for q in out):
                continue
            if fps and shapely.distance(Point(p).buffer(r), fps).min() < ROBOT_CLEARANCE_M:
                continue
            out.append(Robot(name=f"r{i}", radius=r, pose=(round(float(p[0]), 4), round(float(p[1]), 4), 0.0),
                             max_force=spec.robot_max_force))
            break
        else:
            return None
    return out
