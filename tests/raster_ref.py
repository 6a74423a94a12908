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


def labels_at(scene, width: float, d=None, cell: float = CELL_M):
    """Connected components of the free cells, and the labels at the start and goal."""
    if d is None:
        d, _, _ = clearance(scene, cell)
    labels, _ = ndimage.label(d > width / 2)

    def label_at(x, y):
        i, j = int(y / cell), int(x / cell)
        return labels[min(i, labels.shape[0] - 1), min(j, labels.shape[1] - 1)]

    return labels, label_at(*scene.vehicle.start), label_at(*scene.vehicle.goal)


def connected_at(scene, width: float, d, cell: float = CELL_M) -> bool:
    _, a, b = labels_at(scene, width, d, cell)
    return bool(a and a == b)


def start_area(scene, width: float, cell: float = CELL_M) -> float:
    """Area [m^2] of the free region the vehicle's centre can reach from its start."""
    labels, a, _ = labels_at(scene, width, None, cell)
    return float((labels == a).sum() * cell * cell) if a else 0.0


def geodesic_length(scene, width: float, cell: float = 0.02) -> float:
    """Shortest start-goal path length [m] for the vehicle's centre on an 8-connected raster
    (over-estimates the true length by at most about 8 %); inf when not connected."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    d, xs, ys = clearance(scene, cell)
    free = np.pad(d > width / 2, 1)  # a blocked border: every neighbour index below is in range
    ii, jj = np.nonzero(free)
    ids = np.full(free.shape, -1)
    ids[ii, jj] = np.arange(len(ii))  # the free cells, numbered
    src, dst, w = [], [], []
    for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):  # each undirected neighbour pair once
        nb = ids[ii + di, jj + dj]
        keep = nb >= 0
        src.append(ids[ii, jj][keep])
        dst.append(nb[keep])
        w.append(np.full(keep.sum(), cell * math.hypot(di, dj)))
    G = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(len(ii), len(ii))).tocsr()
    ny, nx = d.shape

    def node(p):
        return ids[min(int(p[1] / cell), ny - 1) + 1, min(int(p[0] / cell), nx - 1) + 1]

    a, b = node(scene.vehicle.start), node(scene.vehicle.goal)
    if a < 0 or b < 0:
        return math.inf
    return float(dijkstra(G, directed=False, indices=a)[b])
