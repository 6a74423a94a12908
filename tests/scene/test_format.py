"""Scenario files: every validation rule of docs/scenario-format.md, and lossless save/load."""
import copy
import math
import subprocess
import sys

import pytest
import yaml
from conftest import SCENARIOS, base_scene_dict

from pichs_drake.apps.cli import main
from pichs_drake.errors import ScenarioError, brief
from pichs_drake.files import MAX_INT_DIGITS
from pichs_drake.scene.format import dump_scene, load_scene, parse_scene, save_scene


def _set(d, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[int(k)] if k.isdigit() else d[k]
    last = keys[-1]
    if value is _DEL:
        del d[last]
    elif last.isdigit():
        d[int(last)] = value
    else:
        d[last] = value


_DEL = object()

# (path to spoil, new value, field the message must name)
BAD = [
    ("workspace", _DEL, "workspace"),
    ("vehicle.width", _DEL, "vehicle.width"),
    ("robots.0.radius", _DEL, "robots[0].radius"),
    ("obstacles.0.pose", _DEL, "obstacles[0].pose"),
    ("obstacles.0.size", _DEL, "obstacles[0].size"),
    ("obstacles.2.radius", _DEL, "obstacles[2].radius"),
    ("obstacles.1.vertices", _DEL, "obstacles[1].vertices"),
    # wrong types
    ("vehicle.width", "wide", "vehicle.width"),
    ("vehicle.start", [1.0], "vehicle.start"),
    ("robots.0.pose", "here", "robots[0].pose"),
    ("obstacles.0.movable", "yes", "obstacles[0].movable"),
    ("obstacles.0.mass", True, "obstacles[0].mass"),
    ("robots", {"r0": 1}, "robots"),
    ("obstacles.0.name", 5, "obstacles[0].name"),
    # NaN and infinite
    ("vehicle.start", [float("nan"), 2.0], "vehicle.start[0]"),
    ("obstacles.0.pose", [3.0, float("inf"), 0.0], "obstacles[0].pose[1]"),
    ("physics", {"mu_ground": float("nan")}, "physics.mu_ground"),
    # not positive
    ("obstacles.0.size", [0.8, 0.0], "obstacles[0].size[1]"),
    ("robots.0.radius", -0.1, "robots[0].radius"),
    ("obstacles.2.radius", 0.0, "obstacles[2].radius"),
    ("obstacles.0.mass", -3.0, "obstacles[0].mass"),
    ("vehicle.width", 0.0, "vehicle.width"),
    ("robots.0.max_speed", 0.0, "robots[0].max_speed"),
    ("robots.0.max_force", -80.0, "robots[0].max_force"),
    ("workspace.size", [6.0, -4.0], "workspace.size[1]"),
    # names and shapes
    ("obstacles.1.name", "b0", "obstacles[1].name"),
    ("robots.1.name", "r0", "robots[1].name"),
    ("obstacles.0.shape", "sphere", "obstacles[0].shape"),
    # polygons
    ("obstacles.1.vertices", [[0, 0], [0.3, 0]], "obstacles[1].vertices"),
    ("obstacles.1.vertices", [[-0.3, -0.3], [0.3, -0.3], [0.0, -0.1], [0.3, 0.3], [-0.3, 0.3]], "obstacles[1].vertices"),
    ("obstacles.1.vertices", [[-0.3, -0.2], [0.1, 0.3], [0.4, -0.2]], "obstacles[1].vertices"),
    # geometry
    ("obstacles.1.pose", [3.3, 2.0, 0.0], "obstacles[1].pose"),  # overlaps b0
    ("obstacles.0.pose", [5.8, 2.0, 0.0], "obstacles[0].pose"),  # leaves the room
    ("robots.0.pose", [0.1, 0.4, 0.0], "robots[0].pose"),  # leaves the room
    ("robots.0.pose", [3.0, 2.0, 0.0], "robots[0].pose"),  # inside b0
    ("robots.1.pose", [0.5, 0.5, 0.0], "robots[1].pose"),  # overlaps r0
    ("vehicle.goal", [4.5, 2.9], "vehicle.goal"),  # overlaps c0
    ("vehicle.start", [0.3, 2.0], "vehicle.start"),  # overlaps the wall
    # unknown fields are refused too (typos must not be silently ignored)
    ("vehicle.widht", 1.0, "vehicle.widht"),
    # physical limits (docs/scenario-format.md, "Limits"): what the world cannot build is refused
    ("obstacles.2.radius", 1e-300, "obstacles[2].radius"),
    ("obstacles.0.size", [0.8, 0.005], "obstacles[0].size[1]"),
    ("obstacles.0.size", [0.8, 1e-300], "obstacles[0].size[1]"),  # a sliver that passed through others
    ("obstacles.0.size", [60.0, 0.5], "obstacles[0].size[0]"),
    ("workspace.size", [1.7e308, 4.0], "workspace.size[0]"),
    ("workspace.size", [6.0, 51.0], "workspace.size[1]"),
    ("obstacles.0.mass", 1e-9, "obstacles[0].mass"),
    ("obstacles.0.mass", 2e4, "obstacles[0].mass"),
    ("obstacles.0.mass", "1e9", "obstacles[0].mass"),  # YAML 1.1 text: the hint says 1.0e+9
    ("obstacles.0.mass", 10**400, "obstacles[0].mass"),  # float() overflows
    ("obstacles.0.pose", [3.0, 2.0, 1e6], "obstacles[0].pose[2]"),
    ("robots.0.radius", 0.001, "robots[0].radius"),
    ("robots.0.max_speed", 50.0, "robots[0].max_speed"),
    ("robots.0.max_force", 1e6, "robots[0].max_force"),
    ("vehicle.width", 1e-300, "vehicle.width"),
    ("physics", {"mu_ground": 3.0}, "physics.mu_ground"),
    ("physics", {"gravity": 0.01}, "physics.gravity"),
    ("robots", [{"name": f"r{i}", "radius": 0.1, "pose": [0.2 + 0.3 * i, 0.2, 0.0]} for i in range(9)], "robots"),
    # reserved names: Drake's model instances, the station's bodies and geometries, the wall sides
    ("obstacles.2.name", "wall_left", "obstacles[2].name"),  # a fixed obstacle becomes a world geometry
    ("obstacles.0.name", "WorldModelInstance", "obstacles[0].name"),
    ("obstacles.0.name", "DefaultModelInstance", "obstacles[0].name"),
    ("obstacles.2.name", "floor", "obstacles[2].name"),
    ("obstacles.0.name", "vehicle", "obstacles[0].name"),
    ("obstacles.0.name", "wall", "obstacles[0].name"),
    ("obstacles.0.name", "wall:left", "obstacles[0].name"),
    ("robots.0.name", "DefaultModelInstance", "robots[0].name"),
    ("robots.0.name", "a::b", "robots[0].name"),
    ("obstacles.0.name", "two\nlines", "obstacles[0].name"),
    ("obstacles.0.name", "x" * 65, "obstacles[0].name"),
    ("name", "scene\nwith a line break", "name"),
    # degenerate polygons: each refused for its real fault
    ("obstacles.1.vertices", [[-0.3, -0.2], [0.4, -0.2], [0.4, -0.2], [0.1, 0.3]], "obstacles[1].vertices[2]"),
    ("obstacles.1.vertices", [[-0.3, -0.2], [0.05, -0.2], [0.4, -0.2], [0.1, 0.3]], "obstacles[1].vertices[1]"),
    ("obstacles.1.vertices", [[-0.3, -0.2], [0.4, -0.2], [0.1, -0.2 + 1e-9]], "obstacles[1].vertices"),
    ("obstacles.1.vertices", [[-0.3, -0.2], [0.4, -0.2], [0.1, 0.3]] * 30, "obstacles[1].vertices"),
]


@pytest.mark.parametrize("path,value,field", BAD, ids=[f"{p}={brief(v)}"[:40] for p, v, _ in BAD])
def test_each_rule_is_refused_naming_the_field(path, value, field):
    d = base_scene_dict()
    _set(d, path, value if value is _DEL else copy.deepcopy(value))
    with pytest.raises(ScenarioError) as e:
        parse_scene(d, "bad.yaml")
    assert e.value.field == field or e.value.field.startswith(field + "[")  # may name the element
    assert str(e.value).startswith(f"bad.yaml: {field}")


def test_base_scene_is_valid():
    s = parse_scene(base_scene_dict(), "t.yaml")
    assert [o.name for o in s.obstacles] == ["b0", "p0", "c0"]
    assert s.obstacle("c0").movable is False and s.obstacle("b0").movable is True
    assert s.robot("r0").max_force == 80.0 and s.vehicle.goal_radius == 0.3  # defaults
    assert s.physics.mu_ground == 0.4


def test_touching_is_allowed_overlapping_is_not():
    d = base_scene_dict()
    # b1 shares b0's right face exactly (b0 unrotated here).
    d["obstacles"][0]["pose"] = [3.0, 2.0, 0.0]
    d["obstacles"].append({"name": "b1", "shape": "box", "size": [0.4, 0.5], "pose": [3.6, 2.0, 0.0]})
    parse_scene(d)
    d["obstacles"][-1]["pose"] = [3.59, 2.0, 0.0]
    with pytest.raises(ScenarioError, match="overlaps"):
        parse_scene(d)


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_not_yaml_and_missing_file(tmp_path, capsys):
    bad = _write(tmp_path, "broken.yaml", "workspace: {size: [8, 5]\nvehicle: [")
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(bad) in err[0] and "YAML" in err[0]
    assert main(["validate", str(tmp_path / "nope.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["validate", str(_write(tmp_path, "list.yaml", "- 1\n- 2\n"))]) == 2
    assert "expected a mapping" in capsys.readouterr().err


@pytest.mark.parametrize("path,value,field", BAD[::4], ids=[f"{p}={brief(v)}"[:40] for p, v, _ in BAD[::4]])
def test_validate_command_exits_2_with_one_line(tmp_path, capsys, path, value, field):
    d = base_scene_dict()
    _set(d, path, value if value is _DEL else copy.deepcopy(value))
    f = _write(tmp_path, "bad.yaml", yaml.safe_dump(d))
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    if isinstance(value, int) and value >= 10**MAX_INT_DIGITS:  # refused by the loader: named by its line
        assert str(f) in err[0] and "digits is too large" in err[0]
        return
    assert str(f) in err[0] and field in err[0]


def test_validate_subprocess_no_traceback(tmp_path):
    d = base_scene_dict()
    d["obstacles"][0]["size"] = [0.8, float("nan")]
    f = _write(tmp_path, "nan.yaml", yaml.safe_dump(d))
    r = subprocess.run([sys.executable, "-m", "pichs_drake.apps.cli", "validate", str(f)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "obstacles[0].size[1]" in r.stderr
    ok = _write(tmp_path, "ok.yaml", yaml.safe_dump(base_scene_dict()))
    r = subprocess.run([sys.executable, "-m", "pichs_drake.apps.cli", "validate", str(ok)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_bad_arguments_are_one_line_exit_2(capsys):
    assert main(["generate", "--suite", "nominal", "--seed", "x", "-o", "a.yaml"]) == 2
    assert main(["generate", "--suite", "moon", "--seed", "1", "-o", "a.yaml"]) == 2
    assert main(["frobnicate"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("error:") for e in err)


@pytest.mark.parametrize("name", ["nominal.yaml", "dense30.yaml", "hardware_5x6.yaml", "office.yaml"])
def test_curated_scenes_round_trip(tmp_path, name):
    s = load_scene(SCENARIOS / name)
    save_scene(s, tmp_path / name)
    s2 = load_scene(tmp_path / name)
    assert s2 == s
    assert dump_scene(s2) == dump_scene(s)


def test_round_trip_keeps_exact_floats(tmp_path):
    d = base_scene_dict()
    d["obstacles"][0]["pose"] = [3.0, 2.0, math.pi / 7]
    s = parse_scene(d)
    save_scene(s, tmp_path / "x.yaml")
    assert load_scene(tmp_path / "x.yaml").obstacle("b0").pose[2] == math.pi / 7


def test_each_limit_is_accepted_at_its_edge():
    """The limits are inclusive: the smallest and largest values the format states still load."""
    from pichs_drake.scene import format as fmt

    d = base_scene_dict()
    d["obstacles"][0].update(size=[fmt.MIN_SIZE_M, fmt.MIN_SIZE_M], mass=fmt.MIN_MASS_KG)
    d["obstacles"][2].update(radius=fmt.MIN_SIZE_M, mass=fmt.MAX_MASS_KG)
    d["robots"][0].update(max_speed=fmt.MAX_SPEED_MPS, max_force=fmt.MAX_FORCE_N)
    d["physics"] = {"mu_ground": fmt.MAX_MU, "gravity": fmt.MIN_GRAVITY}
    s = parse_scene(d)
    assert s.obstacle("b0").size == (0.01, 0.01) and s.obstacle("c0").mass == 10_000.0
    d = base_scene_dict()
    d["workspace"]["size"] = [fmt.MAX_ROOM_M, fmt.MAX_ROOM_M]
    d["obstacles"][0].update(size=[fmt.MAX_SIZE_M, 10.0], pose=[25.0, 20.0, 0.0])
    assert parse_scene(d).workspace.size == (50.0, 50.0)


def test_the_yaml_exponent_hint_names_the_field():
    d = base_scene_dict()
    d["obstacles"][0]["mass"] = "1e9"
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]\.mass: expected a number, got the text '1e9' .*write 1\.0e\+9"):
        parse_scene(d, "m.yaml")


@pytest.mark.parametrize("verts", [
    [[-0.3, -0.2], [0.3, 0.2], [0.3, -0.2], [-0.3, 0.2]],  # a bow tie: zero signed area
    [[0.4 * math.cos(a), 0.4 * math.sin(a)] for a in (0.0, 4 * math.pi / 5, 8 * math.pi / 5, 2 * math.pi / 5,
                                                      6 * math.pi / 5)],  # a pentagram: winds twice
    [[-0.3, -0.2], [0.4, -0.2], [0.1, 0.3], [0.4, -0.2]],  # a vertex revisited
])
def test_self_intersecting_polygons_are_called_what_they_are(verts):
    """Not 'zero area' or 'must be counter-clockwise': the edges cross."""
    d = base_scene_dict()
    d["obstacles"][1]["vertices"] = verts
    with pytest.raises(ScenarioError, match="cross or overlap") as e:
        parse_scene(d)
    assert e.value.field == "obstacles[1].vertices"


def test_degenerate_shapes_placed_through_another_obstacle_are_not_silently_accepted():
    """A repeated vertex gave a NaN separating axis, so a polygon through b0 passed the overlap check."""
    d = base_scene_dict()
    d["obstacles"][0]["pose"] = [3.0, 2.0, 0.0]
    d["obstacles"][1].update(vertices=[[-0.3, -0.2], [0.4, -0.2], [0.4, -0.2], [0.1, 0.3]], pose=[3.0, 2.0, 0.0])
    with pytest.raises(ScenarioError, match="repeats vertex 1"):
        parse_scene(d)


def _yaml_file(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_files_that_would_hang_or_explode_are_refused_in_one_line(tmp_path, capsys):
    """FIFO, /dev/zero, a file over the size cap, an alias bomb in a field, nesting past the limit,
    a 400-digit mass, a duplicate key: each `error: FILE: WHERE: ...` and exit 2."""
    import os

    good = yaml.safe_dump(base_scene_dict(), sort_keys=False)
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    big = tmp_path / "big.yaml"
    with open(big, "wb") as fh:
        fh.truncate(50 << 20)
    bomb = "x: &l0 [a, a, a, a, a, a, a, a, a, a]\n" + "".join(
        f"x{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]\n" for k in range(1, 9))
    cases = {
        fifo: "not a regular file", "/dev/zero": "not a regular file", big: "more than the",
        _yaml_file(tmp_path, bomb + good.replace("name: t", "name: *l8"), "bomb.yaml"): "aliases are expanded",
        _yaml_file(tmp_path, good + "deep: " + "[" * 600 + "]" * 600 + "\n", "deep.yaml"): "nested more than",
        _yaml_file(tmp_path, good.replace("mass: 8.0", "mass: 1" + "0" * 399), "int.yaml"): "400 digits",
        _yaml_file(tmp_path, good.replace("  width: 1.0", "  width: 1.0\n  width: 0.1"), "dup.yaml"): "duplicate key",
    }
    for f, word in cases.items():
        assert main(["validate", str(f)]) == 2, f
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: {f}: ") and word in err[0], err


def _judged(d: dict) -> tuple[bool, bool, bool, bool]:
    """(validate accepts, WCCG start_free, WCCG goal_free, disk_overlaps says both ends free) of
    one scene mapping; the WCCG and the disk test get the scene even when validation refuses it."""
    import dataclasses

    from pichs_drake.scene import batch as gb
    from pichs_drake.wccg.graph import WCCG

    try:
        parse_scene(d)
        ok = True
    except ScenarioError:
        ok = False
    ok_d = dict(d, vehicle=dict(d["vehicle"], start=[0.6, 2.0], goal=[5.4, 2.0]))
    base = parse_scene(ok_d)  # the same room with ends known to be free, then the ends put back
    s = dataclasses.replace(base, vehicle=dataclasses.replace(base.vehicle, start=tuple(d["vehicle"]["start"]),
                                                              goal=tuple(d["vehicle"]["goal"])))
    q = WCCG(s).query(corridor=False)
    both = gb.disks_free(gb.obstacle_arrays(s.obstacles), s.workspace.size, [s.vehicle.start, s.vehicle.goal],
                         s.vehicle.radius).all()
    return ok, q.start_free, q.goal_free, bool(both)


@pytest.mark.parametrize("offset_m,free", [(0.0, True), (-1e-3, False), (1e-3, True)])
@pytest.mark.parametrize("what", ["wall", "box", "rotated box", "cylinder", "polygon"])
def test_validate_and_the_wccg_judge_a_start_disk_alike(what, offset_m, free):
    """One notion of free: the vehicle's start disk (W = 0.8 m) touching a wall or a fixed obstacle
    exactly, 1 mm into it, or 1 mm clear of it: validate, the WCCG's start_free and the disk test
    agree (touching is free, 1 mm in is an overlap). The goal is always free. (Before one test
    decided for all, the validator allowed 1e-6 m and the WCCG none: a touch computed as
    0.3999999999999999 m from the box's face was valid but not free.)"""
    d = base_scene_dict()
    d["obstacles"] = [{"name": "far", "shape": "box", "size": [0.2, 0.2], "pose": [3.0, 0.2, 0.0]}]
    r = 0.4  # W = 0.8 m: W/2 and the positions below are not exact binary fractions (a touch computed
    # in floating point is a few 1e-16 m either way)
    x, y = 1.3, 2.1  # the start; the obstacle is placed so that its nearest point is r + offset away
    gap = r + offset_m
    if what == "wall":
        x = 6.0 - gap  # the right wall
    elif what == "box":
        d["obstacles"].append({"name": "f", "shape": "box", "size": [0.4, 1.0], "pose": [x + gap + 0.2, y, 0.0],
                               "movable": False})
    elif what == "rotated box":  # a corner pointing at the start along +x
        h = 0.3 / math.sqrt(2)
        d["obstacles"].append({"name": "f", "shape": "box", "size": [0.3, 0.3], "pose": [x + gap + h, y, math.pi / 4],
                               "movable": False})
    elif what == "cylinder":
        d["obstacles"].append({"name": "f", "shape": "cylinder", "radius": 0.25, "pose": [x, y + gap + 0.25, 0.0],
                               "movable": False})
    else:  # a triangle with a vertical edge facing the start
        d["obstacles"].append({"name": "f", "shape": "polygon", "vertices": [[0.0, -0.3], [0.4, 0.0], [0.0, 0.3]],
                               "pose": [x + gap, y, 0.0], "movable": False})
    d["vehicle"] = {"width": 2 * r, "start": [x, y], "goal": [5.4, 2.0]}
    assert _judged(d) == (free, free, True, free)
