"""A pushing mode in world terms for people and tools: robots assigned to contacts, forces, wrench."""
from __future__ import annotations

import itertools
import math

import numpy as np

from pichs_drake.errors import InfeasibleModeError
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.solve import Mode, ModeConfig, solve_mode
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene


def assign_robots(scene: Scene, centres_W: np.ndarray) -> list[str]:
    """Robots for the pre-contact centres, minimising the total straight-line distance."""
    robots = scene.robots
    best, best_d = None, np.inf
    for perm in itertools.permutations(range(len(robots)), len(centres_W)):
        d = sum(float(np.hypot(*(np.array(robots[i].pose[:2]) - c))) for i, c in zip(perm, centres_W))
        if d < best_d:
            best, best_d = perm, d
    return [robots[i].name for i in best]  # type: ignore[union-attr]


def mode_robots(scene: Scene, o: Obstacle, mode: Mode, standoff_m: float) -> list[str]:
    """The robots that take a mode's contacts (in contact order): the nearest assignment to its
    pre-contact centres (for the team's largest radius)."""
    c_W = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B),
                                  max(r.radius for r in scene.robots), standoff_m)
    return assign_robots(scene, c_W)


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
