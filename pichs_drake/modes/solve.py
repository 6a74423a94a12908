"""Gap-conditioned pushing modes (section II-B of the paper): which motion to ask of an obstacle
beside a frontier gap, where the robots touch it and with what forces.

A mode xi = (contacts, forces). For a body twist v the floor resists with Q_mu(v)
(mechanics.friction_wrench_B); robot forces q at the contacts, inside friction cones (mu_contact),
unilateral and each at most max_force, should balance it:

    J_F(xi; v) = min_forces  sum_j w_j |q_j + Q_mu(v)_j|            (weights w = 1, 1, 1.5)
    J_MF(xi)   = sum_k beta_k J_F(xi; v_k)   over the desired twist and its neighbours

Each robot's force is a non-negative combination of the two cone edges, with the sum of the two
coefficients at most max_force (a slightly conservative inner bound of |f| <= max_force). Both are
linear programs in Drake's MathematicalProgram (Clp).

Sparse selection: a mode uses the subset of the team it needs. Admissible contact sets C have at
most one contact per robot and at most n (the team size) contacts, pre-contact disks apart, and an
assignment of distinct robots that can travel to them (at most as many contacts in a free-space
component as the team has robots there: contacts.reach_groups). Among them the rule is
lexicographic (ModeConfig.fewest_robots):

    1. J_F* = the least desired-twist loss J_F(C; v) of any admissible set;
    2. c*   = the fewest contacts of an admissible set with J_F(C; v) <= J_F* + tol;
    3. C    = argmin J_MF(C) over the admissible sets of at most c* contacts with J_F(C; v) <= J_F* + tol

(tol = 1e-6 mu m g, Mode.feasible's). So a light box gets one robot (or two: one contact rarely
balances a turning or off-centre push), a heavy one as many as it needs to balance as well as the
whole team can, never fewer at the cost of balance; J_MF keeps its meaning and still chooses
where those robots push (the neighbours' robustness, for teams of three or more). Each stage is a
mixed-integer program solved exactly by branch and bound over its LP relaxation
(ModeProblem.select); `select_by_enumeration` is the brute-force reference.
"""
from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from pydrake.solvers import ClpSolver, MathematicalProgram, SolutionResult

from pichs_drake.errors import InfeasibleModeError
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Robot, Scene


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
    fewest_robots: bool = True  # [-] a mode uses the fewest robots that balance as well as the team can (false: all
    # that lower J_MF)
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

    @property
    def feasibility_tol(self) -> float:
        """How far above the least desired-twist loss a set still balances as well [N]: Mode.feasible's 1e-6 mu m g."""
        return 1e-6 * max(1.0, float(np.abs(self.Q[0]).max()))

    def desired_loss(self, L: np.ndarray) -> float:
        """J_F of the desired twist for the coefficients L (K, 2N): the weighted L1 residual of its wrench."""
        return float(self.w @ np.abs(self.G @ L[0] + self.Q[0]))

    def _program(self, n_select: int | None, overlaps=(), groups=(), desired_only: bool = False,
                 cap: float = math.inf) -> "_Program":
        """The LP (n_select None), or the LP relaxation of a selection MIP (z in [0, 1] by `zbox`,
        its bounds set per node) with the rows of `select` (`limits`: the first row, the number
        of contacts, can be changed), each constraint family in one block. `desired_only`: over the
        desired twist alone (stage 1); `cap`: the desired twist's J_F at most this (stage 2)."""
        N = len(self.p_B)
        K = 1 if desired_only else len(self.twists)
        prog = MathematicalProgram()
        lam = prog.NewContinuousVariables(K * 2 * N, "lam")
        s = prog.NewContinuousVariables(3 * K, "s")
        prog.AddLinearCost(np.kron(self.betas[:K], self.w), 0.0, s)
        # -s_k <= G lam_k + Q_k <= s_k for every twist k
        G = np.kron(np.eye(K), self.G)
        I3 = np.eye(3 * K)
        A = np.block([[G, -I3], [-G, -I3]])
        Q = self.Q[:K].ravel()
        residual = prog.AddLinearConstraint(A, np.full(6 * K, -np.inf), np.concatenate([-Q, Q]),
                                            np.concatenate([lam, s]))
        prog.AddBoundingBoxConstraint(np.zeros(K * 2 * N), np.full(K * 2 * N, np.inf), lam)
        if math.isfinite(cap):
            prog.AddLinearConstraint(self.w[None, :], [-np.inf], [cap], s[:3])
        S = np.kron(np.eye(K * N), np.ones((1, 2)))  # lam_i1 + lam_i2 for every (twist, candidate)
        if n_select is None:
            prog.AddLinearConstraint(S, np.full(K * N, -np.inf), np.full(K * N, self.f_max), lam)
            return _Program(prog, lam.reshape(K, 2 * N), None, residual, None, None, None)
        z = prog.NewContinuousVariables(N, "z")
        Z = np.kron(np.ones((K, 1)), self.f_max * np.eye(N))
        prog.AddLinearConstraint(np.hstack([S, -Z]), np.full(K * N, -np.inf), np.zeros(K * N),
                                 np.concatenate([lam, z]))
        rows, ub = [np.ones(N)], [float(n_select)]
        for i, j in overlaps:
            r = np.zeros(N)
            r[[i, j]] = 1.0
            rows.append(r)
            ub.append(1.0)
        for members, k in groups:
            r = np.zeros(N)
            r[list(members)] = 1.0
            rows.append(r)
            ub.append(float(k))
        limits = prog.AddLinearConstraint(np.array(rows), np.full(len(rows), -np.inf), np.array(ub), z)
        zbox = prog.AddBoundingBoxConstraint(np.zeros(N), np.ones(N), z)
        return _Program(prog, lam.reshape(K, 2 * N), z, residual, limits, np.array(ub), zbox)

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
            p = self._program(None)
            self._lp = (p.prog, p.lam, list(p.prog.bounding_box_constraints()), ClpSolver(), p.residual)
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

    def select(self, n_robots: int, overlaps: list[tuple[int, int]], groups=(), fewest: bool = True
               ) -> tuple[tuple[int, ...], float, np.ndarray]:
        """Exact sparse selection by the module's rule: (contacts, J_MF, coefficients (K, 2N)).

        Admissible: at most `n_robots` contacts, no clashing pair of `overlaps`, at most k of each
        group's members ((candidate indices, k) in `groups`). J_F* and c* come from searches over
        the desired twist alone: with one twist (teams of two) one search over all sizes, then a
        single contact within the tolerance (`single_losses`, closed form) or searches with at
        most c = 2, 3, ... contacts below its count; with more twists the least J_F of at most c
        contacts for c = 1 (closed form), 2, ... n, stopping at 0. Then (more twists only) the
        least J_MF with at most c* contacts within the tolerance of J_F*, from the best set found
        so far. `fewest` False: the least J_MF with at most n_robots contacts (one search). Each
        search is a best-first branch and bound over the MIP's LP relaxation (one Drake program,
        bounds changed per node), solved by Clp: Drake's own MixedIntegerBranchAndBound stops at a
        1 % gap that Python cannot change."""
        K = len(self.twists)
        if not fewest:
            return self._used(*self._branch_and_bound(self._program(n_robots, overlaps, groups), self.betas))
        singles = self.single_losses()  # (K, N)
        allowed = np.ones(len(self.p_B), bool)
        for members, k in groups:
            if k < 1:
                allowed[list(members)] = False

        def best_single(cap: float):  # c* = 1: the best single contact within cap, in closed form
            ok = allowed & (singles[0] <= cap)
            if not ok.any():
                return None
            i = int(np.flatnonzero(ok)[np.argmin((self.betas @ singles)[ok])])
            J, L = self.solve_fixed((i,))
            return (i,), J, L

        one = self._program(n_robots, overlaps, groups, desired_only=True)
        if K == 1:  # stage 1 as one search (so a 2-robot team's modes are those it had), then fewer contacts
            found = self._used(*self._branch_and_bound(one, self.betas[:1]))  # (contacts, J, L)
            if len(found[0]) == 1:
                return found
            cap = found[1] / self.betas[0] + self.feasibility_tol
            single = best_single(cap)
            return single if single is not None else self._fewer(one, found, cap, 2)
        # three robots or more: the least J_F of at most c contacts for c = 1, 2, ... (until it is 0)
        tol = self.feasibility_tol
        least = {1: float(np.min(np.where(allowed, singles[0], np.inf)))}
        sets = {}
        for c in range(2, n_robots + 1):
            if least[c - 1] <= tol:
                break
            one.limits.evaluator().UpdateUpperBound(np.concatenate([[float(c)], one.ub[1:]]))
            sets[c] = self._used(*self._branch_and_bound(one, self.betas[:1]))
            least[c] = sets[c][1] / self.betas[0]
        cap = min(least.values()) + tol
        c_best = min(c for c, J in least.items() if J <= cap)
        if c_best == 1:
            return best_single(cap)
        found = sets[c_best]
        J, L = self.solve_fixed(found[0])
        two = self._program(c_best, overlaps, groups, cap=cap)
        return self._used(*self._branch_and_bound(two, self.betas, (J, found[0], np.ravel(L))))

    def _fewer(self, one: "_Program", found, cap: float, c0: int):
        """The least-J_F set with the fewest contacts within `cap` (K = 1): `found` (stage 1's) or
        one of at most c contacts, c = c0, c0 + 1, ... below its count."""
        for c in range(c0, len(found[0])):
            one.limits.evaluator().UpdateUpperBound(np.concatenate([[float(c)], one.ub[1:]]))
            J, chosen, L = self._branch_and_bound(one, self.betas[:1])
            if J / self.betas[0] <= cap:
                return self._used(J, chosen, L)
        return found

    def _used(self, J: float, chosen: tuple[int, ...], L: np.ndarray) -> tuple[tuple[int, ...], float, np.ndarray]:
        """(contacts that push for some twist, J, L (K, 2N)) of a search's answer (J, chosen, L):
        a chosen contact without force is none."""
        L = np.asarray(L).reshape(-1, 2 * len(self.p_B))
        used = tuple(i for i in chosen if np.abs(L[:, 2 * i:2 * i + 2]).max() > 1e-9) or chosen[:1] or (0,)
        return used, J, L

    def single_losses(self) -> np.ndarray:
        """J_F of each candidate pushing alone, for every twist (K, N), in closed form: the least of
        a convex piecewise-linear function of the two cone coefficients over the triangle
        lam >= 0, lam_1 + lam_2 <= F is at a vertex of the triangle cut by the three lines where a
        residual component vanishes (the triangle's corners, each line with each side, each pair of
        lines), so evaluating all of them is exact (tested against the LP)."""
        F = self.f_max
        A = np.stack([self.G[:, 0::2], self.G[:, 1::2]], axis=-1).transpose(1, 0, 2)  # (N, 3, 2): rows a_j
        pts = [np.zeros(2), np.array([F, 0.0]), np.array([0.0, F])]
        cand = [np.broadcast_to(p, (len(self.Q), len(A), 2)) for p in pts]
        sides = [(np.array([1.0, 0.0]), 0.0), (np.array([0.0, 1.0]), 0.0), (np.array([1.0, 1.0]), F)]  # n . lam = b
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for j in range(3):
                a = A[:, j, :]  # (N, 2)
                q = self.Q[:, j][:, None]  # (K, 1): a . lam = -q on the line
                for nrm, b in sides:  # solve [a; nrm] lam = [-q; b]
                    det = a[:, 0] * nrm[1] - a[:, 1] * nrm[0]
                    x = (-q * nrm[1] - b * a[:, 1]) / det
                    y = (a[:, 0] * b + q * nrm[0]) / det
                    cand.append(np.stack([x, y], axis=-1))
                for k in range(j + 1, 3):
                    c, r = A[:, k, :], self.Q[:, k][:, None]
                    det = a[:, 0] * c[:, 1] - a[:, 1] * c[:, 0]
                    x = (-q * c[:, 1] + r * a[:, 1]) / det
                    y = (-a[:, 0] * r + c[:, 0] * q) / det
                    cand.append(np.stack([x, y], axis=-1))
            P = np.stack(cand, axis=2)  # (K, N, P, 2)
            eps = 1e-9 * max(1.0, F)
            inside = np.isfinite(P).all(-1) & (P >= -eps).all(-1) & (P.sum(-1) <= F + eps)
        P = np.where(inside[..., None], P, 0.0)
        res = np.einsum("njc,knpc->knpj", A, P) + self.Q[:, None, None, :]
        loss = np.abs(res) @ self.w
        return np.where(inside, loss, np.inf).min(axis=2)

    def _bb_tol(self, betas) -> float:
        """The branch and bound's optimality tolerance: 1e-9 of the friction scale times the weights."""
        return 1e-9 * max(1.0, float(np.abs(self.Q).max())) * float(np.sum(betas))

    def _branch_and_bound(self, p: "_Program", betas, incumbent=None) -> tuple[float, tuple[int, ...], np.ndarray]:
        """(cost, chosen, lam's values) of the MIP of program `p` with binary z, best first; only a
        cost below `incumbent`'s (cost, chosen, lam's values) counts (chosen may be (): a bound
        alone), which is returned when nothing beats it. Raises InfeasibleModeError when there is
        no integral point and no incumbent, RuntimeError when Clp stops on a node without an answer
        (the caller enumerates)."""
        solver = ClpSolver()
        tol = self._bb_tol(betas)
        best = incumbent or (math.inf, (), None)
        N = len(p.z)
        heap = [(-math.inf, 0, np.zeros(N), np.ones(N))]
        count = 1
        while heap:
            bound, _, lo, hi = heapq.heappop(heap)
            if bound >= best[0] - tol:
                continue
            p.zbox.evaluator().set_bounds(lo, hi)
            res = solver.Solve(p.prog)
            if not res.is_success():
                if res.get_solution_result() == SolutionResult.kInfeasibleConstraints:
                    continue
                raise RuntimeError(f"relaxation failed: {res.get_solution_result()}")
            cost = float(res.get_optimal_cost())
            if cost >= best[0] - tol:
                continue
            zv = np.asarray(res.GetSolution(p.z))
            frac = np.abs(zv - np.round(zv))
            if frac.max() < 1e-7:
                chosen = tuple(int(i) for i in np.nonzero(zv > 0.5)[0])
                best = (cost, chosen, np.ravel(res.GetSolution(p.lam)))
                continue
            i = int(np.argmax(frac))
            for val in (1.0, 0.0) if zv[i] >= 0.5 else (0.0, 1.0):
                lo2, hi2 = lo.copy(), hi.copy()
                lo2[i] = hi2[i] = val
                heapq.heappush(heap, (cost, count, lo2, hi2))
                count += 1
        if not math.isfinite(best[0]):
            raise InfeasibleModeError("contact selection found no solution")
        return best


class _Program(NamedTuple):
    """A ModeProblem's program and handles on what a solve changes: the force coefficients lam
    (K, 2N), the selection variables z, the residual rows (their bounds hold Q_mu), the selection
    rows `limits` with their upper bounds `ub` (the first: the number of contacts), z's box."""

    prog: MathematicalProgram
    lam: np.ndarray
    z: np.ndarray | None
    residual: object
    limits: object
    ub: np.ndarray | None
    zbox: object


def select_by_enumeration(problem: ModeProblem, n_robots: int, overlaps: list[tuple[int, int]], groups=(),
                          fewest: bool = True) -> tuple[tuple[int, ...], float]:
    """Brute-force reference of ModeProblem.select's rule: every admissible subset (at most
    n_robots candidates, no clashing pair, within every group's count), one LP each; (contacts, J_MF)."""
    bad = set(overlaps)
    rows = []  # (J_F of the desired twist, J_MF, subset)
    N = len(problem.p_B)
    for size in range(1, n_robots + 1):
        for sub in itertools.combinations(range(N), size):
            if any((i, j) in bad for i, j in itertools.combinations(sub, 2)):
                continue
            if any(len(set(sub) & set(members)) > k for members, k in groups):
                continue
            J, L = problem.solve_fixed(sub)
            rows.append((problem.desired_loss(L), J, sub))
    if not rows:
        raise InfeasibleModeError("contact selection found no solution")
    if fewest:
        cap = min(r[0] for r in rows) + problem.feasibility_tol
        size = min(len(r[2]) for r in rows if r[0] <= cap)
        rows = [r for r in rows if r[0] <= cap and len(r[2]) <= size]
    J, sub = min((r[1], r[2]) for r in rows)
    return sub, J


def betas_for(cfg: ModeConfig, n_robots: int) -> tuple[list[float], int]:
    """The J_MF weights (desired twist first, then neighbours) and the neighbour count for a team of `n_robots`."""
    w = cfg.neighbour_weight_2_robots if n_robots <= 2 else cfg.neighbour_weight_3_plus
    if w <= 0:
        return [cfg.direction_weight], 0
    return [cfg.direction_weight] + [w] * cfg.neighbour_count, cfg.neighbour_count


def team_of(scene: Scene, n_robots: int | None = None, team: Sequence[str] | None = None) -> tuple[Robot, ...]:
    """The robots a mode may use: those named in `team`, else the first `n_robots` of the scene
    (all of them by default). Raises InfeasibleModeError for an empty team."""
    robots = tuple(scene.robot(n) for n in team) if team is not None else \
        scene.robots if n_robots is None else scene.robots[:n_robots]
    if not robots:
        raise InfeasibleModeError("a mode needs at least one robot")
    return robots


def solve_mode(scene: Scene, obstacle: Obstacle, v_B: np.ndarray, cfg: ModeConfig | None = None,
               n_robots: int | None = None, exact: bool = True, team: Sequence[str] | None = None) -> Mode:
    """The best pushing mode for `obstacle` moving with body twist v_B, with the scene's robots
    (`team_of`: all, the first `n_robots`, or those named in `team`): the contacts of the module's
    selection rule, at most one per robot, as few robots as suffice. The candidates are the
    reachable useful ones (the `solver_candidates` of lowest single-contact loss when there are
    more); the choice is exact over them (`exact=False`: by enumeration)."""
    cfg = cfg or ModeConfig()
    t0 = time.perf_counter()
    robots = team_of(scene, n_robots, team)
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
    kept = ct.Candidates(cand.p_B[idx], cand.n_B[idx])
    overlaps = ct.overlapping_pairs(ct.precontact_centres_W(obstacle, kept, r_rob, cfg.standoff_m), r_rob)
    groups = ct.reach_groups(scene, obstacle, kept, [r.name for r in robots], r_rob, cfg.standoff_m)
    rule = (len(robots), overlaps, groups, cfg.fewest_robots)
    chosen = None
    if exact:
        try:
            chosen, J_MF, L = prob.select(*rule)
        except RuntimeError:  # Clp can stop on a degenerate node ("unknown result"): enumerate instead
            pass
    if chosen is None:
        chosen, J_MF = select_by_enumeration(prob, *rule)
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
