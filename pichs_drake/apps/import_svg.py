"""`pichs import svg`: a floor plan drawn as SVG, as a scenario file (conventions: docs/import.md).

Units and axes: one SVG user unit is `scale_m` metres (default 0.001: draw in millimetres); the
room is the rectangle with id "room" if there is one, else the viewBox, else [0, width] x [0,
height]. SVG's y axis points down, the scenario's up: a point (x, y) of the drawing is
((x - x_room) s, (y_room + h_room - y) s) in the scene, the room's lower-left corner at the origin.

What each shape is: the first of its own or its groups' class words (or the word its id starts
with) among fixed/wall, movable/box, robot, start, goal, room; else its fill: grey or black (SVG's
default fill) fixed, another colour movable, white or none nothing. Shapes: rect (with any
transform), circle, ellipse with rx = ry, polygon, polyline, line (a wall as thick as its stroke),
path of straight segments (M, L, H, V, Z, absolute and relative; curves are refused). A fixed
outline that is not convex, and fixed shapes that overlap, become convex pieces
(`scene.convex`); rectangles become boxes. A movable obstacle must be convex (a box, a circle or a
convex polygon): pieces of it would move apart. Robots and the vehicle's start and goal are
circles (the start circle's diameter is the vehicle's width W unless `data-width` says it); masses
in `data-mass` [kg]. Names come from ids (others are numbered). The result is checked by the
scenario rules (`parse_scene`) before it is written.
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import shapely
import shapely.errors
from shapely.geometry import Polygon

from pichs_drake.errors import InputFileError
from pichs_drake.files import read_input
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.convex import convex_pieces, is_convex, outline_obstacle
from pichs_drake.scene.format import MAX_NAME_CHARS, RESERVED_NAMES, parse_scene, scene_to_dict
from pichs_drake.scene.model import Obstacle, Robot, Scene, Vehicle, Workspace

ROLES = {"fixed": "fixed", "wall": "fixed", "walls": "fixed", "movable": "movable", "movables": "movable",
         "box": "movable", "boxes": "movable", "robot": "robot", "robots": "robot", "start": "start", "goal": "goal",
         "room": "room"}
SHAPE_TAGS = ("rect", "circle", "ellipse", "polygon", "polyline", "line", "path")
SKIP_TAGS = ("defs", "metadata", "title", "desc", "style", "script", "symbol", "clipPath", "mask", "marker",
             "pattern", "linearGradient", "radialGradient", "text", "image", "use", "foreignObject")
GREY_MAX = 0xC0  # a fill whose three channels are equal and at most this is grey: fixed
_NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


@dataclass
class SvgOptions:
    """`pichs import svg` options: metres per SVG user unit, the scene's name, the vehicle's width
    [m] (overrides the start circle's), the vehicle's goal radius [m]."""

    scale_m: float = 0.001  # [m per user unit]
    name: str | None = None
    width_m: float | None = None
    goal_radius_m: float = 0.3


@dataclass
class _Shape:
    """One drawn shape in scene coordinates [m]: its role, outline (or circle), id and data."""

    role: str
    where: str  # for messages: the element ("rect 'box2'", "path #3")
    poly: Polygon | None = None
    circle: tuple[float, float, float] | None = None  # (x, y, r)
    ident: str | None = None
    data: dict = field(default_factory=dict)


def import_svg(path: str | Path, opt: SvgOptions | None = None) -> Scene:
    """The scene drawn in the SVG file `path`; raises InputFileError (one line, exit 2) when the file
    is not a usable floor plan or its scene breaks a rule of the format."""
    opt = opt or SvgOptions()
    src = str(path)
    data = read_input(path, "SVG file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputFileError(src, "(file)", f"is not UTF-8 text (byte {e.start})") from None
    if "<!ENTITY" in text:
        raise InputFileError(src, "(file)", "entity declarations are not allowed in an SVG floor plan")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise InputFileError(src, f"line {e.position[0]}, column {e.position[1] + 1}", "not valid SVG (XML): "
                             + str(e).split(":")[0]) from None
    if _tag(root) != "svg":
        raise InputFileError(src, "(file)", f"the root element is <{_tag(root)}>, not <svg>")
    reader = _Reader(src)
    shapes = reader.walk(root, np.eye(3), (), {})
    room = reader.room(root, [s for s in shapes if s.role == "room"])
    return _scene(src, opt, room, [s for s in shapes if s.role != "room"])


# ------------------------------------------------------------------------------------ the drawing


class _Reader:
    """Walks the element tree with the transforms and roles its groups pass down."""

    def __init__(self, src: str):
        self.src = src
        self.count = 0

    def fail(self, where: str, msg: str) -> InputFileError:
        return InputFileError(self.src, where, msg)

    def walk(self, el, M: np.ndarray, roles: tuple, data: dict) -> list[_Shape]:
        tag = _tag(el)
        if tag in SKIP_TAGS:
            return []
        M = M @ self.transform(el)
        roles = _roles(el) + roles
        data = {**data, **{k[5:]: v for k, v in el.attrib.items() if k.startswith("data-")}}
        out = []
        if tag in SHAPE_TAGS:
            self.count += 1
            try:
                s = self.shape(el, tag, M, roles, data)
            except (shapely.errors.GEOSException, ValueError) as e:  # an outline GEOS cannot make a polygon of
                raise self.fail(self.where(el, tag), f"the outline is not a usable polygon ({str(e)[:80]})") from None
            if s is not None:
                out.append(s)
        for child in el:
            out += self.walk(child, M, roles, data)
        return out

    def where(self, el, tag: str) -> str:
        ident = el.get("id")
        return f"<{tag}> {ident!r}" if ident else f"<{tag}> #{self.count}"

    def number(self, el, key: str, where: str, default: float | None = None) -> float:
        raw = el.get(key)
        if raw is None:
            if default is None:
                raise self.fail(where, f"attribute {key!r} is missing")
            return default
        m = _NUM.match(raw.strip())
        try:
            v = float(m.group(0)) if m else float("nan")
        except (ValueError, OverflowError):
            v = float("nan")
        if not math.isfinite(v):
            raise self.fail(where, f"attribute {key}={raw[:40]!r} is not a finite number")
        return v

    def transform(self, el) -> np.ndarray:
        """The 3 x 3 matrix of an element's transform attribute (translate, scale, rotate, skewX,
        skewY, matrix; applied right to left, as SVG does)."""
        raw = el.get("transform")
        M = np.eye(3)
        if not raw:
            return M
        where = self.where(el, _tag(el))
        items = re.findall(r"(\w+)\s*\(([^)]*)\)", raw)
        if not items or re.sub(r"(\w+)\s*\(([^)]*)\)|[\s,]", "", raw):
            raise self.fail(where, f"transform {raw[:60]!r} is not a list of SVG transform functions")
        for fn, args in items:
            a = [float(x) for x in _NUM.findall(args)]
            if not all(math.isfinite(x) for x in a):
                raise self.fail(where, f"transform {fn}({args[:40]}) has a number that is not finite")
            T = _transform_fn(fn, a)
            if T is None:
                raise self.fail(where, f"transform {fn}({args[:40]}) is not an SVG transform function with "
                                       "its arguments")
            M = M @ T
        return M

    def shape(self, el, tag: str, M: np.ndarray, roles: tuple, data: dict) -> _Shape | None:
        where = self.where(el, tag)
        role = roles[0] if roles else _fill_role(_style(el))
        if role is None:
            return None
        ident = el.get("id")
        if tag == "circle" or tag == "ellipse":
            cx, cy = self.number(el, "cx", where, 0.0), self.number(el, "cy", where, 0.0)
            if tag == "circle":
                rx = ry = self.number(el, "r", where)
            else:
                rx, ry = self.number(el, "rx", where), self.number(el, "ry", where)
            sx, sy = math.hypot(M[0, 0], M[1, 0]), math.hypot(M[0, 1], M[1, 1])
            if abs(rx * sx - ry * sy) > 1e-9 * max(rx * sx, 1e-12) or abs(M[0, 0] * M[0, 1] + M[1, 0] * M[1, 1]) > 1e-9:
                raise self.fail(where, "an ellipse that is not a circle cannot be imported (draw a circle or a polygon)")
            if rx <= 0:
                raise self.fail(where, f"a circle's radius must be positive, got {rx:g}")
            c = M @ np.array([cx, cy, 1.0])
            return _Shape(role, where, circle=(float(c[0]), float(c[1]), rx * sx), ident=ident, data=data)
        if tag == "rect":
            x, y = self.number(el, "x", where, 0.0), self.number(el, "y", where, 0.0)
            w, h = self.number(el, "width", where), self.number(el, "height", where)
            if w <= 0 or h <= 0:
                raise self.fail(where, f"a rect's width and height must be positive, got {w:g} x {h:g}")
            rings = [[(x, y), (x + w, y), (x + w, y + h), (x, y + h)]]
        elif tag in ("polygon", "polyline"):
            v = [float(t) for t in _NUM.findall(el.get("points", ""))]
            if len(v) % 2 or len(v) < 6:
                raise self.fail(where, "points must be at least three x,y pairs")
            rings = [list(zip(v[0::2], v[1::2]))]
        elif tag == "line":
            return self.line(el, where, role, M, ident, data)
        else:
            rings = self.path(el.get("d", ""), where)
        if not all(math.isfinite(c) for r in rings for p in r for c in p):
            raise self.fail(where, "a coordinate is not a finite number")
        with np.errstate(all="ignore"):  # a huge coordinate times a huge scale: refused just below
            pts = [[tuple((M @ np.array([px, py, 1.0]))[:2]) for px, py in r] for r in rings]
        if not all(math.isfinite(c) for r in pts for p in r for c in p):
            raise self.fail(where, "a coordinate is not a finite number once transformed")
        poly = _even_odd(pts)
        if poly is None or poly.is_empty or poly.area <= 0:
            raise self.fail(where, "the shape encloses no area")
        return _Shape(role, where, poly=poly, ident=ident, data=data)

    def line(self, el, where, role, M, ident, data) -> _Shape:
        """A line drawn with a stroke: the rectangle it covers (a wall as thick as the stroke)."""
        a = np.array([self.number(el, "x1", where, 0.0), self.number(el, "y1", where, 0.0)])
        b = np.array([self.number(el, "x2", where, 0.0), self.number(el, "y2", where, 0.0)])
        sw = _style(el).get("stroke-width")
        t = float(_NUM.match(sw).group(0)) if sw and _NUM.match(sw) else 0.0
        L = float(np.linalg.norm(b - a))
        if not (t > 0 and L > 0 and math.isfinite(t)):
            raise self.fail(where, "a line is a wall as thick as its stroke: it needs a length and a positive "
                                   "stroke-width")
        n = np.array([-(b - a)[1], (b - a)[0]]) / L * t / 2
        ring = [a + n, b + n, b - n, a - n]
        poly = Polygon([tuple((M @ np.array([p[0], p[1], 1.0]))[:2]) for p in ring])
        return _Shape(role, where, poly=shapely.make_valid(poly), ident=ident, data=data)

    def path(self, d: str, where: str) -> list[list[tuple[float, float]]]:
        """The subpaths of a path of straight segments, each closed (SVG fills an open subpath as if closed)."""
        tokens = re.findall(r"[A-Za-z]|" + _NUM.pattern, d)
        if re.sub(r"[A-Za-z]|" + _NUM.pattern + r"|[\s,]", "", d):
            raise self.fail(where, f"path data {d[:40]!r} has characters that are no command or number")
        rings, ring = [], []
        cur, start = np.zeros(2), np.zeros(2)
        cmd = None
        i = 0
        while i < len(tokens):
            t = tokens[i]
            if t.isalpha():
                cmd = t
                i += 1
                if cmd in "Zz":
                    if ring:
                        rings.append(ring)
                    ring, cur = [], start.copy()
                    continue
                if cmd.upper() in "CSQTA":
                    raise self.fail(where, f"path command {cmd!r} draws a curve: only straight segments (M, L, "
                                           "H, V, Z) are imported; flatten the curves first (Inkscape: Extensions > "
                                           "Modify Path > Flatten Beziers)")
                if cmd.upper() not in "MLHV":
                    raise self.fail(where, f"unknown path command {cmd!r}")
                continue
            if cmd is None:
                raise self.fail(where, "path data must start with a command (M)")
            n = 1 if cmd.upper() in "HV" else 2
            vals = tokens[i:i + n]
            if len(vals) < n or any(v.isalpha() for v in vals):
                raise self.fail(where, f"path command {cmd!r} is missing its coordinates")
            a = np.array([float(v) for v in vals])
            i += n
            rel = cmd.islower()
            U = cmd.upper()
            if U == "M":
                if ring:
                    rings.append(ring)
                cur = cur + a if rel else a
                start = cur.copy()
                ring = [tuple(cur)]
                cmd = "l" if rel else "L"  # further pairs after M are line-tos
                continue
            if U == "L":
                cur = cur + a if rel else a
            elif U == "H":
                cur = np.array([cur[0] + a[0] if rel else a[0], cur[1]])
            else:
                cur = np.array([cur[0], cur[1] + a[0] if rel else a[0]])
            if not ring:
                ring = [tuple(start)]
            ring.append(tuple(cur))
        if ring:
            rings.append(ring)
        rings = [r for r in rings if len(r) >= 3]
        if not rings:
            raise self.fail(where, "the path has no subpath of three points or more")
        if not all(math.isfinite(c) for r in rings for p in r for c in p):
            raise self.fail(where, "the path has a coordinate that is not finite")
        return rings

    def room(self, root, rooms: list[_Shape]) -> tuple[float, float, float, float]:
        """(x, y, w, h) of the room in user units: the id "room" rectangle, else the viewBox, else the
        svg's width and height."""
        if len(rooms) > 1:
            raise self.fail(rooms[1].where, "a second room: draw one rectangle with id or class \"room\"")
        if rooms:
            r = rooms[0]
            if r.poly is None or abs(r.poly.area - shapely.envelope(r.poly).area) > 1e-9 * r.poly.area:
                raise self.fail(r.where, "the room must be a rectangle along the drawing's axes")
            x0, y0, x1, y1 = r.poly.bounds
            return x0, y0, x1 - x0, y1 - y0
        vb = root.get("viewBox")
        if vb:
            v = [float(t) for t in _NUM.findall(vb)]
            if len(v) != 4 or not all(math.isfinite(t) for t in v) or v[2] <= 0 or v[3] <= 0:
                raise self.fail("<svg> viewBox", f"{vb[:40]!r} is not four numbers x y width height")
            return v[0], v[1], v[2], v[3]
        w = self.number(root, "width", "<svg> (no room rectangle, no viewBox)")
        h = self.number(root, "height", "<svg> (no room rectangle, no viewBox)")
        return 0.0, 0.0, w, h


def _transform_fn(fn: str, a: list[float]) -> np.ndarray | None:
    """The matrix of one SVG transform function, or None when it is unknown or its arity is wrong."""
    T = np.eye(3)
    if fn == "matrix" and len(a) == 6:
        T[:2] = [[a[0], a[2], a[4]], [a[1], a[3], a[5]]]
    elif fn == "translate" and len(a) in (1, 2):
        T[:2, 2] = [a[0], a[1] if len(a) == 2 else 0.0]
    elif fn == "scale" and len(a) in (1, 2):
        T[0, 0], T[1, 1] = a[0], a[1] if len(a) == 2 else a[0]
    elif fn == "rotate" and len(a) in (1, 3):
        c, s = math.cos(math.radians(a[0])), math.sin(math.radians(a[0]))
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        if len(a) == 3:
            Tp, Tm = np.eye(3), np.eye(3)
            Tp[:2, 2], Tm[:2, 2] = a[1:], [-a[1], -a[2]]
            R = Tp @ R @ Tm
        T = R
    elif fn in ("skewX", "skewY") and len(a) == 1:
        T[0 if fn == "skewX" else 1, 1 if fn == "skewX" else 0] = math.tan(math.radians(a[0]))
    else:
        return None
    return T


def _tag(el) -> str:
    return el.tag.rsplit("}", 1)[-1] if isinstance(el.tag, str) else ""


def _roles(el) -> tuple:
    """The roles an element names itself: its class words, then the word its id starts with."""
    words = (el.get("class") or "").split()
    ident = el.get("id") or ""
    m = re.match(r"[A-Za-z]+", ident)
    if m:
        words.append(m.group(0))
    return tuple(ROLES[w.lower()] for w in words if w.lower() in ROLES)


def _style(el) -> dict:
    """Presentation attributes and the style attribute's declarations (the latter win)."""
    out = {k: el.get(k) for k in ("fill", "stroke-width") if el.get(k) is not None}
    for decl in (el.get("style") or "").split(";"):
        if ":" in decl:
            k, v = decl.split(":", 1)
            out[k.strip()] = v.strip()
    return out


def _fill_role(style: dict) -> str | None:
    """The role of a shape without a class by its fill: grey or black (and no fill attribute at all:
    SVG fills black) fixed, white/none/transparent nothing, any other colour movable."""
    fill = (style.get("fill") or "#000000").strip().lower()
    if fill in ("none", "transparent", "white", "#fff", "#ffffff"):
        return None
    named = {"black": "#000000", "gray": "#808080", "grey": "#808080", "silver": "#c0c0c0", "dimgray": "#696969",
             "darkgray": "#a9a9a9", "darkgrey": "#a9a9a9", "lightgray": "#d3d3d3"}
    fill = named.get(fill, fill)
    m = re.fullmatch(r"#([0-9a-f]{3}|[0-9a-f]{6})", fill)
    if m:
        h = m.group(1)
        rgb = [int(c * 2, 16) for c in h] if len(h) == 3 else [int(h[i:i + 2], 16) for i in (0, 2, 4)]
        if rgb[0] == rgb[1] == rgb[2]:
            return "fixed" if rgb[0] <= GREY_MAX else None
    return "movable"


def _even_odd(rings) -> Polygon | None:
    """The area the rings enclose by the even-odd rule (a ring inside another is a hole)."""
    area = None
    for r in rings:
        p = shapely.make_valid(Polygon(r))
        area = p if area is None else shapely.symmetric_difference(area, p)
    if area is None:
        return None
    polys = [g for g in getattr(area, "geoms", [area]) if isinstance(g, Polygon)]
    return shapely.union_all(polys) if polys else None


# ------------------------------------------------------------------------------------ the scene


def _scene(src: str, opt: SvgOptions, room, shapes: list[_Shape]) -> Scene:
    x0, y0, w, h = room
    s = float(opt.scale_m)

    def to_scene(geom):
        return shapely.transform(geom, lambda P: np.column_stack([(P[:, 0] - x0) * s, (y0 + h - P[:, 1]) * s]))

    def point(x, y):
        return ((x - x0) * s, (y0 + h - y) * s)

    names = _Names()
    fixed: list[tuple[_Shape, Polygon]] = []
    obstacles: list[Obstacle] = []
    robots: list[Robot] = []
    ends: dict[str, _Shape] = {}
    for sh in shapes:
        try:
            _place(src, sh, s, names, to_scene, point, fixed, obstacles, robots, ends)
        except (shapely.errors.GEOSException, ValueError) as e:  # a degenerate outline
            raise InputFileError(src, sh.where, f"the outline is not a usable polygon ({str(e)[:80]})") from None
    try:
        obstacles = _fixed_obstacles(src, fixed, names, s) + obstacles
    except (shapely.errors.GEOSException, ValueError) as e:
        raise InputFileError(src, "fixed shapes", f"their outlines make no usable polygons ({str(e)[:80]})") from None
    for role in ("start", "goal"):
        if role not in ends:
            raise InputFileError(src, "(file)", f"no vehicle {role}: draw a circle with class \"{role}\"")
    st, gl = ends["start"], ends["goal"]
    W = opt.width_m if opt.width_m is not None else \
        (_data_number(src, st, "width") if "width" in st.data else 2 * st.circle[2] * s)
    goal_r = _data_number(src, gl, "goal-radius") if "goal-radius" in gl.data else opt.goal_radius_m
    if not robots:
        raise InputFileError(src, "(file)", "no robot: draw at least one circle with class \"robot\"")
    scene = Scene(name=opt.name or Path(src).stem, workspace=Workspace((w * s, h * s)),
                  vehicle=Vehicle(width=W, start=point(*st.circle[:2]), goal=point(*gl.circle[:2]), goal_radius=goal_r),
                  robots=tuple(robots), obstacles=tuple(obstacles))
    return parse_scene(scene_to_dict(scene), src)


def _place(src, sh: _Shape, s: float, names, to_scene, point, fixed, obstacles, robots, ends) -> None:
    """Sort one shape into the scene's parts: robots, the vehicle's ends, movable obstacles, and
    the fixed outlines (merged and cut later)."""
    mass = _mass(src, sh)
    if sh.role in ("start", "goal", "robot"):
        if sh.circle is None:
            raise InputFileError(src, sh.where, f"a {sh.role} is drawn as a circle")
        if sh.role == "robot":
            x, y = point(sh.circle[0], sh.circle[1])
            extra = {k: _data_number(src, sh, k2) for k, k2 in (("max_speed", "max-speed"), ("max_force", "max-force"))
                     if k2 in sh.data}
            robots.append(Robot(name=names.take(sh.ident, "r"), radius=sh.circle[2] * s, pose=(x, y, 0.0), **extra))
        elif sh.role in ends:
            raise InputFileError(src, sh.where, f"a second vehicle {sh.role}: draw one circle of each")
        else:
            ends[sh.role] = sh
        return
    if sh.circle is not None:
        x, y = point(sh.circle[0], sh.circle[1])
        o = Obstacle(name="_", shape="cylinder", pose=(x, y, 0.0), mass=mass, movable=sh.role == "movable",
                     radius=sh.circle[2] * s)
        if sh.role == "fixed":
            fixed.append((sh, geo.footprint(o)))
        else:
            obstacles.append(replace(o, name=names.take(sh.ident, "c")))
        return
    poly = to_scene(sh.poly)
    if sh.role != "movable":
        fixed.append((sh, poly))
    elif not is_convex(poly):
        raise InputFileError(src, sh.where, "a movable obstacle must be one convex outline (pieces of it would "
                                            "move apart): draw it as a box, a circle or a convex polygon")
    else:
        obstacles.append(outline_obstacle(names.take(sh.ident, "m"), poly, True, mass))


def _fixed_obstacles(src: str, fixed: list[tuple[_Shape, Polygon]], names: "_Names", s: float) -> list[Obstacle]:
    """The fixed shapes as obstacles: shapes that overlap are merged first (touching is fine), and
    every outline that is not convex is cut into convex pieces; a lone convex shape keeps its name
    (a circle stays a cylinder), the pieces of a merged or cut one are numbered after its first name."""
    n = len(fixed)
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    polys = [p for _, p in fixed]
    tree = shapely.STRtree(polys)
    for i, p in enumerate(polys):
        for j in tree.query(p):
            j = int(j)
            if j > i and p.intersection(polys[j]).area > 1e-9:
                parent[find(i)] = find(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(find(i), []).append(i)
    out = []
    for members in sorted(groups.values()):
        first = fixed[members[0]][0]
        mass = _mass(src, first)
        if len(members) == 1 and first.circle is not None:
            x, y = polys[members[0]].centroid.coords[0]
            out.append(Obstacle(name=names.take(first.ident, "f"), shape="cylinder",
                                pose=(round(x, 6), round(y, 6), 0.0), movable=False, mass=mass,
                                radius=first.circle[2] * s))
            continue
        union = shapely.union_all([polys[i] for i in members])
        pieces = [union] if len(members) == 1 and is_convex(union) else convex_pieces(union)
        if len(pieces) == 1:
            out.append(outline_obstacle(names.take(first.ident, "f"), pieces[0], False, mass))
        else:
            base = names.base(first.ident, "f")
            out += [outline_obstacle(names.take(f"{base}-{k + 1}", "f"), p, False, mass) for k, p in enumerate(pieces)]
    return out


def _mass(src: str, sh: _Shape) -> float:
    return _data_number(src, sh, "mass") if "mass" in sh.data else 10.0


def _data_number(src: str, sh: _Shape, key: str) -> float:
    raw = sh.data[key]
    try:
        v = float(raw)
    except ValueError:
        v = float("nan")
    if not math.isfinite(v):
        raise InputFileError(src, sh.where, f"data-{key}={raw[:40]!r} is not a finite number")
    return v


class _Names:
    """Obstacle and robot names from ids: an id that makes a good, unused name is kept, the others
    are numbered ("f1", "m2", ...)."""

    def __init__(self):
        self.used: set[str] = set()
        self.k = 0

    def base(self, ident: str | None, prefix: str) -> str:
        ok = ident and len(ident) <= MAX_NAME_CHARS - 4 and ident.isprintable() and ident == ident.strip() \
            and "::" not in ident and ident not in RESERVED_NAMES and not geo.is_wall(ident)
        return ident if ok else self._next(prefix)

    def take(self, ident: str | None, prefix: str) -> str:
        name = self.base(ident, prefix)
        if name in self.used:
            name = self._next(prefix)
        self.used.add(name)
        return name

    def _next(self, prefix: str) -> str:
        while True:
            self.k += 1
            if f"{prefix}{self.k}" not in self.used:
                return f"{prefix}{self.k}"
