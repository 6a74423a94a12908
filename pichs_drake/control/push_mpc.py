"""The online push controller: a model-predictive QP over the quasi-static pushing model.

Model (body frame of the pushed obstacle, linearised about its observed heading):
* the obstacle's twist is a non-negative combination of the *motion-cone* generators of the active
  contacts: for each contact's two friction-cone edges e, the twist the ellipsoidal limit surface
  gives for the wrench of e (mechanics.limit_surface_twist_B). Any twist in that cone can be pushed
  quasi-statically with the robots' forces inside their friction cones; the force budget itself was
  certified when the mode was chosen (modes/solve.py);
* pose x_{k+1} = x_k + B(theta) nu_k dt;
* each contact point's speed is at most the robot's max_speed (box bound per axis).
Cost: sum_k |x_k - x_ref,k|_Q^2 + |nu_k - nu_ref,k|_R^2 over the horizon: a small dense QP
(15 steps x 2 generators per contact), solved to optimality by DAQP's dual active-set method
(about 0.15 ms; OSQP through MathematicalProgram took about 1.4 ms and stopped at its 1e-3
tolerance). The robots then move with their contact points (feed-forward from the
first twist) plus feedback that keeps them on the contact: along the normal toward a point
`press_m` inside the face, tangentially toward the contact point.

Measured (tests/control/test_push_mpc.py): a straight 1.2 m reference is tracked within 3 cm by one robot;
two robots recover from a 0.6 m/s, 0.9 rad/s kick to within 2 cm. Known limitation: contacts are
held (sticking) and the model is linearised per solve, so a curved reference (radius 2.5 m, 1.5 m
long) lags about 20 cm laterally even with two robots; sliding-contact modes are not modelled yet.
The QP terms fixed by the mode (generators, contact points) are computed once per mode and thread; the
prediction and the dense QP are assembled by compiled kernels (scene/kernels.py: mpc_prediction_const,
mpc_qp; about 40 us a period, DAQP's solve 60-90 us).
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

import daqp
import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.contacts import face_extent_B
from pichs_drake.scene import geometry as geo
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.model import Obstacle, Scene


@dataclass
class PushMpcConfig:
    """controllers/push_mpc.yaml"""

    period_s: float = 0.05  # [s] control period (20 Hz)
    horizon: int = 15  # [-] prediction steps
    step_s: float = 0.1  # [s] prediction step (the horizon looks horizon x step_s ahead)
    q_position: float = 100.0  # [1/m^2] weight of position error
    q_heading: float = 2.0  # [1/rad^2] weight of heading error (low: one pusher trades heading for path)
    r_twist: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.2])  # [-] weights of twist deviation
    press_m: float = 0.005  # [m] how far inside the face the robot aims (keeps contact)
    k_normal_per_s: float = 4.0  # [1/s] contact-keeping gain along the normal
    k_tangent_per_s: float = 3.0  # [1/s] gain toward the contact point along the face, before contact
    k_tangent_contact_per_s: float = 2.0  # [1/s] the same once in contact, for slip beyond the dead band
    cone_fraction: float = 0.7  # [-] friction cone used by the model, as a fraction of mu_contact (margin against slip)
    slip_deadband_m: float = 0.05  # [m] slip along the face tolerated in contact; beyond it the robot re-seats
    tangent_lead_mps: float = 0.1  # [m/s] in contact, a robot moves along its face at most this much faster or
    # slower than the face itself (the servo's tangential push stays bounded instead of running the robot off)
    reseat_gap_m: float = 0.01  # [m] how far off the face a re-seating robot slides back
    max_speed_mps: float = 0.5  # [m/s] robot speed limit (also capped by the station)
    approach_speed_mps: float = 0.1  # [m/s] closing speed on the face before contact, relative to it (no bumping)
    contact_band_m: float = 0.01  # [m] within this of its contact target a robot is in contact


_BLK = 7  # parameters per robot


def motion_cone(patch: mech.FrictionPatch, p_B: np.ndarray, n_B: np.ndarray, mu: float) -> np.ndarray:
    """(3, 2c) unit generators of the obstacle twists the contacts can push (body frame)."""
    a = math.atan(mu)
    gens = []
    for p, n in zip(np.atleast_2d(p_B), np.atleast_2d(n_B)):
        for s in (a, -a):
            e = np.array([math.cos(s) * n[0] - math.sin(s) * n[1], math.sin(s) * n[0] + math.cos(s) * n[1]])
            w = np.array([e[0], e[1], p[0] * e[1] - p[1] * e[0]])
            g = mech.limit_surface_twist_B(patch, w, speed=1.0)
            gens.append(g / max(1e-12, np.linalg.norm(g)))
    return np.array(gens).T


class PushController(LeafSystem):
    """Pushes one obstacle along a reference with the robots of a mode.

    The mode is an input (`push_mode`, a vector from `mode_vector`: obstacle index, and per robot
    an active flag, its contact point p_B and inward normal n_B on the obstacle (body frame) and the
    face's extent), so one diagram serves every rollout and a supervisor can drive it: EvalSim fixes
    the port per rollout (`set_mode`), the execution connects it to the SupervisorSystem. Unconnected
    and unfixed, no robot pushes.

    .. pydrake_system::

        name: PushController
        input_ports:
        - obstacle_poses_W   (3 per obstacle)
        - robot_poses_W      (3 per robot)
        - obstacle_ref_W     (x, y, theta, vx, vy, w of the pushed obstacle now; see ReferenceSource)
        - push_mode          (mode_vector: which obstacle, which robots on which contacts)
        output_ports:
        - robot_cmd_W        (3 per robot; zero for robots not in the mode)

    State: the last command (discrete, updated every period_s; a zero-order hold between) and the
    pushed obstacle's pose then (its velocity over a period lets a robot that lost its face follow
    the face while it closes in).
    """

    def __init__(self, scene: Scene, cfg: PushMpcConfig | None = None, reference=None):
        super().__init__()
        self.cfg = cfg or PushMpcConfig()
        self._scene = scene
        self._n_obs, self._n_rob = len(scene.obstacles), len(scene.robots)
        self._radii = np.array([r.radius for r in scene.robots])
        self._reference = reference  # optional callable t -> (pose, twist) for the horizon preview
        self._obs = self.DeclareVectorInputPort("obstacle_poses_W", 3 * self._n_obs)
        self._rob = self.DeclareVectorInputPort("robot_poses_W", 3 * self._n_rob)
        self._ref = self.DeclareVectorInputPort("obstacle_ref_W", 6)
        n = self._n_rob
        # [obstacle index, (active, px, py, nx, ny, face start, face end) per robot]
        self._np = 1 + n * _BLK
        self._mode_in = self.DeclareVectorInputPort("push_mode", self._np)
        self._state = self.DeclareDiscreteState(3 * n)
        self._last = self.DeclareDiscreteState(4)  # the pushed obstacle's pose at the last update, and 1 once set
        self.DeclarePeriodicDiscreteUpdateEvent(self.cfg.period_s, 0.0, self._update)
        self.DeclareStateOutputPort("robot_cmd_W", self._state)
        self._local = threading.local()  # per-thread caches of mode terms (rollouts may run in threads)
        self._qw = np.array([self.cfg.q_position, self.cfg.q_position, self.cfg.q_heading], float)  # pose-error weights
        self._rw = np.asarray(self.cfg.r_twist, float)  # twist-deviation weights

    # ------------------------------------------------------------------------------------------

    def mode_vector(self, obstacle: Obstacle, contacts: dict[str, tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        """The `push_mode` input that pushes `obstacle` with robots {name: (p_B, n_B)} (body-frame
        contact and inward normal); `contacts` empty: nobody pushes."""
        vec = np.zeros(self._np)
        vec[0] = [o.name for o in self._scene.obstacles].index(obstacle.name)
        for i, r in enumerate(self._scene.robots):
            if r.name in contacts:
                p, nrm = (np.asarray(x, float) for x in contacts[r.name])
                vec[1 + _BLK * i:1 + _BLK * (i + 1)] = [1.0, *p, *nrm, *face_extent_B(obstacle, p, nrm)]
        return vec

    def set_mode(self, context, obstacle: Obstacle, contacts: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        """Fix the (unconnected) `push_mode` input of `context` (a root context) to this mode."""
        self._mode_in.FixValue(self.GetMyMutableContextFromRoot(context), self.mode_vector(obstacle, contacts))

    def command(self, context) -> np.ndarray:
        """The command held now (robot_cmd_W, 3 per robot) in the controller's own `context`."""
        return context.get_discrete_state(self._state).get_value()

    def _unpack(self, context):
        """(pushed obstacle index, [(robot index, p_B, n_B, face extent)]) of the push_mode input
        (parsed once per mode vector: it is fixed for a whole push)."""
        if not self._mode_in.HasValue(context):
            return 0, []
        vec = self._mode_in.Eval(context)
        key = vec.tobytes()
        cache = getattr(self._local, "modes", None)
        if cache is None or len(cache) > 256:
            cache = self._local.modes = {}
        if key not in cache:
            robots = []
            for i in range(self._n_rob):
                blk = vec[1 + _BLK * i:1 + _BLK * (i + 1)]
                if blk[0] > 0.5:
                    robots.append((i, *(float(v) for v in blk[1:7])))  # i, px, py, nx, ny, face start, face end
            cache[key] = int(round(vec[0])), robots
        return cache[key]

    # ------------------------------------------------------------------------------------------

    def _update(self, context, discrete_state) -> None:
        """One control period: the QP's first twist, then each robot's velocity command. Plain
        floats for the per-robot geometry (2-vectors: numpy's per-call overhead was most of it)."""
        j, robots = self._unpack(context)
        cmd = np.zeros((self._n_rob, 3))
        last = context.get_discrete_state(self._last).get_value()
        x = self._obs.Eval(context)[3 * j:3 * j + 3] if robots else np.zeros(3)
        if robots:
            cfg = self.cfg
            xo, yo, th = float(x[0]), float(x[1]), float(x[2])
            # the obstacle's measured world twist over the last period (zero at the first update)
            vx = vy = w = 0.0
            if last[3] > 0.5:
                vx, vy = (xo - float(last[0])) / cfg.period_s, (yo - float(last[1])) / cfg.period_s
                w = geo.wrap_angle(th - float(last[2])) / cfg.period_s
            q = self._rob.Eval(context)
            ref = self._ref.Eval(context)
            c, s = math.cos(th), math.sin(th)
            # where each robot touches its face now (offset along the face from the planned point,
            # clipped to the face): slipped contacts act there, not at the planned point
            touch = []
            for i, px, py, nx, ny, e0, e1 in robots:
                dx, dy = float(q[3 * i]) - xo, float(q[3 * i + 1]) - yo
                r = float(self._radii[i])
                bx, by = c * dx + s * dy + nx * r, -s * dx + c * dy + ny * r  # contact point, body frame
                off = min(max((bx - px) * -ny + (by - py) * nx, e0), e1)
                touch.append((px - off * ny, py + off * nx, off))
            gens = [self._cone_at(j, ax, ay, r[3], r[4]) for r, (ax, ay, _) in zip(robots, touch)]
            nu = self.solve(x, ref, gens, [np.array(t[:2]) for t in touch], t=context.get_time())
            nu0, nu1, nu2 = float(nu[0]), float(nu[1]), float(nu[2])
            lead, vmax = cfg.tangent_lead_mps, cfg.max_speed_mps
            for (i, px, py, nx, ny, _, _), (ax, ay, off) in zip(robots, touch):
                bx, by = nu0 - nu2 * ay, nu1 + nu2 * ax  # the contact point's velocity, body frame
                vcx, vcy = c * bx - s * by, s * bx + c * by
                nwx, nwy = c * nx - s * ny, s * nx + c * ny  # inward normal, world
                twx, twy = -nwy, nwx  # along the face
                reach = float(self._radii[i]) - cfg.press_m  # robot centre just pressing in
                ex = xo + c * px - s * py - nwx * reach - float(q[3 * i])
                ey = yo + s * px + c * py - nwy * reach - float(q[3 * i + 1])
                e_n = ex * nwx + ey * nwy
                etx, ety = ex - e_n * nwx, ey - e_n * nwy
                rx, ry = c * ax - s * ay, s * ax + c * ay
                fx, fy = vx - w * ry, vy + w * rx  # the face point's measured velocity
                if e_n > cfg.contact_band_m:  # not touching: follow the face and close in gently on it
                    k = min(cfg.approach_speed_mps, cfg.k_normal_per_s * e_n)
                    ux = fx + k * nwx + cfg.k_tangent_per_s * etx
                    uy = fy + k * nwy + cfg.k_tangent_per_s * ety
                else:  # in contact: push along the normal as planned; along the face move as planned, but
                    # at most tangent_lead_mps off the face's own motion (a bounded tangential push, not a slip;
                    # no pulling back toward the planned point, which would drag the box); re-seat near a face end
                    slipped = max(0.0, abs(off) - cfg.slip_deadband_m) * math.copysign(1.0, -off)
                    if slipped:  # re-seat: ease off the face (no dragging) and slide back toward the contact
                        e_n -= cfg.reseat_gap_m + cfg.press_m
                    face_t = fx * twx + fy * twy
                    u_t = min(max(vcx * twx + vcy * twy, face_t - lead), face_t + lead)
                    u_n = vcx * nwx + vcy * nwy + cfg.k_normal_per_s * e_n
                    u_s = cfg.k_tangent_contact_per_s * slipped
                    ux = u_n * nwx + (u_t + u_s) * twx
                    uy = u_n * nwy + (u_t + u_s) * twy
                sp = math.hypot(ux, uy)
                if sp > vmax:
                    ux, uy = ux * vmax / sp, uy * vmax / sp
                cmd[i, 0], cmd[i, 1] = ux, uy
        discrete_state.get_mutable_vector(self._state).SetFromVector(cmd.ravel())
        discrete_state.get_mutable_vector(self._last).SetFromVector(np.array([*x, 1.0 if robots else 0.0]))

    def _cone_at(self, j: int, px: float, py: float, nx: float, ny: float) -> np.ndarray:
        """Motion-cone generators of one contact (at p_B rounded to 1 mm so the QP terms cache;
        cached per thread by that point)."""
        px, py = round(px, 3), round(py, 3)
        cache = getattr(self._local, "cones", None)
        if cache is None or len(cache) > 4096:
            cache = self._local.cones = {}
        key = (j, px, py, nx, ny)
        if key not in cache:
            o = self._scene.obstacles[j]
            patch = mech.cached_patch(o, self._scene.physics.mu_ground, self._scene.physics.gravity)
            mu = self.cfg.cone_fraction * self._scene.physics.mu_contact
            cache[key] = motion_cone(patch, np.array([[px, py]]), np.array([[nx, ny]]), mu)
        return cache[key]

    def solve(self, x: np.ndarray, ref: np.ndarray, gens: list[np.ndarray], points: list[np.ndarray],
              t: float = 0.0) -> np.ndarray:
        """First twist (body frame) of the horizon's QP, from pose x and reference (pose, twist).

        Decision variables: motion-cone coefficients mu_k >= 0 for k < H (twist nu_k = G mu_k).
        The pose error e_k = x_k - r_k is linearised about the reference (heading theta_k, body
        twist nu_r,k), so a heading error is seen to turn into a lateral one - the only way one
        pusher can move a box sideways:
            e_{k+1} = A_k e_k + R(theta_k) nu_k dt - (r_{k+1} - r_k),   A_k = I + dR/dtheta nu_r,k dt (col 3).
        Stacked: e = f + S mu, with S and f built by this recursion every solve."""
        cfg = self.cfg
        G = np.hstack(gens)  # (3, m)
        S, f, nu_ref = self.prediction(x, ref, G, t)
        # the dense QP (kernels.mpc_qp): Hm = 2 S'QS + 2 blockdiag(G'RG) (twist tracking
        # sum_k |G mu_k - nu_ref,k|_R^2) + 1e-6 I (G's null space: 4 generators, 3 twist coordinates),
        # and each contact point's velocity (2 rows per contact) bounded at every step
        Hm, gv, Ac, upper, lower = kn.mpc_qp(S, f, nu_ref, G, np.asarray(points, float), self._qw, self._rw,
                                            float(cfg.max_speed_mps))
        mu, _, flag, _ = daqp.solve(Hm, gv, Ac, upper, lower)
        if flag != 1:  # not solved to optimality: no push this period
            return np.zeros(3)
        return G @ mu[:G.shape[1]]

    def prediction(self, x: np.ndarray, ref: np.ndarray, G: np.ndarray, t: float = 0.0):
        """Linearised pose errors over the horizon: e = f + S mu (e_1..e_H stacked), and the
        reference body twists nu_r (stacked), for generators G (3, m). The constant-twist preview
        (no `reference` callable) has it in closed form (`_prediction_const`); this recursion is
        the general case and the closed form's test reference."""
        if self._reference is None:
            return self._prediction_const(x, ref, G)
        return self._prediction_loop(x, ref, G, t)

    def _prediction_const(self, x: np.ndarray, ref: np.ndarray, G: np.ndarray):
        """`prediction` for a reference moving at the constant world twist v = ref[3:]. Then
        A_k = I + a e_3^T with a = (-v_y dt, v_x dt) the same at every step (the body twist turns
        with the heading, its world image does not), the step is v dt, and
            e_k[2] = e_0[2] - k w dt,   e_{k+1}[0:2] = e_k[0:2] + a e_k[2] - v_xy dt,
            S[k, 0:2, block j] = R_j G_xy dt + (k - j) a G_w dt,   S[k, 2, block j] = G_w dt   (j <= k)."""
        return kn.mpc_prediction_const(np.asarray(x, float), np.asarray(ref, float), np.ascontiguousarray(G, float),
                                       int(self.cfg.horizon), float(self.cfg.step_s))

    def _prediction_loop(self, x: np.ndarray, ref: np.ndarray, G: np.ndarray, t: float = 0.0):
        cfg = self.cfg
        H, dt = cfg.horizon, cfg.step_s
        m = G.shape[1]
        r_pose, r_twist = self._preview(ref, t, 0.0)
        e = x - r_pose
        e[2] = geo.wrap_angle(e[2])
        M = np.zeros((3, H * m))  # sensitivity of e_k to mu
        S = np.empty((3 * H, H * m))
        f = np.empty(3 * H)
        nu_ref = np.empty(3 * H)
        for k in range(H):
            th = float(r_pose[2])
            c, sn = math.cos(th), math.sin(th)
            nu_r = mech.twist_to_body(r_twist, th)
            Rk = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
            A = np.eye(3)
            A[0, 2] = (-sn * nu_r[0] - c * nu_r[1]) * dt
            A[1, 2] = (c * nu_r[0] - sn * nu_r[1]) * dt
            r_next, tw_next = self._preview(ref, t, (k + 1) * dt)
            step = r_next - r_pose
            step[2] = geo.wrap_angle(step[2])
            e = A @ e - step  # the reference's own motion, exactly
            M = A @ M
            M[:, k * m:(k + 1) * m] += Rk @ G * dt
            S[3 * k:3 * k + 3] = M
            f[3 * k:3 * k + 3] = e
            nu_ref[3 * k:3 * k + 3] = nu_r
            r_pose, r_twist = r_next, tw_next
        return S, f, nu_ref

    def _preview(self, ref: np.ndarray, t: float, dt_ahead: float) -> tuple[np.ndarray, np.ndarray]:
        if self._reference is not None:
            pose, twist = self._reference(t + dt_ahead)
            return np.asarray(pose, float), np.asarray(twist, float)
        pose = ref[:3] + ref[3:] * dt_ahead  # constant-twist preview of the current reference
        return pose, ref[3:].copy()


class ReferenceSource(LeafSystem):
    """The pushed obstacle's reference (pose and world twist) from a TimedPath of obstacle poses.

    .. pydrake_system::

        name: ReferenceSource
        output_ports:
        - obstacle_ref_W  (x, y, theta, vx, vy, w)
    """

    def __init__(self, path):
        super().__init__()
        self._path = path
        self.DeclareVectorOutputPort("obstacle_ref_W", 6, self._calc)

    def _calc(self, context, out: BasicVector) -> None:
        pose, twist = self._path.sample(context.get_time())
        out.SetFromVector(np.concatenate([pose, twist]))
