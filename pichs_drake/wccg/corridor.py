"""A W-clear corridor polyline from the vehicle's start to its goal, when one exists.

The free region for the vehicle's centre (room shrunk by W/2 minus obstacles grown by W/2, with a
small extra margin so that shapely's chorded arcs never cut inside the true clearance) is
triangulated by GEOS's constrained Delaunay; a shortest path over the triangles' shared edges is
then pulled taut by greedy shortcutting inside the region. Every point of the result keeps
clearance >= W/2.
"""
from __future__ import annotations

import heapq

import numpy as np
import shapely
from shapely.geometry import LineString, Point
from shapely.ops import nearest_points

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene

QUAD_SEGS = 8
# Chords of a radius-R arc drawn with QUAD_SEGS per quarter sit R (1 - cos(pi / (4 QUAD_SEGS))) inside
# it; 3 mm covers R up to 0.6 m.
MARGIN_M = 3e-3
PORTAL_FRACTIONS = (0.15, 0.5, 0.85)  # where path nodes sit on the edges shared by two triangles


def free_polygon(scene: Scene, width: float, margin: float = MARGIN_M, grown: shapely.Geometry | None = None,
                 quad_segs: int = QUAD_SEGS) -> shapely.Geometry:
    """Where the centre of a disk of diameter `width` (+ 2 margin) may be: the room shrunk by the
    radius minus the obstacles grown by it (shapely, arcs with `quad_segs` per quarter). `grown`
    may pass that union of grown obstacles when the caller keeps it up to date."""
    X, Y = scene.workspace.size
    r = 0.5 * width + margin
    room = shapely.box(r, r, X - r, Y - r)
    if grown is None:
        if not scene.obstacles:
            return room
        grown = shapely.union_all([geo.footprint(o, quad_segs=quad_segs).buffer(r, quad_segs=quad_segs)
                                   for o in scene.obstacles])
    return room.difference(grown)


def corridor_polyline(scene: Scene, width: float) -> list[tuple[float, float]] | None:
    """Start-to-goal polyline with clearance >= width/2, or None if the two are not connected."""
    s, g = Point(scene.vehicle.start), Point(scene.vehicle.goal)
    for margin in (MARGIN_M, 5e-4):
        free = free_polygon(scene, width, margin)
        piece = _piece_with(free, s, g)
        if piece is not None:
            path = _path_in(piece, s, g)
            if path is not None:
                return path
    return None


def _piece_with(free, s: Point, g: Point):
    """The connected part of `free` holding (or nearest to) both endpoints."""
    pieces = list(getattr(free, "geoms", [free]))
    if not pieces:
        return None
    ds = [p.distance(s) for p in pieces]
    dg = [p.distance(g) for p in pieces]
    i, j = int(np.argmin(ds)), int(np.argmin(dg))
    if i != j or ds[i] > 0.01 or dg[j] > 0.01:
        return None
    return pieces[i]


def _path_in(poly, s: Point, g: Point) -> list[tuple[float, float]] | None:
    """The taut path from s to g inside `poly`, or None when its triangles hold none."""
    shapely.prepare(poly)
    a = np.array(nearest_points(poly, s)[0].coords[0]) if not poly.covers(s) else np.array(s.coords[0])
    b = np.array(nearest_points(poly, g)[0].coords[0]) if not poly.covers(g) else np.array(g.coords[0])
    if poly.covers(LineString([a, b])):
        pts = [a, b]
    else:
        pts = _triangle_path(poly, a, b)
        if pts is None:
            return None
        pts = _tighten(poly, _shortcut(poly, pts))
    out = [tuple(map(float, s.coords[0]))]
    out += [tuple(map(float, p)) for p in pts if np.linalg.norm(np.array(p) - out[-1]) > 1e-9]
    if np.linalg.norm(np.array(out[-1]) - np.array(g.coords[0])) > 1e-9:
        out.append(tuple(map(float, g.coords[0])))
    return out


def _triangle_path(poly, a: np.ndarray, b: np.ndarray) -> list[np.ndarray] | None:
    """Dijkstra over the triangles of a constrained Delaunay triangulation; the nodes are points at
    PORTAL_FRACTIONS along the segment two triangles share, linked within each triangle. Two
    triangles are neighbours when they share a segment of positive length, not only when they
    have an edge with the same two vertices: where obstacles that touch are grown, the free
    polygon's boundary has vertices a hair off a straight line, and one triangle's edge can be two
    edges of its neighbour (that gap once left start and goal unlinked and the path was the
    straight line through a wall). None when no path links a to b."""
    tris = [t for t in shapely.constrained_delaunay_triangles(poly).geoms if t.area > 0]
    tree = shapely.STRtree(tris)
    ka = int(tree.query_nearest(Point(a))[0])
    kb = int(tree.query_nearest(Point(b))[0])
    if ka == kb:
        return [a, b]
    pos: list[np.ndarray] = [a, b]  # node 0 = start, 1 = goal
    tri_nodes: dict[int, list[int]] = {ka: [0], kb: [1]}
    bounds = [t.buffer(1e-9) for t in tris]
    for i, t in enumerate(tris):
        for j in tree.query(bounds[i]):
            j = int(j)
            if j <= i:
                continue
            shared = t.intersection(tris[j])
            if shared.length <= 1e-9:
                continue
            line = max(getattr(shared, "geoms", [shared]), key=lambda g: g.length)
            if not isinstance(line, LineString):
                continue
            p0, p1 = np.array(line.coords[0]), np.array(line.coords[-1])
            for f in PORTAL_FRACTIONS:
                pos.append(p0 + f * (p1 - p0))
                tri_nodes.setdefault(i, []).append(len(pos) - 1)
                tri_nodes.setdefault(j, []).append(len(pos) - 1)
    P = np.array(pos)
    nbrs: list[list[int]] = [[] for _ in pos]
    for nodes in tri_nodes.values():
        for u in nodes:
            nbrs[u].extend(v for v in nodes if v != u)
    dist = np.full(len(pos), np.inf)
    dist[0] = 0.0
    prev = np.full(len(pos), -1)
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if u == 1:
            break
        if d > dist[u]:
            continue
        vs = nbrs[u]
        nd = d + np.linalg.norm(P[vs] - P[u], axis=1)
        for v, dv in zip(vs, nd.tolist()):
            if dv < dist[v]:
                dist[v] = dv
                prev[v] = u
                heapq.heappush(heap, (dv, v))
    if prev[1] < 0:
        return None
    path = [1]
    while path[-1] != 0:
        path.append(int(prev[path[-1]]))
    return [P[k] for k in reversed(path)]


def _tighten(poly, pts: list[np.ndarray], passes: int = 30) -> list[np.ndarray]:
    """Pull interior waypoints toward their neighbours' midpoint while both segments stay free,
    then drop waypoints that became redundant: a cheap taut string in the chosen channel."""
    pts = [np.asarray(p, float) for p in pts]
    for _ in range(passes):
        moved = 0.0
        for i in range(1, len(pts) - 1):
            target = 0.5 * (pts[i - 1] + pts[i + 1])
            for frac in (0.5, 0.25, 0.1):
                cand = pts[i] + frac * (target - pts[i])
                if poly.covers(LineString([pts[i - 1], cand, pts[i + 1]])):
                    moved = max(moved, float(np.linalg.norm(cand - pts[i])))
                    pts[i] = cand
                    break
        pts = _shortcut(poly, pts)
        if moved < 1e-3:
            break
    return pts


def _shortcut(poly, pts: list[np.ndarray]) -> list[np.ndarray]:
    """Greedy string pulling: from each kept point jump to the farthest point still in sight."""
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not poly.covers(LineString([pts[i], pts[j]])):
            j -= 1
        out.append(pts[j])
        i = j
    return out
