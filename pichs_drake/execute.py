"""Closed-loop execution of a PICHS plan in the world, then the vehicle's drive.

The world is a full-scene Drake station at a finer step than EvalSim (5 ms), optionally with its
physics perturbed from what the planner assumed (`mismatch`: obstacle masses, floor friction and
the robots' force limit each scaled by 1 +- mismatch, signs drawn from `seed`). The diagram:

    station -> PushController  (same as EvalSim)      -+
            -> TransitFollower (transit, vehicle drive) -+-> Adder -> station.robot_cmd_W
    TwistReference -> PushController

The Supervisor holds the plan and its progress and runs each task: transit (paths re-planned from
the observed poses, robots one after another), push (the same push controller and stop rules as
EvalSim), settle. After each push it rebuilds the WCCG from the observed poses; when the world
departs from the prediction (an obstacle more than 0.3 m or pi/4 away, or the gap did not open)
it replans from the observed state; a pushed obstacle that barely moved (under half its predicted
displacement) is believed heavier from then on (x1.5 a time, at most x3: the replans then choose
pushes with more margin, more robots or another obstacle, instead of the same failing one). When
the corridor exists, idle robots in the way park aside and the vehicle (a disk of diameter W, a
body in the same plant, waiting outside the room until then) drives the widest corridor there is
to its goal disk. Success: corridor open and the vehicle reached the goal without touching an obstacle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from pichs_drake import geometry as geo
from pichs_drake.control.push_mpc import PushController
from pichs_drake.control.transit_follower import TransitFollower, timed_path
from pichs_drake.errors import UnreachableError
from pichs_drake.evalsim import TwistReference, gap_width, push_phase
from pichs_drake.scene import Robot, Scene
from pichs_drake.search import Pichs, PushTask, SearchResult
from pichs_drake.station import StationConfig, make_station
from pichs_drake.transit import TransitPlanner, plan_team_transit
from pichs_drake.wccg import WCCG

VEHICLE = "vehicle"


@dataclass
class ExecConfig:
    """controllers/execution.yaml"""

    time_step_s: float = 0.005  # [s] world plant step (finer than EvalSim's 10 ms)
    push_horizon_s: float = 10.0  # [s] longest push
    transit_timeout_s: float = 60.0  # [s]
    arrive_tol_m: float = 0.03  # [m] a robot has arrived at its pre-contact pose
    replan_dist_m: float = 0.3  # [m] deviation from the prediction that triggers a replan
    replan_angle_rad: float = math.pi / 4  # [rad]
    gap_tol_m: float = 0.05  # [m] the gap "did not open" when this much short of its prediction
    max_replans: int = 3  # [-]
    vehicle_speed_mps: float = 0.4  # [m/s]
    drive_timeout_s: float = 120.0  # [s]
    drive_margin_m: float = 0.02  # [m] the vehicle drives a corridor at least this much wider on each side when one exists,
    drive_margin_max_m: float = 0.25  # [m] ... and as wide as one exists up to this (room at the corners)
    park_clearance_m: float = 0.05  # [m] idle robots keep this clear of the vehicle's swept corridor
    adapt_stuck_fraction: float = 0.5  # [-] a pushed obstacle that moved less than this fraction of its
    # predicted displacement is harder to push than the planner believes: ...
    adapt_mass_factor: float = 1.5  # [-] ... replans assume it this much heavier,
    adapt_max_factor: float = 3.0  # [-] ... up to this multiple of its modelled mass
    mismatch: float = 0.0  # [-] relative perturbation of mass, floor friction and force limit
    seed: int = 0  # [-] draws the perturbation's signs


@dataclass
class ExecResult:
    """What the execution did and measured."""

    status: str  # success | execution_failed
    reason: str
    execution_time_s: float  # simulated time
    replans: int
    executed: list[PushTask]
    final_poses: dict[str, tuple[float, float, float]]  # every obstacle, measured in the world
    corridor_exists: bool
    vehicle_reached_goal: bool
    vehicle_touched: bool
    sim_calls: int = 0  # of the replans
    snapshots: list[Scene] = field(default_factory=list)  # observed after each push
    clearing_time_s: float = 0.0  # simulated time until the corridor was open (before parking and the drive)
    replan_reasons: list[str] = field(default_factory=list)  # why each replan happened


def perturbed(scene: Scene, mismatch: float, seed: int) -> Scene:
    """The execution world's physics: masses, mu_ground and max_force times (1 +- mismatch)."""
    if mismatch == 0.0:
        return scene
    s = np.random.default_rng(seed).choice([-1.0, 1.0], size=3)
    k = [float(1.0 + mismatch * x) for x in s]  # plain floats: they go into URDF text
    obs = tuple(replace(o, mass=o.mass * k[0]) for o in scene.obstacles)
    rob = tuple(replace(r, max_force=r.max_force * k[2]) for r in scene.robots)
    out = replace(scene, obstacles=obs, robots=rob)
    return out.with_physics(mu_ground=scene.physics.mu_ground * k[1])


def with_vehicle(scene: Scene) -> Scene:
    """The scene plus the vehicle as a drivable disk body, parked outside the room (left of it)."""
    R = scene.vehicle.radius
    park = (-R - 1.0, 0.5 * scene.workspace.size[1], 0.0)
    return replace(scene, robots=scene.robots + (Robot(VEHICLE, R, park, max_speed=1.0, max_force=400.0),))


def widest_corridor(scene: Scene, lo_m: float, hi_m: float, tol_m: float = 0.01):
    """(margin, corridor query) for the widest corridor W + 2 margin with lo_m <= margin <= hi_m
    (bisection to tol_m over the WCCG's connectivity), or (0, None) when even lo_m has none. A
    shortest corridor hugs the obstacles it passes; its margin is the vehicle's room at the corners."""
    def query(m):
        q = WCCG(scene, scene.vehicle.width + 2 * m).query(corridor=True)
        return q if q.connected and q.corridor else None

    best = query(lo_m)
    if best is None:
        return 0.0, None
    top = query(hi_m)
    if top is not None:
        return hi_m, top
    a, b = lo_m, hi_m  # connected at a, not at b
    while b - a > tol_m:
        m = 0.5 * (a + b)
        q = query(m)
        if q is not None:
            a, best = m, q
        else:
            b = m
    return a, best


def adapt_belief(model: Scene, belief: Scene, task: PushTask, before: Scene, after: Scene,
                 cfg: ExecConfig) -> tuple[Scene, str | None]:
    """The planner's belief after one push: its obstacle made adapt_mass_factor heavier (at most
    adapt_max_factor times its mass in `model`) when it moved less than adapt_stuck_fraction of the
    displacement EvalSim predicted: the world resists more than the model. Returns (belief, why or None)."""
    name = task.obstacle
    pred = task.predicted.get("poses", {}).get(name)
    if pred is None:
        return belief, None
    p0, p1 = before.obstacle(name).pose, after.obstacle(name).pose
    want, got = math.dist(pred[:2], p0[:2]), math.dist(p1[:2], p0[:2])
    m0, m = model.obstacle(name).mass, belief.obstacle(name).mass
    if want < 0.05 or got >= cfg.adapt_stuck_fraction * want or m >= cfg.adapt_max_factor * m0 - 1e-9:
        return belief, None
    m_new = min(m * cfg.adapt_mass_factor, cfg.adapt_max_factor * m0)
    belief = replace(belief, obstacles=tuple(replace(o, mass=m_new) if o.name == name else o for o in belief.obstacles))
    return belief, f"{name} moved {got:.2f} m of {want:.2f} m: planning with {m_new / m0:.2g}x its mass"


class Supervisor:
    """Runs plans in the world and replans from observed poses (see the module docstring)."""

    def __init__(self, scene: Scene, planner: Pichs, cfg: ExecConfig | None = None, meshcat=None, hardware=None):
        """`hardware`: None for the simulated world, else an object with `station` (the LCM
        station: same ports) and `populate(builder)` (adds anything else that runs in the same
        loop, e.g. the stand-in) and `realtime` (bool)."""
        self.scene, self.planner, self.cfg = scene, planner, cfg or ExecConfig()
        self.belief = scene  # the planner's model: masses adapted from what the pushes did
        self._belief_changed = False
        self.push_cfg = replace(planner.evalsim.cfg, horizon_s=self.cfg.push_horizon_s)
        self.hardware = hardware
        b = DiagramBuilder()
        if hardware is None:
            self.world = with_vehicle(perturbed(scene, self.cfg.mismatch, self.cfg.seed))
            st = make_station(self.world, StationConfig(time_step_s=self.cfg.time_step_s), meshcat=meshcat)
            ctrl_scene = with_vehicle(scene)  # the planner's physics
        else:
            self.world, st, ctrl_scene = scene, hardware.station, scene
        self.station = st
        n = len(self.world.robots)
        b.AddSystem(st.diagram)
        if hardware is not None:
            hardware.populate(b)
        self.controller = b.AddSystem(PushController(ctrl_scene, self.push_cfg.mpc))
        self.reference = b.AddSystem(TwistReference())
        self.follower = b.AddSystem(TransitFollower(n))
        add = b.AddSystem(Adder(2, 3 * n))
        d = st.diagram
        b.Connect(d.GetOutputPort("obstacle_poses_W"), self.controller.GetInputPort("obstacle_poses_W"))
        b.Connect(d.GetOutputPort("robot_poses_W"), self.controller.GetInputPort("robot_poses_W"))
        b.Connect(d.GetOutputPort("robot_poses_W"), self.follower.GetInputPort("robot_poses_W"))
        b.Connect(self.reference.get_output_port(0), self.controller.GetInputPort("obstacle_ref_W"))
        b.Connect(self.controller.GetOutputPort("robot_cmd_W"), add.get_input_port(0))
        b.Connect(self.follower.GetOutputPort("robot_cmd_W"), add.get_input_port(1))
        b.Connect(add.get_output_port(0), d.GetInputPort("robot_cmd_W"))
        self.diagram = b.Build()
        self.ctx = self.diagram.CreateDefaultContext()
        if hardware is None:
            st.set_poses(self.ctx, self.world.poses())
        else:
            hardware.initialize(self.diagram, self.ctx)
        self.sim = Simulator(self.diagram, self.ctx)
        if hardware is not None and hardware.realtime:
            self.sim.set_target_realtime_rate(1.0)
        self.sim.Initialize()
        self._index = {r.name: i for i, r in enumerate(self.world.robots)}
        self.replan_reasons: list[str] = []

    # -------------------------------------------------------------------------------- observing

    def observed(self) -> Scene:
        """The planner's scene at the poses measured in the world (the vehicle left out)."""
        now = self.station.scene_at(self.ctx).poses()
        return self.belief.with_poses({k: v for k, v in now.items() if k != VEHICLE})

    def adapt(self, task: PushTask, before: Scene, after: Scene) -> str | None:
        """Update the belief from one executed push (see adapt_belief); why it changed, or None."""
        self.belief, why = adapt_belief(self.scene, self.belief, task, before, after, self.cfg)
        self._belief_changed |= why is not None
        return why

    def _advance_until(self, cond, timeout_s: float, step_s: float = 0.1) -> bool:
        t_end = self.ctx.get_time() + timeout_s
        while self.ctx.get_time() < t_end - 1e-9:
            self.sim.AdvanceTo(round(self.ctx.get_time() + step_s, 9))
            if cond():
                return True
        return False

    def _follow(self, paths: dict[str, np.ndarray], speed_mps: float, sequential: bool = True) -> bool:
        """Drive robots along waypoint paths (one after another) until they arrive."""
        t = self.ctx.get_time()
        timed = {}
        for name, pts in paths.items():
            timed[self._index[name]] = tp = timed_path(pts, speed_mps, t)
            if sequential:
                t = tp.end_time_s
        self.follower.set_paths(self.ctx, timed)
        ok = self._advance_until(lambda: self.follower.done(self.ctx, self.cfg.arrive_tol_m),
                                 (t - self.ctx.get_time()) + self.cfg.transit_timeout_s)
        self.follower.set_paths(self.ctx, {})
        return ok

    # ---------------------------------------------------------------------------------- one task

    def run_task(self, task: PushTask) -> tuple[bool, str]:
        """Transit to the task's contacts (planned from the observed poses), push, settle."""
        obs = self.observed()
        o = obs.obstacle(task.obstacle)
        R = geo.rot2(o.pose[2])
        pre, contacts = {}, {}
        for name, (p_B, n_B) in zip(task.robots, task.contacts_B):
            p_B, n_B = np.asarray(p_B), np.asarray(n_B)
            r = obs.robot(name).radius
            pre[name] = np.array(o.pose[:2]) + R @ (p_B - n_B * (r + self.push_cfg.standoff_m))
            contacts[name] = (p_B, n_B)
        try:
            paths = plan_team_transit(obs, pre, self.push_cfg.transit)
        except UnreachableError as e:
            return False, f"transit: {e}"
        if not self._follow({k: p.points for k, p in paths.items()}, self.push_cfg.transit.speed_mps):
            return False, "transit: the robots did not arrive"
        obs = self.observed()
        o = obs.obstacle(task.obstacle)
        t0 = self.ctx.get_time()
        self.controller.set_mode(self.ctx, o, contacts)
        self.reference.set(self.ctx, np.array(o.pose), np.asarray(task.twist_W, float), t0)
        opened = self.planner.task_opened(obs, task)
        _, _, reason, ok = push_phase(self.sim, self.ctx, self.station, self.controller, with_vehicle(obs),
                                      task.obstacle, task.gap, self.push_cfg, t0, opened)
        self.controller.set_mode(self.ctx, o, {})
        self.sim.AdvanceTo(self.ctx.get_time() + self.push_cfg.settle_s)
        return ok, reason

    def deviated(self, task: PushTask, obs: Scene) -> str | None:
        """Why the world departs from the task's prediction, or None."""
        now = {o.name: o.pose for o in obs.obstacles}
        for name, p in task.predicted["poses"].items():
            if name not in now:
                continue  # a robot
            q = now[name]
            if math.dist(p[:2], q[:2]) > self.cfg.replan_dist_m or \
                    abs(math.remainder(p[2] - q[2], 2 * math.pi)) > self.cfg.replan_angle_rad:
                return f"{name} is {math.dist(p[:2], q[:2]):.2f} m from its predicted pose"
        opened = self.planner.task_opened(obs, task)
        if opened is not None and opened(obs):
            return None
        if task.predicted.get("gap_width_after") is not None and task.gap[0] != task.gap[1]:
            want = min(task.predicted["gap_width_after"], obs.vehicle.width + self.push_cfg.safety_margin_m)
            if gap_width(obs, task.gap) < want - self.cfg.gap_tol_m:
                return "the gap did not open"
        elif opened is not None:
            return "the push did not open the way"
        return None

    # -------------------------------------------------------------------------------- the whole run

    def run(self, result: SearchResult, progress=None) -> ExecResult:
        """Execute `result.plan`, replanning from observed poses as needed; then the vehicle's drive."""
        cfg = self.cfg
        queue, executed, snapshots = list(result.plan), [], []
        self.replan_reasons = []
        replans = sims = 0
        reason = ""
        while True:
            obs = self.observed()
            if WCCG(obs).query(corridor=False).connected:
                break
            if not queue:
                if replans >= cfg.max_replans:
                    return self._finish("execution_failed", "the corridor is still closed", replans, executed,
                                        sims, snapshots, drive=False)
                replans += 1
                if self._belief_changed:
                    self.planner, self._belief_changed = self.planner.with_scene(self.belief), False
                new = self.planner.plan(state=obs)
                sims += new.sim_calls
                if new.status not in ("success", "already_clear"):
                    return self._finish("execution_failed", f"replan: {new.status} ({new.reason})", replans,
                                        executed, sims, snapshots, drive=False)
                queue = list(new.plan)
                continue
            task = queue.pop(0)
            if progress is not None:
                progress({"task": len(executed) + 1, "obstacle": task.obstacle, "replans": replans})
            before = self.observed()
            ok, reason = self.run_task(task)
            executed.append(task)
            obs = self.observed()
            snapshots.append(obs)
            learned = self.adapt(task, before, obs)
            # a push cut short is judged by its result against the prediction (EvalSim accepts partial pushes)
            why = reason if not ok and reason.startswith("transit") else self.deviated(task, obs)
            if why is not None and not WCCG(obs).query(corridor=False).connected:
                queue = []  # replan from what is observed (next loop)
                self.replan_reasons.append(f"after {task.obstacle}: {why}" + (f"; {learned}" if learned else ""))
        return self._finish("success", "corridor open", replans, executed, sims, snapshots, drive=True)

    def _finish(self, status, reason, replans, executed, sims, snapshots, drive: bool) -> ExecResult:
        reached = touched = False
        clearing_s = self.ctx.get_time()
        obs = self.observed()
        corridor = WCCG(obs).query(corridor=True)
        if self.hardware is not None:  # the vehicle is not ours to drive on hardware
            drive = False
        if corridor.connected:  # drive with as much room to spare as there is
            _, roomy = widest_corridor(obs, self.cfg.drive_margin_m, self.cfg.drive_margin_max_m)
            if roomy is not None:
                corridor = roomy
        if drive and corridor.connected and corridor.corridor:
            reached, touched = self.drive_vehicle(corridor.corridor)
            if not reached or touched:
                status, reason = "execution_failed", ("the vehicle touched an obstacle" if touched
                                                      else "the vehicle did not reach its goal")
        obs = self.observed()
        if self.hardware is not None:
            self.hardware.finish(self.diagram, self.ctx)
        return ExecResult(status, reason, self.ctx.get_time(), replans, executed,
                          {o.name: o.pose for o in obs.obstacles}, bool(corridor.connected), reached, touched,
                          sims, snapshots, clearing_s, list(self.replan_reasons))

    # ------------------------------------------------------------------------------ vehicle drive

    def park_robots(self, corridor: list[tuple[float, float]]) -> None:
        """Move idle robots standing in the vehicle's swept corridor out of it."""
        obs = self.observed()
        line = shapely.LineString(corridor)
        R = obs.vehicle.radius
        planner = TransitPlanner(obs, self.push_cfg.transit)
        X, Y = obs.workspace.size
        gx, gy = np.meshgrid(np.arange(0.1, X, 0.1), np.arange(0.1, Y, 0.1))
        cells = np.column_stack([gx.ravel(), gy.ravel()])
        goals = {}
        for r in obs.robots:
            need = R + r.radius + self.cfg.park_clearance_m
            if line.distance(shapely.Point(r.pose[:2])) >= need:
                continue
            ok = planner.clear(cells, r.radius + planner.cfg.margin_m) & \
                (shapely.distance(shapely.points(cells), line) >= need)
            for name, g in goals.items():
                ok &= np.hypot(*(cells - g).T) > 2 * r.radius + 0.05
            if ok.any():
                cand = cells[ok]
                goals[r.name] = cand[np.argmin(np.hypot(*(cand - np.array(r.pose[:2])).T))]
        if goals:
            try:
                paths = plan_team_transit(obs, goals, self.push_cfg.transit)
                self._follow({k: p.points for k, p in paths.items()}, self.push_cfg.transit.speed_mps)
            except UnreachableError:
                pass  # the vehicle may still pass; a touch would show below

    def drive_vehicle(self, corridor: list[tuple[float, float]]) -> tuple[bool, bool]:
        """The vehicle enters at its start and follows the corridor; (reached goal, touched)."""
        self.park_robots(corridor)
        v = self.scene.vehicle
        self.station.set_poses(self.ctx, {VEHICLE: (v.start[0], v.start[1], 0.0)})
        path = timed_path(np.array(corridor), self.cfg.vehicle_speed_mps, self.ctx.get_time())
        self.follower.set_paths(self.ctx, {self._index[VEHICLE]: path})
        touched = False

        def check() -> bool:
            nonlocal touched
            now = self.station.scene_at(self.ctx)
            c = now.robot(VEHICLE).pose[:2]
            disk = shapely.Point(c).buffer(v.radius, quad_segs=32)
            if any(disk.distance(geo.footprint(o)) <= 0.0 for o in now.obstacles):
                touched = True
            return math.dist(c, v.goal) <= v.goal_radius and self.ctx.get_time() >= path.end_time_s

        reached = self._advance_until(check, path.end_time_s - self.ctx.get_time() + self.cfg.drive_timeout_s)
        self.follower.set_paths(self.ctx, {})
        return reached, touched
