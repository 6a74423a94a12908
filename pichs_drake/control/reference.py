"""References: timed paths of poses (TimedPath, followed by PathTracker: feed-forward velocity plus
proportional correction, stateless, the time lives in the Context) and the constant-twist
reference of a pushed obstacle (TwistReference)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.scene import geometry as geo


@dataclass(frozen=True)
class TimedPath:
    """Knots of one robot's reference: times t_s (k), poses (k x 3) [m, m, rad]."""

    t_s: np.ndarray
    poses: np.ndarray

    @staticmethod
    def through(waypoints: list[tuple[float, float, float]], speed_mps: float, t0_s: float = 0.0) -> "TimedPath":
        """Visit `waypoints` in order at constant `speed_mps` (rotations at 1 rad/s where needed)."""
        w = np.asarray(waypoints, float)
        seg = np.maximum(np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1) / speed_mps,
                         np.abs(np.diff(w[:, 2])) / 1.0)
        return TimedPath(t0_s + np.concatenate([[0.0], np.cumsum(seg)]), w)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Reference pose and velocity at time t (holds the end pose afterwards)."""
        ts, P = self.t_s, self.poses
        if t <= ts[0]:
            return P[0].copy(), np.zeros(3)
        if t >= ts[-1]:
            return P[-1].copy(), np.zeros(3)
        k = int(np.searchsorted(ts, t, side="right")) - 1
        dt = ts[k + 1] - ts[k]
        a = (t - ts[k]) / dt
        return P[k] + a * (P[k + 1] - P[k]), (P[k + 1] - P[k]) / dt

    @property
    def end_time_s(self) -> float:
        """Time of the last knot [s]; the reference holds its end pose after it."""
        return float(self.t_s[-1])


class PathTracker(LeafSystem):
    """Velocity commands that make each robot follow its TimedPath.

    .. pydrake_system::

        name: PathTracker
        input_ports:
        - robot_poses_W  (3 per robot)
        output_ports:
        - robot_cmd_W    (3 per robot: vx, vy, wz)
    """

    def __init__(self, paths: list[TimedPath], kp_per_s: float = 3.0):
        super().__init__()
        self._paths = list(paths)
        self._kp = kp_per_s
        n = len(paths)
        self._poses = self.DeclareVectorInputPort("robot_poses_W", 3 * n)
        self.DeclareVectorOutputPort("robot_cmd_W", 3 * n, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        t = context.get_time()
        q = self._poses.Eval(context).reshape(-1, 3)
        cmd = np.zeros_like(q)
        for i, path in enumerate(self._paths):
            p_ref, v_ref = path.sample(t)
            e = p_ref - q[i]
            e[2] = geo.wrap_angle(e[2])
            cmd[i] = v_ref + self._kp * e
        output.SetFromVector(cmd.ravel())


class TwistReference(LeafSystem):
    """The pushed obstacle's reference: its start pose moved at a constant world twist from t0.

    Input `reference_params`: x0, y0, theta0 [m, m, rad], vx, vy, w [m/s, m/s, rad/s], t0 [s]
    (EvalSim fixes it per rollout with `set`; in the execution the supervisor system drives it).

    .. pydrake_system::

        name: TwistReference
        input_ports:
        - reference_params  (x0, y0, theta0, vx, vy, w, t0)
        output_ports:
        - obstacle_ref_W  (x, y, theta, vx, vy, w)
    """

    def __init__(self):
        super().__init__()
        self._params = self.DeclareVectorInputPort("reference_params", 7)
        self.DeclareVectorOutputPort("obstacle_ref_W", 6, self._calc)

    @staticmethod
    def params(pose0, twist_W, t0: float) -> np.ndarray:
        """The `reference_params` input: start at pose0 [m, m, rad] at t0 [s], move at world twist twist_W."""
        return np.concatenate([np.asarray(pose0, float), np.asarray(twist_W, float), [float(t0)]])

    def set(self, root_context, pose0, twist_W, t0: float) -> None:
        """Fix the (unconnected) `reference_params` input of `root_context` (see `params`)."""
        self._params.FixValue(self.GetMyMutableContextFromRoot(root_context), self.params(pose0, twist_W, t0))

    def _calc(self, context, out: BasicVector) -> None:
        p = self._params.Eval(context) if self._params.HasValue(context) else np.zeros(7)
        dt = max(0.0, context.get_time() - p[6])
        pose, twist = geo.twist_motion(p[:3], p[3:6], dt)
        out.SetFromVector(np.array([*pose, *twist]))
