"""The first candidates a search would try on a scene: for the frontier gaps beside movable
obstacles, the best modes and the robots that take them (used by `pichs evalsim` and the
benchmarks)."""
from __future__ import annotations

from pichs_drake.errors import NoFrontierGapError, PichsError
from pichs_drake.modes.intents import best_modes_for_gap
from pichs_drake.modes.report import mode_robots
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.scene.model import Scene
from pichs_drake.wccg.graph import WCCG, FrontierGap


def gap_beside(scene: Scene, obstacle: str) -> FrontierGap:
    """The narrowest frontier gap with `obstacle` on one side (raises NoFrontierGapError)."""
    q = WCCG(scene).query(corridor=False)
    gaps = [g for g in q.frontier_gaps if obstacle in g.bridge.obstacles]
    if not gaps:
        raise NoFrontierGapError(f"{obstacle} borders no frontier gap of {scene.name}"
                                 + (" (the corridor is already open)" if q.connected else ""))
    return min(gaps, key=lambda g: g.width)


def frontier_candidates(scene: Scene, n_gaps: int = 3, n_intents: int = 1, with_gap: bool = False,
                        cfg: ModeConfig | None = None):
    """(obstacle, other side, intent, mode, robots) for the first movable obstacle of each of the
    first `n_gaps` frontier gaps and its best `n_intents` intents (and the FrontierGap last, with
    `with_gap`), with the pushing-mode parameters `cfg` (default: the code's)."""
    cfg = cfg or ModeConfig()
    out = []
    for g in WCCG(scene).query(corridor=False).frontier_gaps[:n_gaps]:
        if not g.movable:
            continue
        name = g.movable[0]
        o = scene.obstacle(name)
        try:
            best = best_modes_for_gap(scene, o, g, cfg)
        except PichsError:
            continue
        for it, mode in best[:n_intents]:
            c = (name, g.other(name), it, mode, mode_robots(scene, o, mode, cfg.standoff_m))
            out.append(c + (g,) if with_gap else c)
    return out
