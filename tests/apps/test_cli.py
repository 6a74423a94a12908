"""`pichs show` and `pichs demo` write real files from real work; the command line's log filters."""

import numpy as np
from conftest import SCENARIOS, base_scene_dict
from matplotlib.image import imread

from pichs_drake.apps.cli import install_log_filters, main
from pichs_drake.scene.format import parse_scene


def test_show_writes_a_picture(tmp_path, capsys):
    out = tmp_path / "scene.png"
    assert main(["show", str(SCENARIOS / "nominal.yaml"), "-o", str(out)]) == 0
    img = imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 500
    # the picture is not blank: movable obstacles are drawn in their tan colour
    tan = np.array([0xD1, 0x9A, 0x5B]) / 255
    assert (np.abs(img[..., :3] - tan).max(axis=2) < 0.03).sum() > 5000


def test_show_bad_file_is_one_line(tmp_path, capsys):
    assert main(["show", str(tmp_path / "missing.yaml"), "-o", str(tmp_path / "x.png")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_demo_runs_the_pipeline_in_drake(tmp_path, capsys):
    """Plan, execute, drive: the summary says success, an obstacle really moved in the simulation,
    and the recording and figures are written."""
    import json
    import math

    from pichs_drake.scene.format import load_scene

    assert main(["demo", str(SCENARIOS / "nominal.yaml"), "--out", str(tmp_path), "--quiet"]) == 0
    assert "success" in capsys.readouterr().out
    rep = json.loads((tmp_path / "summary.json").read_text())
    assert rep["status"] == "success" and rep["pushes"] >= 1 and rep["vehicle_reached_goal"]
    s = load_scene(SCENARIOS / "nominal.yaml")
    moved = max(math.dist(rep["final_poses"][o.name][:2], o.pose[:2]) for o in s.obstacles)
    assert moved > 0.3
    html = (tmp_path / "demo.html").read_text()
    assert len(html) > 100_000 and "<html" in html.lower()
    assert imread(tmp_path / "demo.png").shape[1] > 500 and (tmp_path / "ranked_gaps.png").exists()


def test_only_the_deformable_half_space_notice_is_silenced(caplog):
    """The command line drops Drake's notice about rigid half spaces and deformable contact (printed
    once per process, at the first station); other Drake warnings still pass."""
    import logging

    from pichs_drake.world.station import make_station

    install_log_filters()
    with caplog.at_level(logging.INFO, logger="drake"):
        make_station(parse_scene(base_scene_dict()))
        logging.getLogger("drake").warning("Rigid (non-deformable) half spaces are not currently supported for "
                                           "deformable contact; registration is allowed, but no contact data will be reported.")
        logging.getLogger("drake").warning("some other drake warning")
    msgs = [r.getMessage() for r in caplog.records]
    assert "some other drake warning" in msgs
    assert not any("deformable" in m for m in msgs)


def test_the_progress_line_reads_plan_reports_and_status_messages():
    """`pichs plan`'s reports and `pichs hardware`'s status messages (apps.hardware.status_fields)
    give one line each: planning or replanning with the planner's progress, push k of n, the end."""
    from pichs_drake.apps.cli import progress_line

    assert progress_line({"phase": "planning", "expansions": 3, "sim_calls": 5, "elapsed_s": 1.3}) == \
        "planning: 3 expansions, 5 simulations, 1.3 s"
    assert progress_line({"phase": "executing", "task": 1, "obstacle": "o2", "replans": 0}) == \
        "executing: push 1 (o2), 0 replans"
    status = {"phase": "replanning", "step": "planning", "task": 0, "tasks": 0, "obstacle": "", "replans": 1,
              "expansions": 7, "sim_calls": 9, "planning_wall_s": 2.5, "status": "replanning", "reason": "", "t_s": 9.0}
    assert progress_line(status) == "replanning: 7 expansions, 9 simulations, 2.5 s"
    assert progress_line({**status, "phase": "executing", "task": 2, "tasks": 3, "obstacle": "o4"}) == \
        "executing: push 2 of 3 (o4), 1 replans"
    assert progress_line({**status, "phase": "estopped", "reason": "e-stop: operator"}) == "estopped: e-stop: operator"
