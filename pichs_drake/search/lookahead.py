"""Kinematic look-ahead for ranking push intents: how far must an obstacle travel along an intent
before the gap it borders opens at W?

The obstacle is moved rigidly along the intent's constant twist in steps; the motion stops at the
first contact with another obstacle, a wall or the vehicle's start or goal disk (what lies beyond
is for the simulation to find out).
After each step the WCCG of the moved scene says whether the face that lay beyond the gap (grid
points of it, taken at W before the push) has joined the start's face at W + margin, or the
corridor exists. This is geometry only; it orders the candidates, EvalSim decides.
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.wccg.graph import WCCG

STEPS_M = (0.2, 0.4, 0.6, 0.8, 1.0, 1.25, 1.5, 1.75, 2.0)  # [m] travel distances tried
SLIDE_EPS_M = 2e-3  # [m] footprints are shrunk this much where a touch is looked for: sliding along a face is free


def moved_pose(pose, twist_W, d_m: float) -> tuple[float, float, float]:
    """Pose after travelling d_m along a constant world twist (the origin's path length)."""
    v = math.hypot(twist_W[0], twist_W[1])
    return tuple(geo.twist_motion(pose, twist_W, d_m / v if v > 1e-9 else 0.0)[0])


def blocking_footprints(scene: Scene, name: str, movable: bool = True) -> list:
    """The footprints obstacle `name` must not run into when it moves: every other obstacle (only
    the fixed ones when `movable` is False) and the vehicle's start and goal disks (kept free)."""
    return _blockers(scene, name, movable)[1]


def _blockers(scene: Scene, name: str, movable: bool = True) -> tuple[list[str | None], list]:
    """blocking_footprints with the names of their obstacles (None for the vehicle's disks)."""
    v = scene.vehicle
    others = [p for p in scene.obstacles if p.name != name and (movable or not p.movable)]
    return [p.name for p in others] + [None, None], \
        [geo.footprint(p) for p in others] + [shapely.Point(c).buffer(v.radius) for c in (v.start, v.goal)]


def _slide(scene: Scene, name: str, twist_W, max_m: float, step_m: float):
    """Obstacle `name` slid rigidly along the twist in step_m steps up to max_m of travel: yields
    (travel [m], pose, what its footprint (shrunk by SLIDE_EPS_M) touches there: indices into
    `_blockers`' lists, or None for the room's wall); the first touch is the last item."""
    o = scene.obstacle(name)
    tree = shapely.STRtree(_blockers(scene, name)[1])
    X, Y = scene.workspace.size
    room = shapely.box(0.0, 0.0, X, Y)
    for k in range(1, int(round(max_m / step_m)) + 1):
        pose = moved_pose(o.pose, twist_W, k * step_m)
        fp = geo.footprint(o, pose).buffer(-SLIDE_EPS_M)
        hits = None if not room.contains(fp) else tree.query(fp, predicate="intersects")
        yield k * step_m, pose, hits
        if hits is None or len(hits):
            return


def walled(scene: Scene, name: str, twist_W, within_m: float = 0.02) -> bool:
    """Whether obstacle `name`, sliding rigidly along the twist, touches a fixed obstacle, the room's
    wall or the vehicle's start or goal disk within within_m [m] (its footprint shrunk by
    SLIDE_EPS_M: sliding along a face it touches is free): it cannot move that way at all, while
    a movable neighbour in the way might still be pushed along."""
    o = scene.obstacle(name)
    fp = geo.footprint(o, moved_pose(o.pose, twist_W, within_m)).buffer(-SLIDE_EPS_M)
    X, Y = scene.workspace.size
    return not shapely.box(0.0, 0.0, X, Y).contains(fp) or \
        any(fp.intersects(q) for q in blocking_footprints(scene, name, movable=False))


def free_widening(scene: Scene, name: str, twist_W, away_W, max_m: float = 1.0, step_m: float = 0.05) -> float:
    """How far [m] obstacle `name` gets away from its gap (its origin's displacement along the unit
    `away_W`) sliding rigidly along the twist before it touches anything (any obstacle, the wall,
    the vehicle's start or goal disk; footprints shrunk by SLIDE_EPS_M), in step_m steps up to
    max_m of travel: what a push cut short by a neighbour can still widen its gap by."""
    p0 = np.asarray(scene.obstacle(name).pose[:2])
    a = np.asarray(away_W, float)
    best = 0.0
    for _, pose, hits in _slide(scene, name, twist_W, max_m, step_m):
        if hits is None or len(hits):
            break
        best = max(best, float((np.asarray(pose[:2]) - p0) @ a))
    return best


def first_blocker(scene: Scene, name: str, twist_W, max_m: float = 1.0, step_m: float = 0.05) -> str | None:
    """The movable obstacle that obstacle `name`, sliding rigidly along the twist, runs into first
    within max_m of travel (footprints shrunk by SLIDE_EPS_M; the one nearest its centre when it
    meets several at once); None when it meets nothing, or the wall, a fixed obstacle or the
    vehicle's start or goal disk first: what a push of another obstacle could free."""
    names, _ = _blockers(scene, name)
    for _, pose, hits in _slide(scene, name, twist_W, max_m, step_m):
        if hits is None:
            return None
        if len(hits):
            met = [scene.obstacle(names[i]) if names[i] is not None else None for i in hits]
            if any(m is None or not m.movable for m in met):
                return None
            return min(met, key=lambda m: math.dist(m.pose[:2], pose[:2])).name
    return None


def far_side_samples(scene: Scene, far_point, width: float, cell_m: float = 0.1) -> np.ndarray | None:
    """Grid points of the face beyond a gap (the face of its far-side probe at `width`); None when
    the probe is not free (a side plugged by further obstacles)."""
    X, Y = scene.workspace.size
    gx, gy = np.meshgrid(np.arange(0.5 * cell_m, X, cell_m), np.arange(0.5 * cell_m, Y, cell_m))
    P = np.column_stack([gx.ravel(), gy.ravel()])
    w = WCCG(scene, width)
    far = np.asarray(far_point, float)
    if w.face_ids(far[None])[0] < 0:
        return None
    ids = w.face_ids(P, ref=far)
    return P[ids == 0]


class PassageTest:
    """Whether the start's face at `width` reaches any of `samples` (the face that lay beyond a gap,
    see far_side_samples), or the corridor exists, in scenes that differ from `scene` only in poses:
    the gap is open. The clearance graph is built once and updated with what moved (a running push
    asks this every few checks)."""

    def __init__(self, scene: Scene, samples: np.ndarray, width: float):
        self._w = WCCG(scene, width)
        self._samples = samples
        self._poses = {o.name: o.pose for o in scene.obstacles}

    def __call__(self, scene: Scene) -> bool:
        moved = {o.name: o.pose for o in scene.obstacles if o.pose != self._poses[o.name]}
        if moved:
            self._w.update(moved)
            self._poses.update(moved)
        if self._w.query(corridor=False).connected:
            return True
        return bool(len(self._samples) and (self._w.face_ids(self._samples) == 0).any())


def passage_open(scene: Scene, samples: np.ndarray, width: float) -> bool:
    """PassageTest of one scene."""
    return PassageTest(scene, samples, width)(scene)


def opening_distances(scene: Scene, obstacle: str, gap, twists_W, width: float, samples: np.ndarray | None,
                      steps=STEPS_M) -> list[float]:
    """For each intent twist, the shortest travel in `steps` after which `gap` is open at `width`;
    inf when it does not open before the obstacle would touch something (or within the last step).
    Open: the face beyond (`samples`, from far_side_samples) joins the start's; for a gap whose far
    side is plugged by further obstacles (`samples` None: no face to join), the two sides' distance
    reaches `width`."""
    names = gap.bridge.obstacles
    pair = (obstacle, names[1] if names[0] == obstacle else names[0])
    o = scene.obstacle(obstacle)
    block = shapely.union_all(blocking_footprints(scene, obstacle))
    X, Y = scene.workspace.size
    room = shapely.box(0.0, 0.0, X, Y)

    def one(twist_W) -> float:
        for d in steps:
            pose = moved_pose(o.pose, twist_W, d)
            fp = geo.footprint(o, pose)
            if not room.contains(fp) or fp.intersects(block):
                return math.inf
            moved = scene.with_poses({obstacle: pose})
            if samples is not None and len(samples):
                if passage_open(moved, samples, width):
                    return d
            elif geo.gap_width(moved, pair) >= width:
                return d
        return math.inf

    return [one(t) for t in twists_W]
