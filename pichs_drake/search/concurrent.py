"""Concurrent pushes: a plan's consecutive pushes grouped into stages that run at the same time.

The search validates pushes one after another; with more robots than a push needs (a light box
takes one robot of four), two pushes often involve disjoint sub-teams far apart. `stage_plan`
groups consecutive pushes: push k joins the stage of the pushes before it when, for every push m
already in that stage,

* their robots are disjoint and their obstacles differ;
* neither depends on the other: no body that m moved (more than 1 cm or 0.02 rad, from its
  predicted poses) is k's obstacle, a side of k's gap, a body k moved, or one of k's robots, and
  the other way round (so k's start poses are those after m only for bodies m did not move);
* their swept regions (`Sweep`: every obstacle each moves, as the hull of its footprints before
  and after, the pushing robots' disks at their pre-contact and final poses, and their transit
  paths inflated by their radii) are at least `concurrent_margin_m` apart;
* when those regions come closer than `concurrent_joint_m` (their bodies could interact), or when
  a member's validated success may rest on the passage test (`passage_dependent`: the face beyond
  its gap joining the start's face depends on the whole scene, so on what the other pushes have
  done by then), one EvalSim rollout of the stage with k (`EvalSim.rollout_joint`: every push by
  its own controller, in one simulation) reproduces every member's success (`joint_ok`), else k
  starts a new stage.

Robots that wait need not wait idle: a push whose robots push nothing in the stage before it, whose
obstacle that stage does not move, and whose robots' pre-contact disks stay `concurrent_margin_m`
clear of that stage's swept regions (`waits_clear`) is marked `ahead`: its robots travel to their
pre-contact poses while the stage before runs (the execution sends them), so its transit overlaps it.

A stage's time is its longest member's (transit + push + settle, less an `ahead` push's transit
that overlapped the stage before: `plan.plan_time_s`). The
predicted poses of the stage's last push are the state after the whole stage (the members do not
touch each other's bodies), so the plan's end state is unchanged.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import shapely

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.search.plan import PushTask

MOVED_M, MOVED_RAD = 0.01, 0.02  # [m], [rad] a body moved in a push when its predicted pose differs more


@dataclass(frozen=True)
class Sweep:
    """What one push occupies: `region` (a shapely geometry [m]), the bodies it moves (`moved`:
    obstacles and robots whose poses change) and its robots."""

    region: object
    moved: frozenset
    robots: frozenset

    def distance(self, other: "Sweep") -> float:
        """The least distance between the two regions [m] (0 when they overlap)."""
        return float(self.region.distance(other.region))


def _moved(a, b) -> bool:
    return math.dist(a[:2], b[:2]) > MOVED_M or abs(geo.wrap_angle(a[2] - b[2])) > MOVED_RAD


def push_sweep(before: Scene, after: Scene, task: PushTask) -> Sweep:
    """The swept region of `task` run from `before` to its predicted `after`."""
    moved = {o.name for o in before.obstacles if _moved(o.pose, after.obstacle(o.name).pose)} | {task.obstacle}
    moved |= {r.name for r in before.robots if _moved(r.pose, after.robot(r.name).pose)}
    parts = []
    for name in sorted(moved):
        if any(o.name == name for o in before.obstacles):
            parts += [geo.footprint(before.obstacle(name)), geo.footprint(after.obstacle(name))]
    paths = []
    for name in task.robots:
        r = before.robot(name)
        pts = [tuple(q) for q in task.transit.get(name, [])] or [tuple(r.pose[:2])]
        parts += [shapely.Point(pts[-1]).buffer(r.radius), shapely.Point(after.robot(name).pose[:2]).buffer(r.radius)]
        paths.append(shapely.LineString([r.pose[:2], *pts]).buffer(r.radius))  # pts has one point at least
    region = shapely.unary_union([shapely.unary_union(parts).convex_hull, *paths])
    return Sweep(region, frozenset(moved), frozenset(task.robots))


def independent(a: PushTask, sa: Sweep, b: PushTask, sb: Sweep) -> bool:
    """Whether pushes `a` and `b` (with their sweeps) involve disjoint robots and obstacles and
    neither moves a body the other pushes, opens a gap beside, moves or pushes with."""
    if sa.robots & sb.robots or a.obstacle == b.obstacle:
        return False
    touches_b = {b.obstacle, *b.gap, *sb.moved, *b.robots}
    touches_a = {a.obstacle, *a.gap, *sa.moved, *a.robots}
    return not (sa.moved & touches_b or sb.moved & touches_a)


def waits_clear(scene: Scene, sweeps: list[Sweep], obstacle: str, pre_W: dict, margin_m: float) -> bool:
    """Whether the robots of a push of `obstacle` can travel to their pre-contact centres `pre_W`
    ({robot: (x, y)} [m]) and wait there while the pushes of `sweeps` run: none of them pushes in
    those, none of those moves `obstacle` (so its pre-contact poses stay where they are), and every
    waiting disk stays `margin_m` clear of their swept regions."""
    if not sweeps or not pre_W:
        return False
    busy = frozenset().union(*(w.robots for w in sweeps))
    moved = frozenset().union(*(w.moved for w in sweeps))
    if busy & set(pre_W) or obstacle in moved:
        return False
    region = shapely.unary_union([w.region for w in sweeps])
    return all(region.distance(shapely.Point(c)) >= scene.robot(k).radius + margin_m for k, c in pre_W.items())


def passage_dependent(task: PushTask, target_m: float) -> bool:
    """Whether the push's validated success may rest on its passage test (the face beyond its gap
    joined the start's face: a test of the whole scene) rather than on its own bodies: it has that
    test (a far side, no escape) and its gap ended narrower than `target_m` (W + safety margin)."""
    after = task.predicted.get("gap_width_after")
    return task.escape is None and task.beyond_side is not None and (after is None or after < target_m - 1e-9)


def stage_plan(root: Scene, plan: list[PushTask], margin_m: float, joint_m: float,
               joint_ok: Callable[[Scene, list[PushTask]], bool] | None = None,
               target_m: float | None = None) -> tuple[list[PushTask], int]:
    """The plan (from state `root`) with every push's `stage` set (module docstring), and how many
    joint rollouts `joint_ok(stage start state, the stage's pushes) -> bool` were asked for (None:
    pushes that need one are never grouped). `target_m`: the width [m] a gap must reach (W + the
    safety margin) for `passage_dependent`; None: pushes are never passage dependent. A push
    without a predicted state (not simulated) is a stage of its own."""
    states = [root]
    for t in plan:
        states.append(states[-1].with_poses(t.predicted.get("poses", {})))
    sweeps = [push_sweep(states[k], states[k + 1], t) if t.predicted.get("poses") else None
              for k, t in enumerate(plan)]
    out: list[PushTask] = []
    members: list[int] = []
    before: list[int] = []  # the stage before the current one
    stage, joints = -1, 0
    for k, t in enumerate(plan):
        join = bool(members) and sweeps[k] is not None and all(sweeps[m] is not None for m in members)
        if join:
            join = all(independent(plan[m], sweeps[m], t, sweeps[k]) and sweeps[m].distance(sweeps[k]) >= margin_m
                       for m in members)
        dependent = target_m is not None and any(passage_dependent(plan[i], target_m) for i in members + [k])
        if join and (dependent or any(sweeps[m].distance(sweeps[k]) < joint_m for m in members)):
            if joint_ok is None:
                join = False
            else:
                joints += 1
                join = joint_ok(states[members[0]], [plan[m] for m in members] + [t])
        if join:
            members.append(k)
        else:
            stage, members, before = stage + 1, [k], members
        ahead = bool(before) and sweeps[k] is not None and all(sweeps[m] is not None for m in before) and \
            waits_clear(states[k], [sweeps[m] for m in before], t.obstacle, task_precontact_W(t), margin_m)
        out.append(replace(t, stage=stage, ahead=ahead))
    return out, joints


def task_precontact_W(task: PushTask) -> dict:
    """{robot: pre-contact centre [m]} of `task`: its transit's last waypoint (the
    transit planner ends each robot's path there)."""
    return {k: tuple(v[-1]) for k, v in task.transit.items() if len(v)}
