"""`pichs plan` and the demo: search, execute in the world, drive the vehicle, report.

The JSON report has the fields the issue fixes (status, planning_time_s, execution_time_s,
sim_calls, pushes, expansions, visited, replans, plan, final_poses, vehicle_reached_goal) plus
a few more (reason, mode_solves, table_hits, vehicle_touched, corridor_exists)."""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from pichs_drake.config import CONTROLLERS_DIR, load_config
from pichs_drake.execute import ExecConfig, Supervisor
from pichs_drake.scene import Scene
from pichs_drake.search import SearchConfig

OK_STATUSES = ("success", "already_clear")


@dataclass
class RunOptions:
    """The options of `pichs plan` (and of one `pichs bench` job)."""

    method: str = "pichs"
    presearch: bool = True
    mode_table: bool = True
    time_limit_s: float = 100.0
    seed: int = 0
    execute: bool = True
    mismatch: float = 0.0
    html: str | None = None
    figures: str | None = None
    search_config: str | None = None  # None: controllers/search.yaml if present, else the defaults
    exec_config: str | None = None  # None: controllers/execution.yaml if present, else the defaults


def run_plan(scene: Scene, opt: RunOptions, progress=None) -> dict:
    """The whole pipeline on one scene; returns the report (a JSON-ready dict)."""
    from pichs_drake.baselines import PLANNERS

    if opt.method not in PLANNERS:
        from pichs_drake.errors import InputError

        raise InputError(f"unknown method {opt.method!r} (choose from {', '.join(PLANNERS)})")
    cfg = replace(load_config(SearchConfig, _config_file(opt.search_config, "search.yaml")), time_limit_s=opt.time_limit_s,
                  presearch=opt.presearch, mode_table=opt.mode_table)
    planner = PLANNERS[opt.method](scene, cfg)
    say = progress or (lambda d: None)
    say({"phase": "planning"})
    res = planner.plan(progress=lambda d: say({"phase": "planning", **d}))
    report = {"status": res.status, "reason": res.reason, "planning_time_s": round(res.planning_time_s, 3),
              "execution_time_s": 0.0, "sim_calls": res.sim_calls, "pushes": res.pushes,
              "expansions": res.expansions, "visited": res.visited, "replans": 0,
              "mode_solves": res.mode_solves, "table_hits": res.table_hits,
              "plan": [t.to_json() for t in res.plan],
              "final_poses": {o.name: list(map(float, o.pose)) for o in res.state.obstacles},
              "vehicle_reached_goal": False, "vehicle_touched": False, "corridor_exists": res.status == "already_clear"}
    if opt.figures:
        from pichs_drake.viz.plan_plot import save_ranked_gaps_png

        if res.ranked:
            save_ranked_gaps_png(scene, res.ranked, Path(opt.figures) / "ranked_gaps.png")
    if not opt.execute or res.status not in OK_STATUSES:
        if opt.execute and res.status not in OK_STATUSES:
            report["final_poses"] = {o.name: list(map(float, o.pose)) for o in scene.obstacles}
        return report
    meshcat = None
    if opt.html:
        from pichs_drake.viz import meshcat_viz

        meshcat = meshcat_viz.start_meshcat()
    say({"phase": "executing"})
    exec_cfg = replace(load_config(ExecConfig, _config_file(opt.exec_config, "execution.yaml")), mismatch=opt.mismatch, seed=opt.seed)
    sup = Supervisor(scene, planner, exec_cfg, meshcat=meshcat)
    if meshcat is not None:
        from pichs_drake.viz import meshcat_viz

        meshcat_viz.set_top_camera(meshcat, scene.workspace.size)
        sup.station.visualizer.StartRecording(False)
    ex = sup.run(res, progress=lambda d: say({"phase": "executing", **d}))
    if meshcat is not None:
        from pichs_drake.viz import meshcat_viz

        meshcat_viz.save_recording_html(meshcat, sup.station.visualizer, opt.html)
    report.update({
        "status": res.status if (ex.status == "success" and res.status == "already_clear") else ex.status,
        "execution_time_s": round(ex.execution_time_s, 3), "replans": ex.replans,
        "clearing_time_s": round(ex.clearing_time_s, 3), "replan_reasons": ex.replan_reasons,
        "sim_calls": res.sim_calls + ex.sim_calls, "pushes": len(ex.executed),
        "executed": [t.to_json() for t in ex.executed], "execution_reason": ex.reason,
        "final_poses": {k: list(map(float, v)) for k, v in ex.final_poses.items()},
        "vehicle_reached_goal": ex.vehicle_reached_goal, "vehicle_touched": ex.vehicle_touched,
        "corridor_exists": ex.corridor_exists})
    if opt.figures:
        from pichs_drake.viz.plan_plot import save_snapshot_strip_png

        states = [scene] + ex.snapshots
        titles = ["start"] + [f"after push {k + 1} ({t.obstacle})" for k, t in enumerate(ex.executed)]
        save_snapshot_strip_png(states, titles, Path(opt.figures) / "snapshots.png")
    return report


def _config_file(given: str | None, name: str) -> str | None:
    if given is not None:
        return given
    default = CONTROLLERS_DIR / name
    return str(default) if default.is_file() else None
