"""Controller sets: the shipped one loads and is valid, every parameter lives in exactly one file,
bad sets are refused in one line naming the file and the key, overrides and saved sets, and a
changed gain changes what the commands do."""
from __future__ import annotations

import dataclasses
import inspect
import json
import pickle
import re
import shutil
from pathlib import Path

import pytest
import yaml
from conftest import TEST_SCENES

from pichs_drake.apps.cli import main
from pichs_drake.apps.controllers import FILES, ControllerSet, default_dir
from pichs_drake.config import CONTROLLERS_DIR, REPO_ROOT, settings
from pichs_drake.control.push_mpc import PushMpcConfig
from pichs_drake.control.transit_follower import TransitFollower
from pichs_drake.errors import InputError
from pichs_drake.evalsim.rules import EvalSimConfig
from pichs_drake.execution.config import ExecConfig
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.modes.transit import TransitConfig
from pichs_drake.search.pichs import SearchConfig
from pichs_drake.world.lcm_station import HardwareConfig

# Every config dataclass of the controllers, modes, transit, search and execution (the world's own
# numerics, StationConfig, model the simulated plant, not a controller: docs/physics.md).
SCHEMAS = (ModeConfig, TransitConfig, PushMpcConfig, EvalSimConfig, SearchConfig, ExecConfig, HardwareConfig)
# Names that two of them share for two different quantities.
SAME_NAME_OTHER_MEANING = {"time_step_s": "EvalSim's rollout step vs the execution world's step",
                           "max_speed_mps": "the push controller's robot speed vs the hardware bus's command limit"}
DOORWAY = str(TEST_SCENES / "doorway_box.yaml")
SCENE = str(TEST_SCENES / "one_box.yaml")


def _copy(tmp_path):
    d = tmp_path / "set"
    shutil.copytree(CONTROLLERS_DIR, d)
    return d


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_the_shipped_set_loads_and_is_valid():
    cs = ControllerSet.load()
    assert default_dir() == CONTROLLERS_DIR == (REPO_ROOT / "controllers").resolve()  # in a checkout: the repo's
    assert cs.path == str(CONTROLLERS_DIR) and re.fullmatch(r"[0-9a-f]{64}", cs.digest)
    assert cs.evalsim.mpc == cs.mpc and cs.evalsim.transit == cs.transit and cs.evalsim.modes == cs.modes
    assert cs.evalsim.standoff_m == cs.modes.standoff_m
    assert ControllerSet.load(CONTROLLERS_DIR).digest == cs.digest  # the same bytes, the same hash


def _file_mappings() -> list[tuple[str, dict]]:
    """Every mapping of settings in the shipped files: each file's top level (its nested mappings
    left out) and each nested mapping, as (where, {key: value})."""
    out = []
    for f in FILES:
        data = yaml.safe_load((CONTROLLERS_DIR / f).read_text())
        out.append((f, {k: v for k, v in data.items() if not isinstance(v, dict)}))
        out += [(f"{f}: {k}", v) for k, v in data.items() if isinstance(v, dict)]
    return out


def test_every_parameter_is_in_exactly_one_file_with_its_unit():
    """Walk the config dataclasses against the files: each dataclass's settings are the keys of
    exactly one mapping of the five files, every mapping is one dataclass's, and every key's line
    has a [unit] comment."""
    maps = _file_mappings()
    for schema in SCHEMAS:
        names = set(settings(schema))
        hits = [where for where, m in maps if set(m) == names]
        assert len(hits) == 1, f"{schema.__name__}: its settings are the keys of {hits or 'no mapping'}"
    assert len(maps) == len(SCHEMAS), [w for w, m in maps if not any(set(m) == set(settings(s)) for s in SCHEMAS)]
    for f in FILES:
        for line in (CONTROLLERS_DIR / f).read_text().splitlines():
            if re.match(r"\s*\w+:\s*\S", line) and not line.strip().startswith("#"):
                assert re.search(r"#\s*\[[^\]]+\]", line), f"{f}: no [unit] comment: {line}"


def test_no_parameter_is_defined_twice():
    """A name in two dataclasses is one of the known different quantities; the duplicates the set
    resolved stay resolved (one standoff, one vehicle speed, the follower's numbers in transit.yaml)."""
    owners: dict[str, list[str]] = {}
    for schema in SCHEMAS:
        for n in settings(schema):
            owners.setdefault(n, []).append(schema.__name__)
    shared = {n for n, o in owners.items() if len(o) > 1}
    assert shared == set(SAME_NAME_OTHER_MEANING), {n: owners[n] for n in shared}
    assert owners["standoff_m"] == ["ModeConfig"] and owners["vehicle_speed_mps"] == ["SearchConfig"]
    assert "standoff_m" not in {f.name for f in dataclasses.fields(EvalSimConfig)}
    follower = inspect.signature(TransitFollower.__init__).parameters
    assert all(p.default is inspect.Parameter.empty for p in follower.values())  # no speed or gain of its own


BAD = [
    ("push_mpc.yaml", "q_position: 100.0", "q_gain: 100.0", r"push_mpc.yaml: q_gain: unknown setting"),
    ("push_mpc.yaml", "k_normal_per_s: 4.0", "k_normal_per_s: -4.0",
     r"push_mpc.yaml: k_normal_per_s: must be a finite number in \[0, inf\), got -4.0"),
    ("push_mpc.yaml", "horizon: 15", "horizon: 1.5", r"push_mpc.yaml: horizon: expected an integer"),
    ("push_mpc.yaml", "r_twist: [1.0, 1.0, 0.2]", "r_twist: [1.0, -1.0, 0.2]", r"push_mpc.yaml: r_twist: must be"),
    ("push_mpc.yaml", "cone_fraction: 0.7", "cone_fraction: 1.5", r"push_mpc.yaml: cone_fraction: must be .* \(0, 1\]"),
    ("modes.yaml", "spacing_m: 0.1", "spacing_m: fast", r"modes.yaml: spacing_m: expected a number"),
    ("search.yaml", "  horizon_s: 8.0", "  horizon_s: 0", r"search.yaml: evalsim.horizon_s: must be .* \(0, inf\)"),
    ("search.yaml", "  guard_m: 0.05", "  guard_mm: 0.05", r"search.yaml: evalsim.guard_mm: unknown setting"),
    ("transit.yaml", "speed_mps: 0.5", "speed_mps: 0.9", r"transit.yaml: follow_max_speed_mps: must be at least"),
    ("execution.yaml", "drive_margin_m: 0.02 ", "drive_margin_m: 0.05 ",
     r"search.yaml: corridor_margin_m: must be at least execution.drive_margin_m \(0.05\): the search's goal"),
    ("execution.yaml", "park_clearance_m: 0.05 ", "park_clearance_m: 0.01 ",
     r"execution.yaml: park_clearance_m: must be at least execution.arrive_tol_m"),
    ("execution.yaml", "tick_s: 0.05", "", r"execution.yaml: tick_s: missing"),
    ("execution.yaml", "  stale_s: 0.25", "  stale_s: -1", r"execution.yaml: hardware.stale_s: must be"),
]


@pytest.mark.parametrize("name,old,new,message", BAD, ids=[b[3][:40] for b in BAD])
def test_a_bad_set_is_refused_with_exit_2_and_one_line(tmp_path, capsys, name, old, new, message):
    d = _copy(tmp_path)
    text = (d / name).read_text()
    assert old in text
    (d / name).write_text(text.replace(old, new, 1))
    assert main(["validate", SCENE, "--controllers", str(d)]) == 2
    line = _one_error_line(capsys)
    assert re.match(rf"error: {re.escape(str(d))}/{message}", line), line
    assert not capsys.readouterr().out


def test_a_bad_set_stops_a_command_that_runs_before_any_work(tmp_path, capsys):
    d = _copy(tmp_path)
    (d / "push_mpc.yaml").write_text((d / "push_mpc.yaml").read_text().replace("q_heading: 2.0", "q_heading: -2.0"))
    assert main(["evalsim", DOORWAY, "--obstacle", "box", "--twist", "0.3", "0", "0", "--controllers", str(d)]) == 2
    assert _one_error_line(capsys).startswith(f"error: {d}/push_mpc.yaml: q_heading: must be")
    (d / "notes.yaml").write_text("a: 1\n")
    assert main(["plan", SCENE, "--controllers", str(d)]) == 2
    assert "notes.yaml: (file): is no file of a controller set" in _one_error_line(capsys)
    assert main(["plan", SCENE, "--controllers", str(d / "nothing")]) == 2
    assert "is not a directory" in _one_error_line(capsys)


def test_overrides_are_checked_and_a_saved_set_loads_back_with_its_comments(tmp_path):
    cs = ControllerSet.load()
    tuned = cs.with_settings(["q_position=50", "search.evalsim.horizon_s=4", "r_twist=[1, 1, 0.5]"])
    assert tuned.mpc.q_position == 50.0 and tuned.rules.horizon_s == 4.0 and tuned.evalsim.mpc.r_twist == [1, 1, 0.5]
    assert tuned.provenance()["overrides"] == {"push_mpc.q_position": 50.0, "search.evalsim.horizon_s": 4.0,
                                               "push_mpc.r_twist": [1.0, 1.0, 0.5]}
    for bad, word in (("q_position=-1", "must be"), ("max_speed_mps=1", "more than one"), ("nope=1", "no such"),
                      ("q_position", "KEY=VALUE"), ("horizon=2.5", "integer")):
        with pytest.raises(InputError, match=word):
            cs.with_settings([bad])
    out = tuned.save(tmp_path / "tuned", header="tuned by a test")
    back = ControllerSet.load(out)
    assert (back.mpc, back.rules, back.search) == (tuned.mpc, tuned.rules, tuned.search)
    text = (out / "push_mpc.yaml").read_text()
    assert text.startswith("# tuned by a test") and re.search(r"^q_position: 50.0 +# \[1/m\^2\]", text, re.M)
    assert (out / "modes.yaml").read_text() == (CONTROLLERS_DIR / "modes.yaml").read_text()  # unchanged: copied
    assert back.digest != cs.digest


def _evalsim(capsys, *extra) -> dict:
    assert main(["evalsim", DOORWAY, "--obstacle", "box", "--twist", "0.3", "0", "0", "--json", *extra]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_push_gain_changed_in_a_copied_set_changes_evalsim_as_expected(tmp_path, capsys):
    """The doorway box pushed 1.3 m straight through: with the position weight 100x lower the box
    lags its reference more and the gap opens later; with a slower approach the robots touch it
    later (the reference waits for them), so the push ends later too."""
    base = _evalsim(capsys)
    d = _copy(tmp_path)
    f = d / "push_mpc.yaml"
    f.write_text(f.read_text().replace("q_position: 100.0", "q_position: 1.0"))
    weak = _evalsim(capsys, "--controllers", str(d))
    assert base["success"] and weak["success"]
    assert weak["time_s"] > base["time_s"] + 0.05, (base["time_s"], weak["time_s"])
    f.write_text(f.read_text().replace("q_position: 1.0", "q_position: 100.0")
                 .replace("approach_speed_mps: 0.1", "approach_speed_mps: 0.05"))
    slow = _evalsim(capsys, "--controllers", str(d))
    assert slow["time_s"] > base["time_s"] + 0.2, (base["time_s"], slow["time_s"])


def test_plan_reports_the_set_that_ran(tmp_path, capsys):
    d = _copy(tmp_path)
    out = tmp_path / "plan.json"
    assert main(["plan", SCENE, "--no-execute", "--quiet", "--controllers", str(d), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["controllers"] == {"path": str(d.resolve()), "hash": ControllerSet.load(d).digest}


def test_a_bench_job_carries_its_set_to_the_worker_and_into_results_csv():
    from pichs_drake.apps import bench

    cs = ControllerSet.load().with_settings(["search.max_depth=4"])
    job = bench.jobs_for("hardware", 1, 0, ["rec-namo"], 20.0, cs)[0]
    assert pickle.loads(pickle.dumps(job)).controllers.search.max_depth == 4  # what a worker receives
    row = bench.run_job(job)
    assert row["controllers"] == cs.path and row["controllers_hash"] == cs.digest
    assert {"controllers", "controllers_hash"} <= set(bench.COLUMNS) and cs.digest[:16] in job.key()


def test_a_set_written_before_later_settings_is_read_with_their_defaults(tmp_path):
    """A set written before the settings of LATER existed (the shipped set with them deleted, as
    at 860934c) loads: those take their dataclass defaults, and the provenance names them; a set
    that lacks any other setting is still refused."""
    from pichs_drake.apps.controllers import LATER, parameters

    d = _copy(tmp_path)
    for f in FILES:
        lines = (d / f).read_text().splitlines(keepends=True)
        keys = {k for q, (ff, s, k, _) in parameters().items() if q in LATER and ff == f}
        (d / f).write_text("".join(ln for ln in lines if ln.split(":")[0].strip() not in keys))
    cs = ControllerSet.load(d)
    assert set(cs.defaults) == set(LATER)
    for q in LATER:
        f, s, k, schema = parameters()[q]
        assert cs.value(q) == getattr(schema(), k)
    assert cs.provenance()["defaults"] == {q: cs.value(q) for q in sorted(LATER)}
    assert "defaults" not in ControllerSet.load().provenance()  # the shipped set has every setting
    text = (d / "execution.yaml").read_text()
    (d / "execution.yaml").write_text(text.replace("tick_s: 0.05", "", 1))
    with pytest.raises(InputError, match="tick_s: missing"):
        ControllerSet.load(d)


def test_the_controller_set_of_860934c_still_loads():
    """The controller files exactly as written at 860934c (tests/apps/data/controllers_860934c)
    load, and the settings that took their defaults are exactly those the files lack (read from
    the YAML itself): chain_pushes, chain_blockers, drive_reroutes, drive_stop_m and tight_margin_m
    were once missing from LATER, and such a set was refused."""
    from pichs_drake.apps.controllers import parameters

    d = Path(__file__).parent / "data" / "controllers_860934c"
    cs = ControllerSet.load(d)
    absent = set()
    for q, (f, section, k, _) in parameters().items():
        data = yaml.safe_load((d / f).read_text()) or {}
        if k not in (data if section is None else data.get(section) or {}):
            absent.add(q)
    assert {"search.chain_pushes", "execution.drive_stop_m", "transit.tight_margin_m"} <= absent
    assert set(cs.defaults) == absent
    for q in absent:
        f, s, k, schema = parameters()[q]
        assert cs.value(q) == getattr(schema(), k)
