"""The online push controller: a model-predictive QP over the quasi-static pushing model.

Model (body frame of the pushed obstacle, linearised about its observed heading):
* the obstacle's twist is a non-negative combination of the *motion-cone* generators of the active
  contacts: for each contact's two friction-cone edges e, the twist the ellipsoidal limit surface
  gives for the wrench of e (mechanics.limit_surface_twist_B). Any twist in that cone can be pushed
  quasi-statically with the robots' forces inside their friction cones; the force budget itself was
  certified when the mode was chosen (Part 3);
* pose x_{k+1} = x_k + B(theta) nu_k dt;
* each contact point's speed is at most the robot's max_speed (box bound per axis).
Cost: sum_k |x_k - x_ref,k|_Q^2 + |nu_k - nu_ref,k|_R^2 over the horizon, solved with OSQP through
Drake's MathematicalProgram. The robots then move with their contact points (feed-forward from the
first twist) plus feedback that keeps them on the contact: along the normal toward a point
`press_m` inside the face, tangentially toward the contact point.

Measured (tests/test_push_mpc.py): a straight 1.2 m reference is tracked within 3 cm by one robot;
two robots recover from a 0.6 m/s, 0.9 rad/s kick to within 2 cm. Known limitation: contacts are
held (sticking) and the model is linearised per solve, so a curved reference (radius 2.5 m, 1.5 m
long) lags about 20 cm laterally even with two robots; sliding-contact modes are not modelled yet.
The QP is rebuilt every period (about 1-2 ms); EvalSim will need the program reused.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.systems.framework import BasicVector, LeafSystem

from pichs_drake import mechanics as mech
from pichs_drake.scene import Obstacle, Scene


@dataclass
class PushMpcConfig:
    """controllers/push_mpc.yaml"""

    period_s: float = 0.05  # [s] control period (20 Hz)
    horizon: int = 15  # [-] prediction steps
    step_s: float = 0.1  # [s] prediction step (the horizon looks horizon x step_s ahead)
    q_position: float = 100.0  # [1/m^2] weight of position error
    q_heading: float = 20.0  # [1/rad^2] weight of heading error
    r_twist: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.2])  # [-] weights of twist deviation
    press_m: float = 0.005  # [m] how far inside the face the robot aims (keeps contact)
    k_normal_per_s: float = 4.0  # [1/s] contact-keeping gain along the normal
    k_tangent_per_s: float = 3.0  # [1/s] gain toward the contact point along the face
    max_speed_mps: float = 0.5  # [m/s] robot speed limit (also capped by the station)
    approach_speed_mps: float = 0.1  # [m/s] closing speed before contact (no bumping)
    contact_band_m: float = 0.01  # [m] within this of its contact target a robot is in contact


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


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


class PushController(LeafSystem):
    """Pushes one obstacle along a reference with the robots of a mode.

    Parameters (in the Context, so one diagram serves every rollout): obstacle index, and per robot
    an active flag, its contact point p_B and inward normal n_B on the obstacle (body frame), and
    the motion-cone generators (3 x 2 per robot). Set them with `set_mode`.

    .. pydrake_system::

        name: PushController
        input_ports:
        - obstacle_poses_W   (3 per obstacle)
        - robot_poses_W      (3 per robot)
        - obstacle_ref_W     (x, y, theta, vx, vy, w of the pushed obstacle now; see ReferenceSource)
        output_ports:
        - robot_cmd_W        (3 per robot; zero for robots not in the mode)

    State: the last command (discrete, updated every period_s; a zero-order hold between).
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
        # [obstacle index, (active, px, py, nx, ny, 6 generators) per robot]
        self._np = 1 + n * 11
        self._param = self.DeclareNumericParameter(BasicVector(np.zeros(self._np)))
        self._state = self.DeclareDiscreteState(3 * n)
        self.DeclarePeriodicDiscreteUpdateEvent(self.cfg.period_s, 0.0, self._update)
        self.DeclareStateOutputPort("robot_cmd_W", self._state)
        self._solver = OsqpSolver()
        self._local = threading.local()  # per-thread reusable QPs (rollouts run in parallel threads)
        self._options = SolverOptions()
        self._options.SetOption(OsqpSolver().solver_id(), "verbose", 0)
        self._options.SetOption(OsqpSolver().solver_id(), "polishing", 0)  # (it prints when it skips)

    # ------------------------------------------------------------------------------------------

    def set_mode(self, context, obstacle: Obstacle, contacts: dict[str, tuple[np.ndarray, np.ndarray]]) -> None:
        """Push `obstacle` with robots {name: (p_B, n_B)} (body-frame contact and inward normal)."""
        patch = mech.cached_patch(obstacle, self._scene.physics.mu_ground, self._scene.physics.gravity)
        vec = np.zeros(self._np)
        vec[0] = [o.name for o in self._scene.obstacles].index(obstacle.name)
        for i, r in enumerate(self._scene.robots):
            if r.name in contacts:
                p, nrm = (np.asarray(x, float) for x in contacts[r.name])
                G = motion_cone(patch, p[None], nrm[None], self._scene.physics.mu_contact)
                vec[1 + 11 * i:1 + 11 * (i + 1)] = np.concatenate([[1.0], p, nrm, G.T.ravel()])
        self.GetMyMutableContextFromRoot(context).get_mutable_numeric_parameter(0).SetFromVector(vec)

    def _unpack(self, context):
        vec = context.get_numeric_parameter(0).get_value()
        j = int(round(vec[0]))
        robots = []
        for i in range(self._n_rob):
            blk = vec[1 + 11 * i:1 + 11 * (i + 1)]
            if blk[0] > 0.5:
                robots.append((i, blk[1:3], blk[3:5], blk[5:11].reshape(2, 3).T))
        return j, robots

    # ------------------------------------------------------------------------------------------

    def _update(self, context, discrete_state) -> None:
        j, robots = self._unpack(context)
        cmd = np.zeros((self._n_rob, 3))
        if robots:
            x = self._obs.Eval(context)[3 * j:3 * j + 3]
            q = self._rob.Eval(context).reshape(-1, 3)
            ref = self._ref.Eval(context)
            nu = self.solve(x, ref, [g for _, _, _, g in robots], [p for _, p, _, _ in robots],
                            t=context.get_time())
            th = x[2]
            R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
            for i, p_B, n_B, _ in robots:
                v_c = R @ np.array([nu[0] - nu[2] * p_B[1], nu[1] + nu[2] * p_B[0]])  # contact point velocity
                p_W = x[:2] + R @ p_B
                n_W = R @ n_B
                target = p_W - n_W * (self._radii[i] - self.cfg.press_m)  # robot centre just pressing in
                e = target - q[i, :2]
                e_n = float(e @ n_W)
                e_t = e - e_n * n_W
                if e_n > self.cfg.contact_band_m:  # not touching yet: close in gently, no feed-forward
                    u = min(self.cfg.approach_speed_mps, self.cfg.k_normal_per_s * e_n) * n_W \
                        + self.cfg.k_tangent_per_s * e_t + float(v_c @ n_W) * n_W * (v_c @ n_W < 0)
                else:
                    u = v_c + self.cfg.k_normal_per_s * e_n * n_W + self.cfg.k_tangent_per_s * e_t
                sp = float(np.linalg.norm(u))
                if sp > self.cfg.max_speed_mps:
                    u *= self.cfg.max_speed_mps / sp
                cmd[i, :2] = u
        discrete_state.get_mutable_vector().SetFromVector(cmd.ravel())

    def solve(self, x: np.ndarray, ref: np.ndarray, gens: list[np.ndarray], points: list[np.ndarray],
              t: float = 0.0) -> np.ndarray:
        """First twist (body frame) of the horizon's QP, from pose x and reference (pose, twist).

        Decision variables: motion-cone coefficients mu_k >= 0 for k < H. With L the lower-triangular
        ones (H x H): pose errors e = e0 + kron(L, B G dt) mu, twists kron(I, G) mu."""
        cfg = self.cfg
        H, dt = cfg.horizon, cfg.step_s
        G = np.hstack(gens)  # (3, m)
        m = G.shape[1]
        th = x[2]
        B = np.eye(3)
        B[:2, :2] = [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
        e0 = np.empty(3 * H)
        nu_ref = np.empty(3 * H)
        for k in range(1, H + 1):
            r_pose, r_twist = self._preview(ref, t, k * dt)
            e = x - r_pose
            e[2] = _wrap(e[2])
            e0[3 * (k - 1):3 * k] = e
            nu_ref[3 * (k - 1):3 * k] = mech.twist_to_body(r_twist, th)
        TtR, HT, A = self._mode_terms(G, points)
        S = np.kron(np.tril(np.ones((H, H))), B @ G * dt)  # depends on the heading: every solve
        q = np.tile([cfg.q_position, cfg.q_position, cfg.q_heading], H)
        Hm = 2 * (S.T * q) @ S + HT
        gv = 2 * (S.T * q) @ e0 - 2 * TtR @ nu_ref
        prog, mu, cost, lim = self._program(H * m, A.shape[0])
        cost.evaluator().UpdateCoefficients(Hm, gv)
        bound = np.full(A.shape[0], cfg.max_speed_mps)
        lim.evaluator().UpdateCoefficients(A, -bound, bound)
        res = self._solver.Solve(prog, None, self._options)
        if not res.is_success():
            return np.zeros(3)
        return G @ res.GetSolution(mu)[:m]

    def _mode_terms(self, G: np.ndarray, points: list[np.ndarray]):
        """The parts of the QP fixed by the mode (generators and contact points), cached per
        thread: the twist-tracking weights T'R, their Hessian (+ regularisation), speed rows A."""
        cache = getattr(self._local, "terms", None)
        if cache is None:
            cache = self._local.terms = {}
        key = (G.tobytes(), b"".join(np.asarray(p, float).tobytes() for p in points))
        if key not in cache:
            H = self.cfg.horizon
            T = np.kron(np.eye(H), G)
            TtR = T.T * np.tile(np.asarray(self.cfg.r_twist, float), H)
            HT = 2 * TtR @ T + 1e-6 * np.eye(T.shape[1])
            C = np.vstack([np.array([[1.0, 0.0, -p[1]], [0.0, 1.0, p[0]]]) @ G for p in points])
            if len(cache) > 64:
                cache.clear()
            cache[key] = (TtR, HT, np.kron(np.eye(H), C))
        return cache[key]

    def _program(self, n: int, n_rows: int):
        """One QP per (size, rows) and thread, reused: only its coefficients change."""
        cache = getattr(self._local, "programs", None)
        if cache is None:
            cache = self._local.programs = {}
        key = (n, n_rows)
        if key not in cache:
            prog = MathematicalProgram()
            mu = prog.NewContinuousVariables(n, "mu")
            prog.AddBoundingBoxConstraint(0.0, np.inf, mu)
            cost = prog.AddQuadraticCost(np.eye(n), np.zeros(n), mu, is_convex=True)
            lim = prog.AddLinearConstraint(np.zeros((n_rows, n)), -np.ones(n_rows), np.ones(n_rows), mu)
            cache[key] = (prog, mu, cost, lim)
        return cache[key]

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
