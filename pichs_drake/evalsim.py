"""EvalSim (equation (3) of the paper): a short Drake rollout of one candidate push.

`EvalSim(scene)` builds the station, the push controller and a constant-twist reference once; each
`rollout(...)` restores a clean context, so the same inputs give the same outputs. A rollout:

1. transit: every pushing robot needs a collision-free path to its pre-contact pose, avoiding the
   other robots (plan_team_transit: one after another); none -> failure before any simulation.
   The paths' times count in dT. The rollout then starts the
   robots at their pre-contact poses: transit is planned clear of every obstacle, so it cannot change
   the obstacles' physics (execution, Part 5, drives it in the simulation);
2. push: the controller pushes the obstacle along the intent until the target gap reaches W plus the
   safety margin (success), progress stalls, or the horizon ends;
3. settle: the robots stop and the scene comes to rest.

Success needs the gap widened by `min_widening_m`, contact held to the end of the push, every
obstacle still inside the room, and the robots' forces within their limits (the drive caps them).
dJ is the control effort: the integral of sum_i |F_i . v_i| over the push, sampled at every check
(every `chunk_s`, rectangle rule; F_i the drive's capped force, v_i the robot's velocity).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from pichs_drake import geometry as geo
from pichs_drake.control.push_mpc import PushController, PushMpcConfig
from pichs_drake.errors import UnreachableError
from pichs_drake.modes import Mode
from pichs_drake.scene import Scene
from pichs_drake.station import StationConfig, make_station
from pichs_drake.transit import TransitConfig, TransitPlanner, plan_team_transit
from pichs_drake.wccg import SIDES


@dataclass
class EvalSimConfig:
    time_step_s: float = 0.01  # [s] plant step of rollouts (fast setting, DRAKE_NOTES)
    horizon_s: float = 8.0  # [s] longest push
    chunk_s: float = 0.25  # [s] checks (gap, stall, contact) run this often
    stall_window_s: float = 1.5  # [s] ... the obstacle must have moved in this window
    stall_move_m: float = 0.01  # [m] ... by at least this much
    safety_margin_m: float = 0.1  # [m] the gap must reach W + this
    min_widening_m: float = 0.05  # [m] success needs at least this much widening otherwise
    contact_tol_m: float = 0.03  # [m] a robot this far off its face (or slipped this much beyond the
    # controller's slip dead band along it) has lost its contact
    settle_s: float = 0.5  # [s]
    standoff_m: float = 0.03  # [m] pre-contact gap (as in ModeConfig)
    mpc: PushMpcConfig = field(default_factory=PushMpcConfig)
    transit: TransitConfig = field(default_factory=TransitConfig)


@dataclass
class EvalResult:
    success: bool
    reason: str
    between: tuple[str, str]
    gap_width_before: float
    gap_width_after: float
    time_s: float  # dT: transit + push + settle
    effort: float  # dJ [J]
    final_poses: dict[str, tuple[float, float, float]]
    wall_ms: float
    simulated: bool = True
    transit: dict[str, np.ndarray] = field(default_factory=dict)  # robot -> (k, 2) waypoints [m]

    def to_json(self) -> dict:
        return {"success": self.success, "reason": self.reason, "between": list(self.between),
                "gap_width_before": round(self.gap_width_before, 6), "gap_width_after": round(self.gap_width_after, 6),
                "time_s": round(self.time_s, 4), "effort": round(self.effort, 4),
                "final_poses": {k: [float(x) for x in v] for k, v in self.final_poses.items()},
                "wall_ms": round(self.wall_ms, 2)}


class TwistReference(LeafSystem):
    """The pushed obstacle's reference: its start pose moved at a constant world twist from t0.

    Parameters (Context): x0, y0, theta0, vx, vy, w, t0.

    .. pydrake_system::

        name: TwistReference
        output_ports:
        - obstacle_ref_W  (x, y, theta, vx, vy, w)
    """

    def __init__(self):
        super().__init__()
        self.DeclareNumericParameter(BasicVector(np.zeros(7)))
        self.DeclareVectorOutputPort("obstacle_ref_W", 6, self._calc)

    def set(self, root_context, pose0, twist_W, t0: float) -> None:
        ctx = self.GetMyMutableContextFromRoot(root_context)
        ctx.get_mutable_numeric_parameter(0).SetFromVector(np.concatenate([pose0, twist_W, [t0]]))

    def _calc(self, context, out: BasicVector) -> None:
        p = context.get_numeric_parameter(0).get_value()
        dt = max(0.0, context.get_time() - p[6])
        x0, y0, th0, vx, vy, w = p[:6]
        if abs(w) < 1e-9:
            pose = [x0 + vx * dt, y0 + vy * dt, th0]
        else:  # the body turns while its origin moves with the turning velocity
            a = w * dt
            c, s = math.sin(a) / w, (1 - math.cos(a)) / w
            pose = [x0 + vx * c - vy * s, y0 + vx * s + vy * c, th0 + a]
            ca, sa = math.cos(a), math.sin(a)
            vx, vy = ca * vx - sa * vy, sa * vx + ca * vy
        out.SetFromVector(np.array([*pose, vx, vy, w]))


def gap_width(scene: Scene, names: tuple[str, str]) -> float:
    """Clearance between two obstacles, or an obstacle and a wall side ("wall:left", ...)."""
    a = geo.shape2d(scene.obstacle(names[0]))
    if names[1].startswith("wall"):
        side = SIDES.index(names[1].split(":")[1]) if ":" in names[1] else None
        d = geo.wall_distances(a, scene.workspace.size)
        return float(d[side] if side is not None else d.min())
    return geo.distance(a, geo.shape2d(scene.obstacle(names[1])))


class EvalSim:
    """Rollouts of candidate pushes in one scene (diagram built once)."""

    def __init__(self, scene: Scene, cfg: EvalSimConfig | None = None, meshcat=None):
        self.scene = scene
        self.cfg = cfg or EvalSimConfig()
        self.station = make_station(scene, StationConfig(time_step_s=self.cfg.time_step_s), meshcat=meshcat)
        b = DiagramBuilder()
        b.AddSystem(self.station.diagram)
        self.controller = b.AddSystem(PushController(scene, self.cfg.mpc))
        self.reference = b.AddSystem(TwistReference())
        d = self.station.diagram
        b.Connect(d.GetOutputPort("obstacle_poses_W"), self.controller.GetInputPort("obstacle_poses_W"))
        b.Connect(d.GetOutputPort("robot_poses_W"), self.controller.GetInputPort("robot_poses_W"))
        b.Connect(self.reference.get_output_port(0), self.controller.GetInputPort("obstacle_ref_W"))
        b.Connect(self.controller.GetOutputPort("robot_cmd_W"), d.GetInputPort("robot_cmd_W"))
        self.diagram = b.Build()
        self._base = self.diagram.CreateDefaultContext()
        self.station.set_poses(self._base, scene.poses())
        self.planner = TransitPlanner(scene, self.cfg.transit)

    def rollout(self, obstacle: str, twist_W, mode: Mode, robots: list[str], gap: tuple[str, str],
                on_context=None, state: Scene | None = None, opened=None) -> EvalResult:
        """Push `obstacle` with `mode` (robots[i] on mode contact i) along world twist `twist_W` to
        open the passage `gap` = (obstacle, other), from `state` (the scene's poses by default;
        the same bodies, other poses: a search node). `opened(scene) -> bool`, if given, is a second
        test of success (the search passes "the gap's far side joined the start's face at W + margin",
        which also covers passages whose both sides are one component, such as a door in a doorway)."""
        t_wall = time.perf_counter()
        cfg, st = self.cfg, self.station
        sc = self.scene if state is None else state
        o = sc.obstacle(obstacle)
        W = sc.vehicle.width
        before = gap_width(sc, gap)
        R = geo.rot2(o.pose[2])
        contacts, pre = {}, {}
        for name, p_B, n_B in zip(robots, mode.points_B, mode.normals_B):
            r = sc.robot(name).radius
            pre[name] = np.array(o.pose[:2]) + R @ (p_B - n_B * (r + cfg.standoff_m))
            contacts[name] = (np.asarray(p_B), np.asarray(n_B))
        try:
            planner = self.planner if state is None else TransitPlanner(sc, self.cfg.transit)
            paths = plan_team_transit(sc, pre, planner=planner)
        except UnreachableError as e:
            return EvalResult(False, f"unreachable: {e}", gap, before, before, 0.0, 0.0, sc.poses(),
                              1e3 * (time.perf_counter() - t_wall), simulated=False)
        transit_s = sum(p.time_s for p in paths.values())  # the robots move one after another
        ctx = self._base.Clone()
        if state is not None:
            st.set_poses(ctx, state.poses())
        st.set_poses(ctx, {k: (float(v[0]), float(v[1]), 0.0) for k, v in pre.items()})
        self.controller.set_mode(ctx, o, contacts)
        self.reference.set(ctx, np.array(o.pose), np.asarray(twist_W, float), 0.0)
        if on_context is not None:
            on_context(ctx)
        sim = Simulator(self.diagram, ctx)
        sim.Initialize()
        t, effort, reason, success = push_phase(sim, ctx, st, self.controller, sc, obstacle, gap, cfg, 0.0, opened)
        push_s = t
        X, Y = sc.workspace.size
        target = sc.vehicle.width + cfg.safety_margin_m
        held = _contact_held(st.scene_at(ctx), obstacle, contacts, cfg.contact_tol_m,
                             cfg.contact_tol_m + cfg.mpc.slip_deadband_m, sc)
        self.controller.set_mode(ctx, o, {})  # robots stop
        sim.AdvanceTo(t + cfg.settle_s)
        final = st.scene_at(ctx)
        after = gap_width(final, gap)
        if any(not _inside(q, X, Y) for q in final.obstacles):
            success, reason = False, "an obstacle left the room"
        elif not success and after - before >= cfg.min_widening_m and reason == "horizon reached":
            success, reason = True, f"gap widened by {after - before:.3f} m"
        elif not success and opened is not None and opened(final):
            success, reason = True, f"passage open at W + {cfg.safety_margin_m:g} m"
        if success and not held:
            success, reason = False, "contact lost during the push"
        if success and after - before < cfg.min_widening_m and after < target and not (opened and opened(final)):
            success, reason = False, "the gap did not widen"
        return EvalResult(success, reason, gap, before, after, transit_s + push_s + cfg.settle_s, effort,
                          final.poses(), 1e3 * (time.perf_counter() - t_wall),
                          transit={k: p.points for k, p in paths.items()})


def push_phase(sim: Simulator, ctx, st, controller, sc: Scene, obstacle: str, gap: tuple[str, str],
               cfg: EvalSimConfig, t_start: float, opened=None) -> tuple[float, float, str, bool]:
    """Advance a running push (mode and reference already set) in checks of cfg.chunk_s until the
    gap reaches W + margin, the obstacle stalls or leaves the room, or the horizon ends. Shared by
    EvalSim and the execution supervisor. Returns (end time, effort [J], reason, reached)."""
    t, effort, reason, success = t_start, 0.0, "horizon reached", False
    history = [np.array(sc.obstacle(obstacle).pose[:2])]
    target = sc.vehicle.width + cfg.safety_margin_m
    plant, pc = st.plant, st.plant_context(ctx)
    X, Y = sc.workspace.size
    k = int(round(cfg.stall_window_s / cfg.chunk_s))
    while t < t_start + cfg.horizon_s - 1e-9:
        t = round(t + cfg.chunk_s, 9)
        sim.AdvanceTo(t)
        now = st.scene_at(ctx)
        x = plant.GetPositionsAndVelocities(pc)
        cmd = controller.GetOutputPort("robot_cmd_W").Eval(controller.GetMyContextFromRoot(ctx))
        F = st.drive.forces(x, cmd.reshape(-1, 3))
        v = st.pose_outputs.get_output_port(2).Eval(st.pose_outputs.GetMyContextFromRoot(ctx)).reshape(-1, 3)
        effort += float(np.abs((F[:, :2] * v[:, :2]).sum(1)).sum()) * cfg.chunk_s
        if any(not _inside(q, X, Y) for q in now.obstacles):
            reason = "an obstacle left the room"
            break
        if gap_width(now, gap) >= target:
            success, reason = True, f"gap reached W + {cfg.safety_margin_m:g} m"
            break
        if opened is not None and opened(now):
            success, reason = True, f"passage open at W + {cfg.safety_margin_m:g} m"
            break
        history.append(np.array(now.obstacle(obstacle).pose[:2]))
        if len(history) > k and np.linalg.norm(history[-1] - history[-1 - k]) < cfg.stall_move_m:
            reason = "stalled: the obstacle stopped moving"
            break
    return t, effort, reason, success


def _inside(o, X: float, Y: float, tol: float = 0.02) -> bool:
    b = geo.footprint(o).bounds
    return b[0] >= -tol and b[1] >= -tol and b[2] <= X + tol and b[3] <= Y + tol


def _contact_held(scene: Scene, obstacle: str, contacts: dict, tol_normal_m: float, tol_along_m: float,
                  base: Scene) -> bool:
    """Every robot still touches its face (within tol_normal_m) near its contact point (within
    tol_along_m along the face: the controller tolerates some slip there)."""
    o = scene.obstacle(obstacle)
    R = geo.rot2(o.pose[2])
    for name, (p_B, n_B) in contacts.items():
        r = base.robot(name).radius
        d_B = R.T @ (np.array(scene.robot(name).pose[:2]) - np.array(o.pose[:2])) - (p_B - n_B * r)
        if abs(float(d_B @ n_B)) > tol_normal_m or abs(float(d_B @ [-n_B[1], n_B[0]])) > tol_along_m:
            return False
    return True
