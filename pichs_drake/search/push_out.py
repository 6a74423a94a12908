"""Pushing an obstacle out of a region (sl-push's route band, the vehicle's start or goal disk):
fixed directions away from the region, each validated by EvalSim until one clears it."""
from __future__ import annotations

import math

import numpy as np
import shapely

from pichs_drake.errors import PichsError
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.intents import Intent
from pichs_drake.modes.report import mode_robots
from pichs_drake.modes.solve import ModeConfig, solve_mode
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene


def intent_along(o: Obstacle, d_W: np.ndarray, label: str, speed: float = 0.3) -> Intent:
    """A translation of `o` along world direction d_W (unit) at `speed` [m/s]."""
    v = (float(speed * d_W[0]), float(speed * d_W[1]), 0.0)
    return Intent(o.name, v, tuple(mech.twist_to_body(np.array(v), o.pose[2])), label)


def push_out(evalsim, mode_cfg: ModeConfig, s: Scene, o: Obstacle, route, clear_m: float,
             angles_deg=(0.0, 45.0, -45.0), stop=None, max_sims: int | None = None, pool=None, per_round: int = 1):
    """((intent, mode, robots, rollout) or None, rollouts made): push `o` until its footprint is
    clear_m from the polyline `route` (two points or more; a tiny segment for a disk). Directions:
    straight away from the route's nearest point, turned by each of `angles_deg`, then the same on
    the other side; the first EvalSim success in that order wins. `stop() -> bool` (the caller's
    budgets) is asked before each round of rollouts, and at most `max_sims` rollouts are simulated:
    either ends the attempt as a failure.

    With `pool` (a RolloutPool of the planner whose `evalsim` this is: its route test clears the
    vehicle's radius + safety_margin_m / 2, which must be clear_m), the candidates are rolled out
    `per_round` at a time side by side, as the search's are (the first success in order counts,
    every rollout counts as a simulation call); without, one by one here."""
    line = shapely.LineString(route)
    p = np.array(o.pose[:2])
    foot = np.array(line.interpolate(line.project(shapely.Point(p))).coords[0])
    side = p - foot
    if np.linalg.norm(side) < 1e-6:  # on the route: its left first
        a = np.array(route[min(1, len(route) - 1)]) - np.array(route[0])
        side = np.array([-a[1], a[0]])
    side = side / np.linalg.norm(side)

    def off(sc: Scene, name=o.name) -> bool:
        return geo.footprint(sc.obstacle(name)).distance(line) >= clear_m

    def candidates():
        for d in [geo.rotate(sgn * side, math.radians(a)) for sgn in (1.0, -1.0) for a in angles_deg]:
            it = intent_along(o, d, "out-of-route")
            try:
                mode = solve_mode(s, o, np.array(it.twist_B), mode_cfg)
            except PichsError:
                continue
            yield it, mode, mode_robots(s, o, mode, mode_cfg.standoff_m)

    cands = candidates()
    per_round = max(1, int(per_round)) if pool is not None else 1
    sims = 0
    while True:
        if (stop is not None and stop()) or (max_sims is not None and sims >= max_sims):
            break
        n = per_round if max_sims is None else max(1, min(per_round, max_sims - sims))
        batch = [c for _, c in zip(range(n), cands)]
        if not batch:
            break
        if pool is None:
            results = [evalsim.rollout(o.name, np.array(it.twist_W), mode, robots, (o.name, o.name), state=s,
                                       opened=off) for it, mode, robots in batch]
        else:
            results = pool.map([(s, o.name, tuple(it.twist_W), mode, robots, o.name, None, None, list(route))
                                for it, mode, robots in batch])
        sims += sum(r.simulated for r in results)
        for (it, mode, robots), res in zip(batch, results):
            if res.success:
                return (it, mode, robots, res), sims
    return None, sims
