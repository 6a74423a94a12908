"""The transit follower: drives robots along their planned transit paths (and the vehicle along
its corridor). The paths live in the Context (an abstract parameter), so one diagram serves every
task of a plan."""
from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.control.reference import TimedPath


def timed_path(points: np.ndarray, speed_mps: float, t0_s: float) -> TimedPath:
    """A robot's waypoints (k, 2) as a TimedPath at constant speed, starting at t0_s (heading 0)."""
    P = np.asarray(points, float)
    return TimedPath.through([(float(x), float(y), 0.0) for x, y in P], speed_mps, t0_s=t0_s)


class TransitFollower(LeafSystem):
    """Velocity commands that move each robot with a path along it (feed-forward plus proportional
    correction, capped at `max_speed_mps`); robots without a path get zero.

    Parameter (Context): {robot index: TimedPath}; set it with `set_paths`.

    .. pydrake_system::

        name: TransitFollower
        input_ports:
        - robot_poses_W  (3 per robot)
        output_ports:
        - robot_cmd_W    (3 per robot)
    """

    def __init__(self, n_robots: int, kp_per_s: float = 3.0, max_speed_mps: float = 0.6):
        super().__init__()
        self._n, self._kp, self._vmax = n_robots, kp_per_s, max_speed_mps
        self._poses = self.DeclareVectorInputPort("robot_poses_W", 3 * n_robots)
        self._param = self.DeclareAbstractParameter(AbstractValue.Make({}))
        self.DeclareVectorOutputPort("robot_cmd_W", 3 * n_robots, self._calc)

    def set_paths(self, root_context, paths: dict[int, TimedPath]) -> None:
        """Set the paths ({robot index: TimedPath}) in the follower's parameter of `root_context`; others stop."""
        ctx = self.GetMyMutableContextFromRoot(root_context)
        ctx.get_mutable_abstract_parameter(self._param).set_value(dict(paths))

    def done(self, root_context, tol_m: float) -> bool:
        """Every path has ended and its robot is within tol_m of the end."""
        ctx = self.GetMyContextFromRoot(root_context)
        paths = ctx.get_abstract_parameter(self._param).get_value()
        q = self._poses.Eval(ctx).reshape(-1, 3)
        t = ctx.get_time()
        return all(t >= p.end_time_s and np.hypot(*(q[i, :2] - p.poses[-1, :2])) <= tol_m for i, p in paths.items())

    def _calc(self, context, out: BasicVector) -> None:
        paths = context.get_abstract_parameter(self._param).get_value()
        q = self._poses.Eval(context).reshape(-1, 3)
        cmd = np.zeros((self._n, 3))
        for i, path in paths.items():
            p, v = path.sample(context.get_time())
            u = v[:2] + self._kp * (p[:2] - q[i, :2])
            sp = float(np.hypot(*u))
            cmd[i, :2] = u if sp <= self._vmax else u * (self._vmax / sp)
        out.SetFromVector(cmd.ravel())
