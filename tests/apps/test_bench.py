"""`pichs bench`: jobs, tables (with the failures by cause, `failure_class`) and a sweep on a Dask LocalCluster (loopback) equal to a local one."""
import csv
import json

import pytest

from pichs_drake.apps import bench
from pichs_drake.apps.bench_report import table_md, wilson
from pichs_drake.apps.cli import main
from pichs_drake.errors import InputError


def test_wilson_interval():
    lo, hi = wilson(40, 40)
    assert hi == 1.0 and 0.90 < lo < 0.92  # 40 of 40: 91.2 % lower bound
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and 0.27 < hi < 0.29
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(1 - hi)


def test_suites_expand_to_jobs():
    j = bench.jobs_for("density8x8", 2, 5, ["pichs"], 100.0)
    assert [x.obstacles for x in j] == [15, 15, 30, 30, 45, 45] and [x.seed for x in j[:2]] == [5, 6]
    j = bench.jobs_for("mismatch", 1, 0, ["pichs", "rec-namo"], 50.0)
    assert {(x.mismatch, x.method) for x in j} == {(0.2, "pichs"), (0.2, "rec-namo"), (0.4, "pichs"), (0.4, "rec-namo")}
    assert {x.robots for x in bench.jobs_for("robots", 1, 0, ["pichs"], 1.0)} == {2, 3, 4}  # 2: the comparison, same rooms
    assert len(bench.parse_methods("all")) == 7
    with pytest.raises(InputError):
        bench.parse_methods("pichs,astar")
    with pytest.raises(InputError):
        bench.jobs_for("tiny", 1, 0, ["pichs"], 1.0)


def test_table_has_the_papers_row():
    rows = [{"method": "pichs", "success": True, "planning_time_s": 1.0, "execution_time_s": 20.0, "sim_calls": 5,
             "pushes": 2}, {"method": "pichs", "success": False, "planning_time_s": 3.0, "execution_time_s": 0.0,
                            "sim_calls": 9, "pushes": 0}]
    t = table_md(rows, "x")
    assert "| pichs | 50.0 % (9-91) | 2.00 | 20.0 | 7 | 2 | 2 |" in t and "*92.5 %*" in t


def test_table_records_the_commit_its_runs_ran_at():
    """Every run's row carries the commit of the code it ran (that of this checkout, as git itself
    names it); table.md names it, and says so when a resumed sweep's rows come from two commits."""
    import subprocess

    from pichs_drake.apps.provenance import PACKAGE_DIR, code_commit, library_versions

    head = subprocess.run(["git", "-C", str(PACKAGE_DIR.parent), "log", "-1", "--format=%h", "--abbrev=7"],
                          capture_output=True, text=True, check=True).stdout.strip()
    assert code_commit().split("+")[0] == head and code_commit() in (head, head + "+changes")
    row = bench.run_job(bench.jobs_for("hardware", 1, 0, ["rec-namo"], 5.0)[0])
    assert row["commit"] == code_commit()
    one = dict(method="pichs", success=True, planning_time_s=1.0, execution_time_s=2.0, sim_calls=1, pushes=1)
    t = table_md([dict(one, commit="aaaaaaa"), dict(one, commit="aaaaaaa")], "x")
    assert "**Code:** commit aaaaaaa (all 2 runs)" in t and f"numpy {library_versions()['numpy']}" in t
    t = table_md([dict(one, commit="aaaaaaa"), dict(one, commit="bbbbbbb"), dict(one)], "x")
    assert "commits DIFFER between runs: aaaaaaa (1 run), bbbbbbb (1 run), not recorded (1 run)" in t


def test_an_installed_copy_inside_another_checkout_names_no_commit(monkeypatch, tmp_path):
    """A package that is not the top of its checkout (an installed copy in a venv that happens to lie
    inside some repository) must not take that repository's commit for its own."""
    from pichs_drake.apps import provenance

    fake = provenance.PACKAGE_DIR.parent / "docs" / "pichs_drake"  # inside this checkout, not its top
    monkeypatch.setattr(provenance, "PACKAGE_DIR", fake)
    provenance.code_commit.cache_clear()
    try:
        assert provenance.code_commit() == provenance.UNKNOWN
    finally:
        monkeypatch.undo()
        provenance.code_commit.cache_clear()
    assert provenance.code_commit() != provenance.UNKNOWN  # this checkout's own package


def test_dask_local_cluster_gives_the_local_rows(tmp_path):
    """The same two rec-namo jobs (no simulation in planning, so fast) in this process and on a
    two-worker LocalCluster on loopback: the same rows, in job order."""
    from dask.distributed import Client, LocalCluster

    jobs = bench.jobs_for("hardware", 2, 0, ["rec-namo"], 20.0)
    local = bench.run_jobs(jobs)
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        remote = bench.run_jobs(jobs, client.get_executor())
        addr = cluster.scheduler_address
        assert main(["bench", "--suite", "hardware", "--scenes", "1", "--methods", "rec-namo", "--executor", "dask",
                     "--scheduler", addr, "--workers", "2", "--out", str(tmp_path), "--quiet"]) == 0
    key = ("scene", "method", "status", "pushes", "sim_calls")
    assert [tuple(r[k] for k in key) for r in local] == [tuple(r[k] for k in key) for r in remote]
    with open(tmp_path / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 1 and set(bench.COLUMNS) <= set(rows[0])
    assert (tmp_path / "table.md").read_text().startswith("### hardware")
    for png in ("planning_time.png", "success_vs_obstacles.png", "table.png", "counts.png"):
        assert (tmp_path / png).stat().st_size > 5_000


def test_journal_resumes_an_interrupted_sweep(tmp_path):
    """A job already in the journal is not run again (its recorded row comes back unchanged, even a
    row no run could give); the others run and are appended; a line cut short is ignored."""
    jobs = bench.jobs_for("hardware", 2, 0, ["rec-namo"], 20.0)
    journal = tmp_path / "journal.jsonl"
    fake = {"scene": "recorded", "method": "rec-namo", "status": "from the journal", "sim_calls": 0}
    journal.write_text(json.dumps({"key": jobs[0].key(), "row": fake}) + "\n" + '{"key": "cut sh')
    calls = []
    rows = bench.run_jobs(jobs, progress=calls.append, journal=journal)
    assert rows[0] == fake and rows[1]["scene"] == jobs[1].scene().name
    assert len(calls) == 1  # only the second job ran
    again = bench.run_jobs(jobs, progress=calls.append, journal=journal)
    assert len(calls) == 1 and again[1] == json.loads(json.dumps(rows[1]))


def test_nominal_two_scenes_every_method_end_to_end(tmp_path):
    """`pichs bench --suite nominal --scenes 2 --methods all` with a short time limit: a row per
    scene and method, statuses from the contract, every planner within its time limit (plus one
    rollout's grace), rec-namo without simulations, success exactly for success/already_clear."""
    limit = 3.0
    assert main(["bench", "--suite", "nominal", "--scenes", "2", "--methods", "all", "--time-limit", str(limit),
                 "--out", str(tmp_path), "--quiet"]) == 0
    with open(tmp_path / "results.csv") as fh:
        rows = list(csv.DictReader(fh))
    want = {(f"nominal-00{i}", m) for i in range(2) for m in bench.parse_methods("all")}
    assert {(r["scene"], r["method"]) for r in rows} == want
    ok = {"success", "already_clear", "infeasible", "budget_exhausted", "execution_failed"}
    for r in rows:
        assert r["status"] in ok, r
        # a round of rollouts started within the limit may finish past it, the longer the busier the machine
        # (the rule itself, checked before each round, is tested with a fake clock in tests/search/test_same_rules.py)
        assert float(r["planning_time_s"]) <= limit + 10.0, r
        if r["success"] == "True":  # success is the world's verdict: the vehicle drove to its goal
            assert r["vehicle_reached_goal"] == "True" and float(r["execution_time_s"]) > 0, r
        if r["method"] == "rec-namo":
            assert r["sim_calls"] == "0"
        assert (r["failure"] == "") == (r["success"] == "True") and r["failure"] in ("", *bench.FAILURES), r
        assert (r["failure_reason"] != "") == (r["failure"] != ""), r
        assert float(r["wall_time_s"]) >= float(r["planning_time_s"]) and float(r["replan_time_s"]) >= 0.0, r
    # the same rules for every method, recorded per run; a plan cost for every simulated plan that succeeded
    assert {tuple(r[k] for k in ("time_limit_s", "max_sim_calls", "rollouts_per_round", "rollout_workers"))
            for r in rows} == {(f"{limit}", "5000", "2", rows[0]["rollout_workers"])}
    for r in rows:
        if r["success"] == "True" and r["method"] != "rec-namo" and r["status"] == "success":
            assert float(r["plan_cost"]) > 0, r
        if r["success"] != "True" or (r["method"] == "rec-namo" and r["status"] == "success"):
            assert r["plan_cost"] == "", r  # no plan, or pushes not simulated
    table = (tmp_path / "table.md").read_text()
    assert table.count("| pichs") >= 1 and "#### failures by cause" in table
    assert "**Rules (the same for every method):** planning time limit 3 s" in table
    assert "#### medians with 95 % bootstrap intervals" in table and "#### paired per scene: pichs" in table
    assert "| pichs-w1 | 2 |" in table  # paired on both scenes


CLASSES = [  # (status, reason as the search or the supervisor gives it, class)
    ("success", "corridor open", ""),
    ("already_clear", "the corridor exists", ""),
    ("budget_exhausted", "time limit", "planning_budget"),
    ("budget_exhausted", "simulation budget", "planning_budget"),
    ("infeasible", "no validated push opens the way (search space exhausted)", "no_candidate"),
    ("infeasible", "fixed obstacles or walls block every corridor", "no_candidate"),
    ("execution_failed", "the corridor is still closed after 3 replans (last: after door: door is 1.13 m from its "
                         "predicted pose)", "corridor_closed"),
    ("execution_failed", "the corridor is still closed after 1 replans (last: after o2: transit: r0: no "
                         "collision-free path to (1.000, 2.000))", "robot_stuck"),
    ("execution_failed", "replan: budget_exhausted (time limit)", "corridor_closed"),
    ("execution_failed", "the vehicle touched a robot (r0)", "vehicle_touched"),
    ("execution_failed", "the vehicle touched an obstacle (o3)", "vehicle_touched"),
    ("execution_failed", "parking: r0 cannot get clear of the vehicle's corridor (no free spot)", "robot_stuck"),
    ("execution_failed", "the vehicle stopped: o12 moved into its way (after 3 new corridors)", "corridor_closed"),
    ("execution_failed", "parking: parking moved o4 into the vehicle's corridor", "robot_stuck"),
    ("execution_failed", "the vehicle did not reach its goal", "other"),
    ("estopped", "e-stop: operator", "other"),
    ("error: RuntimeError: boom", "", "other"),
]


@pytest.mark.parametrize("status,reason,cls", CLASSES, ids=[f"{c[0][:16]}-{c[2] or 'ok'}" for c in CLASSES])
def test_failure_class_of_a_status_and_reason(status, reason, cls):
    assert bench.failure_class(status, reason) == cls
    assert cls == "" or cls in bench.FAILURES


def test_failure_class_of_a_budget_exhausted_run():
    """A nominal job with a 0.05 s time limit runs out of it: planning_budget, the search's reason
    with it; no replan, and the run's wall time recorded."""
    row = bench.run_job(bench.Job("nominal", 0, "pichs", 0.05))
    assert row["status"] == "budget_exhausted" and not row["success"]
    assert (row["failure"], row["failure_reason"]) == ("planning_budget", "time limit")
    assert row["replan_time_s"] == 0.0 and row["wall_time_s"] > 0.0


def test_failure_class_of_execution_failed_runs():
    """Two runs that fail in the execution, classed from the reasons the supervisor gave: one_box in
    a world 90 % off (the door hardly moves; max_replans replans do not open the corridor):
    corridor_closed; narrow_hall (r0 cannot get out of the vehicle's way): robot_stuck."""
    from conftest import TEST_SCENES

    from pichs_drake.apps.controllers import ControllerSet
    from pichs_drake.apps.plan import RunOptions, run_plan
    from pichs_drake.scene.format import load_scene

    rep = run_plan(load_scene(TEST_SCENES / "one_box.yaml"), RunOptions(mismatch=0.9, seed=5))
    n = ControllerSet.load().execution.max_replans
    assert rep["status"] == "execution_failed" and rep["replans"] == n and rep["replan_time_s"] > 0.0
    assert bench.failure_class(rep["status"], rep["execution_reason"]) == "corridor_closed", rep["execution_reason"]
    rep = run_plan(load_scene(TEST_SCENES / "narrow_hall.yaml"), RunOptions())
    assert rep["status"] == "execution_failed" and not rep["vehicle_touched"]
    assert bench.failure_class(rep["status"], rep["execution_reason"]) == "robot_stuck", rep["execution_reason"]


def test_table_counts_the_failures_by_class():
    """table.md's failure table: one count per class and method, the `other` runs' reasons listed;
    a row of an older journal (no failure column) is classed by its status."""
    def row(m, scene, status, failure, reason=""):
        return {"method": m, "scene": scene, "success": failure == "", "status": status, "failure": failure,
                "failure_reason": reason, "planning_time_s": 1.0, "execution_time_s": 1.0, "sim_calls": 1, "pushes": 1}

    rows = [row("pichs", "a", "success", ""), row("pichs", "b", "budget_exhausted", "planning_budget", "time limit"),
            row("pichs", "c", "execution_failed", "vehicle_touched", "the vehicle touched a robot (r0)"),
            row("pichs", "d", "estopped", "other", "e-stop: operator"), row("rec-namo", "a", "infeasible", "")]
    del rows[-1]["failure"]
    rows[-1]["success"] = False
    t = table_md(rows, "x")
    assert "| method | planning_budget | no_candidate | corridor_closed | vehicle_touched | robot_stuck | other | failed |" in t
    assert "| pichs | 1 | 0 | 0 | 1 | 0 | 1 | 3 of 4 |" in t and "| rec-namo | 0 | 1 | 0 | 0 | 0 | 0 | 1 of 1 |" in t
    assert "- pichs, d: e-stop: operator" in t and "vehicle touched a robot" not in t


def test_team_summary_pairs_the_same_rooms(tmp_path):
    """Hand-made rows: two rooms, teams of 2 and 4; the ratio is taken on the room both cleared."""
    from pichs_drake.apps.teams_report import save_team_plot, team_summary, teams_md

    def row(scene, k, ok, clearing, planning=1.0):
        return {"scene": scene, "robots": k, "success": ok, "clearing_time_s": clearing, "planning_time_s": planning}

    rows = [row("a", 2, True, 40.0), row("b", 2, False, 0.0, 100.0),
            row("a", 4, True, 24.0, 3.0), row("b", 4, True, 30.0, 5.0)]
    two, four = team_summary(rows)
    assert (two["robots"], two["k_ok"], two["n"], two["clearing_median_s"]) == (2, 1, 2, 40.0)
    assert (four["k_ok"], four["clearing_median_s"], four["planning_median_s"]) == (2, 27.0, 4.0)
    assert four["pairs"] == 1 and four["ratio_median"] == pytest.approx(0.6)  # room a only: 24 / 40
    assert two["ratio_median"] == pytest.approx(1.0)
    md = teams_md(rows)
    assert "| 4 | 2 of 2" in md and "0.60" in md
    assert save_team_plot(rows, tmp_path / "t.png").stat().st_size > 1000
