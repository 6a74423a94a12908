"""Every method plans under the same rules: the same simulation cap (SearchConfig.max_sim_calls,
never exceeded), and its EvalSim rollouts in the same rounds (rollouts_per_round side by side in a
RolloutPool, the first success in order counting), as PICHS's."""
import pytest
from conftest import TEST_SCENES

from pichs_drake.evalsim.pool import RolloutPool
from pichs_drake.evalsim.rollout import EvalResult, EvalSim
from pichs_drake.scene.format import load_scene
from pichs_drake.search.baselines import PLANNERS
from pichs_drake.search.pichs import SearchConfig

SIMULATING = ("pichs", "dfs-wccg", "sl-push")


@pytest.mark.parametrize("method", SIMULATING)
@pytest.mark.parametrize("cap", [1, 2])  # two_doors: PICHS and dfs-wccg have 3 candidates, sl-push 12
def test_every_method_stops_at_the_simulation_cap(monkeypatch, method, cap):
    """Rollouts that all fail (a stand-in for EvalSim): each method spends its cap, no more
    (counted where the rollouts run, workers=1: in this process), and says so."""
    calls = []

    def failing(self, obstacle, twist_W, mode, robots, gap, on_context=None, state=None, opened=None, on_check=None):
        calls.append(obstacle)
        return EvalResult(False, "stand-in: fails", tuple(gap), 0.5, 0.5, 1.0, 1.0, {}, 0.1)

    monkeypatch.setattr(EvalSim, "rollout", failing)
    s = load_scene(TEST_SCENES / "two_doors.yaml")
    cfg = SearchConfig(max_sim_calls=cap, rollouts_per_round=2, workers=1, failure_memo_m=0.0)
    r = PLANNERS[method](s, cfg).plan()
    assert len(calls) == r.sim_calls == cap, (method, r.status, r.reason)
    assert r.status == "budget_exhausted" and r.plan == []


@pytest.mark.parametrize("method", SIMULATING)
def test_every_method_checks_its_time_limit_before_each_round(monkeypatch, method):
    """The time limit is asked before each round of rollouts: rollouts that each take the whole
    limit (a stand-in that advances a fake clock by it) stop every method after its first round,
    whatever the machine's speed."""
    import time

    now = [0.0]
    monkeypatch.setattr(time, "perf_counter", lambda: now[0])  # the budget's clock (and every other)
    calls = []

    def slow(self, obstacle, twist_W, mode, robots, gap, on_context=None, state=None, opened=None, on_check=None):
        calls.append(obstacle)
        now[0] += 10.0  # each rollout takes the whole limit
        return EvalResult(False, "stand-in: fails", tuple(gap), 0.5, 0.5, 1.0, 1.0, {}, 0.1)

    monkeypatch.setattr(EvalSim, "rollout", slow)
    s = load_scene(TEST_SCENES / "two_doors.yaml")
    cfg = SearchConfig(time_limit_s=10.0, rollouts_per_round=2, workers=1, failure_memo_m=0.0)
    r = PLANNERS[method](s, cfg).plan()
    assert r.status == "budget_exhausted" and r.plan == [], (method, r.status, r.reason)
    assert 1 <= len(calls) <= cfg.rollouts_per_round, (method, len(calls))  # one round at most


@pytest.mark.parametrize("method", ["dfs-wccg", "sl-push"])
def test_baselines_roll_out_in_rounds_as_pichs_does(monkeypatch, method):
    """dfs-wccg and sl-push hand their rollouts to a RolloutPool rollouts_per_round at a time (2:
    rounds of two; 1: one by one), and read them in order: the plan is the same either way."""
    sizes = []
    orig = RolloutPool.map

    def spy(self, jobs, started=None):
        sizes.append(len(jobs))
        return orig(self, jobs, started)

    monkeypatch.setattr(RolloutPool, "map", spy)
    s = load_scene(TEST_SCENES / "two_doors.yaml")
    plans = {}
    for k in (2, 1):
        sizes.clear()
        r = PLANNERS[method](s, SearchConfig(rollouts_per_round=k)).plan()
        assert r.status == "success" and r.pushes >= 2, (k, r.reason)
        assert sizes and max(sizes) == k and sum(sizes) == r.sim_calls, (k, sizes)
        plans[k] = [(t.obstacle, t.intent, t.predicted["poses"]) for t in r.plan]
    assert plans[1] == plans[2]
