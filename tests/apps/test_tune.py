"""`pichs tune`: the report of a push in EvalSim, its numbers recomputed from its own log."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import TEST_SCENES

from pichs_drake.apps.cli import main
from pichs_drake.apps.tune import step_metrics

DOORWAY = str(TEST_SCENES / "doorway_box.yaml")
PUSH = [DOORWAY, "--obstacle", "box", "--twist", "0.3", "0", "0"]


def _settling(t, e, t0, band):
    """Independently: the first time after the step from which every later error is within band."""
    last_out = None
    for k in range(len(t)):
        if t[k] >= t0 - 1e-9 and e[k] > band:
            last_out = k
    if last_out is None:
        return 0.0
    return None if last_out == len(t) - 1 else t[last_out + 1] - t0


def test_tune_writes_its_json_and_png_and_its_numbers_agree_with_its_log(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["tune", *PUSH, "-o", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert json.loads((out / "tune.json").read_text()) == rep
    assert (out / "tune.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / "tune.png").stat().st_size > 30_000
    tr, st, m = rep["trace"], rep["settings"], rep["metrics"]
    t = np.array(tr["t_s"])
    P, R = np.array(tr["obstacle_pose"]), np.array(tr["reference"])
    # the errors are those of the logged poses against the logged reference
    e = np.hypot(P[:, 0] - R[:, 0], P[:, 1] - R[:, 1])
    assert np.allclose(e, tr["position_error_m"], atol=1e-12)
    # the reference is the start pose moved at the commanded twist from reference_start_s on
    t0 = st["reference_start_s"]
    x0 = np.array([4.0, 2.5])
    expect = x0 + np.outer(np.maximum(t - t0, 0.0), [0.3, 0.0])
    assert np.allclose(R[:, :2], expect, atol=1e-9) and math.isclose(t0, 0.03 / 0.1)
    # settling time and steady-state error, recomputed from the log
    band, window = st["band_m"], st["window_s"]
    assert m["settling_time_s"] is not None and 0.0 < m["settling_time_s"] < t[-1] - t0
    assert math.isclose(m["settling_time_s"], _settling(t, e, t0, band), abs_tol=1e-9)
    last = t >= t[-1] - window - 1e-9
    assert math.isclose(m["steady_state_error_m"], float(e[last].mean()), rel_tol=1e-9)
    assert m["steady_state_error_m"] < band  # it settled into the band
    v = np.array(tr["obstacle_velocity"])[:, 0]
    assert math.isclose(m["overshoot_pct"], max(0.0, v[t >= t0 - 1e-9].max() - 0.3) / 0.3 * 100, rel_tol=1e-9)
    # every robot of the mode: commanded and achieved velocity, forces, slip, one sample per check
    assert tr["robots"] and all(len(r["slip_m"]) == len(t) for r in tr["robots"].values())
    assert np.allclose(np.diff(t), st["sample_s"])
    pushing = [n for n, r in tr["robots"].items() if max(r["force_normal_N"]) > 10.0]
    assert pushing  # a robot pushed the box along its face's normal
    # the same rollout as pichs evalsim
    assert main(["evalsim", *PUSH, "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)
    assert {k: ev[k] for k in ("success", "reason", "time_s", "gap_width_after")} == \
        {k: rep["evalsim"][k] for k in ("success", "reason", "time_s", "gap_width_after")}


def test_a_sweep_draws_the_values_side_by_side_and_a_stiffer_position_gain_tracks_closer(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["tune", *PUSH, "--sweep", "q_position=1,100", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "q_position = 1:" in text and "q_position = 100:" in text
    reps = json.loads((out / "sweep.json").read_text())
    assert [r["value"] for r in reps] == [1, 100]
    assert reps[0]["controllers"]["overrides"] == {"push_mpc.q_position": 1.0}
    assert reps[1]["metrics"]["steady_state_error_m"] < 0.5 * reps[0]["metrics"]["steady_state_error_m"]
    assert (out / "sweep.png").stat().st_size > 60_000
    table = (out / "sweep.md").read_text().splitlines()
    assert table[0].startswith("| q_position | success |") and len(table) == 4


@pytest.mark.parametrize("argv,word", [
    (["--set", "q_position=-1"], "--set: push_mpc.q_position: must be"),
    (["--set", "gain=1"], "no such parameter"),
    (["--sweep", "q_position"], "expected KEY=V1,V2"),
    (["--sweep", "horizon=10,2.5"], "integer"),
    (["--band", "0"], "--band"),
])
def test_bad_tune_options_are_exit_2_in_one_line_before_any_run(tmp_path, capsys, argv, word):
    assert main(["tune", *PUSH, "-o", str(tmp_path / "x"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and word in err[0], err
    assert not (tmp_path / "x").exists()


def test_step_metrics_of_known_responses():
    t = np.arange(0.0, 5.0, 0.05)
    e = 0.05 * np.exp(-(t - 1.0) / 0.3) * (t >= 1.0)  # 5 cm after the step at 1 s, decaying
    m = step_metrics(t, e, 0 * t, 0.3 + 0 * t, 0.3, 1.0, band_m=0.02, window_s=1.0)
    k = np.nonzero(e > 0.02)[0][-1] + 1
    assert math.isclose(m["settling_time_s"], t[k] - 1.0) and m["overshoot_pct"] == 0.0
    assert m["steady_state_error_m"] < 1e-4
    assert step_metrics(t, 0 * t + 0.01, 0 * t, 0.36 + 0 * t, 0.3, 1.0)["settling_time_s"] == 0.0
    never = step_metrics(t, t, 0 * t, 0.45 + 0 * t, 0.3, 1.0)
    assert never["settling_time_s"] is None and math.isclose(never["overshoot_pct"], 50.0)
