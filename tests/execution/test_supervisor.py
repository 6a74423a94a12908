"""The execution supervisor is a Drake system whose state (the plan and its progress) lives in the Context."""
import math

from conftest import TEST_SCENES
from pydrake.systems.analysis import Simulator

from pichs_drake.execution.runner import ExecConfig, ExecutionRunner
from pichs_drake.scene.format import load_scene
from pichs_drake.search.pichs import Pichs
from pichs_drake.wccg.graph import WCCG

SCENES = TEST_SCENES


def _advance_until(sim, sup, phases, t_max_s: float) -> str:
    ctx = sim.get_context()
    while sup.progress(ctx).phase not in phases and ctx.get_time() < t_max_s:
        sim.AdvanceTo(round(ctx.get_time() + 0.1, 9))
    return sup.progress(ctx).phase


def test_the_plan_and_its_progress_live_in_the_context():
    """A context cloned mid-push holds the whole run: a second Simulator from the clone finishes the
    clearing exactly as the original does (same phase sequence end, same measured poses), and the
    corridor is open at the end of both. Also: before `start` nothing moves (phase idle)."""
    s = load_scene(SCENES / "one_box.yaml")
    planner = Pichs(s)
    res = planner.plan()
    assert res.status == "success" and len(res.plan) == 1
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    ex.sim.AdvanceTo(1.0)
    assert sup.progress(ex.ctx).phase == "idle"
    now, start = ex.station.scene_at(ex.ctx).poses(), ex.world.poses()
    assert max(math.dist(now[k][:2], start[k][:2]) for k in start) < 1e-3
    sup.start(ex.ctx, res.plan)
    assert _advance_until(ex.sim, sup, {"push"}, 60.0) == "push"
    ex.sim.AdvanceTo(ex.ctx.get_time() + 1.0)  # into the push
    p = sup.progress(ex.ctx)
    assert p.phase == "push" and p.task.obstacle == res.plan[0].obstacle and p.mode is not None
    twin_ctx = ex.ctx.Clone()
    twin = Simulator(ex.diagram, twin_ctx)
    twin.Initialize()
    ends = {"enter", "park", "done"}
    assert _advance_until(ex.sim, sup, ends, 120.0) in ends
    assert _advance_until(twin, sup, ends, 120.0) in ends
    a, b = sup.progress(ex.ctx), sup.progress(twin_ctx)
    assert a.status == b.status == "success" and len(a.executed) == len(b.executed) == 1
    assert abs(a.clearing_time_s - b.clearing_time_s) < 1e-9
    pa, pb = ex.station.scene_at(ex.ctx).poses(), ex.station.scene_at(twin_ctx).poses()
    assert max(math.dist(pa[k][:2], pb[k][:2]) for k in pa) < 1e-6
    assert WCCG(s.with_poses({k: v for k, v in pa.items() if k != "vehicle"})).query(corridor=False).connected


def test_parking_goals_keep_clear_of_the_corridor_and_of_the_other_robots():
    """r0 stands on the vehicle's line; the nearest cells off the swept corridor, on both sides,
    are where r1 and r2 stand (nominal-012 parked r0 onto r1: the team's transit failed and r0
    stayed in the vehicle's way). Its goal must be off the corridor by R + r + clearance and clear
    of the others' disks."""
    import numpy as np
    import shapely

    from pichs_drake.execution.supervisor import park_goals
    from pichs_drake.modes.transit import TransitConfig, TransitPlanner
    from pichs_drake.scene.model import Robot

    s = load_scene(SCENES / "already_clear.yaml")
    y = s.vehicle.start[1]
    line = [tuple(s.vehicle.start), tuple(s.vehicle.goal)]
    need = s.vehicle.radius + 0.18 + 0.05
    x_mid = 0.5 * (s.vehicle.start[0] + s.vehicle.goal[0])
    blockers = [(x_mid, y + need + 0.05, 0.0), (x_mid, y - need - 0.05, 0.0)]  # just beyond the corridor
    from dataclasses import replace
    s = replace(s, robots=(Robot("r0", 0.18, (x_mid, y, 0.0)), Robot("r1", 0.18, blockers[0]),
                           Robot("r2", 0.18, blockers[1])))
    goals = park_goals(s, line, 0.05, TransitPlanner(s, TransitConfig()))
    assert set(goals) == {"r0"}
    g = goals["r0"]
    assert shapely.LineString(line).distance(shapely.Point(g)) >= need - 1e-9
    assert min(np.hypot(*(g - np.array(b[:2]))) for b in blockers) >= 2 * 0.18


def test_the_replanner_follows_the_belief_in_the_context():
    """The planner a replan uses is derived from the belief held in the state: the same masses give
    the same planner, heavier ones a planner whose scene (and EvalSim) has those masses."""
    from dataclasses import replace

    s = load_scene(SCENES / "one_box.yaml")
    planner = Pichs(s)
    sup = ExecutionRunner(s, planner, ExecConfig()).supervisor
    assert sup.planner_for(s) is planner
    heavy = replace(s, obstacles=tuple(replace(o, mass=3 * o.mass) for o in s.obstacles))
    p = sup.planner_for(heavy)
    assert p is not planner and p is sup.planner_for(heavy)
    assert p.scene.obstacle("door").mass == 3 * s.obstacle("door").mass
    assert p.evalsim.scene.obstacle("door").mass == 3 * s.obstacle("door").mass
