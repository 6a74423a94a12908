"""Quasi-static planar mechanics of a pushed obstacle: the floor's friction wrench for a twist, the
ellipsoidal limit surface and its inverse, and the wrench map of a contact force.

Frames and conventions: body frame B at the obstacle's pose origin; a twist v_B = (vx, vy, w) is
the velocity of that origin and the angular rate; a wrench (fx, fy, tau) acts at (tau about) the
origin. Uniform pressure over the footprint, Coulomb friction mu_ground.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.kernels import friction_wrench
from pichs_drake.scene.model import Obstacle

GRID_N = 36  # sample points per side of the footprint bounding box (disk torque within 0.1 %)


@dataclass(frozen=True)
class FrictionPatch:
    """Footprint samples p_B (N, 2) of equal weight, the normal load and friction."""

    p_B: np.ndarray
    mass_kg: float
    mu: float
    gravity: float = 9.81
    px: np.ndarray = field(init=False, repr=False)  # [m] the samples' x, contiguous (for the kernel)
    py: np.ndarray = field(init=False, repr=False)
    _centroid: np.ndarray = field(init=False, repr=False)
    _mean_arm: float = field(init=False, repr=False)

    def __post_init__(self):
        # derived once: the push controller evaluates the limit surface every control period
        c = self.p_B.mean(axis=0)
        object.__setattr__(self, "px", np.ascontiguousarray(self.p_B[:, 0]))
        object.__setattr__(self, "py", np.ascontiguousarray(self.p_B[:, 1]))
        object.__setattr__(self, "_centroid", c)
        object.__setattr__(self, "_mean_arm", float(np.linalg.norm(self.p_B - c, axis=1).mean()))

    @property
    def f_max_N(self) -> float:
        """Largest friction force: mu m g (pure translation)."""
        return self.mu * self.mass_kg * self.gravity

    @property
    def centroid_B(self) -> np.ndarray:
        """The mean of the footprint samples (body frame) [m]: the centroid under uniform pressure."""
        return self._centroid.copy()

    @property
    def tau_max_Nm(self) -> float:
        """Friction torque of a pure rotation about the centroid: mu m g * mean |p - c|."""
        return self.f_max_N * self._mean_arm


def friction_patch(o: Obstacle, mu: float, gravity: float = 9.81, n: int = GRID_N) -> FrictionPatch:
    """Cell-centred grid samples of the obstacle's footprint (body frame), uniform pressure."""
    core = geo.core_vertices_B(o)
    if o.shape == "cylinder":
        R = float(o.radius)  # type: ignore[arg-type]
        lo, hi = np.array([-R, -R]), np.array([R, R])
    else:
        lo, hi = core.min(0), core.max(0)
    h = (hi - lo) / n
    xs = lo[0] + (np.arange(n) + 0.5) * h[0]
    ys = lo[1] + (np.arange(n) + 0.5) * h[1]
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    if o.shape == "cylinder":
        keep = (pts ** 2).sum(1) <= float(o.radius) ** 2  # type: ignore[arg-type]
    else:
        e = np.roll(core, -1, axis=0) - core
        rel = pts[:, None, :] - core[None, :, :]
        keep = np.all(e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0] >= 0, axis=1)
    return FrictionPatch(pts[keep], float(o.mass), float(mu), float(gravity))


FLOOR_POINTS = 4  # equal-weight points of the floor contact that stand in for the pressure patch


def patch_quadrature_B(o: Obstacle, k: int = FLOOR_POINTS, inset_m: float = 0.0) -> np.ndarray:
    """k body-frame points (k, 2) [m] of equal weight standing in for the obstacle's uniform-pressure
    footprint (the world's floor contacts): the centroids of the footprint's k angular sectors about
    its centroid (the first sector starting on the principal axis), moved so that their mean is the
    centroid and scaled about it so that their mean distance from it is the patch's. Then a pure
    translation and a pure spin about the centroid meet exactly the uniform patch's friction force
    mu m g and torque (FrictionPatch.tau_max_Nm); other motions approximately (a few per cent of
    mu m g in the median). The scale is reduced where a point would come within inset_m of the
    footprint's edge (thin shapes)."""
    P = friction_patch(o, 1.0).p_B
    c = P.mean(axis=0)
    d = P - c
    w, V = np.linalg.eigh(d.T @ d)
    phi0 = math.atan2(V[1, -1], V[0, -1])  # the long principal axis
    ang = np.mod(np.arctan2(d[:, 1], d[:, 0]) - phi0, 2 * math.pi)
    sector = np.minimum((ang / (2 * math.pi / k)).astype(int), k - 1)
    pts = np.array([d[sector == j].mean(axis=0) if np.any(sector == j) else np.zeros(2) for j in range(k)])
    pts -= pts.mean(axis=0)
    arm = float(np.linalg.norm(d, axis=1).mean())
    scale = arm / max(float(np.linalg.norm(pts, axis=1).mean()), 1e-12)
    core = geo.core_vertices_B(o)
    for _ in range(60):  # keep every point inset_m inside the footprint
        q = c + scale * pts
        if o.shape == "cylinder":
            inside = np.hypot(q[:, 0], q[:, 1]) <= float(o.radius) - inset_m
        else:
            e = np.roll(core, -1, axis=0) - core
            nrm = np.column_stack([-e[:, 1], e[:, 0]]) / np.linalg.norm(e, axis=1, keepdims=True)
            inside = (((q[:, None, :] - core[None]) * nrm[None]).sum(-1) >= inset_m).all(axis=1)
        if inside.all():
            break
        scale *= 0.97
    return c + scale * pts


@lru_cache(maxsize=1024)
def _patch_cached(shape: str, size, vertices, radius, mass: float, mu: float, gravity: float) -> FrictionPatch:
    o = Obstacle(name="_", shape=shape, pose=(0.0, 0.0, 0.0), mass=mass, size=size, vertices=vertices, radius=radius)
    return friction_patch(o, mu, gravity)


def cached_patch(o: Obstacle, mu: float, gravity: float = 9.81) -> FrictionPatch:
    """friction_patch, cached by geometry, mass and friction (the body frame does not move)."""
    return _patch_cached(o.shape, o.size, o.vertices, o.radius, float(o.mass), float(mu), float(gravity))


def friction_wrench_B(patch: FrictionPatch, v_B: np.ndarray) -> np.ndarray:
    """Q_mu(v): the floor's wrench on the obstacle (body frame, about the origin) for twist(s) v_B.

    v_B (3,) or (k, 3). Each sample point resists its own velocity with mu m g / N; points at rest
    contribute nothing (the quasi-static limit of a rotation about a sample point)."""
    V = np.ascontiguousarray(np.atleast_2d(np.asarray(v_B, float)))
    out = friction_wrench(patch.px, patch.py, patch.f_max_N / len(patch.p_B), V)
    return out[0] if np.ndim(v_B) == 1 else out


def shift_wrench(w: np.ndarray, p_from_to: np.ndarray) -> np.ndarray:
    """The same wrench expressed about a point displaced by p (tau' = tau - p x f)."""
    fx, fy, tau = w
    return np.array([fx, fy, tau - (p_from_to[0] * fy - p_from_to[1] * fx)])


def limit_surface_wrench_B(patch: FrictionPatch, v_B: np.ndarray) -> np.ndarray:
    """Ellipsoidal limit surface: the friction wrench (body frame, about the origin) for twist v_B.

    About the centroid c the surface is (fx/fmax)^2 + (fy/fmax)^2 + (tau/tau_max)^2 = 1 and the twist
    is normal to it, so w_c = -(fmax^2 vx_c, fmax^2 vy_c, tau_max^2 w) scaled onto the surface."""
    c = patch.centroid_B
    vx, vy, w = v_B
    vc = np.array([vx - w * c[1], vy + w * c[0], w])  # velocity of the centroid
    A = np.array([patch.f_max_N ** 2, patch.f_max_N ** 2, patch.tau_max_Nm ** 2])
    g = A * vc
    scale = math.sqrt(float((g * g / A).sum()))
    if scale < 1e-15:
        return np.zeros(3)
    wc = -g / scale
    return shift_wrench(wc, -c)


def limit_surface_twist_B(patch: FrictionPatch, wrench_B: np.ndarray, speed: float = 1.0) -> np.ndarray:
    """Inverse of the ellipsoidal limit surface: the twist (body frame, at the origin) that the
    pushing wrench `wrench_B` (about the origin; it balances the friction) produces, scaled so the
    centroid moves at `speed` (or rotates at `speed` rad/s when it does not translate)."""
    c = patch.centroid_B
    wc = shift_wrench(np.asarray(wrench_B, float), c)  # pushing wrench about the centroid
    A = np.array([patch.f_max_N ** 2, patch.f_max_N ** 2, patch.tau_max_Nm ** 2])
    vc = wc / A
    lin = math.hypot(vc[0], vc[1])
    s = speed / lin if lin > 1e-12 else (speed / abs(vc[2]) if abs(vc[2]) > 1e-15 else 0.0)
    vc = vc * s
    return np.array([vc[0] + vc[2] * c[1], vc[1] - vc[2] * c[0], vc[2]])


def contact_wrench_B(p_B: np.ndarray, f_B: np.ndarray) -> np.ndarray:
    """Wrench (fx, fy, p x f) of force(s) f_B applied at point(s) p_B, about the origin."""
    p, f = np.atleast_2d(p_B), np.atleast_2d(f_B)
    return np.column_stack([f[:, 0], f[:, 1], p[:, 0] * f[:, 1] - p[:, 1] * f[:, 0]])


def twist_to_body(v_W: np.ndarray, theta: float) -> np.ndarray:
    """A planar twist (vx, vy, w) at the body origin, world frame -> body frame."""
    return np.array([*geo.rotate(v_W, -theta), v_W[2]])


def wrench_to_world(w_B: np.ndarray, theta: float) -> np.ndarray:
    """A planar wrench (fx, fy, tau) about the body origin, body frame -> world frame (yaw theta [rad])."""
    return np.array([*geo.rotate(w_B, theta), w_B[2]])
