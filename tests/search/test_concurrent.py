"""Concurrent pushes (search/concurrent.py): a plan's independent pushes by disjoint sub-teams form
one stage, whose time is its longest push; pushes that share a robot or come too close do not."""
import json
import math
from dataclasses import replace

import pytest
import yaml
from conftest import TEST_SCENES

from pichs_drake.apps.cli import main
from pichs_drake.evalsim.rollout import JointPush
from pichs_drake.scene.format import load_scene, parse_scene
from pichs_drake.search.concurrent import passage_dependent, push_sweep, stage_plan
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.search.plan import plan_time_s, stages


@pytest.fixture(scope="module")
def gates():
    s = load_scene(TEST_SCENES / "two_gates_four_robots.yaml")
    planner = Pichs(s)
    return s, planner, planner.plan()


def _states(root, plan):
    out = [root]
    for t in plan:
        out.append(out[-1].with_poses(t.predicted["poses"]))
    return out


def test_two_independent_pushes_form_one_stage_and_the_plan_time_is_the_longer(gates):
    """Two gates 4 m apart, each plugged by a light box: one robot opens each (r2 on b1, r3 on b2,
    disjoint); the plan groups the two pushes in stage 0, and its time is the longer push's
    (7.0 s), not the sum of both (12.4 s)."""
    s, _, res = gates
    assert res.status == "success" and [t.obstacle for t in res.plan] == ["b1", "b2"]
    a, b = res.plan
    assert len(a.robots) == len(b.robots) == 1 and not set(a.robots) & set(b.robots)
    assert a.stage == b.stage == 0 and len(stages(res.plan)) == 1
    times = [t.predicted["time_s"] for t in res.plan]
    assert abs(times[0] - times[1]) > 1.0  # the two pushes take different times: max and sum differ
    assert res.plan_time_s == pytest.approx(max(times)) and res.plan_time_s < sum(times) - 1.0
    st = _states(s, res.plan)
    sa, sb = (push_sweep(st[k], st[k + 1], t) for k, t in enumerate(res.plan))
    assert sa.distance(sb) > Pichs(s).cfg.concurrent_joint_m  # far apart: no joint rollout needed


def test_without_concurrency_the_same_plan_takes_the_sum():
    s = load_scene(TEST_SCENES / "two_gates_four_robots.yaml")
    res = Pichs(s, SearchConfig(concurrent_pushes=False)).plan()
    assert res.status == "success" and len(res.plan) == 2
    assert all(t.stage is None for t in res.plan) and len(stages(res.plan)) == 2
    assert res.plan_time_s == pytest.approx(sum(t.predicted["time_s"] for t in res.plan))


def test_pushes_that_share_a_robot_are_not_grouped():
    """The same gates with a single robot: it pushes both boxes, one after another (two stages)."""
    d = yaml.safe_load((TEST_SCENES / "two_gates_four_robots.yaml").read_text())
    d["robots"] = [r for r in d["robots"] if r["name"] == "r2"]
    res = Pichs(parse_scene(d)).plan()
    assert res.status == "success" and [t.robots for t in res.plan] == [["r2"], ["r2"]]
    assert [t.stage for t in res.plan] == [0, 1]
    assert res.plan_time_s == pytest.approx(sum(t.predicted["time_s"] for t in res.plan))


def test_near_pushes_are_grouped_only_through_a_joint_rollout():
    """Gates 1 m apart: r0 opens b1 and r2 opens b2 (disjoint), their swept regions 0.6 m apart:
    farther than concurrent_margin_m (0.3 m), nearer than concurrent_joint_m (1 m). One joint EvalSim
    rollout (counted as a simulation call) reproduces both pushes, so they form one stage; with a
    margin of 1 m they may not share one."""
    s = load_scene(TEST_SCENES / "two_near_gates_four_robots.yaml")
    planner = Pichs(s)
    res = planner.plan()
    assert res.status == "success" and [t.robots for t in res.plan] == [["r0"], ["r2"]]
    st = _states(s, res.plan)
    d = push_sweep(st[0], st[1], res.plan[0]).distance(push_sweep(st[1], st[2], res.plan[1]))
    assert planner.cfg.concurrent_margin_m < d < planner.cfg.concurrent_joint_m
    assert planner.evalsim.stats["joint"] == 1
    assert [t.stage for t in res.plan] == [0, 0]
    apart = Pichs(s, SearchConfig(concurrent_margin_m=1.0)).plan()
    assert [t.stage for t in apart.plan] == [0, 1]
    assert apart.sim_calls == res.sim_calls - 1  # the same search without the joint rollout
    assert apart.plan_time_s == pytest.approx(sum(t.predicted["time_s"] for t in apart.plan))


def test_a_joint_rollout_that_fails_keeps_the_pushes_apart():
    """stage_plan asks `joint_ok` for near pushes and follows its answer; without one it never
    groups them."""
    s = load_scene(TEST_SCENES / "two_near_gates_four_robots.yaml")
    plan = Pichs(s, SearchConfig(concurrent_pushes=False)).plan().plan
    asked = []

    def no(start, tasks):
        asked.append([t.obstacle for t in tasks])
        return False

    out, joints = stage_plan(s, plan, 0.3, 1.0, no)
    assert joints == 1 and asked == [["b1", "b2"]] and [t.stage for t in out] == [0, 1]
    out, joints = stage_plan(s, plan, 0.3, 1.0, lambda start, tasks: True)
    assert joints == 1 and [t.stage for t in out] == [0, 0]
    out, joints = stage_plan(s, plan, 0.3, 1.0, None)
    assert joints == 0 and [t.stage for t in out] == [0, 1]
    # one after another, but r2 travels to b2 while r0 pushes b1 (its disk is 0.3 m clear of b1's
    # sweep): the second push's transit overlaps the first push
    a, b = out
    assert not a.ahead and b.ahead and 0 < b.predicted["transit_s"] < a.predicted["time_s"]
    assert plan_time_s(out) == pytest.approx(a.predicted["time_s"] + b.predicted["time_s"]
                                             - b.predicted["transit_s"])


def test_the_joint_rollout_reproduces_each_push(gates):
    """EvalSim.rollout_joint: the two pushes in one simulation, each by its own push controller,
    each starting when its own robot arrives: both succeed, each box ends where its own rollout
    left it (1 cm) and each push takes its own rollout's time (0.05 s), not the other's."""
    s, planner, res = gates
    pushes = [JointPush(t.obstacle, tuple(t.twist_W), tuple(t.robots), tuple(t.contacts_B), tuple(t.gap),
                        planner.task_opened(s, t)) for t in res.plan]
    out = planner.evalsim.rollout_joint(pushes, s)
    assert [r.success for r in out] == [True, True]
    for t, r in zip(res.plan, out):
        want = t.predicted["poses"][t.obstacle]
        assert math.dist(r.final_poses[t.obstacle][:2], want[:2]) < 0.01
        assert r.time_s == pytest.approx(t.predicted["time_s"], abs=0.05)
        assert set(r.transit) == set(t.robots)
    assert math.dist(out[0].final_poses["b2"][:2], res.plan[1].predicted["poses"]["b2"][:2]) < 0.01  # one world


def test_plan_json_has_the_stages_and_the_plan_time(tmp_path):
    out = tmp_path / "plan.json"
    code = main(["plan", str(TEST_SCENES / "two_gates_four_robots.yaml"), "--no-execute", "--json", str(out),
                 "--quiet"])
    rep = json.loads(out.read_text())
    assert code == 0 and rep["pushes"] == 2 and [t["stage"] for t in rep["plan"]] == [0, 0]
    assert rep["plan_time_s"] == pytest.approx(max(t["predicted"]["time_s"] for t in rep["plan"]), abs=1e-3)


def test_a_push_whose_success_may_rest_on_the_passage_test_needs_the_joint_rollout(gates):
    """Far apart pushes need no joint rollout, unless one of them succeeded by the passage test (its
    gap narrower than W + margin at the end: whether the face beyond it joins the start's face
    depends on what the other push has done): then the joint rollout decides."""
    s, planner, res = gates
    target = s.vehicle.width + planner.evalsim.cfg.safety_margin_m
    plan = [replace(t, stage=None) for t in res.plan]
    assert not any(passage_dependent(t, target) for t in plan)
    asked = []
    out, joints = stage_plan(s, plan, 0.3, 1.0, lambda st, ts: asked.append(1) or False, target)
    assert joints == 0 and [t.stage for t in out] == [0, 0]
    short = replace(plan[1], predicted={**plan[1].predicted, "gap_width_after": target - 0.05})
    assert passage_dependent(short, target)
    out, joints = stage_plan(s, [plan[0], short], 0.3, 1.0, lambda st, ts: asked.append(1) or False, target)
    assert joints == 1 and asked == [1] and [t.stage for t in out] == [0, 1]
    out, joints = stage_plan(s, [plan[0], short], 0.3, 1.0, planner.joint_ok, target)
    assert joints == 1 and [t.stage for t in out] == [0, 0]  # the joint rollout reproduces both


def test_the_next_push_takes_a_robot_that_can_travel_while_the_last_one_pushes():
    """Three robots before the first gate, r3 nearest to b1. After r3 has pushed b1, r3 is also
    nearest to b2, but r0 (idle) gets there no later when it sets off while r3 pushes: the search
    gives b2 to r0, the plan marks that push `ahead` and its time (b1's push, then b2's push less
    the part of r0's transit that overlaps b1's) is less than with the nearest robot (r3, one
    after another: idle_slack_m < 0)."""
    d = yaml.safe_load((TEST_SCENES / "two_gates_four_robots.yaml").read_text())
    d["robots"] = [{"name": "r0", "radius": 0.18, "pose": [1.5, 0.5, 0.0]},
                   {"name": "r1", "radius": 0.18, "pose": [1.5, 3.5, 0.0]},
                   {"name": "r3", "radius": 0.18, "pose": [2.0, 2.0, 0.0]}]
    s = parse_scene(d)
    ahead = Pichs(s).plan()
    nearest = Pichs(s, SearchConfig(idle_slack_m=-1.0)).plan()
    assert [(t.obstacle, t.robots) for t in nearest.plan] == [("b1", ["r3"]), ("b2", ["r3"])]
    assert [(t.obstacle, t.robots, t.ahead) for t in ahead.plan] == [("b1", ["r3"], False), ("b2", ["r0"], True)]
    a, b = ahead.plan
    assert ahead.plan_time_s == pytest.approx(a.predicted["time_s"] + b.predicted["time_s"]
                                              - min(b.predicted["transit_s"], a.predicted["time_s"]))
    assert ahead.plan_time_s < nearest.plan_time_s
    assert nearest.plan_time_s == pytest.approx(sum(t.predicted["time_s"] for t in nearest.plan))
