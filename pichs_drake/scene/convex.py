"""Outlines drawn by other tools as obstacles of the format: convex pieces, boxes where they are
rectangles, and the cells of an occupancy grid merged into few rectangles.

The format allows only convex, counter-clockwise polygons without collinear vertices (docs/
scenario-format.md). A floor plan's walls are rarely that: an L-shaped wall, a room outline with a
doorway, pieces that overlap at the corners. `convex_pieces` cuts any polygon (holes allowed) into
convex parts by straight cuts along the walls' own edges at its reflex corners (an L is two
rectangles), falling back to a constrained Delaunay triangulation whose triangles are merged while
the union stays convex (Hertel-Mehlhorn style: a few parts, not the fewest).
`outline_obstacle` turns one convex outline into an Obstacle: a box when it is a rectangle (any
rotation), else a polygon about its centroid. `grid_rectangles` covers the True cells of a grid by
maximal rectangles, greedily (row by row, widest first): a wall of a map is one box, not thousands
of cells. Pure geometry; the importers (apps/) read the files.
"""
from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.ops
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from pichs_drake.scene.model import Obstacle

CONVEX_TOL = 1e-9  # [m^2 per m^2] a union counts as convex when its hull is this much larger at most
SIMPLIFY_M = 1e-4  # [m] vertices closer than this to the line through their neighbours are dropped
RIGHT_ANGLE_TOL = 1e-6  # [-] |cos| of a corner below this: a right angle


def is_convex(poly: Polygon) -> bool:
    """Whether a geometry is one polygon without holes that equals its convex hull, up to
    CONVEX_TOL of its area."""
    if not isinstance(poly, Polygon) or len(poly.interiors):
        return False
    return poly.convex_hull.area - poly.area <= CONVEX_TOL * max(poly.area, 1e-12)


def convex_pieces(poly: Polygon) -> list[Polygon]:
    """Convex polygons whose union is `poly` (holes allowed) and which overlap at most on their
    edges; `poly` itself when it is convex. A polygon with a hole is cut through the hole; one
    with a reflex vertex along the extension of an edge at it (an L-shaped wall becomes two
    rectangles), until every piece is convex; a piece no such cut divides is triangulated and its
    triangles merged back into convex parts (`triangle_pieces`)."""
    poly = poly.simplify(SIMPLIFY_M)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    todo = [g for g in getattr(poly, "geoms", [poly]) if isinstance(g, Polygon) and g.area > 0]
    out: list[Polygon] = []
    while todo:
        p = todo.pop()
        if is_convex(p):
            out.append(p)
            continue
        parts = _cut(p)
        if parts is None:
            out.extend(triangle_pieces(p))
        else:
            todo.extend(parts)
    return out


def _cut(p: Polygon) -> list[Polygon] | None:
    """Two or more pieces of a non-convex polygon cut by one straight line: through its first hole,
    else along an edge's extension at a reflex vertex; None when no such line divides it."""
    x0, y0, x1, y1 = p.bounds
    reach = 4.0 * (x1 - x0 + y1 - y0) + 1.0
    lines = []
    if p.interiors:
        c = np.asarray(Polygon(p.interiors[0]).representative_point().coords[0])
        lines.append([(x0 - 1.0, c[1]), (x1 + 1.0, c[1])])
    V = np.asarray(orient(Polygon(p.exterior), 1.0).exterior.coords)[:-1]
    n = len(V)
    for i in range(n):
        a, b, c = V[i - 1], V[i], V[(i + 1) % n]
        e1, e2 = b - a, c - b
        if e1[0] * e2[1] - e1[1] * e2[0] < 0:  # a reflex corner of a CCW ring
            for d in (e1, -e2):
                L = float(np.linalg.norm(d))
                if L > 0:
                    lines.append([tuple(b), tuple(b + d / L * reach)])
    for line in lines:
        pieces = [g for g in shapely.ops.split(p, shapely.LineString(line)).geoms
                  if isinstance(g, Polygon) and g.area > 1e-12]
        if len(pieces) > 1:
            return pieces
    return None


def triangle_pieces(poly: Polygon) -> list[Polygon]:
    """Convex parts of a polygon: its constrained Delaunay triangles (GEOS), merged neighbour by
    neighbour (a shared edge) while the union stays convex."""
    pieces = [t for t in shapely.constrained_delaunay_triangles(poly).geoms if t.area > 0]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                if pieces[i].intersection(pieces[j]).length <= SIMPLIFY_M:
                    continue
                u = shapely.union(pieces[i], pieces[j]).simplify(SIMPLIFY_M)
                if isinstance(u, Polygon) and is_convex(u):
                    pieces[i] = u
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces


def ccw_vertices(poly: Polygon) -> np.ndarray:
    """The exterior of a polygon as CCW vertices (n, 2), without the closing repeat and without
    vertices on the line through their neighbours."""
    ring = np.asarray(orient(poly, 1.0).exterior.coords)[:-1]
    keep = []
    n = len(ring)
    for i in range(n):
        a, b, c = ring[i - 1], ring[i], ring[(i + 1) % n]
        e1, e2 = b - a, c - b
        cross = e1[0] * e2[1] - e1[1] * e2[0]
        if abs(cross) > SIMPLIFY_M * max(np.linalg.norm(e1) + np.linalg.norm(e2), 1e-12) and np.linalg.norm(e1) > 0:
            keep.append(b)
    return np.array(keep)


def outline_obstacle(name: str, poly: Polygon, movable: bool, mass: float, digits: int = 6) -> Obstacle:
    """The obstacle of one convex outline (world frame [m]): a box at its centre (its angle in
    [0, pi/2)) when it is a rectangle; else a polygon with body-frame vertices about its centroid.
    Coordinates rounded to `digits` decimals (micrometres by default)."""
    V = ccw_vertices(poly)
    if len(V) < 3:
        raise ValueError(f"the outline of {name} has {len(V)} corners: no area")
    if len(V) == 4:
        e = np.roll(V, -1, axis=0) - V
        L = np.linalg.norm(e, axis=1)
        cos = [abs(float(e[i] @ e[(i + 1) % 4])) / (L[i] * L[(i + 1) % 4]) for i in range(4)]
        if max(cos) < RIGHT_ANGLE_TOL:
            c = V.mean(axis=0)
            th = math.atan2(e[0, 1], e[0, 0]) % math.pi  # a box is symmetric: its angle in [0, pi/2)
            sx, sy = float(L[0]), float(L[1])
            if th >= 0.5 * math.pi - 1e-12:
                th, sx, sy = th - 0.5 * math.pi, sy, sx
            th = 0.0 if abs(th) < 1e-12 else th
            return Obstacle(name=name, shape="box", pose=(round(float(c[0]), digits), round(float(c[1]), digits),
                                                          round(th, 9)),
                            mass=mass, movable=movable, size=(round(sx, digits), round(sy, digits)))
    c = np.asarray(poly.centroid.coords[0])
    c = np.round(c, digits)
    verts = tuple((round(float(x), digits), round(float(y), digits)) for x, y in V - c)
    return Obstacle(name=name, shape="polygon", pose=(float(c[0]), float(c[1]), 0.0), mass=mass, movable=movable,
                    vertices=verts)


def grid_rectangles(cells: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Rectangles (row0, col0, row1, col1), end exclusive, that cover the True cells of a 2-D grid
    exactly and do not overlap: from each uncovered True cell in row-major order, as wide as the
    row allows, then as many rows down as the whole width allows."""
    todo = np.asarray(cells, bool).copy()
    rows, cols = todo.shape
    out = []
    for r in range(rows):
        c = 0
        while c < cols:
            if not todo[r, c]:
                c += 1
                continue
            c1 = c
            while c1 < cols and todo[r, c1]:
                c1 += 1
            r1 = r + 1
            while r1 < rows and todo[r1, c:c1].all():
                r1 += 1
            todo[r:r1, c:c1] = False
            out.append((r, c, r1, c1))
            c = c1
    return out
