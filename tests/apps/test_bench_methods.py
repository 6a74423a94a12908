"""`pichs bench`'s pichs-w1 method (PICHS with the paper's f, a variant of the pichs method) and the
plan quality column plan_cost (the plan's chi = time + alpha * effort, as the search counts it)."""
import pytest
from conftest import TEST_SCENES

from pichs_drake.apps import bench
from pichs_drake.apps import plan as plan_app
from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.scene.format import load_scene
from pichs_drake.search.baselines import PLANNERS
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.search.plan import PushTask, plan_cost


def test_pichs_w1_is_a_listed_variant_of_pichs():
    assert "pichs-w1" in bench.parse_methods("all")
    assert len(bench.parse_methods("all")) == len(bench.METHODS) - len(bench.NOT_IN_ALL)
    assert bench.METHODS["pichs-w1"] == {"heuristic_weight": 1.0}  # the same planner, one setting changed
    w1 = RunOptions(**bench.METHODS["pichs-w1"])
    assert w1.method == "pichs" and w1.search().heuristic_weight == 1.0
    base = RunOptions()
    assert base.search().heuristic_weight == 4.0  # search.yaml's: pichs-w1 is a different method
    assert w1.search() == type(base.search())(**{**vars(base.search()), "heuristic_weight": 1.0})


def test_pichs_w1_runs_with_weight_one(monkeypatch):
    """A bench job of pichs-w1 builds its PICHS with heuristic_weight 1 (the pichs job: 4), every
    queued node's f = chi + 1 * min Cost, and it plans and executes a hardware scene."""
    seen, fs = [], []

    class Spy(Pichs):
        def __init__(self, scene, cfg=None, **kw):
            seen.append(cfg.heuristic_weight)
            super().__init__(scene, cfg, **kw)

    from dataclasses import dataclass

    from pichs_drake.search import pichs as pichs_mod

    @dataclass(order=True)
    class SpyNode(pichs_mod._Node):
        def __post_init__(self):
            fs.append((self.f, self.chi, self.gaps[self.k][1] + self.gaps[self.k][2] if self.gaps else 0.0))

    monkeypatch.setitem(PLANNERS, "pichs", Spy)
    monkeypatch.setattr(pichs_mod, "_Node", SpyNode)
    row = bench.run_job(bench.Job("hardware", 0, "pichs-w1", 20.0))
    assert seen and set(seen) == {1.0}
    assert row["success"] and row["method"] == "pichs-w1" and row["plan_cost"] > 0, row
    assert fs and all(f == pytest.approx(chi + h) for f, chi, h in fs)
    seen.clear(), fs.clear()
    row = bench.run_job(bench.Job("hardware", 0, "pichs", 20.0))
    assert set(seen) == {4.0} and any(f != pytest.approx(chi + h) for f, chi, h in fs if h > 0)


def test_plan_cost_is_time_plus_alpha_effort_on_one_box():
    """one_box: the reported plan_cost is the sum of the pushes' predicted time + alpha * effort,
    equal (to rounding) to the chi of the goal node the search popped; effort counts (alpha > 0)."""
    s = load_scene(TEST_SCENES / "one_box.yaml")
    cfg = SearchConfig()
    r = Pichs(s, cfg).plan()
    assert r.status == "success" and r.pushes >= 1
    dt = sum(t.predicted["time_s"] for t in r.plan)
    dj = sum(t.predicted["effort"] for t in r.plan)
    assert dj > 1.0 and cfg.alpha_s_per_J > 0
    expected = dt + cfg.alpha_s_per_J * dj
    assert r.cost == pytest.approx(expected, abs=2e-3 * r.pushes)  # predicted: rounded to 1 ms, 1 mJ
    assert plan_cost(r.plan, cfg.alpha_s_per_J) == pytest.approx(expected)
    assert plan_cost(r.plan, cfg.alpha_s_per_J) > dt + 0.1
    rep = run_plan(s, RunOptions(execute=False))
    assert rep["plan_cost"] == pytest.approx(expected, abs=1e-3)
    # a different alpha gives a different cost (the column follows the planner's alpha_s_per_J)
    assert plan_app.plan_report(r, alpha_s_per_J=0.0)["plan_cost"] == pytest.approx(dt, abs=1e-3)
    # the report of any run with a controller set (pichs hardware's too) carries it; without alpha: null
    from pichs_drake.apps.controllers import ControllerSet

    assert plan_app.plan_report(r, controllers=ControllerSet.load())["plan_cost"] == pytest.approx(expected, abs=1e-3)
    assert plan_app.plan_report(r)["plan_cost"] is None


def test_plan_cost_of_plans_without_a_cost():
    """An empty plan costs 0 (already_clear); a push without an EvalSim prediction (rec-namo's
    displacements) has no cost: None; a run without a plan: None."""
    assert plan_cost([], 0.02) == 0.0
    t = PushTask(("a", "b"), "a", "namo", (0.0, 0.0, 0.0), [], [], {}, {"time_s": None, "effort": None})
    assert plan_cost([t], 0.02) is None
    rep = run_plan(load_scene(TEST_SCENES / "already_clear.yaml"), RunOptions(execute=False))
    assert rep["status"] == "already_clear" and rep["plan_cost"] == 0.0
    rep = run_plan(load_scene(TEST_SCENES / "walled_off.yaml"), RunOptions(execute=False))
    assert rep["status"] == "infeasible" and rep["plan_cost"] is None
    rep = run_plan(load_scene(TEST_SCENES / "two_doors.yaml"), RunOptions(method="rec-namo", execute=False))
    assert rep["status"] == "success" and rep["plan_cost"] is None
