"""`pichs plan` and the demo: search, execute in the world, drive the vehicle, report.

The JSON report (`plan_report`) has the fields the command line promises (status,
planning_time_s, execution_time_s, sim_calls, pushes, expansions, visited, replans, plan,
final_poses, vehicle_reached_goal) plus a few more (reason, mode_solves, table_hits,
vehicle_touched, corridor_exists, replan_time_s, plan_cost, plan_time_s: the plan's predicted time,
each stage of concurrent pushes counted as its longest push, and each plan entry's `stage`; after an
execution clearing_time_s, replan_reasons, executed, execution_reason, vehicle_touched_body; from
`run_plan` wall_time_s).

plan_cost [s] is the plan's chi, the paper's objective as the search defines it: the sum over its
pushes of the EvalSim-predicted time (transit, push, settle) plus alpha_s_per_J times the effort
[J]; null when there is no plan or its pushes were not simulated (rec-namo)."""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from pichs_drake.apps.controllers import ControllerSet
from pichs_drake.errors import InputError
from pichs_drake.evalsim.pool import available_cores
from pichs_drake.execution.runner import ExecResult, ExecutionRunner, perturbed
from pichs_drake.scene.model import Scene
from pichs_drake.search.baselines import PLANNERS
from pichs_drake.search.plan import SearchResult, plan_cost
from pichs_drake.viz.meshcat_viz import Recording

OK_STATUSES = ("success", "already_clear")


@dataclass
class RunOptions:
    """The options of `pichs plan` (and of one `pichs bench` job). None: the controller set's value
    (search.yaml's presearch, mode_table, heuristic_weight, time_limit_s; execution.yaml's seed and
    mismatch)."""

    method: str = "pichs"
    presearch: bool | None = None
    mode_table: bool | None = None
    heuristic_weight: float | None = None  # [-] PICHS's f = chi + weight * min_g Cost(g) (1: the paper's f)
    time_limit_s: float | None = None  # [s]
    seed: int | None = None
    execute: bool = True
    mismatch: float | None = None  # [-]
    oracle: bool = False  # plan with the execution world's (perturbed) physics, as a planner that knew the
    # world would: what any method could do under the mismatch at best (the world stays the same)
    html: str | None = None
    figures: str | None = None
    controllers: ControllerSet = field(default_factory=ControllerSet.load)  # every parameter (default: the shipped set)

    def search(self):
        """The set's SearchConfig with these options applied."""
        return _given(self.controllers.search, time_limit_s=self.time_limit_s, presearch=self.presearch,
                      mode_table=self.mode_table, heuristic_weight=self.heuristic_weight)

    def execution(self):
        """The set's ExecConfig with these options applied."""
        return _given(self.controllers.execution, mismatch=self.mismatch, seed=self.seed)


def search_rules(cfg) -> dict:
    """The rules a planner with SearchConfig `cfg` runs under (results.csv's time_limit_s,
    max_sim_calls, rollouts_per_round and rollout_workers: the processes a round of rollouts runs
    in, `workers` or one per core where it runs)."""
    return {"time_limit_s": cfg.time_limit_s, "max_sim_calls": cfg.max_sim_calls,
            "rollouts_per_round": cfg.rollouts_per_round, "rollout_workers": cfg.workers or available_cores()}


def _given(cfg, **values):
    """`cfg` with the values that are not None."""
    return replace(cfg, **{k: v for k, v in values.items() if v is not None})


def _poses(obstacles) -> dict[str, list[float]]:
    return {o.name: list(map(float, o.pose)) for o in obstacles}


def plan_report(res: SearchResult, ex: ExecResult | None = None, final_poses: dict | None = None,
                controllers: ControllerSet | None = None, alpha_s_per_J: float | None = None) -> dict:
    """The report of a run (a JSON-ready dict): the search's result, and the execution's when
    there was one. `final_poses` ({name: pose}) overrides the poses reported (default: the
    execution's measured ones, else the plan's predicted end state); `controllers`: the set that
    ran (its path and hash: `controllers`); `alpha_s_per_J` [s/J]: the planner's effort weight, for
    plan_cost (default: the set's; without either, plan_cost is null)."""
    rep = {"status": res.status, "reason": res.reason, "planning_time_s": round(res.planning_time_s, 3),
           "execution_time_s": 0.0, "sim_calls": res.sim_calls, "pushes": res.pushes,
           "expansions": res.expansions, "visited": res.visited, "replans": 0,
           "mode_solves": res.mode_solves, "table_hits": res.table_hits,
           "plan": [t.to_json() for t in res.plan], "final_poses": _poses(res.state.obstacles),
           "vehicle_reached_goal": False, "vehicle_touched": False, "corridor_exists": res.status == "already_clear",
           "replan_time_s": 0.0, "plan_time_s": round(res.plan_time_s, 3)}
    if ex is not None:
        rep.update({
            "status": res.status if (ex.status == "success" and res.status == "already_clear") else ex.status,
            "execution_time_s": round(ex.execution_time_s, 3), "replans": ex.replans,
            "clearing_time_s": round(ex.clearing_time_s, 3), "replan_reasons": ex.replan_reasons,
            "sim_calls": res.sim_calls + ex.sim_calls, "pushes": len(ex.executed),
            "executed": [t.to_json() for t in ex.executed], "execution_reason": ex.reason,
            "final_poses": {k: list(map(float, v)) for k, v in ex.final_poses.items()},
            "vehicle_reached_goal": ex.vehicle_reached_goal, "vehicle_touched": ex.vehicle_touched,
            "vehicle_touched_body": ex.vehicle_touched_body, "corridor_exists": ex.corridor_exists,
            "replan_time_s": round(ex.replan_time_s, 3)})
    if final_poses is not None:
        rep["final_poses"] = {k: list(map(float, v)) for k, v in final_poses.items()}
    if controllers is not None:
        rep["controllers"] = controllers.provenance()
    if alpha_s_per_J is None and controllers is not None:
        alpha_s_per_J = controllers.search.alpha_s_per_J
    rep["plan_cost"] = None if alpha_s_per_J is None else _plan_cost(res, alpha_s_per_J)
    return rep


def run_plan(scene: Scene, opt: RunOptions, progress=None, written: list | None = None) -> dict:
    """The whole pipeline on one scene; returns the report (a JSON-ready dict, with `wall_time_s`
    [s]: the whole run's wall time, planning, execution, replans and the files written). Each file
    it writes (figures, recording) is appended to `written`, if given."""
    t0 = time.perf_counter()
    rep = _run_plan(scene, opt, progress, [] if written is None else written)
    rep["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return rep


def _run_plan(scene: Scene, opt: RunOptions, progress, written: list) -> dict:
    if opt.method not in PLANNERS:
        raise InputError(f"unknown method {opt.method!r} (choose from {', '.join(PLANNERS)})")
    cs = opt.controllers
    exec_cfg = opt.execution()
    if opt.oracle and exec_cfg.mismatch:  # the planner's model is the world: nothing left to mismatch
        scene = perturbed(scene, exec_cfg.mismatch, exec_cfg.seed)
        exec_cfg = replace(exec_cfg, mismatch=0.0)
    planner = PLANNERS[opt.method](scene, opt.search(), eval_cfg=cs.evalsim)
    say = progress or (lambda d: None)
    say({"phase": "planning"})
    res = planner.plan(progress=lambda d: say({"phase": "planning", **d}))
    if opt.figures and res.ranked:
        from pichs_drake.viz.plan_plot import save_ranked_gaps_png

        written.append(save_ranked_gaps_png(scene, res.ranked, Path(opt.figures) / "ranked_gaps.png"))
    alpha = planner.cfg.alpha_s_per_J
    if not opt.execute:
        return plan_report(res, controllers=cs, alpha_s_per_J=alpha)
    if res.status not in OK_STATUSES:  # nothing to execute: nothing moved
        return plan_report(res, final_poses={o.name: o.pose for o in scene.obstacles}, controllers=cs,
                           alpha_s_per_J=alpha)
    say({"phase": "executing"})
    rec = Recording(opt.html, scene.workspace.size)
    runner = ExecutionRunner(scene, planner, exec_cfg, meshcat=rec.meshcat)
    rec.start(runner.station.visualizer)
    ex = runner.run(res, progress=lambda d: say({"phase": "executing", **d}))
    if rec.save() is not None:
        written.append(Path(opt.html))
    if opt.figures:
        from pichs_drake.viz.plan_plot import save_snapshot_strip_png

        states = [scene] + ex.snapshots
        titles = ["start"] + [f"after push {k + 1} ({t.obstacle})" for k, t in enumerate(ex.executed)]
        written.append(save_snapshot_strip_png(states, titles, Path(opt.figures) / "snapshots.png"))
    return plan_report(res, ex, controllers=cs, alpha_s_per_J=alpha)


def _plan_cost(res: SearchResult, alpha_s_per_J: float) -> float | None:
    """The planned cost chi [s] of a found plan (`search.plan.plan_cost`, rounded to 1 ms); None
    when the search found none or its pushes carry no EvalSim prediction (rec-namo)."""
    if res.status not in OK_STATUSES:
        return None
    c = plan_cost(res.plan, alpha_s_per_J)
    return None if c is None else round(c, 3)
