"""A Drake-simulated stand-in for the robots and the motion capture, on the same LCM channels.

    LcmSubscriberSystem(PICHS_CMD) --> CommandReceiver --> simulation station --> MocapPublisher
                                                                                  --> PICHS_POSE
                                                              EStopButton --> PICHS_ESTOP

Faults: Gaussian pose noise (sigma, metres and radians/10), latency (frames published that much
after capture), dropped frames (probability), tracking blackouts (no frames from T for D s),
e-stops (a stop message at T s), and physics that differ from the scene's (`mismatch`: masses,
floor friction and the robots' force limit times 1 +- mismatch, as `pichs plan --mismatch`).
The robots' own watchdog stops a robot whose last command is older than 0.25 s.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.lcm import LcmSubscriberSystem

from pichs_drake.apps.options import (
    DROP,
    LATENCY_S,
    MAX_SEED,
    MAX_TIME_S,
    NOISE_M,
    RATE_HZ,
    in_range,
)
from pichs_drake.execution.runner import perturbed
from pichs_drake.scene.model import Scene
from pichs_drake.world import lcm_io
from pichs_drake.world.station import StationConfig, make_station


@dataclass
class Faults:
    """Faults of the stand-in: the motion capture's pose noise, latency, frame drops, blackouts and
    frame rate [Hz]; e-stop messages; the world's physics mismatch; the seed of the draws."""

    noise_m: float = 0.0  # [m] standard deviation of position noise (heading: a tenth of it, in rad)
    latency_s: float = 0.0  # [s] capture-to-publish delay
    drop: float = 0.0  # [-] probability that a frame is lost
    blackouts: list[tuple[float, float]] = field(default_factory=list)  # (start, duration) [s]
    rate_hz: float = 50.0  # [Hz] motion-capture frame rate
    seed: int = 0
    estops: list[float] = field(default_factory=list)  # [s] an e-stop message (stop = true) at each of these times
    mismatch: float = 0.0  # [-] the simulated world's masses, floor friction and force limit times 1 +- this

    def check(self) -> "Faults":
        """Validate the fault values by the command line's rule (`apps.options.in_range`: finite and
        in range; raises InputError naming the option) and return self."""
        in_range(self.noise_m, "--noise", *NOISE_M)
        in_range(self.latency_s, "--latency", *LATENCY_S)
        in_range(self.drop, "--drop", *DROP, hi_open=True)
        in_range(self.rate_hz, "rate_hz", *RATE_HZ)
        for t, d in self.blackouts:
            in_range(t, "--blackout T", 0.0, MAX_TIME_S)
            in_range(d, "--blackout D", 0.0, MAX_TIME_S, lo_open=True)
        for t in self.estops:
            in_range(t, "--estop-at", 0.0, MAX_TIME_S)
        in_range(self.mismatch, "--mismatch", 0.0, 1.0, hi_open=True)
        in_range(self.seed, "--seed", 0, MAX_SEED, integer=True)
        return self


class CommandReceiver(LeafSystem):
    """PICHS_CMD messages -> the simulated robots' velocity commands, with the robots' watchdog.

    .. pydrake_system::

        name: CommandReceiver
        input_ports:
        - command     (pichs_lcm.command_t)
        output_ports:
        - robot_cmd_W (3 per robot)
    """

    def __init__(self, scene: Scene, watchdog_s: float = 0.25):
        super().__init__()
        self._names = {r.name: i for i, r in enumerate(scene.robots)}
        self._watchdog = watchdog_s
        self._in = self.DeclareAbstractInputPort("command", AbstractValue.Make(lcm_io.command_t()))
        self._state = self.DeclareAbstractState(AbstractValue.Make({"utime": 0, "t": -np.inf,
                                                                    "cmd": np.zeros((len(self._names), 3))}))
        self.DeclarePeriodicUnrestrictedUpdateEvent(0.01, 0.0, self._update)
        self.DeclareVectorOutputPort("robot_cmd_W", 3 * len(self._names), self._out)

    def _update(self, context, state) -> None:
        s = context.get_abstract_state(int(self._state)).get_value()
        m = self._in.Eval(context)
        if m.utime > 0 and m.utime != s["utime"]:
            cmd = np.zeros_like(s["cmd"])
            for r in m.robots:
                i = self._names.get(r.name)
                if i is not None and r.enabled:
                    cmd[i] = (r.vx, r.vy, r.omega)
            s = {"utime": m.utime, "t": context.get_time(), "cmd": cmd}
        state.get_mutable_abstract_state(int(self._state)).set_value(s)

    def _out(self, context, out: BasicVector) -> None:
        s = context.get_abstract_state(int(self._state)).get_value()
        fresh = context.get_time() - s["t"] <= self._watchdog
        out.SetFromVector((s["cmd"] if fresh else np.zeros_like(s["cmd"])).ravel())


class MocapPublisher(LeafSystem):
    """Publishes the simulated poses on PICHS_POSE with the configured faults.

    State (abstract): frames captured but not yet published (latency), the frame counter.

    .. pydrake_system::

        name: MocapPublisher
        input_ports:
        - obstacle_poses_W (3 per obstacle)
        - robot_poses_W    (3 per robot)
    """

    def __init__(self, scene: Scene, lcm, faults: Faults):
        super().__init__()
        self._lcm, self._f = lcm, faults
        self._names = [o.name for o in scene.obstacles] + [r.name for r in scene.robots]
        self._obs = self.DeclareVectorInputPort("obstacle_poses_W", 3 * len(scene.obstacles))
        self._rob = self.DeclareVectorInputPort("robot_poses_W", 3 * len(scene.robots))
        self._state = self.DeclareAbstractState(AbstractValue.Make({"queue": [], "seq": 0}))
        self.DeclarePeriodicUnrestrictedUpdateEvent(1.0 / faults.rate_hz, 0.0, self._update)

    def _update(self, context, state) -> None:
        f, t = self._f, context.get_time()
        s = context.get_abstract_state(int(self._state)).get_value()
        queue, seq = list(s["queue"]), s["seq"] + 1
        rng = np.random.default_rng([f.seed, seq])  # stateless draws: the same run gives the same faults
        dark = any(t0 <= t < t0 + d for t0, d in f.blackouts)
        if not dark and rng.random() >= f.drop:
            P = np.concatenate([self._obs.Eval(context), self._rob.Eval(context)]).reshape(-1, 3)
            if f.noise_m > 0:
                P = P + rng.normal(0.0, f.noise_m, P.shape) * np.array([1.0, 1.0, 0.1])
            msg = lcm_io.pose_frame(int(t * 1e6), seq, {n: tuple(p) for n, p in zip(self._names, P)})
            queue.append((t + f.latency_s, msg.encode()))
        while queue and queue[0][0] <= t + 1e-9:
            self._lcm.Publish(lcm_io.POSE_CHANNEL, queue.pop(0)[1])
        state.get_mutable_abstract_state(int(self._state)).set_value({"queue": queue, "seq": seq})


class EStopButton(LeafSystem):
    """Publishes an e-stop message (stop = true) on PICHS_ESTOP at each of the given times [s] (at
    the first 10 ms update at or after it). State (abstract): how many were sent."""

    def __init__(self, lcm, times_s: list[float], period_s: float = 0.01):
        super().__init__()
        self._lcm, self._times = lcm, sorted(times_s)
        self._state = self.DeclareAbstractState(AbstractValue.Make(0))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

    def _update(self, context, state) -> None:
        sent, t = context.get_abstract_state(int(self._state)).get_value(), context.get_time()
        while sent < len(self._times) and self._times[sent] <= t + 1e-9:
            reason = f"stand-in --estop-at {self._times[sent]:g}"
            self._lcm.Publish(lcm_io.ESTOP_CHANNEL, lcm_io.estop(max(1, int(t * 1e6)), True, reason).encode())
            sent += 1
        state.get_mutable_abstract_state(int(self._state)).set_value(sent)


def add_standin(builder: DiagramBuilder, scene: Scene, lcm, faults: Faults, time_step_s: float, meshcat=None):
    """Add the simulated robots and motion capture (and the e-stop faults) to `builder`; returns
    their station (of the scene, with its physics perturbed by `faults.mismatch`; plant step
    `time_step_s`: the execution world's, execution.yaml)."""
    st = make_station(perturbed(scene, faults.mismatch, faults.seed), StationConfig(time_step_s=time_step_s),
                      meshcat=meshcat)
    builder.AddSystem(st.diagram)
    if faults.estops:
        builder.AddSystem(EStopButton(lcm, faults.estops))
    sub = builder.AddSystem(LcmSubscriberSystem.Make(lcm_io.CMD_CHANNEL, lcm_io.SafeCommand, lcm))
    rx = builder.AddSystem(CommandReceiver(scene))
    mocap = builder.AddSystem(MocapPublisher(scene, lcm, faults.check()))
    builder.Connect(sub.get_output_port(0), rx.GetInputPort("command"))
    builder.Connect(rx.GetOutputPort("robot_cmd_W"), st.diagram.GetInputPort("robot_cmd_W"))
    builder.Connect(st.diagram.GetOutputPort("obstacle_poses_W"), mocap.GetInputPort("obstacle_poses_W"))
    builder.Connect(st.diagram.GetOutputPort("robot_poses_W"), mocap.GetInputPort("robot_poses_W"))
    return st


def standin_diagram(scene: Scene, lcm, faults: Faults, time_step_s: float):
    """The stand-in alone (for `pichs sim-hardware`; `time_step_s` as in add_standin): (diagram, station)."""
    from pydrake.systems.lcm import LcmInterfaceSystem

    b = DiagramBuilder()
    b.AddSystem(LcmInterfaceSystem(lcm))
    st = add_standin(b, scene, lcm, faults, time_step_s)
    return b.Build(), st

