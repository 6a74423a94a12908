"""A replan's first try: the rest of the plan the world departed from, validated again from the
observed state (Pichs.plan with `hint`). A push of it that fails from there (its robots' pre-contact
pose taken or cut off by a body that moved a centimetre, its obstacle not where it was planned) is
replaced by the first of the search's own candidates for that obstacle and gap that succeeds
(`Pichs.alternatives`). When the pushes still open the corridor, the replan needs no
search; the execution's next push starts at once instead of after a search in clutter. When they
do not, the pushes validated before the first that failed (or before the hint ran out) are a
`Prefix`: the search then starts from where they leave the scene as well as from the observed
state, so a plan that went wrong near its end is not searched again from scratch."""
from __future__ import annotations

import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from pichs_drake.scene.model import Scene
from pichs_drake.search.lookahead import far_side_samples
from pichs_drake.search.plan import Budget, PushTask, SearchResult, make_task


@dataclass(frozen=True)
class Prefix:
    """The hint's pushes validated again, in order, before the first that failed: the state they
    leave (corridor closed, the vehicle's ends free), the tasks and their cost chi [s]."""

    state: Scene
    tasks: list
    chi: float


def repair(planner, root: Scene, hint: list[PushTask], budget: Budget
           ) -> tuple[SearchResult | None, int, Prefix | None]:
    """The pushes of `hint` (the rest of a plan), in order, each rolled out again from the state
    the one before leaves (`root`: the corridor closed, the vehicle's ends free: Pichs.plan's
    tests), as the search validates a candidate (its contacts, twist, robots, gap and success
    tests), stopping once the corridor is open; a push that fails there is replaced by the first
    of `planner.alternatives` (at most modes_per_obstacle rollouts) that succeeds.
    (SearchResult, rollouts, None) when every push needed succeeds, leaves the vehicle's ends free
    and the corridor opens; else (None, rollouts, the Prefix validated before the failure, or None
    when not even the first push holds). Pushes along a passage are not repaired (their escape is
    measured from where the obstacle was planned to be): a hint with one is declined."""
    t0, s, tasks, sims, chi, opened = time.perf_counter(), root, [], 0, 0.0, False
    if any(t.escape is not None for t in hint):
        return None, 0, None

    def prefix() -> Prefix | None:
        return Prefix(s, list(tasks), chi) if tasks else None

    for t in hint:
        if budget.out_of_time() or sims >= budget.sim_calls:
            return None, sims, prefix()
        mode = SimpleNamespace(points_B=np.array([p for p, _ in t.contacts_B], float),
                               normals_B=np.array([n for _, n in t.contacts_B], float))
        samples = None if t.beyond_side is None else far_side_samples(s, t.beyond_side, planner.goal_width(s))
        res = planner.rollout_job(s, t.obstacle, t.twist_W, mode, list(t.robots), t.gap[1], samples, None, t.route)
        sims += int(res.simulated)
        intent, robots, route, escape = SimpleNamespace(label=t.intent, twist_W=t.twist_W), list(t.robots), t.route, None
        if not res.success:
            cands, samples, route = planner.alternatives(s, t)
            for it, m, rb, _, esc in cands:
                if budget.out_of_time() or sims >= budget.sim_calls:
                    return None, sims, prefix()
                if tuple(it.twist_W) == tuple(t.twist_W) and list(rb) == robots and \
                        m.points_B.shape == mode.points_B.shape and np.allclose(m.points_B, mode.points_B):
                    continue  # the push that just failed
                res = planner.rollout_job(s, t.obstacle, it.twist_W, m, list(rb), t.gap[1], samples, esc, route)
                sims += int(res.simulated)
                if res.success:
                    intent, mode, robots, escape = it, m, list(rb), esc
                    break
            if not res.success:
                return None, sims, prefix()
        child = s.with_poses(res.final_poses)
        q = planner.goal_wccg(child).query(corridor=False)
        if not (q.start_free and q.goal_free):
            return None, sims, prefix()
        tasks.append(make_task(t.obstacle, t.gap, intent, mode, robots, res, t.beyond_side, route, escape))
        chi += res.time_s + planner.cfg.alpha_s_per_J * res.effort
        s, opened = child, q.connected
        if opened:
            break
    if not opened:
        return None, sims, prefix()
    staged, joints = planner.staged(root, tasks)
    return SearchResult("success", staged, s, time.perf_counter() - t0, sims + joints, 0, len(tasks) + 1,
                        reason="the rest of the plan, validated again from here", cost=chi), sims, None
