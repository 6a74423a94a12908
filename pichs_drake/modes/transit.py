"""Collision-free robot transit to pre-contact poses (the first step of every push).

A robot of radius r plans on a grid (5 cm by default) of the room: a cell is free when a disk of
radius r + margin at its centre touches no obstacle, no wall and no other robot (exact clearances,
compiled kernel). Dijkstra over the 8-connected free cells, then the path is pulled taut by
shortcuts checked exactly along the segment. An unreachable goal raises UnreachableError before
anything is simulated.
"""
from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from pichs_drake.errors import UnreachableError
from pichs_drake.scene import geometry as geo
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.batch import disks_free, scene_arrays
from pichs_drake.scene.model import Scene


@dataclass
class TransitConfig:
    """Transit planning (controllers/transit.yaml)."""

    cell_m: float = 0.05  # [m] planning grid
    margin_m: float = 0.02  # [m] extra clearance around the robot disk (less than the 3 cm pre-contact standoff)
    tight_margin_m: float = 0.01  # [m] ... and a robot with no way at margin_m (its pre-contact pose, or the way
    # to it, squeezed by a body that moved a centimetre) takes one at this clearance (>= margin_m: none)
    speed_mps: float = 0.5  # [m/s] transit speed
    check_step_m: float = 0.01  # [m] spacing of the exact checks along a shortcut
    follow_gain_per_s: float = 3.0  # [1/s] the transit follower's correction toward its path (robots, the vehicle)
    follow_max_speed_mps: float = 0.6  # [m/s] the follower's command cap: above speed_mps and the vehicle's speed,
    # so a robot or the vehicle that lags its path catches up
    concurrent_clearance_m: float = 0.05  # [m] robots moving at the same time keep their radii plus margin_m plus
    # this apart along their timed paths (room for the followers' tracking error)
    schedule_step_s: float = 0.25  # [s] a robot's start is looked for on this grid of delays


@dataclass(frozen=True)
class TransitPath:
    """A planned transit for one robot: its waypoints (k, 2) [m], path length [m], travel time [s]
    and, in a team's schedule, its start after the team's transit begins."""

    robot: str
    points: np.ndarray  # (k, 2) waypoints, start to goal [m]
    length_m: float
    time_s: float
    start_s: float | None = None  # [s] when it starts in its team's schedule (None: after the one before it)

    def at(self, t_s: np.ndarray) -> np.ndarray:
        """Positions (m, 2) at times t_s after the team's start, moving at constant speed from
        start_s (at its first waypoint before, at its last after)."""
        P = self.points
        s = np.clip((np.asarray(t_s, float) - (self.start_s or 0.0)) / max(self.time_s, 1e-12), 0.0, 1.0) * self.length_m
        seg = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(P, axis=0).T))])
        return np.column_stack([np.interp(s, seg, P[:, 0]), np.interp(s, seg, P[:, 1])])


def team_time_s(paths: dict[str, TransitPath]) -> float:
    """How long a team's transit takes: to the last arrival of its schedule, or the sum of the
    paths' times when they move one after another."""
    if paths and all(p.start_s is not None for p in paths.values()):
        return max(p.start_s + p.time_s for p in paths.values())
    return sum(p.time_s for p in paths.values())


class TransitPlanner:
    """Free-space oracle and planner for one scene (obstacles at their scene poses)."""

    def __init__(self, scene: Scene, cfg: TransitConfig | None = None):
        self.scene = scene
        self.cfg = cfg or TransitConfig()
        self._arrays = scene_arrays(scene) if scene.obstacles else None
        if self._arrays is None:  # the kernels' (V, E, rho, k, centres, bounds) of the obstacles
            self._cores = (np.zeros((0, 1, 2)), np.zeros((0, 1, 2)), np.zeros(0), np.zeros(0, dtype=np.int64),
                           np.zeros((0, 2)), np.zeros(0))
        else:
            sa, cen, bound = self._arrays[:3]
            self._cores = (sa.V, sa.E, sa.rho, sa.k, cen, bound)
        X, Y = scene.workspace.size
        h = self.cfg.cell_m
        nx, ny = int(X / h), int(Y / h)
        self._gx, self._gy = np.meshgrid((np.arange(nx) + 0.5) * h, (np.arange(ny) + 0.5) * h)
        self._free: dict[float, np.ndarray] = {}  # radius -> grid cells clear of the room and obstacles
        self._reach: dict[float, tuple] = {}  # radius -> (free cells' labels, {robot: its label})
        self._dist: dict[str, np.ndarray] = {}  # robot -> grid path length [m] from its start to every cell

    def clear(self, pts: np.ndarray, radius: float, others: list[tuple[np.ndarray, float]] = ()) -> np.ndarray:
        """Whether a disk of `radius` fits at each point (room, obstacles, other robots' disks)."""
        P = np.ascontiguousarray(np.atleast_2d(pts), dtype=float)
        ok = disks_free(self._arrays, self.scene.workspace.size, P, radius)
        for c, r in others:
            ok &= np.hypot(P[:, 0] - c[0], P[:, 1] - c[1]) >= radius + r
        return ok

    def segments_clear(self, a: np.ndarray, B: np.ndarray, radius: float, others=()) -> np.ndarray:
        """Which segments a-B[j] a disk of `radius` [m] fits along: at every check point, at most
        check_step_m apart, the test of `clear` (kernels.segments_clear: each stops at its first
        blocked point)."""
        OC = np.array([c[:2] for c, _ in others], dtype=float).reshape(-1, 2)
        OR = np.array([r for _, r in others], dtype=float)
        X, Y = self.scene.workspace.size
        return kn.segments_clear(*self._cores, np.asarray(a, float)[:2].copy(),
                                 np.ascontiguousarray(np.atleast_2d(B), dtype=float), float(self.cfg.check_step_m),
                                 float(radius), float(radius) - geo.OVERLAP_TOL, float(X), float(Y), OC, OR)

    def segment_clear(self, a: np.ndarray, b: np.ndarray, radius: float, others=()) -> bool:
        """Whether a disk of `radius` [m] fits at every check point (check_step_m apart) on segment a-b."""
        return bool(self.segments_clear(a, b, radius, others)[0])

    def farthest_visible(self, pts: np.ndarray, i: int, radius: float, others=()) -> int:
        """The largest j > i whose segment pts[i]-pts[j] is clear (segment_clear), i + 1 if none
        further is."""
        if len(pts) - 1 <= i + 1:
            return len(pts) - 1
        clear = np.flatnonzero(self.segments_clear(pts[i], pts[i + 2:], radius, others))
        return i + 2 + int(clear[-1]) if len(clear) else i + 1

    def plan(self, robot: str, goal_xy, others: list[tuple[np.ndarray, float]] = (),
             start_xy=None) -> TransitPath:
        """Shortest (grid, then shortcut) collision-free path for `robot` to `goal_xy`, clear of
        everything by margin_m, else of the obstacles and walls by tight_margin_m (of the other
        robots, `others`, still by margin_m); UnreachableError (margin_m's reason) when neither exists."""
        try:
            return self._plan(robot, goal_xy, others, start_xy, self.cfg.margin_m)
        except UnreachableError as at_margin:
            if self.cfg.tight_margin_m >= self.cfg.margin_m:
                raise
            slack = self.cfg.margin_m - self.cfg.tight_margin_m  # the robots keep margin_m between them
            try:
                return self._plan(robot, goal_xy, [(c, rr + slack) for c, rr in others], start_xy,
                                  self.cfg.tight_margin_m)
            except UnreachableError:
                raise at_margin from None

    def _plan(self, robot: str, goal_xy, others, start_xy, margin_m: float) -> TransitPath:
        """`plan` at one margin [m] around the robot's disk."""
        rob = self.scene.robot(robot)
        r = rob.radius + margin_m
        a = np.asarray(rob.pose[:2] if start_xy is None else start_xy, float)
        b = np.asarray(goal_xy, float)
        if not self.clear(b[None], r, others)[0]:
            raise UnreachableError(f"{robot}: the pose ({b[0]:.3f}, {b[1]:.3f}) is not free for the robot")
        if self.segment_clear(a, b, r, others):
            pts = np.array([a, b])
        else:
            pts = self._grid_path(a, b, r, others, robot)
        length = float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())
        return TransitPath(robot, pts, length, length / self.cfg.speed_mps)

    def _grid_free(self, r: float, others) -> np.ndarray:
        """The grid cells (ny, nx) where a disk of radius r fits: the room and the obstacles' part
        is computed once per radius (a planner serves every rollout from its scene), the other
        robots' disks are taken out each time."""
        gx, gy = self._gx, self._gy
        if r not in self._free:
            self._free[r] = self.clear(np.column_stack([gx.ravel(), gy.ravel()]), r).reshape(gx.shape)
        free = self._free[r].copy()
        for c, rr in others:
            free &= np.hypot(gx - c[0], gy - c[1]) >= r + rr
        return free

    def reachable(self, pts: np.ndarray, radius: float) -> np.ndarray:
        """Whether a robot disk of `radius` [m] (margin included) at each point is in free space
        that some robot of the scene can travel to: the point's free grid cell (the nearest within
        two cells) is connected, 8-neighbour, to a robot's. The other robots are not obstacles
        here; the team's transit decides the order (plan_team_transit)."""
        starts = set(self.robot_components(radius).values()) - {0}
        return np.isin(self.components(pts, radius), list(starts))

    def components(self, pts: np.ndarray, radius: float) -> np.ndarray:
        """The free-space component (a label > 0) of a robot disk of `radius` [m] (margin
        included) at each point, 0 where there is no free cell within two cells: two points with
        one label are joined by free space; a robot reaches the points of its own component
        (`robot_components`)."""
        labels = self._labels(radius)[0]
        return self._labels_near(labels, pts)

    def robot_components(self, radius: float) -> dict[str, int]:
        """{robot: the component of its start (0: none)} for a disk of `radius` [m] (margin included)."""
        return self._labels(radius)[1]

    def _labels(self, radius: float) -> tuple[np.ndarray, dict[str, int]]:
        if radius not in self._reach:
            free = self._grid_free(radius, ())
            labels, _ = ndimage.label(free, structure=np.ones((3, 3), bool))
            at = self._labels_near(labels, [r.pose[:2] for r in self.scene.robots])
            self._reach[radius] = (labels, {r.name: int(k) for r, k in zip(self.scene.robots, at)})
        return self._reach[radius]

    def transit_length(self, robot: str, goal_xy) -> float:
        """How far `robot` travels to `goal_xy` [m] among the obstacles (not the other robots): the
        straight segment when it is clear (exactly as `plan` checks it), else the grid's shortest
        path from the robot's cell to the goal's plus the two end legs (an upper bound of the
        planned path, which `plan` then shortcuts); inf when the goal is not free or not connected.
        One Dijkstra per robot and scene, kept (a mode's assignment asks about every contact)."""
        rob = self.scene.robot(robot)
        r = rob.radius + self.cfg.margin_m
        a, b = np.asarray(rob.pose[:2], float), np.asarray(goal_xy, float)
        if not self.clear(b[None], r)[0]:
            return math.inf
        if self.segment_clear(a, b, r):
            return float(np.linalg.norm(b - a))
        if robot not in self._dist:
            free = self._grid_free(r, ())
            try:
                start = self._end_cell(a, self._start_radius(a, r, (), robot), free, (), robot)
            except UnreachableError:
                start = None
            d = np.full(free.size, np.inf) if start is None else \
                dijkstra(self._graph(free), directed=False, indices=start) + float(np.hypot(
                    self._gx.flat[start] - a[0], self._gy.flat[start] - a[1]))
            self._dist[robot] = d
        try:
            end = self._end_cell(b, r, self._grid_free(r, ()), (), robot)
        except UnreachableError:
            return math.inf
        return float(self._dist[robot][end] + math.hypot(self._gx.flat[end] - b[0], self._gy.flat[end] - b[1]))

    def _labels_near(self, labels: np.ndarray, pts) -> np.ndarray:
        """The label of the free cell nearest to each point within two cells (0: none; of equally
        near cells the first in row order)."""
        h = self.cfg.cell_m
        ny, nx = labels.shape
        P = np.atleast_2d(np.asarray(pts, float))
        di, dj = np.divmod(np.arange(25), 5)
        I = (P[:, 1] / h).astype(int)[:, None] + di - 2
        J = (P[:, 0] / h).astype(int)[:, None] + dj - 2
        inside = (I >= 0) & (I < ny) & (J >= 0) & (J < nx)
        I, J = np.clip(I, 0, ny - 1), np.clip(J, 0, nx - 1)
        lab = np.where(inside, labels[I, J], 0)
        d = np.hypot(self._gx[I, J] - P[:, :1], self._gy[I, J] - P[:, 1:])
        d[lab == 0] = np.inf
        k = np.argmin(d, axis=1)
        rows = np.arange(len(P))
        return np.where(np.isfinite(d[rows, k]), lab[rows, k], 0).astype(int)

    def _graph(self, free: np.ndarray):
        """The 8-connected graph (CSR, edge lengths [m]) of the free cells `free` (ny, nx)."""
        h = self.cfg.cell_m
        ny, nx = free.shape
        idx = np.arange(nx * ny).reshape(ny, nx)
        rows, cols, w = [], [], []
        for di, dj in ((0, 1), (1, 0), (1, 1), (1, -1)):
            i0, i1 = max(0, -di), ny - max(0, di)
            j0, j1 = max(0, -dj), nx - max(0, dj)
            ok = free[i0:i1, j0:j1] & free[i0 + di:i1 + di, j0 + dj:j1 + dj]
            rows.append(idx[i0:i1, j0:j1][ok])
            cols.append(idx[i0 + di:i1 + di, j0 + dj:j1 + dj][ok])
            w.append(np.full(int(ok.sum()), h * math.hypot(di, dj)))
        return coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(nx * ny, nx * ny)).tocsr()

    START_STEP_M = 0.01  # [m] a start in contact tries disks this much slimmer each, down to a quarter of the robot's

    def _start_radius(self, a: np.ndarray, r: float, others, robot: str) -> float:
        """The disk a path from `a` starts with: r, or for a robot that ended a push touching or
        pressed into a body (a robot squeezed between a pushed box and another is pressed in by
        centimetres), the largest disk that fits there, in START_STEP_M steps below its own radius
        (at least 1 cm slimmer, at most three quarters): it may back out of the contact it is in, but
        the way to the first free cell must clear everything with that disk, so its overlap with
        anything stays within the start's (it never goes deeper)."""
        if self.clear(a[None], r, others)[0]:
            return r
        radius = self.scene.robot(robot).radius
        k_max = max(1, int(0.75 * radius / self.START_STEP_M))
        for k in range(1, k_max + 1):
            rr = radius - k * self.START_STEP_M
            if self.clear(a[None], rr, others)[0]:
                return rr
        return radius - k_max * self.START_STEP_M  # pressed in by more than that: the end cell search says so

    def _end_cell(self, p: np.ndarray, rr: float, free: np.ndarray, others, robot: str) -> int:
        """The nearest free cell (flat index) that the exact check connects to point p with a disk of rr [m]."""
        gx, gy = self._gx, self._gy
        d = np.hypot(gx - p[0], gy - p[1])
        d[~free] = np.inf
        for k in np.argsort(d, axis=None)[:50]:
            if np.isinf(d.flat[k]):
                break
            if self.segment_clear(p, np.array([gx.flat[k], gy.flat[k]]), rr, others):
                return int(k)
        raise UnreachableError(f"{robot}: no free grid cell next to ({p[0]:.3f}, {p[1]:.3f})")

    def _grid_path(self, a, b, r, others, robot) -> np.ndarray:
        gx, gy = self._gx, self._gy
        free = self._grid_free(r, others)
        G = self._graph(free)
        ends = [self._end_cell(a, self._start_radius(a, r, others, robot), free, others, robot),
                self._end_cell(b, r, free, others, robot)]
        dist, pred = dijkstra(G, directed=False, indices=ends[0], return_predecessors=True)
        if not np.isfinite(dist[ends[1]]):
            raise UnreachableError(f"{robot}: no collision-free path to ({b[0]:.3f}, {b[1]:.3f})")
        cells = [ends[1]]
        while cells[-1] != ends[0]:
            cells.append(int(pred[cells[-1]]))
        cells.reverse()
        cells = np.asarray(cells)
        pts = np.vstack([a, np.column_stack([gx.flat[cells], gy.flat[cells]]), b])
        return self._shortcut(pts, r, others)

    def _shortcut(self, pts: np.ndarray, r: float, others) -> np.ndarray:
        """Greedy shortcut of a grid path: from each kept point straight to the farthest visible one."""
        out, i = [pts[0]], 0
        while i < len(pts) - 1:
            i = self.farthest_visible(pts, i, r, others)
            out.append(pts[i])
        return np.array(out)


def plan_team_transit(scene: Scene, goals: dict[str, tuple[float, float]], cfg: TransitConfig | None = None,
                      planner: TransitPlanner | None = None) -> dict[str, TransitPath]:
    """Paths for several robots and when each starts. The paths are prioritised: each avoids the
    final poses of those planned before it and the current poses of the others, so moving them one
    after another is always collision-free. The robots go in the order of `goals`; when one cannot
    pass (a robot already at its goal in a narrow doorway blocks the next), in the other orders of
    `team_orders`. Then each starts as early as its timed path stays clear of the robots scheduled
    before it (`schedule_team`): robots whose ways do not cross move at the same time. When in
    that schedule a robot waits for another, the other orders are scheduled too and the one whose
    last robot arrives first is kept (ties: the earlier order). The result's order is the planning
    order. Raises UnreachableError (the first order's) when no order works."""
    planner = planner or TransitPlanner(scene, cfg)
    first: UnreachableError | None = None
    best: dict[str, TransitPath] | None = None
    for order in team_orders(list(goals)):
        try:
            paths = schedule_team(scene, _team_in_order(scene, goals, order, planner), planner.cfg)
        except UnreachableError as e:
            first = first or e
            continue
        if best is None or team_time_s(paths) < team_time_s(best) - 1e-9:
            best = paths
        if all(p.start_s == 0.0 for p in best.values()):
            break  # nobody waits: no order can do better with these paths
    if best is None:
        raise first  # type: ignore[misc]
    return best


def schedule_team(scene: Scene, paths: dict[str, TransitPath], cfg: TransitConfig) -> dict[str, TransitPath]:
    """The paths (in planning order) with start times: each robot starts at the earliest delay on a
    `schedule_step_s` grid at which its timed path stays clear of every robot scheduled before it,
    and at the latest when all of those have arrived (always clear: its path avoids their final
    poses). Clear: r_i + r_j + margin_m apart whenever one of the two moves, and
    concurrent_clearance_m more while both move (positions sampled every 2 cm of travel, with
    that much slack)."""
    out: dict[str, TransitPath] = {}
    radius = {r.name: r.radius for r in scene.robots}
    dt = 0.02 / max(cfg.speed_mps, 1e-6)  # [s] 2 cm of travel between samples
    for name, p in paths.items():
        last = max((q.start_s + q.time_s for q in out.values()), default=0.0)
        start = last
        for k in range(int(math.floor(last / cfg.schedule_step_s)) + 1):
            tau = k * cfg.schedule_step_s
            if tau >= last:
                break
            cand = replace(p, start_s=tau)
            if all(_apart(cand, q, radius[name] + radius[q.robot] + cfg.margin_m, cfg.concurrent_clearance_m, dt)
                   for q in out.values()):
                start = tau
                break
        out[name] = replace(p, start_s=start)
    return out


def _apart(a: TransitPath, b: TransitPath, d_m: float, extra_m: float, dt_s: float) -> bool:
    """Whether two timed paths keep d_m apart at every sample where one of them moves, and
    d_m + extra_m where both do (plus the sampling slack: each may be 1 cm off between samples)."""
    t = np.arange(min(a.start_s, b.start_s), max(a.start_s + a.time_s, b.start_s + b.time_s) + dt_s, dt_s)
    moving_a = (t >= a.start_s) & (t <= a.start_s + a.time_s)
    moving_b = (t >= b.start_s) & (t <= b.start_s + b.time_s)
    need = d_m + 0.02 + np.where(moving_a & moving_b, extra_m, 0.0)
    gap = np.hypot(*(a.at(t) - b.at(t)).T)
    return bool((gap >= need)[moving_a | moving_b].all())


def team_orders(names: list[str]) -> list[list[str]]:
    """The orders a team's transit tries: as given, then each rotation, then the reverse of each
    (at most 2n orders of n robots; all of them for up to 3)."""
    n = len(names)
    rot = [names[k:] + names[:k] for k in range(n)]
    out: list[list[str]] = []
    for o in rot + [list(reversed(r)) for r in rot]:
        if o not in out:
            out.append(o)
    return out


def _team_in_order(scene: Scene, goals: dict, order: list[str], planner: TransitPlanner) -> dict[str, TransitPath]:
    out: dict[str, TransitPath] = {}
    for name in order:
        others = []
        for r in scene.robots:
            if r.name == name:
                continue
            where = goals[r.name] if r.name in out else r.pose[:2]
            others.append((np.asarray(where, float), r.radius))
        out[name] = planner.plan(name, goals[name], others)
    return out


_LAST_PLANNER: list = [None, None]  # (weak reference to the last scene asked about, its planner)


def planner_for(scene: Scene) -> TransitPlanner:
    """A TransitPlanner (default configuration) of `scene`, kept for the last scene asked about
    (by identity: scenes are immutable; a mode solve asks about one scene many times)."""
    ref, planner = _LAST_PLANNER
    if ref is not None and ref() is scene:
        return planner
    planner = TransitPlanner(scene)
    _LAST_PLANNER[:] = [weakref.ref(scene), planner]
    return planner
