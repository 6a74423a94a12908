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

import yaml
from shapely import STRtree

from pichs_drake.errors import ScenarioError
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
            raise self.fail(path, f"expected a mapping, got {_kind(value)}")
        return value

    def required(self, d: dict, key: str, path: str) -> Any:
        """The value of `key` in `d`; raises ScenarioError if it is missing or null."""
        if key not in d or d[key] is None:
            raise self.fail(_join(path, key), "required field is missing")
        return d[key]

    def number(self, value: Any, path: str, positive: bool = False, nonneg: bool = False) -> float:
        """`value` as a finite float, optionally checked positive or non-negative; raises ScenarioError otherwise."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(path, f"expected a number, got {_kind(value)}")
        v = float(value)
        if not math.isfinite(v):
            raise self.fail(path, f"must be finite, got {value}")
        if positive and v <= 0.0:
            raise self.fail(path, f"must be positive, got {value}")
        if nonneg and v < 0.0:
            raise self.fail(path, f"must not be negative, got {value}")
        return v

    def vector(self, value: Any, path: str, n: int) -> tuple[float, ...]:
        """`value` as a tuple of exactly `n` finite floats; raises ScenarioError otherwise."""
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(path, f"expected a list of {n} numbers, got {_short(value)}")
        return tuple(self.number(v, f"{path}[{i}]") for i, v in enumerate(value))

    def string(self, value: Any, path: str) -> str:
        """`value` if it is a non-empty string; raises ScenarioError otherwise."""
        if not isinstance(value, str) or not value.strip():
            raise self.fail(path, f"expected a non-empty string, got {_kind(value)}")
        return value

    def boolean(self, value: Any, path: str) -> bool:
        """`value` if it is a bool (true/false); raises ScenarioError otherwise."""
        if not isinstance(value, bool):
            raise self.fail(path, f"expected true or false, got {_kind(value)}")
        return value

    def unknown_keys(self, d: dict, allowed: Iterable[str], path: str) -> None:
        """Raise ScenarioError naming the first key of `d` not in `allowed`, so typos are not silently ignored."""
        extra = sorted(set(map(str, d)) - set(allowed))
        if extra:
            raise self.fail(_join(path, extra[0]), f"unknown field (allowed: {', '.join(sorted(allowed))})")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    return f"{type(value).__name__} {_short(value)}"


def _short(value: Any) -> str:
    s = repr(value)
    return s if len(s) <= 40 else s[:37] + "..."


def parse_scene(data: Any, source: str = "<scene>") -> Scene:
    """Build and validate a Scene from parsed YAML data; raises ScenarioError on any bad field."""
    rd = _Reader(source)
    root = rd.mapping(data, "(top level)")
    rd.unknown_keys(root, ("name", "workspace", "vehicle", "robots", "obstacles", "physics"), "")
    name = rd.string(root.get("name", Path(source).stem), "name")

    ws_d = rd.mapping(rd.required(root, "workspace", ""), "workspace")
    rd.unknown_keys(ws_d, ("size",), "workspace")
    size = rd.vector(rd.required(ws_d, "size", "workspace"), "workspace.size", 2)
    for i, s in enumerate(size):
        if s <= 0:
            raise rd.fail(f"workspace.size[{i}]", f"must be positive, got {s}")
    workspace = Workspace(size=(size[0], size[1]))

    v_d = rd.mapping(rd.required(root, "vehicle", ""), "vehicle")
    rd.unknown_keys(v_d, ("width", "start", "goal", "goal_radius"), "vehicle")
    vehicle = Vehicle(
        width=rd.number(rd.required(v_d, "width", "vehicle"), "vehicle.width", positive=True),
        start=rd.vector(rd.required(v_d, "start", "vehicle"), "vehicle.start", 2),  # type: ignore[arg-type]
        goal=rd.vector(rd.required(v_d, "goal", "vehicle"), "vehicle.goal", 2),  # type: ignore[arg-type]
        goal_radius=rd.number(v_d.get("goal_radius", 0.3), "vehicle.goal_radius", positive=True),
    )

    robots_l = rd.required(root, "robots", "")
    if not isinstance(robots_l, list) or not (1 <= len(robots_l) <= 8):
        raise rd.fail("robots", f"expected a list of 1 to 8 robots, got {_short(robots_l)}")
    robots = tuple(_parse_robot(rd, r, f"robots[{i}]") for i, r in enumerate(robots_l))

    obstacles_l = root.get("obstacles", [])
    if obstacles_l is None:
        obstacles_l = []
    if not isinstance(obstacles_l, list):
        raise rd.fail("obstacles", f"expected a list, got {_kind(obstacles_l)}")
    obstacles = tuple(_parse_obstacle(rd, o, f"obstacles[{i}]") for i, o in enumerate(obstacles_l))

    ph_d = root.get("physics", {}) or {}
    ph_d = rd.mapping(ph_d, "physics")
    names = [f.name for f in dataclasses.fields(Physics)]
    rd.unknown_keys(ph_d, names, "physics")
    physics = Physics(**{
        k: rd.number(ph_d[k], f"physics.{k}", positive=True) for k in names if k in ph_d
    })

    scene = Scene(name=name, workspace=workspace, vehicle=vehicle, robots=robots, obstacles=obstacles,
                  physics=physics)
    _check_names(rd, scene)
    _check_geometry(rd, scene)
    return scene


def _parse_robot(rd: _Reader, d: Any, path: str) -> Robot:
    d = rd.mapping(d, path)
    rd.unknown_keys(d, ("name", "radius", "pose", "max_speed", "max_force"), path)
    return Robot(
        name=rd.string(rd.required(d, "name", path), f"{path}.name"),
        radius=rd.number(rd.required(d, "radius", path), f"{path}.radius", positive=True),
        pose=rd.vector(rd.required(d, "pose", path), f"{path}.pose", 3),  # type: ignore[arg-type]
        max_speed=rd.number(d.get("max_speed", 0.5), f"{path}.max_speed", positive=True),
        max_force=rd.number(d.get("max_force", 80.0), f"{path}.max_force", positive=True),
    )


def _parse_obstacle(rd: _Reader, d: Any, path: str) -> Obstacle:
    d = rd.mapping(d, path)
    name = rd.string(rd.required(d, "name", path), f"{path}.name")
    shape = rd.string(rd.required(d, "shape", path), f"{path}.shape")
    if shape not in SHAPES:
        raise rd.fail(f"{path}.shape", f"unknown shape {shape!r} (expected one of {', '.join(SHAPES)})")
    extra = {"box": "size", "polygon": "vertices", "cylinder": "radius"}[shape]
    rd.unknown_keys(d, ("name", "shape", "pose", "mass", "movable", extra), path)
    pose = rd.vector(rd.required(d, "pose", path), f"{path}.pose", 3)
    mass = rd.number(d.get("mass", 10.0), f"{path}.mass", positive=True)
    movable = rd.boolean(d.get("movable", True), f"{path}.movable")
    kw: dict[str, Any] = {}
    if shape == "box":
        size = rd.vector(rd.required(d, "size", path), f"{path}.size", 2)
        for i, s in enumerate(size):
            if s <= 0:
                raise rd.fail(f"{path}.size[{i}]", f"must be positive, got {s}")
        kw["size"] = (size[0], size[1])
    elif shape == "cylinder":
        kw["radius"] = rd.number(rd.required(d, "radius", path), f"{path}.radius", positive=True)
    else:
        verts = rd.required(d, "vertices", path)
        if not isinstance(verts, list):
            raise rd.fail(f"{path}.vertices", f"expected a list of [x, y] points, got {_kind(verts)}")
        if len(verts) < 3:
            raise rd.fail(f"{path}.vertices", f"a polygon needs at least 3 vertices, got {len(verts)}")
        pts = tuple(rd.vector(v, f"{path}.vertices[{i}]", 2) for i, v in enumerate(verts))
        _check_convex_ccw(rd, pts, f"{path}.vertices")
        kw["vertices"] = tuple((p[0], p[1]) for p in pts)
    return Obstacle(name=name, shape=shape, pose=pose, mass=mass, movable=movable, **kw)  # type: ignore[arg-type]


def _check_convex_ccw(rd: _Reader, pts: tuple[tuple[float, ...], ...], path: str) -> None:
    n = len(pts)
    area2 = sum(pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1] for i in range(n))
    if abs(area2) < 1e-12:
        raise rd.fail(path, "polygon has zero area")
    if area2 < 0:
        raise rd.fail(path, "polygon vertices must be counter-clockwise")
    for i in range(n):
        a, b, c = pts[i], pts[(i + 1) % n], pts[(i + 2) % n]
        cross = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
        if cross < -1e-12:
            raise rd.fail(f"{path}[{(i + 1) % n}]", "polygon is not convex at this vertex")
    # A convex CCW polygon turns once in total; a star-shaped self-intersection turns more.
    turn = 0.0
    for i in range(n):
        a, b, c = pts[i], pts[(i + 1) % n], pts[(i + 2) % n]
        h1 = math.atan2(b[1] - a[1], b[0] - a[0])
        h2 = math.atan2(c[1] - b[1], c[0] - b[0])
        turn += geo.wrap_angle(h2 - h1)
    if abs(turn - 2 * math.pi) > 1e-6:
        raise rd.fail(path, "polygon is not simple and convex (it winds more than once)")


def _check_names(rd: _Reader, scene: Scene) -> None:
    seen: dict[str, str] = {}
    for i, r in enumerate(scene.robots):
        if r.name in seen:
            raise rd.fail(f"robots[{i}].name", f"name {r.name!r} repeats ({seen[r.name]})")
        seen[r.name] = f"robots[{i}]"
    for i, o in enumerate(scene.obstacles):
        if o.name in seen:
            raise rd.fail(f"obstacles[{i}].name", f"name {o.name!r} repeats ({seen[o.name]})")
        if o.name == geo.WALL:
            raise rd.fail(f"obstacles[{i}].name", "the name 'wall' is reserved for the room's boundary")
        seen[o.name] = f"obstacles[{i}]"


# Geometric tolerance for "touching is allowed, overlapping is not" [m].
OVERLAP_TOL = 1e-6


def _check_geometry(rd: _Reader, scene: Scene) -> None:
    W, H = scene.workspace.size
    polys = [geo.footprint(o) for o in scene.obstacles]
    for i, (o, p) in enumerate(zip(scene.obstacles, polys)):
        xmin, ymin, xmax, ymax = p.bounds
        if xmin < -OVERLAP_TOL or ymin < -OVERLAP_TOL or xmax > W + OVERLAP_TOL or ymax > H + OVERLAP_TOL:
            raise rd.fail(f"obstacles[{i}].pose", f"obstacle {o.name!r} leaves the workspace")
    shapes = [geo.shape2d(o) for o in scene.obstacles]
    tree = STRtree(polys)
    for i, p in enumerate(polys):
        for j in tree.query(p):
            j = int(j)
            if j <= i:
                continue
            if geo.overlap_depth(shapes[i], shapes[j]) > OVERLAP_TOL:
                raise rd.fail(f"obstacles[{j}].pose",
                              f"obstacle {scene.obstacles[j].name!r} overlaps {scene.obstacles[i].name!r}")
    for i, r in enumerate(scene.robots):
        x, y, _ = r.pose
        if x - r.radius < -OVERLAP_TOL or y - r.radius < -OVERLAP_TOL or x + r.radius > W + OVERLAP_TOL \
                or y + r.radius > H + OVERLAP_TOL:
            raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} leaves the workspace")
        for j, sh in enumerate(shapes):
            if geo.point_distance(sh, (x, y)) < r.radius - OVERLAP_TOL:
                raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} overlaps obstacle {scene.obstacles[j].name!r}")
        for k, q in enumerate(scene.robots[:i]):
            if math.hypot(x - q.pose[0], y - q.pose[1]) < r.radius + q.radius - OVERLAP_TOL:
                raise rd.fail(f"robots[{i}].pose", f"robot {r.name!r} overlaps robot {q.name!r}")
    v = scene.vehicle
    for key, c in (("start", v.start), ("goal", v.goal)):
        x, y = c
        rv = v.radius
        if x - rv < -OVERLAP_TOL or y - rv < -OVERLAP_TOL or x + rv > W + OVERLAP_TOL or y + rv > H + OVERLAP_TOL:
            raise rd.fail(f"vehicle.{key}", f"the vehicle's {key} disk (diameter {v.width}) overlaps the wall")
        for j, sh in enumerate(shapes):
            if geo.point_distance(sh, (x, y)) < rv - OVERLAP_TOL:
                raise rd.fail(f"vehicle.{key}",
                              f"the vehicle's {key} disk overlaps obstacle {scene.obstacles[j].name!r}")


# --------------------------------------------------------------------------------------------
# Files


def load_scene(path: str | Path) -> Scene:
    """Load and validate a scenario file; raises ScenarioError (never a raw exception) on bad input."""
    p = Path(path)
    src = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(src, "(file)", "no such file") from None
    except IsADirectoryError:
        raise ScenarioError(src, "(file)", "is a directory, not a scenario file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(src, "(file)", f"cannot be read: {e}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "(file)"
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ScenarioError(src, where, f"not valid YAML: {problem}") from None
    return parse_scene(data, src)


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """The scenario-format mapping of a scene (defaults written out explicitly)."""
    def obstacle(o: Obstacle) -> dict[str, Any]:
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
        "obstacles": [obstacle(o) for o in scene.obstacles],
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
    """Write a scene as a v1 scenario file (it loads back to an equal Scene)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(dump_scene(scene), encoding="utf-8")
