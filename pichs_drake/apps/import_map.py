"""`pichs import map`: a ROS map_server occupancy grid (its YAML and image) as a scenario file
(docs/import.md).

The map YAML names the image (PGM P2/P5 or PNG, relative to the YAML's folder), the resolution
[m per pixel], the origin (the map-frame pose of the image's lower-left corner; its yaw must be
0), negate, occupied_thresh and free_thresh (mode trinary or scale). As map_server does, a pixel's
occupancy is p = (255 - v) / 255 (v / 255 with negate) of its grey value v (the mean of its
colour channels); free below free_thresh. Every other cell, occupied or unknown, is a fixed
obstacle: the planner cannot know an unknown cell is free. The blocked cells are merged into few
maximal rectangles (`scene.convex.grid_rectangles`), one fixed box each.

What the map cannot say comes from a side file (`--extras FILE`, YAML: the scenario's `vehicle`,
`robots`, `obstacles` (the movable ones), `physics` and `name`) or the command line (`--width`,
`--start`, `--goal`, `--robot`), in map-frame coordinates, as RViz shows them. The scene's frame has
its origin at the map's lower-left corner: scene = map - origin. Cells under a movable obstacle or
a robot are that obstacle or robot as the mapper saw it: they are freed first. The result is
checked by the scenario rules (`parse_scene`) before it is written.
"""
from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from pichs_drake.errors import InputFileError, ScenarioError
from pichs_drake.files import kind, load_yaml, read_input, yaml_number
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.convex import grid_rectangles
from pichs_drake.scene.format import MAX_OBSTACLES, MAX_ROOM_M, obstacle_to_dict, parse_scene, scene_to_dict
from pichs_drake.scene.model import Obstacle, Scene

MAX_IMAGE_BYTES = 4 << 20  # a 2000 x 2000 PGM (50 m at 2.5 cm) is 4 MB
MAX_PIXELS = 4_000_000
MAP_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
EXTRAS_KEYS = ("name", "vehicle", "robots", "obstacles", "physics")


@dataclass
class MapOptions:
    """`pichs import map` options: the side file, and what the command line gives (map frame [m])."""

    extras: str | None = None
    name: str | None = None
    width_m: float | None = None
    start: tuple[float, float] | None = None
    goal: tuple[float, float] | None = None
    robots: list[tuple[float, float]] = field(default_factory=list)
    robot_radius_m: float = 0.18


def import_map(path: str | Path, opt: MapOptions | None = None) -> Scene:
    """The scene of a map_server map and its extras; raises InputFileError (one line, exit 2)."""
    opt = opt or MapOptions()
    src = str(path)
    meta = load_yaml(path, "map YAML")
    if not isinstance(meta, dict):
        raise InputFileError(src, "(top level)", f"expected a mapping, got {kind(meta)}")
    extra_keys = sorted(set(map(str, meta)) - set(MAP_KEYS))
    if extra_keys:
        raise InputFileError(src, extra_keys[0], f"unknown field (allowed: {', '.join(MAP_KEYS)})")
    res = _number(src, meta, "resolution", lo=1e-4, hi=10.0)
    origin = meta.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, list) or len(origin) != 3:
        raise InputFileError(src, "origin", f"expected [x, y, yaw], got {kind(origin)}")
    ox, oy, yaw = (_value(src, f"origin[{i}]", v) for i, v in enumerate(origin))
    if yaw != 0.0:
        raise InputFileError(src, "origin[2]", f"a rotated map (yaw {yaw:g}) is not supported: the yaw must be 0")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InputFileError(src, "negate", f"expected 0 or 1, got {kind(negate)}")
    occ_t = _number(src, meta, "occupied_thresh", 0.65, lo=0.0, hi=1.0)
    free_t = _number(src, meta, "free_thresh", 0.196, lo=0.0, hi=1.0)
    if free_t > occ_t:
        raise InputFileError(src, "free_thresh", f"must not exceed occupied_thresh ({occ_t:g}), got {free_t:g}")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise InputFileError(src, "mode", f"expected trinary or scale, got {kind(mode)}")
    image = meta.get("image")
    if not isinstance(image, str) or not image.strip():
        raise InputFileError(src, "image", f"expected the image's file name, got {kind(image)}")
    img_path = Path(src).parent / image
    grey = read_image(img_path)
    h, w = grey.shape
    X, Y = w * res, h * res
    if X > MAX_ROOM_M or Y > MAX_ROOM_M:
        raise InputFileError(src, "resolution", f"the map is {X:g} x {Y:g} m, more than the format's {MAX_ROOM_M:g} m "
                                                "a side")
    p = grey if negate else 1.0 - grey
    blocked = ~(p < free_t)  # occupied, or unknown: never known free
    d = _extras(src, opt, (ox, oy))
    d["workspace"] = {"size": [X, Y]}
    try:
        loose = parse_scene(d, opt.extras or src)  # the extras alone: their own fields and overlaps
    except ScenarioError as e:
        raise InputFileError(e.source, e.field, e.message) from None
    blocked &= ~_cells_under([geo.footprint(o) for o in loose.obstacles] +
                             [shapely.Point(r.pose[:2]).buffer(r.radius) for r in loose.robots], res, h, w)
    rects = grid_rectangles(blocked)
    if len(rects) + len(loose.obstacles) > MAX_OBSTACLES:
        raise InputFileError(src, "image", f"the blocked cells make {len(rects)} boxes, more than the format's "
                                           f"{MAX_OBSTACLES} obstacles allow: use a coarser map")
    taken = {o.name for o in loose.obstacles} | {r.name for r in loose.robots}
    names = (n for n in (f"w{k}" for k in range(1, 10 * MAX_OBSTACLES)) if n not in taken)
    walls = [Obstacle(name=next(names), shape="box", movable=False,
                      pose=(round((c0 + c1) / 2 * res, 9), round((h - (r0 + r1) / 2) * res, 9), 0.0),
                      size=(round((c1 - c0) * res, 9), round((r1 - r0) * res, 9)))
             for r0, c0, r1, c1 in rects]
    out = scene_to_dict(loose)
    out["obstacles"] = [obstacle_to_dict(o) for o in walls] + out["obstacles"]
    try:
        return parse_scene(out, src)
    except ScenarioError as e:
        raise InputFileError(src, e.field, e.message) from None


def _value(src: str, where: str, v) -> float:
    try:
        return yaml_number(v)
    except ValueError as e:
        raise InputFileError(src, where, str(e)) from None


def _number(src: str, meta: dict, key: str, default: float | None = None, lo: float = 0.0, hi: float = math.inf) -> float:
    if key not in meta:
        if default is None:
            raise InputFileError(src, key, "required field is missing")
        return default
    v = _value(src, key, meta[key])
    if not lo <= v <= hi or (key == "resolution" and v <= 0):
        raise InputFileError(src, key, f"must be between {lo:g} and {hi:g}, got {v:g}")
    return v


def _extras(src: str, opt: MapOptions, origin: tuple[float, float]) -> dict:
    """The scene's mapping without its room: the side file's fields, then the command line's
    (the vehicle's width, start and goal replace the file's; its robots are added), moved from the
    map frame to the scene's (minus the origin). What the format would refuse is left for
    parse_scene to name."""
    d: dict = {}
    if opt.extras:
        raw = load_yaml(opt.extras, "extras file")
        if raw is not None and not isinstance(raw, dict):
            raise InputFileError(opt.extras, "(top level)", f"expected a mapping, got {kind(raw)}")
        d = dict(raw or {})
        bad = sorted(set(map(str, d)) - set(EXTRAS_KEYS))
        if bad:
            raise InputFileError(opt.extras, bad[0], f"unknown field (allowed: {', '.join(EXTRAS_KEYS)})")
    if opt.name or "name" not in d:
        d["name"] = opt.name or Path(src).stem
    given = {k: v for k, v in (("width", opt.width_m), ("start", opt.start), ("goal", opt.goal)) if v is not None}
    if given:
        v = d.get("vehicle") or {}
        d["vehicle"] = {**v, **{k: list(x) if isinstance(x, tuple) else x for k, x in given.items()}} \
            if isinstance(v, dict) else v
    if "vehicle" not in d:
        raise InputFileError(opt.extras or src, "vehicle", "the map has no vehicle: give it in --extras FILE "
                                                           "(vehicle: width, start, goal) or by --width, --start, --goal")
    robots = d.get("robots") or []
    if isinstance(robots, list):
        names = {r.get("name") for r in robots if isinstance(r, dict)}
        extra = (f"r{k}" for k in range(10_000) if f"r{k}" not in names)
        robots = robots + [{"name": next(extra), "radius": opt.robot_radius_m, "pose": [x, y, 0.0]}
                           for x, y in opt.robots]
    if not robots:
        raise InputFileError(opt.extras or src, "robots", "the map has no robots: give them in --extras FILE or by "
                                                          "--robot X Y")
    d["robots"] = robots
    v = d["vehicle"]
    if isinstance(v, dict):
        d["vehicle"] = {**v, **{k: _moved(v[k], origin) for k in ("start", "goal") if k in v}}
    for key in ("robots", "obstacles"):
        if isinstance(d.get(key), list):
            d[key] = [dict(e, pose=_moved(e["pose"], origin)) if isinstance(e, dict) and "pose" in e else e
                      for e in d[key]]
    return d


def _moved(p, origin):
    """A map-frame [x, y(, theta)] in the scene's frame; anything else as it is (the rules refuse it)."""
    if isinstance(p, list) and len(p) >= 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p[:2]):
        return [p[0] - origin[0], p[1] - origin[1], *p[2:]]
    return p


def _cells_under(shapes, res: float, h: int, w: int) -> np.ndarray:
    """Cells (h, w; row 0 at the top) whose square overlaps one of the shapes (scene frame)."""
    out = np.zeros((h, w), bool)
    for s in shapes:
        x0, y0, x1, y1 = s.bounds
        c0, c1 = max(0, int(math.floor(x0 / res))), min(w, int(math.ceil(x1 / res)))
        r0, r1 = max(0, h - int(math.ceil(y1 / res))), min(h, h - int(math.floor(y0 / res)))
        if c0 >= c1 or r0 >= r1:
            continue
        rr, cc = np.mgrid[r0:r1, c0:c1]
        boxes = shapely.box(cc * res, (h - rr - 1) * res, (cc + 1) * res, (h - rr) * res)
        out[r0:r1, c0:c1] |= shapely.area(shapely.intersection(boxes, s)) > 1e-12
    return out


# ------------------------------------------------------------------------------------ images


def read_image(path: Path) -> np.ndarray:
    """A map image as grey values in [0, 1] (rows top to bottom): PGM (P2, P5) by its header, PNG
    by matplotlib; colour channels averaged. Raises InputFileError."""
    src = str(path)
    data = read_input(path, "map image", MAX_IMAGE_BYTES)
    if data[:2] in (b"P2", b"P5"):
        img = _pgm(src, data)
    elif data[:8] == b"\x89PNG\r\n\x1a\n":
        import matplotlib.image as mpimg

        try:
            img = np.asarray(mpimg.imread(io.BytesIO(data), format="png"), float)
        except Exception as e:  # a broken PNG: one line
            raise InputFileError(src, "(file)", f"not a readable PNG ({type(e).__name__})") from None
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
    else:
        raise InputFileError(src, "(file)", "not a PGM (P2, P5) or PNG image")
    if img.ndim != 2 or img.size == 0:
        raise InputFileError(src, "(file)", "the image has no pixels")
    if img.size > MAX_PIXELS:
        raise InputFileError(src, "(file)", f"{img.shape[1]} x {img.shape[0]} pixels, more than {MAX_PIXELS} allowed")
    return img


def _pgm(src: str, data: bytes) -> np.ndarray:
    """A PGM image's grey values in [0, 1]: magic, width, height, maxval (comments allowed), then
    the pixels (P2: decimal text; P5: bytes, 16-bit big-endian when maxval > 255)."""
    fields, pos = [], 2
    while len(fields) < 3:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        tok = data[start:pos]
        if not tok.isdigit() or len(tok) > 9:
            raise InputFileError(src, "(header)", f"expected width, height and maxval, got {tok[:20]!r}")
        fields.append(int(tok))
    w, h, maxval = fields
    if not (w > 0 and h > 0 and 0 < maxval < 65536):
        raise InputFileError(src, "(header)", f"width {w}, height {h}, maxval {maxval}: not a usable PGM")
    if w * h > MAX_PIXELS:
        raise InputFileError(src, "(header)", f"{w} x {h} pixels, more than {MAX_PIXELS} allowed")
    if data[:2] == b"P5":
        pos += 1  # one whitespace after maxval
        n = w * h * (2 if maxval > 255 else 1)
        if len(data) - pos < n:
            raise InputFileError(src, "(file)", f"the image data ends early ({len(data) - pos} of {n} bytes)")
        px = np.frombuffer(data[pos:pos + n], dtype=">u2" if maxval > 255 else np.uint8).astype(float)
    else:
        try:
            px = np.array([int(t) for t in data[pos:].split()], dtype=float)
        except ValueError:
            raise InputFileError(src, "(file)", "P2 pixel data must be decimal integers") from None
        if len(px) != w * h:
            raise InputFileError(src, "(file)", f"{len(px)} pixel values, expected {w} x {h} = {w * h}")
    if (px > maxval).any():
        raise InputFileError(src, "(file)", f"a pixel value exceeds maxval {maxval}")
    return px.reshape(h, w) / maxval
