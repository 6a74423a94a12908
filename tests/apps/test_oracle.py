"""The oracle (`pichs plan --oracle`, bench method pichs-oracle): planning with the execution
world's perturbed physics, the bound on what any method can do under a mismatch."""
import numpy as np
import pytest
from conftest import slot_scene_dict

from pichs_drake.apps import bench
from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.execution.runner import perturbed
from pichs_drake.scene.format import parse_scene

SEED = 39  # signs (+, +, -): heavier boxes, more floor friction, weaker robots
G = 9.81


def test_the_oracle_knows_a_box_the_world_makes_too_heavy():
    """A 20 kg box in the slot: the model's floor friction 0.4 x 20 x 9.81 = 78 N is within two
    80 N robots; the world at +-40 % (seed 39) has 1.4 x 20 kg, mu 0.56 and 48 N robots: 154 N
    against 96 N. PICHS plans the push with the model and the world does not follow (no success);
    the oracle validates its candidates in the world's physics and finds no plan at all."""
    assert np.random.default_rng(SEED).choice([-1.0, 1.0], size=3).tolist() == [1.0, 1.0, -1.0]
    s = parse_scene(slot_scene_dict(20.0, [(0.5, 1.4), (0.5, 2.6)]))
    w = perturbed(s, 0.4, SEED)
    model_N, world_N = 0.4 * 20.0 * G, w.physics.mu_ground * w.obstacle("b").mass * G
    assert model_N < sum(r.max_force for r in s.robots) and world_N > sum(r.max_force for r in w.robots)
    assert world_N == pytest.approx(0.56 * 28.0 * G)
    plain = run_plan(s, RunOptions(mismatch=0.4, seed=SEED, time_limit_s=30.0))
    oracle = run_plan(s, RunOptions(mismatch=0.4, seed=SEED, time_limit_s=30.0, oracle=True))
    assert plain["pushes"] >= 1 and plain["status"] != "success"  # planned, not done
    assert oracle["pushes"] == 0 and oracle["status"] in ("infeasible", "budget_exhausted")


def test_the_oracle_is_a_bench_method_outside_all():
    assert bench.METHODS["pichs-oracle"] == {"oracle": True}
    assert "pichs-oracle" not in bench.parse_methods("all")
    assert bench.parse_methods("pichs,pichs-oracle") == ["pichs", "pichs-oracle"]
