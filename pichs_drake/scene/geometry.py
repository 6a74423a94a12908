"""Planar footprints and exact distances between them; nothing about search or simulation.

Every footprint is a convex *core* (a polygon, or a single point for a cylinder) swept by a radius
`rho`: a box or polygon has rho = 0, a cylinder is its centre swept by its radius. Distances between
such shapes are exact (vertex-edge distances of the cores minus the radii), which is what the
clearance graph and the validation need; shapely polygons are offered for drawing and for
independent cross-checks.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from shapely.geometry import Point, Polygon

from pichs_drake.scene import kernels as kn
from pichs_drake.scene.model import Obstacle, Scene

# Number of segments per quarter circle when a disk is drawn or rasterised by shapely.
QUAD_SEGS = 16
# The room's boundary as a gap side: "wall" (any side) or "wall:left", "wall:bottom", ...
WALL = "wall"
SIDES = ("left", "bottom", "right", "top")
# Touching is allowed, overlapping by more than this is not [m]: the one tolerance of "free" and
# "overlap" for the scenario rules, the generator and the clearance graph (see `overlapping`).
OVERLAP_TOL = 1e-6


@dataclass(frozen=True)
class Shape2d:
    """A convex core (k x 2 world-frame vertices, CCW; k = 1 for a point) swept by `rho` [m]."""

    core_W: np.ndarray
    rho: float


def rot2(theta: float) -> np.ndarray:
    """The 2-D rotation matrix R(theta)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


def rotate(v: Sequence[float], theta: float) -> np.ndarray:
    """The planar vector `v` turned by `theta` [rad] counter-clockwise."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def wrap_angle(a):
    """An angle [rad] (or an array of them) wrapped to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def is_wall(name: str) -> bool:
    """Whether a gap side names the room's boundary ("wall" or "wall:<side>")."""
    return name == WALL or name.startswith(WALL + ":")


def wall_side(name: str) -> int | None:
    """The index in SIDES of a "wall:<side>" name; None for the plain "wall" (any side)."""
    return SIDES.index(name.split(":", 1)[1]) if ":" in name else None


def transform_points(X_WB: Sequence[float], p_B: np.ndarray) -> np.ndarray:
    """Map body-frame points (n x 2) to the world by the planar pose X_WB = (x, y, theta)."""
    x, y, th = X_WB
    return np.asarray(p_B, dtype=float) @ rot2(th).T + np.array([x, y])


def core_vertices_B(o: Obstacle) -> np.ndarray:
    """The body-frame core of an obstacle (CCW vertices; the centre for a cylinder)."""
    if o.shape == "box":
        hx, hy = 0.5 * o.size[0], 0.5 * o.size[1]  # type: ignore[index]
        return np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    if o.shape == "polygon":
        return np.array(o.vertices, dtype=float)
    return np.zeros((1, 2))


def shape2d(o: Obstacle, pose: Sequence[float] | None = None) -> Shape2d:
    """The exact planar shape of an obstacle at its pose (or at `pose` if given)."""
    rho = float(o.radius) if o.shape == "cylinder" else 0.0
    return Shape2d(transform_points(o.pose if pose is None else pose, core_vertices_B(o)), rho)


def disk(center: Sequence[float], radius: float) -> Shape2d:
    """A disk of `radius` [m] at `center` (world frame), as a point core swept by the radius."""
    return Shape2d(np.array([[float(center[0]), float(center[1])]]), float(radius))


def to_shapely(s: Shape2d, quad_segs: int = QUAD_SEGS) -> Polygon:
    """A shapely polygon of the shape (round parts approximated with `quad_segs` segments per quarter circle)."""
    if len(s.core_W) == 1:
        return Point(s.core_W[0]).buffer(s.rho, quad_segs=quad_segs)
    poly = Polygon(s.core_W)
    return poly.buffer(s.rho, quad_segs=quad_segs) if s.rho > 0 else poly


def footprint(o: Obstacle, pose: Sequence[float] | None = None, quad_segs: int = QUAD_SEGS) -> Polygon:
    """The obstacle's footprint as a shapely polygon (disks approximated by 4*quad_segs sides).
    At its own pose it is remembered (`_footprint_at_pose`): the search asks for the footprints
    of every obstacle of a state many times (shapely's polygons are immutable, so one is shared)."""
    if pose is None:
        return _footprint_at_pose(o, quad_segs)
    return to_shapely(shape2d(o, pose), quad_segs)


@functools.lru_cache(maxsize=8192)
def _footprint_at_pose(o: Obstacle, quad_segs: int) -> Polygon:
    return to_shapely(shape2d(o), quad_segs)


def _segments(core: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edge start points and edge vectors of a closed polygon (a point has one zero-length edge)."""
    return core, np.roll(core, -1, axis=0) - core


def _point_segment(p: np.ndarray, a: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (n x m) from points p (n) to segments a + t d (m), and the closest points (n x m x 2)."""
    dd = np.einsum("ij,ij->i", d, d)
    ap = p[:, None, :] - a[None, :, :]
    t = np.where(dd > 0, np.einsum("nmj,mj->nm", ap, d) / np.where(dd > 0, dd, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a[None, :, :] + t[..., None] * d[None, :, :]
    return np.linalg.norm(p[:, None, :] - q, axis=2), q


def sat_penetration(a: np.ndarray, b: np.ndarray) -> float:
    """Overlap of two convex cores along their best separating axis: < 0 means separated (by at
    least that much along some axis), >= 0 is the penetration depth of intersecting cores."""
    axes = []
    for c in (a, b):
        if len(c) >= 3:
            e = np.roll(c, -1, axis=0) - c
            n = np.stack([e[:, 1], -e[:, 0]], axis=1)
            # hypot does not underflow (a 1e-300 m edge keeps its direction); a zero-length edge (a
            # repeated vertex) has no normal, and its NaN axis would make every overlap test pass
            ln = np.hypot(n[:, 0], n[:, 1])
            keep = ln > 0.0
            axes.append(n[keep] / ln[keep, None])
    if len(a) == 1 and len(b) == 1:
        d = b[0] - a[0]
        nd = float(np.linalg.norm(d))
        return 0.0 if nd == 0.0 else -nd
    if len(a) == 1 or len(b) == 1:
        # Point against polygon: the axis through the closest point is the missing separating axis.
        p, poly = (a, b) if len(a) == 1 else (b, a)
        dist, q = _point_segment(p, *_segments(poly))
        j = int(np.argmin(dist[0]))
        if dist[0, j] > 0:
            axes.append(((q[0, j] - p[0]) / dist[0, j])[None, :])
    ax = np.concatenate(axes, axis=0) if axes else np.zeros((0, 2))
    if len(ax) == 0:  # cores without a single edge: compare their bounding boxes
        ax = np.eye(2)
    pa, pb = a @ ax.T, b @ ax.T
    overlap = np.minimum(pa.max(0) - pb.min(0), pb.max(0) - pa.min(0))
    return float(overlap.min())


def closest_points(a: Shape2d, b: Shape2d) -> tuple[float, np.ndarray, np.ndarray]:
    """Signed clearance between two shapes and their closest points (p_a on a, p_b on b).

    Exact for disjoint cores; for intersecting cores the clearance is minus the SAT penetration
    depth (minus the radii) and the points are the core centroids.
    """
    A, B = a.core_W, b.core_W
    pen = sat_penetration(A, B)
    if pen >= 0.0:
        return -pen - a.rho - b.rho, A.mean(0), B.mean(0)
    d1, q1 = _point_segment(A, *_segments(B))  # A vertices to B edges
    d2, q2 = _point_segment(B, *_segments(A))  # B vertices to A edges
    i1 = np.unravel_index(np.argmin(d1), d1.shape)
    i2 = np.unravel_index(np.argmin(d2), d2.shape)
    if d1[i1] <= d2[i2]:
        dist, pa, pb = float(d1[i1]), A[i1[0]], q1[i1]
    else:
        dist, pa, pb = float(d2[i2]), q2[i2], B[i2[0]]
    u = (pb - pa) / dist
    return dist - a.rho - b.rho, pa + a.rho * u, pb - b.rho * u


def distance(a: Shape2d, b: Shape2d) -> float:
    """Signed clearance between two shapes: > 0 apart, 0 touching, < 0 overlapping (minus the
    penetration depth of intersecting cores, as `closest_points`). Disjoint cores take the
    compiled vertex-edge distance (the checks of a running rollout call this often)."""
    d, intersect = kn.core_clearance(np.ascontiguousarray(a.core_W, dtype=float), np.ascontiguousarray(b.core_W, dtype=float))
    if intersect:
        return closest_points(a, b)[0]
    return d - a.rho - b.rho


def overlapping(clearance: float) -> bool:
    """Whether a signed clearance [m] (> 0 apart, 0 touching, < 0 inside) is an overlap: more than
    OVERLAP_TOL in. Touching, and float noise of a touch, is not."""
    return clearance < -OVERLAP_TOL


def overlap_depth(a: Shape2d, b: Shape2d) -> float:
    """How far two shapes overlap (> 0) or how far apart they are (< 0)."""
    return -distance(a, b)


def point_distance(s: Shape2d, p: Sequence[float]) -> float:
    """Signed distance from a point to a shape: negative inside."""
    return distance(s, disk(p, 0.0))


def wall_distances(s: Shape2d, size: Sequence[float]) -> np.ndarray:
    """Clearances from a shape to the four sides of the room [0, X] x [0, Y]: left, bottom, right, top."""
    c = s.core_W
    X, Y = size
    return np.array([c[:, 0].min(), c[:, 1].min(), X - c[:, 0].max(), Y - c[:, 1].max()]) - s.rho


def gap_width(scene: Scene, names: tuple[str, str], poses: dict | None = None) -> float:
    """Clearance [m] between two obstacles, or an obstacle and a wall side ("wall:left", ...; the
    nearest side for plain "wall"), at their poses in `scene` or in `poses` ({name: pose}) when given."""
    def at(name: str) -> Shape2d:
        o = scene.obstacle(name)
        return shape2d(o, None if poses is None else poses.get(name, o.pose))

    a = at(names[0])
    if is_wall(names[1]):
        side = wall_side(names[1])
        d = wall_distances(a, scene.workspace.size)
        return float(d[side] if side is not None else d.min())
    return distance(a, at(names[1]))


def bounds(s: Shape2d) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds (lower, upper corner) of an exact planar shape [m]."""
    return s.core_W.min(0) - s.rho, s.core_W.max(0) + s.rho


def inside_room(o: Obstacle, size: Sequence[float], tol: float = 0.02) -> bool:
    """Whether an obstacle's footprint lies inside the room [0, X] x [0, Y] (to `tol` [m])."""
    lo, hi = bounds(shape2d(o))
    return lo[0] >= -tol and lo[1] >= -tol and hi[0] <= size[0] + tol and hi[1] <= size[1] + tol


def twist_motion(pose: Sequence[float], twist_W: Sequence[float], t: float
                 ) -> tuple[list[float], tuple[float, float, float]]:
    """A body's pose and world twist after moving for t [s] at a constant body-fixed twist that is
    `twist_W` (vx, vy, w at the body origin, world frame) at the start: the origin's velocity turns
    with the body."""
    x0, y0, th0 = pose
    vx, vy, w = twist_W
    if abs(w) < 1e-9:
        return [x0 + vx * t, y0 + vy * t, th0], (vx, vy, w)
    a = w * t
    c, s = math.sin(a) / w, (1 - math.cos(a)) / w
    moved = [x0 + vx * c - vy * s, y0 + vx * s + vy * c, th0 + a]
    ca, sa = math.cos(a), math.sin(a)
    return moved, (ca * vx - sa * vy, sa * vx + ca * vy, w)
