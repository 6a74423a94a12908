"""A stage of concurrent pushes runs at once in the world: each sub-team on its own push controller,
the robots kept apart by radii + the transit margin, and the vehicle drives through both gates."""
import itertools
import math

import pytest
import yaml
from conftest import TEST_SCENES

from pichs_drake.execution.runner import ExecConfig, ExecutionRunner
from pichs_drake.modes import contacts as ct
from pichs_drake.modes.transit import TransitConfig
from pichs_drake.scene.format import load_scene, parse_scene
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.search.plan import PushTask


def _run(scene_name: str, cfg: SearchConfig | None = None):
    """Plan and execute `scene_name`, sampling the world every 20 ms: (scene, plan, supervisor's
    end state, phases seen, least robot separation beyond the radii [m], seconds during which one
    push of a stage pushed while another push of it had not finished)."""
    s = load_scene(TEST_SCENES / f"{scene_name}.yaml")
    planner = Pichs(s, cfg)
    res = planner.plan()
    assert res.status == "success"
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, res.plan)
    names = [r.name for r in s.robots]
    worst, overlap, phases = math.inf, 0.0, set()
    while sup.progress(ex.ctx).phase != "done" and ex.ctx.get_time() < 200.0:
        p = sup.progress(ex.ctx)
        phases.add(p.phase)
        if p.phase == "enter":
            ex.backend.bring_vehicle(ex.ctx)
        if p.phase == "stage" and any(m.phase == "push" for m in p.stage) and \
                sum(m.phase != "done" for m in p.stage) >= 2:
            overlap += 0.02
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.02, 9))
        q = ex.station.scene_at(ex.ctx).poses()
        worst = min(worst, min(math.dist(q[a][:2], q[b][:2]) - s.robot(a).radius - s.robot(b).radius
                               for a, b in itertools.combinations(names, 2)))
    return s, res, sup.progress(ex.ctx), phases, worst, overlap, ex


@pytest.mark.parametrize("scene_name", ["two_gates_four_robots", "two_near_gates_four_robots"])
def test_two_concurrent_pushes_open_both_gates_and_the_vehicle_drives(scene_name):
    """The stage's two pushes run at once (phase `stage`, one push going while the other's robot is
    still in transit or pushing, never the one-task `transit`/`push` phases); both boxes leave their
    gates in the simulated world, the vehicle reaches its goal without a touch, no two robots ever
    come closer than their radii plus the transit margin, and the clearing takes about the plan's
    time (the longer push, within 1.5 s), less than the two pushes one after another."""
    s, res, p, phases, worst, overlap, _ = _run(scene_name)
    assert [t.stage for t in res.plan] == [0, 0]
    assert p.status == "success", p.reason
    assert p.reached and not p.touched and p.replans == 0
    assert [t.obstacle for t in p.executed] == ["b1", "b2"]
    assert "stage" in phases and not phases & {"transit", "push", "settle"}
    assert overlap > 0.5
    snap = p.snapshots[-1]
    for name in ("b1", "b2"):
        assert snap.obstacle(name).pose[1] - s.obstacle(name).pose[1] > 0.35  # out of the gate's lower half
    assert worst >= TransitConfig().margin_m
    pushers = {k for t in res.plan for k in t.robots}
    for r in s.robots:  # robots of no push stay where they were (no next push needs them)
        if r.name not in pushers:
            assert math.dist(snap.robot(r.name).pose[:2], r.pose[:2]) < 0.01
    total = sum(t.predicted["time_s"] for t in res.plan)
    assert p.clearing_time_s < total - 1.0
    assert abs(p.clearing_time_s - res.plan_time_s) < 1.5


def test_without_concurrency_the_pushes_run_one_after_another():
    """The same gates with concurrent_pushes off: two one-task pushes (phases transit and push, never
    stage), and the clearing takes about the sum of both pushes."""
    s, res, p, phases, worst, overlap, ex = _run("two_gates_four_robots", SearchConfig(concurrent_pushes=False))
    assert all(t.stage is None for t in res.plan)
    assert len(ex.controllers) == 1  # one push controller, as before concurrency
    assert p.status == "success", p.reason
    assert "stage" not in phases and {"transit", "push"} <= phases and overlap == 0.0
    assert p.clearing_time_s > res.plan_time_s - 1.5 and res.plan_time_s == pytest.approx(
        sum(t.predicted["time_s"] for t in res.plan))


def test_a_context_cloned_mid_stage_finishes_it_exactly_as_the_original():
    """The running stage (its pushes' phases, monitors, controller slots) lives in the Context: a
    second Simulator from a clone taken while one push pushes and the other is unfinished ends the
    clearing with the same executed tasks, clearing time and measured poses."""
    from pydrake.systems.analysis import Simulator

    s = load_scene(TEST_SCENES / "two_near_gates_four_robots.yaml")
    planner = Pichs(s)
    res = planner.plan()
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, res.plan)

    def mid(p):
        return p.phase == "stage" and any(m.phase == "push" for m in p.stage) and \
            sum(m.phase != "done" for m in p.stage) == 2

    while not mid(sup.progress(ex.ctx)) and ex.ctx.get_time() < 30.0:
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.05, 9))
    assert mid(sup.progress(ex.ctx))
    twin_ctx = ex.ctx.Clone()
    twin = Simulator(ex.diagram, twin_ctx)
    twin.Initialize()
    for sim, ctx in ((ex.sim, ex.ctx), (twin, twin_ctx)):
        while sup.progress(ctx).phase not in ("park", "enter", "done") and ctx.get_time() < 60.0:
            sim.AdvanceTo(round(ctx.get_time() + 0.1, 9))
    a, b = sup.progress(ex.ctx), sup.progress(twin_ctx)
    assert a.status == b.status == "success" and [t.obstacle for t in a.executed] == [t.obstacle for t in b.executed]
    assert abs(a.clearing_time_s - b.clearing_time_s) < 1e-9
    pa, pb = ex.station.scene_at(ex.ctx).poses(), ex.station.scene_at(twin_ctx).poses()
    assert max(math.dist(pa[k][:2], pb[k][:2]) for k in pa) < 1e-6


def test_an_idle_robot_goes_to_its_next_pushs_precontact_pose_during_the_stage():
    """r1 waits beyond the second gate, by a third box b3 that no push of the stage moves; the plan
    is given a next stage in which r1 pushes b3. While the stage's two pushes run, r1 transits to its
    pre-contact pose for that push (within the arrival tolerance by the stage's end; it stays put
    without a next push: the test above), and no two robots come closer than radii + margin."""
    d = yaml.safe_load((TEST_SCENES / "two_gates_four_robots.yaml").read_text())
    for r in d["robots"]:
        if r["name"] == "r1":
            r["pose"] = [9.5, 3.6, 0.0]
    d["obstacles"].append({"name": "b3", "shape": "box", "size": [0.4, 0.4], "pose": [8.6, 3.5, 0.0], "mass": 8.0})
    s = parse_scene(d)
    planner = Pichs(s)
    res = planner.plan()
    assert [(t.obstacle, t.robots, t.stage) for t in res.plan] == [("b1", ["r2"], 0), ("b2", ["r3"], 0)]
    contact = ((-0.2, 0.0), (1.0, 0.0))  # b3's back face, pushed along +x
    third = PushTask(gap=("b3", "b3"), obstacle="b3", intent="away+0deg", twist_W=(0.3, 0.0, 0.0), robots=["r1"],
                     contacts_B=[contact], transit={}, predicted={}, stage=1)
    pre, _ = ct.team_precontact_W(s, s.obstacle("b3"), ["r1"], [contact[0]], [contact[1]], 0.03)
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, res.plan + [third])
    names = [r.name for r in s.robots]
    worst, r1_at_end, r1_start = math.inf, None, s.robot("r1").pose
    while sup.progress(ex.ctx).phase not in ("park", "enter", "done") and ex.ctx.get_time() < 60.0:
        p = sup.progress(ex.ctx)
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.02, 9))
        q = ex.station.scene_at(ex.ctx).poses()
        if p.phase == "stage":
            r1_at_end = q["r1"]
        worst = min(worst, min(math.dist(q[a][:2], q[b][:2]) - s.robot(a).radius - s.robot(b).radius
                               for a, b in itertools.combinations(names, 2)))
    p = sup.progress(ex.ctx)
    assert p.status == "success" and [t.obstacle for t in p.executed] == ["b1", "b2"]  # the corridor opened first
    assert math.dist(r1_start[:2], pre["r1"]) > 1.0
    assert math.dist(r1_at_end[:2], pre["r1"]) < ExecConfig().arrive_tol_m
    assert worst >= TransitConfig().margin_m


def test_a_robot_travels_ahead_to_the_next_push_while_the_one_before_runs():
    """The two gates' pushes forced one after another (stages 0 and 1): r3, which pushes b2 next,
    travels to its pre-contact pose while r2 pushes b1 (it is there, within the arrival tolerance,
    when the first push has ended), so the clearing takes the two pushes less r3's transit (the
    plan's time with the second push `ahead`, within 1.5 s), not their sum; no two robots come
    closer than radii + margin."""
    from dataclasses import replace

    from pichs_drake.search.concurrent import stage_plan
    from pichs_drake.search.plan import plan_time_s

    s = load_scene(TEST_SCENES / "two_gates_four_robots.yaml")
    planner = Pichs(s)
    a, b = planner.plan().plan
    assert a.robots == ["r2"] and b.robots == ["r3"]
    seq, _ = stage_plan(s, [replace(a, stage=None), replace(b, stage=None)], planner.cfg.concurrent_margin_m,
                        100.0, None)  # every pair "near", and no joint rollout: two stages
    assert [t.stage for t in seq] == [0, 1] and [t.ahead for t in seq] == [False, True]
    transit_b = seq[1].predicted["transit_s"]
    assert transit_b > 2.0
    want = plan_time_s(seq)
    assert want == pytest.approx(a.predicted["time_s"] + b.predicted["time_s"] - transit_b)
    pre, _ = ct.team_precontact_W(s, s.obstacle("b2"), ["r3"], [b.contacts_B[0][0]], [b.contacts_B[0][1]], 0.03)
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    sup.start(ex.ctx, seq)
    names = [r.name for r in s.robots]
    worst, r3_when_b1_done = math.inf, None
    while sup.progress(ex.ctx).phase not in ("park", "enter", "done") and ex.ctx.get_time() < 60.0:
        p = sup.progress(ex.ctx)
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.02, 9))
        q = ex.station.scene_at(ex.ctx).poses()
        if r3_when_b1_done is None and [t.obstacle for t in sup.progress(ex.ctx).executed] == ["b1"]:
            r3_when_b1_done = q["r3"]
        worst = min(worst, min(math.dist(q[i][:2], q[j][:2]) - s.robot(i).radius - s.robot(j).radius
                               for i, j in itertools.combinations(names, 2)))
    p = sup.progress(ex.ctx)
    assert p.status == "success" and [t.obstacle for t in p.executed] == ["b1", "b2"]
    assert math.dist(r3_when_b1_done[:2], pre["r3"]) < ExecConfig().arrive_tol_m
    assert p.clearing_time_s < a.predicted["time_s"] + b.predicted["time_s"] - 0.8 * transit_b
    assert abs(p.clearing_time_s - want) < 1.5
    assert worst >= TransitConfig().margin_m
