"""The presearch of PICHS: a cost-to-go map from anywhere in the room to the vehicle's goal.

On a grid, a cell is where the vehicle's centre could be. Entering a cell costs the vehicle's
travel time, plus, for every movable obstacle closer than W/2 to the cell's centre, the time and
weighted work to slide that obstacle out of the way over one cell (mu m g per metre); a cell
blocked by a fixed obstacle or a wall cannot be entered. Blocked means closer than W/2 less half
a cell: a passage among fixed obstacles just wider than W leaves the vehicle's centre a strip
narrower than a cell, which may hold no cell centre, and the presearch must not close what the
clearance graph leaves open. Dijkstra from the goal gives C_pre for any gap: the cost to go from
its far side, i.e. the downstream gap-crossing cost weighted by widening effort.
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene


class CostToGo:
    """Grid cost-to-go map [s] to the vehicle's goal: travel time plus alpha [s/J] x work to push obstacles away."""

    def __init__(self, scene: Scene, grid_m: float, alpha_s_per_J: float, vehicle_speed_mps: float,
                 push_speed_mps: float):
        X, Y = scene.workspace.size
        nx, ny = max(2, int(math.ceil(X / grid_m))), max(2, int(math.ceil(Y / grid_m)))
        self._h = (X / nx, Y / ny)
        self._n = (nx, ny)
        xs = (np.arange(nx) + 0.5) * self._h[0]
        ys = (np.arange(ny) + 0.5) * self._h[1]
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        P = np.column_stack([gx.ravel(), gy.ravel()])
        R = scene.vehicle.radius
        h = min(self._h)
        R_fixed = R - 0.5 * max(self._h)  # blocked by fixed geometry: no cell centre in the strip of a W-wide passage
        cost = np.full(len(P), h / vehicle_speed_mps)
        wall = (P[:, 0] < R_fixed) | (P[:, 1] < R_fixed) | (P[:, 0] > X - R_fixed) | (P[:, 1] > Y - R_fixed)
        cost[wall] = np.inf
        pts = shapely.points(P)
        ph = scene.physics
        for o in scene.obstacles:
            fp = geo.footprint(o)
            x0, y0, x1, y1 = fp.bounds  # only cells within R of its bounding box can be near it
            box = np.flatnonzero((P[:, 0] > x0 - R) & (P[:, 0] < x1 + R) & (P[:, 1] > y0 - R) & (P[:, 1] < y1 + R))
            dist = shapely.distance(pts[box], fp)
            if not o.movable:
                cost[box[dist < R_fixed]] = np.inf
            else:
                near = box[dist < R]
                cost[near] += h / push_speed_mps + alpha_s_per_J * ph.mu_ground * o.mass * ph.gravity * h
        self.cell_cost = cost.reshape(nx, ny)
        idx = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, w = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = idx[max(0, -dx):nx - max(0, dx), max(0, -dy):ny - max(0, dy)]
            b = idx[max(0, dx):nx - max(0, -dx) or None, max(0, dy):ny - max(0, -dy) or None]
            a, b = a.ravel(), b.ravel()
            ca, cb = cost[a], cost[b]
            ok = np.isfinite(ca) & np.isfinite(cb)
            step = math.hypot(dx * self._h[0], dy * self._h[1]) / h
            rows += [a[ok], b[ok]]
            cols += [b[ok], a[ok]]
            w += [0.5 * (ca[ok] + cb[ok]) * step] * 2
        G = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(nx * ny, nx * ny))
        goal = self._cell(scene.vehicle.goal)
        self.to_go = dijkstra(G.tocsr(), indices=goal).reshape(nx, ny) if np.isfinite(cost[goal]) else \
            np.full((nx, ny), np.inf)

    def _cell(self, p) -> int:
        i = min(self._n[0] - 1, max(0, int(p[0] / self._h[0])))
        j = min(self._n[1] - 1, max(0, int(p[1] / self._h[1])))
        return i * self._n[1] + j

    def at(self, p) -> float:
        """Cost to go [s] from point p (inf when the goal cannot be reached from there)."""
        c = self._cell(p)
        return float(self.to_go.ravel()[c])
