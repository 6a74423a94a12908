"""Contact candidates on an obstacle's boundary: where a robot may push, and which of those it can
reach and use for an intended motion."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from pichs_drake.scene import batch as gb
from pichs_drake.scene import geometry as geo
from pichs_drake.modes.transit import planner_for
from pichs_drake.scene.model import Obstacle, Scene

TRANSIT_MARGIN_M = 0.02  # [m] the transit planner's clearance around a robot disk (TransitConfig.margin_m)


@dataclass(frozen=True)
class Candidates:
    """Boundary points p_B (N, 2) with inward unit normals n_B (N, 2), body frame, in a fixed order
    (the same shape always gives the same list, so indices can be stored in a ModeTable)."""

    p_B: np.ndarray
    n_B: np.ndarray

    def __len__(self) -> int:
        return len(self.p_B)


def boundary_candidates(o: Obstacle, spacing_m: float = 0.1, max_count: int = 100) -> Candidates:
    """Cached by geometry: see _boundary_candidates."""
    return _candidates_cached(o.shape, o.size, o.vertices, o.radius, float(spacing_m), int(max_count))


@lru_cache(maxsize=1024)
def _candidates_cached(shape, size, vertices, radius, spacing_m, max_count) -> Candidates:
    o = Obstacle(name="_", shape=shape, pose=(0.0, 0.0, 0.0), size=size, vertices=vertices, radius=radius)
    return _boundary_candidates(o, spacing_m, max_count)


def _boundary_candidates(o: Obstacle, spacing_m: float, max_count: int) -> Candidates:
    """Points about `spacing_m` apart along the boundary: the midpoints of an odd number of equal
    sub-segments of each edge (so each edge's midpoint is one), or evenly around a cylinder."""
    if o.shape == "cylinder":
        R = float(o.radius)  # type: ignore[arg-type]
        m = max(8, int(round(2 * math.pi * R / spacing_m)))
        a = 2 * math.pi * (np.arange(m) + 0.5) / m
        u = np.column_stack([np.cos(a), np.sin(a)])
        p, n = R * u, -u
    else:
        core = geo.core_vertices_B(o)
        ps, ns = [], []
        for i in range(len(core)):
            a, b = core[i], core[(i + 1) % len(core)]
            L = float(np.linalg.norm(b - a))
            m = max(1, int(round(L / spacing_m)))
            m += 1 - m % 2  # odd, so every edge's midpoint is a candidate (centred pushes)
            t = (np.arange(m) + 0.5) / m
            ps.append(a + t[:, None] * (b - a))
            e = (b - a) / L
            ns.append(np.tile([-e[1], e[0]], (m, 1)))  # CCW: the interior is on the left
        p, n = np.vstack(ps), np.vstack(ns)
    if len(p) > max_count:
        keep = np.linspace(0, len(p) - 1, max_count).round().astype(int)
        p, n = p[keep], n[keep]
    return Candidates(p, n)


def face_extent_B(o: Obstacle, p_B: np.ndarray, n_B: np.ndarray) -> tuple[float, float]:
    """Where the straight face through contact p_B (inward normal n_B) ends, as offsets along its
    tangent (-n_y, n_x) from p_B; (0, 0) on a cylinder (no straight face)."""
    if o.shape == "cylinder":
        return 0.0, 0.0
    core = geo.core_vertices_B(o)
    t = np.array([-n_B[1], n_B[0]])
    best, ends = np.inf, (0.0, 0.0)
    for i in range(len(core)):
        a, b = core[i], core[(i + 1) % len(core)]
        off = abs(float((a - p_B) @ n_B)) + abs(float((b - p_B) @ n_B))  # both ends on the face line
        if off < best:
            s = sorted((float((a - p_B) @ t), float((b - p_B) @ t)))
            best, ends = off, (s[0], s[1])
    return ends


def precontact_centres_W(o: Obstacle, cand: Candidates, robot_radius, standoff_m: float) -> np.ndarray:
    """Robot centres (N, 2, world) just behind each contact: p - n (r + standoff); `robot_radius`
    [m] is one radius or one per contact (N,). (Row by row, so that a robot's start pose is the
    same to the last bit whichever caller computes it.)"""
    R = geo.rot2(o.pose[2])
    xy = np.array(o.pose[:2])
    r = np.broadcast_to(np.asarray(robot_radius, float), (len(cand.p_B),))
    out = np.empty((len(cand.p_B), 2))
    for i, (p_B, n_B) in enumerate(zip(cand.p_B, cand.n_B)):
        out[i] = xy + R @ (p_B - n_B * (r[i] + standoff_m))
    return out


def team_precontact_W(scene: Scene, o: Obstacle, robots: list[str], points_B, normals_B, standoff_m: float
                      ) -> tuple[dict[str, np.ndarray], dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Where each robot of a push starts (robots[i] on contact i, its own radius): {robot: centre
    (world) [m]}, and its contact {robot: (p_B, n_B)} (body frame)."""
    k = min(len(robots), len(points_B))
    p_B, n_B = np.asarray(points_B, float)[:k].reshape(-1, 2), np.asarray(normals_B, float)[:k].reshape(-1, 2)
    c_W = precontact_centres_W(o, Candidates(p_B, n_B), [scene.robot(name).radius for name in robots[:k]],
                               standoff_m)
    return ({name: c_W[i] for i, name in enumerate(robots[:k])},
            {name: (p_B[i], n_B[i]) for i, name in enumerate(robots[:k])})


def reachable_mask(scene: Scene, o: Obstacle, cand: Candidates, robot_radius: float, standoff_m: float,
                   margin_m: float = TRANSIT_MARGIN_M) -> np.ndarray:
    """Candidates where a robot disk at the pre-contact pose fits: inside the room and clear (by
    `margin_m`, the transit planner's margin) of every other obstacle (the pushed one is touched
    only at the contact), in free space connected to a robot's (`TransitPlanner.reachable`: a face
    walled off from the team, such as the far side of a box jammed in a slot, is no contact). The
    exact path is the transit planner's question."""
    c_W = precontact_centres_W(o, cand, robot_radius, standoff_m)
    arrays = gb.scene_arrays(scene)
    skip = np.full((len(c_W), 1), arrays[3].get(o.name, -1), dtype=np.int64)
    ok = gb.disks_free(arrays, scene.workspace.size, c_W, robot_radius + margin_m, skip)
    if ok.any():
        ok[ok] = planner_for(scene).reachable(c_W[ok], robot_radius + margin_m)
    return ok


def reach_groups(scene: Scene, o: Obstacle, cand: Candidates, team: list[str], robot_radius: float,
                 standoff_m: float, margin_m: float = TRANSIT_MARGIN_M) -> tuple[tuple[tuple[int, ...], int], ...]:
    """Which robots of `team` can travel to which candidates, as the selection's capacity rows:
    (candidate indices, k) for each free-space component (`TransitPlanner.components`) of the
    candidates' pre-contact disks that only k < len(team) robots of the team start in (k = 0 for
    none, or a disk that fits nowhere). A set of contacts within every row's k has an assignment of
    distinct robots that can get there, and only such a set (the components partition both); empty
    when the whole team shares the candidates' one component."""
    planner = planner_for(scene)
    r = robot_radius + margin_m
    labels = planner.components(precontact_centres_W(o, cand, robot_radius, standoff_m), r)
    at = planner.robot_components(r)
    count = Counter(at[name] for name in team)
    out = []
    for label in sorted(set(labels.tolist())):
        k = count.get(label, 0) if label else 0
        if k < len(team):
            out.append((tuple(np.nonzero(labels == label)[0].tolist()), k))
    return tuple(out)


def useful_mask(cand: Candidates, v_B: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Contacts that can push for twist v_B: the contact point moves into the normal,
    n . (v + w x p) > 0."""
    vx, vy, w = v_B
    ux = vx - w * cand.p_B[:, 1]
    uy = vy + w * cand.p_B[:, 0]
    return cand.n_B[:, 0] * ux + cand.n_B[:, 1] * uy > tol * max(1.0, math.hypot(vx, vy) + abs(w))


def overlapping_pairs(c_W: np.ndarray, robot_radius: float, margin_m: float = TRANSIT_MARGIN_M
                      ) -> list[tuple[int, int]]:
    """Index pairs of pre-contact poses too close for two robots to stand there: their disks come
    closer than `margin_m` (the transit planner's margin, which it keeps between robots too: a
    closer pair is a mode no transit reaches)."""
    d = np.linalg.norm(c_W[:, None, :] - c_W[None, :, :], axis=2)
    I, J = np.nonzero(np.triu(d < 2 * robot_radius + margin_m, 1))
    return list(zip(I.tolist(), J.tolist()))
