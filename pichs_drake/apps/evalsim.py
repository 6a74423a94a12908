"""`pichs evalsim`: one candidate end to end: the frontier gap beside the obstacle, the best mode
for the intent, the robots that take its contacts, the rollout (optionally recorded)."""
from __future__ import annotations

import numpy as np

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.evalsim.candidates import gap_beside
from pichs_drake.evalsim.rollout import EvalResult, EvalSim
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.report import mode_robots
from pichs_drake.modes.solve import solve_mode
from pichs_drake.scene.model import Scene
from pichs_drake.viz.meshcat_viz import Recording


def evalsim_candidate(scene: Scene, obstacle: str, twist_W: np.ndarray, html: str | None = None,
                      controllers: ControllerSet | None = None, on_check=None) -> EvalResult:
    """Roll out pushing `obstacle` with world twist `twist_W` beside its narrowest frontier gap in
    EvalSim, with the modes, transit, push controller and rollout rules of `controllers` (default:
    the shipped set); with `html`, the rollout is saved there as a Meshcat recording; `on_check`
    as in EvalSim.rollout (the tuning report's log)."""
    cs = controllers or ControllerSet.load()
    gap = gap_beside(scene, obstacle)
    o = scene.obstacle(obstacle)
    mode = solve_mode(scene, o, mech.twist_to_body(twist_W, o.pose[2]), cs.modes)
    robots = mode_robots(scene, o, mode, cs.modes.standoff_m)
    rec = Recording(html, scene.workspace.size)
    ev = EvalSim(scene, cs.evalsim, meshcat=rec.meshcat)
    rec.start(ev.station.visualizer)
    res = ev.rollout(obstacle, twist_W, mode, robots, (obstacle, gap.other(obstacle)), on_check=on_check)
    rec.save()
    return res
