"""PICHS search (Algorithm 1) and `pichs plan`: statuses, plans, ablation switches, and the
execution in the world checked by an independent raster."""
import dataclasses
import json
import math
import time

import numpy as np
import pytest
import raster_ref
from conftest import TEST_SCENES

from pichs_drake.apps.cli import main
from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.scene.format import load_scene
from pichs_drake.search.cost_to_go import CostToGo
from pichs_drake.search.lookahead import moved_pose
from pichs_drake.search.pichs import Pichs, SearchConfig

SCENES = TEST_SCENES


def test_already_clear_scene_needs_no_push(tmp_path):
    out = tmp_path / "p.json"
    assert main(["plan", str(SCENES / "already_clear.yaml"), "--no-execute", "--quiet", "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["status"] == "already_clear" and rep["pushes"] == 0 and rep["sim_calls"] == 0 and rep["plan"] == []
    keys = {"status", "planning_time_s", "execution_time_s", "sim_calls", "pushes", "expansions", "visited",
            "replans", "plan", "final_poses", "vehicle_reached_goal"}
    assert keys <= set(rep)


def test_a_fixed_wall_across_the_room_is_infeasible_at_once(tmp_path):
    out = tmp_path / "p.json"
    t0 = time.perf_counter()
    assert main(["plan", str(SCENES / "walled_off.yaml"), "--quiet", "--json", str(out)]) == 3
    rep = json.loads(out.read_text())
    assert rep["status"] == "infeasible" and rep["sim_calls"] == 0
    assert time.perf_counter() - t0 < 10.0  # decided from the fixed obstacles alone, no search
    assert set(rep["final_poses"]) == {"barrier", "box"}


def test_bad_input_exits_2(tmp_path, capsys):
    assert main(["plan", str(SCENES / "one_box.yaml"), "--time-limit", "-1"]) == 2
    assert main(["plan", str(tmp_path / "missing.yaml")]) == 2
    assert main(["plan", str(SCENES / "one_box.yaml"), "--method", "nope", "--no-execute"]) == 2


def test_two_doors_need_two_pushes_in_order():
    s = load_scene(SCENES / "two_doors.yaml")
    res = Pichs(s).plan()
    assert res.status == "success" and [t.obstacle for t in res.plan] == ["door_a", "door_b"]
    # the predicted end state has the corridor (independent raster), the start did not
    assert not raster_ref.connected(s, s.vehicle.width)
    assert raster_ref.connected(res.state, s.vehicle.width)
    for t in res.plan:
        assert t.predicted["time_s"] > 0 and t.predicted["effort"] > 0 and t.robots and t.transit
    again = Pichs(s).plan()  # parallel rollouts, yet the same search: the same calls and predictions
    assert again.sim_calls == res.sim_calls and [t.predicted for t in again.plan] == [t.predicted for t in res.plan]
    rep = run_plan(s, RunOptions())  # and in the world
    assert rep["status"] == "success" and rep["pushes"] == 2 and rep["vehicle_reached_goal"]
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)


def test_presearch_avoids_the_dead_end():
    """The light box by the robots opens only a closed chamber: ranked by C alone it is tried first
    (a wasted simulation); with the presearch's cost to go beyond each gap it is not."""
    s = load_scene(SCENES / "dead_end.yaml")
    on = Pichs(s).plan()
    off = Pichs(s, SearchConfig(presearch=False)).plan()
    assert on.status == off.status == "success"
    assert [t.obstacle for t in on.plan] == [t.obstacle for t in off.plan] == ["door_goal"]
    assert on.sim_calls < off.sim_calls
    assert on.ranked[0][0].movable == ("door_goal",)


def test_mode_table_switch():
    """Same pushes either way; with the table, modes are reused across the search's nodes, so fewer
    are solved; without it every candidate mode is solved afresh and no table is kept."""
    s = load_scene(SCENES / "two_doors.yaml")
    on = Pichs(s)
    a = on.plan()
    b = on.plan()  # a replan in the same planner (what execution does) hits the table
    off = Pichs(s, SearchConfig(mode_table=False)).plan()
    assert a.status == off.status == "success" and a.sim_calls == off.sim_calls
    assert off.table_hits == 0 and b.table_hits > 0 and b.mode_solves < off.mode_solves


def test_cost_to_go_blocked_by_fixed_and_priced_by_movable():
    s = load_scene(SCENES / "dead_end.yaml")
    c = CostToGo(s, 0.1, 0.02, 0.5, 0.3)
    assert c.at(s.vehicle.goal) == 0.0
    assert math.isfinite(c.at(s.vehicle.start))
    # beyond the light box lies only the closed chamber: its way out crosses both boxes
    assert c.at((1.25, 0.6)) > c.at(s.vehicle.start) > c.at((4.0, 3.3))


def test_moved_pose_follows_the_arc():
    p = moved_pose((0.0, 0.0, 0.0), (0.3, 0.0, 0.3), math.pi / 2)  # quarter circle of radius 1
    np.testing.assert_allclose(p, (1.0, 1.0, math.pi / 2), atol=1e-9)
    assert moved_pose((1.0, 2.0, 0.5), (0.0, 0.2, 0.0), 0.4) == pytest.approx((1.0, 2.4, 0.5))


def test_one_box_plan_executes_in_the_world(tmp_path):
    """One push, executed in the full 5 ms world; the measured final poses are W-clear by an
    independent 1 cm raster, and the vehicle drove to its goal without touching anything."""
    s = load_scene(SCENES / "one_box.yaml")
    rep = run_plan(s, RunOptions(figures=str(tmp_path)))
    assert rep["status"] == "success" and rep["pushes"] == 1 and rep["replans"] == 0
    assert rep["vehicle_reached_goal"] and not rep["vehicle_touched"]
    final = s.with_poses(rep["final_poses"])
    assert raster_ref.connected(final, s.vehicle.width) and not raster_ref.connected(s, s.vehicle.width)
    moved = math.dist(final.obstacle("door").pose[:2], s.obstacle("door").pose[:2])
    assert moved > 0.3 and final.obstacle("wall_lo").pose == s.obstacle("wall_lo").pose
    assert (tmp_path / "ranked_gaps.png").stat().st_size > 10_000 and (tmp_path / "snapshots.png").exists()


def test_search_trace_is_a_tree_that_contains_the_plan(tmp_path):
    import matplotlib.pyplot as plt

    from pichs_drake.viz.plan_plot import draw_search_tree

    s = load_scene(SCENES / "two_doors.yaml")
    r = Pichs(s).plan()
    children = [t["child"] for t in r.trace if t["child"] is not None]
    assert len(children) == len(set(children)) == r.visited - 1  # every visited state but the root, once
    assert sum(t["simulated"] for t in r.trace) == r.sim_calls
    fig, ax = plt.subplots()
    draw_search_tree(ax, r)
    assert "plan of 2 push(es)" in ax.get_title()
    plt.close(fig)


def test_mismatch_perturbs_the_world_only_and_still_succeeds():
    from pichs_drake.execution.runner import perturbed

    s = load_scene(SCENES / "one_box.yaml")
    w = perturbed(s, 0.4, seed=3)
    ratios = {w.obstacle("door").mass / s.obstacle("door").mass, w.physics.mu_ground / s.physics.mu_ground,
              w.robots[0].max_force / s.robots[0].max_force}
    assert all(min(abs(r - 0.6), abs(r - 1.4)) < 1e-9 for r in ratios) and all(type(x) is float for x in (w.obstacle("door").mass, w.robots[0].max_force))
    rep = run_plan(s, RunOptions(mismatch=0.4, seed=3))
    assert rep["status"] == "success" and rep["vehicle_reached_goal"]


def test_look_ahead_on_the_doorway():
    """The 0.6 m door in one_box's 1.6 m doorway (y 2.4-4.0), W + 0.1 = 0.9 m: sliding it out along x
    opens the passage at the 1.25 m step (not yet at 1.0 m: a 0.9 m disk cannot get round it);
    pushed up 0.4 m it rests on the room wall with 1.0 m free below it (open); pushed down it would touch the fixed wall at 0.6 m
    while the passage above is only 0.8 m at 0.4 m (never open)."""
    from pichs_drake.search.lookahead import far_side_samples, opening_distances
    from pichs_drake.wccg.graph import WCCG

    s = load_scene(SCENES / "one_box.yaml")
    g = WCCG(s).query(corridor=False).frontier_gaps[0]
    samples = far_side_samples(s, g.beyond_side, s.vehicle.width)
    d = opening_distances(s, "door", g, [(0.3, 0, 0), (-0.3, 0, 0), (0, 0.3, 0), (0, -0.3, 0)],
                          s.vehicle.width + 0.1, samples)
    assert d == [1.25, 1.25, 0.4, math.inf]


def test_a_push_into_a_wall_or_a_fixed_obstacle_is_tried_last():
    """`walled`: one_box's door resting on the room's wall cannot be pushed into it, but it can slide
    along it or leave it; resting on the fixed wall below, the same downward (and `free_widening`,
    how far it gets from its gap before touching anything, against the distances). In door_on_the_floor
    no intent opens the gap in the look-ahead, and the intents that push the door into the floor
    wall (away from the pier, at 30 and 60 degrees down, turning) come after the one along the
    floor (into the movable heavy box: maybe pushed along): before, the three candidates simulated
    all went into the wall."""
    from pichs_drake.scene.model import Obstacle
    from pichs_drake.search.lookahead import far_side_samples, free_widening, walled
    from pichs_drake.wccg.graph import WCCG

    s = load_scene(SCENES / "one_box.yaml")
    up, down = s.with_poses({"door": (4.0, 3.7, 0.0)}), s.with_poses({"door": (4.0, 2.7, 0.0)})
    assert walled(up, "door", (0.0, 0.3, 0.0)) and not walled(up, "door", (0.0, -0.3, 0.0))
    assert not walled(up, "door", (0.3, 0.0, 0.0)) and not walled(up, "door", (-0.3, 0.0, 0.0))
    assert walled(down, "door", (0.0, -0.3, 0.0)) and not walled(down, "door", (0.0, 0.3, 0.0))
    assert not walled(s, "door", (0.0, 0.3, 0.0)) and not walled(s, "door", (0.0, -0.3, 0.0))
    # free_widening: up it rests on the room's wall after 0.4 m, down on wall_lo after 0.6 m (5 cm steps);
    # what counts is the way away from the gap; a movable box in the way stops it too
    assert free_widening(s, "door", (0.0, 0.3, 0.0), (0.0, 1.0)) == pytest.approx(0.4)
    assert free_widening(s, "door", (0.0, -0.3, 0.0), (0.0, -1.0)) == pytest.approx(0.6)
    assert free_widening(s, "door", (0.0, 0.3, 0.0), (0.0, -1.0)) == 0.0
    assert free_widening(s, "door", (0.3, 0.0, 0.0), (0.0, 1.0)) == pytest.approx(0.0, abs=1e-9)
    box = Obstacle("box", "box", (4.0, 2.5, 0.0), mass=30.0, size=(0.4, 0.4))  # 0.3 m below the door
    assert free_widening(dataclasses.replace(s, obstacles=s.obstacles + (box,)), "door", (0.0, -0.3, 0.0),
                         (0.0, -1.0)) == pytest.approx(0.3)  # up to it, touching (the 2 mm shrink)

    s = load_scene(SCENES / "door_on_the_floor.yaml")
    pl = Pichs(s)
    g = next(g for g in WCCG(s, pl.goal_width(s)).query(corridor=False).frontier_gaps if "door" in g.movable)
    samples = far_side_samples(s, g.beyond_side, pl.goal_width(s))
    cands = pl._candidates(s, "door", g, samples)
    stuck = [walled(s, "door", c[0].twist_W) for c in cands]
    assert not stuck[0] and stuck == sorted(stuck)
    assert cands[0][0].twist_W[0] > 0.29  # along the floor, toward the heavy box
    assert not walled(s, "door", cands[0][0].twist_W, 0.5)  # the heavy box is movable: not walled however far


def test_a_door_pushed_through_its_wall_does_not_stall_the_search():
    """door_through_wall (a room from another generator): once the door is pushed through its
    doorway, the gap beside it already has its far side joined to the start's face. The plan comes
    in a few rollouts (571 rollouts and out of a 40 s budget before), every success in the trace
    moved its obstacle (none "succeeded" standing still), and an independent raster finds the
    corridor open at the plan's end state and closed at the start."""
    s = load_scene(SCENES / "door_through_wall.yaml")
    pl = Pichs(s, SearchConfig(time_limit_s=40.0))
    res = pl.plan()
    assert res.status == "success" and res.sim_calls <= 20
    assert not raster_ref.connected(s, s.vehicle.width) and raster_ref.connected(res.state, s.vehicle.width)
    assert "door4" in [t.obstacle for t in res.plan]  # through the doorway, not round it
    states = [s]
    for t in res.plan:
        states.append(states[-1].with_poses(t.predicted["poses"]))
    for a, b, t in zip(states, states[1:], res.plan):
        assert math.dist(a.obstacle(t.obstacle).pose[:2], b.obstacle(t.obstacle).pose[:2]) > 0.05


def test_a_push_that_barely_moved_makes_the_obstacle_heavier_in_the_replans():
    """adapt_belief: moved 0.02 of a predicted 0.3 m -> x1.5, again -> x2.25, then capped at x3;
    a push that moved half its prediction or more, or one predicted to move under 5 cm, changes nothing."""
    from dataclasses import replace

    from pichs_drake.execution.belief import adapt_belief
    from pichs_drake.execution.config import ExecConfig
    from pichs_drake.search.plan import PushTask

    model = load_scene(SCENES / "one_box.yaml")
    o = model.obstacles[0]
    x, y, th = o.pose

    def task(dx):
        return PushTask((o.name, "wall:top"), o.name, "away+0deg", (0.3, 0.0, 0.0), [], [], {},
                        {"poses": {o.name: [x + dx, y, th]}})

    def moved(dx):
        return replace(model, obstacles=tuple(replace(q, pose=(x + dx, y, th)) if q.name == o.name else q
                                              for q in model.obstacles))

    cfg, belief, masses = ExecConfig(), model, []
    for _ in range(4):
        belief, why = adapt_belief(model, belief, task(0.3), model, moved(0.02), cfg)
        masses.append(belief.obstacle(o.name).mass / o.mass)
    assert masses == pytest.approx([1.5, 2.25, 3.0, 3.0]) and why is None
    assert adapt_belief(model, model, task(0.3), model, moved(0.16), cfg) == (model, None)
    assert adapt_belief(model, model, task(0.04), model, moved(0.0), cfg) == (model, None)
    assert "moved 0.02 m of 0.30 m" in adapt_belief(model, model, task(0.3), model, moved(0.02), cfg)[1]


def test_a_short_push_makes_every_other_movable_obstacle_a_little_heavier():
    """The floor's friction and the robots' force are common to every box: a push that fell short
    makes its obstacle adapt_mass_factor heavier and each other movable one adapt_global_factor
    (1.25) heavier, each capped at adapt_max_factor; fixed obstacles keep their mass; with
    adapt_global_factor 1 only the pushed one changes."""
    from dataclasses import replace

    from pichs_drake.execution.belief import adapt_belief
    from pichs_drake.execution.config import ExecConfig
    from pichs_drake.search.plan import PushTask

    model = load_scene(SCENES / "two_doors.yaml")
    a = model.obstacle("door_a")
    x, y, th = a.pose
    task = PushTask(("door_a", "wall:top"), "door_a", "away+0deg", (0.3, 0.0, 0.0), [], [], {},
                    {"poses": {"door_a": [x + 0.3, y, th]}})
    after = model.with_poses({"door_a": (x + 0.02, y, th)})
    cfg, belief = ExecConfig(), model
    assert cfg.adapt_global_factor == 1.25
    for _ in range(6):
        belief, _ = adapt_belief(model, belief, task, model, after, cfg)
    ratio = {o.name: belief.obstacle(o.name).mass / o.mass for o in model.obstacles}
    assert ratio["door_a"] == pytest.approx(3.0)  # 1.5 a time, capped: it stops learning there
    assert ratio["door_b"] == pytest.approx(1.25 ** 3)  # three lessons before door_a's cap ended them
    assert ratio["wall_a"] == ratio["wall_b"] == 1.0
    one, _ = adapt_belief(model, model, task, model, after, replace(cfg, adapt_global_factor=1.0))
    assert one.obstacle("door_b").mass == model.obstacle("door_b").mass


def test_the_vehicle_drives_the_widest_corridor_there_is():
    """widest_corridor's margin agrees with a brute force over a 5 mm grid of margins to the
    bisection's 1 cm; the upper bound when even that is connected; nothing when the lower bound is closed."""
    from pichs_drake.execution.drive import widest_corridor
    from pichs_drake.wccg.graph import WCCG

    s = load_scene(SCENES / "already_clear.yaml")
    ok = [m for m in np.arange(0.0, 2.0, 0.005) if WCCG(s, s.vehicle.width + 2 * m).query(corridor=False).connected]
    assert 0.0 < max(ok) < 1.99  # connected at W, closed before W + 4 m
    m, q = widest_corridor(s, 0.0, 2.0)
    assert max(ok) - 0.011 <= m <= max(ok) + 0.005 and q.connected
    big, _ = widest_corridor(s, 0.0, max(ok) - 0.02)
    assert big == pytest.approx(max(ok) - 0.02)
    assert widest_corridor(s, max(ok) + 0.02, max(ok) + 0.1) == (0.0, None)


@pytest.mark.parametrize("method", ["pichs", "sl-push"])
def test_an_obstacle_on_the_goal_disk_is_pushed_off_first(method):
    """A box left on the vehicle's goal disk (as execution can leave one): the plan's first push
    takes it off, validated in Drake, and the predicted state has both disks free (shapely check)
    and a corridor (the raster reference)."""
    import shapely

    from pichs_drake.scene import geometry as geo
    from pichs_drake.search.baselines import PLANNERS

    s = load_scene(SCENES / "already_clear.yaml")
    s = s.with_poses({"b": (6.8, 2.3, 0.3)})  # overlaps the goal disk (goal (7, 2), W/2 = 0.4)
    assert geo.footprint(s.obstacle("b")).distance(shapely.Point(s.vehicle.goal)) < s.vehicle.radius
    r = PLANNERS[method](s, SearchConfig(time_limit_s=60)).plan()
    assert r.status == "success" and r.plan[0].obstacle == "b" and r.sim_calls >= 1
    end = r.state
    for p in (end.vehicle.start, end.vehicle.goal):
        assert all(geo.footprint(o).distance(shapely.Point(p)) >= end.vehicle.radius for o in end.obstacles)
    assert raster_ref.connected(end, end.vehicle.width)


def test_a_corridor_exactly_w_wide_is_not_the_goal():
    """one_box with the door slid down to leave a W + 2 cm doorway: a disk of diameter W passes
    with 1 cm on each side (raster check), W + 4 cm does not; the planner's goal is W + 2 x 2 cm,
    so it is not already_clear: it pushes, and its predicted end state has the wider corridor."""
    from dataclasses import replace

    s = load_scene(SCENES / "one_box.yaml")
    W = s.vehicle.width
    s = s.with_poses({"door": (4.0, 2.4 + W + 0.02 + 0.3, 0.0)})
    assert raster_ref.connected(s, W) and not raster_ref.connected(s, W + 0.04)
    p = Pichs(s)
    assert p.goal_width(s) == pytest.approx(W + 0.04)
    r = p.plan()
    assert r.status == "success" and len(r.plan) >= 1
    assert raster_ref.connected(r.state, W + 0.04)
    loose = Pichs(s, replace(SearchConfig(), corridor_margin_m=0.0))
    assert loose.plan().status == "already_clear"


def test_budgets_end_the_search_honestly():
    """Out of simulation calls or time, the search says so (and counts the calls it made)."""
    s = load_scene(SCENES / "two_doors.yaml")
    r = Pichs(s, SearchConfig(max_sim_calls=1)).plan()
    assert r.status == "budget_exhausted" and r.reason == "simulation budget"
    assert 1 <= r.sim_calls <= SearchConfig().rollouts_per_round  # a round started under the budget may finish
    assert r.sim_calls == sum(t["simulated"] for t in r.trace)
    r = Pichs(s, SearchConfig(time_limit_s=0.0)).plan()
    assert r.status == "budget_exhausted" and r.reason == "time limit" and r.sim_calls == 0


def test_a_cancelled_search_stops_between_rollouts():
    """Budget.cancel (the execution's planner worker after an e-stop): a search told to stop after
    its first batch of rollouts ends there, budget_exhausted with the reason "cancelled"."""
    from pichs_drake.search.plan import Budget

    s = load_scene(SCENES / "two_doors.yaml")
    p = Pichs(s)
    full = p.plan()
    assert full.status == "success" and full.sim_calls > SearchConfig().rollouts_per_round
    calls = []
    r = p.plan(budget=Budget.starting_now(100.0, 200, cancel=lambda: calls.append(1) or len(calls) > 1))
    assert r.status == "budget_exhausted" and r.reason == "cancelled"
    assert 1 <= r.sim_calls <= SearchConfig().rollouts_per_round and not r.plan


def test_ends_that_touch_a_wall_or_a_fixed_obstacle_are_planned_from():
    """The start disk touching the left wall and the goal disk touching a fixed pillar are valid
    (validate) and free (the WCCG at W); the goal corridor cannot be wider than W there, so the
    planner's goal width is W (not W + 4 cm, at which the start would not be free and the answer
    would be a false infeasible), and with one door pushed open the answer is success."""
    from dataclasses import replace

    from pichs_drake.scene.format import parse_scene, scene_to_dict
    from pichs_drake.search.pichs import end_room_m
    from pichs_drake.wccg.graph import WCCG

    s = load_scene(SCENES / "one_box.yaml")
    d = scene_to_dict(s)
    d["vehicle"]["start"] = [0.4, 2.0]
    d["obstacles"].append({"name": "pillar", "shape": "cylinder", "radius": 0.2, "pose": [7.0, 2.6, 0.0],
                           "movable": False})  # touches the goal disk (7, 2) of radius 0.4
    s = parse_scene(d, "touching")
    q = WCCG(s).query(corridor=False)
    assert q.start_free and q.goal_free
    assert end_room_m(s) == pytest.approx(0.0, abs=1e-5)
    p = Pichs(s)
    assert p.goal_width(s) == pytest.approx(s.vehicle.width, abs=1e-5)
    r = p.plan()
    assert r.status == "success" and [t.obstacle for t in r.plan] == ["door"]
    assert raster_ref.connected(r.state, s.vehicle.width - 0.02)  # the raster's cell of slack at the ends
    # ends moved off: the start has 0.6 m to the wall, the goal (6, 2) hypot(1, 0.6) - 0.2 m to the pillar's centre
    moved = replace(s, vehicle=replace(s.vehicle, start=(1.0, 2.0), goal=(6.0, 2.0)))
    assert end_room_m(moved) == pytest.approx(math.hypot(1.0, 0.6) - 0.2 - 0.4, abs=1e-5)


def test_cost_to_go_keeps_a_passage_just_wider_than_w_open():
    """A doorway among fixed obstacles W + 4 cm wide leaves the vehicle's centre a strip 4 cm wide,
    narrower than the 10 cm grid: the presearch still finds the way through it (as the clearance
    graph does), so the gaps beyond it are not dropped; a doorway W - 4 cm wide stays closed."""
    from pichs_drake.scene.format import parse_scene, scene_to_dict

    s = load_scene(SCENES / "walled_off.yaml")
    d = scene_to_dict(s)
    W = s.vehicle.width
    for gap_m, finite in ((W + 0.04, True), (W - 0.04, False)):
        lo = (4.0 - gap_m) / 2 - 0.013  # the doorway straddles grid lines off-centre
        hi = 4.0 - lo - gap_m
        d["obstacles"] = [{"name": "lo", "shape": "box", "size": [0.2, lo], "pose": [4.0, lo / 2, 0.0], "movable": False},
                          {"name": "hi", "shape": "box", "size": [0.2, hi], "pose": [4.0, 4.0 - hi / 2, 0.0],
                           "movable": False}]
        sc = parse_scene(d, "door")
        assert WCCG_connected(sc) is finite
        assert math.isfinite(CostToGo(sc, 0.1, 0.02, 0.5, 0.3).at(sc.vehicle.start)) is finite


def WCCG_connected(scene) -> bool:
    from pichs_drake.wccg.graph import WCCG

    return WCCG(scene).query(corridor=False).connected


def test_the_failure_memo_keys_what_a_push_meets_and_nothing_else():
    """A failed push is not simulated again from a state where the pushed obstacle, the movable
    obstacles and the idle robots within failure_memo_m of it are where they were: its key ignores
    an obstacle 3 m away being moved, changes when a neighbour moves by 1 mm or an idle robot comes
    near, and the memo can be switched off."""
    from pichs_drake.scene import geometry as geo
    from pichs_drake.wccg.graph import WCCG

    s = load_scene(TEST_SCENES.parent.parent / "models" / "scenarios" / "nominal.yaml")
    planner = Pichs(s)
    g = next(g for g in WCCG(s).query(corridor=False).frontier_gaps if g.movable)
    name = g.movable[0]
    cand = planner._candidates(s, name, g, None)[0]
    key = planner._local_key(s, name, cand)
    o = s.obstacle(name)
    fp = geo.footprint(o)
    dist = {q.name: fp.distance(geo.footprint(q)) for q in s.obstacles if q.movable and q.name != name}
    far = max(dist, key=dist.get)
    near = min(dist, key=dist.get)
    assert dist[far] > 1.5 and dist[near] < 1.0
    x, y, t = s.obstacle(far).pose
    assert planner._local_key(s.with_poses({far: (x + 0.05, y, t)}), name, cand) == key
    x, y, t = s.obstacle(near).pose
    assert planner._local_key(s.with_poses({near: (x + 0.001, y, t)}), name, cand) != key
    idle = next(r.name for r in s.robots if r.name not in cand[2]) if len(s.robots) > len(cand[2]) else None
    if idle is not None:
        close = (o.pose[0], o.pose[1] + 0.9, 0.0)
        assert planner._local_key(s.with_poses({idle: close}), name, cand) != key
    off = Pichs(s, SearchConfig(failure_memo_m=0.0))
    assert off._local_key(s, name, cand) is None


def test_a_gap_plugged_behind_by_a_second_box_is_cleared_in_two_pushes_in_order():
    """The doorway's box, then the heavier box right behind it (the two are too heavy to push as
    one): the first push opens the doorway yet leaves the way plugged (independent raster), the
    second opens it; both in the world too."""
    s = load_scene(SCENES / "plugged_behind.yaml")
    res = Pichs(s).plan()
    assert res.status == "success" and [t.obstacle for t in res.plan] == ["door", "behind"]
    after_door = s.with_poses({k: tuple(v) for k, v in res.plan[0].predicted["poses"].items()})
    assert not raster_ref.connected(s, s.vehicle.width)
    assert not raster_ref.connected(after_door, s.vehicle.width)  # plugged behind
    assert raster_ref.connected(res.state, s.vehicle.width)
    rep = run_plan(s, RunOptions())
    assert rep["status"] == "success" and rep["vehicle_reached_goal"] and not rep["vehicle_touched"]
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)


class _FirstSuccessLeadsNowhere(Pichs):
    """A stand-in for the physics (the search's logic only): from the start, the first candidate
    pushed "succeeds" but moves the door 10 cm (still blocked), every later one opens the doorway;
    from anywhere else nothing succeeds."""

    def rollout_job(self, state, name, twist_W, mode, robots, other, samples, escape=None, route=None):
        from pichs_drake.evalsim.rollout import EvalResult

        door = state.obstacle("door")
        self.__dict__.setdefault("calls", []).append((door.pose, tuple(np.round(twist_W, 9)), tuple(mode.points_B.ravel())))
        at_start = door.pose == self.scene.obstacle("door").pose
        first = self.__dict__.setdefault("_first", tuple(np.round(twist_W, 9)))
        if not at_start:
            return EvalResult(False, "fake: stalled", (name, other), 0.5, 0.5, 3.0, 10.0, {}, 0.0)
        pose = (4.0, 3.2, 0.0) if tuple(np.round(twist_W, 9)) == first else (5.5, 3.3, 0.0)
        return EvalResult(True, "fake", (name, other), 0.5, 0.6, 3.0, 10.0, {"door": pose}, 0.0)


def test_a_first_success_that_leads_nowhere_does_not_end_the_search():
    """Widening: when the queue runs dry, a lane that stopped at its first validated push goes on
    to its next one. Without it the search is infeasible; with it, the plan is the lane's second
    validated push, and the state it predicts has the corridor (independent raster)."""
    s = load_scene(SCENES / "one_box.yaml")
    narrow = _FirstSuccessLeadsNowhere(s, SearchConfig(workers=1, widen=False)).plan()
    assert narrow.status == "infeasible" and "search space exhausted" in narrow.reason
    wide = _FirstSuccessLeadsNowhere(s, SearchConfig(workers=1)).plan()
    assert wide.status == "success" and [t.obstacle for t in wide.plan] == ["door"]
    assert wide.plan[0].predicted["poses"]["door"] == [5.5, 3.3, 0.0]
    assert not raster_ref.connected(s, s.vehicle.width) and raster_ref.connected(wide.state, s.vehicle.width)
    planner = _FirstSuccessLeadsNowhere(s, SearchConfig(workers=1))
    planner.plan()
    assert len(planner.calls) == len(set(planner.calls))  # no candidate rolled out twice from one state


def test_a_replan_keeps_the_rest_of_the_plan_when_it_still_opens_the_corridor():
    """Repair (search/repair.py): with the rest of a plan as its hint, a replan rolls those pushes
    out again from the state it is given and keeps them when they still open the corridor: no
    expansion, one rollout per push, the same end state as the search's (independent raster). A
    hint that leaves the corridor closed (the second door alone) is not kept: the search runs, from
    the hint's rollouts on, and finds both doors. With the first door alone, the search also starts
    where that push leaves the scene: one expansion adds the second door. Through the planner service (the execution's
    replans) the hint arrives in the worker process."""
    from pichs_drake.execution.planner_service import PlannerService

    from pichs_drake.search.repair import repair

    s = load_scene(SCENES / "two_doors.yaml")
    first = Pichs(s).plan()
    assert first.status == "success" and len(first.plan) == 2
    kept = Pichs(s).plan(hint=first.plan)
    assert kept.status == "success" and kept.expansions == 0 and "validated again" in kept.reason
    assert [t.obstacle for t in kept.plan] == ["door_a", "door_b"] and kept.sim_calls >= 2
    assert raster_ref.connected(kept.state, s.vehicle.width)
    part = Pichs(s).plan(hint=first.plan[1:])
    assert part.status == "success" and part.expansions > 0 and "validated again" not in part.reason
    assert {t.obstacle for t in part.plan} == {"door_a", "door_b"}
    off = Pichs(s, SearchConfig(repair=False)).plan(hint=first.plan)
    assert off.expansions > 0
    # the first door's push alone: validated again, but the corridor stays closed; the search starts
    # from where it leaves the scene too, and the plan it finds keeps that push and adds the other door
    fixed, sims, prefix = repair(Pichs(s), s, first.plan[:1], Pichs(s).budget())
    assert fixed is None and sims == 1 and [t.obstacle for t in prefix.tasks] == ["door_a"]
    assert prefix.state.obstacle("door_a").pose != s.obstacle("door_a").pose
    assert not raster_ref.connected(prefix.state, s.vehicle.width)
    on = Pichs(s).plan(hint=first.plan[:1])
    assert on.status == "success" and [t.obstacle for t in on.plan] == ["door_a", "door_b"]
    assert on.plan[0].twist_W == first.plan[0].twist_W and on.expansions == 1
    assert raster_ref.connected(on.state, s.vehicle.width)
    svc = PlannerService(Pichs(s), wait=True)
    try:
        got = svc.result(svc.submit(s, s, "replan", first.plan))
        assert got.status == "success" and got.expansions == 0 and "validated again" in got.reason
    finally:
        svc.close()


@pytest.mark.parametrize("suite,seed", [("nominal", 0), ("nominal", 3), ("dense30", 1), ("dense30", 4)])
def test_candidates_solve_only_the_modes_their_order_needs(suite, seed):
    """_candidates solves the intents' modes a group of equal kinematic keys at a time and stops once
    modes_per_obstacle of them balance: the same candidates, in the same order, as solving every
    intent's mode and sorting them all (the reference: modes_per_obstacle above the intent count),
    with fewer solves. Every frontier gap's movable obstacle of the start, no ModeTable (exact)."""
    from pichs_drake.apps.generate import generate
    from pichs_drake.search.lookahead import far_side_samples
    from pichs_drake.wccg import WCCG

    s = generate(suite, seed)
    lazy = Pichs(s, SearchConfig(mode_table=False))
    full = Pichs(s, SearchConfig(mode_table=False, modes_per_obstacle=99))
    k = lazy.cfg.modes_per_obstacle
    compared = fewer = 0
    for g in WCCG(s, lazy.goal_width(s)).query(corridor=False).frontier_gaps[:4]:
        samples = far_side_samples(s, g.beyond_side, lazy.goal_width(s))
        for name in g.movable:
            lazy._mode_solves = full._mode_solves = 0
            got = lazy._candidates(s, name, g, samples)
            ref = [c for c in full._candidates(s, name, g, samples)][:k]
            ref = [c for c in ref if len(c[1].contacts) <= len(s.robots)]
            assert [(c[0].label, c[1].contacts, c[2]) for c in got] == [(c[0].label, c[1].contacts, c[2]) for c in ref]
            assert lazy._mode_solves <= full._mode_solves
            compared += 1
            fewer += lazy._mode_solves < full._mode_solves
    assert compared >= 2 and fewer >= 1
