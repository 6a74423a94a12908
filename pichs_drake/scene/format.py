"""Scenario files: loading, validation and saving (format v1, docs/scenario-format.md).

Every tool of the project reads scenes through `load_scene`; a bad file raises `ScenarioError`,
which names the file and the offending field so the command line can print one line and exit
with status 2.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import shapely
import yaml
from shapely import STRtree

from pichs_drake.errors import InputFileError, ScenarioError
from pichs_drake.files import atomic_write, kind, load_yaml, yaml_number
from pichs_drake.scene import batch as gb
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import (
    SHAPES,
    Obstacle,
    Physics,
    Robot,
    Scene,
    Vehicle,
    Workspace,
)

# The format's limits (docs/scenario-format.md, "Limits"): what the Drake world and the tools are
# checked to handle. Lengths [m], masses [kg].
MIN_SIZE_M = 0.01  # box extents, cylinder and robot radii, polygon width, vehicle width, goal radius
MAX_SIZE_M = 50.0
# Each side of the room: the robots' transit planner works on a 5 cm grid of the whole room (a
# 50 x 50 m room is 10^6 cells and about 0.5 GB; 1 km would be 4 * 10^8 cells and never finish).
MIN_ROOM_M, MAX_ROOM_M = 0.1, 50.0
MIN_EDGE_M = 1e-3  # shortest polygon edge
MIN_MASS_KG, MAX_MASS_KG = 0.1, 10_000.0
MAX_LOAD_KG_PER_M2 = 5_000.0  # mass per footprint area: the compliant floor carries at most this
MAX_ANGLE_RAD = 1000.0  # |theta| of a pose
MIN_SPEED_MPS, MAX_SPEED_MPS = 0.01, 5.0  # robot max_speed
MIN_FORCE_N, MAX_FORCE_N = 1.0, 10_000.0  # robot max_force
MAX_MU = 2.0  # friction coefficients are in (0, MAX_MU]
MIN_GRAVITY, MAX_GRAVITY = 1.0, 20.0  # [m/s^2]
MAX_OBSTACLES = 1000
MAX_VERTICES = 64
MAX_ROBOTS = 8
MAX_NAME_CHARS = 64
MAX_SCENE_NAME_CHARS = 200
# Names the Drake world or the tools use themselves: Drake's own model instances, the station's
# wall, floor and vehicle bodies, and the wall sides of frontier gaps ("wall", "wall:<side>").
RESERVED_NAMES = frozenset({"WorldModelInstance", "DefaultModelInstance", "wall_left", "wall_bottom", "wall_right",
                            "wall_top", "floor", "floor_visual", "vehicle", geo.WALL})
# Physics fields and their ranges (lower bound excluded for friction).
PHYSICS_RANGES = {"mu_ground": (0.0, MAX_MU), "mu_contact": (0.0, MAX_MU), "mu_obstacle": (0.0, MAX_MU),
                  "gravity": (MIN_GRAVITY, MAX_GRAVITY)}


class _Reader:
    """Typed field access that raises ScenarioError naming the file and the field path."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, msg: str) -> ScenarioError:
        """A ScenarioError for field `path` of this file with message `msg` (returned, for the caller to raise)."""
        return ScenarioError(self.source, path, msg)

    def mapping(self, value: Any, path: str) -> dict:
        """Return `value` if it is a mapping; otherwise raise ScenarioError at `path`."""
        if not isinstance(value, dict):
            raise self.fail(path, f"expected a mapping, got {kind(value)}")
        return value

    def required(self, d: dict, key: str, path: str) -> Any:
        """The value of `key` in `d`; raises ScenarioError if it is missing or null."""
        if key not in d or d[key] is None:
            raise self.fail(_join(path, key), "required field is missing")
        return d[key]

    def number(self, value: Any, path: str, positive: bool = False, lo: float | None = None,
               hi: float | None = None, unit: str = "") -> float:
        """`value` as a finite float, optionally positive and within [lo, hi] (`unit` for the
        message); raises ScenarioError otherwise."""
        try:
            v = yaml_number(value)
        except ValueError as e:
            raise self.fail(path, str(e)) from None
        if positive and v <= 0.0:
            raise self.fail(path, f"must be positive, got {v:g}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            if lo is not None and hi is not None:
                raise self.fail(path, f"must be between {lo:g} and {hi:g}{unit}, got {v:g}")
            bound = f"at least {lo:g}" if lo is not None else f"at most {hi:g}"
            raise self.fail(path, f"must be {bound}{unit}, got {v:g}")
        return v

    def length(self, value: Any, path: str, lo: float = MIN_SIZE_M, hi: float = MAX_SIZE_M) -> float:
        """A positive length [m] within the format's limits [lo, hi]."""
        return self.number(value, path, positive=True, lo=lo, hi=hi, unit=" m")

    def pose(self, value: Any, path: str) -> tuple[float, float, float]:
        """A planar pose (x [m], y [m], theta [rad]) with |theta| <= MAX_ANGLE_RAD (x, y are checked
        against the room later)."""
        x, y, th = self.vector(value, path, 3)
        if abs(th) > MAX_ANGLE_RAD:
            raise self.fail(f"{path}[2]", f"must be between {-MAX_ANGLE_RAD:g} and {MAX_ANGLE_RAD:g} rad, got {th:g}")
        return (x, y, th)

    def vector(self, value: Any, path: str, n: int) -> tuple[float, ...]:
        """`value` as a tuple of exactly `n` finite floats; raises ScenarioError otherwise."""
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(path, f"expected a list of {n} numbers, got {kind(value)}")
        return tuple(self.number(v, f"{path}[{i}]") for i, v in enumerate(value))

    def string(self, value: Any, path: str) -> str:
        """`value` if it is a non-empty string; raises ScenarioError otherwise."""
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, f"expected a non-empty string, got {kind(value)}")
        return value

    def name(self, value: Any, path: str) -> str:
        """A robot's or obstacle's name: a printable string of at most MAX_NAME_CHARS characters,
        without surrounding spaces or Drake's scope separator "::", and not a RESERVED_NAMES one
        (names become Drake model instance and geometry names)."""
        n = self.string(value, path)
        if len(n) > MAX_NAME_CHARS:
            raise self.fail(path, f"a name has at most {MAX_NAME_CHARS} characters, got {len(n)}")
        if not n.isprintable() or n != n.strip():
            raise self.fail(path, f"a name has no control characters or surrounding spaces, got {n!r}")
        if "::" in n:
            raise self.fail(path, f"a name must not contain '::' (Drake's scope separator), got {n!r}")
        if n in RESERVED_NAMES or geo.is_wall(n):
            raise self.fail(path, f"the name {n!r} is reserved (the room's walls, floor, the vehicle and "
                                  "Drake's own model instances use it)")
        return n

    def boolean(self, value: Any, path: str) -> bool:
        """`value` if it is a bool (true/false); raises ScenarioError otherwise."""
        if not isinstance(value, bool):
            raise self.fail(path, f"expected true or false, got {kind(value)}")
        return value

    def unknown_keys(self, d: dict, allowed: Iterable[str], path: str) -> None:
        """Raise ScenarioError naming the first key of `d` not in `allowed`, so typos are not silently ignored."""
        extra = sorted(set(map(str, d)) - set(allowed))
        if extra:
            key = extra[0] if len(extra[0]) <= MAX_NAME_CHARS else extra[0][:MAX_NAME_CHARS - 3] + "..."
            raise self.fail(_join(path, key), f"unknown field (allowed: {', '.join(sorted(allowed))})")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def parse_scene(data: Any, source: str = "<scene>") -> Scene:
    """Build and validate a Scene from parsed YAML data; raises ScenarioError on any bad field."""
    rd = _Reader(source)
    root = rd.mapping(data, "(top level)")
    rd.unknown_keys(root, ("name", "workspace", "vehicle", "robots", "obstacles", "physics"), "")
    name = rd.string(root.get("name", Path(source).stem), "name")
    if len(name) > MAX_SCENE_NAME_CHARS or not name.isprintable():
        raise rd.fail("name", f"free text of at most {MAX_SCENE_NAME_CHARS} printable characters (no line breaks), "
                              f"got {len(name)} characters")

    ws_d = rd.mapping(rd.required(root, "workspace", ""), "workspace")
    rd.unknown_keys(ws_d, ("size",), "workspace")
    size = rd.vector(rd.required(ws_d, "size", "workspace"), "workspace.size", 2)
    size = tuple(rd.length(s, f"workspace.size[{i}]", MIN_ROOM_M, MAX_ROOM_M) for i, s in enumerate(size))
    workspace = Workspace(size=(size[0], size[1]))

    v_d = rd.mapping(rd.required(root, "vehicle", ""), "vehicle")
    rd.unknown_keys(v_d, ("width", "start", "goal", "goal_radius"), "vehicle")
    vehicle = Vehicle(
        width=rd.length(rd.required(v_d, "width", "vehicle"), "vehicle.width"),
        start=rd.vector(rd.required(v_d, "start", "vehicle"), "vehicle.start", 2),  # type: ignore[arg-type]
        goal=rd.vector(rd.required(v_d, "goal", "vehicle"), "vehicle.goal", 2),  # type: ignore[arg-type]
        goal_radius=rd.length(v_d.get("goal_radius", 0.3), "vehicle.goal_radius"),
    )

    robots_l = rd.required(root, "robots", "")
    if not isinstance(robots_l, list) or not (1 <= len(robots_l) <= MAX_ROBOTS):
        got = f"{len(robots_l)} robots" if isinstance(robots_l, list) else kind(robots_l)
        raise rd.fail("robots", f"expected a list of 1 to {MAX_ROBOTS} robots, got {got}")
    robots = tuple(_parse_robot(rd, r, f"robots[{i}]") for i, r in enumerate(robots_l))

    obstacles_l = root.get("obstacles", [])
    if obstacles_l is None:
        obstacles_l = []
    if not isinstance(obstacles_l, list):
        raise rd.fail("obstacles", f"expected a list, got {kind(obstacles_l)}")
    if len(obstacles_l) > MAX_OBSTACLES:
        raise rd.fail("obstacles", f"at most {MAX_OBSTACLES} obstacles, got {len(obstacles_l)}")
    obstacles = tuple(_parse_obstacle(rd, o, f"obstacles[{i}]") for i, o in enumerate(obstacles_l))

    ph_d = root.get("physics", {}) or {}
    ph_d = rd.mapping(ph_d, "physics")
    names = [f.name for f in dataclasses.fields(Physics)]
    rd.unknown_keys(ph_d, names, "physics")
    physics = Physics(**{k: rd.number(ph_d[k], f"physics.{k}", positive=True, lo=PHYSICS_RANGES[k][0] or None,
                                      hi=PHYSICS_RANGES[k][1]) for k in names if k in ph_d})

    scene = Scene(name=name, workspace=workspace, vehicle=vehicle, robots=robots, obstacles=obstacles,
                  physics=physics)
    _check_names(rd, scene)
    _check_geometry(rd, scene)
    return scene


def _parse_robot(rd: _Reader, d: Any, path: str) -> Robot:
    d = rd.mapping(d, path)
    rd.unknown_keys(d, ("name", "radius", "pose", "max_speed", "max_force"), path)
    return Robot(
        name=rd.name(rd.required(d, "name", path), f"{path}.name"),
        radius=rd.length(rd.required(d, "radius", path), f"{path}.radius"),
        pose=rd.pose(rd.required(d, "pose", path), f"{path}.pose"),
        max_speed=rd.number(d.get("max_speed", 0.5), f"{path}.max_speed", positive=True, lo=MIN_SPEED_MPS,
                            hi=MAX_SPEED_MPS, unit=" m/s"),
        max_force=rd.number(d.get("max_force", 80.0), f"{path}.max_force", positive=True, lo=MIN_FORCE_N,
                            hi=MAX_FORCE_N, unit=" N"),
    )


def _parse_obstacle(rd: _Reader, d: Any, path: str) -> Obstacle:
    d = rd.mapping(d, path)
    name = rd.name(rd.required(d, "name", path), f"{path}.name")
    shape = rd.string(rd.required(d, "shape", path), f"{path}.shape")
    if shape not in SHAPES:
        raise rd.fail(f"{path}.shape", f"unknown shape {shape!r} (expected one of {', '.join(SHAPES)})")
    extra = {"box": "size", "polygon": "vertices", "cylinder": "radius"}[shape]
    rd.unknown_keys(d, ("name", "shape", "pose", "mass", "movable", extra), path)
    pose = rd.pose(rd.required(d, "pose", path), f"{path}.pose")
    mass = rd.number(d.get("mass", 10.0), f"{path}.mass", positive=True, lo=MIN_MASS_KG, hi=MAX_MASS_KG, unit=" kg")
    movable = rd.boolean(d.get("movable", True), f"{path}.movable")
    kw: dict[str, Any] = {}
    if shape == "box":
        size = rd.vector(rd.required(d, "size", path), f"{path}.size", 2)
        kw["size"] = tuple(rd.length(s, f"{path}.size[{i}]") for i, s in enumerate(size))
    elif shape == "cylinder":
        kw["radius"] = rd.length(rd.required(d, "radius", path), f"{path}.radius")
    else:
        verts = rd.required(d, "vertices", path)
        if not isinstance(verts, list):
            raise rd.fail(f"{path}.vertices", f"expected a list of [x, y] points, got {kind(verts)}")
        if not 3 <= len(verts) <= MAX_VERTICES:
            raise rd.fail(f"{path}.vertices", f"a polygon has 3 to {MAX_VERTICES} vertices, got {len(verts)}")
        pts = tuple(rd.vector(v, f"{path}.vertices[{i}]", 2) for i, v in enumerate(verts))
        _check_polygon(rd, pts, f"{path}.vertices")
        kw["vertices"] = tuple((p[0], p[1]) for p in pts)
    return Obstacle(name=name, shape=shape, pose=pose, mass=mass, movable=movable, **kw)  # type: ignore[arg-type]


def _check_polygon(rd: _Reader, pts: tuple[tuple[float, ...], ...], path: str) -> None:
    """A polygon's vertices make a simple, strictly convex, counter-clockwise polygon within the
    format's size limits; otherwise one ScenarioError that says which rule and where.

    The checks go from the most basic fault to the least, so each polygon gets the message of its
    real fault: a vertex out of range, a repeated vertex (an edge shorter than MIN_EDGE_M), edges
    that cross or overlap (not simple), a vertex on the line through its neighbours, clockwise
    order, a reflex vertex, and last a sliver thinner than MIN_SIZE_M."""
    n = len(pts)
    for i, p in enumerate(pts):
        for k in (0, 1):
            if abs(p[k]) > MAX_SIZE_M:
                raise rd.fail(f"{path}[{i}][{k}]", f"must be between {-MAX_SIZE_M:g} and {MAX_SIZE_M:g} m "
                                                   f"(body frame), got {p[k]:g}")
    P = np.array(pts, dtype=float)
    E = np.roll(P, -1, axis=0) - P  # edge i runs from vertex i to vertex i + 1
    L = np.hypot(E[:, 0], E[:, 1])
    for i in range(n):
        if L[i] < MIN_EDGE_M:
            raise rd.fail(f"{path}[{(i + 1) % n}]", f"repeats vertex {i} (an edge shorter than {MIN_EDGE_M:g} m)")
    if not shapely.LinearRing(P).is_simple:
        raise rd.fail(path, "the polygon's edges cross or overlap (it is not a simple polygon)")
    # sine of the turn at vertex i + 1, from edge i to edge i + 1
    En, Ln = np.roll(E, -1, axis=0), np.roll(L, -1)
    turn = (E[:, 0] * En[:, 1] - E[:, 1] * En[:, 0]) / (L * Ln)
    for i in range(n):
        if abs(turn[i]) < 1e-9:
            raise rd.fail(f"{path}[{(i + 1) % n}]", "lies on the line through its neighbours (drop it)")
    area2 = float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))
    if area2 < 0:
        raise rd.fail(path, "polygon vertices must be counter-clockwise")
    for i in range(n):
        if turn[i] < 0:
            raise rd.fail(f"{path}[{(i + 1) % n}]", "polygon is not convex at this vertex")
    # width: the smallest extent across an edge (for a convex polygon, the thinnest direction)
    normal = np.stack([E[:, 1], -E[:, 0]], axis=1) / L[:, None]
    width = float((np.ptp(P @ normal.T, axis=0)).min())
    if width < MIN_SIZE_M:
        raise rd.fail(path, f"the polygon is {width:.3g} m thin, less than the {MIN_SIZE_M:g} m allowed")


def _check_names(rd: _Reader, scene: Scene) -> None:
    seen: dict[str, str] = {}
    for i, r in enumerate(scene.robots):
        if r.name in seen:
            raise rd.fail(f"robots[{i}].name", f"name {r.name!r} repeats ({seen[r.name]})")
        seen[r.name] = f"robots[{i}]"
    for i, o in enumerate(scene.obstacles):
        if o.name in seen:
            raise rd.fail(f"obstacles[{i}].name", f"name {o.name!r} repeats ({seen[o.name]})")
        seen[o.name] = f"obstacles[{i}]"


def _check_geometry(rd: _Reader, scene: Scene) -> None:
    """Obstacles inside the room and apart, robots and the vehicle's start and goal disks free
    (`batch.disk_overlaps`, the clearance graph's test too); touching is allowed everywhere."""
    size = scene.workspace.size
    shapes = [geo.shape2d(o) for o in scene.obstacles]
    for i, (o, sh) in enumerate(zip(scene.obstacles, shapes)):
        if geo.overlapping(float(geo.wall_distances(sh, size).min())):
            raise rd.fail(f"obstacles[{i}].pose", f"obstacle {o.name!r} leaves the workspace")
    polys = [geo.footprint(o) for o in scene.obstacles]
    tree = STRtree(polys)
    for i, p in enumerate(polys):
        for j in tree.query(p):
            j = int(j)
            if j <= i:
                continue
            if geo.overlapping(geo.distance(shapes[i], shapes[j])):
                raise rd.fail(f"obstacles[{j}].pose",
                              f"obstacle {scene.obstacles[j].name!r} overlaps {scene.obstacles[i].name!r}")
    arrays = gb.obstacle_arrays(scene.obstacles)
    for i, r in enumerate(scene.robots):
        hit = int(gb.disk_overlaps(arrays, size, [r.pose[:2]], r.radius)[0])
        if hit == gb.WALL_HIT:
            raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} leaves the workspace")
        if hit != gb.FREE:
            raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} overlaps obstacle {scene.obstacles[hit].name!r}")
        for q in scene.robots[:i]:
            if geo.overlapping(math.dist(r.pose[:2], q.pose[:2]) - r.radius - q.radius):
                raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} overlaps robot {q.name!r}")
    v = scene.vehicle
    for key, c in (("start", v.start), ("goal", v.goal)):
        hit = int(gb.disk_overlaps(arrays, size, [c], v.radius)[0])
        if hit == gb.WALL_HIT:
            raise rd.fail(f"vehicle.{key}", f"the vehicle's {key} disk (diameter {v.width}) overlaps the wall")
        if hit != gb.FREE:
            raise rd.fail(f"vehicle.{key}",
                          f"the vehicle's {key} disk overlaps obstacle {scene.obstacles[hit].name!r}")


# --------------------------------------------------------------------------------------------
# Files


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scenario file; raises ScenarioError (never a raw exception) on bad input,
    including what `files.load_yaml` refuses (not a regular file, too large, duplicate keys, ...)."""
    try:
        data = load_yaml(path, "scenario file")
    except InputFileError as e:
        raise ScenarioError(e.source, e.field, e.message) from None
    return parse_scene(data, str(path))


def obstacle_to_dict(o: Obstacle) -> dict[str, Any]:
    """The scenario-format mapping of one obstacle (defaults written out explicitly)."""
    d: dict[str, Any] = {"name": o.name, "shape": o.shape}
    if o.shape == "box":
        d["size"] = [float(v) for v in o.size]  # type: ignore[union-attr]
    elif o.shape == "polygon":
        d["vertices"] = [[float(a), float(b)] for a, b in o.vertices]  # type: ignore[union-attr]
    else:
        d["radius"] = float(o.radius)  # type: ignore[arg-type]
    d["pose"] = [float(v) for v in o.pose]
    d["mass"] = float(o.mass)
    d["movable"] = bool(o.movable)
    return d


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The scenario-format mapping of a scene (defaults written out explicitly)."""
    return {
        "name": scene.name,
        "workspace": {"size": [float(v) for v in scene.workspace.size]},
        "vehicle": {
            "width": float(scene.vehicle.width),
            "start": [float(v) for v in scene.vehicle.start],
            "goal": [float(v) for v in scene.vehicle.goal],
            "goal_radius": float(scene.vehicle.goal_radius),
        },
        "robots": [
            {"name": r.name, "radius": float(r.radius), "pose": [float(v) for v in r.pose],
             "max_speed": float(r.max_speed), "max_force": float(r.max_force)}
            for r in scene.robots
        ],
        "obstacles": [obstacle_to_dict(o) for o in scene.obstacles],
        "physics": {k: float(v) for k, v in dataclasses.asdict(scene.physics).items()},
    }


class _FlowList(list):
    pass


def _flow_list_representer(dumper: yaml.SafeDumper, data: _FlowList):
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=True)


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(_FlowList, _flow_list_representer)


def _flow_leaves(obj: Any) -> Any:
    """Write short numeric lists ([x, y], poses, vertices) in flow style, as in the format's example."""
    if isinstance(obj, dict):
        return {k: _flow_leaves(v) for k, v in obj.items()}
    if isinstance(obj, list):
        if all(isinstance(v, (int, float)) for v in obj):
            return _FlowList(float(v) for v in obj)
        return [_flow_leaves(v) for v in obj]
    return obj


def dump_scene(scene: Scene) -> str:
    """The scene as v1 scenario YAML text, with short numeric lists in flow style."""
    return yaml.dump(_flow_leaves(scene_to_dict(scene)), Dumper=_Dumper, sort_keys=False, width=100)


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write a scene as a v1 scenario file (it loads back to an equal Scene), atomically."""
    atomic_write(path, dump_scene(scene))
