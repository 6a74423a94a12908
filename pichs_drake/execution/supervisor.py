"""The execution supervisor as a Drake system: the plan and its progress are its state (abstract,
in the Context); a periodic unrestricted update (every tick_s) reads the observed poses from its
input ports and moves the plan on; its outputs drive the controllers.

    station.obstacle_poses_W -+-> SupervisorSystem -> push_mode        -> PushController
    station.robot_poses_W    -+                  -> reference_params -> TwistReference -> PushController
                                                 -> paths            -> TransitFollower

The search never runs in the update: a plan (the first one when `start` got none, and every
replan) is a request to the planner service (`planner_service.PlannerService`, a worker process);
the Context holds the id of the request it waits for, and a later tick picks the result up. While
it waits the robots hold (no push mode, no paths: zero commands). A simulated world waits for the
planner (the service's `wait`): the result is there at the tick that asked for it.

    station.estop (hardware only) ---> SupervisorSystem -> status (phase, task k of n, replans)

Phases (`Progress.phase`):
  next    - the planner's goal holds (a corridor W + 2 corridor_margin_m wide): end (then park, enter, drive); else take the next task of the
            queue, or ask for a plan (the first one), or a replan from the observed state when it is
            empty (at most max_replans times);
  planning - waits for the planner's result, robots held; a plan picked up starts at the next tick;
  transit - the robots follow paths planned from the observed poses, on their team schedule (robots whose
            ways do not cross move at the same time);
  push    - the same controller and stop rules as EvalSim (evalsim.rules.PushMonitor every chunk_s, up to
            push_horizon_s), then settle (settle_s);
  stage   - a stage of concurrent pushes (consecutive plan entries with the same `stage`,
            search/concurrent.py; at most `push_slots`), or a single push while the next stage's
            robots travel ahead (`concurrent.waits_clear`): the union of their robots transits as one
            team from the observed poses (plan_team_transit: robots apart by radii + margin on the
            team schedule); each sub-team's push starts when its own robots have arrived, on its
            own push controller (output slot `push_mode_<j>`, `reference_params_<j>`; slot 0 the
            ports above) with its own PushMonitor, and settles; robots of no push stay where they
            are, or, when the next stage needs them on an obstacle this one does not move, transit
            meanwhile to their pre-contact poses for it (in the same team schedule; their goals and
            paths concurrent_margin_m clear of this stage's swept regions). When every push has
            settled, each is judged in plan order as at `judge` (a
            stage whose joint transit cannot be planned runs its pushes one after another);
  judge   - snapshot; belief update (adapt_belief); when the world departs from the prediction
            (`deviated`) and the corridor is closed, the queue is dropped: replan at `next`;
  park    - idle robots in the vehicle's swept corridor move aside (`plan_parking`); one still in
            the way when they have stopped is parked again from where it stands, to another spot
            (at most park_replans times); a robot that cannot get clear ends the run
            (execution_failed, "parking: ...") and the vehicle is not sent; nor is it when the
            robots, parked, have brushed an obstacle into the corridor: the clearing ends again
            from there (a new corridor) while the goal holds, else it goes on (a replan);
  enter   - waits until the vehicle stands at its start (outside the room until then: the runner,
            `runner.ExecutionRunner`, brings it there; on hardware nobody drives a vehicle);
  drive   - the vehicle follows the widest corridor (at least min(drive_margin_m, the search's
            corridor_margin_m) wider than W on each side: never more than the goal guaranteed) to
            its goal disk; a touch of an obstacle or a robot ends the drive at once (execution_failed);
            an obstacle that crept within drive_stop_m / 2 of the way ahead (one left leaning on
            another can slide on by centimetres) makes it take a new corridor from where it stands
            (at most drive_reroutes times), or stop there (execution_failed, "the vehicle stopped: ...");
  done    - status and reason final.
An e-stop (input `estop` latched: hardware) in any phase cancels the pending request and holds
every robot (phase `estopped`, status estopped) for estop_hold_s, then done.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
import shapely
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.control.reference import TwistReference
from pichs_drake.control.transit_follower import paths_done, timed_path
from pichs_drake.errors import ParkingError, UnreachableError
from pichs_drake.evalsim.rules import (
    EvalSimConfig,
    PushMonitor,
    contact_held,
    informative,
    reference_delay_s,
)
from pichs_drake.execution import reasons as rs
from pichs_drake.execution.belief import adapt_belief
from pichs_drake.execution.config import OK_PLANS, VEHICLE, ExecConfig
from pichs_drake.execution.drive import (
    corridor_clearances,
    corridor_from,
    drive_corridor,
    in_the_way,
    obstacle_near,
    plan_parking,
    vehicle_touch,
    with_vehicle,
)
from pichs_drake.execution.planner_service import PlannerService
from pichs_drake.modes import contacts as ct
from pichs_drake.modes.transit import TransitPath, plan_team_transit
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.search.concurrent import push_sweep, waits_clear
from pichs_drake.search.plan import PushTask, SearchResult
from pichs_drake.world.lcm_station import EStop

PHASES = {"idle": "idle", "next": "executing", "stage": "executing", "transit": "executing", "push": "executing",
          "settle": "executing", "judge": "executing", "park": "driving", "enter": "driving", "drive": "driving", "estopped": "estopped",
          "done": "done"}  # the supervisor's phase -> the run's phase as operators see it (planning: run_status)


@dataclass
class StagePush:
    """One push of a running stage (`Progress.stage`): its task, contacts, the robots' indices, its
    own phase (transit | push | settle | done), push_mode vector and reference, monitor, times and
    verdict. Replaced, never mutated in place, except by the tick on the Simulator's copy."""

    task: PushTask
    contacts: dict  # robot -> (p_B, n_B)
    robots: tuple  # robot indices (rows of robot_poses_W)
    phase: str = "transit"
    mode: np.ndarray | None = None
    ref: np.ndarray = field(default_factory=lambda: np.zeros(7))
    monitor: PushMonitor | None = None
    t0_s: float = 0.0  # [s] its push's start
    until_s: float = math.inf  # [s] its next check (push) or end (settle)
    ok: bool = False
    reason: str = ""

    def __copy__(self):
        out = object.__new__(StagePush)
        out.__dict__.update(self.__dict__)
        out.contacts, out.monitor = dict(self.contacts), copy.copy(self.monitor)
        return out


def run_status(p: Progress) -> dict:
    """What operators see of the run (the status channel): `phase` (planning | replanning |
    executing | driving | estopped | done; idle before the start), `step` (the supervisor's phase),
    push `task` of `tasks` (0 of n between pushes), its `obstacle`, `replans`, and the run's
    `status`, `reason` and `corridor` (exists) once known."""
    if p.phase == "planning" or (p.phase == "next" and not p.planned):
        phase = "replanning" if p.request_kind == "replan" else "planning"
    else:
        phase = PHASES[p.phase]
    running = len(p.stage) or int(p.task is not None)
    return {"phase": phase, "step": p.phase, "task": len(p.executed) + 1 if running else 0,
            "tasks": len(p.executed) + running + len(p.queue), "obstacle": p.task.obstacle if running else "",
            "replans": p.replans, "status": p.status, "reason": p.reason,
            "corridor": p.corridor_exists}


@dataclass
class Progress:
    """The SupervisorSystem's state: where the plan stands. Scenes, tasks and arrays in it are never
    mutated in place (they are replaced), so a copy copies only the containers."""

    phase: str = "idle"  # idle | next | planning | stage | transit | push | settle | judge | park | enter | drive | estopped | done
    queue: list = field(default_factory=list)  # PushTasks still to run
    dropped: list = field(default_factory=list)  # the queue the world departed from: the next replan's hint
    planned: bool = False  # a plan was loaded or made (else `next` asks for the first one)
    request: int | None = None  # the planner service's request the supervisor waits for (phase planning)
    request_kind: str = ""  # plan (the first) | replan
    search: SearchResult | None = None  # the first plan, when the supervisor asked for it
    belief: Scene | None = None  # the planner's model (masses adapted from what the pushes did)
    executed: list = field(default_factory=list)  # PushTasks run
    snapshots: list = field(default_factory=list)  # observed after each task
    replans: int = 0
    sims: int = 0  # simulation calls of the replans
    reasons: list = field(default_factory=list)  # why each replan happened
    task: PushTask | None = None  # the one running (of a stage: its first)
    stage: list = field(default_factory=list)  # StagePush of the running stage of concurrent pushes (else empty)
    before: Scene | None = None  # observed when it began
    contacts: dict = field(default_factory=dict)  # robot -> (p_B, n_B) of the running push
    t0_s: float = 0.0  # [s] the push's start
    until_s: float = math.inf  # [s] deadline (transit, park, drive) or next check (push) or end (settle)
    paths: dict = field(default_factory=dict)  # robot index -> TimedPath (output `paths`)
    mode: np.ndarray | None = None  # output `push_mode` (None: nobody pushes)
    ref: np.ndarray = field(default_factory=lambda: np.zeros(7))  # output `reference_params`
    monitor: PushMonitor | None = None
    task_ok: bool = False
    task_reason: str = ""
    status: str = ""  # success | execution_failed, once the clearing has ended
    reason: str = ""
    corridor: list | None = None  # the vehicle's
    corridor_margin_m: float = 0.0  # [m] the vehicle's corridor is W + 2 this wide (0: only W, or none)
    corridor_clear: dict = field(default_factory=dict)  # {obstacle: clearance [m]} when the corridor was recorded
    corridor_exists: bool = False
    clearing_time_s: float = 0.0
    reroutes: int = 0  # new corridors the drive took from where the vehicle stood (an obstacle in its way)
    park_plans: int = 0  # parkings planned
    park_tried: tuple = ()  # (robot, x, y) of every parking spot sent
    reached: bool = False
    touched: bool = False
    touched_body: str = ""  # the first obstacle or robot the vehicle touched
    estop_at_s: float | None = None  # [s] when the e-stop latched (the tick that saw it)
    estop_reason: str = ""  # the e-stop message's reason
    estop_phase: str = ""  # the phase it interrupted

    def __deepcopy__(self, memo):
        out = copy.copy(self)
        for k in ("queue", "dropped", "executed", "snapshots", "reasons"):
            setattr(out, k, list(getattr(self, k)))
        out.paths, out.contacts, out.monitor = dict(self.paths), dict(self.contacts), copy.copy(self.monitor)
        out.stage = [copy.copy(m) for m in self.stage]
        return out


class SupervisorSystem(LeafSystem):
    """Holds a plan as state and runs it (see the module docstring).

    .. pydrake_system::

        name: SupervisorSystem
        input_ports:
        - obstacle_poses_W   (3 per obstacle of the world)
        - robot_poses_W      (3 per robot of the world, the vehicle last)
        - estop              (abstract world.lcm_station.EStop; unconnected: none)
        output_ports:
        - push_mode          (PushController.mode_vector; zero: nobody pushes)
        - reference_params   (TwistReference's input)
        - paths              (abstract {robot index: TimedPath}, TransitFollower's input)
        - status             (abstract dict, `run_status`: phase, task k of n, replans)

    `world` is the scene the station simulates (with the vehicle); `scene` the planner's model;
    `service` the planner service (its `planner`: the scene's); `controller` the PushController it
    drives (for its mode vectors); `drive` False on hardware; `push_slots`: push controllers it
    drives (slot 0 on `push_mode`, `reference_params`; slot j > 0 on `push_mode_<j>`,
    `reference_params_<j>`): a stage runs at most that many pushes at once (1: one after another)."""

    def __init__(self, scene: Scene, world: Scene, service: PlannerService, controller, cfg: ExecConfig,
                 push_cfg: EvalSimConfig, drive: bool = True, push_slots: int = 1):
        super().__init__()
        self.scene, self.world, self.cfg, self.push_cfg, self.drive = scene, world, cfg, push_cfg, drive
        self.service = service
        # the goal test and the push-success tests depend on the configurations only (not the masses)
        self._planner = service.planner
        self._controller = controller
        self._names_obs = [o.name for o in world.obstacles]
        self._names_rob = [r.name for r in world.robots]
        self._index = {n: i for i, n in enumerate(self._names_rob)}
        self._obs_in = self.DeclareVectorInputPort("obstacle_poses_W", 3 * len(world.obstacles))
        self._rob_in = self.DeclareVectorInputPort("robot_poses_W", 3 * len(world.robots))
        self._estop_in = self.DeclareAbstractInputPort("estop", AbstractValue.Make(EStop()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(Progress()))
        state_only = {self.abstract_state_ticket(self._state)}
        n_mode = controller.GetInputPort("push_mode").size()
        self.DeclareVectorOutputPort("push_mode", n_mode, self._calc_mode, prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort("reference_params", 7, self._calc_ref, prerequisites_of_calc=state_only)
        self.push_slots = max(1, int(push_slots))
        for j in range(1, self.push_slots):
            self.DeclareVectorOutputPort(f"push_mode_{j}", n_mode, partial(self._calc_slot_mode, j),
                                         prerequisites_of_calc=state_only)
            self.DeclareVectorOutputPort(f"reference_params_{j}", 7, partial(self._calc_slot_ref, j),
                                         prerequisites_of_calc=state_only)
        self.DeclareAbstractOutputPort("paths", lambda: AbstractValue.Make({}), self._calc_paths,
                                       prerequisites_of_calc=state_only)
        self.DeclareAbstractOutputPort("status", lambda: AbstractValue.Make({}), self._calc_status,
                                       prerequisites_of_calc=state_only)
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.tick_s, 0.0, self._tick)

    # ------------------------------------------------------------------------------------ access

    def planner_for(self, belief: Scene):
        """The planner a replan from `belief` uses (`PlannerService.planner_for`: derived from the
        belief held in the state, not state of its own)."""
        return self.service.planner_for(belief)

    def start(self, root_context, plan: list[PushTask] | None) -> None:
        """Load a plan into the supervisor's state in `root_context` (None: ask the planner for the
        first one from the observed poses); it starts at the next tick."""
        ctx = self.GetMyMutableContextFromRoot(root_context)
        ctx.get_mutable_abstract_state(self._state).set_value(
            Progress(phase="next", queue=list(plan or []), belief=self.scene, planned=plan is not None))

    def progress(self, root_context) -> Progress:
        """The state in `root_context` (read only)."""
        return self.GetMyContextFromRoot(root_context).get_abstract_state(self._state).get_value()

    def _calc_mode(self, context, out: BasicVector) -> None:
        p = context.get_abstract_state(self._state).get_value()
        m = p.stage[0].mode if p.stage else p.mode
        out.SetFromVector(np.zeros(out.size()) if m is None else m)

    def _calc_ref(self, context, out: BasicVector) -> None:
        p = context.get_abstract_state(self._state).get_value()
        out.SetFromVector(p.stage[0].ref if p.stage else p.ref)

    def _calc_slot_mode(self, j: int, context, out: BasicVector) -> None:
        p = context.get_abstract_state(self._state).get_value()
        m = p.stage[j].mode if j < len(p.stage) else None
        out.SetFromVector(np.zeros(out.size()) if m is None else m)

    def _calc_slot_ref(self, j: int, context, out: BasicVector) -> None:
        p = context.get_abstract_state(self._state).get_value()
        out.SetFromVector(p.stage[j].ref if j < len(p.stage) else np.zeros(7))

    def _calc_paths(self, context, out) -> None:
        out.set_value(dict(context.get_abstract_state(self._state).get_value().paths))

    def _calc_status(self, context, out) -> None:
        out.set_value(run_status(context.get_abstract_state(self._state).get_value()))

    # ---------------------------------------------------------------------------------- the tick

    def _tick(self, context, state) -> None:
        p = state.get_mutable_abstract_state(self._state).get_value()  # the Simulator's copy
        if p.phase in ("idle", "done"):
            return
        t = context.get_time()
        q_obs = self._obs_in.Eval(context).reshape(-1, 3)
        q_rob = self._rob_in.Eval(context).reshape(-1, 3)
        poses = {n: tuple(map(float, q)) for n, q in zip(self._names_obs, q_obs)}
        poses.update({n: tuple(map(float, q)) for n, q in zip(self._names_rob, q_rob)})
        if p.phase != "estopped" and self._estop_in.HasValue(context):
            e = self._estop_in.Eval(context)
            if e.stop:
                return self._estop(p, t, poses, e)
        for _ in range(6):  # phases that end at once hand on within the tick
            phase = p.phase
            getattr(self, "_" + phase)(p, t, poses, q_rob)
            if p.phase == phase or p.phase == "done" or phase == "planning":  # a new plan starts at the next tick
                break

    @staticmethod
    def _observed(p: Progress, poses: dict) -> Scene:
        return p.belief.with_poses({k: v for k, v in poses.items() if k != VEHICLE})

    def _next(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        cfg = self.cfg
        obs = self._observed(p, poses)
        if self._planner.goal_wccg(obs).query(corridor=False).connected:  # the planner's goal (W + 2 margin)
            return self._end(p, t, obs, "success", "corridor open", drive=True)
        if not p.queue:
            if not p.planned:
                return self._request(p, obs, "plan")
            if p.replans >= cfg.max_replans:
                last = f" (last: {p.reasons[-1]})" if p.reasons else ""
                return self._end(p, t, obs, "execution_failed",
                                 f"{rs.CORRIDOR_CLOSED} after {p.replans} replans{last}", drive=False)
            p.replans += 1
            return self._request(p, obs, "replan")
        task = p.queue.pop(0)
        members = [task]
        while task.stage is not None and self.push_slots > 1 and p.queue and p.queue[0].stage == task.stage \
                and len(members) < self.push_slots:
            members.append(p.queue.pop(0))
        ahead = self._ahead(obs, members, p.queue) if self._planner.cfg.concurrent_pushes else ({}, None)
        if len(members) > 1 or ahead[0]:  # concurrent pushes, or robots that travel ahead meanwhile
            if self._start_stage(p, t, obs, members, ahead):
                return
            task = p.queue.pop(0)  # the stage's transit could not be planned: its pushes one after another
        p.task, p.before = task, obs
        pre, p.contacts = ct.team_precontact_W(obs, obs.obstacle(task.obstacle), task.robots,
                                               [c[0] for c in task.contacts_B], [c[1] for c in task.contacts_B],
                                               self.push_cfg.standoff_m)
        try:
            paths = plan_team_transit(obs, pre, self.push_cfg.transit)
        except UnreachableError as e:
            p.task_ok, p.task_reason, p.phase = False, f"{rs.TRANSIT}{e}", "judge"
            return
        p.paths = self._timed(paths, self.push_cfg.transit.speed_mps, t)
        p.until_s = max([t] + [x.end_time_s for x in p.paths.values()]) + cfg.transit_timeout_s
        p.phase = "transit"

    def _start_stage(self, p: Progress, t: float, obs: Scene, members: list[PushTask], ahead) -> bool:
        """Start a stage of concurrent pushes (phase `stage`; a single push whose idle robots travel
        ahead is a stage of one): one team transit of every member's robots to their pre-contact
        poses, planned from `obs`, with `ahead` (`_ahead`'s answer). False when that transit cannot be
        planned: the members go back to the queue's front without a stage (one after another)."""
        goals, stage = {}, []
        for task in members:
            pre, contacts = ct.team_precontact_W(obs, obs.obstacle(task.obstacle), task.robots,
                                                 [c[0] for c in task.contacts_B], [c[1] for c in task.contacts_B],
                                                 self.push_cfg.standoff_m)
            goals.update(pre)
            stage.append(StagePush(task, contacts, tuple(self._index[k] for k in contacts)))
        paths = None
        ahead, region = ahead
        if ahead:  # idle robots go to their next pushes' pre-contact poses meanwhile, clear of this stage
            try:
                paths = plan_team_transit(obs, {**goals, **ahead}, self.push_cfg.transit)
            except UnreachableError:
                paths = None
            margin = self._planner.cfg.concurrent_margin_m
            if paths is not None and any(region.distance(shapely.LineString(np.vstack([paths[k].points[:1],
                                                                                     paths[k].points])))
                                         < obs.robot(k).radius + margin for k in ahead):
                paths = None
        try:
            paths = paths or plan_team_transit(obs, goals, self.push_cfg.transit)
        except UnreachableError:
            p.queue = [replace(m, stage=None) for m in members] + p.queue
            return False
        p.task, p.before, p.stage = members[0], obs, stage
        p.paths = self._timed(paths, self.push_cfg.transit.speed_mps, t)
        p.until_s = max([t] + [x.end_time_s for x in p.paths.values()]) + self.cfg.transit_timeout_s
        p.phase = "stage"
        return True

    def _ahead(self, obs: Scene, members: list[PushTask], queue: list[PushTask]):
        """({robot: pre-contact centre} for the robots of the next stage in `queue` that can travel
        to their pushes while `members` run, the union of the members' swept regions
        (`concurrent.push_sweep`, from their predicted poses)). A next push counts when
        `concurrent.waits_clear` (none of its robots pushes now, no member moves its obstacle, its
        robots' pre-contact disks stay concurrent_margin_m clear of the members' regions)."""
        if not queue:
            return {}, None
        nxt = [queue[0]]
        while queue[0].stage is not None and len(nxt) < len(queue) and queue[len(nxt)].stage == queue[0].stage:
            nxt.append(queue[len(nxt)])
        sweeps = [push_sweep(obs, obs.with_poses(m.predicted["poses"]), m) for m in members if m.predicted.get("poses")]
        if len(sweeps) < len(members):
            return {}, None
        margin = self._planner.cfg.concurrent_margin_m
        out = {}
        for task in nxt:
            pre, _ = ct.team_precontact_W(obs, obs.obstacle(task.obstacle), task.robots,
                                          [c[0] for c in task.contacts_B], [c[1] for c in task.contacts_B],
                                          self.push_cfg.standoff_m)
            if waits_clear(obs, sweeps, task.obstacle, pre, margin):
                out.update(pre)
        return out, (shapely.unary_union([w.region for w in sweeps]) if out else None)

    def _push_monitor(self, obs: Scene, task: PushTask, contacts: dict) -> PushMonitor:
        """The push's stop rules (EvalSim's), from the observed state at its start."""
        opened = informative(self._planner.task_opened(obs, task), obs)  # EvalSim's rule
        c = self.push_cfg
        radii = {name: obs.robot(name).radius for name in contacts}
        held = partial(contact_held, obstacle=task.obstacle, contacts=dict(contacts), radii=radii,
                       tol_normal_m=c.contact_tol_m, tol_along_m=c.contact_tol_m + c.mpc.slip_deadband_m)
        return PushMonitor(with_vehicle(obs), task.obstacle, task.gap, c, opened, held)

    def _stage(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        """Move each push of the running stage on by its own phase; judge them all once every one has
        settled (or failed its transit)."""
        obs = None
        for m in p.stage:
            if m.phase == "transit":
                mine = {i: p.paths[i] for i in m.robots if i in p.paths}
                if paths_done(mine, q_rob, t, self.cfg.arrive_tol_m):
                    p.paths = {i: x for i, x in p.paths.items() if i not in m.robots}
                    obs = obs or self._observed(p, poses)
                    m.mode, m.ref, m.monitor = self._start_push(obs, m.task, m.contacts, t)
                    m.t0_s, m.until_s, m.phase = t, t + self.push_cfg.chunk_s, "push"
                elif t >= p.until_s:
                    p.paths = {i: x for i, x in p.paths.items() if i not in m.robots}
                    m.ok, m.reason, m.phase = False, f"{rs.TRANSIT}the robots did not arrive", "done"
            elif m.phase == "push":
                if t < m.until_s - 1e-6:
                    continue
                stop, ok, reason, m.until_s = self._push_check(m.monitor, m.t0_s, m.until_s, t, poses)
                if stop:
                    m.ok, m.reason, m.mode, m.monitor, m.phase = ok, reason, None, None, "settle"
            elif m.phase == "settle" and t >= m.until_s - 1e-6:
                m.phase = "done"
        if all(m.phase == "done" for m in p.stage):
            self._judge_stage(p, t, poses)

    def _judge_stage(self, p: Progress, t: float, poses: dict) -> None:
        """Each push of the finished stage judged in plan order, as `_judge` does for one: executed,
        snapshot, belief; the world against the prediction after the whole stage (the poses of its
        last push, which hold every member's) and each member's gap."""
        obs = self._observed(p, poses)
        why, learned = None, []
        for m in p.stage:
            p.executed.append(m.task)
            p.snapshots.append(obs)
            transit_failed = not m.ok and m.reason.startswith(rs.TRANSIT)
            if not transit_failed:
                p.belief, got = adapt_belief(self.scene, p.belief, m.task, p.before, obs, self.cfg)
                if got:
                    learned.append(got)
            why = why or (m.reason if transit_failed else self._gap_deviation(m.task, obs))
        why = why or self._pose_deviation(p.stage[-1].task, obs)
        if why is not None and not self._planner.goal_wccg(obs).query(corridor=False).connected:
            p.queue, p.dropped = [], list(p.queue)
            names = ", ".join(m.task.obstacle for m in p.stage)
            p.reasons.append(f"after {names}: {why}" + "".join(f"; {x}" for x in learned))
        p.task, p.stage, p.paths, p.phase = None, [], {}, "next"

    def _request(self, p: Progress, obs: Scene, kind: str) -> None:
        """Ask the planner service for a plan from `obs` with the belief; hold the robots meanwhile."""
        hint, p.dropped = (p.dropped if kind == "replan" else []), []
        p.request, p.request_kind = self.service.submit(obs, p.belief, kind, hint), kind
        p.mode, p.paths, p.phase = None, {}, "planning"

    def _planning(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        res = self.service.result(p.request)
        if res is None:
            return  # still searching: the robots hold
        kind, p.request, p.request_kind = p.request_kind, None, ""
        obs = self._observed(p, poses)
        if kind == "plan":
            p.search, p.planned = res, True
            if res.status not in OK_PLANS:
                return self._end(p, t, obs, res.status, res.reason, drive=False)
        else:
            p.sims += res.sim_calls
            if res.status not in OK_PLANS:
                return self._end(p, t, obs, "execution_failed", f"{rs.REPLAN_FAILED}{res.status} ({res.reason})",
                                 drive=False)
        p.queue, p.phase = list(res.plan), "next"

    def _estop(self, p: Progress, t: float, poses: dict, e: EStop) -> None:
        """An e-stop, in any phase: cancel the pending plan request, hold every robot, end the run
        (status estopped) after estop_hold_s."""
        if p.request is not None:
            self.service.cancel(p.request)
        p.estop_at_s, p.estop_reason, p.estop_phase = t, e.reason or "e-stop", p.phase
        if not p.status:  # the clearing had not ended: the corridor as observed now
            self._record_corridor(p, t, self._observed(p, poses))
        p.status, p.reason = "estopped", f"e-stop: {p.estop_reason}"
        p.request, p.task, p.mode, p.monitor, p.paths, p.stage = None, None, None, None, {}, []
        p.until_s, p.phase = t + self.cfg.estop_hold_s, "estopped"

    def _estopped(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        if t >= p.until_s - 1e-6:
            p.phase = "done"

    def _timed(self, paths: dict, speed_mps: float, t: float) -> dict:
        """Robots' paths timed from t: by their team schedule (TransitPath.start_s), or one after
        another (waypoint arrays, or paths without a schedule)."""
        out = {}
        t_next = t
        for name, path in paths.items():
            pts = path.points if isinstance(path, TransitPath) else path
            start = getattr(path, "start_s", None)
            out[self._index[name]] = tp = timed_path(pts, speed_mps, t_next if start is None else t + start)
            t_next = max(t_next, tp.end_time_s)
        return out

    def _transit(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        if paths_done(p.paths, q_rob, t, self.cfg.arrive_tol_m):
            p.paths = {}
            p.mode, p.ref, p.monitor = self._start_push(self._observed(p, poses), p.task, p.contacts, t)
            p.t0_s, p.until_s, p.phase = t, t + self.push_cfg.chunk_s, "push"
        elif t >= p.until_s:
            p.paths = {}
            p.task_ok, p.task_reason, p.phase = False, f"{rs.TRANSIT}the robots did not arrive", "judge"

    def _start_push(self, obs: Scene, task: PushTask, contacts, t: float):
        """(mode vector, reference parameters, monitor) of a push of `task` starting at t from `obs`."""
        o = obs.obstacle(task.obstacle)
        return (self._controller.mode_vector(o, contacts),
                TwistReference.params(o.pose, task.twist_W, t + reference_delay_s(self.push_cfg)),
                self._push_monitor(obs, task, contacts))

    def _push_check(self, monitor, t0_s: float, until_s: float, t: float, poses: dict
                    ) -> tuple[bool, bool, str, float]:
        """(stop, success, reason, next time) of a running push that started at t0_s: its monitor's
        check, or the push horizon reached; then it settles (settle_s), else it runs another chunk."""
        stop, ok, reason = monitor.check(poses)
        if not stop and t >= t0_s + self.cfg.push_horizon_s - 1e-6:
            stop, reason = True, "horizon reached"
        return stop, ok, reason, (t + self.push_cfg.settle_s if stop else until_s + self.push_cfg.chunk_s)

    def _push(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        if t < p.until_s - 1e-6:
            return
        stop, ok, reason, p.until_s = self._push_check(p.monitor, p.t0_s, p.until_s, t, poses)
        if stop:
            p.task_ok, p.task_reason, p.mode, p.monitor, p.phase = ok, reason, None, None, "settle"

    def _settle(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        if t >= p.until_s - 1e-6:
            p.phase = "judge"

    def _judge(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        obs = self._observed(p, poses)
        task = p.task
        p.executed.append(task)
        p.snapshots.append(obs)
        transit_failed = not p.task_ok and p.task_reason.startswith(rs.TRANSIT)
        learned = None
        if not transit_failed:  # a push that never started says nothing about the obstacle's mass
            p.belief, learned = adapt_belief(self.scene, p.belief, task, p.before, obs, self.cfg)
        # a push cut short is judged by its result against the prediction (EvalSim accepts partial pushes)
        why = p.task_reason if transit_failed else self.deviated(task, obs)
        if why is not None and not self._planner.goal_wccg(obs).query(corridor=False).connected:
            p.queue = []  # replan from what is observed (at `next`)
            p.reasons.append(f"after {task.obstacle}: {why}" + (f"; {learned}" if learned else ""))
        p.task, p.phase = None, "next"

    def deviated(self, task: PushTask, obs: Scene) -> str | None:
        """Why the world departs from the task's prediction (an obstacle more than replan_dist_m or
        replan_angle_rad from it, or the gap did not open), or None."""
        why = self._pose_deviation(task, obs)
        return why if why is not None else self._gap_deviation(task, obs)

    def _pose_deviation(self, task: PushTask, obs: Scene) -> str | None:
        """An obstacle more than replan_dist_m or replan_angle_rad from the task's predicted pose, or None."""
        now = {o.name: o.pose for o in obs.obstacles}
        for name, pr in task.predicted["poses"].items():
            if name not in now:
                continue  # a robot
            q = now[name]
            if math.dist(pr[:2], q[:2]) > self.cfg.replan_dist_m or \
                    abs(geo.wrap_angle(pr[2] - q[2])) > self.cfg.replan_angle_rad:
                return f"{name} is {math.dist(pr[:2], q[:2]):.2f} m from its predicted pose"
        return None

    def _gap_deviation(self, task: PushTask, obs: Scene) -> str | None:
        """The task's gap did not open (or its push did not open the way), or None."""
        opened = self._planner.task_opened(obs, task)
        if opened is not None and opened(obs):
            return None
        if task.predicted.get("gap_width_after") is not None and task.gap[0] != task.gap[1]:
            want = min(task.predicted["gap_width_after"], obs.vehicle.width + self.push_cfg.safety_margin_m)
            if geo.gap_width(obs, task.gap) < want - self.cfg.gap_tol_m:
                return "the gap did not open"
        elif opened is not None:
            return "the push did not open the way"
        return None

    # ------------------------------------------------------------------------- the end, the drive

    def _end(self, p: Progress, t: float, obs: Scene, status: str, reason: str, drive: bool) -> None:
        """The clearing is over: record the corridor; on success (and when there is a vehicle to
        drive) park the idle robots and send the vehicle, else done."""
        p.status, p.reason = status, reason
        self._record_corridor(p, t, obs)
        if not (drive and self.drive and p.corridor_exists and p.corridor):
            p.phase = "done"
            return
        if p.corridor_margin_m < self._drive_low_m() - 1e-9:  # (the goal held: there is one; never driven without)
            p.status, p.phase = "execution_failed", "done"
            p.reason = f"no corridor {self._drive_low_m():.2f} m wider than W on each side to drive"
            return
        self._send_parking(p, t, obs, self._in_the_way(p, obs))

    def _in_the_way(self, p: Progress, obs: Scene) -> dict[str, float]:
        """The robots to park (`in_the_way`): nearer the corridor's centre line than R + r +
        park_clearance_m, less arrive_tol_m (a robot that stopped that near its spot has parked)."""
        return in_the_way(obs, p.corridor, self.cfg.park_clearance_m - self.cfg.arrive_tol_m)

    def _drive_low_m(self) -> float:
        """The least margin of the vehicle's corridor on each side [m]: drive_margin_m, but never more
        than the search's goal guaranteed (corridor_margin_m)."""
        return min(self.cfg.drive_margin_m, self._planner.cfg.corridor_margin_m)

    def _record_corridor(self, p: Progress, t: float, obs: Scene) -> None:
        """The clearing ends at t: the vehicle's corridor in `obs` (`drive_corridor`: the widest
        there is up to drive_margin_max_m, to drive with room to spare), or none."""
        p.clearing_time_s = t
        p.corridor_margin_m, corridor = drive_corridor(obs, self.cfg, self._planner.cfg.corridor_margin_m)
        p.corridor_exists, p.corridor = bool(corridor.connected), corridor.corridor
        p.corridor_clear = corridor_clearances(obs, p.corridor) if p.corridor else {}

    def _send_parking(self, p: Progress, t: float, obs: Scene, movers: dict) -> None:
        """Send the robots `movers` (names) to parking spots (`plan_parking`, avoiding the spots
        sent before): phase park, or enter when nobody is in the way; when one cannot get clear the
        run fails with the reason and the vehicle stays where it is."""
        if not movers:
            body = obstacle_near(obs, p.corridor, self._drive_low_m(), before=p.corridor_clear)  # parking brushed one in?
            if body is None:
                p.phase = "enter"
            else:  # the robots brushed an obstacle into the corridor on their way out of it
                self._corridor_disturbed(p, t, obs, body)
            return
        try:
            paths = plan_parking(obs, p.corridor, list(movers), self.cfg.park_clearance_m, self.push_cfg.transit,
                                 self.cfg.park_spots, p.park_tried)
        except ParkingError as e:
            p.status, p.reason, p.phase = "execution_failed", f"{rs.PARKING}{e}", "done"
            return
        p.park_plans += 1
        p.park_tried = p.park_tried + tuple((k, float(v.points[-1][0]), float(v.points[-1][1]))
                                            for k, v in paths.items())
        p.paths = self._timed({k: v.points for k, v in paths.items()}, self.push_cfg.transit.speed_mps, t)
        p.until_s = max(x.end_time_s for x in p.paths.values()) + self.cfg.transit_timeout_s
        p.phase = "park"

    def _corridor_disturbed(self, p: Progress, t: float, obs: Scene, body: str) -> None:
        """Parking moved `body` into the corridor: the vehicle is not sent along it. When the
        planner's goal still holds, the clearing ends again from `obs` (a new corridor, parking
        again: at most park_replans more times, then execution_failed); else the clearing goes on
        (`next`: a replan, counted as one)."""
        why = f"parking moved {body} into the vehicle's corridor"
        if p.park_plans > self.cfg.park_replans:
            p.status, p.reason, p.phase = "execution_failed", f"{rs.PARKING}{why}", "done"
            return
        p.park_plans += 1  # a round of its own: the clearing ends again at most park_replans times
        if self._planner.goal_wccg(obs).query(corridor=False).connected:
            self._end(p, t, obs, "success", "corridor open", drive=True)
            return
        p.status, p.reason, p.corridor, p.corridor_exists, p.phase = "", "", None, False, "next"
        p.reasons.append(why)

    def _reroute(self, p: Progress, t: float, obs: Scene, c_W, body: str) -> None:
        """`body` moved into the vehicle's way (it crept there after the corridor was recorded): a
        new corridor from where the vehicle stands (`corridor_from`, at least drive_stop_m wider on
        each side), driven from now; none, or drive_reroutes used up: the vehicle stops there and
        the run fails (execution_failed), without touching."""
        margin, q = corridor_from(obs, c_W, self.cfg.drive_stop_m, self.cfg.drive_margin_max_m)
        if p.reroutes >= self.cfg.drive_reroutes or q is None:
            p.paths, p.status, p.phase = {}, "execution_failed", "done"  # the vehicle stops where it is
            p.reason = f"{rs.VEHICLE_BLOCKED}{body} moved into its way (after {p.reroutes} new corridors)"
            return
        p.reroutes += 1
        p.corridor, p.corridor_margin_m = q.corridor, margin
        p.corridor_clear = corridor_clearances(obs, q.corridor)
        path = timed_path(np.array(q.corridor), self._planner.cfg.vehicle_speed_mps, t, self.cfg.vehicle_dwell_s)
        p.paths = {self._index[VEHICLE]: path}
        p.until_s = path.end_time_s + self.cfg.drive_timeout_s

    def _park(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        if not (paths_done(p.paths, q_rob, t, self.cfg.arrive_tol_m) or t >= p.until_s):
            return
        p.paths = {}
        obs = self._observed(p, poses)
        still = self._in_the_way(p, obs)
        if still and p.park_plans > self.cfg.park_replans:
            name, d = next(iter(still.items()))
            need = obs.vehicle.radius + obs.robot(name).radius + self.cfg.park_clearance_m
            p.status, p.phase = "execution_failed", "done"
            p.reason = (f"{rs.PARKING}{name} did not get clear of the vehicle's corridor ({d:.2f} m from its centre "
                        f"line, {need:.2f} m needed) after {p.park_plans} parking plans")
            return
        self._send_parking(p, t, obs, still)  # from where they stopped, to spots not sent before

    def _enter(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        v = self.scene.vehicle
        if math.dist(poses[VEHICLE][:2], v.start) > self.cfg.arrive_tol_m:
            return  # not there yet
        speed = self._planner.cfg.vehicle_speed_mps  # the speed the planner's presearch assumed (search.yaml)
        path = timed_path(np.array(p.corridor), speed, t, self.cfg.vehicle_dwell_s)
        p.paths = {self._index[VEHICLE]: path}
        p.until_s, p.phase = path.end_time_s + self.cfg.drive_timeout_s, "drive"

    def _drive(self, p: Progress, t: float, poses: dict, q_rob) -> None:
        v = self.scene.vehicle
        c = poses[VEHICLE][:2]
        obs = self._observed(p, poses)
        body = vehicle_touch(obs, c)
        if body is not None:  # the drive ends at the first touch: the vehicle stops where it is
            p.touched, p.touched_body, p.paths, p.phase = True, body, {}, "done"
            what = "a robot" if body in self._index else "an obstacle"
            p.status, p.reason = "execution_failed", f"{rs.VEHICLE_TOUCHED}{what} ({body})"
            return
        ahead = obstacle_near(obs, p.corridor, 0.5 * self.cfg.drive_stop_m, from_W=c,
                              before=p.corridor_clear)  # crept into the way ahead?
        if ahead is not None:  # (a new corridor keeps drive_stop_m: room for the vehicle's tracking)
            return self._reroute(p, t, obs, c, ahead)
        path = p.paths[self._index[VEHICLE]]
        p.reached = math.dist(c, v.goal) <= v.goal_radius and t >= path.end_time_s
        if p.reached or t >= p.until_s:
            p.paths, p.phase = {}, "done"
            if not p.reached:
                p.status, p.reason = "execution_failed", rs.VEHICLE_NOT_ARRIVED

