"""The execution supervisor is a Drake system whose state (the plan and its progress) lives in the Context."""
import itertools
import math

import pytest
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
    of the others' disks; only r0 is in the way, and only r0 moves."""
    import numpy as np
    import shapely

    from pichs_drake.execution.drive import in_the_way, plan_parking
    from pichs_drake.modes.transit import TransitConfig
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
    movers = in_the_way(s, line, 0.05)
    assert list(movers) == ["r0"]
    paths = plan_parking(s, line, movers, 0.05, TransitConfig())
    assert set(paths) == {"r0"}
    g = paths["r0"].points[-1]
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


def test_an_estop_during_the_vehicle_drive_holds_everything_at_once():
    """The e-stop input latched mid-drive: at the next tick the phase is estopped, nobody has a
    path or a push mode, every command is zero; after estop_hold_s the run is done, estopped, with
    the time, the reason and the phase it interrupted."""
    import numpy as np
    from pydrake.common.value import AbstractValue

    from pichs_drake.world.lcm_station import EStop

    s = load_scene(SCENES / "one_box.yaml")
    planner = Pichs(s)
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, planner.plan().plan)
    t = 0.0
    while sup.progress(ex.ctx).phase != "drive" and t < 200.0:
        if sup.progress(ex.ctx).phase == "enter":
            ex.backend.bring_vehicle(ex.ctx)
        t = ex.ctx.get_time() + 0.1
        ex.sim.AdvanceTo(t)
    ex.sim.AdvanceTo(ex.ctx.get_time() + 1.0)
    cmd = ex.station.diagram.GetInputPort("robot_cmd_W")
    assert sup.progress(ex.ctx).phase == "drive" and np.abs(cmd.Eval(ex.station.diagram.GetMyContextFromRoot(ex.ctx))).max() > 0.05
    sup.GetInputPort("estop").FixValue(sup.GetMyMutableContextFromRoot(ex.ctx),
                                       AbstractValue.Make(EStop(True, 1, "test")))
    t_stop = ex.ctx.get_time()
    ex.sim.AdvanceTo(t_stop + ExecConfig().tick_s + 1e-3)
    p = sup.progress(ex.ctx)
    assert p.phase == "estopped" and p.paths == {} and p.mode is None
    assert np.abs(cmd.Eval(ex.station.diagram.GetMyContextFromRoot(ex.ctx))).max() == 0.0
    ex.sim.AdvanceTo(t_stop + ExecConfig().estop_hold_s + 0.2)
    p = sup.progress(ex.ctx)
    assert (p.phase, p.status, p.estop_reason, p.estop_phase) == ("done", "estopped", "test", "drive")
    assert t_stop < p.estop_at_s <= t_stop + ExecConfig().tick_s + 1e-9


def test_the_loop_runs_on_while_the_planner_works_when_the_world_does_not_wait():
    """The same supervisor and planner service with a world that does not wait for the planner
    (as on hardware): start() without a plan asks for the first one; while the search (2 s of
    work) runs the world's time goes on at real time, the robots hold still, the status says
    planning; then the plan is picked up and executed to success."""
    import numpy as np
    from conftest import slow_planner

    from pichs_drake.execution.runner import SimulatedWorld

    class Impatient(SimulatedWorld):
        waits_for_planner = False

    s = load_scene(SCENES / "one_box.yaml")
    cfg = ExecConfig()
    ex = ExecutionRunner(s, slow_planner(s, 2.0), cfg, backend=Impatient(s, cfg))
    sup = ex.supervisor
    start = ex.station.scene_at(ex.ctx).poses()
    seen = []

    class Watched:  # the runner's Simulator, recording what the loop does between its steps
        def __init__(self, sim):
            self._sim = sim

        def __getattr__(self, name):
            return getattr(self._sim, name)

        def AdvanceTo(self, t):  # noqa: N802
            self._sim.AdvanceTo(t)
            status = sup.GetOutputPort("status").Eval(sup.GetMyContextFromRoot(ex.ctx))
            seen.append((ex.ctx.get_time(), sup.progress(ex.ctx).phase, status["phase"],
                         ex.station.scene_at(ex.ctx).poses()))

    ex.sim = Watched(ex.sim)
    res = ex.run(None)
    planning = [x for x in seen if x[1] == "planning"]
    assert planning and {x[2] for x in planning} == {"planning"}
    assert planning[-1][0] - planning[0][0] >= 1.5  # about 2 s of the world's time (real time)
    moved = max(float(np.hypot(*np.subtract(x[3][k][:2], start[k][:2]))) for x in planning for k in start)
    assert moved < 1e-3
    assert res.status == "success" and res.search is not None and res.search.status == "success"
    assert res.planning_wall_s >= 2.0 and res.execution_time_s > planning[-1][0]


@pytest.mark.parametrize("scene, pushers", [("slot_two_robots", 2), ("slot_four_robots", 3)])
def test_robots_transiting_at_the_same_time_keep_their_radii_plus_the_margin_apart(scene, pushers):
    """Robots come from the corners to push one box (30 kg: two robots; 50 kg, more than two can
    push: three of four): they transit at the same time (two or more moving together for more than
    a second), and over the simulated trajectories (every 20 ms of the 5 ms world) no two are ever
    closer than their radii plus the transit margin."""
    from pichs_drake.modes.transit import TransitConfig

    s = load_scene(TEST_SCENES / f"{scene}.yaml")
    names = [r.name for r in s.robots]
    planner = Pichs(s)
    res = planner.plan()
    assert res.status == "success" and len(res.plan[0].robots) == pushers
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, res.plan)
    worst, together_s, prev = math.inf, 0.0, None
    while sup.progress(ex.ctx).phase != "done" and ex.ctx.get_time() < 200.0:
        phase = sup.progress(ex.ctx).phase
        if phase == "enter":
            ex.backend.bring_vehicle(ex.ctx)
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.02, 9))
        q = ex.station.scene_at(ex.ctx).poses()
        if phase == "transit" and prev is not None:
            if sum(math.dist(q[r][:2], prev[r][:2]) > 0.002 for r in names) >= 2:
                together_s += 0.02
            worst = min(worst, min(math.dist(q[a][:2], q[b][:2]) - s.robot(a).radius - s.robot(b).radius
                                   for a, b in itertools.combinations(names, 2)))
        prev = q
    p = sup.progress(ex.ctx)
    assert p.status == "success", p.reason
    assert together_s > 1.0
    assert worst >= TransitConfig().margin_m


def test_a_four_robot_scene_plans_and_executes():
    """With four robots the heavy slot box is planned and pushed (three or more on it), and the
    vehicle drives through the opened slot to its goal without touching a robot or an obstacle."""
    s = load_scene(TEST_SCENES / "slot_four_robots.yaml")
    planner = Pichs(s)
    res = planner.plan()
    assert res.status == "success" and all(len(t.robots) >= 3 for t in res.plan)
    out = ExecutionRunner(s, planner, ExecConfig()).run(res)
    assert out.status == "success", out.reason
    assert out.vehicle_reached_goal and not out.vehicle_touched
    assert out.final_poses["b"][0] > 3.4  # the box left the slot, in the simulated world
