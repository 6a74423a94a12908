"""Gap-conditioned pushing modes (section II-B of the paper): which motion to ask of an obstacle
beside a frontier gap, where the robots touch it and with what forces.

A mode xi = (contacts, forces). For a body twist v the floor resists with Q_mu(v)
(mechanics.friction_wrench_B); robot forces q at the contacts, inside friction cones (mu_contact),
unilateral and each at most max_force, should balance it:

    J_F(xi; v) = min_forces  sum_j w_j |q_j + Q_mu(v)_j|            (weights w = 1, 1, 1.5)
    J_MF(xi)   = sum_k beta_k J_F(xi; v_k)   over the desired twist and its neighbours

Each robot's force is a non-negative combination of the two cone edges, with the sum of the two
coefficients at most max_force (a slightly conservative inner bound of |f| <= max_force). Both are
linear programs in Drake's MathematicalProgram (Clp). Sparse selection (at most one contact per
robot, robots' pre-contact disks apart) is a mixed-integer program, solved exactly by branch and
bound over its LP relaxation (ModeProblem.select); `select_by_enumeration` is the brute-force
reference.
"""
from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import ClpSolver, MathematicalProgram, SolutionResult

from pichs_drake.errors import InfeasibleModeError
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene


@dataclass
class ModeConfig:
    """Pushing-mode parameters (controllers/modes.yaml); defaults from the authors' configuration."""

    residual_weights: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.5])  # [-] fx, fy, tau in J_F
    direction_weight: float = 10.0  # [-] beta of the desired twist in J_MF
    neighbour_weight_2_robots: float = 0.0  # [-] beta of each neighbour with 2 robots (desired only)
    neighbour_weight_3_plus: float = 1.0  # [-] beta of each neighbour with 3 or more robots
    neighbour_count: int = 5  # [-] neighbouring twists in J_MF
    neighbour_angle_deg: float = 20.0  # [deg] how far the neighbours turn the desired direction
    spacing_m: float = 0.1  # [m] contact candidates along the boundary
    max_candidates: int = 100  # [-] on one obstacle
    solver_candidates: int = 16  # [-] candidates given to the exact selection (best single-contact first)
    standoff_m: float = 0.03  # [m] robot pre-contact gap
    push_speed_mps: float = 0.3  # [m/s] speed of the intents
    intent_rotation_radps: float = 0.25  # [rad/s] rotation of the turning intents
    keep_best: int = 3  # [-] (twist, mode) pairs kept per obstacle and gap


@dataclass(frozen=True)
class Mode:
    """A pushing mode for one obstacle and twist: chosen candidate indices, their points, inward
    normals and the forces the robots apply (body frame), and its losses."""

    obstacle: str
    twist_B: tuple[float, float, float]
    contacts: tuple[int, ...]
    points_B: np.ndarray
    normals_B: np.ndarray
    forces_B: np.ndarray  # (c, 2) for the desired twist
    J_F: float
    J_MF: float
    friction_B: np.ndarray  # Q_mu(v) for the desired twist
    solve_ms: float = 0.0

    @property
    def feasible(self) -> bool:
        """The forces balance the friction to solver tolerance (relative to mu m g)."""
        return self.J_F <= 1e-6 * max(1.0, float(np.abs(self.friction_B).max()))


def neighbour_twists(v_B: np.ndarray, count: int, angle_deg: float) -> list[np.ndarray]:
    """Neighbours of a twist: its translation turned by +-angle, +-angle/2, and rotation rate
    perturbed by +-(angle in rad) x speed / 1 m for the half-angle ones (count of them, cycling)."""
    vx, vy, w = v_B
    a = math.radians(angle_deg)
    speed = math.hypot(vx, vy)
    pattern = [(a, 0.0), (-a, 0.0), (0.5 * a, 0.5 * a * speed), (-0.5 * a, -0.5 * a * speed), (0.0, a * speed)]
    out = []
    for k in range(count):
        turn, dw = pattern[k % len(pattern)]
        turn *= 1 + k // len(pattern)
        out.append(np.array([*geo.rotate((vx, vy), turn), w + dw]))
    return out


class ModeProblem:
    """One obstacle, its candidates (reachable and useful) and a set of twists: the LP and MIP.

    Candidate forces: lam[k, i, 0:2] >= 0 on cone edges e_i1, e_i2; wrench G_i lam; per robot
    lam_i1 + lam_i2 <= F_max (times z_i in the MIP)."""

    def __init__(self, patch: mech.FrictionPatch, p_B: np.ndarray, n_B: np.ndarray, twists: list[np.ndarray],
                 betas: list[float], mu_contact: float, f_max: float, residual_weights=(1.0, 1.0, 1.5)):
        self.p_B, self.n_B = np.asarray(p_B, float), np.asarray(n_B, float)
        self.twists = [np.asarray(v, float) for v in twists]
        self.betas = np.asarray(betas, float)
        self.f_max = float(f_max)
        self.w = np.asarray(residual_weights, float)
        self.Q = np.array([mech.friction_wrench_B(patch, v) for v in self.twists])  # (K, 3)
        a = math.atan(mu_contact)
        edges = []
        for s in (1.0, -1.0):
            c, sn = math.cos(s * a), math.sin(s * a)
            edges.append(np.column_stack([c * self.n_B[:, 0] - sn * self.n_B[:, 1],
                                          sn * self.n_B[:, 0] + c * self.n_B[:, 1]]))
        self.E = np.stack(edges, axis=1)  # (N, 2 edges, 2)
        # G[:, 2i + e] = wrench of a unit force along edge e at candidate i
        N = len(self.p_B)
        self.G = np.zeros((3, 2 * N))
        for e in range(2):
            self.G[:, e::2] = mech.contact_wrench_B(self.p_B, self.E[:, e]).T
        self._lp = None
        self._lp_subset: tuple[int, ...] | None = None
        self.all_contacts = tuple(range(N))

    def forces(self, lam: np.ndarray) -> np.ndarray:
        """(N, 2) contact forces from cone coefficients (2N,)."""
        L = lam.reshape(-1, 2)
        return L[:, 0:1] * self.E[:, 0] + L[:, 1:2] * self.E[:, 1]

    def _program(self, n_select: int | None, overlaps: list[tuple[int, int]]):
        """The LP (n_select None), or the LP relaxation of the selection MIP (z in [0, 1], bounds
        set by the caller), each constraint family in one block."""
        N, K = len(self.p_B), len(self.twists)
        prog = MathematicalProgram()
        lam = prog.NewContinuousVariables(K * 2 * N, "lam")
        s = prog.NewContinuousVariables(3 * K, "s")
        prog.AddLinearCost(np.kron(self.betas, self.w), 0.0, s)
        # -s_k <= G lam_k + Q_k <= s_k for every twist k
        G = np.kron(np.eye(K), self.G)
        I3 = np.eye(3 * K)
        A = np.block([[G, -I3], [-G, -I3]])
        Q = self.Q.ravel()
        self._residual = prog.AddLinearConstraint(A, np.full(6 * K, -np.inf), np.concatenate([-Q, Q]),
                                                  np.concatenate([lam, s]))
        prog.AddBoundingBoxConstraint(np.zeros(K * 2 * N), np.full(K * 2 * N, np.inf), lam)
        S = np.kron(np.eye(K * N), np.ones((1, 2)))  # lam_i1 + lam_i2 for every (twist, candidate)
        if n_select is None:
            prog.AddLinearConstraint(S, np.full(K * N, -np.inf), np.full(K * N, self.f_max), lam)
            return prog, lam.reshape(K, 2 * N), None
        z = prog.NewContinuousVariables(N, "z")
        Z = np.kron(np.ones((K, 1)), self.f_max * np.eye(N))
        prog.AddLinearConstraint(np.hstack([S, -Z]), np.full(K * N, -np.inf), np.zeros(K * N),
                                 np.concatenate([lam, z]))
        rows = [np.ones(N)]
        for i, j in overlaps:
            r = np.zeros(N)
            r[[i, j]] = 1.0
            rows.append(r)
        ub = np.array([float(n_select)] + [1.0] * len(overlaps))
        prog.AddLinearConstraint(np.array(rows), np.full(len(rows), -np.inf), ub, z)
        return prog, lam.reshape(K, 2 * N), z

    def set_twists(self, twists: list[np.ndarray], patch: mech.FrictionPatch) -> None:
        """New twists (same count) for the reused LP: only the friction wrenches change."""
        assert len(twists) == len(self.twists)
        self.twists = [np.asarray(v, float) for v in twists]
        self.Q = np.array([mech.friction_wrench_B(patch, v) for v in self.twists])
        if self._lp is not None:
            Q = self.Q.ravel()
            self._lp[4].evaluator().UpdateUpperBound(np.concatenate([-Q, Q]))

    def solve_fixed(self, subset: tuple[int, ...]) -> tuple[float, np.ndarray]:
        """J_MF and the cone coefficients (K, 2N) with only `subset` allowed to push (an LP).

        One program is built on first use and reused: only the force bounds change."""
        if self._lp is None:
            prog, lam, _ = self._program(None, [])
            boxes = [b for b in prog.bounding_box_constraints()]
            self._lp = (prog, lam, boxes, ClpSolver(), self._residual)
        prog, lam, boxes, solver, _ = self._lp
        if subset != self._lp_subset:
            ub1 = np.zeros(2 * len(self.p_B))
            for i in subset:
                ub1[2 * i:2 * i + 2] = np.inf
            ub = np.tile(ub1, len(self.twists))
            for bx in boxes:
                bx.evaluator().set_bounds(np.zeros(len(ub)), ub)
            self._lp_subset = subset
        res = solver.Solve(prog)
        if not res.is_success():
            raise InfeasibleModeError(f"contact LP failed: {res.get_solution_result()}")
        return float(res.get_optimal_cost()), res.GetSolution(lam)

    def select(self, n_robots: int, overlaps: list[tuple[int, int]]) -> tuple[tuple[int, ...], float, np.ndarray]:
        """Exact sparse selection: (contacts, J_MF, coefficients).

        Best-first branch and bound over the selection MIP's LP relaxation (z in [0, 1]), one Drake
        program reused with only z's bounds changing, solved by Clp. Drake's own
        MixedIntegerBranchAndBound stops at a 1 % gap that Python cannot change; this one stops when
        no open node can beat the incumbent by more than 1e-9 (relative to the friction scale)."""
        prog, lam, z = self._program(n_robots, overlaps)
        zbox = prog.AddBoundingBoxConstraint(np.zeros(len(z)), np.ones(len(z)), z)
        solver = ClpSolver()
        tol = 1e-9 * max(1.0, float(np.abs(self.Q).max())) * float(self.betas.sum())
        best = (math.inf, (), None)
        N = len(z)
        heap = [(0.0, 0, np.zeros(N), np.ones(N))]
        count = 1
        while heap:
            bound, _, lo, hi = heapq.heappop(heap)
            if bound >= best[0] - tol:
                continue
            zbox.evaluator().set_bounds(lo, hi)
            res = solver.Solve(prog)
            if not res.is_success():
                if res.get_solution_result() == SolutionResult.kInfeasibleConstraints:
                    continue
                raise RuntimeError(f"relaxation failed: {res.get_solution_result()}")
            cost = float(res.get_optimal_cost())
            if cost >= best[0] - tol:
                continue
            zv = np.asarray(res.GetSolution(z))
            frac = np.abs(zv - np.round(zv))
            if frac.max() < 1e-7:
                chosen = tuple(int(i) for i in np.nonzero(zv > 0.5)[0])
                best = (cost, chosen, np.asarray(res.GetSolution(lam)))
                continue
            i = int(np.argmax(frac))
            for val in (1.0, 0.0) if zv[i] >= 0.5 else (0.0, 1.0):
                lo2, hi2 = lo.copy(), hi.copy()
                lo2[i] = hi2[i] = val
                heapq.heappush(heap, (cost, count, lo2, hi2))
                count += 1
        if best[2] is None:
            raise InfeasibleModeError("contact selection found no solution")
        J, chosen, L = best
        L = L.reshape(len(self.twists), -1)
        used = tuple(i for i in chosen if np.abs(L[:, 2 * i:2 * i + 2]).max() > 1e-9) or chosen[:1] or (0,)
        return used, J, L


def select_by_enumeration(problem: ModeProblem, n_robots: int, overlaps: list[tuple[int, int]]
                          ) -> tuple[tuple[int, ...], float]:
    """Brute-force reference: every admissible subset of at most n_robots candidates, one LP each."""
    bad = set(overlaps)
    best, best_J = (), math.inf
    N = len(problem.p_B)
    for size in range(1, n_robots + 1):
        for sub in itertools.combinations(range(N), size):
            if any((i, j) in bad for i, j in itertools.combinations(sub, 2)):
                continue
            J, _ = problem.solve_fixed(sub)
            if J < best_J - 1e-12:
                best, best_J = sub, J
    return best, best_J


def betas_for(cfg: ModeConfig, n_robots: int) -> tuple[list[float], int]:
    """The J_MF weights (desired twist first, then neighbours) and the neighbour count for a team of `n_robots`."""
    w = cfg.neighbour_weight_2_robots if n_robots <= 2 else cfg.neighbour_weight_3_plus
    if w <= 0:
        return [cfg.direction_weight], 0
    return [cfg.direction_weight] + [w] * cfg.neighbour_count, cfg.neighbour_count


def solve_mode(scene: Scene, obstacle: Obstacle, v_B: np.ndarray, cfg: ModeConfig | None = None,
               n_robots: int | None = None, exact: bool = True) -> Mode:
    """The best pushing mode for `obstacle` moving with body twist v_B, with the scene's robots."""
    cfg = cfg or ModeConfig()
    t0 = time.perf_counter()
    robots = scene.robots if n_robots is None else scene.robots[:n_robots]
    r_rob = max(r.radius for r in robots)
    f_max = min(r.max_force for r in robots)
    patch = mech.cached_patch(obstacle, scene.physics.mu_ground, scene.physics.gravity)
    cand = ct.boundary_candidates(obstacle, cfg.spacing_m, cfg.max_candidates)
    ok = ct.reachable_mask(scene, obstacle, cand, r_rob, cfg.standoff_m) & ct.useful_mask(cand, v_B)
    idx = np.nonzero(ok)[0]
    if not len(idx):
        raise InfeasibleModeError(f"no reachable contact on {obstacle.name} can push for twist {list(v_B)}")
    betas, n_nb = betas_for(cfg, len(robots))
    twists = [np.asarray(v_B, float)] + neighbour_twists(np.asarray(v_B, float), n_nb, cfg.neighbour_angle_deg)
    # keep the candidates whose single-contact loss is lowest (exact over the kept ones)
    full = ModeProblem(patch, cand.p_B[idx], cand.n_B[idx], twists[:1], betas[:1], scene.physics.mu_contact,
                       f_max, cfg.residual_weights)
    if len(idx) > cfg.solver_candidates:
        singles = np.array([full.solve_fixed((i,))[0] for i in range(len(idx))])
        idx = idx[np.argsort(singles, kind="stable")[:cfg.solver_candidates]]
    prob = ModeProblem(patch, cand.p_B[idx], cand.n_B[idx], twists, betas, scene.physics.mu_contact, f_max,
                       cfg.residual_weights)
    c_W = ct.precontact_centres_W(obstacle, ct.Candidates(cand.p_B[idx], cand.n_B[idx]), r_rob, cfg.standoff_m)
    overlaps = ct.overlapping_pairs(c_W, r_rob)
    if exact:
        try:
            chosen, J_MF, L = prob.select(len(robots), overlaps)
        except RuntimeError:  # Clp can stop on a degenerate node ("unknown result"): enumerate instead
            chosen, J_MF = select_by_enumeration(prob, len(robots), overlaps)
            J_MF, L = prob.solve_fixed(chosen)
    else:
        chosen, J_MF = select_by_enumeration(prob, len(robots), overlaps)
        J_MF, L = prob.solve_fixed(chosen)
    return mode_from_solution(obstacle, prob, idx, chosen, J_MF, L, 1e3 * (time.perf_counter() - t0))


def mode_from_solution(obstacle: Obstacle, prob: ModeProblem, idx: np.ndarray, chosen: tuple[int, ...],
                       J_MF: float, L: np.ndarray, solve_ms: float) -> Mode:
    """The Mode of a solved problem: `chosen` contacts (indices into `prob`; `idx` maps them to the
    obstacle's boundary candidates) with the coefficients L (twists x 2N), J_MF its loss."""
    sel = list(chosen)
    lam = np.zeros(2 * len(prob.p_B))
    cols = np.ravel([[2 * i, 2 * i + 1] for i in sel])
    lam[cols] = L[0][cols]
    q = prob.G @ lam  # the chosen contacts' wrench for the desired twist
    J_F = float(np.dot(prob.w, np.abs(q + prob.Q[0])))
    return Mode(obstacle=obstacle.name, twist_B=tuple(prob.twists[0].tolist()),
                contacts=tuple(int(idx[i]) for i in sel), points_B=prob.p_B[sel],
                normals_B=prob.n_B[sel], forces_B=prob.forces(lam)[sel], J_F=J_F, J_MF=max(0.0, float(J_MF)),
                friction_B=prob.Q[0], solve_ms=solve_ms)
