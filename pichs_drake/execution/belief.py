"""What the execution learns from a push: the planner's belief of the obstacles' masses."""
from __future__ import annotations

import math
from dataclasses import replace

from pichs_drake.execution.config import ExecConfig
from pichs_drake.scene.model import Scene
from pichs_drake.search.plan import PushTask


def adapt_belief(model: Scene, belief: Scene, task: PushTask, before: Scene, after: Scene,
                 cfg: ExecConfig) -> tuple[Scene, str | None]:
    """The planner's belief after one push. When its obstacle moved less than adapt_stuck_fraction
    of the displacement EvalSim predicted, the world resists more than the model: that obstacle is
    believed adapt_mass_factor heavier, every other movable one adapt_global_factor heavier (what
    the push shows of the floor's friction and the robots' force holds for every box), each at most
    adapt_max_factor times its mass in `model`. Returns (belief, why or None)."""
    name = task.obstacle
    pred = task.predicted.get("poses", {}).get(name)
    if pred is None:
        return belief, None
    p0, p1 = before.obstacle(name).pose, after.obstacle(name).pose
    want, got = math.dist(pred[:2], p0[:2]), math.dist(p1[:2], p0[:2])
    m0, m = model.obstacle(name).mass, belief.obstacle(name).mass
    if want < 0.05 or got >= cfg.adapt_stuck_fraction * want or m >= cfg.adapt_max_factor * m0 - 1e-9:
        return belief, None

    def heavier(o):
        if o.name != name and not o.movable:
            return o
        k = cfg.adapt_mass_factor if o.name == name else cfg.adapt_global_factor
        return replace(o, mass=min(o.mass * k, cfg.adapt_max_factor * model.obstacle(o.name).mass))

    belief = replace(belief, obstacles=tuple(heavier(o) for o in belief.obstacles))
    m_new = belief.obstacle(name).mass
    rest = f", the others {cfg.adapt_global_factor:g}x heavier" if cfg.adapt_global_factor != 1.0 else ""
    return belief, f"{name} moved {got:.2f} m of {want:.2f} m: planning with {m_new / m0:.2g}x its mass{rest}"
