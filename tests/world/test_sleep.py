"""Sleeping obstacles of the execution world (world/sleep.py): locking a resting body changes nothing."""
import numpy as np
import pytest
from conftest import wide_room_dict
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from pichs_drake.control.reference import PathTracker, TimedPath
from pichs_drake.scene.format import parse_scene
from pichs_drake.world.sleep import Sleep, resting
from pichs_drake.world.station import StationConfig, make_station

START = (2.5 - 0.25 - 0.18 - 0.001, 2.0)  # the robot 1 mm behind a's face


def chain_scene():
    """r0 pushes a (at x = 2.5) 1.2 m along x into b (0.7 m on); c rests far away."""
    d = wide_room_dict()
    d["obstacles"] = [
        {"name": "a", "shape": "box", "size": [0.5, 0.5], "pose": [2.5, 2.0, 0.0], "mass": 6.0},
        {"name": "b", "shape": "cylinder", "radius": 0.25, "pose": [3.2, 2.05, 0.0], "mass": 6.0},
        {"name": "c", "shape": "box", "size": [0.6, 0.4], "pose": [6.5, 3.0, 0.4], "mass": 10.0},
    ]
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [*START, 0.0]}]
    return parse_scene(d)


def run(scene, lockable: bool, sleep: bool, t_end=5.0, dt_check=0.1):
    """The push in a 5 ms station; with `sleep`, Sleep.update before every check period. Returns
    (final poses, the sleepers seen at each check, the Sleep)."""
    st = make_station(scene, StationConfig(time_step_s=0.005, lockable=lockable))
    b = DiagramBuilder()
    b.AddSystem(st.diagram)
    path = TimedPath.through([(*START, 0.0), (START[0] + 1.2, 2.0, 0.0)], 0.3)
    tr = b.AddSystem(PathTracker([path]))
    b.Connect(st.diagram.GetOutputPort("robot_poses_W"), tr.get_input_port(0))
    b.Connect(tr.get_output_port(0), st.diagram.GetInputPort("robot_cmd_W"))
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    st.set_poses(ctx, scene.poses())
    sim = Simulator(diagram, ctx)
    zz = Sleep(st) if sleep else None
    seen, t = [], 0.0
    while t < t_end - 1e-9:
        if zz is not None:
            seen.append(set(zz.update(ctx, dt_check)))
        t = round(t + dt_check, 9)
        sim.AdvanceTo(t)
    return st.scene_at(ctx).poses(), seen, zz


def test_sleeping_obstacles_move_as_free_ones():
    scene = chain_scene()
    free, _, _ = run(scene, lockable=True, sleep=False)
    slept, seen, zz = run(scene, lockable=True, sleep=True)
    # the push really happened: a pushed b along, and each of b, c slept at some point
    assert free["b"][0] > 3.5
    assert "b" in seen[0] and "c" in seen[0] and "a" not in seen[0]  # a is touched by the robot from the start
    assert zz.wakes >= 1 and all("c" in s for s in seen)  # b was woken before a reached it; c never
    for name in ("a", "b", "c"):
        assert np.allclose(slept[name], free[name], atol=1e-6), (name, slept[name], free[name])
    # and the lockable world (a slab floor on a welded body) is the half-space world
    plain, _, _ = run(scene, lockable=False, sleep=False)
    for name in ("a", "b", "c"):
        assert np.allclose(plain[name], free[name], atol=1e-4), (name, plain[name], free[name])


def test_sleep_needs_a_lockable_station():
    with pytest.raises(ValueError, match="lockable"):
        Sleep(make_station(chain_scene()))


def test_resting_is_the_closure_of_the_margin():
    d = wide_room_dict()
    # a chain of three 0.4 m boxes 3 cm apart from x = 2, a lone one at x = 5; the robot far from all
    d["obstacles"] = [{"name": f"k{i}", "shape": "box", "size": [0.4, 0.4], "pose": [2.0 + 0.43 * i, 2.0, 0.0], "mass": 5.0}
                      for i in range(3)]
    d["obstacles"].append({"name": "lone", "shape": "box", "size": [0.4, 0.4], "pose": [5.0, 2.0, 0.0], "mass": 5.0})
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [7.0, 0.5, 0.0]}]
    scene = parse_scene(d)
    everyone = {"k0", "k1", "k2", "lone"}
    assert resting(scene, set(), 0.05) == everyone  # nothing moves: everything may sleep
    assert resting(scene, {"k0"}, 0.05) == {"lone"}  # k0 awake wakes k1 (3 cm), which wakes k2
    assert resting(scene, {"k0"}, 0.02) == {"k1", "k2", "lone"}  # 3 cm is clear of a 2 cm margin
    near = parse_scene({**d, "robots": [{"name": "r0", "radius": 0.18, "pose": [5.0, 2.0 - 0.2 - 0.18 - 0.04, 0.0]}]})
    assert resting(near, set(), 0.05) == {"k0", "k1", "k2"}  # a robot 4 cm from `lone` keeps it awake


def test_each_body_reaches_as_far_as_it_can_move():
    d = wide_room_dict()
    # a robot at x = 1; box f 8 cm beyond its rim, box g 12 cm beyond f's right face
    d["obstacles"] = [{"name": "f", "shape": "box", "size": [0.4, 0.4], "pose": [1.0 + 0.18 + 0.08 + 0.2, 2.0, 0.0], "mass": 5.0},
                      {"name": "g", "shape": "box", "size": [0.4, 0.4], "pose": [1.46 + 0.2 + 0.12 + 0.2, 2.0, 0.0], "mass": 5.0}]
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [1.0, 2.0, 0.0]}]
    scene = parse_scene(d)
    # the robot can move 5 cm before the next check: f (8 cm) is within 5 + 5 cm, g is not reached through
    # f if f can move only 5 cm (12 > 10), but is if f may be pushed 10 cm (12 < 15)
    assert resting(scene, set(), 0.05, {"r0": 0.05, "f": 0.05, "g": 0.05}) == {"g"}
    assert resting(scene, set(), 0.05, {"r0": 0.05, "f": 0.10, "g": 0.10}) == set()
    assert resting(scene, set(), 0.05, {"r0": 0.02}) == {"f", "g"}  # 8 cm is beyond 5 + 2 cm
