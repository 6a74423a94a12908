"""LCM channels of the hardware loop and tolerant decoding.

Channels (documented in docs/hardware.md): poses from the motion capture, commands to the robots,
the e-stop and the planner's status. Frames: the scenario's world frame W (x right, y up, theta
counter-clockwise), SI units; times in microseconds.
"""
from __future__ import annotations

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
           replans: int = 0) -> planner_status_t:
    """A PICHS_STATUS message at `utime` [us]: status text, task number and obstacle, corridor, gaps, replans."""
    m = planner_status_t()
    m.utime, m.status, m.task, m.task_obstacle = int(utime), text, int(task), obstacle
    m.corridor, m.frontier_gaps, m.replans = bool(corridor), int(gaps), int(replans)
    return m


def estop(utime: int, stop: bool, reason: str = "") -> estop_t:
    """A PICHS_ESTOP message at `utime` [us]: stop (True) or release (False), with a reason."""
    m = estop_t()
    m.utime, m.stop, m.reason = int(utime), bool(stop), reason
    return m
