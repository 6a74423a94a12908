"""An independent raster reference for corridor connectivity, written for the tests only.

It shares no code with the package's geometry: obstacles are rasterised point by point from the
scene's dataclasses (boxes in their body frame, polygons by half-planes, cylinders by distance), a
Euclidean distance transform gives each free cell's clearance, and connected components of
{clearance > W/2} decide whether start and goal are connected.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

CELL_M = 0.01


def occupancy(scene, cell: float = CELL_M) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Boolean grid (ny x nx) of cells whose centre lies in an obstacle, and the centre coordinates."""
    X, Y = scene.workspace.size
    xs = (np.arange(int(round(X / cell))) + 0.5) * cell
    ys = (np.arange(int(round(Y / cell))) + 0.5) * cell
    occ = np.zeros((len(ys), len(xs)), bool)
    for o in scene.obstacles:
        x0, y0, th = o.pose
        if o.shape == "box":
            reach = math.hypot(*o.size) / 2
        elif o.shape == "cylinder":
            reach = o.radius
        else:
            reach = max(math.hypot(a, b) for a, b in o.vertices)
        i0, i1 = max(0, int((y0 - reach) / cell) - 1), min(len(ys), int((y0 + reach) / cell) + 2)
        j0, j1 = max(0, int((x0 - reach) / cell) - 1), min(len(xs), int((x0 + reach) / cell) + 2)
        if i0 >= i1 or j0 >= j1:
            continue
        gx, gy = np.meshgrid(xs[j0:j1], ys[i0:i1])
        c, s = math.cos(th), math.sin(th)
        bx = c * (gx - x0) + s * (gy - y0)  # world -> body
        by = -s * (gx - x0) + c * (gy - y0)
        if o.shape == "box":
            inside = (np.abs(bx) <= o.size[0] / 2) & (np.abs(by) <= o.size[1] / 2)
        elif o.shape == "cylinder":
            inside = bx * bx + by * by <= o.radius ** 2
        else:
            inside = np.ones(gx.shape, bool)
            v = o.vertices
            for k in range(len(v)):
                (ax, ay), (qx, qy) = v[k], v[(k + 1) % len(v)]
                inside &= (qx - ax) * (by - ay) - (qy - ay) * (bx - ax) >= 0
        occ[i0:i1, j0:j1] |= inside
    return occ, xs, ys


def clearance(scene, cell: float = CELL_M) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance [m] from each cell centre to the nearest obstacle cell or the wall."""
    occ, xs, ys = occupancy(scene, cell)
    d_obs = ndimage.distance_transform_edt(~occ) * cell if occ.any() else np.full(occ.shape, np.inf)
    gx, gy = np.meshgrid(xs, ys)
    X, Y = scene.workspace.size
    d_wall = np.minimum.reduce([gx, gy, X - gx, Y - gy])
    return np.minimum(d_obs, d_wall), xs, ys


def connected(scene, width: float, cell: float = CELL_M) -> bool:
    """Whether a disk of diameter `width` can go from the vehicle's start to its goal (raster)."""
    d, xs, ys = clearance(scene, cell)
    free = d > width / 2
    labels, _ = ndimage.label(free)
    (sx, sy), (tx, ty) = scene.vehicle.start, scene.vehicle.goal

    def label_at(x, y):
        i, j = int(y / cell), int(x / cell)
        return labels[min(i, labels.shape[0] - 1), min(j, labels.shape[1] - 1)]

    a, b = label_at(sx, sy), label_at(tx, ty)
    return bool(a and a == b)
