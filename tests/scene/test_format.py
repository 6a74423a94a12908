"""Scenario files: every validation rule of docs/scenario-format.md, and lossless save/load."""
import copy
import math
import subprocess
import sys

import pytest
import yaml
from conftest import SCENARIOS, base_scene_dict

from pichs_drake.apps.cli import main
from pichs_drake.errors import ScenarioError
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
]


@pytest.mark.parametrize("path,value,field", BAD, ids=[f"{p}={v!r}"[:40] for p, v, _ in BAD])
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


@pytest.mark.parametrize("path,value,field", BAD[::4])
def test_validate_command_exits_2_with_one_line(tmp_path, capsys, path, value, field):
    d = base_scene_dict()
    _set(d, path, value if value is _DEL else copy.deepcopy(value))
    f = _write(tmp_path, "bad.yaml", yaml.safe_dump(d))
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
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


@pytest.mark.parametrize("name", ["nominal.yaml", "dense30.yaml", "hardware_5x6.yaml"])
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
