"""EvalSim rollouts in Drake: opening a slot, refusing the impossible, determinism."""
import threading

import numpy as np
import pytest
from conftest import base_scene_dict, slot_scene_dict

from pichs_drake.errors import InfeasibleModeError
from pichs_drake.evalsim.rollout import EvalSim
from pichs_drake.evalsim.rules import EvalSimConfig, verdict
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.report import assign_robots
from pichs_drake.modes.solve import solve_mode
from pichs_drake.scene.format import parse_scene, scene_to_dict
from pichs_drake.scene.geometry import gap_width


def slot_scene(mass, box_x=3.0):
    """A fixed wall across x = 3 with a 1.2 m slot; a 0.5 x 1.0 box sits in the slot."""
    return parse_scene(slot_scene_dict(mass, [(0.5, 0.5), (0.5, 3.5)], box_x))


def candidate(scene, twist_W, name="b"):
    o = scene.obstacle(name)
    mode = solve_mode(scene, o, mech.twist_to_body(np.asarray(twist_W, float), o.pose[2]))
    c = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B), 0.18, 0.03)
    return mode, assign_robots(scene, c)


@pytest.fixture(scope="module")
def light():
    s = slot_scene(8.0)
    return s, EvalSim(s)


def test_light_box_pushed_out_of_the_slot_opens_the_gap(light):
    s, ev = light
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    res = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    assert res.success, res.reason
    assert res.gap_width_before == pytest.approx(0.1)
    assert res.gap_width_after >= 1.0 + 0.1  # W plus the safety margin
    assert res.final_poses["b"][0] > 3.5  # it moved out along the slot, in the simulation
    assert res.final_poses["lo"] == s.obstacle("lo").pose and res.final_poses["hi"] == s.obstacle("hi").pose
    assert res.time_s > 0 and res.effort > 0
    # the reported final gap is the final scene's
    assert gap_width(s.with_poses(res.final_poses), ("b", "hi")) == pytest.approx(res.gap_width_after)


def test_repeated_and_threaded_rollouts_equal_serial(light):
    s, ev = light
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    a = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    b = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    assert a.final_poses == b.final_poses and a.effort == b.effort
    out = [None, None]

    def run(i):
        out[i] = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))

    th = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    [t.start() for t in th]
    [t.join() for t in th]
    assert out[0].final_poses == a.final_poses and out[1].final_poses == a.final_poses


def test_too_heavy_fails_with_a_reason_and_does_not_move():
    s = slot_scene(60.0)  # 0.4 * 60 * 9.81 = 235 N > 2 x 80 N
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    res = EvalSim(s).rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    assert not res.success and "stall" in res.reason
    moved = np.hypot(res.final_poses["b"][0] - 3.0, res.final_poses["b"][1] - 2.0)
    assert moved < 0.01


def test_a_passage_test_true_before_the_push_does_not_make_a_stalled_push_a_success():
    """The 60 kg box the robots cannot move (test above), with a second success test that already
    holds where the push starts (a passage open before it): the push does not "succeed" standing
    still, it stalls as without the test. A test that only turns true once the box has moved 5 cm
    (it never does) changes nothing either."""
    s = slot_scene(60.0)
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    ev = EvalSim(s)
    calls = []

    def always(scene):
        calls.append(scene.obstacle("b").pose)
        return True

    res = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"), opened=always)
    assert not res.success and "stall" in res.reason and len(calls) == 1  # asked once, at the start
    moved = ev.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"),
                       opened=lambda sc: sc.obstacle("b").pose[0] > 3.05)
    assert not moved.success and moved.reason == res.reason and moved.final_poses == res.final_poses


def test_a_push_into_the_wall_fails():
    d = base_scene_dict()
    d["obstacles"] = [{"name": "b", "shape": "box", "size": [0.6, 0.4], "pose": [5.6, 2.0, 0.0], "mass": 8.0},
                      {"name": "c", "shape": "box", "size": [0.4, 0.4], "pose": [5.6, 2.9, 0.0], "mass": 8.0}]
    d["vehicle"] = {"width": 1.0, "start": [0.6, 2.0], "goal": [0.6, 3.4]}
    s = parse_scene(d)
    mode, robots = candidate(s, (0.3, 0.0, 0.0))  # toward the right wall, 0.1 m away
    res = EvalSim(s).rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "c"))
    assert not res.success
    assert res.final_poses["b"][0] + 0.3 <= 6.0 + 0.01  # the wall held it


def test_unreachable_precontact_fails_without_simulating():
    s = slot_scene(8.0)
    # a push from the far side of the slot, as the mode solver finds it with the robots over there
    # (from where they stand it offers no contact on that side: they could not get there)...
    far = s.with_poses({"r0": (5.5, 0.5, 0.0), "r1": (5.5, 3.5, 0.0)})
    with pytest.raises(InfeasibleModeError):
        solve_mode(s, s.obstacle("b"), np.array([-0.3, 0.0, 0.0]))
    mode, robots = candidate(far, (-0.3, 0.0, 0.0))
    d = scene_to_dict(s)  # ...rolled out with the robots on this side and the far side closed by a fixed rack
    d["obstacles"].append({"name": "rack", "shape": "box", "size": [0.3, 3.8], "pose": [4.6, 2.0, 0.0],
                           "movable": False})
    s2 = parse_scene(d)
    res = EvalSim(s2).rollout("b", (-0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    assert not res.success and res.reason.startswith("unreachable") and res.simulated is False
    assert res.final_poses == s2.poses()


def test_evalsim_command(tmp_path, capsys):
    from pichs_drake.apps.cli import main
    from pichs_drake.scene.format import save_scene

    f = tmp_path / "slot.yaml"
    save_scene(slot_scene(8.0), f)
    assert main(["evalsim", str(f), "--obstacle", "b", "--twist", "0.3", "0", "0", "--json"]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"success", "reason", "between", "gap_width_before", "gap_width_after", "time_s",
                        "effort", "final_poses", "wall_ms"}
    assert out["success"] is True and out["between"][0] == "b"
    assert set(out["final_poses"]) == {"lo", "hi", "b", "r0", "r1"}
    assert main(["evalsim", str(f), "--obstacle", "lo", "--twist", "0.3", "0", "0"]) == 2  # fixed: no gap to open
    assert main(["evalsim", str(f), "--obstacle", "zz", "--twist", "0.3", "0", "0"]) == 2


def test_leaving_far_bodies_out_never_changes_the_result():
    """A box pushed along the slot runs into a second, movable box 0.6 m beyond it (left out of the
    reduced plant at first): the guard adds it and the result equals the whole-scene rollout's. A
    third box far away is never simulated and never moves."""
    from dataclasses import replace

    from pichs_drake.evalsim.rules import EvalSimConfig
    from pichs_drake.scene.model import Obstacle

    s = slot_scene(8.0)
    s = replace(s, obstacles=s.obstacles + (
        Obstacle(name="c", shape="box", pose=(3.85, 2.0, 0.0), size=(0.3, 0.6), mass=4.0),
        Obstacle(name="far", shape="box", pose=(5.5, 0.5, 0.0), size=(0.4, 0.4), mass=4.0)))
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    reduced = EvalSim(s)
    whole = EvalSim(s, EvalSimConfig(near_m=0.0))
    a = reduced.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    b = whole.rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
    assert reduced.stats["fallbacks"] >= 1  # it did come near the left-out box
    assert (a.success, a.reason) == (b.success, b.reason)
    for name in ("b", "c"):
        assert np.allclose(a.final_poses[name], b.final_poses[name], atol=0.01), name
    assert a.final_poses["c"][0] > 3.86  # the second box was really pushed, in a plant that had it
    assert a.final_poses["far"] == s.obstacle("far").pose


def test_verdict_accepts_a_push_cut_short_only_with_real_widening():
    """The success rule, case by case: a push stopped by lost contact or a stall counts only with
    partial_widening_m of widening; one held to the horizon with min_widening_m; an obstacle
    outside the room always fails; reaching the target needs some widening unless already wide."""
    cfg = EvalSimConfig(min_widening_m=0.05, partial_widening_m=0.1)
    T = 1.2  # target width

    def v(reached=False, reason="horizon reached", held=True, before=0.5, after=0.5, inside=True, is_open=False):
        return verdict(reached, reason, held, before, after, T, inside, is_open, cfg)

    assert v(reason="contact lost during the push", held=False, after=0.65) == (
        True, "gap widened by 0.150 m (contact lost during the push)")
    assert v(reason="contact lost during the push", held=False, after=0.58)[0] is False
    assert v(reason="stalled: the obstacle stopped moving", after=0.62)[0] is True
    assert v(reason="stalled: the obstacle stopped moving", after=0.55)[0] is False
    assert v(after=0.56) == (True, "gap widened by 0.060 m")  # held to the horizon
    assert v(after=0.56, held=False) == (False, "contact lost during the push")
    assert v(after=0.9, inside=False) == (False, "an obstacle left the room")
    assert v(is_open=True)[0] is True and v(is_open=True)[1].startswith("passage open")
    assert v(reached=True, reason="gap reached W + 0.1 m", before=0.7, after=1.25) == (True, "gap reached W + 0.1 m")
    assert v(reached=True, reason="gap reached W + 0.1 m", before=1.18, after=1.19) == (False, "the gap did not widen")
    assert v(reached=True, reason="gap reached W + 0.1 m", before=1.22, after=1.23)[0] is True  # already wide


def test_the_guard_trips_exactly_when_an_exhaustive_clearance_check_does():
    """The guard skips the exact test of a body until it has moved its slack (a clearance bound):
    along random walks of the simulated bodies, it trips at the same check and names the same
    obstacles as a check of every moved body against every left-out one (shapely distances)."""
    from dataclasses import replace

    import shapely

    from pichs_drake.evalsim.guard import Guard
    from pichs_drake.scene import geometry as geo
    from pichs_drake.scene.model import Obstacle

    rng = np.random.default_rng(3)
    s = slot_scene(8.0)
    while len(s.obstacles) < 11:  # 8 more obstacles, apart from everything (a valid scene)
        i = len(s.obstacles) - 3
        o = Obstacle(name=f"x{i}", shape=("box", "cylinder")[i % 2], pose=(float(rng.uniform(0.5, 5.5)),
                     float(rng.uniform(0.5, 3.5)), float(rng.uniform(-3, 3))), size=(0.3, 0.5) if i % 2 == 0 else None,
                     radius=0.2 if i % 2 else None, mass=4.0)
        fp = geo.footprint(o)
        if all(shapely.distance(fp, geo.footprint(q)) > 0.05 for q in s.obstacles) and \
                all(fp.distance(shapely.Point(r.pose[:2])) > r.radius + 0.05 for r in s.robots):
            s = replace(s, obstacles=s.obstacles + (o,))
    simulated = {"b", "x0", "x1"}
    margin = 0.05
    trips = 0
    for walk in range(12):
        guard = Guard(s, simulated, margin)
        movers = {o.name: np.array(o.pose, float) for o in s.obstacles if o.name in simulated}
        movers.update({r.name: np.array(r.pose, float) for r in s.robots})
        start = {k: v.copy() for k, v in movers.items()}
        left = [o for o in s.obstacles if o.name not in simulated]
        step = rng.uniform(0.005, 0.06)
        for k in range(80):
            for name in movers:
                movers[name] = movers[name] + rng.normal(0.0, step, 3) * (1.0, 1.0, 2.0)
            poses = {k2: tuple(v) for k2, v in movers.items()}
            expect = set()
            for name, p in movers.items():
                d0 = start[name] - p
                if np.hypot(d0[0], d0[1]) <= 0.01 and abs(d0[2]) <= 0.02:
                    continue
                shape = geo.footprint(s.obstacle(name).with_pose(p)) if name in simulated else \
                    shapely.Point(p[0], p[1]).buffer(s.robot(name).radius, 64)
                expect |= {o.name for o in left if shapely.distance(shape, geo.footprint(o)) < margin - 1e-3}
            got = guard(poses)
            assert expect <= guard.near, (walk, k)  # everything the exhaustive check finds, the guard finds
            if got:
                trips += 1
                break
    assert trips >= 6  # the walks did run into left-out obstacles


@pytest.mark.parametrize("mass", [36.0, 39.0, 60.0])
def test_the_short_stall_window_keeps_the_verdict_and_ends_a_jammed_push_sooner(mass):
    """The stall window (0.75 s, of which the robots close their standoff in 0.4-0.45 s) gives the
    verdict of the 1.5 s one at the edge of the team's force (mu m g = 141, 153 and 235 N against
    2 x 80 N: the 39 kg box creeps and fails either way) and ends a push that cannot move the box
    0.75 s sooner: the time a rollout in clutter spent on pushes that had already stalled."""
    s = slot_scene(mass)
    mode, robots = candidate(s, (0.3, 0.0, 0.0))
    short, long_ = (EvalSim(s, EvalSimConfig(stall_window_s=w)).rollout("b", (0.3, 0.0, 0.0), mode, robots, ("b", "hi"))
                    for w in (EvalSimConfig().stall_window_s, 1.5))
    assert EvalSimConfig().stall_window_s == 0.75
    assert short.success == long_.success == (mass < 38.0)
    if mass == 60.0:
        assert short.final_poses["b"] == pytest.approx(long_.final_poses["b"], abs=1e-3)
        assert long_.time_s - short.time_s == pytest.approx(0.75, abs=0.06)
