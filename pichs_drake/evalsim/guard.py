"""The near-body guard of a reduced EvalSim rollout (`rollout._Live`): it trips when a simulated body
comes within the margin of an obstacle left out of the rollout's plant, so that leaving bodies out
never changes a verdict silently."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from pichs_drake.scene import batch as gb
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.model import Obstacle, Scene


class Guard:
    """Trips when a simulated body that has moved (more than 1 cm or 0.02 rad) is within margin_m of
    an obstacle left out of the plant: from then on the reduced rollout could differ from the full
    one. `near` collects the left-out obstacles that were approached (simulated after the
    handover). Every body's exact shape is kept in one set of arrays (robots as disks).

    A body's clearance to the left-out ones (which do not move) can shrink by no more than its
    own displacement bound |dp| + |dtheta| reach (reach: how far its shape extends from its
    origin), so after an exact check it is checked again only once it has moved its slack (that
    clearance minus margin_m): most checks are a comparison of a few numbers. The exact check:
    move the bodies due, prefilter pairs by bounding circles, exact clearances of the rest."""

    LOOKOUT_M = 0.5  # [m] clearances beyond margin + this are not computed exactly (the slack is this)

    def __init__(self, start: Scene, simulated: set[str], margin_m: float):
        left = [o for o in start.obstacles if o.name not in simulated]
        movers = [o for o in start.obstacles if o.name in simulated]
        movers += [Obstacle(r.name, "cylinder", r.pose, radius=r.radius) for r in start.robots]
        self._names = [o.name for o in left + movers]
        self._n_left = len(left)
        self._sa = gb.ShapeArrays.from_scene(replace(start, obstacles=tuple(left + movers)))
        n = len(self._names)
        self._cen, self._bound = np.zeros((n, 2)), np.zeros(n)
        kn.centres(self._sa.V, self._sa.k, self._sa.rho, np.arange(n), self._cen, self._bound)
        self._movers = np.arange(self._n_left, n)
        self._mover_names = [self._names[i] for i in self._movers]
        self._p0 = [tuple(p) for p in self._sa.poses[self._movers].tolist()]
        sa = self._sa
        reach = np.hypot(sa.body[self._movers, :, 0], sa.body[self._movers, :, 1]).max(axis=1) + sa.rho[self._movers]
        self._reach = reach.tolist()
        self._p_ref = list(self._p0)  # each mover's pose at its last exact check ...
        self._slack = [-math.inf] * len(self._movers)  # ... and how far it may move from there untested
        self._left = np.arange(self._n_left)
        self._margin = margin_m
        self.near: set[str] = set()

    @property
    def tripped(self) -> bool:
        return bool(self.near)

    def __call__(self, poses: dict) -> bool:
        due = []  # plain floats: a check is mostly this loop over a few bodies
        for r, name in enumerate(self._mover_names):
            x, y, th = poses[name]
            x0, y0, th0 = self._p0[r]
            if math.hypot(x - x0, y - y0) <= 0.01 and abs(th - th0) <= 0.02:
                continue  # not moved
            xr, yr, tr = self._p_ref[r]
            if math.hypot(x - xr, y - yr) + abs(th - tr) * self._reach[r] >= self._slack[r]:
                due.append(r)
        if not due or not self._n_left:
            return self.tripped
        P = np.array([poses[self._mover_names[r]] for r in due], dtype=float)
        rows = np.array(due, dtype=int)
        idx = self._movers[rows]
        sa = self._sa
        sa.set_poses(idx, P)
        kn.centres(sa.V, sa.k, sa.rho, idx, self._cen, self._bound)
        I = np.repeat(idx, self._n_left)
        J = np.tile(self._left, len(idx))
        lookout = self._margin + self.LOOKOUT_M
        clearance = np.full(len(idx), lookout)
        q = kn.near_pairs(self._cen, self._bound, I, J, lookout)
        if len(q):
            d, _, _ = kn.pair_clearance(sa.V, sa.E, sa.rho, sa.k, I[q], J[q])
            self.near.update(self._names[j] for j in J[q][d < self._margin])
            np.minimum.at(clearance, q // self._n_left, d)
        for r, p, c in zip(due, P.tolist(), clearance.tolist()):
            self._p_ref[r] = tuple(p)
            self._slack[r] = c - self._margin
        return self.tripped
