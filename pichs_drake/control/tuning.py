"""The push controller on one box in the Drake world: step and curved-reference responses for
tuning (`notebooks/04_push_controller_tuning.ipynb`, `tests/control/test_push_mpc.py`)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from pichs_drake.control.push_mpc import PushController, PushMpcConfig, ReferenceSource
from pichs_drake.control.reference import TimedPath
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.format import parse_scene
from pichs_drake.scene.model import Scene
from pichs_drake.world.station import make_station


def box_scene(size=(0.6, 0.4), robots: int = 1, mass_kg: float = 12.0, radius_m: float = 0.18) -> Scene:
    """An 8 x 5 m room with one box at (2, 1.5) and `robots` (1 or 2) robots touching its -x face
    (2 robots at a quarter of the face from either end). Returns the scene; `contacts(scene)` gives
    the matching mode."""
    x0 = 2.0 - size[0] / 2 - radius_m - 0.002
    ys = [1.5] if robots == 1 else [1.5 - size[1] / 4, 1.5 + size[1] / 4]
    d = {"name": f"box{robots}", "workspace": {"size": [8.0, 5.0]},
         "vehicle": {"width": 1.0, "start": [0.6, 4.4], "goal": [7.4, 4.4]},
         "obstacles": [{"name": "b", "shape": "box", "size": list(size), "pose": [2.0, 1.5, 0.0], "mass": mass_kg}],
         "robots": [{"name": f"r{i}", "radius": radius_m, "pose": [x0, y, 0.0]} for i, y in enumerate(ys)]}
    return parse_scene(d)


def contacts(scene: Scene) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The robots of `box_scene` on the box's -x face, pushing +x (body frame)."""
    o = scene.obstacles[0]
    return {r.name: (np.array([-o.size[0] / 2, r.pose[1] - o.pose[1]]), np.array([1.0, 0.0])) for r in scene.robots}


def arc(sign: float = 1.0, radius_m: float = 2.5, length_m: float = 1.5, speed_mps: float = 0.25) -> TimedPath:
    """A curved reference for the box: an arc turning left (sign 1) or right (-1), heading tangent."""
    a = np.linspace(0.0, length_m / radius_m, 40)
    poses = [(2.0 + radius_m * math.sin(t), 1.5 + sign * radius_m * (1 - math.cos(t)), sign * t) for t in a]
    return TimedPath.through(poses, speed_mps, t0_s=0.5)


def line(length_m: float = 1.2, speed_mps: float = 0.25) -> TimedPath:
    """A straight reference: the box moves `length_m` along +x."""
    return TimedPath.through([(2.0, 1.5, 0.0), (2.0 + length_m, 1.5, 0.0)], speed_mps, t0_s=0.5)


@dataclass
class Response:
    """A closed-loop push run sampled over time: position [m] and heading [deg] errors, box poses, final scene."""

    t_s: np.ndarray  # sample times [s]
    position_error_m: np.ndarray
    heading_error_deg: np.ndarray
    poses: np.ndarray  # (k, 3) the box
    final_scene: Scene

    @property
    def max_position_error_m(self) -> float:
        """The largest position error [m] from the reference over the run."""
        return float(self.position_error_m.max())


def closed_loop(scene: Scene, path: TimedPath, cfg: PushMpcConfig | None = None, contacts_B=None,
                kick_at_s: float | None = None, kick=(0.0, 0.4, 0.6), sample_s: float = 0.1,
                extra_s: float = 1.0) -> Response:
    """Run the push controller on the scene's first obstacle along `path` (sampled every
    sample_s); optionally kick the box (world twist) at kick_at_s."""
    st = make_station(scene)
    b = DiagramBuilder()
    b.AddSystem(st.diagram)
    ctrl = b.AddSystem(PushController(scene, cfg, reference=path.sample))
    ref = b.AddSystem(ReferenceSource(path))
    b.Connect(st.diagram.GetOutputPort("obstacle_poses_W"), ctrl.GetInputPort("obstacle_poses_W"))
    b.Connect(st.diagram.GetOutputPort("robot_poses_W"), ctrl.GetInputPort("robot_poses_W"))
    b.Connect(ref.get_output_port(0), ctrl.GetInputPort("obstacle_ref_W"))
    b.Connect(ctrl.GetOutputPort("robot_cmd_W"), st.diagram.GetInputPort("robot_cmd_W"))
    dg = b.Build()
    ctx = dg.CreateDefaultContext()
    st.set_poses(ctx, scene.poses())
    o = scene.obstacles[0]
    ctrl.set_mode(ctx, o, contacts_B if contacts_B is not None else contacts(scene))
    sim = Simulator(dg, ctx)
    ts, pe, he, P = [], [], [], []
    t = 0.0
    while t < path.end_time_s + extra_s - 1e-9:
        t = round(t + sample_s, 6)
        sim.AdvanceTo(t)
        if kick_at_s is not None and abs(t - kick_at_s) < 1e-9:
            st.set_obstacle_velocity(ctx, o.name, kick)
        p = np.array(st.obstacle_poses(ctx)[o.name])
        r, _ = path.sample(t)
        ts.append(t)
        pe.append(math.hypot(*(p[:2] - r[:2])))
        he.append(abs(math.degrees(geo.wrap_angle(p[2] - r[2]))))
        P.append(p)
    return Response(np.array(ts), np.array(pe), np.array(he), np.array(P), st.scene_at(ctx))
