"""One candidate end to end, as `pichs evalsim` runs it: the frontier gap beside the obstacle, the
best mode for the intent, robots assigned to the contacts, the rollout (optionally recorded)."""
from __future__ import annotations

import numpy as np

from pichs_drake import contacts as ct
from pichs_drake import mechanics as mech
from pichs_drake.errors import NoFrontierGapError
from pichs_drake.evalsim import EvalResult, EvalSim
from pichs_drake.mode_report import assign_robots
from pichs_drake.modes import ModeConfig, solve_mode
from pichs_drake.scene import Scene
from pichs_drake.wccg import WCCG


def gap_beside(scene: Scene, obstacle: str):
    """The narrowest frontier gap with `obstacle` on one side."""
    q = WCCG(scene).query(corridor=False)
    gaps = [g for g in q.frontier_gaps if obstacle in g.bridge.obstacles]
    if not gaps:
        raise NoFrontierGapError(f"{obstacle} borders no frontier gap of {scene.name}"
                                 + (" (the corridor is already open)" if q.connected else ""))
    return min(gaps, key=lambda g: g.width)


def evalsim_candidate(scene: Scene, obstacle: str, twist_W: np.ndarray, html: str | None = None,
                      cfg: ModeConfig | None = None) -> EvalResult:
    """Roll out pushing `obstacle` with world twist `twist_W` beside its narrowest frontier gap in EvalSim.

    Solves the mode, assigns robots to its contacts; with `html`, also saves a meshcat recording there."""
    cfg = cfg or ModeConfig()
    gap = gap_beside(scene, obstacle)
    names = gap.bridge.obstacles
    other = names[1] if names[0] == obstacle else names[0]
    o = scene.obstacle(obstacle)
    mode = solve_mode(scene, o, mech.twist_to_body(twist_W, o.pose[2]), cfg)
    centres = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B),
                                      max(r.radius for r in scene.robots), cfg.standoff_m)
    robots = assign_robots(scene, centres)
    meshcat = None
    if html:
        from pichs_drake.viz import meshcat_viz

        meshcat = meshcat_viz.start_meshcat()
    ev = EvalSim(scene, meshcat=meshcat)
    if meshcat is not None:
        from pichs_drake.viz import meshcat_viz

        meshcat_viz.set_top_camera(meshcat, scene.workspace.size)
        ev.station.visualizer.StartRecording(False)
    res = ev.rollout(obstacle, twist_W, mode, robots, (obstacle, other))
    if meshcat is not None:
        from pichs_drake.viz import meshcat_viz

        meshcat_viz.save_recording_html(meshcat, ev.station.visualizer, html)
    return res


def frontier_candidates(scene: Scene, n_gaps: int = 3, n_intents: int = 1):
    """(obstacle, other side, intent, mode, robots) for the first movable obstacle of each of the
    first `n_gaps` frontier gaps and its best `n_intents` intents: the candidates a search would
    try first (used by the benchmarks)."""
    from pichs_drake.errors import PichsError
    from pichs_drake.intents import best_modes_for_gap

    out = []
    for g in WCCG(scene).query(corridor=False).frontier_gaps[:n_gaps]:
        if not g.movable:
            continue
        name = g.movable[0]
        o = scene.obstacle(name)
        other = g.bridge.obstacles[1] if g.bridge.obstacles[0] == name else g.bridge.obstacles[0]
        try:
            best = best_modes_for_gap(scene, o, g)
        except PichsError:
            continue
        for it, mode in best[:n_intents]:
            c = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B),
                                        max(r.radius for r in scene.robots), ModeConfig().standoff_m)
            out.append((name, other, it, mode, assign_robots(scene, c)))
    return out
