"""`pichs demo`: one robot pushes one obstacle for a few seconds in the Drake world.

What it does is real and nothing more: it picks a push that a straight approach can reach (the
planner of later parts replaces this choice), drives the robot there and pushes through the
obstacle's centre with the timed-path tracker, all simulated in Drake, recorded in Meshcat.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import LineString

from pichs_drake import geometry as geo
from pichs_drake.errors import PichsError
from pichs_drake.scene import Obstacle, Robot, Scene

APPROACH_GAP_M = 0.03  # [m] pre-contact standoff
TRANSIT_SPEED_MPS = 0.5
PUSH_SPEED_MPS = 0.3


@dataclass(frozen=True)
class DemoPush:
    robot: str
    obstacle: str
    direction_W: tuple[float, float]  # unit push direction
    precontact_W: tuple[float, float]  # robot centre before contact
    push_m: float  # planned push distance of the robot past first contact


def _support(o: Obstacle, d: np.ndarray) -> float:
    """How far the obstacle's footprint reaches from its centre along unit direction d."""
    s = geo.shape2d(o)
    return float(np.max((s.core_W - np.array(o.pose[:2])) @ d)) + s.rho


def pick_push(scene: Scene, push_m: float = 0.6) -> DemoPush:
    """The nearest (robot, obstacle, body-axis direction) whose straight approach and push are free."""
    X, Y = scene.workspace.size
    room = shapely.box(0, 0, X, Y)
    fps = {o.name: geo.footprint(o) for o in scene.obstacles}
    cands = []
    for r in scene.robots:
        for o in scene.obstacles:
            if not o.movable:
                continue
            c = np.array(o.pose[:2])
            for k in range(4):
                th = o.pose[2] + k * math.pi / 2
                d = np.array([math.cos(th), math.sin(th)])
                pre = c - d * (_support(o, -d) + r.radius + APPROACH_GAP_M)
                cands.append((float(np.linalg.norm(pre - r.pose[:2])), r, o, d, pre))
    cands.sort(key=lambda t: t[0])
    for _, r, o, d, pre in cands:
        if _free_push(scene, room, fps, r, o, d, pre, push_m):
            return DemoPush(r.name, o.name, (float(d[0]), float(d[1])), (float(pre[0]), float(pre[1])), push_m)
    raise PichsError(f"{scene.name}: no robot can reach a straight push of a movable obstacle; "
                     "the demo needs one free approach")


def _free_push(scene: Scene, room, fps: dict, r: Robot, o: Obstacle, d: np.ndarray, pre: np.ndarray,
               push_m: float) -> bool:
    approach = LineString([r.pose[:2], pre]).buffer(r.radius + 0.02)
    if not room.contains(approach):
        return False
    travel = push_m + APPROACH_GAP_M
    swept = shapely.union_all([
        shapely.affinity.translate(fps[o.name], *(d * travel)).union(fps[o.name]).convex_hull,
        LineString([pre, pre + d * travel]).buffer(r.radius + 0.02),
    ])
    if not room.contains(swept):
        return False
    for name, fp in fps.items():
        if name != o.name and (approach.intersects(fp) or swept.buffer(0.05).intersects(fp)):
            return False
        if name == o.name and approach.intersects(fp):
            return False
    return all(q is r or approach.distance(shapely.Point(q.pose[:2])) > q.radius + 0.02 for q in scene.robots)


@dataclass
class DemoResult:
    push: DemoPush
    displacement_m: float
    rotation_deg: float
    sim_time_s: float
    wall_time_s: float
    html: Path | None
    png: Path


def run_demo(scene: Scene, out_dir: str | Path = "out", html: bool = True, push_m: float = 0.6,
             progress=None, live: bool = False, on_meshcat=None) -> DemoResult:
    """Simulate the demo push in Drake; write out/demo.html (Meshcat recording) and out/demo.png.

    `live` runs in real time; `on_meshcat(url)` is called once the Meshcat server is up."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from pichs_drake.control.reference import PathTracker, TimedPath
    from pichs_drake.station import make_station
    from pichs_drake.viz import meshcat_viz

    push = pick_push(scene, push_m)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    meshcat = meshcat_viz.start_meshcat() if (html or live) else None
    if meshcat is not None and on_meshcat is not None:
        on_meshcat(meshcat.web_url())
    st = make_station(scene, meshcat=meshcat)
    builder = DiagramBuilder()
    builder.AddSystem(st.diagram)
    paths = []
    d = np.array(push.direction_W)
    for r in scene.robots:
        if r.name == push.robot:
            pre = (*push.precontact_W, r.pose[2])
            end = (*(np.array(push.precontact_W) + d * (push.push_m + APPROACH_GAP_M)), r.pose[2])
            back = (*(np.array(end[:2]) - 0.2 * d), r.pose[2])
            a = TimedPath.through([r.pose, pre], TRANSIT_SPEED_MPS)
            b = TimedPath.through([pre, end], PUSH_SPEED_MPS, t0_s=a.end_time_s + 0.5)
            c = TimedPath.through([end, back], TRANSIT_SPEED_MPS, t0_s=b.end_time_s + 0.3)
            paths.append(TimedPath(np.concatenate([a.t_s, b.t_s, c.t_s]), np.vstack([a.poses, b.poses, c.poses])))
        else:
            paths.append(TimedPath(np.array([0.0]), np.array([r.pose], float)))
    tracker = builder.AddSystem(PathTracker(paths))
    builder.Connect(st.diagram.GetOutputPort("robot_poses_W"), tracker.get_input_port(0))
    builder.Connect(tracker.get_output_port(0), st.diagram.GetInputPort("robot_cmd_W"))
    obs_log = LogVectorOutput(st.diagram.GetOutputPort("obstacle_poses_W"), builder, 0.05)
    rob_log = LogVectorOutput(st.diagram.GetOutputPort("robot_poses_W"), builder, 0.05)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    st.set_poses(ctx, scene.poses())
    sim = Simulator(diagram, ctx)
    if live:
        sim.set_target_realtime_rate(1.0)
    if meshcat is not None:
        meshcat_viz.set_top_camera(meshcat, scene.workspace.size)
        st.visualizer.StartRecording(False)
    t_end = max(p.end_time_s for p in paths) + 0.5
    t0 = time.perf_counter()
    sim.Initialize()
    steps = max(1, int(math.ceil(t_end / 0.25)))
    for k in range(1, steps + 1):
        sim.AdvanceTo(min(t_end, k * 0.25))
        if progress is not None:
            progress(k / steps)
    wall = time.perf_counter() - t0
    html_path = None
    if meshcat is not None and html:
        html_path = meshcat_viz.save_recording_html(meshcat, st.visualizer, out / "demo.html")
    final = st.scene_at(ctx)
    o0, o1 = scene.obstacle(push.obstacle).pose, final.obstacle(push.obstacle).pose
    from pichs_drake.viz.scene_plot import save_trace_png
    png = save_trace_png(scene, final, obs_log.FindLog(ctx), rob_log.FindLog(ctx), out / "demo.png",
                         title=f"demo: {push.robot} pushes {push.obstacle} (Drake, {t_end:.1f} s simulated)",
                         highlight=push.obstacle)
    return DemoResult(push=push, displacement_m=float(math.hypot(o1[0] - o0[0], o1[1] - o0[1])),
                      rotation_deg=math.degrees((o1[2] - o0[2] + math.pi) % (2 * math.pi) - math.pi),
                      sim_time_s=t_end, wall_time_s=wall, html=html_path, png=png)
