"""All obstacles of a scene as padded arrays, for the compiled kernels of the clearance graph.

Shapes are padded to K vertices (a point core repeats its centre, a polygon its last vertex); the
kernels read only the first k[j] vertices and edges of obstacle j.
"""
from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pichs_drake.scene import geometry as geo
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.model import Obstacle, Scene


@lru_cache(maxsize=4096)
def _core_B(shape: str, size, vertices, radius) -> np.ndarray:
    """Body-frame core of an obstacle geometry (cached: scenes repeat the same obstacles)."""
    return geo.core_vertices_B(Obstacle(name="_", shape=shape, pose=(0.0, 0.0, 0.0), size=size,
                                        vertices=vertices, radius=radius))


@dataclass
class ShapeArrays:
    """World-frame cores of n obstacles: V (n, K, 2) padded CCW vertices, rho (n,), k (n,) counts."""

    V: np.ndarray
    rho: np.ndarray
    k: np.ndarray
    body: np.ndarray  # (n, K, 2) body-frame cores, to re-pose cheaply
    poses: np.ndarray  # (n, 3)
    E: np.ndarray | None = None  # (n, K, 2) edge vectors V[k+1] - V[k], kept with V

    @staticmethod
    def from_scene(scene: Scene) -> "ShapeArrays":
        """The padded arrays of every obstacle of `scene`, posed at its scene pose."""
        return ShapeArrays.from_obstacles(scene.obstacles)

    @staticmethod
    def from_obstacles(obstacles) -> "ShapeArrays":
        """The padded arrays of `obstacles` (a sequence of Obstacle), each at its pose."""
        cores = [_core_B(o.shape, o.size, o.vertices, o.radius) for o in obstacles]
        K = max([len(c) for c in cores] + [1])
        n = len(cores)
        body = np.zeros((n, K, 2))
        for i, c in enumerate(cores):
            body[i, :len(c)] = c
            body[i, len(c):] = c[-1]
        rho = np.array([float(o.radius) if o.shape == "cylinder" else 0.0 for o in obstacles])
        k = np.array([len(c) for c in cores], dtype=np.int64)
        poses = np.array([o.pose for o in obstacles], dtype=float).reshape(n, 3)
        sa = ShapeArrays(np.zeros_like(body), rho, k, body, poses)
        sa.set_poses(np.arange(n), poses)
        return sa

    def set_poses(self, idx: np.ndarray, poses: np.ndarray) -> None:
        """Move obstacles `idx` to `poses` (m x 3); updates V, E (compiled kernel)."""
        if self.E is None:
            self.E = np.zeros_like(self.V)
        kn.pose_cores(self.body, self.k, np.asarray(poses, float).reshape(-1, 3), np.asarray(idx, np.int64),
                   self.V, self.E)
        self.poses[idx] = poses


def obstacle_arrays(obstacles) -> tuple:
    """(ShapeArrays, centres, bounding radii) of `obstacles` at their poses (for disk_overlaps)."""
    sa = ShapeArrays.from_obstacles(obstacles)
    n = len(sa.rho)
    cen, bound = np.zeros((n, 2)), np.zeros(n)
    kn.centres(sa.V, sa.k, sa.rho, np.arange(n), cen, bound)
    return sa, cen, bound


_LAST_SCENE: list = [None, None]  # (weak reference to the last scene, its arrays)


def scene_arrays(scene: Scene):
    """(ShapeArrays, centres, bounding radii, name -> index) of a scene's obstacles at their poses,
    for read-only clearance queries (contacts, transit). Scenes are immutable, so the last one's
    arrays are kept, by identity: hashing a whole scene costs more than a query."""
    ref, arrays = _LAST_SCENE
    if ref is not None and ref() is scene:
        return arrays
    arrays = (*obstacle_arrays(scene.obstacles), {q.name: i for i, q in enumerate(scene.obstacles)})
    _LAST_SCENE[:] = [weakref.ref(scene), arrays]
    return arrays


# What a disk overlaps (disk_overlaps): nothing, or the room's wall; else an obstacle's index.
FREE, WALL_HIT = -1, -2


def disk_overlaps(arrays, size, pts, r: float, skip: np.ndarray | None = None) -> np.ndarray:
    """What a disk of radius r [m] centred at each point (p, 2) overlaps: FREE (-1), WALL_HIT (-2)
    when it leaves the room [0, X] x [0, Y], else the index of an obstacle it overlaps.

    The one test of a free disk (the vehicle's start and goal, robots, the clearance graph's free
    points): touching is free, an overlap is more than geo.OVERLAP_TOL in. `arrays` is
    (ShapeArrays, centres, bounding radii) of the obstacles (`scene_arrays(scene)[:3]`; None: no
    obstacles); `skip` (p, s) lists obstacles to ignore per point (-1 = none)."""
    P = np.ascontiguousarray(np.atleast_2d(np.asarray(pts, float)))
    r_in = float(r) - geo.OVERLAP_TOL
    X, Y = size
    out = np.full(len(P), FREE, dtype=np.int64)
    if arrays is not None and len(arrays[0].rho):
        sa, cen, bound = arrays[:3]
        skip = np.full((len(P), 1), -1, dtype=np.int64) if skip is None else np.asarray(skip, dtype=np.int64)
        out = kn.first_covering(sa.V, sa.E, sa.rho, sa.k, cen, bound, P, skip, r_in)
    inside = (P[:, 0] >= r_in) & (P[:, 1] >= r_in) & (P[:, 0] <= X - r_in) & (P[:, 1] <= Y - r_in)
    return np.where(inside, out, WALL_HIT)


def disks_free(arrays, size, pts, r: float, skip: np.ndarray | None = None) -> np.ndarray:
    """Whether a disk of radius r [m] at each point is free (see disk_overlaps)."""
    return disk_overlaps(arrays, size, pts, r, skip) == FREE
