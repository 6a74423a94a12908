"""The online push controller in the Drake world: tracking and recovery, with the motion cone."""
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from conftest import base_scene_dict
from pichs_drake import mechanics as mech
from pichs_drake.config import CONTROLLERS_DIR, load_config
from pichs_drake.control.push_mpc import PushController, PushMpcConfig, ReferenceSource, motion_cone
from pichs_drake.control.reference import TimedPath
from pichs_drake.scene import parse_scene
from pichs_drake.station import make_station


def test_config_file_matches_defaults():
    assert load_config(PushMpcConfig, CONTROLLERS_DIR / "push_mpc.yaml") == PushMpcConfig()


def test_motion_cone_of_a_centred_push():
    from pichs_drake.scene import Obstacle

    o = Obstacle(name="b", shape="box", pose=(0, 0, 0), size=(0.6, 0.4), mass=10.0)
    patch = mech.friction_patch(o, 0.4)
    G = motion_cone(patch, np.array([[-0.3, 0.0]]), np.array([[1.0, 0.0]]), 0.0)  # frictionless contact
    np.testing.assert_allclose(G[:, 0], [1.0, 0.0, 0.0], atol=1e-9)  # pure forward translation
    G = motion_cone(patch, np.array([[-0.3, 0.0]]), np.array([[1.0, 0.0]]), 0.5)
    assert G[0, 0] > 0 and G[0, 1] > 0 and G[1, 0] == pytest.approx(-G[1, 1])  # mirror-symmetric edges
    assert G[2, 0] * G[1, 0] < 0  # tilting the push left turns the box right (point pushed behind the centre)


def closed_loop(scene, contacts, path, kick_at=None, kick=(0.0, 0.4, 0.6)):
    st = make_station(scene)
    b = DiagramBuilder()
    b.AddSystem(st.diagram)
    ctrl = b.AddSystem(PushController(scene, reference=path.sample))
    ref = b.AddSystem(ReferenceSource(path))
    b.Connect(st.diagram.GetOutputPort("obstacle_poses_W"), ctrl.GetInputPort("obstacle_poses_W"))
    b.Connect(st.diagram.GetOutputPort("robot_poses_W"), ctrl.GetInputPort("robot_poses_W"))
    b.Connect(ref.get_output_port(0), ctrl.GetInputPort("obstacle_ref_W"))
    b.Connect(ctrl.GetOutputPort("robot_cmd_W"), st.diagram.GetInputPort("robot_cmd_W"))
    dg = b.Build()
    ctx = dg.CreateDefaultContext()
    st.set_poses(ctx, scene.poses())
    ctrl.set_mode(ctx, scene.obstacles[0], contacts)
    sim = Simulator(dg, ctx)
    errs, t = [], 0.0
    while t < path.end_time_s + 1.0 - 1e-9:
        t = round(t + 0.1, 6)
        sim.AdvanceTo(t)
        if kick_at is not None and abs(t - kick_at) < 1e-9:
            st.set_obstacle_velocity(ctx, scene.obstacles[0].name, kick)
        p = np.array(st.obstacle_poses(ctx)[scene.obstacles[0].name])
        r, _ = path.sample(t)
        errs.append((math.hypot(*(p[:2] - r[:2])), abs(math.degrees(p[2] - r[2]))))
    return np.array(errs), st, ctx


def box_scene(size, robots):
    d = base_scene_dict()
    d["workspace"]["size"] = [8.0, 5.0]
    d["vehicle"] = {"width": 1.0, "start": [0.6, 4.4], "goal": [7.4, 4.4]}
    d["obstacles"] = [{"name": "b", "shape": "box", "size": list(size), "pose": [2.0, 1.5, 0.0], "mass": 12.0}]
    d["robots"] = robots
    return parse_scene(d)


def test_tracks_a_straight_reference_with_one_robot():
    x0 = 2.0 - 0.3 - 0.18 - 0.002
    s = box_scene((0.6, 0.4), [{"name": "r0", "radius": 0.18, "pose": [x0, 1.5, 0.0]}])
    path = TimedPath.through([(2.0, 1.5, 0.0), (3.2, 1.5, 0.0)], 0.25, t0_s=0.5)
    errs, st, ctx = closed_loop(s, {"r0": (np.array([-0.3, 0.0]), np.array([1.0, 0.0]))}, path)
    assert errs[:, 0].max() < 0.03 and errs[-1, 0] < 0.01 and errs[:, 1].max() < 1.0
    assert st.obstacle_poses(ctx)["b"][0] > 3.15  # it really went 1.2 m


def test_recovers_after_a_kick_with_two_robots():
    x0 = 2.0 - 0.3 - 0.18 - 0.002
    s = box_scene((0.6, 1.0), [{"name": "r0", "radius": 0.18, "pose": [x0, 1.25, 0.0]},
                               {"name": "r1", "radius": 0.18, "pose": [x0, 1.75, 0.0]}])
    path = TimedPath.through([(2.0, 1.5, 0.0), (3.2, 1.5, 0.0)], 0.25, t0_s=0.5)
    contacts = {"r0": (np.array([-0.3, -0.25]), np.array([1.0, 0.0])),
                "r1": (np.array([-0.3, 0.25]), np.array([1.0, 0.0]))}
    errs, st, ctx = closed_loop(s, contacts, path, kick_at=2.0, kick=(0.0, 0.6, 0.9))
    after = errs[19:30]  # 2.0 s to 3.0 s
    assert after[:, 0].max() > 0.015 and after[:, 1].max() > 2.0  # the kick knocked it off the reference
    assert errs[-1, 0] < 0.025 and errs[-1, 1] < 0.5  # and it came back
    # both robots are pressing on their face (within 1 cm of touching), and along the face no
    # farther from their contact points than the slip the controller tolerates (+1 cm)
    p = np.array(st.obstacle_poses(ctx)["b"])
    c, sn = math.cos(p[2]), math.sin(p[2])
    for name, (pB, nB) in contacts.items():
        target = p[:2] + np.array([c * pB[0] - sn * pB[1], sn * pB[0] + c * pB[1]]) - 0.18 * np.array([c, sn])
        d = np.array(st.robot_poses(ctx)[name][:2]) - target
        assert abs(d @ [c, sn]) < 0.01 and abs(d @ [-sn, c]) < PushMpcConfig().slip_deadband_m + 0.01


def arc(sign: float, radius_m: float = 2.5, length_m: float = 1.5) -> TimedPath:
    a = np.linspace(0.0, length_m / radius_m, 40)
    poses = [(2.0 + radius_m * math.sin(t), 1.5 + sign * radius_m * (1 - math.cos(t)), sign * t) for t in a]
    return TimedPath.through(poses, 0.25, t0_s=0.5)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_tracks_a_curved_reference(sign):
    """A 1.5 m arc of radius 2.5 m, left and right. Two robots steer the box by pushing
    unequally (position within 4 cm, heading within 1.5 degrees, measured 2.6 cm / 0.5 deg); one
    robot can only steer by turning the box and pushing it forward, so it trades heading for path
    (position within 5 cm, measured 3.3 cm, heading 13 deg)."""
    x0 = 2.0 - 0.3 - 0.18 - 0.002
    two = box_scene((0.6, 1.0), [{"name": "r0", "radius": 0.18, "pose": [x0, 1.25, 0.0]},
                                 {"name": "r1", "radius": 0.18, "pose": [x0, 1.75, 0.0]}])
    errs, st, ctx = closed_loop(two, {"r0": (np.array([-0.3, -0.25]), np.array([1.0, 0.0])),
                                      "r1": (np.array([-0.3, 0.25]), np.array([1.0, 0.0]))}, arc(sign))
    assert errs[:, 0].max() < 0.04 and errs[:, 1].max() < 1.5
    assert sign * st.obstacle_poses(ctx)["b"][2] > 0.55  # it really turned (0.6 rad on the arc)
    one = box_scene((0.6, 0.4), [{"name": "r0", "radius": 0.18, "pose": [x0, 1.5, 0.0]}])
    errs, st, ctx = closed_loop(one, {"r0": (np.array([-0.3, 0.0]), np.array([1.0, 0.0]))}, arc(sign))
    assert errs[:, 0].max() < 0.05 and errs[-1, 0] < 0.03 and errs[:, 1].max() < 15.0
