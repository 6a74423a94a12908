"""`pichs hardware`, `pichs sim-hardware` and `pichs replay`: the closed loop over LCM.

The planner, supervisor system, transit follower and push controller are those of `pichs plan`
(`execution.runner.ExecutionRunner`), unchanged; only the back end differs (`HardwareSetup`: the
LCM station of `world.lcm_station`, poses from PICHS_POSE, commands to PICHS_CMD). With
`--standin`, a Drake-simulated stand-in for the robots and the motion capture runs in the same
process on the same bus (memq:// in tests).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import lcm as lcm_py
import numpy as np
from pydrake.lcm import DrakeLcm

from pichs_drake.apps.plan import plan_report
from pichs_drake.apps.standin import Faults, add_standin
from pichs_drake.config import controller_file, load_config
from pichs_drake.execution.runner import ExecConfig, ExecutionRunner
from pichs_drake.files import AtomicFile
from pichs_drake.scene.model import Scene
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.search.plan import SearchResult
from pichs_drake.viz.meshcat_viz import set_top_camera, start_meshcat
from pichs_drake.viz.pose_display import PoseDisplay
from pichs_drake.world import lcm_io
from pichs_drake.world.lcm_station import HardwareConfig, make_hardware_station


class TrafficLog:
    """Every message on the bus, written as an LCM EventLog (readable by lcm-logplayer); event
    times are the loop's clock in microseconds. The log is written to a temporary file and renamed
    to `path` when closed, so an earlier log of that name stays whole until then."""

    def __init__(self, lcm: DrakeLcm, path: str, clock):
        self._out = AtomicFile(path)
        self._log = lcm_py.EventLog(str(self._out.tmp), "w", overwrite=True)
        self._clock = clock
        lcm.SubscribeAllChannels(self._on)

    def _on(self, channel: str, data: bytes) -> None:
        if self._log is not None:
            self._log.write_event(int(self._clock() * 1e6), channel, data)

    def close(self) -> None:
        """Close the event log and put it in place under its name."""
        if self._log is not None:
            self._log.close()
            self._log = None
            self._out.commit()


class HardwareSetup:
    """The execution's back end on hardware (`ExecutionRunner(..., backend=...)`, the members of
    execution.runner.SimulatedWorld): the LCM station, and what else runs in the same loop (the
    stand-in, the Meshcat display). Nobody drives a vehicle here."""

    drives_vehicle = False

    def __init__(self, scene: Scene, lcm_url: str, standin: Faults | None = None, log: str | None = None,
                 cfg: HardwareConfig | None = None, realtime: bool | None = None, meshcat=None):
        self.scene = self.world = self.controller_scene = scene
        self.lcm = DrakeLcm(lcm_url)
        self.station = make_hardware_station(scene, self.lcm, cfg)
        self.standin = standin
        self.realtime = (standin is None) if realtime is None else realtime
        self._log_path, self.log, self._ctx = log, None, None
        self.sim_station = None
        self.meshcat, self.display = meshcat, None

    def populate(self, builder) -> None:
        """Add the LCM station, the stand-in (if any) and the Meshcat display of the estimated poses (if any)."""
        builder.AddSystem(self.station.diagram)
        if self.standin is not None:
            self.sim_station = add_standin(builder, self.scene, self.lcm, self.standin)
        if self.meshcat is not None:
            d = self.station.diagram
            self.display = builder.AddSystem(PoseDisplay(self.scene, self.meshcat))
            builder.Connect(d.GetOutputPort("obstacle_poses_W"), self.display.GetInputPort("obstacle_poses_W"))
            builder.Connect(d.GetOutputPort("robot_poses_W"), self.display.GetInputPort("robot_poses_W"))

    def initialize(self, diagram, ctx) -> None:
        """Keep `ctx`, place the stand-in's bodies at the scene poses and start the traffic log, if asked for."""
        self._ctx = ctx
        if self.sim_station is not None:
            self.sim_station.set_poses(ctx, self.scene.poses())
        if self._log_path:
            self.log = TrafficLog(self.lcm, self._log_path, lambda: self._ctx.get_time())

    def tracking(self, ctx) -> bool:
        """Every robot has a fresh pose."""
        ages = self.station.estimator.GetOutputPort("robot_pose_age_s").Eval(
            self.station.estimator.GetMyContextFromRoot(ctx))
        return bool(np.all(ages <= 0.25))

    def counters(self, ctx) -> dict:
        """The pose estimator's counters in `ctx`: malformed messages, rejected poses, last frame seq."""
        return self.station.estimator.counters(ctx)

    def publish_status(self, ctx, text: str, **kw) -> None:
        """Publish `text` on PICHS_STATUS at the context's time (`kw`: task, obstacle, corridor, gaps, replans)."""
        self.lcm.Publish(lcm_io.STATUS_CHANNEL, lcm_io.status(int(ctx.get_time() * 1e6), text, **kw).encode())

    def stop_all(self, ctx) -> None:
        """Zero commands to every robot (Ctrl-C, end of run)."""
        m = lcm_io.command(int(ctx.get_time() * 1e6), {r.name: (0.0, 0.0, 0.0, False) for r in self.scene.robots})
        for _ in range(3):
            self.lcm.Publish(lcm_io.CMD_CHANNEL, m.encode())

    def bring_vehicle(self, ctx) -> None:
        """Nobody drives a vehicle on hardware (the supervisor never asks)."""

    def finish(self, diagram, ctx) -> None:
        """End the run: zero commands to every robot, handle pending bus messages, close the traffic log."""
        self.stop_all(ctx)
        self.lcm.HandleSubscriptions(0)
        self.close_log()

    def close_log(self) -> None:
        """Close the traffic log, if one is open (it then holds every message up to now)."""
        if self.log is not None:
            self.log.close()
            self.log = None


def run_hardware(scene: Scene, lcm_url: str, standin: Faults | None = None, log: str | None = None,
                 time_limit_s: float = 100.0, progress=None, html: str | None = None) -> dict:
    """Plan from the first observed poses, execute over LCM, replan as needed; the report has the
    fields of `pichs plan` (the vehicle is not driven: `vehicle_reached_goal` is false, and
    success means the corridor exists in the observed state)."""
    meshcat = None
    if html:
        meshcat = start_meshcat()
        set_top_camera(meshcat, scene.workspace.size)
    hw = HardwareSetup(scene, lcm_url, standin, log, meshcat=meshcat)
    cfg = replace(load_config(SearchConfig, controller_file("search.yaml")), time_limit_s=time_limit_s)
    planner = Pichs(scene, cfg)
    runner = ExecutionRunner(scene, planner, load_config(ExecConfig, controller_file("execution.yaml")), backend=hw)
    say = progress or (lambda d: None)
    t_wall = time.perf_counter()
    try:
        if not runner.advance_until(lambda: hw.tracking(runner.ctx), 5.0, step_s=0.05):
            hw.finish(runner.diagram, runner.ctx)
            return _report("execution_failed", "no poses on " + lcm_io.POSE_CHANNEL, None, None, hw, runner, t_wall)
        obs = runner.observed()
        hw.publish_status(runner.ctx, "planning")
        res = planner.plan(state=obs, progress=lambda d: say({"phase": "planning", **d}))
        if res.status not in ("success", "already_clear"):
            hw.finish(runner.diagram, runner.ctx)
            return _report(res.status, res.reason, res, None, hw, runner, t_wall)

        def on_task(d):
            hw.publish_status(runner.ctx, "executing", task=d["task"], obstacle=d["obstacle"], replans=d["replans"])
            say({"phase": "executing", **d})

        ex = runner.run(res, progress=on_task)
        hw.publish_status(runner.ctx, ex.status, corridor=ex.corridor_exists, replans=ex.replans)
        if hw.display is not None:
            hw.display.save_html(html)
        return _report(ex.status, ex.reason, res, ex, hw, runner, t_wall)
    except KeyboardInterrupt:
        hw.stop_all(runner.ctx)
        raise
    finally:  # an interrupted run keeps the log of what happened until then
        hw.close_log()


def _report(status, reason, res: SearchResult | None, ex, hw: HardwareSetup, runner: ExecutionRunner,
            t_wall: float) -> dict:
    """`plan_report` of the run (an empty search when no plan was made), with the hardware's
    status and reason, the estimated final poses and the bus counters."""
    c = hw.counters(runner.ctx)
    res = res or SearchResult(status, [], runner.observed(), 0.0, 0, 0, 0, reason=reason)
    rep = plan_report(res, ex, final_poses={o.name: o.pose for o in runner.observed().obstacles})
    rep.update({"status": status, "reason": reason, "malformed_messages": c["malformed"],
                "rejected_poses": c["rejected"], "wall_time_s": round(time.perf_counter() - t_wall, 2)})
    return rep


def zero_commands_in_log(path: str, t0: float, t1: float) -> tuple[int, int]:
    """(commands, non-zero commands) on PICHS_CMD between t0 and t1 [s] in an EventLog."""
    n = nonzero = 0
    for ev in lcm_py.EventLog(str(path), "r"):
        if ev.channel != lcm_io.CMD_CHANNEL or not t0 <= ev.timestamp * 1e-6 <= t1:
            continue
        m = lcm_io.SafeCommand.decode(ev.data)
        n += 1
        nonzero += any(r.enabled and math.hypot(r.vx, r.vy) > 1e-9 for r in m.robots)
    return n, nonzero
