"""Vectorised exact geometry over all obstacles of a scene at once (numpy, no Python loops per pair).

Shapes are padded to K vertices (a point core repeats its centre, a polygon its last vertex, which
adds zero-length edges that change no distance). Used by the clearance graph, which must answer in
about a millisecond.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pichs_drake import geometry as geo
from pichs_drake.scene import Scene


@dataclass
class ShapeArrays:
    """World-frame cores of n obstacles: V (n, K, 2) padded CCW vertices, rho (n,), k (n,) counts."""

    V: np.ndarray
    rho: np.ndarray
    k: np.ndarray
    body: np.ndarray  # (n, K, 2) body-frame cores, to re-pose cheaply
    poses: np.ndarray  # (n, 3)

    @staticmethod
    def from_scene(scene: Scene) -> "ShapeArrays":
        cores = [geo.core_vertices_B(o) for o in scene.obstacles]
        K = max([len(c) for c in cores] + [1])
        n = len(cores)
        body = np.zeros((n, K, 2))
        for i, c in enumerate(cores):
            body[i, :len(c)] = c
            body[i, len(c):] = c[-1]
        rho = np.array([float(o.radius) if o.shape == "cylinder" else 0.0 for o in scene.obstacles])
        k = np.array([len(c) for c in cores], dtype=int)
        poses = np.array([o.pose for o in scene.obstacles], dtype=float).reshape(n, 3)
        sa = ShapeArrays(np.zeros_like(body), rho, k, body, poses)
        sa.set_poses(np.arange(n), poses)
        return sa

    def set_poses(self, idx: np.ndarray, poses: np.ndarray) -> None:
        """Move obstacles `idx` to `poses` (m x 3)."""
        poses = np.asarray(poses, float).reshape(-1, 3)
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        B = self.body[idx]
        self.V[idx, :, 0] = c[:, None] * B[:, :, 0] - s[:, None] * B[:, :, 1] + poses[:, 0:1]
        self.V[idx, :, 1] = s[:, None] * B[:, :, 0] + c[:, None] * B[:, :, 1] + poses[:, 1:2]
        self.poses[idx] = poses

    @property
    def centroids(self) -> np.ndarray:
        """A point inside each core (vertex mean of the unpadded core)."""
        K = self.V.shape[1]
        mask = np.arange(K)[None, :] < self.k[:, None]
        return (self.V * mask[..., None]).sum(1) / self.k[:, None]

    def bounding_radius(self) -> np.ndarray:
        return np.linalg.norm(self.V - self.centroids[:, None, :], axis=2).max(1) + self.rho


def _seg_point(P: np.ndarray, A: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Broadcast point-segment distance: P (..., 2), segments A + t D (..., 2) -> dist, closest point.

    Written per component: numpy reductions over a length-2 axis are slow."""
    px, py, ax, ay, dx, dy = P[..., 0], P[..., 1], A[..., 0], A[..., 1], D[..., 0], D[..., 1]
    dd = dx * dx + dy * dy
    t = ((px - ax) * dx + (py - ay) * dy) / np.where(dd > 0, dd, 1.0)
    t = np.clip(t, 0.0, 1.0)
    qx, qy = ax + t * dx, ay + t * dy
    ex, ey = px - qx, py - qy
    return np.sqrt(ex * ex + ey * ey), np.stack([qx, qy], axis=-1)


def pair_distances(sa: ShapeArrays, I: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clearances of obstacle pairs (I[m], J[m]) and their closest points (m, 2) each.

    Exact for disjoint cores (vertex-edge distances both ways); a vertex of one core inside the
    other (interpenetration) gives a negative clearance."""
    A, B = sa.V[I], sa.V[J]  # (m, K, 2)
    EA, EB = np.roll(A, -1, axis=1) - A, np.roll(B, -1, axis=1) - B
    d1, q1 = _seg_point(A[:, :, None, :], B[:, None, :, :], EB[:, None, :, :])  # A verts x B edges
    d2, q2 = _seg_point(B[:, :, None, :], A[:, None, :, :], EA[:, None, :, :])  # B verts x A edges
    m, K = A.shape[0], A.shape[1]
    f1, f2 = d1.reshape(m, -1), d2.reshape(m, -1)
    i1, i2 = f1.argmin(1), f2.argmin(1)
    r = np.arange(m)
    m1, m2 = f1[r, i1], f2[r, i2]
    use1 = m1 <= m2
    pa = np.where(use1[:, None], A[r, i1 // K], q2.reshape(m, -1, 2)[r, i2])
    pb = np.where(use1[:, None], q1.reshape(m, -1, 2)[r, i1], B[r, i2 // K])
    dist = np.minimum(m1, m2)
    u = (pb - pa) / np.where(dist > 0, dist, 1.0)[:, None]
    ra, rb = sa.rho[I], sa.rho[J]
    clear = dist - ra - rb
    close = np.nonzero(clear < 0.05)[0]  # interpenetration is only possible for pairs this close
    if len(close):
        inside = _vertices_inside(A[close], B[close], sa.k[J[close]]) | \
            _vertices_inside(B[close], A[close], sa.k[I[close]])
        clear[close] = np.where(inside, -np.abs(clear[close]) - 1e-9, clear[close])
    return clear, pa + ra[:, None] * u, pb - rb[:, None] * u


def _vertices_inside(P: np.ndarray, C: np.ndarray, kC: np.ndarray) -> np.ndarray:
    """Whether any vertex of P (m, K, 2) lies strictly inside polygon C (m, K, 2) with >= 3 vertices."""
    E = np.roll(C, -1, axis=1) - C  # (m, K, 2)
    rel = P[:, :, None, :] - C[:, None, :, :]  # (m, Kp, Kc, 2)
    cross = E[:, None, :, 0] * rel[..., 1] - E[:, None, :, 1] * rel[..., 0]
    zero_edge = ((E[..., 0] == 0) & (E[..., 1] == 0))[:, None, :]
    inside = np.all((cross > 1e-9) | zero_edge, axis=2)
    return inside.any(1) & (kC >= 3)


def point_distances(sa: ShapeArrays, P: np.ndarray) -> np.ndarray:
    """Signed clearance (p, n) from points P (p, 2) to every obstacle (negative inside)."""
    I = np.repeat(np.arange(len(P)), len(sa.rho))
    J = np.tile(np.arange(len(sa.rho)), len(P))
    return point_pair_distances(sa, P[I], J).reshape(len(P), len(sa.rho))


def point_pair_distances(sa: ShapeArrays, P: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Signed clearance from points P (m, 2) to obstacles J (m,) (negative inside)."""
    A = sa.V[J]  # (m, K, 2)
    E = np.roll(A, -1, axis=1) - A
    d, _ = _seg_point(P[:, None, :], A, E)
    d = d.min(1) - sa.rho[J]
    rel = P[:, None, :] - A
    cross = E[..., 0] * rel[..., 1] - E[..., 1] * rel[..., 0]
    zero_edge = (E[..., 0] == 0) & (E[..., 1] == 0)
    inside = np.all((cross > 0) | zero_edge, axis=1) & (sa.k[J] >= 3)
    return np.where(inside, -d, d)


def min_clearance_below(sa: ShapeArrays, P: np.ndarray, r: float, centroids: np.ndarray,
                        bound: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray:
    """Whether each point (p, 2) lies closer than r to some obstacle (bounding-circle prefilter).

    `skip` (p, s) lists obstacles known to be clear of each point (-1 for none)."""
    dx = P[:, 0:1] - centroids[None, :, 0]
    dy = P[:, 1:2] - centroids[None, :, 1]
    lim = (bound + r)[None, :]
    near = dx * dx + dy * dy < lim * lim
    if skip is not None:
        rows = np.repeat(np.arange(len(P)), skip.shape[1])
        cols = skip.ravel()
        keep = cols >= 0
        near[rows[keep], cols[keep]] = False
    I, J = np.nonzero(near)
    out = np.zeros(len(P), bool)
    if len(I):
        d = point_pair_distances(sa, P[I], J)
        np.logical_or.at(out, I[d < r], True)
    return out


def ray_exit(V: np.ndarray, R: np.ndarray, base: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Largest s >= 0 with base + s u inside core V (p, K, 2) grown by R (p,); u unit (p, 2).

    The grown convex core is the union of its vertex disks and edge rectangles, so the exit of a ray
    that starts inside is the largest exit among those pieces (-inf for pieces it never meets)."""
    ux, uy = u[:, 0:1], u[:, 1:2]
    rx, ry = base[:, 0:1] - V[..., 0], base[:, 1:2] - V[..., 1]  # (p, K)
    Rc = R[:, None]
    b = rx * ux + ry * uy
    disc = b * b - (rx * rx + ry * ry - Rc * Rc)
    s_disk = np.where(disc >= 0, -b + np.sqrt(np.maximum(disc, 0.0)), -np.inf)
    Ex = np.roll(V[..., 0], -1, axis=1) - V[..., 0]
    Ey = np.roll(V[..., 1], -1, axis=1) - V[..., 1]
    L = np.sqrt(Ex * Ex + Ey * Ey)
    ok = L > 1e-12
    Ls = np.where(ok, L, 1.0)
    ex, ey = Ex / Ls, Ey / Ls
    lo = np.full(L.shape, -np.inf)
    hi = np.full(L.shape, np.inf)
    # across the edge: |n . (x - v)| <= R; along it: 0 <= e . (x - v) <= L
    for alpha, beta, a_lo, a_hi in ((ey * rx - ex * ry, ey * ux - ex * uy, -Rc, Rc),
                                    (ex * rx + ey * ry, ex * ux + ey * uy, 0.0, L)):
        small = np.abs(beta) < 1e-12
        bs = np.where(small, 1.0, beta)
        t1, t2 = (a_lo - alpha) / bs, (a_hi - alpha) / bs
        inside = (alpha >= a_lo) & (alpha <= a_hi)
        lo = np.maximum(lo, np.where(small, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2)))
        hi = np.minimum(hi, np.where(small, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2)))
    s_rect = np.where(ok & (lo <= hi), hi, -np.inf)
    return np.maximum(s_disk.max(1), s_rect.max(1))


def closest_on(sa: ShapeArrays, P: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from points P (m, 2) to the cores of obstacles J (m,) and the closest core points."""
    A = sa.V[J]
    E = np.roll(A, -1, axis=1) - A
    d, Q = _seg_point(P[:, None, :], A, E)
    k = d.argmin(1)
    r = np.arange(len(P))
    return d[r, k], Q[r, k]


def lens_tips(sa: ShapeArrays, I: np.ndarray, J: np.ndarray, x0: np.ndarray, r: float,
              iterations: int = 8) -> np.ndarray:
    """Points at clearance exactly r from both obstacles I and J (m,), by Newton from x0 (m, 2).

    Used for the corners of a passage's lens (where both grown boundaries meet). Rows whose two
    gradients are parallel keep their current estimate."""
    x = x0.copy()
    for _ in range(iterations):
        du, qu = closest_on(sa, x, I)
        dv, qv = closest_on(sa, x, J)
        gu = (x - qu) / np.maximum(du, 1e-12)[:, None]
        gv = (x - qv) / np.maximum(dv, 1e-12)[:, None]
        fu, fv = du - sa.rho[I] - r, dv - sa.rho[J] - r
        det = gu[:, 0] * gv[:, 1] - gu[:, 1] * gv[:, 0]
        ok = np.abs(det) > 1e-6
        dets = np.where(ok, det, 1.0)
        dx = -(gv[:, 1] * fu - gu[:, 1] * fv) / dets
        dy = -(-gv[:, 0] * fu + gu[:, 0] * fv) / dets
        step = np.stack([dx, dy], axis=1)
        n = np.linalg.norm(step, axis=1)
        step *= np.minimum(1.0, 0.25 / np.maximum(n, 1e-12))[:, None]
        x = np.where(ok[:, None], x + step, x)
        if float(np.abs(np.where(ok, np.maximum(np.abs(fu), np.abs(fv)), 0.0)).max(initial=0.0)) < 1e-7:
            break
    return x
