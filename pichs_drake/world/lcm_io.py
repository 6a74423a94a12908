"""LCM channels of the hardware loop and tolerant decoding.

Channels (documented in docs/hardware.md): poses from the motion capture, commands to the robots,
the e-stop and the planner's status. Frames: the scenario's world frame W (x right, y up, theta
counter-clockwise), SI units; times in microseconds.
"""
from __future__ import annotations

import math

from pichs_lcm import (
    body_pose_t,
    command_t,
    estop_t,
    planner_status_t,
    pose_frame_t,
    robot_cmd_t,
)

POSE_CHANNEL = "PICHS_POSE"
CMD_CHANNEL = "PICHS_CMD"
ESTOP_CHANNEL = "PICHS_ESTOP"
STATUS_CHANNEL = "PICHS_STATUS"
CHANNELS = (POSE_CHANNEL, CMD_CHANNEL, ESTOP_CHANNEL, STATUS_CHANNEL)


def tolerant(msg_type):
    """A subclass of an lcm-gen type whose decode never raises: malformed or foreign bytes give a
    message whose `utime` is -1 (the receiving systems count and ignore those)."""

    class Tolerant(msg_type):  # type: ignore[misc, valid-type]
        __slots__ = ()

        @staticmethod
        def decode(data):
            try:
                return msg_type.decode(data)
            except Exception:
                m = msg_type()
                m.utime = -1
                return m

    Tolerant.__name__ = f"Tolerant_{msg_type.__name__}"
    return Tolerant


SafePoseFrame = tolerant(pose_frame_t)
SafeCommand = tolerant(command_t)
SafeEstop = tolerant(estop_t)
SafeStatus = tolerant(planner_status_t)


def pose_frame(utime: int, seq: int, poses: dict[str, tuple[float, float, float]], quality: float = 1.0
               ) -> pose_frame_t:
    """A PICHS_POSE frame at `utime` [us] numbered `seq`: one body per pose (x [m], y [m], theta [rad])."""
    m = pose_frame_t()
    m.utime, m.seq = int(utime), int(seq)
    for name, (x, y, th) in poses.items():
        b = body_pose_t()
        b.name, b.x, b.y, b.theta, b.quality = name, float(x), float(y), float(th), float(quality)
        m.bodies.append(b)
    m.num_bodies = len(m.bodies)
    return m


def command(utime: int, cmds: dict[str, tuple[float, float, float, bool]]) -> command_t:
    """A PICHS_CMD message at `utime` [us]: per robot (vx [m/s], vy [m/s], omega [rad/s], enabled)."""
    m = command_t()
    m.utime = int(utime)
    for name, (vx, vy, w, on) in cmds.items():
        r = robot_cmd_t()
        r.name, r.vx, r.vy, r.omega, r.enabled = name, float(vx), float(vy), float(w), bool(on)
        m.robots.append(r)
    m.num_robots = len(m.robots)
    return m


def status(utime: int, text: str, task: int = 0, obstacle: str = "", corridor: bool = False, gaps: int = 0,
           replans: int = 0, phase: str = "", step: str = "", tasks: int = 0, expansions: int = 0,
           sim_calls: int = 0, planning_wall_s: float = 0.0, reason: str = "") -> planner_status_t:
    """A PICHS_STATUS message at `utime` [us]: status text, task number and obstacle, corridor, gaps,
    replans; the phase and the supervisor's step, tasks in the plan, the planner's expansions and
    simulation calls, planning_wall_s [s], the reason (lcmtypes/planner_status_t.lcm)."""
    m = planner_status_t()
    m.utime, m.status, m.task, m.task_obstacle = int(utime), text, int(task), obstacle
    m.corridor, m.frontier_gaps, m.replans = bool(corridor), int(gaps), int(replans)
    m.phase, m.step, m.tasks, m.expansions, m.sim_calls = phase, step, int(tasks), int(expansions), int(sim_calls)
    m.planning_wall_s, m.reason = float(planning_wall_s), reason
    return m


def zero_command(m: command_t) -> bool:
    """Every robot of a PICHS_CMD message is told to stand still: disabled, or velocities zero (to 1e-9)."""
    return all(not r.enabled or max(abs(r.vx), abs(r.vy), abs(r.omega)) <= 1e-9 for r in m.robots)


def loop_figures(events) -> dict:
    """The loop's timing, from its traffic: `events` are (time [s], channel, data) on one clock (the
    loop's, or a log's event times), in the order received.

    estop_latency_s: from the first e-stop message (stop = true) to the first all-zero command
    (`zero_command`) at or after it (None without an e-stop); max_command_gap_s: the longest
    interval between two consecutive commands (None with fewer than two); planning_wall_s: the last
    status message's (None without one). Rounded to 0.1 ms."""
    last_cmd, gap, t_stop, latency, planning = None, None, None, None, None
    for t, ch, data in events:
        if ch == CMD_CHANNEL:
            m = SafeCommand.decode(data)
            if m.utime == -1:
                continue
            if last_cmd is not None:
                gap = max(gap or 0.0, t - last_cmd)
            last_cmd = t
            if t_stop is not None and latency is None and zero_command(m):
                latency = t - t_stop
        elif ch == ESTOP_CHANNEL and t_stop is None:
            m = SafeEstop.decode(data)
            if m.utime > 0 and m.stop:
                t_stop = t
        elif ch == STATUS_CHANNEL:
            m = SafeStatus.decode(data)
            if m.utime != -1 and math.isfinite(m.planning_wall_s):
                planning = m.planning_wall_s
    out = {"estop_latency_s": latency, "max_command_gap_s": gap, "planning_wall_s": planning}
    return {k: None if v is None else round(v, 4) for k, v in out.items()}


def estop(utime: int, stop: bool, reason: str = "") -> estop_t:
    """A PICHS_ESTOP message at `utime` [us]: stop (True) or release (False), with a reason."""
    m = estop_t()
    m.utime, m.stop, m.reason = int(utime), bool(stop), reason
    return m
