"""A pushing mode in world terms for people and tools: robots assigned to contacts, forces, wrench."""
from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from pichs_drake.errors import InfeasibleModeError
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.solve import Mode, ModeConfig, solve_mode
from pichs_drake.modes.transit import planner_for
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene


def assign_robots(scene: Scene, centres_W: np.ndarray, robots: Sequence[str] | None = None,
                  prefer: Sequence[str] = (), slack_m: float = 0.0) -> list[str]:
    """Robots for the pre-contact centres (one each, in centre order), from `robots` (default: the
    whole team; those left out stay where they stand).

    `prefer` (robots that did not push last: they can travel while the last push runs) and
    `slack_m` [m]: the best assignment of preferred robots only is taken when its longest transit
    (a sub-team travels at once: its robots are ready when the farthest arrives) is at most slack_m
    longer than that of the best of all.

    Of every assignment of distinct robots (n!/(n-k)! of them: 24 for 4 robots on 4 contacts) the
    one of least total transit length (the team moves one robot after another, so that is its
    transit time), ties by the least longest one, then by the team's order: exact. A robot's
    transit length is the transit planner's (`TransitPlanner.transit_length`, among the
    obstacles), inf to a centre it cannot get to; an assignment that leaves a robot standing where
    a chosen robot must stand (their disks closer than the transit margin) is none. When no
    assignment is finite, the straight-line distances decide (the transit then says why)."""
    team = [scene.robot(n) for n in robots] if robots is not None else list(scene.robots)
    centres_W = np.asarray(centres_W, float).reshape(-1, 2)
    k, n = len(centres_W), len(team)
    if k > n:
        raise InfeasibleModeError(f"a mode with {k} contacts needs {k} robots, the team has {n}")
    perms = np.array(list(itertools.permutations(range(n), k)), dtype=int).reshape(-1, k)
    r_rob = max(r.radius for r in team)
    at = np.array([r.pose[:2] for r in team], float)
    gap = np.linalg.norm(at[:, None, :] - centres_W[None, :, :], axis=2)  # (n, k) straight lines
    planner = planner_for(scene)
    cost = np.array([[planner.transit_length(r.name, c) for c in centres_W] for r in team]).reshape(n, k)
    blocks = (gap < np.array([r.radius for r in team])[:, None] + r_rob + ct.TRANSIT_MARGIN_M).any(axis=1)
    chosen = np.zeros((len(perms), n), bool)
    chosen[np.arange(len(perms))[:, None], perms] = True
    left_in_the_way = (blocks[None, :] & ~chosen).any(axis=1)
    legs = cost[perms, np.arange(k)]
    total = np.where(left_in_the_way, np.inf, legs.sum(axis=1))
    if not np.isfinite(total).any():
        legs = gap[perms, np.arange(k)]
        total = legs.sum(axis=1)
    longest = legs.max(axis=1, initial=0.0)
    best = int(np.lexsort((np.arange(len(perms)), longest, total))[0])
    if prefer and slack_m >= 0 and np.isfinite(total[best]):
        liked = [i for i, r in enumerate(team) if r.name in set(prefer)]
        alt = np.where(np.isin(perms, liked).all(axis=1), total, np.inf)  # preferred robots only
        b2 = int(np.lexsort((np.arange(len(perms)), longest, alt))[0])
        if np.isfinite(alt[b2]) and longest[b2] <= longest[best] + slack_m:
            best = b2
    return [team[i].name for i in perms[best]]


def mode_robots(scene: Scene, o: Obstacle, mode: Mode, standoff_m: float, robots: Sequence[str] | None = None,
                prefer: Sequence[str] = (), slack_m: float = 0.0) -> list[str]:
    """The robots that take a mode's contacts (in contact order), from `robots` (default: the
    whole team; the others are left free): `assign_robots` to its pre-contact centres (for the
    largest radius among them; `prefer`, `slack_m`: see there)."""
    team = [scene.robot(n) for n in robots] if robots is not None else list(scene.robots)
    c_W = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B),
                                  max(r.radius for r in team), standoff_m)
    return assign_robots(scene, c_W, [r.name for r in team], prefer, slack_m)


def mode_report(scene: Scene, name: str, twist_W: np.ndarray, cfg: ModeConfig | None = None):
    """(JSON-ready dict of the mode, drawing data) for obstacle `name` and world twist `twist_W`."""
    cfg = cfg or ModeConfig()
    o = scene.obstacle(name)
    th = o.pose[2]
    v_B = mech.twist_to_body(twist_W, th)
    mode = solve_mode(scene, o, v_B, cfg)
    R = geo.rot2(th)
    p_W = geo.transform_points(o.pose, mode.points_B)
    n_W = mode.normals_B @ R.T
    f_W = mode.forces_B @ R.T
    r_rob = max(r.radius for r in scene.robots)
    who = mode_robots(scene, o, mode, cfg.standoff_m)
    result = {
        "obstacle": name,
        "twist_world": [float(x) for x in twist_W],
        "twist_body": [float(x) for x in v_B],
        "friction_wrench": [float(x) for x in mech.wrench_to_world(mode.friction_B, th)],
        "J_F": mode.J_F,
        "J_MF": mode.J_MF,
        "contacts": [{"robot": r, "point": p.tolist(), "normal": n.tolist(), "force": f.tolist()}
                     for r, p, n, f in zip(who, p_W, n_W, f_W)],
        "solve_ms": round(mode.solve_ms, 3),
    }
    cand = ct.boundary_candidates(o, cfg.spacing_m, cfg.max_candidates)
    drawing = (geo.transform_points(o.pose, cand.p_B),
               ct.reachable_mask(scene, o, cand, r_rob, cfg.standoff_m), ct.useful_mask(cand, v_B))
    return result, drawing


def intent_sweep(scene: Scene, name: str, n: int = 12, speed_mps: float = 0.3, rotation_radps: float = 0.0,
                 cfg: ModeConfig | None = None) -> list[dict]:
    """Best modes for `n` translation directions (world frame, evenly over 360 deg) of obstacle
    `name`: angle_deg, J_F, J_MF, contacts (None where no reachable contact can push)."""
    cfg = cfg or ModeConfig()
    o = scene.obstacle(name)
    out = []
    for k in range(n):
        a = 2 * math.pi * k / n
        v_W = np.array([speed_mps * math.cos(a), speed_mps * math.sin(a), rotation_radps])
        try:
            m = solve_mode(scene, o, mech.twist_to_body(v_W, o.pose[2]), cfg)
            out.append({"angle_deg": math.degrees(a), "J_F": m.J_F, "J_MF": m.J_MF, "contacts": len(m.contacts)})
        except InfeasibleModeError:
            out.append({"angle_deg": math.degrees(a), "J_F": None, "J_MF": None, "contacts": None})
    return out
