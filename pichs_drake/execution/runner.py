"""Closed-loop execution of a PICHS plan in the world, then the vehicle's drive.

The world is a full-scene Drake station at a finer step than EvalSim (5 ms), optionally with its
physics perturbed from what the planner assumed (`mismatch`: obstacle masses, floor friction and
the robots' force limit each scaled by 1 +- mismatch, signs drawn from `seed`). The diagram:

    station -+-> SupervisorSystem -> push_mode, reference_params, paths
             |   (the plan and its progress as state: supervisor.py)
             +-> PushController  (same as EvalSim) <- TwistReference      -+
             +-> TransitFollower (transit, parking, the vehicle's drive)  -+-> Adder -> station.robot_cmd_W
             +-> PushController j > 0 <- TwistReference j (a stage's other sub-teams: supervisor slot j)

The SupervisorSystem runs each task (transit planned from the observed poses, push with EvalSim's
controller and stop rules, settle), rebuilds the WCCG from the observed poses after each push,
replans from the observed state when the world departs from the prediction (an obstacle more
than 0.3 m or pi/4 away, or the gap did not open), believes an obstacle that barely moved heavier
(x1.5 a time, at most x3), and when the corridor exists parks idle robots aside and drives the
vehicle (a disk of diameter W, a body in the same plant, waiting outside the room until then)
along the widest corridor there is to its goal disk. `ExecutionRunner` here builds that diagram
around a back end (the simulated world, `SimulatedWorld`, or the LCM loop of `apps/hardware.py`:
the same ports) and advances the Simulator until the SupervisorSystem is done; its only action on
the world is to bring the vehicle to its start when the SupervisorSystem asks for it. Success:
corridor open, the idle robots parked clear of the vehicle's corridor (a robot that cannot get
clear ends the run before the vehicle moves), and the vehicle reached the goal without touching
an obstacle or a robot.

Plans come from the planner service (`planner_service.py`, a worker process), never from inside
the update. How the world's time relates to the planner's is the back end's `waits_for_planner`:
a simulated world waits (no simulated time passes while the planner works, results as when the
search ran in-line); the hardware loop does not: it runs on while the planner works, the robots
held, and when it is not paced by the wall clock anyway (`realtime` False: the stand-in), it runs
at real time while a plan is pending, so that a plan of 5 s is 5 s of the loop's time.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from pichs_drake.control.push_mpc import PushController
from pichs_drake.control.reference import TwistReference
from pichs_drake.control.transit_follower import TransitFollower
from pichs_drake.execution.config import VEHICLE, ExecConfig
from pichs_drake.execution.drive import with_vehicle
from pichs_drake.execution.planner_service import PlannerService
from pichs_drake.execution.supervisor import SupervisorSystem
from pichs_drake.scene.model import Scene
from pichs_drake.search.pichs import Pichs
from pichs_drake.search.plan import PushTask, SearchResult
from pichs_drake.world.sleep import Sleep
from pichs_drake.world.station import StationConfig, make_station


@dataclass
class ExecResult:
    """What the execution did and measured."""

    status: str  # success | execution_failed | estopped (| infeasible | budget_exhausted: the first plan, asked for by the supervisor)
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
    search: SearchResult | None = None  # the first plan, when the supervisor asked for it (`run(None)`)
    planning_wall_s: float = 0.0  # [s] wall time of the planner service's requests (replans; the first plan with run(None))
    replan_time_s: float = 0.0  # [s] wall time of the replans alone (submission to result: waited for, or run on without)
    estop_at_s: float | None = None  # [s] when an e-stop latched (the run's clock), else None
    estop_reason: str = ""
    estop_phase: str = ""  # the supervisor's phase it interrupted
    vehicle_touched_body: str = ""  # the first obstacle or robot the vehicle touched ("" without a touch)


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


class SimulatedWorld:
    """The execution's back end in simulation: a full-scene station of the perturbed world (with the
    vehicle as a body, waiting outside the room) at ExecConfig.time_step_s.

    A back end (this, or apps.hardware.HardwareSetup) gives the runner: `world` (the scene its
    station carries), `station` (ports robot_cmd_W in, obstacle_poses_W and robot_poses_W out,
    optionally `estop`), `controller_scene` (the bodies of `world` with the planner's physics),
    `drives_vehicle`, `realtime`, `waits_for_planner` (module docstring), and `populate(builder)`,
    `attach(builder, supervisor)`, `initialize(diagram, ctx)`, `bring_vehicle(ctx)`, optionally
    `before_advance(ctx, horizon_s)` (told of each advance of the world),
    `finish(diagram, ctx)`."""

    drives_vehicle = True
    realtime = False
    waits_for_planner = True

    def __init__(self, scene: Scene, cfg: ExecConfig, meshcat=None):
        self.world = with_vehicle(perturbed(scene, cfg.mismatch, cfg.seed))
        sleeps = cfg.sleep_margin_m > 0
        self.station = make_station(self.world, StationConfig(time_step_s=cfg.time_step_s, lockable=sleeps), meshcat=meshcat)
        self.controller_scene = with_vehicle(scene)
        self.sleep = Sleep(self.station, cfg.sleep_margin_m) if sleeps else None

    def before_advance(self, ctx, horizon_s: float) -> None:
        """The world is about to advance `horizon_s` [s]: the obstacles at rest far from all that
        moves sleep through it, the others wake."""
        if self.sleep is not None:
            self.sleep.update(ctx, horizon_s)

    def populate(self, builder) -> None:
        """Add the world's diagram."""
        builder.AddSystem(self.station.diagram)

    def attach(self, builder, supervisor) -> None:
        """Nothing reads the supervisor's status in simulation."""

    def initialize(self, diagram, ctx) -> None:
        """Every body at its scene pose, at rest."""
        self.station.set_poses(ctx, self.world.poses())

    def bring_vehicle(self, ctx) -> None:
        """Put the vehicle at its start (it arrives at the room's entrance)."""
        v = self.world.vehicle
        self.station.set_poses(ctx, {VEHICLE: (v.start[0], v.start[1], 0.0)})

    def finish(self, diagram, ctx) -> None:
        """Nothing to release in simulation."""


class ExecutionRunner:
    """Builds the execution diagram around a SupervisorSystem and a back end, and runs plans in it
    (module docstring)."""

    def __init__(self, scene: Scene, planner: Pichs, cfg: ExecConfig | None = None, meshcat=None, backend=None):
        """`backend`: None for the simulated world (`SimulatedWorld`), else an object with the same
        members (see SimulatedWorld)."""
        self.scene, self.cfg = scene, cfg or ExecConfig()
        self.push_cfg = replace(planner.evalsim.cfg, horizon_s=self.cfg.push_horizon_s)
        self.backend = backend or SimulatedWorld(scene, self.cfg, meshcat)
        self.world, self.station = self.backend.world, self.backend.station
        self.service = PlannerService(planner, wait=self.backend.waits_for_planner)
        n = len(self.world.robots)
        b = DiagramBuilder()
        self.backend.populate(b)
        self.controller = b.AddSystem(PushController(self.backend.controller_scene, self.push_cfg.mpc))
        self.reference = b.AddSystem(TwistReference())
        self.follower = b.AddSystem(TransitFollower(n, self.push_cfg.transit))
        # a push controller (and reference) per sub-team that may push at once: one per robot of the
        # team when the planner groups concurrent pushes (search.yaml concurrent_pushes), else one
        slots = max(1, len(scene.robots)) if planner.cfg.concurrent_pushes else 1
        self.controllers, self.references = [self.controller], [self.reference]
        for _ in range(1, slots):
            self.controllers.append(b.AddSystem(PushController(self.backend.controller_scene, self.push_cfg.mpc)))
            self.references.append(b.AddSystem(TwistReference()))
        self.supervisor = b.AddSystem(SupervisorSystem(scene, self.world, self.service, self.controller, self.cfg,
                                                       self.push_cfg, drive=self.backend.drives_vehicle,
                                                       push_slots=slots))
        add = b.AddSystem(Adder(1 + slots, 3 * n))
        d, sup = self.station.diagram, self.supervisor
        for port in ("obstacle_poses_W", "robot_poses_W"):
            b.Connect(d.GetOutputPort(port), self.controller.GetInputPort(port))
            b.Connect(d.GetOutputPort(port), sup.GetInputPort(port))
        b.Connect(d.GetOutputPort("robot_poses_W"), self.follower.GetInputPort("robot_poses_W"))
        b.Connect(sup.GetOutputPort("push_mode"), self.controller.GetInputPort("push_mode"))
        b.Connect(sup.GetOutputPort("reference_params"), self.reference.GetInputPort("reference_params"))
        b.Connect(sup.GetOutputPort("paths"), self.follower.GetInputPort("paths"))
        b.Connect(self.reference.get_output_port(0), self.controller.GetInputPort("obstacle_ref_W"))
        b.Connect(self.controller.GetOutputPort("robot_cmd_W"), add.get_input_port(0))
        b.Connect(self.follower.GetOutputPort("robot_cmd_W"), add.get_input_port(1))
        for j in range(1, slots):  # the other sub-teams' controllers, on the supervisor's slot j
            ctrl, ref = self.controllers[j], self.references[j]
            for port in ("obstacle_poses_W", "robot_poses_W"):
                b.Connect(d.GetOutputPort(port), ctrl.GetInputPort(port))
            b.Connect(sup.GetOutputPort(f"push_mode_{j}"), ctrl.GetInputPort("push_mode"))
            b.Connect(sup.GetOutputPort(f"reference_params_{j}"), ref.GetInputPort("reference_params"))
            b.Connect(ref.get_output_port(0), ctrl.GetInputPort("obstacle_ref_W"))
            b.Connect(ctrl.GetOutputPort("robot_cmd_W"), add.get_input_port(1 + j))
        b.Connect(add.get_output_port(0), d.GetInputPort("robot_cmd_W"))
        if d.HasOutputPort("estop"):
            b.Connect(d.GetOutputPort("estop"), sup.GetInputPort("estop"))
        self.backend.attach(b, sup)
        self.diagram = b.Build()
        if not self.backend.waits_for_planner:  # what the first ticks would pay, before the loop runs
            self.service.start()
            planner.goal_wccg(scene).query(corridor=False)  # the WCCG's compiled kernels, first called
        self.ctx = self.diagram.CreateDefaultContext()
        self.backend.initialize(self.diagram, self.ctx)
        self.sim = Simulator(self.diagram, self.ctx)
        if self.backend.realtime:
            self.sim.set_target_realtime_rate(1.0)
        self.sim.Initialize()

    @property
    def belief(self) -> Scene:
        """The planner's model as the execution has learned it."""
        return self.supervisor.progress(self.ctx).belief or self.scene

    def observed(self) -> Scene:
        """The planner's scene at the poses measured in the world (the vehicle left out)."""
        now = self.station.scene_at(self.ctx).poses()
        return self.belief.with_poses({k: v for k, v in now.items() if k != VEHICLE})

    def _advance(self, step_s: float) -> None:
        """The world step_s [s] on; a back end with `before_advance(ctx, horizon_s)` is told first (the
        state may have been set since the last advance: the vehicle brought in)."""
        hook = getattr(self.backend, "before_advance", None)
        if hook is not None:
            hook(self.ctx, step_s)
        self.sim.AdvanceTo(round(self.ctx.get_time() + step_s, 9))

    def advance_until(self, cond, timeout_s: float, step_s: float = 0.1) -> bool:
        """Advance the world in steps of step_s [s] until `cond()` holds (True) or timeout_s passes (False)."""
        t_end = self.ctx.get_time() + timeout_s
        while self.ctx.get_time() < t_end - 1e-9:
            self._advance(step_s)
            if cond():
                return True
        return False

    def run(self, result: SearchResult | None, progress=None, step_s: float = 0.1) -> ExecResult:
        """Load `result.plan` into the SupervisorSystem (None: the supervisor asks the planner
        service for the first plan from the observed poses) and advance the world until it is done.
        The planner service is closed at the end."""
        sup = self.supervisor
        sup.start(self.ctx, None if result is None else result.plan)
        pace = not (self.backend.waits_for_planner or self.backend.realtime)
        started, paced = 0, False
        try:
            while True:
                p = sup.progress(self.ctx)
                if p.phase == "done":
                    break
                now = len(p.executed) + (p.task is not None)
                if progress is not None and now > started and p.task is not None:
                    progress({"task": now, "obstacle": p.task.obstacle, "replans": p.replans})
                started = max(started, now)
                if p.phase == "enter":  # the vehicle arrives at the room's entrance
                    self.backend.bring_vehicle(self.ctx)
                if pace and paced != (p.phase == "planning"):  # real time while the planner works
                    paced = not paced
                    self.sim.set_target_realtime_rate(1.0 if paced else 0.0)
                    self.sim.ResetStatistics()
                self._advance(step_s)
            obs = self.observed()
            self.backend.finish(self.diagram, self.ctx)
        except BaseException:  # Ctrl-C or an error: the caller stops the robots; the planner stops by itself
            self.service.close(wait=False)
            raise
        finally:
            if paced:
                self.sim.set_target_realtime_rate(0.0)
        tot = self.service.totals()
        self.service.close()
        return ExecResult(p.status, p.reason, self.ctx.get_time(), p.replans, list(p.executed),
                          {o.name: o.pose for o in obs.obstacles}, p.corridor_exists, p.reached, p.touched,
                          p.sims, list(p.snapshots), p.clearing_time_s, list(p.reasons), p.search,
                          tot["planning_wall_s"], tot["replan_wall_s"], p.estop_at_s, p.estop_reason, p.estop_phase,
                          p.touched_body)
