"""`pichs hardware`, `pichs sim-hardware` and `pichs replay`: the closed loop over LCM.

The planner, supervisor system, transit follower and push controller are those of `pichs plan`
(`execution.runner.ExecutionRunner`), unchanged; only the back end differs (`HardwareSetup`: the
LCM station of `world.lcm_station`, poses from PICHS_POSE, commands to PICHS_CMD). With
`--standin`, a Drake-simulated stand-in for the robots and the motion capture runs in the same
process on the same bus (memq:// in tests).

The loop never waits for the planner: the first plan and every replan run in the planner service's
worker process (`execution.planner_service`) while the loop keeps its 20 Hz, the robots held
(docs/hardware.md has the timing). The status channel carries the phase and the planner's progress
(`StatusPublisher`); the run's timing figures (estop_latency_s, max_command_gap_s,
planning_wall_s) come from the traffic the loop received, as `pichs replay` gets them from a log
(`world.lcm_io.loop_figures`).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import lcm as lcm_py
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm
from pydrake.systems.framework import LeafSystem

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.apps.plan import plan_report
from pichs_drake.apps.standin import Faults, add_standin
from pichs_drake.execution.runner import ExecutionRunner
from pichs_drake.files import AtomicFile
from pichs_drake.scene.model import Scene
from pichs_drake.search.pichs import Pichs
from pichs_drake.search.plan import SearchResult
from pichs_drake.viz.meshcat_viz import set_top_camera, start_meshcat
from pichs_drake.viz.pose_display import PoseDisplay
from pichs_drake.world import lcm_io
from pichs_drake.world.lcm_station import make_hardware_station


class TrafficLog:
    """Every message on the bus as the loop receives it, at the loop's clock: kept in memory
    (`events`: (time [s], channel, data), pose frames left out) and, with a `path`, written as an
    LCM EventLog (readable by lcm-logplayer; event times in microseconds) to a temporary file that
    is renamed to `path` when closed, so an earlier log of that name stays whole until then."""

    def __init__(self, lcm: DrakeLcm, clock, path: str | None = None):
        self.events: list[tuple[float, str, bytes]] = []
        self._out = AtomicFile(path) if path else None
        self._log = lcm_py.EventLog(str(self._out.tmp), "w", overwrite=True) if path else None
        self._clock = clock
        lcm.SubscribeAllChannels(self._on)

    def _on(self, channel: str, data: bytes) -> None:
        t = self._clock()
        if channel != lcm_io.POSE_CHANNEL:
            self.events.append((t, channel, data))
        if self._log is not None:
            self._log.write_event(int(t * 1e6), channel, data)

    def close(self) -> None:
        """Close the event log (if any) and put it in place under its name."""
        if self._log is not None:
            self._log.close()
            self._log = None
            self._out.commit()


class StatusPublisher(LeafSystem):
    """PICHS_STATUS from the supervisor's `status` output and the planner service's totals
    (expansions, simulation calls, planning time): at every change of phase, step or task (seen
    every tick_s) and every period_s otherwise.

    State (abstract): (the last published (phase, step, task, tasks), its time).

    .. pydrake_system::

        name: StatusPublisher
        input_ports:
        - status  (abstract dict: execution.supervisor.run_status)
    """

    def __init__(self, lcm: DrakeLcm, service, period_s: float = 0.5, tick_s: float = 0.05):
        super().__init__()
        self._lcm, self._service, self._period = lcm, service, period_s
        self._in = self.DeclareAbstractInputPort("status", AbstractValue.Make({}))
        self._state = self.DeclareAbstractState(AbstractValue.Make((None, -math.inf)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(tick_s, 0.0, self._update)

    def _update(self, context, state) -> None:
        s, t = self._in.Eval(context), context.get_time()
        key, last = context.get_abstract_state(int(self._state)).get_value()
        now = (s["phase"], s["step"], s["task"], s["tasks"])
        if now != key or t >= last + self._period - 1e-9:
            self._publish(t, s)
            key, last = now, t
        state.get_mutable_abstract_state(int(self._state)).set_value((key, last))

    def publish_now(self, root_context) -> None:
        """Publish the status in `root_context` at once (the end of a run)."""
        ctx = self.GetMyContextFromRoot(root_context)
        self._publish(ctx.get_time(), self._in.Eval(ctx))

    def _publish(self, t: float, s: dict) -> None:
        tot = self._service.totals()
        text = (s["status"] or s["phase"]) if s["phase"] in ("done", "estopped") else s["phase"]
        m = lcm_io.status(int(t * 1e6), text, task=s["task"], obstacle=s["obstacle"], corridor=s["corridor"],
                          replans=s["replans"], phase=s["phase"], step=s["step"], tasks=s["tasks"],
                          expansions=tot["expansions"], sim_calls=tot["sim_calls"],
                          planning_wall_s=tot["planning_wall_s"], reason=s["reason"])
        self._lcm.Publish(lcm_io.STATUS_CHANNEL, m.encode())


def status_fields(m) -> dict:
    """A PICHS_STATUS message as a dict (the progress line's): phase, step, task, tasks, obstacle,
    replans, expansions, sim_calls, planning_wall_s, status, reason, t_s (the stack's time [s])."""
    return {"phase": m.phase, "step": m.step, "task": m.task, "tasks": m.tasks, "obstacle": m.task_obstacle,
            "replans": m.replans, "expansions": m.expansions, "sim_calls": m.sim_calls,
            "planning_wall_s": m.planning_wall_s, "status": m.status, "reason": m.reason, "t_s": m.utime * 1e-6}


class HardwareSetup:
    """The execution's back end on hardware (`ExecutionRunner(..., backend=...)`, the members of
    execution.runner.SimulatedWorld): the LCM station, and what else runs in the same loop (the
    stand-in, the Meshcat display, the status publisher, the traffic record). Nobody drives a
    vehicle here, and the loop does not wait for the planner; with the stand-in (`realtime`
    False) it runs as fast as it can, and at real time while a plan is pending."""

    drives_vehicle = False
    waits_for_planner = False

    def __init__(self, scene: Scene, lcm_url: str | DrakeLcm, standin: Faults | None = None, log: str | None = None,
                 controllers: ControllerSet | None = None, realtime: bool | None = None, meshcat=None):
        """`lcm_url`: a URL, or the bus itself (a DrakeLcm); `controllers`: the station's limits
        (execution.yaml's hardware section) and the stand-in's plant step (default: the shipped set)."""
        cs = controllers or ControllerSet.load()
        self.scene = self.world = self.controller_scene = scene
        self.lcm = lcm_url if isinstance(lcm_url, DrakeLcm) else DrakeLcm(lcm_url)
        self.station = make_hardware_station(scene, self.lcm, cs.hardware)
        self.standin, self.standin_step_s = standin, cs.execution.time_step_s
        self.realtime = (standin is None) if realtime is None else realtime
        self._log_path, self.traffic, self._ctx = log, None, None
        self.sim_station = self.status_publisher = None
        self.meshcat, self.display = meshcat, None

    def populate(self, builder) -> None:
        """Add the LCM station, the stand-in (if any) and the Meshcat display of the estimated poses (if any)."""
        builder.AddSystem(self.station.diagram)
        if self.standin is not None:
            self.sim_station = add_standin(builder, self.scene, self.lcm, self.standin, self.standin_step_s)
        if self.meshcat is not None:
            d = self.station.diagram
            self.display = builder.AddSystem(PoseDisplay(self.scene, self.meshcat))
            builder.Connect(d.GetOutputPort("obstacle_poses_W"), self.display.GetInputPort("obstacle_poses_W"))
            builder.Connect(d.GetOutputPort("robot_poses_W"), self.display.GetInputPort("robot_poses_W"))

    def attach(self, builder, supervisor) -> None:
        """Add the status publisher on the supervisor's `status` (and its planner service)."""
        self.status_publisher = builder.AddSystem(StatusPublisher(self.lcm, supervisor.service))
        builder.Connect(supervisor.GetOutputPort("status"), self.status_publisher.GetInputPort("status"))

    def initialize(self, diagram, ctx) -> None:
        """Keep `ctx`, place the stand-in's bodies at the scene poses and start recording the
        traffic (to the log file, if asked for): on the loop's clock, which is the wall clock
        since now when the loop is paced at real time (so a stalled loop shows in the figures)."""
        self._ctx = ctx
        if self.sim_station is not None:
            self.sim_station.set_poses(ctx, self.scene.poses())
        t0, wall0 = ctx.get_time(), time.perf_counter()
        clock = (lambda: t0 + time.perf_counter() - wall0) if self.realtime else (lambda: self._ctx.get_time())
        self.traffic = TrafficLog(self.lcm, clock, self._log_path)

    def tracking(self, ctx) -> bool:
        """Every robot has a fresh pose."""
        ages = self.station.estimator.GetOutputPort("robot_pose_age_s").Eval(
            self.station.estimator.GetMyContextFromRoot(ctx))
        return bool(np.all(ages <= 0.25))

    def counters(self, ctx) -> dict:
        """The pose estimator's counters in `ctx`: malformed messages, rejected poses, last frame seq."""
        return self.station.estimator.counters(ctx)

    def stop_all(self, ctx) -> None:
        """Zero commands to every robot (Ctrl-C, end of run)."""
        m = lcm_io.command(int(ctx.get_time() * 1e6), {r.name: (0.0, 0.0, 0.0, False) for r in self.scene.robots})
        for _ in range(3):
            self.lcm.Publish(lcm_io.CMD_CHANNEL, m.encode())

    def bring_vehicle(self, ctx) -> None:
        """Nobody drives a vehicle on hardware (the supervisor never asks)."""

    def finish(self, diagram, ctx) -> None:
        """End the run: the final status, zero commands to every robot, handle pending bus messages
        (into the traffic record), close the traffic log."""
        if self.status_publisher is not None:
            self.status_publisher.publish_now(ctx)
        self.stop_all(ctx)
        self.lcm.HandleSubscriptions(0)
        self.close_log()

    def close_log(self) -> None:
        """Close the traffic log file, if one is open (it then holds every message up to now; the
        record in memory stays)."""
        if self.traffic is not None:
            self.traffic.close()


def run_hardware(scene: Scene, lcm_url: str | DrakeLcm, standin: Faults | None = None, log: str | None = None,
                 time_limit_s: float | None = None, progress=None, html: str | None = None, planner=None,
                 controllers: ControllerSet | None = None) -> dict:
    """Wait for poses, then run the loop over LCM: the supervisor asks the planner service for the
    first plan from the observed poses, executes it and replans as needed, the loop running on
    while the planner works; an e-stop ends the run (status estopped). The report has the fields of
    `pichs plan` (the vehicle is not driven: `vehicle_reached_goal` is false, and success means
    the corridor exists in the observed state), the e-stop's `estop_at_s`, `estop_reason`,
    `estop_phase` (None, "" without one), and the loop's timing from its traffic
    (`lcm_io.loop_figures`: estop_latency_s, max_command_gap_s, planning_wall_s).

    `lcm_url`: a URL or the bus itself (a DrakeLcm); `progress(dict)` gets every status message
    (`status_fields`); `planner`: by default PICHS with the set's search (and time_limit_s [s] when
    given); `controllers`: every parameter (default: the shipped set), recorded in the report."""
    cs = controllers or ControllerSet.load()
    meshcat = None
    if html:
        meshcat = start_meshcat()
        set_top_camera(meshcat, scene.workspace.size)
    hw = HardwareSetup(scene, lcm_url, standin, log, controllers=cs, meshcat=meshcat)
    if planner is None:
        search = cs.search if time_limit_s is None else replace(cs.search, time_limit_s=time_limit_s)
        planner = Pichs(scene, search, eval_cfg=cs.evalsim)
    runner = ExecutionRunner(scene, planner, cs.execution, backend=hw)
    if progress is not None:
        hw.lcm.Subscribe(lcm_io.STATUS_CHANNEL, lambda data: _on_status(progress, data))
    t_wall = time.perf_counter()
    try:
        if not runner.advance_until(lambda: hw.tracking(runner.ctx), 5.0, step_s=0.05):
            hw.finish(runner.diagram, runner.ctx)
            return _report("execution_failed", "no poses on " + lcm_io.POSE_CHANNEL, None, hw, runner, t_wall, cs)
        ex = runner.run(None)
        if hw.display is not None:
            hw.display.save_html(html)
        return _report(ex.status, ex.reason, ex, hw, runner, t_wall, cs)
    except KeyboardInterrupt:
        hw.stop_all(runner.ctx)
        raise
    finally:  # an interrupted run keeps the log of what happened until then
        hw.close_log()


def _on_status(progress, data: bytes) -> None:
    m = lcm_io.SafeStatus.decode(data)
    if m.utime != -1:
        progress(status_fields(m))


def _report(status, reason, ex, hw: HardwareSetup, runner: ExecutionRunner, t_wall: float,
            controllers: ControllerSet) -> dict:
    """`plan_report` of the run (of its first plan, or an empty search when none was made), with
    the hardware's status and reason, the estimated final poses, the bus counters, the e-stop and
    the loop's timing figures."""
    c = hw.counters(runner.ctx)
    res = (ex.search if ex is not None else None) or SearchResult(status, [], runner.observed(), 0.0, 0, 0, 0,
                                                                  reason=reason)
    rep = plan_report(res, ex, final_poses={o.name: o.pose for o in runner.observed().obstacles},
                      controllers=controllers)
    rep.update({"status": status, "reason": reason, "malformed_messages": c["malformed"],
                "rejected_poses": c["rejected"], "wall_time_s": round(time.perf_counter() - t_wall, 2),
                "estop_at_s": None if ex is None or ex.estop_at_s is None else round(ex.estop_at_s, 3),
                "estop_reason": ex.estop_reason if ex is not None else "",
                "estop_phase": ex.estop_phase if ex is not None else ""})
    rep.update(lcm_io.loop_figures(hw.traffic.events))
    return rep


def zero_commands_in_log(path: str, t0: float, t1: float) -> tuple[int, int]:
    """(commands, non-zero commands) on PICHS_CMD between t0 and t1 [s] in an EventLog."""
    n = nonzero = 0
    for ev in lcm_py.EventLog(str(path), "r"):
        if ev.channel != lcm_io.CMD_CHANNEL or not t0 <= ev.timestamp * 1e-6 <= t1:
            continue
        n += 1
        nonzero += not lcm_io.zero_command(lcm_io.SafeCommand.decode(ev.data))
    return n, nonzero
