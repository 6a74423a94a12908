"""Small LeafSystems inside the station: the robots' force-capped velocity drive and pose outputs."""
from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.scene.model import Scene


class RobotDrive(LeafSystem):
    """Velocity servo of the disk robots with a capped pushing force.

    For each robot, F_xy = Kd (v_cmd - v) with |F_xy| <= max_force and tau = Kyaw (w_cmd - w) with
    |tau| <= max_yaw_torque; the command's speed is first limited to max_speed. Stateless.

    .. pydrake_system::

        name: RobotDrive
        input_ports:
        - plant_state
        - robot_cmd_W   (3 per robot: vx, vy [m/s], wz [rad/s]; zero if unconnected)
        output_ports:
        - actuation     (the plant's actuation vector)
    """

    def __init__(self, plant: MultibodyPlant, scene: Scene, robot_models: dict, cfg):
        super().__init__()
        n = len(scene.robots)
        nq = plant.num_positions()
        self._v_idx = np.zeros((n, 3), dtype=int)
        self._u_idx = np.zeros((n, 3), dtype=int)
        for i, r in enumerate(scene.robots):
            m = robot_models[r.name]
            for k, jn in enumerate(("x", "y", "yaw")):
                self._v_idx[i, k] = nq + plant.GetJointByName(jn, m).velocity_start()
                self._u_idx[i, k] = plant.GetJointActuatorByName(jn, m).input_start()
        self._max_force = [float(r.max_force) for r in scene.robots]  # plain floats: see `forces`
        self._max_speed = [float(r.max_speed) for r in scene.robots]
        self._kd = cfg.drive_gain_N_per_mps
        self._kyaw = cfg.drive_yaw_gain_Nm_per_radps
        self._tau_max = cfg.max_yaw_torque_Nm
        self._nu = plant.num_actuated_dofs()
        self._v_list = [tuple(int(k) for k in row) for row in self._v_idx]  # each robot's (vx, vy, wz) in the state
        self._u_flat = self._u_idx.ravel()
        self._u_zero = np.zeros(self._nu)
        self._no_cmd = [0.0] * (3 * n)
        self._state_port = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._cmd_port = self.DeclareVectorInputPort("robot_cmd_W", 3 * n)
        self.DeclareVectorOutputPort("actuation", self._nu, self._calc)

    def forces(self, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """Per-robot (Fx, Fy, tau) (n x 3) for plant state x and commands cmd (n x 3)."""
        return np.array(self._forces(x.tolist(), np.asarray(cmd, float).ravel().tolist())).reshape(-1, 3)

    def _forces(self, xl: list, cl: list) -> list:
        """`forces` on plain lists (the state, the commands flattened): this runs every plant step,
        and numpy's overhead on 2-4 rows was most of its cost. Returns [Fx, Fy, tau] per robot, flat."""
        out = []
        kd, kyaw, tau_max = self._kd, self._kyaw, self._tau_max
        for i, (vmax, fmax, (ix, iy, iw)) in enumerate(zip(self._max_speed, self._max_force, self._v_list)):
            cx, cy, cw = cl[3 * i], cl[3 * i + 1], cl[3 * i + 2]
            sp = math.hypot(cx, cy)
            if sp > vmax:
                cx, cy = cx * vmax / sp, cy * vmax / sp
            fx, fy = kd * (cx - xl[ix]), kd * (cy - xl[iy])
            fn = math.hypot(fx, fy)
            if fn > fmax:
                fx, fy = fx * fmax / fn, fy * fmax / fn
            out += (fx, fy, min(max(kyaw * (cw - xl[iw]), -tau_max), tau_max))
        return out

    def robot_power_W(self, x: np.ndarray, cmd: np.ndarray) -> list[float]:
        """|F_i . v_i| [W] per robot: its planar drive force (`forces`) times its velocity, for plant
        state x and commands cmd (n x 3)."""
        xl = x.tolist()
        F = self._forces(xl, np.asarray(cmd, float).ravel().tolist())
        return [abs(F[3 * i] * xl[ix] + F[3 * i + 1] * xl[iy]) for i, (ix, iy, _) in enumerate(self._v_list)]

    def _calc(self, context, output: BasicVector) -> None:
        x = self._state_port.Eval(context)
        cmd = self._cmd_port.Eval(context).tolist() if self._cmd_port.HasValue(context) else self._no_cmd
        u = self._u_zero.copy()
        u[self._u_flat] = self._forces(x.tolist(), cmd)
        output.SetFromVector(u)


class PoseOutputs(LeafSystem):
    """Planar poses of every obstacle (fixed ones constant) and of the robots, from the plant state.

    .. pydrake_system::

        name: PoseOutputs
        input_ports:
        - plant_state
        output_ports:
        - obstacle_poses_W   (3 per obstacle in scene order: x, y, theta)
        - robot_poses_W      (3 per robot)
        - robot_velocities_W (3 per robot)
    """

    def __init__(self, plant: MultibodyPlant, scene: Scene, obstacle_models: dict, robot_models: dict):
        super().__init__()
        nq = plant.num_positions()
        self._fixed = np.array([o.pose for o in scene.obstacles], dtype=float).reshape(-1, 3)
        rows, idx = [], []
        for i, o in enumerate(scene.obstacles):
            if o.movable:
                s = plant.GetJointByName("planar", obstacle_models[o.name]).position_start()
                rows.append(i)
                idx.append([s, s + 1, s + 2])
        self._obs_rows = np.array(rows, dtype=int)
        self._obs_idx = np.array(idx, dtype=int).reshape(-1, 3)
        self._rob_q = np.array([[plant.GetJointByName(j, robot_models[r.name]).position_start()
                                 for j in ("x", "y", "yaw")] for r in scene.robots], dtype=int)
        self._rob_v = np.array([[nq + plant.GetJointByName(j, robot_models[r.name]).velocity_start()
                                 for j in ("x", "y", "yaw")] for r in scene.robots], dtype=int)
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("obstacle_poses_W", self._fixed.size, self._calc_obstacles)
        self.DeclareVectorOutputPort("robot_poses_W", self._rob_q.size, self._calc_robots)
        self.DeclareVectorOutputPort("robot_velocities_W", self._rob_v.size, self._calc_robot_v)

    def _calc_obstacles(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        poses = self._fixed.copy()
        if len(self._obs_rows):
            poses[self._obs_rows] = x[self._obs_idx]
        output.SetFromVector(poses.ravel())

    def _calc_robots(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._state.Eval(context)[self._rob_q].ravel())

    def _calc_robot_v(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._state.Eval(context)[self._rob_v].ravel())
