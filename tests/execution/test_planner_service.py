"""The planner service: searches run in a worker process, off the control loop, and come back by
request id; a cancelled search stops between rollouts."""
import multiprocessing as mp
import time

import pytest
from conftest import TEST_SCENES

from pichs_drake.execution.planner_service import PlannerService
from pichs_drake.execution.runner import ExecConfig, ExecutionRunner
from pichs_drake.scene.format import load_scene
from pichs_drake.search.pichs import Pichs


def _plan_key(r):
    return r.status, r.sim_calls, r.expansions, [(t.obstacle, t.intent, t.robots, t.predicted) for t in r.plan]


def test_a_plan_made_by_the_worker_equals_the_in_line_one_while_the_loop_runs():
    """While the worker process plans (forking its own rollout workers), this process keeps
    simulating a world; the result, picked up by id, is the search made in-line, and the service
    reports the search's progress on the way. Closing it ends the worker."""
    s = load_scene(TEST_SCENES / "two_doors.yaml")
    ref = Pichs(s).plan()
    assert ref.status == "success" and len(ref.plan) == 2
    planner = Pichs(s)
    runner = ExecutionRunner(s, planner, ExecConfig())  # a world to keep simulating meanwhile
    svc = PlannerService(planner, wait=False)
    rid = svc.submit(s, s, "plan")
    steps = 0
    while svc.result(rid) is None:
        runner.sim.AdvanceTo(runner.ctx.get_time() + 0.05)
        steps += 1
    assert steps >= 5  # the loop ran on while the search ran
    assert _plan_key(svc.result(rid)) == _plan_key(ref)
    tot = svc.totals()
    assert tot["expansions"] == ref.expansions and tot["sim_calls"] == ref.sim_calls and not tot["pending"]
    assert tot["planning_wall_s"] > 0.0 and svc.request(rid).progress["expansions"] >= 1
    svc.close()
    assert not [p for p in mp.active_children() if p.name == "pichs-planner"]


def test_a_cancelled_request_stops_and_the_next_one_is_served():
    """cancel(rid) reaches the search in the worker process: a search of 30 s ends at once, as
    budget_exhausted ("cancelled"); a request made after it plans normally. With `wait` the result
    is there when asked for. (Pichs itself stops between rollouts: tests/search/test_pichs.py.)"""
    from conftest import slow_planner

    s = load_scene(TEST_SCENES / "two_doors.yaml")
    svc = PlannerService(slow_planner(s, 30.0), wait=False)
    rid = svc.submit(s, s, "plan")
    time.sleep(0.5)
    svc.cancel(rid)
    t0 = time.perf_counter()
    while not svc.request(rid).done and time.perf_counter() < t0 + 20.0:
        time.sleep(0.005)
    r = svc.result(rid)
    assert r.status == "budget_exhausted" and r.reason == "cancelled" and time.perf_counter() - t0 < 10.0
    assert 0.4 <= svc.totals()["planning_wall_s"] < 5.0  # counted until the cancel
    svc.close()
    waiting = PlannerService(Pichs(s), wait=True)
    assert waiting.result(waiting.submit(s, s)).status == "success"
    waiting.close()



def test_replan_wall_time_counts_the_replans_alone_while_the_loop_runs_on():
    """With a world that does not wait (hardware): a first plan, then a replan, each at least 0.5 s
    of search, picked up by a polling loop. replan_wall_s counts the replan alone, from its
    submission to its pick-up (while it is pending, as far as it has got); planning_wall_s both."""
    from conftest import slow_planner

    s = load_scene(TEST_SCENES / "one_box.yaml")
    svc = PlannerService(slow_planner(s, 0.5), wait=False)
    rid = svc.submit(s, s, "plan")
    while svc.result(rid) is None:
        time.sleep(0.01)
    first = svc.totals()
    assert first["replan_wall_s"] == 0.0 and first["planning_wall_s"] >= 0.5
    rid = svc.submit(s, s, "replan")
    time.sleep(0.2)
    assert 0.15 <= svc.totals()["replan_wall_s"] < 0.5
    while svc.result(rid) is None:
        time.sleep(0.01)
    tot = svc.totals()
    assert tot["replan_wall_s"] >= 0.5 and tot["planning_wall_s"] == pytest.approx(
        first["planning_wall_s"] + tot["replan_wall_s"])
    svc.close()
