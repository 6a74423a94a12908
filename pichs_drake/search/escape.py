"""Pushes along a passage: an obstacle boxed in by fixed geometry (jammed in a slot between two
fixed obstacles, in a corridor, in a doorway) cannot be pushed sideways to open its gap, since
every sideways intent runs into the fixed sides. It can be pushed along the passage's free
direction instead, out of the slot, down the corridor or through the door, until it is *out*:
sliding it sideways could open W + margin beside it (its free slides to either side, clear of the
fixed obstacles and the wall, add up to that), and then a little further, so that the robots can
pass behind it to push it aside. A long passage takes several such pushes (each at most a step).

Geometry only (shapely), like the look-ahead: it finds the pushes and their goals; EvalSim
validates them. A push's goal is an `Escape`: the obstacle's origin has travelled a distance along
the direction, which the rollout, the search and the execution test the same way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.search.lookahead import SLIDE_EPS_M, blocking_footprints

STEP_M = 0.05  # [m] resolution of the escape distance
SLIDE_RES_M = 0.01  # [m] resolution of a sideways slide
MIN_ESCAPE_M = 0.2  # [m] a shorter escape is none: the obstacle is out already (it slid on after the last push,
# or only positions behind it at an angle to its last push graze the passage)
TRAVEL_TOL_M = 0.02  # [m] an escape counts as reached this much short of its distance (settling, noise)


@dataclass(frozen=True)
class Escape:
    """The goal of a push along a passage: `obstacle`'s origin travelled `distance_m` [m] along the
    unit `direction` (world frame) from `origin` [m]."""

    obstacle: str
    origin: tuple[float, float]
    direction: tuple[float, float]
    distance_m: float

    def travelled(self, scene: Scene) -> float:
        """How far [m] the obstacle's origin is along the direction from the origin in `scene`."""
        p = np.asarray(scene.obstacle(self.obstacle).pose[:2]) - self.origin
        return float(p @ np.asarray(self.direction))

    def reached(self, scene: Scene) -> bool:
        """The obstacle has travelled its distance (to TRAVEL_TOL_M) in `scene`."""
        return self.travelled(scene) >= self.distance_m - TRAVEL_TOL_M

    def to_json(self) -> dict:
        """A JSON-ready dict (a plan entry's `escape`)."""
        return {"obstacle": self.obstacle, "origin": list(map(float, self.origin)),
                "direction": list(map(float, self.direction)), "distance_m": round(float(self.distance_m), 4)}


class PassageGeometry:
    """The fixed geometry around one obstacle of a scene, for sweeping it along directions: the
    union of the fixed obstacles (the sides of a passage), everything else it must not run into
    (other obstacles, the vehicle's start and goal disks) and the room."""

    def __init__(self, scene: Scene, name: str):
        self.scene, self.o = scene, scene.obstacle(name)
        X, Y = scene.workspace.size
        self.room = shapely.box(0.0, 0.0, X, Y)
        fixed = [geo.footprint(p) for p in scene.obstacles if p.name != name and not p.movable]
        self.fixed = shapely.union_all(fixed) if fixed else shapely.Polygon()
        self.block = shapely.union_all(blocking_footprints(scene, name))
        for g in (self.room, self.fixed, self.block):
            shapely.prepare(g)
        self.fp = geo.footprint(self.o).buffer(-SLIDE_EPS_M)
        self._xy = shapely.get_coordinates(self.fp)  # every vertex (a hull of translates needs only these)

    def _at(self, offset: np.ndarray):
        """The footprint translated by `offset` (each coordinate plus the offset, as a translation
        by shapely.affinity gives it)."""
        off = np.asarray(offset, float)
        return shapely.transform(self.fp, lambda c: c + off)

    def _swept_free(self, offset: np.ndarray, shift: np.ndarray) -> bool:
        """Whether the obstacle moved by `offset` can translate by `shift` clear of the fixed obstacles
        and in the room. The swept region is the convex hull of the two footprints, i.e. of their
        vertices (the hull of a union of polygons is the hull of their vertices)."""
        a, b = np.asarray(offset, float), np.asarray(offset + shift, float)
        swept = shapely.convex_hull(shapely.multipoints(np.vstack([self._xy + a, self._xy + b])))
        return bool(self.room.contains(swept) and not self.fixed.intersects(swept))

    def slide_room(self, offset: np.ndarray, n: np.ndarray, limit_m: float) -> float:
        """How far [m] (at most limit_m, to SLIDE_RES_M) the obstacle moved by `offset` can slide
        along the unit n clear of the fixed obstacles and in the room."""
        if self._swept_free(offset, limit_m * n):
            return limit_m
        lo, hi = 0.0, limit_m
        while hi - lo > SLIDE_RES_M:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self._swept_free(offset, mid * n) else (lo, mid)
        return lo

    def sideways_free(self, offset: np.ndarray, u: np.ndarray, clear_m: float) -> bool:
        """Whether the obstacle, moved by `offset`, is out of the passage across the unit direction
        u: sliding it sideways (either way, clear of the fixed obstacles, in the room) could open
        clear_m of free width beside it, i.e. its two sideways slides add up to clear_m."""
        n = np.array([-u[1], u[0]])
        left = self.slide_room(offset, n, clear_m)
        return left >= clear_m - 1e-9 or left + self.slide_room(offset, -n, clear_m - left) >= clear_m - SLIDE_RES_M

    def fits_fixed(self, offset: np.ndarray) -> bool:
        """Whether the obstacle moved by `offset` is inside the room and clear of the fixed obstacles."""
        fp = self._at(offset)
        return bool(self.room.contains(fp) and not self.fixed.intersects(fp))

    def path_free(self, offset: np.ndarray) -> bool:
        """Whether the obstacle moved by `offset` is inside the room and touches nothing else."""
        fp = self._at(offset)
        return bool(self.room.contains(fp) and not self.block.intersects(fp))


@lru_cache(maxsize=64)
def passage_geometry(scene: Scene, name: str) -> PassageGeometry:
    """The PassageGeometry of `name` in `scene`, built once per state and obstacle (the search asks
    for the escapes of every translation intent of an obstacle from one state)."""
    return PassageGeometry(scene, name)


def escape_distance(scene: Scene, name: str, direction, clear_m: float, max_m: float, beyond_m: float = 0.0
                    ) -> float:
    """How far [m] obstacle `name` must travel along the unit `direction` (a translation) to be out
    of the passage that boxes it in, and beyond_m more (room for the robots to pass behind it and
    push it aside next): to where it has been out over the last beyond_m of its travel. Out: it
    could slide clear_m sideways past the fixed obstacles (`PassageGeometry.sideways_free`); in the
    passage: it fits among the fixed obstacles there and is not out. Positions up to beyond_m
    behind the obstacle count too, so a push that stopped just past a passage's end is finished
    by the next one. In STEP_M steps, at most max_m (+ beyond_m) ahead.

    inf when it is not boxed in (nowhere in the passage from beyond_m behind to here: a plain push
    moves it; or out but for less than MIN_ESCAPE_M), or when it would touch something or leave
    the room before it is out; when it is out but runs into something within the beyond_m, the
    distance until then (inf when that is less than MIN_ESCAPE_M: a push that cannot move is no
    escape)."""
    u = np.asarray(direction, float)
    u = u / np.linalg.norm(u)
    pg = passage_geometry(scene, name)

    def in_passage(d: float) -> bool:
        return pg.fits_fixed(d * u) and not pg.sideways_free(d * u, u, clear_m)

    n_back = int(round(beyond_m / STEP_M))
    last_in = max((-k * STEP_M for k in range(n_back + 1) if in_passage(-k * STEP_M)), default=None)
    if last_in is None:
        return math.inf
    for k in range(1, int(math.floor((max_m + beyond_m) / STEP_M + 1e-9)) + 1):
        d = k * STEP_M
        if not pg.path_free(d * u):
            return d - STEP_M if d - STEP_M > last_in + 1e-9 and d - STEP_M >= MIN_ESCAPE_M - 1e-9 else math.inf
        if in_passage(d):
            if d > max_m + 1e-9:
                return math.inf
            last_in = d
        elif d >= last_in + beyond_m - 1e-9:
            return d if d >= MIN_ESCAPE_M - 1e-9 else math.inf
    return math.inf


def escape_for(scene: Scene, name: str, twist_W, clear_m: float, step_m: float, reach_m: float,
               beyond_m: float = 0.0) -> Escape | None:
    """The goal of pushing `name` along a translation twist out of its passage: the escape
    distance (out within reach_m, then beyond_m on: see escape_distance), or step_m of it when that
    is longer (the next push goes on); None for a turning twist or when there is no escape that way."""
    v = np.asarray(twist_W[:2], float)
    if abs(twist_W[2]) > 1e-9 or np.linalg.norm(v) < 1e-9:
        return None
    u = v / np.linalg.norm(v)
    d = escape_distance(scene, name, u, clear_m, reach_m, beyond_m)
    if not math.isfinite(d):
        return None
    o = scene.obstacle(name)
    return Escape(name, (float(o.pose[0]), float(o.pose[1])), (float(u[0]), float(u[1])), min(d, step_m))
