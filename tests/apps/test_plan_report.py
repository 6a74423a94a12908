"""`pichs plan --json`: the replans' wall time (replan_time_s) and the run's (wall_time_s), new
fields beside the promised ones."""
import json

from conftest import TEST_SCENES

from pichs_drake.apps.cli import main

PROMISED = {"status", "planning_time_s", "execution_time_s", "sim_calls", "pushes", "expansions", "visited",
            "replans", "plan", "final_poses", "vehicle_reached_goal", "controllers"}


def _plan(tmp_path, *extra) -> tuple[int, dict]:
    out = tmp_path / "plan.json"
    code = main(["plan", str(TEST_SCENES / "one_box.yaml"), "--json", str(out), "--quiet", *extra])
    return code, json.loads(out.read_text())


def test_replan_time_is_zero_without_a_replan(tmp_path):
    """one_box as modelled: one push, no replan; replan_time_s is exactly 0 and the run's wall time
    covers its planning."""
    code, rep = _plan(tmp_path)
    assert code == 0 and rep["status"] == "success" and PROMISED <= set(rep)
    assert rep["replans"] == 0 and rep["replan_time_s"] == 0.0
    assert rep["wall_time_s"] > rep["planning_time_s"] > 0.0


def test_replan_time_counts_a_replan_forced_by_mismatch(tmp_path):
    """one_box in a world 50 % off (seed 5: the door heavier and stickier, the robots weaker): the
    push falls short, the supervisor replans once and then succeeds. replan_time_s > 0, and it is
    wall time the run spent beyond its first planning."""
    code, rep = _plan(tmp_path, "--mismatch", "0.5", "--seed", "5")
    assert code == 0 and rep["status"] == "success" and PROMISED <= set(rep)
    assert rep["replans"] >= 1 and len(rep["replan_reasons"]) == rep["replans"]
    assert 0.0 < rep["replan_time_s"] < rep["wall_time_s"] - rep["planning_time_s"]


def test_no_execute_reports_the_new_fields_too(tmp_path):
    code, rep = _plan(tmp_path, "--no-execute")
    assert code == 0 and rep["replan_time_s"] == 0.0 and rep["wall_time_s"] >= rep["planning_time_s"]
