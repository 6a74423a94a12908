"""A replan's first try: the rest of the plan the world departed from, validated again from the
observed state (Pichs.plan with `hint`). When it still opens the corridor, the replan needs no
search; the execution's next push starts at once instead of after a search in clutter."""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from pichs_drake.scene.model import Scene
from pichs_drake.search.lookahead import far_side_samples
from pichs_drake.search.plan import Budget, PushTask, SearchResult, make_task


def repair(planner, root: Scene, hint: list[PushTask], budget: Budget) -> tuple[SearchResult | None, int]:
    """The pushes of `hint` (the rest of a plan), in order, each rolled out again from the state
    the one before leaves (`root`: the corridor closed, the vehicle's ends free: Pichs.plan's tests), as the search validates a candidate (its contacts, twist, robots,
    gap and success tests), stopping once the corridor is open. (SearchResult, rollouts) when
    every push needed succeeds, leaves the vehicle's ends free and the corridor opens; else
    (None, rollouts). Pushes along a passage are not repaired (their escape is measured from
    where the obstacle was planned to be): a hint with one is declined."""
    t0, s, tasks, sims, chi, opened = time.perf_counter(), root, [], 0, 0.0, False
    if any(t.escape is not None for t in hint):
        return None, 0
    for t in hint:
        if budget.out_of_time() or sims >= budget.sim_calls:
            return None, sims
        mode = SimpleNamespace(points_B=np.array([p for p, _ in t.contacts_B], float),
                               normals_B=np.array([n for _, n in t.contacts_B], float))
        samples = None if t.beyond_side is None else far_side_samples(s, t.beyond_side, planner.goal_width(s))
        res = planner.rollout_job(s, t.obstacle, t.twist_W, mode, list(t.robots), t.gap[1], samples, None, t.route)
        sims += int(res.simulated)
        if not res.success:
            return None, sims
        child = s.with_poses(res.final_poses)
        q = planner.goal_wccg(child).query(corridor=False)
        if not (q.start_free and q.goal_free):
            return None, sims
        tasks.append(make_task(t.obstacle, t.gap, SimpleNamespace(label=t.intent, twist_W=t.twist_W), mode,
                               list(t.robots), res, t.beyond_side, t.route))
        chi += res.time_s + planner.cfg.alpha_s_per_J * res.effort
        s, opened = child, q.connected
        if opened:
            break
    if not opened:
        return None, sims
    staged, joints = planner.staged(root, tasks)
    return SearchResult("success", staged, s, time.perf_counter() - t0, sims + joints, 0, len(tasks) + 1,
                        reason="the rest of the plan, validated again from here", cost=chi), sims
