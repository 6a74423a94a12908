"""The Drake world: each test asserts a physical number that a wrong contact set-up would miss."""
import math

import numpy as np
import pytest
from conftest import wide_room_dict
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from pichs_drake.control.reference import PathTracker, TimedPath
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.format import parse_scene
from pichs_drake.world.station import (
    StationConfig,
    combined_friction,
    friction_materials,
    make_station,
    stop_distance,
)


def cross2(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def one_box_scene(mass=10.0, theta=0.0, robot_xy=None, shape="box", mu_ground=0.4):
    d = wide_room_dict()
    d["physics"] = {"mu_ground": mu_ground}
    o = {"name": "b", "shape": shape, "pose": [2.5, 2.0, theta], "mass": mass}
    if shape == "box":
        o["size"] = [0.6, 0.4]
    elif shape == "cylinder":
        o["radius"] = 0.25
    else:
        o["vertices"] = [[-0.3, -0.25], [0.35, -0.2], [0.3, 0.25], [-0.25, 0.3]]
    d["obstacles"] = [o]
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [*(robot_xy or (0.4, 0.4)), theta]}]
    return parse_scene(d)


@pytest.mark.parametrize("shape", ["box", "cylinder", "polygon"])
def test_launched_obstacle_stops_after_coulomb_distance(shape):
    scene = one_box_scene(shape=shape)
    st = make_station(scene)
    ctx = st.create_context()
    d = np.array([math.cos(0.4), math.sin(0.4)])
    st.set_obstacle_velocity(ctx, "b", (*d, 0.0))
    Simulator(st.diagram, ctx).AdvanceTo(1.5)
    p = np.array(st.obstacle_poses(ctx)["b"])
    travelled = float(np.linalg.norm(p[:2] - np.array(scene.obstacle("b").pose[:2])))
    expected = stop_distance(1.0, 0.4, 9.81)
    assert abs(travelled - expected) / expected < 0.05, (travelled, expected)
    # straight along the launch direction, no spin picked up
    assert abs(cross2(d, p[:2] - scene.obstacle("b").pose[:2])) < 2e-3
    assert abs(p[2] - scene.obstacle("b").pose[2]) < math.radians(1.0)
    assert np.allclose(st.plant.GetVelocities(st.plant_context(ctx)), 0.0, atol=1e-3)  # at rest


@pytest.mark.parametrize("shape", ["box", "cylinder"])
def test_spun_obstacle_stops_after_the_pressure_patch_time(shape):
    """Spun in place at w0, a uniform pressure patch brakes with torque mu m g k (k the patch's mean
    distance from the centre: 2R/3 for a disk, numerically for a rectangle), so it stops after
    t = Izz w0 / (mu m g k). The floor contacts must stand in for the patch: a single point (which
    never stops) or the footprint's corners (30 % early) would miss this."""
    scene = one_box_scene(shape=shape)
    o = scene.obstacle("b")
    if shape == "cylinder":
        k, izz = 2.0 * o.radius / 3.0, 0.5 * o.mass * o.radius ** 2
    else:
        a, b = o.size
        g = np.stack(np.meshgrid(np.linspace(-a / 2, a / 2, 401), np.linspace(-b / 2, b / 2, 401)), -1)
        k, izz = float(np.linalg.norm(g, axis=-1).mean()), o.mass * (a * a + b * b) / 12.0
    st = make_station(scene)
    ctx = st.create_context()
    w0 = 6.0
    st.set_obstacle_velocity(ctx, "b", (0.0, 0.0, w0))
    sim = Simulator(st.diagram, ctx)
    expected = izz * w0 / (0.4 * o.mass * 9.81 * k)
    t, dt = 0.0, 0.005
    while st.plant.GetVelocities(st.plant_context(ctx), st.obstacle_models["b"])[2] > 0.05 * w0 and t < 3.0:
        t += dt
        sim.AdvanceTo(t)
    stopped = t / 0.95  # linear decay: 95 % of the spin is gone at 0.95 of the stop time
    assert abs(stopped - expected) / expected < 0.05, (stopped, expected)


def test_stop_distance_scales_with_friction():
    # Half the friction, twice the slide: a check that mu_ground really reaches the box-floor pair.
    scene = one_box_scene(mu_ground=0.2)
    st = make_station(scene)
    ctx = st.create_context()
    st.set_obstacle_velocity(ctx, "b", (1.0, 0.0, 0.0))
    Simulator(st.diagram, ctx).AdvanceTo(1.5)
    travelled = st.obstacle_poses(ctx)["b"][0] - 2.5
    assert abs(travelled - stop_distance(1.0, 0.2)) / stop_distance(1.0, 0.2) < 0.05


def test_friction_materials_realise_pair_coefficients():
    from pichs_drake.scene.model import Physics

    ph = Physics(mu_ground=0.4, mu_contact=0.5, mu_obstacle=0.3)
    floor, obst, robot, eff = friction_materials(ph)
    assert combined_friction(floor, floor) == pytest.approx(0.4)  # the floor against the floor contacts
    assert combined_friction(robot, obst) == pytest.approx(0.5)
    assert combined_friction(obst, obst) == pytest.approx(0.3) and eff == pytest.approx(0.3)


class Push:
    """One robot following a straight timed path in a station; samples clearances while it runs."""

    def __init__(self, scene, waypoints, speed, dt=0.005):
        self.scene = scene
        self.st = make_station(scene, StationConfig(time_step_s=dt))
        b = DiagramBuilder()
        b.AddSystem(self.st.diagram)
        self.path = TimedPath.through(waypoints, speed)
        tr = b.AddSystem(PathTracker([self.path]))
        b.Connect(self.st.diagram.GetOutputPort("robot_poses_W"), tr.get_input_port(0))
        b.Connect(tr.get_output_port(0), self.st.diagram.GetInputPort("robot_cmd_W"))
        self.diagram = b.Build()
        self.ctx = self.diagram.CreateDefaultContext()
        self.st.set_poses(self.ctx, scene.poses())
        self.sim = Simulator(self.diagram, self.ctx)

    def run(self, t_end, sample_dt=0.05):
        worst = np.inf
        t = 0.0
        while t < t_end:
            t = min(t_end, t + sample_dt)
            self.sim.AdvanceTo(t)
            s = self.st.scene_at(self.ctx)
            for r in s.robots:
                for o in s.obstacles:
                    worst = min(worst, geo.distance(geo.disk(r.pose[:2], r.radius), geo.shape2d(o)))
        return worst


@pytest.mark.parametrize("theta", [0.0, 0.7])
def test_centred_push_keeps_yaw(theta):
    # The robot starts 1 mm behind the box's face and pushes through its centre at 0.3 m/s for 1 m.
    u = np.array([math.cos(theta), math.sin(theta)])
    c = np.array([2.5, 2.0])
    start = c - u * (0.3 + 0.18 + 0.001)
    scene = one_box_scene(theta=theta, robot_xy=tuple(start))
    push = Push(scene, [(*start, theta), (*(start + u * 1.0), theta)], 0.3)
    worst = push.run(push.path.end_time_s + 0.5)
    p = np.array(push.st.obstacle_poses(push.ctx)["b"])
    moved = float(np.dot(p[:2] - c, u))
    assert moved > 0.95, moved  # it really went along (about 1 m minus the initial gap)
    assert abs(math.degrees(p[2] - theta)) < 2.0
    assert abs(cross2(u, p[:2] - c)) < 0.02  # no sideways drift
    assert worst > -0.01  # no interpenetration beyond 1 cm


def test_overloaded_box_does_not_move():
    # Floor friction 0.4 * 25 kg * 9.81 = 98 N exceeds the robot's 80 N: the box must hold still.
    start = np.array([2.5 - 0.3 - 0.18 - 0.001, 2.0])
    scene = one_box_scene(mass=25.0, robot_xy=tuple(start))
    assert 0.4 * 25.0 * 9.81 > scene.robot("r0").max_force
    push = Push(scene, [(*start, 0.0), (start[0] + 1.0, start[1], 0.0)], 0.3)
    worst = push.run(4.0)
    p = push.st.obstacle_poses(push.ctx)["b"]
    assert math.hypot(p[0] - 2.5, p[1] - 2.0) < 0.01
    assert worst > -0.01
    # the robot was stopped by the box, not by a weak drive: its force saturates at max_force
    x = push.st.plant.GetPositionsAndVelocities(push.st.plant_context(push.ctx))
    f = push.st.drive.forces(x, np.array([[0.3, 0.0, 0.0]]))
    assert np.linalg.norm(f[0, :2]) == pytest.approx(80.0)


def test_light_box_moves_with_capped_force():
    # 15 kg needs 59 N: a single 80 N robot pushes it along the whole way.
    start = np.array([2.5 - 0.3 - 0.18 - 0.001, 2.0])
    scene = one_box_scene(mass=15.0, robot_xy=tuple(start))
    push = Push(scene, [(*start, 0.0), (start[0] + 0.6, start[1], 0.0)], 0.3)
    push.run(push.path.end_time_s + 0.3)
    assert push.st.obstacle_poses(push.ctx)["b"][0] - 2.5 > 0.55


def test_obstacles_pushed_together_do_not_interpenetrate():
    d = wide_room_dict()
    d["obstacles"] = [
        {"name": "a", "shape": "box", "size": [0.5, 0.5], "pose": [2.5, 2.0, 0.0], "mass": 6.0},
        {"name": "b", "shape": "cylinder", "radius": 0.25, "pose": [3.2, 2.05, 0.0], "mass": 6.0},
    ]
    start = (2.5 - 0.25 - 0.18 - 0.001, 2.0)
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [*start, 0.0]}]
    scene = parse_scene(d)
    push = Push(scene, [(*start, 0.0), (start[0] + 1.2, 2.0, 0.0)], 0.3)
    worst_robot = push.run(push.path.end_time_s + 0.3)
    s = push.st.scene_at(push.ctx)
    assert s.obstacle("b").pose[0] > 3.5  # a pushed b along
    assert geo.distance(geo.shape2d(s.obstacle("a")), geo.shape2d(s.obstacle("b"))) > -0.01
    assert worst_robot > -0.01
