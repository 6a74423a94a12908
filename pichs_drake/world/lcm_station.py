"""The hardware station: the simulation station's ports, backed by LCM.

    robot_cmd_W --> SafetyFilter --> LcmPublisherSystem(PICHS_CMD, 20 Hz)
    LcmSubscriberSystem(PICHS_POSE) --> PoseEstimator --> obstacle_poses_W, robot_poses_W
    LcmSubscriberSystem(PICHS_ESTOP) --> SafetyFilter --> estop (the latched e-stop, for the supervisor)
    LcmInterfaceSystem (pumps the bus while the Simulator advances)

Safety: a robot whose pose is older than `stale_s` (0.25 s) gets a zero command; pose jumps faster
than `max_jump_mps` are rejected; commands are limited in speed and acceleration; the e-stop stops
everything; malformed or foreign messages are counted and ignored.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.lcm import (
    LcmInterfaceSystem,
    LcmPublisherSystem,
    LcmSubscriberSystem,
)

from pichs_drake.scene.model import Scene
from pichs_drake.world import lcm_io


@dataclass
class HardwareConfig:
    """Safety and timing limits of the hardware station: pose staleness and jumps, command limits, periods."""

    stale_s: float = 0.25  # [s] a pose older than this is not trusted: its robot gets a zero command
    max_jump_mps: float = 3.0  # [m/s] a pose moving faster than this between frames is rejected
    max_speed_mps: float = 0.5  # [m/s] command speed limit
    max_accel_mps2: float = 2.0  # [m/s^2] command acceleration limit
    command_period_s: float = 0.05  # [s] PICHS_CMD publish period (20 Hz)
    estimator_period_s: float = 0.01  # [s] how often the estimator reads the pose subscriber


class PoseEstimator(LeafSystem):
    """Latest trusted pose of every body from PICHS_POSE frames.

    State (abstract, in the Context): {"poses": (n, 3), "stamp_s": (n,) capture time of each
    body's pose (-inf: never; the receipt time when the sender's clock is off by more than 1 s),
    "seq": last frame, "malformed": count, "rejected": count}.

    .. pydrake_system::

        name: PoseEstimator
        input_ports:
        - pose_frame    (pichs_lcm.pose_frame_t, from the LCM subscriber)
        output_ports:
        - obstacle_poses_W (3 per obstacle)
        - robot_poses_W    (3 per robot)
        - robot_pose_age_s (1 per robot: seconds since its last trusted pose)
    """

    def __init__(self, scene: Scene, cfg: HardwareConfig):
        super().__init__()
        self._cfg = cfg
        self._names = [o.name for o in scene.obstacles] + [r.name for r in scene.robots]
        self._index = {n: i for i, n in enumerate(self._names)}
        self._n_obs, self._n_rob = len(scene.obstacles), len(scene.robots)
        init = np.array([o.pose for o in scene.obstacles] + [r.pose for r in scene.robots], float).reshape(-1, 3)
        self._fixed = np.array([not o.movable for o in scene.obstacles] + [False] * self._n_rob)
        self._frame = self.DeclareAbstractInputPort("pose_frame", AbstractValue.Make(lcm_io.pose_frame_t()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(
            {"poses": init, "stamp_s": np.full(len(init), -np.inf), "seq": -1, "utime": -1, "malformed": 0,
             "rejected": 0}))
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.estimator_period_s, 0.0, self._update)
        self.DeclareVectorOutputPort("obstacle_poses_W", 3 * self._n_obs, self._out_obs)
        self.DeclareVectorOutputPort("robot_poses_W", 3 * self._n_rob, self._out_rob)
        self.DeclareVectorOutputPort("robot_pose_age_s", self._n_rob, self._out_age)

    def _update(self, context, state) -> None:
        s = dict(context.get_abstract_state(int(self._state)).get_value())
        m = self._frame.Eval(context)
        t = context.get_time()
        if m.utime == -1 and m.seq != s["seq"]:  # a malformed or foreign message
            s["malformed"] += 1
            s["seq"] = m.seq
        elif m.utime >= 0 and m.seq != s["seq"] and m.num_bodies > 0:
            poses, stamp = s["poses"].copy(), s["stamp_s"].copy()
            # the pose is as old as its capture (latency counts), if the sender's clock is plausible
            t_cap = m.utime * 1e-6
            t_frame = t_cap if t - 1.0 <= t_cap <= t + 1e-3 else t
            for b in m.bodies:
                i = self._index.get(b.name)
                if i is None or self._fixed[i] or b.quality <= 0.0 or not all(map(math.isfinite, (b.x, b.y, b.theta))):
                    continue
                if t_frame <= stamp[i]:
                    continue  # older than what we have (reordered)
                dt = max(t_frame - stamp[i], self._cfg.estimator_period_s) if np.isfinite(stamp[i]) else np.inf
                if np.isfinite(dt) and math.hypot(b.x - poses[i, 0], b.y - poses[i, 1]) > self._cfg.max_jump_mps * dt:
                    s["rejected"] += 1
                    continue
                poses[i] = (b.x, b.y, b.theta)
                stamp[i] = t_frame
            s.update(poses=poses, stamp_s=stamp, seq=m.seq, utime=m.utime)
        state.get_mutable_abstract_state(int(self._state)).set_value(s)

    def _get(self, context):
        return context.get_abstract_state(int(self._state)).get_value()

    def counters(self, root_context) -> dict:
        """The estimator's counters in `root_context`: malformed messages, rejected poses, last frame seq."""
        s = self._get(self.GetMyContextFromRoot(root_context))
        return {"malformed": s["malformed"], "rejected": s["rejected"], "seq": s["seq"]}

    def _out_obs(self, context, out: BasicVector) -> None:
        out.SetFromVector(self._get(context)["poses"][:self._n_obs].ravel())

    def _out_rob(self, context, out: BasicVector) -> None:
        out.SetFromVector(self._get(context)["poses"][self._n_obs:].ravel())

    def _out_age(self, context, out: BasicVector) -> None:
        st = self._get(context)["stamp_s"][self._n_obs:]
        out.SetFromVector(np.minimum(context.get_time() - st, 1e9))


@dataclass(frozen=True)
class EStop:
    """The e-stop as latched from PICHS_ESTOP messages: `stop` holds until a message with stop =
    false; `utime` and `reason` are the latching message's."""

    stop: bool = False
    utime: int = 0  # [us] the message's (sender's clock); 0: none yet
    reason: str = ""


def latch_estop(latched: EStop, msg) -> EStop:
    """The e-stop after `msg` (the subscriber's last estop_t): a new, well-formed message (utime > 0
    and not the latched one's) replaces the latch; anything else leaves it."""
    if msg.utime > 0 and msg.utime != latched.utime:
        return EStop(bool(msg.stop), int(msg.utime), str(msg.reason))
    return latched


class SafetyFilter(LeafSystem):
    """Commands to PICHS_CMD: zero for a robot with a stale pose or under e-stop; speed and
    acceleration limited otherwise.

    State (discrete): the last command sent (3 per robot). Abstract state: the e-stop latched
    (EStop). Output `estop` is the latch with the input's message applied (the update latches the
    same at its next period: the supervisor sees an e-stop no later than this filter acts on it).

    .. pydrake_system::

        name: SafetyFilter
        input_ports:
        - robot_cmd_W      (3 per robot)
        - robot_pose_age_s (1 per robot)
        - estop            (pichs_lcm.estop_t)
        output_ports:
        - command          (pichs_lcm.command_t)
        - robot_cmd_sent_W (3 per robot: what was sent)
        - estop            (EStop)
    """

    def __init__(self, scene: Scene, cfg: HardwareConfig):
        super().__init__()
        self._cfg = cfg
        self._names = [r.name for r in scene.robots]
        n = len(self._names)
        self._cmd = self.DeclareVectorInputPort("robot_cmd_W", 3 * n)
        self._age = self.DeclareVectorInputPort("robot_pose_age_s", n)
        self._estop = self.DeclareAbstractInputPort("estop", AbstractValue.Make(lcm_io.estop_t()))
        self._sent = self.DeclareDiscreteState(3 * n)
        self._stop = self.DeclareAbstractState(AbstractValue.Make(EStop()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(cfg.command_period_s, 0.0, self._update)
        self.DeclareAbstractOutputPort("command", lambda: AbstractValue.Make(lcm_io.command_t()), self._out)
        self.DeclareStateOutputPort("robot_cmd_sent_W", self._sent)
        self.DeclareAbstractOutputPort("estop", lambda: AbstractValue.Make(EStop()), self._out_estop)

    def _latched(self, context) -> EStop:
        return latch_estop(context.get_abstract_state(int(self._stop)).get_value(), self._estop.Eval(context))

    def _update(self, context, state) -> None:
        cfg = self._cfg
        stop = self._latched(context)
        prev = context.get_discrete_state(self._sent).get_value().reshape(-1, 3)
        want = self._cmd.Eval(context).reshape(-1, 3).copy() if self._cmd.HasValue(context) else np.zeros_like(prev)
        age = self._age.Eval(context)
        for i in range(len(want)):
            if stop.stop or not age[i] <= cfg.stale_s:
                want[i] = 0.0
                continue
            sp = math.hypot(*want[i, :2])
            if sp > cfg.max_speed_mps:
                want[i, :2] *= cfg.max_speed_mps / sp
            dv = want[i, :2] - prev[i, :2]
            lim = cfg.max_accel_mps2 * cfg.command_period_s
            if math.hypot(*dv) > lim:
                want[i, :2] = prev[i, :2] + dv * (lim / math.hypot(*dv))
        state.get_mutable_discrete_state(self._sent).SetFromVector(want.ravel())
        state.get_mutable_abstract_state(int(self._stop)).set_value(stop)

    def _out(self, context, out) -> None:
        sent = context.get_discrete_state(self._sent).get_value().reshape(-1, 3)
        stop = context.get_abstract_state(int(self._stop)).get_value().stop
        out.set_value(lcm_io.command(int(context.get_time() * 1e6),
                                     {n: (*sent[i], not stop) for i, n in enumerate(self._names)}))

    def _out_estop(self, context, out) -> None:
        out.set_value(self._latched(context))


@dataclass
class HardwareStation:
    """Same exported ports as the simulation station (robot_cmd_W in; obstacle_poses_W and
    robot_poses_W out), over LCM. No plant: poses come from the motion capture."""

    scene: Scene
    diagram: object
    estimator: PoseEstimator
    safety: SafetyFilter
    lcm: object
    plant = None
    drive = None
    visualizer = None

    def obstacle_poses(self, ctx) -> dict[str, tuple[float, float, float]]:
        """Every obstacle's estimated pose (x [m], y [m], theta [rad]) in `ctx`, by name."""
        arr = self.diagram.GetOutputPort("obstacle_poses_W").Eval(self.diagram.GetMyContextFromRoot(ctx))
        return {o.name: tuple(arr[3 * i:3 * i + 3]) for i, o in enumerate(self.scene.obstacles)}

    def robot_poses(self, ctx) -> dict[str, tuple[float, float, float]]:
        """Every robot's estimated pose (x [m], y [m], theta [rad]) in `ctx`, by name."""
        arr = self.diagram.GetOutputPort("robot_poses_W").Eval(self.diagram.GetMyContextFromRoot(ctx))
        return {r.name: tuple(arr[3 * i:3 * i + 3]) for i, r in enumerate(self.scene.robots)}

    def scene_at(self, ctx) -> Scene:
        """The scene with every body at its estimated pose in `ctx`."""
        poses = self.obstacle_poses(ctx)
        poses.update(self.robot_poses(ctx))
        return self.scene.with_poses(poses)


def make_hardware_station(scene: Scene, lcm, cfg: HardwareConfig | None = None) -> HardwareStation:
    """The LCM-backed station on DrakeLcm `lcm` (memq:// in tests, udpm://... on a robot network)."""
    cfg = cfg or HardwareConfig()
    b = DiagramBuilder()
    b.AddSystem(LcmInterfaceSystem(lcm))
    pose_sub = b.AddSystem(LcmSubscriberSystem.Make(lcm_io.POSE_CHANNEL, lcm_io.SafePoseFrame, lcm))
    estop_sub = b.AddSystem(LcmSubscriberSystem.Make(lcm_io.ESTOP_CHANNEL, lcm_io.SafeEstop, lcm))
    est = b.AddSystem(PoseEstimator(scene, cfg))
    safe = b.AddSystem(SafetyFilter(scene, cfg))
    pub = b.AddSystem(LcmPublisherSystem.Make(lcm_io.CMD_CHANNEL, lcm_io.command_t, lcm,
                                              publish_period=cfg.command_period_s, publish_offset=0.001))
    b.Connect(pose_sub.get_output_port(0), est.GetInputPort("pose_frame"))
    b.Connect(estop_sub.get_output_port(0), safe.GetInputPort("estop"))
    b.Connect(est.GetOutputPort("robot_pose_age_s"), safe.GetInputPort("robot_pose_age_s"))
    b.Connect(safe.GetOutputPort("command"), pub.get_input_port(0))
    b.ExportInput(safe.GetInputPort("robot_cmd_W"), "robot_cmd_W")
    b.ExportOutput(est.GetOutputPort("obstacle_poses_W"), "obstacle_poses_W")
    b.ExportOutput(est.GetOutputPort("robot_poses_W"), "robot_poses_W")
    b.ExportOutput(safe.GetOutputPort("robot_cmd_sent_W"), "robot_cmd_sent_W")
    b.ExportOutput(safe.GetOutputPort("estop"), "estop")
    d = b.Build()
    d.set_name(f"hardware_station[{scene.name}]")
    return HardwareStation(scene, d, est, safe, lcm)
