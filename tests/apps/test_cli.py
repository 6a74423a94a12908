"""`pichs show` and `pichs demo` write real files from real work; the command line's log filters."""

import numpy as np
import pytest
from conftest import SCENARIOS, TEST_SCENES, base_scene_dict
from matplotlib.image import imread

from pichs_drake.apps.cli import main
from pichs_drake.apps.console import install_log_filters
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


# --------------------------------------------------------------------------------------------
# Outputs: checked before the work (exit 2, one line), written whole, never onto an input


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_plan_never_overwrites_its_scenario(tmp_path, capsys):
    """`plan SCENE --json SCENE` replaced the scenario with the report and exited 0."""
    scene = tmp_path / "s.yaml"
    scene.write_bytes((SCENARIOS / "nominal.yaml").read_bytes())
    before = scene.read_bytes()
    for argv in (["plan", str(scene), "--json", str(scene)], ["plan", str(scene), "--html", str(tmp_path / "s.yaml")],
                 ["hardware", str(scene), "--lcm-url", "memq://", "--log", str(scene)],
                 ["show", str(scene), "-o", str(scene)]):
        assert main(argv) == 2
        assert "is an input of this command" in _one_error_line(capsys)
    assert scene.read_bytes() == before


@pytest.mark.parametrize("command", [
    ["show", "{scene}", "-o", "{out}"], ["wccg", "{scene}", "--png", "{out}"],
    ["plan", "{scene}", "--json", "{out}"], ["plan", "{scene}", "--figures", "{out}"],
    ["bench", "--out", "{out}", "--quiet"], ["demo", "{scene}", "--out", "{out}", "--quiet"],
    ["generate", "--suite", "nominal", "--seed", "1", "-o", "{out}"],
    ["import", "svg", "{scene}", "-o", "{out}"], ["import", "map", "{scene}", "-o", "{out}"],
])
def test_bad_output_paths_are_exit_2_before_the_work(tmp_path, capsys, command):
    """A directory, a device, a path below a file: refused in one line before any planning (the
    bench sweep failed after all its work, a full disk gave exit 1)."""
    scene = str(SCENARIOS / "nominal.yaml")
    a_file = tmp_path / "f.txt"
    a_file.write_text("keep")
    folder_out = "--figures" in command or "--out" in command
    bad = [str(a_file / "below"), "/dev/full"] if folder_out else [str(tmp_path), "/dev/full", str(a_file / "x.png")]
    for out in bad:
        argv = [a.format(scene=scene, out=out) for a in command]
        assert main(argv) == 2, argv
        line = _one_error_line(capsys)
        assert line.startswith("error: ") and out in line
    assert a_file.read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_the_printed_path_is_the_file_written(tmp_path, capsys):
    """An extensionless -o got '.png' appended while 'wrote' named the path given: now the PNG is
    written under exactly that name."""
    out = tmp_path / "picture"
    assert main(["show", str(SCENARIOS / "nominal.yaml"), "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["picture"]
    assert main(["show", str(SCENARIOS / "nominal.yaml"), "-o", str(tmp_path / "p.svg")]) == 0
    assert (tmp_path / "p.svg").read_text().lstrip().startswith("<?xml")


def test_a_failed_write_leaves_the_previous_file(tmp_path, capsys, monkeypatch):
    """A disk that fills up while the PNG is written: exit 2 in one line, the earlier picture
    intact, no temporary file left."""
    from matplotlib.figure import Figure

    out = tmp_path / "scene.png"
    out.write_bytes(b"the previous picture")

    def full_disk(self, fname, **kw):
        with open(fname, "wb") as fh:
            fh.write(b"\x89PNG half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Figure, "savefig", full_disk)
    assert main(["show", str(SCENARIOS / "nominal.yaml"), "-o", str(out)]) == 2
    assert "No space left on device" in _one_error_line(capsys)
    assert out.read_bytes() == b"the previous picture"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.png"]


# --------------------------------------------------------------------------------------------
# Options: finite and in range, one rule and one exit code everywhere


HW = str(SCENARIOS / "hardware_5x6.yaml")
BAD_OPTIONS = [
    ["plan", HW, "--time-limit", "nan"], ["plan", HW, "--time-limit", "0"], ["plan", HW, "--seed", "-1"],
    ["plan", HW, "--mismatch", "1"], ["plan", HW, "--seed", "9" * 5000],
    ["bench", "--seed", "-1"], ["bench", "--time-limit", "inf"], ["bench", "--scenes", "0"],
    ["bench", "--workers", "1e3"],
    ["generate", "--suite", "nominal", "--seed", "-1", "-o", "x.yaml"],
    ["generate", "--suite", "nominal", "--seed", "1", "--obstacles", "1", "-o", "x.yaml"],
    ["generate", "--suite", "hardware", "--seed", "1", "--obstacles", "80", "-o", "x.yaml"],
    ["hardware", HW, "--lcm-url", "memq://", "--standin", "--noise", "nan"],
    ["hardware", HW, "--lcm-url", "memq://", "--standin", "--blackout", "1:nan"],
    ["hardware", HW, "--lcm-url", "memq://", "--standin", "--latency", "inf"],
    ["hardware", HW, "--lcm-url", "memq://", "--time-limit", "-5"],
    ["sim-hardware", HW, "--lcm-url", "memq://", "--duration", "-1"],
    ["sim-hardware", HW, "--lcm-url", "memq://", "--drop", "1.5"],
    ["hardware", HW, "--lcm-url", "udpm://999.1.1.1:7667"], ["hardware", HW, "--lcm-url", "udpm://239.1.1.1:99999"],
    ["hardware", HW, "--lcm-url", "udpm://239.255.76.67:7667?ttl=abc"],
    ["sim-hardware", HW, "--lcm-url", "udpm://10.0.0.1:7667"],
    ["wccg", HW, "--width", "-1"], ["wccg", HW, "--width", "1e400"],
    ["modes", HW, "--obstacle", "o0", "--twist", "nan", "0", "0"],
    ["evalsim", HW, "--obstacle", "o0", "--twist", "0", "inf", "0"],
    ["import", "svg", HW, "-o", "x.yaml", "--scale", "0"], ["import", "svg", HW, "-o", "x.yaml", "--width", "-1"],
    ["import", "map", HW, "-o", "x.yaml", "--start", "nan", "1"], ["import", "map", HW, "-o", "x.yaml", "--robot", "1"],
    ["import", "map", HW, "-o", "x.yaml", "--robot-radius", "0"], ["import", "tiff", HW, "-o", "x.yaml"],
    ["import"],
]


@pytest.mark.parametrize("argv", BAD_OPTIONS, ids=[" ".join(a)[:50] for a in BAD_OPTIONS])
def test_every_bad_numeric_option_is_exit_2_in_one_line(argv, capsys):
    assert main(argv) == 2
    assert _one_error_line(capsys).startswith("error: ")
    assert not capsys.readouterr().out  # refused before any work


def test_the_same_seed_rule_and_message_in_every_command(capsys):
    lines = []
    for cmd in (["plan", HW], ["bench"], ["generate", "--suite", "nominal", "-o", "x.yaml"]):
        assert main(cmd + ["--seed", "-1"]) == 2
        lines.append(_one_error_line(capsys).split("--seed: ")[1].split(" (see ")[0])
    assert len(set(lines)) == 1 and lines[0].startswith("must be an integer in [0, 4294967295]")


def test_an_unreachable_dask_scheduler_is_exit_2(capsys):
    assert main(["bench", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:9", "--quiet",
                 "--scenes", "1", "--out", "/tmp/pichs-never-written"]) == 2
    assert "no Dask scheduler answers" in _one_error_line(capsys)


# --------------------------------------------------------------------------------------------
# Failures: Drake's assertions handled, exit 3 explained on stderr, library warnings not shown


def test_a_drake_assertion_is_an_internal_error_not_an_escape(monkeypatch, capsys):
    """pydrake turns a failed DRAKE_DEMAND into SystemExit(message), which bypassed the handler
    (`sim-hardware --duration -1` printed Drake's 'Failure at ...' and nothing else)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ConstantVectorSource

    from pichs_drake.apps import cli

    monkeypatch.setattr(cli, "cmd_validate", lambda args: Simulator(ConstantVectorSource([1.0])).AdvanceTo(-1.0))
    assert main(["validate", "x.yaml"]) == 1
    line = _one_error_line(capsys)
    assert line.startswith("internal error: SystemExit: Failure at") and "AdvanceTo" in line


def test_exit_3_gives_its_reason_on_stderr(capsys):
    assert main(["plan", str(TEST_SCENES / "walled_off.yaml"), "--no-execute", "--quiet"]) == 3
    out = capsys.readouterr()
    assert "infeasible" in out.out
    err = out.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: walled_off: infeasible: ")


def test_library_warnings_go_to_the_debug_log_not_stderr(tmp_path):
    """In a fresh process: a Python warning, a library logger's warning, a numpy RuntimeWarning
    and Drake's logger reach neither stderr nor stdout; with PICHS_LOG they are in that file, with
    PICHS_DEBUG=1 on stderr."""
    import os
    import subprocess
    import sys

    code = ("import logging, sys, warnings, numpy as np\n"
            "from pichs_drake.apps import cli\n"
            "def noisy(args):\n"
            "    warnings.warn('a python warning')\n"
            "    logging.getLogger('shapely.geos').warning('a shapely warning')\n"
            "    logging.getLogger('drake').warning('a drake warning')\n"
            "    np.log(np.zeros(1))\n"
            "    print('ok')\n"
            "cli.cmd_validate = noisy\n"
            "sys.exit(cli.main(['validate', 'x.yaml']))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PICHS_DEBUG", "PICHS_LOG")}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0 and r.stderr == "" and r.stdout == "ok\n"
    log = tmp_path / "debug.log"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**env, "PICHS_LOG": str(log)})
    assert r.stderr == ""
    text = log.read_text()
    for w in ("a python warning", "a shapely warning", "a drake warning", "divide by zero"):
        assert w in text
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={**env, "PICHS_DEBUG": "1"})
    assert "a shapely warning" in r.stderr


def test_an_error_is_one_line_even_when_a_name_has_a_line_break(tmp_path, capsys):
    bad = tmp_path / "two\nlines.yaml"
    assert main(["validate", str(bad)]) == 2
    assert "two\\nlines.yaml" in _one_error_line(capsys)


def test_numba_gets_a_writable_cache_when_the_package_and_home_are_read_only(tmp_path):
    """Where neither the package's __pycache__ nor the user's cache folder takes files, the
    kernels are cached under the temporary directory instead of refusing to compile."""
    from pichs_drake.scene.kernels import cache_fallback

    a_file = tmp_path / "f"
    a_file.write_text("")
    assert cache_fallback(str(tmp_path / "pkg"), str(a_file / "cache")) is None  # the package's is fine
    folder = cache_fallback(str(a_file / "pkg"), str(a_file / "cache"))  # below a file: nothing can be made
    assert folder is not None and folder.startswith(__import__("tempfile").gettempdir())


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
