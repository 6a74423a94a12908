"""The W-clearance connectivity graph (WCCG): is there a W-clear corridor, and if not, which
reachable bottleneck gaps block it (section II-A of the paper).

How it decides, exactly and without a raster. Grow every obstacle and the room's wall by r = W/2:
the vehicle's centre is free outside that blocked set C. Two obstacles (or an obstacle and a wall
side) closer than W overlap once grown: a *blocking pair*. Draw each blocking pair as a polyline
inside C (centroid -> closest point -> closest point -> centroid). By the nerve theorem the cycles
of that drawing generate the cycles of C, and two free points lie in the same face of the free
space iff every such cycle winds equally around both (Alexander duality). So each free point gets
an integer *signature*: the winding numbers of a cycle basis (one cycle per non-tree blocking
pair) about it, relative to the vehicle's start. Equal signatures, same face.

Faces are labelled at the goal (the connectivity query) and at *probes*: free points just outside
each blocking pair's lens, one on each side of the passage. A blocking pair with one side in the
start's face and the other side in another face is a frontier gap: opening it merges the two.
The inner loops are compiled (kernels); the networkx view is built on demand.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from pichs_drake.errors import InputError
from pichs_drake.scene import batch as gb
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.geometry import SIDES, WALL, is_wall, wall_side
from pichs_drake.scene.model import Scene
from pichs_drake.wccg.corridor import corridor_polyline

PLUGGED = np.iinfo(np.int64).min  # face key of a probe covered by a third obstacle
TOUCH_M = 1e-4  # [m] closer than this, two obstacles touch: one component
PROBE_EPS_M = 1e-3  # [m] how far outside a lens a probe sits
NEIGHBOUR_MARGIN_M = 1.0  # [m] pairs closer than W + this are bridges (local passages) in the graph view


@dataclass(frozen=True)
class Bridge:
    """A local passage between two components (obstacle level: the two closest obstacles)."""

    between: tuple[str, str]  # component names ("wall" for the room's boundary)
    obstacles: tuple[str, str]  # the two obstacles whose closest points define it ("wall:left" etc.)
    width: float  # [m] distance between the closest points
    points: tuple[tuple[float, float], tuple[float, float]]  # closest points, on obstacles[0], obstacles[1]
    movable: tuple[str, ...]  # movable obstacles among `obstacles`
    faces: tuple[int | None, int | None] = (None, None)  # faces on its two sides (0 = start's; None: plugged)
    probes: tuple[tuple[float, float], tuple[float, float]] | None = None  # free points on the two sides

    def other(self, name: str) -> str:
        """The passage's other side from obstacle `name` (an obstacle or "wall:<side>")."""
        a, b = self.obstacles
        return b if a == name else a


@dataclass(frozen=True)
class FrontierGap:
    """A passage narrower than W on the start face's boundary whose other side is not the start face:
    another free face (`beyond_face`) or space plugged by further obstacles (`beyond_face` None)."""

    bridge: Bridge
    start_side: tuple[float, float]  # a free point on the start's side
    beyond_side: tuple[float, float]  # a free point on the other side
    beyond_face: int | None  # the face it would merge with the start's face (None: plugged by others)
    beyond_area: float | None = None  # [m^2] of that face, when computed
    robots_start_side: tuple[str, ...] = ()
    robots_beyond_side: tuple[str, ...] = ()

    @property
    def between(self) -> tuple[str, str]:
        """The two components the gap's bridge separates ("wall" for the room's boundary)."""
        return self.bridge.between

    @property
    def width(self) -> float:
        """The gap's width [m]: the distance between the bridge's closest points."""
        return self.bridge.width

    @property
    def movable(self) -> tuple[str, ...]:
        """The movable obstacles among the two that bound the gap."""
        return self.bridge.movable

    def other(self, name: str) -> str:
        """The gap's other side from obstacle `name` (an obstacle or "wall:<side>")."""
        return self.bridge.other(name)

    def to_json(self) -> dict:
        """A JSON-ready dict of this gap (bridge fields, sides, beyond face and robots on each side)."""
        b = self.bridge
        return {"between": list(b.between), "obstacles": list(b.obstacles), "width": round(b.width, 6),
                "points": [list(map(float, p)) for p in b.points], "movable": list(b.movable),
                "beyond_face": self.beyond_face, "start_side": list(self.start_side),
                "beyond_side": list(self.beyond_side),
                "robots_start_side": list(self.robots_start_side),
                "robots_beyond_side": list(self.robots_beyond_side)}


@dataclass
class QueryResult:
    """One WCCG query answer: start-goal connectivity at width W [m], corridor or frontier gaps, timings [ms]."""

    connected: bool
    width: float
    frontier_gaps: list[FrontierGap]
    corridor: list[tuple[float, float]] | None = None
    build_ms: float = 0.0
    query_ms: float = 0.0
    start_free: bool = True  # False when the vehicle's start disk at this width hits something
    goal_free: bool = True
    _face_keys: np.ndarray | None = None

    @property
    def n_faces(self) -> int:
        """How many distinct faces the start, goal and probes fall in."""
        return 1 if self._face_keys is None else int(len(np.unique(self._face_keys)))

    def to_json(self) -> dict:
        """A JSON-ready dict of the result (without the private face data)."""
        return {"connected": self.connected, "width": self.width,
                "corridor": None if self.corridor is None else [list(map(float, p)) for p in self.corridor],
                "frontier_gaps": [g.to_json() for g in self.frontier_gaps],
                "build_ms": round(self.build_ms, 4), "query_ms": round(self.query_ms, 4),
                "start_free": self.start_free, "goal_free": self.goal_free}


@dataclass
class Pairs:
    """Blocking-graph edges: node indices (obstacles 0..n-1, wall sides n..n+3), clearance, points."""

    a: np.ndarray
    b: np.ndarray
    d: np.ndarray
    pa: np.ndarray
    pb: np.ndarray


class WCCG:
    """The clearance graph of one scene at width W; `update` after obstacles move, `query` to ask."""

    def __init__(self, scene: Scene, width: float | None = None):
        W = scene.vehicle.width if width is None else float(width)
        if not (W > 0 and np.isfinite(W)):
            raise InputError(f"width must be a positive number, got {width}")
        self.scene = scene
        self.width = W
        self.r = 0.5 * W
        self.names = [o.name for o in scene.obstacles]
        self.index = {nm: i for i, nm in enumerate(self.names)}
        self.movable = np.array([o.movable for o in scene.obstacles], dtype=bool)
        self.size = np.array(scene.workspace.size, float)
        self.extra_m = 0.0  # pairs up to W + extra_m apart get exact distances (the graph view widens it)
        t0 = time.perf_counter()
        self.shapes = gb.ShapeArrays.from_scene(scene)
        self._build_all()
        self.build_ms = 1e3 * (time.perf_counter() - t0)

    # ---------------------------------------------------------------------------------- building

    def _build_all(self) -> None:
        n = len(self.names)
        self._c = np.zeros((n, 2))
        self._R = np.zeros(n)
        kn.centres(self.shapes.V, self.shapes.k, self.shapes.rho, np.arange(n), self._c, self._R)
        self._iu = I, J = np.triu_indices(n, 1)
        self._D = np.full((n, n), np.inf)  # obstacle-obstacle clearance (only pairs near enough)
        self._PA = np.zeros((n, n, 2))
        self._DW = np.zeros((n, 4))  # obstacle-wall side clearance (left, bottom, right, top)
        self._PW = np.zeros((n, 4, 2))  # closest point on the obstacle
        self._QW = np.zeros((n, 4, 2))  # its foot on the wall side
        self._compute_pairs(I, J)
        self._compute_walls(np.arange(n))

    def _compute_pairs(self, I: np.ndarray, J: np.ndarray) -> None:
        """Exact clearances for pairs whose bounding circles come within W + NEIGHBOUR_MARGIN."""
        self._D[I, J] = self._D[J, I] = np.inf
        near = kn.near_pairs(self._c, self._R, I, J, self.width + self.extra_m)
        I, J = I[near], J[near]
        if len(I):
            sa = self.shapes
            d, pa, pb = kn.pair_clearance(sa.V, sa.E, sa.rho, sa.k, I, J)
            self._D[I, J] = self._D[J, I] = d
            self._PA[I, J] = pa
            self._PA[J, I] = pb

    def _compute_walls(self, idx: np.ndarray) -> None:
        """Clearance of obstacles `idx` to the four wall sides, their closest points and feet."""
        kn.walls(self.shapes.V, self.shapes.rho, self.shapes.k, np.asarray(idx, np.int64), float(self.size[0]),
                 float(self.size[1]), self._DW, self._PW, self._QW)

    def update(self, poses: dict[str, tuple[float, float, float]]) -> "WCCG":
        """Move the named obstacles; only their pairs are recomputed. Equals a rebuild."""
        t0 = time.perf_counter()
        idx = []
        for name, pose in poses.items():
            if name not in self.index:
                continue  # robots and unknown names do not affect the graph
            idx.append(self.index[name])
        if not idx:
            return self
        idx = np.array(sorted(set(idx)))
        self.shapes.set_poses(idx, np.array([poses[self.names[i]] for i in idx]))
        self.scene = self.scene.with_poses({self.names[i]: poses[self.names[i]] for i in idx})
        kn.centres(self.shapes.V, self.shapes.k, self.shapes.rho, idx, self._c, self._R)
        n = len(self.names)
        others = np.arange(n)
        I = np.repeat(idx, n)
        J = np.tile(others, len(idx))
        keep = I != J
        self._compute_pairs(I[keep], J[keep])
        self._compute_walls(idx)
        self.build_ms = 1e3 * (time.perf_counter() - t0)
        return self

    # ---------------------------------------------------------------------------------- pairs

    def blocking_pairs(self) -> Pairs:
        """Obstacle-obstacle and obstacle-wall pairs closer than W, plus the 4 wall corners."""
        n = len(self.names)
        I, J = self._iu
        m = self._D[I, J] < self.width
        I, J = I[m], J[m]
        oi, ok = np.nonzero(self._DW < self.width)
        a = np.concatenate([I, oi, n + np.array([0, 1, 2, 3])])
        b = np.concatenate([J, n + ok, n + np.array([1, 2, 3, 0])])
        d = np.concatenate([self._D[I, J], self._DW[oi, ok], np.zeros(4)])
        pa = np.concatenate([self._PA[I, J], self._PW[oi, ok], np.zeros((4, 2))])
        pb = np.concatenate([self._PA[J, I], self._QW[oi, ok], np.zeros((4, 2))])
        return Pairs(a, b, d, pa, pb)

    def components(self) -> list[list[int]]:
        """Obstacles that touch form one component; those touching the wall join the wall (index -1)."""
        n = len(self.names)
        parent = list(range(n + 1))  # n = the wall

        def find(x):
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        I, J = np.nonzero(np.triu(self._D <= TOUCH_M, 1))
        for i, j in zip(I.tolist(), J.tolist()):
            parent[find(i)] = find(j)
        for i in np.nonzero((self._DW <= TOUCH_M).any(1))[0].tolist():
            parent[find(i)] = find(n)
        groups: dict[int, list[int]] = {}
        for i in range(n):
            groups.setdefault(find(i), []).append(i)
        wall_root = find(n)
        comps = [[-1] + groups.pop(wall_root, [])]
        comps += sorted(groups.values())
        return comps

    def component_names(self) -> dict[int, str]:
        """Obstacle index (and -1 for the wall) -> its component's name."""
        if not ((self._D <= TOUCH_M).any() or (self._DW <= TOUCH_M).any()):  # nothing touches
            out = dict(enumerate(self.names))
            out[-1] = WALL
            return out
        out = {-1: WALL}
        for comp in self.components():
            if comp[0] == -1:
                for i in comp[1:]:
                    out[i] = WALL
            else:
                name = "+".join(self.names[i] for i in comp)
                for i in comp:
                    out[i] = name
        return out

    # ---------------------------------------------------------------------------------- faces

    def _drawing(self, P: Pairs) -> tuple[np.ndarray, np.ndarray]:
        """Node positions and the 3-segment polyline of every blocking pair (m, 4, 2), a -> b."""
        n = len(self.names)
        X, Y = self.size
        nodes = np.vstack([self._c, [[-1.0, 0.5 * Y], [0.5 * X, -1.0], [X + 1.0, 0.5 * Y], [0.5 * X, Y + 1.0]]])
        corners = np.array([[-1.0, -1.0], [X + 1.0, -1.0], [X + 1.0, Y + 1.0], [-1.0, Y + 1.0]])
        poly = np.stack([nodes[P.a], P.pa, P.pb, nodes[P.b]], axis=1)
        wall_corner = P.a >= n
        poly[wall_corner, 1] = corners[P.a[wall_corner] - n]
        poly[wall_corner, 2] = corners[P.a[wall_corner] - n]
        return nodes, poly

    def _signatures(self, P: Pairs, pts: np.ndarray) -> np.ndarray:
        """Winding numbers (p, k) of a cycle basis of the blocking graph about points `pts`
        (kernels.signatures: ray crossings, DFS potentials, one cycle per non-tree pair)."""
        _, poly = self._drawing(P)
        return kn.signatures(poly, P.a.astype(np.int64), P.b.astype(np.int64), len(self.names) + 4,
                             np.ascontiguousarray(pts, float))

    def _probes(self, P: Pairs, sel: np.ndarray) -> np.ndarray:
        """Two free points (m, 2, 2) per selected blocking pair, just outside the corners of its lens
        (where the two grown boundaries meet), one on each side of the passage (kernels.probes)."""
        sa = self.shapes
        return kn.probes(sa.V, sa.E, sa.rho, sa.k, P.a[sel], P.b[sel], P.pa[sel], P.pb[sel], P.d[sel],
                         len(self.names), self.r, PROBE_EPS_M)

    def _occluded(self, P: Pairs, sel: np.ndarray) -> np.ndarray:
        """Pairs whose closest-point segment runs through a third obstacle: not a local passage."""
        sa = self.shapes
        n = len(self.names)
        return kn.occluded(sa.V, sa.E, sa.rho, sa.k, self._c, self._R, P.a[sel],
                           np.where(P.b[sel] < n, P.b[sel], -1), P.pa[sel], P.pb[sel])

    def free(self, pts: np.ndarray, skip: np.ndarray | None = None) -> np.ndarray:
        """Whether the vehicle's centre may be at each point: its disk of diameter W is free of the
        obstacles and the wall (`batch.disks_free`, the scenario rules' test: touching is free).

        `skip` (p, s): obstacles known to be clear of each point (-1 for none)."""
        arrays = (self.shapes, self._c, self._R) if self.names else None
        return gb.disks_free(arrays, self.size, pts, self.r, skip)

    def face_ids(self, pts: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
        """Face labels of points (0 = the face of `ref`, default the vehicle's start; -1 = not free)."""
        ref = np.asarray(self.scene.vehicle.start if ref is None else ref, float)
        P = self.cycle_pairs()
        pts = np.atleast_2d(np.asarray(pts, float))
        keys = _face_labels(self._signatures(P, np.vstack([ref[None], pts])))
        _, inv = np.unique(keys, return_inverse=True)
        inv = inv.ravel()
        ids = np.where(inv == inv[0], 0, inv + 1)[1:]  # 0 = the face of ref, then 1, 2, ...
        return np.where(self.free(pts), ids, -1)

    # ---------------------------------------------------------------------------------- query

    def cycle_pairs(self) -> Pairs:
        """The blocking pairs that can lie on a cycle (the 2-core of the blocking graph)."""
        P = self.blocking_pairs()
        alive = kn.two_core(P.a, P.b, len(self.names) + 4)
        return Pairs(P.a[alive], P.b[alive], P.d[alive], P.pa[alive], P.pb[alive])

    def query(self, corridor: bool = True, robots: bool = False) -> QueryResult:
        """Connectivity of start and goal at W; the corridor if connected, else the frontier gaps."""
        t0 = time.perf_counter()
        n = len(self.names)
        P = self.cycle_pairs()
        sel = np.nonzero((P.d > TOUCH_M) & (P.a < n))[0]  # passages worth probing
        probes = self._probes(P, sel)
        v = self.scene.vehicle
        pts = np.vstack([np.asarray(v.start)[None], np.asarray(v.goal)[None], probes.reshape(-1, 2)])
        face = _face_labels(self._signatures(P, pts))
        own = np.stack([P.a[sel], np.where(P.b[sel] < n, P.b[sel], -1)], axis=1)  # clear by construction
        face_probe = np.where(self.free(pts[2:], np.repeat(own, 2, axis=0)), face[2:], PLUGGED).reshape(-1, 2)
        ends_free = self.free(pts[:2])
        connected = bool(face[1] == 0 and ends_free.all())
        # On the loop and separating: one side in the start face, the other in another face or plugged.
        frontier = np.nonzero((face_probe[:, 0] == 0) != (face_probe[:, 1] == 0))[0]
        if len(frontier):
            frontier = frontier[~self._occluded(P, sel[frontier])]
        gaps = []
        if len(frontier) and not connected:
            names = self.component_names()
            small: dict[int, int] = {0: 0}  # face keys -> 0, 1, 2, ... in order of appearance
            for row in frontier.tolist():
                f = [None if x == PLUGGED else small.setdefault(int(x), len(small)) for x in face_probe[row]]
                br = self._bridge(P, int(sel[row]), names, probes[row], (f[0], f[1]))
                k = 0 if f[0] == 0 else 1
                gaps.append(FrontierGap(bridge=br, start_side=tuple(probes[row, k].tolist()),
                                        beyond_side=tuple(probes[row, 1 - k].tolist()), beyond_face=f[1 - k]))
            gaps = _merge_by_components(gaps)
        res = QueryResult(connected=connected, width=self.width, frontier_gaps=gaps, build_ms=self.build_ms,
                          start_free=bool(ends_free[0]), goal_free=bool(ends_free[1]))
        res._face_keys = face
        if connected and corridor:
            res.corridor = corridor_polyline(self.scene, self.width)
        if robots and gaps:
            res.frontier_gaps = self.robot_access(gaps)
        res.query_ms = 1e3 * (time.perf_counter() - t0)
        return res

    def _bridge(self, P: Pairs, e: int, names: dict[int, str], probes=None, faces=(None, None)) -> Bridge:
        n = len(self.names)
        a, b = int(P.a[e]), int(P.b[e])
        oa = self.names[a]
        ob = f"{WALL}:{SIDES[b - n]}" if b >= n else self.names[b]
        mov = tuple(nm for i, nm in ((a, oa), (b, ob)) if i < n and self.movable[i])
        return Bridge(between=(names[a], names[b] if b < n else WALL), obstacles=(oa, ob), width=float(P.d[e]),
                      points=(tuple(P.pa[e].tolist()), tuple(P.pb[e].tolist())), movable=mov, faces=faces,
                      probes=None if probes is None else tuple(map(tuple, probes.tolist())))

    def robot_access(self, gaps: list[FrontierGap]) -> list[FrontierGap]:
        """Which robots can reach each side of each gap (robot-size clearance graph, 2 cm margin)."""
        out = []
        by_width: dict[float, WCCG] = {}
        for g in gaps:
            starts, beyond = [], []
            for r in self.scene.robots:
                w = round(2 * r.radius + 0.02, 6)
                if w not in by_width:
                    by_width[w] = WCCG(self.scene, w)
                gr = by_width[w]
                f = gr.face_ids(np.array([g.start_side, g.beyond_side]), ref=np.array(r.pose[:2]))
                if f[0] == 0:
                    starts.append(r.name)
                if f[1] == 0:
                    beyond.append(r.name)
            out.append(replace(g, robots_start_side=tuple(starts), robots_beyond_side=tuple(beyond)))
        return out

    # ---------------------------------------------------------------------------------- passages

    @property
    def centroids(self) -> np.ndarray:
        """(n, 2) centres of the obstacles' bounding circles [m], scene order."""
        return self._c

    def bridge_probes(self, br: Bridge) -> np.ndarray:
        """Free points (2, 2) on both sides of a bridge: its lens probes if it is blocked at W,
        else its midpoint twice."""
        if br.width >= self.width:
            m = np.mean(br.points, axis=0)
            return np.array([m, m])
        n = len(self.names)
        a = self.index[br.obstacles[0]]
        b = n + wall_side(br.obstacles[1]) if is_wall(br.obstacles[1]) else self.index[br.obstacles[1]]
        P = Pairs(np.array([a]), np.array([b]), np.array([br.width]), np.array([br.points[0]]),
                  np.array([br.points[1]]))
        return self._probes(P, np.array([0]))[0]

    def bridges(self) -> list[Bridge]:
        """Every local passage: component pairs closer than W + NEIGHBOUR_MARGIN_M (narrowest pair each)."""
        n = len(self.names)
        if self.extra_m < NEIGHBOUR_MARGIN_M:  # widen the exact pairs to the neighbourhood once
            self.extra_m = NEIGHBOUR_MARGIN_M
            self._compute_pairs(*np.triu_indices(n, 1))
        names = self.component_names()
        I, J = np.nonzero(np.triu(self._D < self.width + NEIGHBOUR_MARGIN_M, 1) & np.triu(self._D > TOUCH_M, 1))
        oi, ok = np.nonzero((self._DW < self.width + NEIGHBOUR_MARGIN_M) & (self._DW > TOUCH_M))
        P = Pairs(np.concatenate([I, oi]), np.concatenate([J, n + ok]),
                   np.concatenate([self._D[I, J], self._DW[oi, ok]]),
                   np.concatenate([self._PA[I, J], self._PW[oi, ok]]),
                   np.concatenate([self._PA[J, I], self._QW[oi, ok]]))
        best: dict[tuple[str, str], int] = {}
        for e in range(len(P.a)):
            a, b = int(P.a[e]), int(P.b[e])
            key = tuple(sorted((names[a], names[b] if b < n else WALL)))
            if key[0] == key[1]:
                continue
            if key not in best or P.d[e] < P.d[best[key]]:
                best[key] = e
        return [self._bridge(P, e, names) for e in best.values()]


_HASH = np.random.default_rng(12345).integers(1, 2 ** 61, size=1 << 14, dtype=np.int64) | 1


def _face_labels(sig: np.ndarray) -> np.ndarray:
    """Face key per signature row: 0 for rows equal to row 0 (exact), else a random linear hash."""
    if sig.shape[1] > len(_HASH):
        raise ValueError(f"too many independent cycles ({sig.shape[1]})")
    return kn.face_keys(sig, _HASH)


def _merge_by_components(gaps: list[FrontierGap]) -> list[FrontierGap]:
    """One gap per pair of components (the narrowest of their frontier passages)."""
    best: dict[tuple, FrontierGap] = {}
    for g in gaps:
        key = tuple(sorted(g.bridge.between)) + (-1 if g.beyond_face is None else g.beyond_face,)
        if key not in best or g.width < best[key].width:
            best[key] = g
    return sorted(best.values(), key=lambda g: g.width)
