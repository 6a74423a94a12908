"""The LCM loop, on memq:// only (never multicast from tests)."""
import filecmp
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, SCENARIOS
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from pichs_drake.apps.cli import main
from pichs_drake.apps.hardware import zero_commands_in_log
from pichs_drake.apps.standin import Faults
from pichs_drake.scene.format import load_scene
from pichs_drake.world import lcm_io
from pichs_drake.world.lcm_station import make_hardware_station

HW = SCENARIOS / "hardware_5x6.yaml"


def test_generated_python_matches_the_lcm_files(tmp_path):
    """lcm-gen on lcmtypes/*.lcm gives exactly the committed pichs_lcm package."""
    exe = Path(__import__("sys").executable).parent / "lcm-gen"
    subprocess.run([str(exe), "-p", "--ppath", str(tmp_path), *sorted(map(str, (ROOT / "lcmtypes").glob("*.lcm")))],
                   check=True)
    gen, ours = tmp_path / "pichs_lcm", ROOT / "pichs_lcm"
    names = sorted(p.name for p in gen.glob("*.py"))
    assert names == sorted(p.name for p in ours.glob("*.py"))
    _, mismatch, errors = filecmp.cmpfiles(gen, ours, names, shallow=False)
    assert not mismatch and not errors


def _station_loop(scene):
    lcm = DrakeLcm("memq://")
    st = make_hardware_station(scene, lcm)
    ctx = st.diagram.CreateDefaultContext()
    sim = Simulator(st.diagram, ctx)
    sim.Initialize()
    sent = []
    lcm.Subscribe(lcm_io.CMD_CHANNEL, lambda d: sent.append(lcm_io.command_t.decode(d)))
    return lcm, st, ctx, sim, sent


def test_estimator_ignores_garbage_and_jumps_and_stale_robots_get_zero():
    s = load_scene(HW)
    lcm, st, ctx, sim, sent = _station_loop(s)
    poses = s.poses()
    st.diagram.GetInputPort("robot_cmd_W").FixValue(st.diagram.GetMyMutableContextFromRoot(ctx),
                                                     np.tile([0.3, 0.0, 0.0], len(s.robots)))
    for k in range(10):  # 0.0 .. 0.45 s: good frames at 20 Hz
        t = 0.05 * k
        sim.AdvanceTo(t)
        lcm.Publish(lcm_io.POSE_CHANNEL, lcm_io.pose_frame(int(t * 1e6), k + 1, poses).encode())
    sim.AdvanceTo(0.5)
    r0 = s.robots[0].name
    assert st.robot_poses(ctx)[r0] == pytest.approx(poses[r0])
    lcm.Publish(lcm_io.POSE_CHANNEL, b"\x00garbage\xff" * 3)  # malformed
    lcm.Publish(lcm_io.POSE_CHANNEL, lcm_io.estop(1, True).encode())  # a foreign type on the channel
    sim.AdvanceTo(0.55)
    jump = dict(poses)
    jump[r0] = (poses[r0][0] + 2.0, poses[r0][1], 0.0)  # 2 m in 50 ms: implausible
    lcm.Publish(lcm_io.POSE_CHANNEL, lcm_io.pose_frame(550_000, 20, jump).encode())
    sim.AdvanceTo(0.6)
    c = st.estimator.counters(ctx)
    assert c["malformed"] >= 1 and c["rejected"] == 1
    assert st.robot_poses(ctx)[r0] == pytest.approx(poses[r0])
    moving = [m for m in sent if 0.1 < m.utime * 1e-6 <= 0.6]
    assert moving and all(math.isclose(m.robots[0].vx, 0.3, abs_tol=1e-9) for m in moving[-3:])
    sim.AdvanceTo(1.2)  # no frames since 0.55 s: stale after 0.25 s
    late = [m for m in sent if m.utime * 1e-6 >= 0.55 + 0.3]
    assert late and all(r.vx == 0.0 and r.vy == 0.0 for m in late for r in m.robots)


def test_estop_stops_everything_and_speed_and_acceleration_are_limited():
    s = load_scene(HW)
    lcm, st, ctx, sim, sent = _station_loop(s)
    st.diagram.GetInputPort("robot_cmd_W").FixValue(st.diagram.GetMyMutableContextFromRoot(ctx),
                                                     np.tile([2.0, 0.0, 0.0], len(s.robots)))
    for k in range(40):
        t = 0.05 * k
        sim.AdvanceTo(t)
        lcm.Publish(lcm_io.POSE_CHANNEL, lcm_io.pose_frame(int(t * 1e6), k + 1, s.poses()).encode())
        if k == 30:
            lcm.Publish(lcm_io.ESTOP_CHANNEL, lcm_io.estop(int(t * 1e6), True, "test").encode())
    vx = [m.robots[0].vx for m in sent]
    assert max(vx) == pytest.approx(0.5)  # speed limit
    assert np.max(np.diff(vx[:12])) <= 2.0 * 0.05 + 1e-9  # acceleration limit, 2 m/s^2 at 20 Hz
    after = [m for m in sent if m.utime * 1e-6 > 30 * 0.05 + 0.1]
    assert after and all(not r.enabled and r.vx == 0.0 for m in after for r in m.robots)


def test_standin_clears_the_hardware_scene(tmp_path):
    out = tmp_path / "hw.json"
    assert main(["hardware", str(HW), "--lcm-url", "memq://", "--standin", "--json", str(out), "--quiet",
                 "--html", str(tmp_path / "hw.html")]) == 0
    assert (tmp_path / "hw.html").stat().st_size > 100_000  # Meshcat view of the estimated poses
    rep = json.loads(out.read_text())
    assert rep["status"] == "success" and rep["corridor_exists"] and rep["pushes"] >= 1
    keys = {"status", "planning_time_s", "execution_time_s", "sim_calls", "pushes", "expansions", "visited",
            "replans", "plan", "final_poses", "vehicle_reached_goal"}
    assert keys <= set(rep)
    import raster_ref

    s = load_scene(HW)
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)


def test_faults_drops_latency_and_a_blackout(tmp_path):
    """20 % of pose frames dropped, 0.1 s latency, and a 1 s tracking blackout at 8 s: it still
    clears the corridor; every command logged from 0.3 s into the blackout to its end is zero, and
    the robots move again after it."""
    out, log = tmp_path / "hw.json", tmp_path / "run.lcmlog"
    assert main(["hardware", str(HW), "--lcm-url", "memq://", "--standin", "--drop", "0.2", "--latency", "0.1",
                 "--blackout", "8:1", "--json", str(out), "--log", str(log), "--quiet"]) == 0
    rep = json.loads(out.read_text())
    assert rep["status"] == "success"
    n, nonzero = zero_commands_in_log(log, 8.3, 9.0)
    assert n >= 10 and nonzero == 0
    n_after, moving_after = zero_commands_in_log(log, 9.5, rep["execution_time_s"])
    assert moving_after > 0
    assert main(["replay", str(log), "--scene", str(HW), "--html", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").stat().st_size > 100_000


def test_bad_url_and_blackout_are_input_errors():
    assert main(["hardware", str(HW), "--lcm-url", "tcp://x", "--standin"]) == 2
    assert main(["hardware", str(HW), "--lcm-url", "memq://", "--standin", "--blackout", "soon"]) == 2


def test_hardware_station_has_the_simulation_ports():
    from pichs_drake.world.station import make_station

    s = load_scene(HW)
    sim_st, hw_st = make_station(s), make_hardware_station(s, DrakeLcm("memq://"))
    for port in ("obstacle_poses_W", "robot_poses_W"):
        assert hw_st.diagram.GetOutputPort(port).size() == sim_st.diagram.GetOutputPort(port).size()
    assert hw_st.diagram.GetInputPort("robot_cmd_W").size() == sim_st.diagram.GetInputPort("robot_cmd_W").size()


def test_standin_faults_drop_and_delay_frames():
    """At 50 Hz for 2 s: with drop 0.5 about half of the 100 frames arrive, each published 0.1 s after
    its capture time; noise 1 cm moves the poses by about that much."""
    from pichs_drake.apps.standin import standin_diagram

    s = load_scene(HW)
    lcm = DrakeLcm("memq://")
    got = []
    diagram, st = standin_diagram(s, lcm, Faults(drop=0.5, latency_s=0.1, noise_m=0.01), 0.005)
    ctx = diagram.CreateDefaultContext()
    st.set_poses(ctx, s.poses())
    sim = Simulator(diagram, ctx)
    lcm.Subscribe(lcm_io.POSE_CHANNEL, lambda d: got.append((ctx.get_time(), lcm_io.pose_frame_t.decode(d))))
    sim.AdvanceTo(2.0)
    assert 30 <= len(got) <= 70
    assert all(t - m.utime * 1e-6 >= 0.1 - 1e-6 for t, m in got)
    err = [math.hypot(b.x - s.obstacle(b.name).pose[0], b.y - s.obstacle(b.name).pose[1])
           for _, m in got for b in m.bodies if b.name.startswith("o")]
    assert 0.005 < float(np.median(err)) < 0.03


def test_replay_of_a_log_with_a_huge_time_gap_finishes(tmp_path, capsys):
    """Two pose frames 10^13 us apart (a corrupt or paused recording) used to be replayed by
    stepping the estimator through 115 days: the pause is now shortened to MAX_GAP_S."""
    import lcm as lcm_py

    from pichs_drake.apps.replay import MAX_GAP_S, replay_times

    s = load_scene(HW)
    log = tmp_path / "gap.lcmlog"
    ev = lcm_py.EventLog(str(log), "w", overwrite=True)
    for k, t_us in enumerate((0, 50_000, 10**13, 10**13 + 50_000)):
        ev.write_event(t_us, lcm_io.POSE_CHANNEL, lcm_io.pose_frame(t_us, k + 1, s.poses()).encode())
    ev.close()
    assert main(["replay", str(log), "--scene", str(HW)]) == 0
    out = capsys.readouterr().out
    assert "4 pose frames over 10000000.0 s" in out and f"1 pauses longer than {MAX_GAP_S:g} s shortened" in out
    assert replay_times([0.0, 1.0, 1e7, 1e7 + 2.0]) == ([0.0, 1.0, 1.0 + MAX_GAP_S, 3.0 + MAX_GAP_S], 1)


def test_replay_refuses_what_is_no_log_file(tmp_path, capsys):
    import os

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path in (fifo, "/dev/zero", tmp_path):
        assert main(["replay", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0]


# ------------------------------------------------------------------ the loop never blocks, the e-stop


class _Operator:
    """Someone on the bus who watches PICHS_STATUS and presses the e-stop (once) at the first
    status message for which `when(status_fields)` holds."""

    def __init__(self, bus, when, reason: str):
        from pichs_drake.apps.hardware import status_fields

        self._fields, self.bus, self.when, self.reason, self.pressed_s = status_fields, bus, when, reason, None
        self.seen: list[dict] = []
        bus.Subscribe(lcm_io.STATUS_CHANNEL, self._on)

    def _on(self, data: bytes) -> None:
        m = lcm_io.SafeStatus.decode(data)
        if m.utime == -1:
            return
        s = self._fields(m)
        self.seen.append(s)
        if self.pressed_s is None and self.when(s, self.seen):
            self.pressed_s = s["t_s"]
            self.bus.Publish(lcm_io.ESTOP_CHANNEL, lcm_io.estop(m.utime + 1, True, self.reason).encode())


def _log(path):
    import lcm as lcm_py

    return [(ev.timestamp * 1e-6, ev.channel, ev.data) for ev in lcm_py.EventLog(str(path), "r")]


def _assert_estopped(rep: dict, log, phase: str) -> float:
    """The run ended estopped in `phase`, the first all-zero command came within 0.1 s of the
    e-stop message, and every command from 0.1 s after it on is zero with every robot disabled.
    Returns the e-stop message's time."""
    assert rep["status"] == "estopped" and rep["estop_phase"] == phase, (rep["status"], rep["estop_phase"])
    assert rep["estop_latency_s"] is not None and rep["estop_latency_s"] <= 0.1
    events = _log(log)
    t_e = next(t for t, ch, d in events if ch == lcm_io.ESTOP_CHANNEL and lcm_io.SafeEstop.decode(d).stop)
    assert t_e <= rep["estop_at_s"] <= t_e + 0.1
    after = [lcm_io.command_t.decode(d) for t, ch, d in events if ch == lcm_io.CMD_CHANNEL and t >= t_e + 0.1]
    assert len(after) >= 5
    assert all(not r.enabled and r.vx == r.vy == r.omega == 0.0 for m in after for r in m.robots)
    assert rep["max_command_gap_s"] <= 0.1 and rep["planning_wall_s"] is not None
    return t_e


def test_an_estop_during_the_first_plan_stops_the_planner(tmp_path):
    """A search that would take a minute, an e-stop message at 1.5 s: the run ends estopped in
    the planning phase, the search is told to stop (the run is over in seconds, not after the
    minute), and the loop published at 20 Hz all along."""
    from conftest import slow_planner

    from pichs_drake.apps.hardware import run_hardware

    s, log = load_scene(HW), tmp_path / "run.lcmlog"
    rep = run_hardware(s, "memq://", Faults(estops=[1.5]), log=str(log), planner=slow_planner(s, 60.0))
    _assert_estopped(rep, log, "planning")
    assert rep["wall_time_s"] < 20.0 and rep["pushes"] == 0 and rep["planning_wall_s"] >= 1.0
    assert rep["estop_reason"] == "stand-in --estop-at 1.5"


def test_a_plan_of_seconds_leaves_the_loop_at_20_hz(tmp_path):
    """The first plan takes 3 s more than PICHS alone: meanwhile the loop's clock runs on at real
    time, commands go out every 0.05 s (all zero: no push without a plan), and the status channel
    says planning, with the planner's progress, at least once a second; the progress line comes
    from it. Then the run clears hardware_5x6, and `pichs replay` gives the same figures from the log."""
    from conftest import slow_planner

    from pichs_drake.apps.hardware import run_hardware

    s, log, seen = load_scene(HW), tmp_path / "run.lcmlog", []
    rep = run_hardware(s, "memq://", Faults(), log=str(log), progress=seen.append, planner=slow_planner(s, 3.0))
    assert rep["status"] == "success" and rep["corridor_exists"]
    assert rep["max_command_gap_s"] <= 0.1 and rep["planning_wall_s"] >= 3.0
    events = _log(log)
    status = [(t, lcm_io.SafeStatus.decode(d)) for t, ch, d in events if ch == lcm_io.STATUS_CHANNEL]
    planning = [(t, m) for t, m in status if m.phase == "planning"]
    t0, t1 = planning[0][0], next(t for t, m in status if t > planning[0][0] and m.phase != "planning")
    assert t1 - t0 >= 2.5  # the loop's clock went on while the planner worked
    assert max(np.diff([t for t, _ in planning] + [t1])) <= 1.0
    assert planning[-1][1].planning_wall_s >= 2.0  # the planner's progress on the way, and its counts at the end
    # the channel's counts are every plan's (replans too); the report's sim_calls too, its expansions the first plan's
    assert status[-1][1].sim_calls == rep["sim_calls"] >= 1 and status[-1][1].expansions >= rep["expansions"] >= 1
    cmds = [(t, lcm_io.command_t.decode(d)) for t, ch, d in events if ch == lcm_io.CMD_CHANNEL and t0 <= t <= t1]
    assert len(cmds) >= 0.9 * (t1 - t0) / 0.05 and max(np.diff([t for t, _ in cmds])) <= 0.1
    assert all(r.vx == r.vy == r.omega == 0.0 for _, m in cmds for r in m.robots)
    phases = [d["phase"] for d in seen]
    assert phases[0] in ("idle", "planning") and "executing" in phases and phases[-1] == "done"
    assert any(d["phase"] == "executing" and d["tasks"] >= 1 and d["task"] == 1 for d in seen)
    out = tmp_path / "replay.json"
    assert main(["replay", str(log), "--scene", str(HW), "--json", str(out)]) == 0
    again = json.loads(out.read_text())
    for k in ("estop_latency_s", "max_command_gap_s", "planning_wall_s"):
        assert again[k] == pytest.approx(rep[k], abs=1e-3)


def test_an_estop_during_a_push(tmp_path):
    """An operator presses the e-stop half a second into the first push (the robots pushing):
    estopped in the push phase, zero commands within 0.1 s, and zero from then on."""
    from pichs_drake.apps.hardware import run_hardware

    bus, log = DrakeLcm("memq://"), tmp_path / "run.lcmlog"

    def pushing(s, seen):
        first = next((x["t_s"] for x in seen if x["step"] == "push"), None)
        return first is not None and s["step"] == "push" and s["t_s"] >= first + 0.45

    op = _Operator(bus, pushing, "test: during a push")
    rep = run_hardware(load_scene(HW), bus, Faults(), log=str(log))
    t_e = _assert_estopped(rep, log, "push")
    assert op.pressed_s is not None and rep["estop_reason"] == "test: during a push"
    from pichs_drake.apps.controllers import ControllerSet

    assert rep["controllers"] == ControllerSet.load().provenance()  # the set that ran, in the report
    before = [lcm_io.command_t.decode(d) for t, ch, d in _log(log) if ch == lcm_io.CMD_CHANNEL and t < t_e]
    assert not lcm_io.zero_command(before[-1])  # they were moving when it came


@pytest.mark.filterwarnings("ignore:mu_obstacle")  # the stickier floor: Drake's friction combination, reported
def test_an_estop_during_a_replan_forced_by_mismatch(tmp_path):
    """The stand-in's world heavier and stickier than the model, its robots weaker (mismatch 0.5,
    seed 5): the first push falls short and the supervisor replans; an e-stop at the first
    replanning status ends the run estopped in the planning phase, the replan cancelled."""
    from conftest import slow_planner

    from pichs_drake.apps.hardware import run_hardware

    bus, log, s = DrakeLcm("memq://"), tmp_path / "run.lcmlog", load_scene(HW)
    op = _Operator(bus, lambda st, seen: st["phase"] == "replanning", "test: during a replan")
    rep = run_hardware(s, bus, Faults(mismatch=0.5, seed=5), log=str(log), planner=slow_planner(s, 1.0))
    _assert_estopped(rep, log, "planning")
    assert op.pressed_s is not None and rep["replans"] == 1 and rep["pushes"] >= 1


def test_the_estop_option_of_the_standin_exits_3_with_the_figures(tmp_path):
    """`pichs hardware ... --standin --estop-at 2 --json F` exits 3, status estopped, and the JSON
    says when and why and has the three timing figures; `pichs replay` finds them in the log."""
    out, log = tmp_path / "hw.json", tmp_path / "run.lcmlog"
    assert main(["hardware", str(HW), "--lcm-url", "memq://", "--standin", "--estop-at", "2", "--json", str(out),
                 "--log", str(log), "--quiet"]) == 3
    rep = json.loads(out.read_text())
    assert rep["status"] == "estopped" and 2.0 <= rep["estop_at_s"] <= 2.1
    assert rep["estop_reason"] == "stand-in --estop-at 2" and rep["reason"] == "e-stop: stand-in --estop-at 2"
    assert rep["estop_latency_s"] <= 0.1 and rep["max_command_gap_s"] <= 0.1 and rep["planning_wall_s"] > 0.0
    _assert_estopped(rep, log, rep["estop_phase"])
    r = tmp_path / "replay.json"
    assert main(["replay", str(log), "--json", str(r)]) == 0
    again = json.loads(r.read_text())
    assert again["estop_latency_s"] == pytest.approx(rep["estop_latency_s"], abs=1e-3)
    assert main(["hardware", str(HW), "--lcm-url", "memq://", "--standin", "--estop-at", "soon"]) == 2
