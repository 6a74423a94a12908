"""The transit follower: drives robots along their planned transit paths (and the vehicle along
its corridor). The paths are an input (abstract), so one diagram serves every task of a plan: the
SupervisorSystem drives it in the execution; `set_paths` fixes it where nothing is connected."""
from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.control.reference import TimedPath
from pichs_drake.modes.transit import TransitConfig


def timed_path(points: np.ndarray, speed_mps: float, t0_s: float, dwell_s: float = 0.0) -> TimedPath:
    """A robot's waypoints (k, 2) as a TimedPath at constant speed, starting at t0_s (heading 0).
    `dwell_s` > 0: the reference waits that long at each interior waypoint, so a body that lags
    its reference (a heavy one at its force limit) reaches the corner before it turns instead of
    cutting it (a taut corridor hugs the obstacles at its corners)."""
    P = np.asarray(points, float)
    if dwell_s <= 0.0 or len(P) < 3:
        return TimedPath.through([(float(x), float(y), 0.0) for x, y in P], speed_mps, t0_s=t0_s)
    t, times, knots = t0_s, [t0_s], [P[0]]
    for k in range(1, len(P)):
        t += float(np.hypot(*(P[k] - P[k - 1]))) / speed_mps
        times.append(t)
        knots.append(P[k])
        if k < len(P) - 1:
            t += dwell_s
            times.append(t)
            knots.append(P[k])
    return TimedPath(np.array(times), np.column_stack([np.array(knots), np.zeros(len(knots))]))


def paths_done(paths: dict[int, TimedPath], q: np.ndarray, t_s: float, tol_m: float) -> bool:
    """Every path has ended at time t_s and its robot (row of poses q, (n, 3)) is within tol_m of its end."""
    return all(t_s >= p.end_time_s and np.hypot(*(q[i, :2] - p.poses[-1, :2])) <= tol_m for i, p in paths.items())


class TransitFollower(LeafSystem):
    """Velocity commands that move each robot with a path along it (feed-forward plus proportional
    correction, capped at `follow_max_speed_mps`); robots without a path get zero.

    .. pydrake_system::

        name: TransitFollower
        input_ports:
        - robot_poses_W  (3 per robot)
        - paths          (abstract: {robot index: TimedPath}; unconnected and unfixed: none)
        output_ports:
        - robot_cmd_W    (3 per robot)
    """

    def __init__(self, n_robots: int, cfg: TransitConfig):
        """`cfg`: its gain and speed cap (follow_gain_per_s, follow_max_speed_mps: controllers/transit.yaml)."""
        super().__init__()
        self._n, self._kp, self._vmax = n_robots, cfg.follow_gain_per_s, cfg.follow_max_speed_mps
        self._poses = self.DeclareVectorInputPort("robot_poses_W", 3 * n_robots)
        self._paths = self.DeclareAbstractInputPort("paths", AbstractValue.Make({}))
        self.DeclareVectorOutputPort("robot_cmd_W", 3 * n_robots, self._calc)

    def set_paths(self, root_context, paths: dict[int, TimedPath]) -> None:
        """Fix the (unconnected) `paths` input of `root_context` ({robot index: TimedPath}); others stop."""
        self._paths.FixValue(self.GetMyMutableContextFromRoot(root_context), AbstractValue.Make(dict(paths)))

    def _calc(self, context, out: BasicVector) -> None:
        paths = self._paths.Eval(context) if self._paths.HasValue(context) else {}
        q = self._poses.Eval(context).reshape(-1, 3)
        cmd = np.zeros((self._n, 3))
        for i, path in paths.items():
            p, v = path.sample(context.get_time())
            u = v[:2] + self._kp * (p[:2] - q[i, :2])
            sp = float(np.hypot(*u))
            cmd[i, :2] = u if sp <= self._vmax else u * (self._vmax / sp)
        out.SetFromVector(cmd.ravel())
