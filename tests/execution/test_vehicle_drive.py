"""The vehicle's drive does not touch: a robot touched is a failure like an obstacle touched, idle
robots that cannot get clear of the corridor stop the run before the vehicle moves, parking spots
that no path reaches are passed over, and the drive's corridor keeps the margin the goal guaranteed."""
import math
from dataclasses import replace

import numpy as np
import pytest
import shapely
from conftest import TEST_SCENES

from pichs_drake.execution.runner import ExecConfig, ExecutionRunner, SimulatedWorld
from pichs_drake.scene.format import load_scene, parse_scene
from pichs_drake.search.pichs import Pichs, SearchConfig

R0 = "r0"


class Watched:
    """The runner's Simulator, recording the vehicle's and the robots' poses after each step."""

    def __init__(self, ex):
        self._ex, self._sim, self.poses = ex, ex.sim, []

    def __getattr__(self, name):
        return getattr(self._sim, name)

    def AdvanceTo(self, t):  # noqa: N802
        self._sim.AdvanceTo(t)
        self.poses.append(self._ex.station.scene_at(self._ex.ctx).poses())


def _hall(width_m: float, r0_xy, **walls):
    """A 6 x 3 m room, the vehicle (width_m) from (0.8, 1.5) to (5.2, 1.5), r0 (0.18 m) at r0_xy, and
    fixed boxes name=(size, centre)."""
    return parse_scene({
        "name": "hall", "workspace": {"size": [6.0, 3.0]},
        "vehicle": {"width": width_m, "start": [0.8, 1.5], "goal": [5.2, 1.5]},
        "robots": [{"name": R0, "radius": 0.18, "pose": [*r0_xy, 0.0]}],
        "obstacles": [{"name": k, "shape": "box", "size": size, "pose": [*xy, 0.0], "movable": False}
                      for k, (size, xy) in walls.items()]})


def _closest_approach_m(ex, poses_seq) -> float:
    """The least distance between the vehicle's disk and a robot's disk over the recorded poses [m]."""
    R = ex.scene.vehicle.radius
    return min(math.dist(q["vehicle"][:2], q[r.name][:2]) - R - r.radius for q in poses_seq for r in ex.scene.robots)


def _run_until_driving(ex, after_s: float = 2.0) -> None:
    """Start the run's supervisor and advance it (bringing the vehicle in when asked) until the
    vehicle has driven for after_s."""
    sup = ex.supervisor
    sup.start(ex.ctx, [])
    while sup.progress(ex.ctx).phase != "drive" and ex.ctx.get_time() < 60.0:
        if sup.progress(ex.ctx).phase == "enter":
            ex.backend.bring_vehicle(ex.ctx)
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.1, 9))
    ex.sim.AdvanceTo(ex.ctx.get_time() + after_s)


def test_a_vehicle_that_touches_a_robot_is_not_a_success():
    """The corridor is clear and nobody is in the way; mid-drive r0 is put on the corridor 0.8 m
    ahead of the vehicle (it holds still there). The vehicle's disk touches it: the drive ends at
    once with execution_failed, the robot named; the vehicle stops (it does not shove the robot
    on to its goal, which a check of obstacle footprints alone would have let it do)."""
    s = load_scene(TEST_SCENES / "already_clear.yaml")
    planner = Pichs(s)
    ex = ExecutionRunner(s, planner, ExecConfig())
    sup = ex.supervisor
    _run_until_driving(ex)
    p = sup.progress(ex.ctx)
    assert p.phase == "drive" and p.status == "success"
    line = shapely.LineString(p.corridor)
    v = ex.station.scene_at(ex.ctx).poses()["vehicle"]
    ahead = line.interpolate(line.project(shapely.Point(v[:2])) + 0.8)
    ex.station.set_poses(ex.ctx, {R0: (ahead.x, ahead.y, 0.0)})
    assert ex.advance_until(lambda: sup.progress(ex.ctx).phase == "done", 60.0)
    p = sup.progress(ex.ctx)
    assert (p.status, p.reason) == ("execution_failed", "the vehicle touched a robot (r0)")
    assert p.touched and p.touched_body == R0 and not p.reached
    now = ex.station.scene_at(ex.ctx).poses()
    assert math.dist(now["vehicle"][:2], s.vehicle.goal) > 1.0  # it stopped where it touched
    ex.advance_until(lambda: False, 2.0)
    later = ex.station.scene_at(ex.ctx).poses()
    assert math.dist(later["vehicle"][:2], now["vehicle"][:2]) < 0.1 and math.dist(later[R0][:2], now[R0][:2]) < 0.1


def test_robots_that_cannot_park_are_not_driven_into():
    """narrow_hall: r0 stands 0.3 m from the vehicle's line and nowhere in the 1.2 m hall is 0.5 m
    from it (nor beyond the line's ends). The run ends execution_failed with a parking reason naming r0, and over the whole
    run the vehicle's disk never came within reach of the robot's (it never entered the room)."""
    s = load_scene(TEST_SCENES / "narrow_hall.yaml")
    planner = Pichs(s)
    res = planner.plan()
    assert res.status == "already_clear"
    ex = ExecutionRunner(s, planner, ExecConfig())
    ex.sim = watched = Watched(ex)
    out = ex.run(res)
    assert out.status == "execution_failed" and out.reason.startswith("parking: r0 cannot get clear"), out.reason
    assert out.corridor_exists and not out.vehicle_reached_goal and not out.vehicle_touched
    assert watched.poses and _closest_approach_m(ex, watched.poses) > 0.5
    assert max(q["vehicle"][0] for q in watched.poses) < 0.0  # outside the room all along


def test_a_robot_that_stays_put_is_parked_again_elsewhere_then_the_run_fails():
    """r0 on the vehicle's line, jammed in the world (a drive of 1 mN: it cannot move): its
    parking times out, it is parked again from where it stands to another spot (park_replans
    times), then the run ends execution_failed, 'did not get clear', the vehicle never sent."""
    s = load_scene(TEST_SCENES / "already_clear.yaml")
    s = replace(s, robots=(replace(s.robots[0], pose=(4.0, 2.05, 0.0)),))
    cfg = ExecConfig(transit_timeout_s=2.0)

    class Jammed(SimulatedWorld):
        def __init__(self, scene, cfg):
            weak = replace(scene, robots=tuple(replace(r, max_force=1e-3) for r in scene.robots))
            super().__init__(weak, cfg)

    planner = Pichs(s)
    ex = ExecutionRunner(s, planner, cfg, backend=Jammed(s, cfg))
    ex.sim = watched = Watched(ex)
    out = ex.run(planner.plan())
    p = ex.supervisor.progress(ex.ctx)
    assert out.status == "execution_failed", out.reason
    assert out.reason.startswith("parking: r0 did not get clear of the vehicle's corridor") and \
        out.reason.endswith(f"after {cfg.park_replans + 1} parking plans"), out.reason
    spots = [(x, y) for _, x, y in p.park_tried]
    assert len(spots) == cfg.park_replans + 1 and min(math.dist(a, b) for a in spots for b in spots if a != b) > 0.1
    assert max(q["vehicle"][0] for q in watched.poses) < 0.0 and _closest_approach_m(ex, watched.poses) > 0.5


def test_obstacle_near_a_corridor_and_its_rest():
    """already_clear, the straight corridor y = 2 from x = 1 to 7 (R = 0.4): boxes a (x 2.7-3.3, top
    at y = 0.9) and b (x 4.7-5.3, bottom at y = 3.1) are 1.1 m from it, 0.7 m beyond R. From the
    vehicle at x = 4 on, a is behind it (b is named, not a, the first in the file); from x = 6 on,
    the rest of the line is hypot(0.7, 1.1) = 1.30 m from b; at the goal nothing lies ahead."""
    from pichs_drake.execution.drive import corridor_clearances, obstacle_near

    s = load_scene(TEST_SCENES / "already_clear.yaml")
    line = [(1.0, 2.0), (7.0, 2.0)]
    assert obstacle_near(s, line, 0.69) is None and obstacle_near(s, line, 0.71) == "a"
    assert obstacle_near(s, line, 0.71, from_W=(4.0, 2.0)) == "b"
    assert obstacle_near(s, line, 0.89, from_W=(6.0, 2.0)) is None and obstacle_near(s, line, 0.91, from_W=(6.0, 2.0)) == "b"
    assert obstacle_near(s, line, 5.0, from_W=s.vehicle.goal) is None
    # against the clearances when the corridor was recorded: only what came 1 mm nearer counts
    before = corridor_clearances(s, line)
    assert before["a"] == pytest.approx(0.7) and before["b"] == pytest.approx(0.7)
    assert obstacle_near(s, line, 0.71, before=before) is None  # a and b stood there all along
    moved = s.with_poses({"b": (5.0, 3.39, 0.0)})  # b 1 cm nearer: 0.69 m
    assert obstacle_near(moved, line, 0.71, before=before) == "b" and obstacle_near(moved, line, 0.68, before=before) is None


def test_an_obstacle_that_stood_nearer_than_the_drive_margin_all_along_is_not_taken_for_one_moved_in():
    """door_beside_the_corridor (a room of another kind): after its one push, door3 stands 18.8 mm
    from the vehicle's corridor, which the clearance graph recorded with its 2 cm margin. The check
    after parking used to take it for an obstacle moved into the corridor, end the clearing again
    with the same corridor, and recurse until Python's limit (a crash). Now the run succeeds: the
    vehicle reaches its goal without a touch."""
    from pichs_drake.apps.plan import RunOptions, run_plan

    s = load_scene(TEST_SCENES / "door_beside_the_corridor.yaml")
    out = run_plan(s, RunOptions(time_limit_s=40.0))
    assert out["status"] == "success" and out["vehicle_reached_goal"] and not out["vehicle_touched"], out["execution_reason"]


def test_an_obstacle_moved_into_the_corridor_while_the_robots_park_is_not_driven_into():
    """already_clear with r0 on the vehicle's line: it must park. While it does, box b lands across
    the corridor the clearing recorded (a stand-in for a parking robot brushing it, as happened in
    dense30-019: o12 moved 1.5 cm into it and the vehicle touched it). The vehicle is not sent along
    the old corridor: the clearing ends again, around b, and the vehicle reaches its goal without
    a touch; over the whole run its disk never reached b's footprint."""
    s = load_scene(TEST_SCENES / "already_clear.yaml")
    s = replace(s, robots=(replace(s.robots[0], pose=(4.0, 2.05, 0.0)),))
    planner = Pichs(s)
    ex = ExecutionRunner(s, planner, ExecConfig())
    ex.sim = watched = Watched(ex)
    sup = ex.supervisor
    sup.start(ex.ctx, [])
    assert ex.advance_until(lambda: sup.progress(ex.ctx).phase == "park", 30.0)
    first = list(sup.progress(ex.ctx).corridor)
    ex.station.set_poses(ex.ctx, {"b": (5.0, 2.0, 0.0)})  # across the corridor at x = 5
    line = shapely.LineString(first)
    R = s.vehicle.radius
    assert line.distance(shapely.box(4.7, 1.7, 5.3, 2.3)) < R  # the old corridor runs through it
    while sup.progress(ex.ctx).phase != "done" and ex.ctx.get_time() < 120.0:
        if sup.progress(ex.ctx).phase == "enter":
            ex.backend.bring_vehicle(ex.ctx)
        ex.sim.AdvanceTo(round(ex.ctx.get_time() + 0.1, 9))
    p = sup.progress(ex.ctx)
    assert (p.status, p.reason) == ("success", "corridor open") and p.reached and not p.touched, p.reason
    b = shapely.box(4.7, 1.7, 5.3, 2.3)
    assert min(shapely.Point(q["vehicle"][:2]).distance(b) for q in watched.poses if q["vehicle"][0] > 0) > R
    assert shapely.LineString(p.corridor).distance(b) >= R


def test_an_obstacle_that_creeps_into_the_way_ahead_stops_the_vehicle_which_drives_round_it():
    """Mid-drive, box b is put across already_clear's corridor 1.2 m ahead of the vehicle (a stand-in
    for an obstacle creeping into it: in dense30-019 o12, left leaning on a neighbour, slid 6 cm into
    the corridor in the 17 s after it was recorded, and the vehicle touched it). The vehicle takes a
    new corridor from where it stands, round b, and reaches its goal: no touch, its disk never within
    drive_stop_m / 2 of b's footprint. With no new corridor allowed (drive_reroutes 0), it stops
    short of b: execution_failed, "the vehicle stopped: ...", no touch."""
    for closed in (False, True):
        cfg = ExecConfig(drive_reroutes=0 if closed else 3)
        s = load_scene(TEST_SCENES / "already_clear.yaml")
        planner = Pichs(s)
        ex = ExecutionRunner(s, planner, cfg)
        ex.sim = watched = Watched(ex)
        sup = ex.supervisor
        _run_until_driving(ex)
        p = sup.progress(ex.ctx)
        line = shapely.LineString(p.corridor)
        v = ex.station.scene_at(ex.ctx).poses()["vehicle"]
        ahead = line.interpolate(line.project(shapely.Point(v[:2])) + 1.2)
        ex.station.set_poses(ex.ctx, {"b": (ahead.x, ahead.y, 0.0)})
        sq = {"b": shapely.box(ahead.x - 0.3, ahead.y - 0.3, ahead.x + 0.3, ahead.y + 0.3)}
        before = len(watched.poses)
        assert ex.advance_until(lambda: sup.progress(ex.ctx).phase == "done", 120.0)
        p = sup.progress(ex.ctx)
        R = s.vehicle.radius
        gap = min(shapely.Point(q["vehicle"][:2]).distance(g) for q in watched.poses[before:] for g in sq.values()) - R
        assert not p.touched and gap > 0.5 * cfg.drive_stop_m - 1e-3, (p.reason, gap)
        if closed:
            assert p.status == "execution_failed" and p.reason.startswith("the vehicle stopped: "), p.reason
            assert not p.reached and p.reroutes == 0
        else:
            assert (p.status, p.reason) == ("success", "corridor open") and p.reached and p.reroutes == 1


def test_a_parking_spot_that_no_path_reaches_is_passed_over():
    """The free cells nearest to r0 off the corridor lie in a pocket closed by fixed walls (and the
    room's wall): no path reaches them. plan_parking sends r0 to a reachable spot instead (outside
    the pocket), off the line by R + r + clearance, though it tries only three spots."""
    from pichs_drake.execution.drive import in_the_way, plan_parking
    from pichs_drake.modes.transit import TransitConfig

    s = _hall(0.8, (3.0, 1.75), left=([0.2, 1.05], [2.5, 2.475]), right=([0.2, 1.05], [3.5, 2.475]),
              sill=([0.8, 0.2], [3.0, 2.05]))
    line = [tuple(s.vehicle.start), tuple(s.vehicle.goal)]
    need = s.vehicle.radius + 0.18 + 0.05
    movers = in_the_way(s, line, 0.05)
    assert list(movers) == [R0]
    # the nearest free spot off the corridor is in the pocket (x 2.6-3.4, y 2.15-3.0)
    from pichs_drake.modes.transit import TransitPlanner

    pl = TransitPlanner(s, TransitConfig())
    gx, gy = np.meshgrid(np.arange(0.1, 6.0, 0.1), np.arange(0.1, 3.0, 0.1))
    cells = np.column_stack([gx.ravel(), gy.ravel()])
    ok = pl.clear(cells, 0.18 + 0.02) & (np.abs(cells[:, 1] - 1.5) >= need)
    nearest = cells[ok][np.argmin(np.hypot(*(cells[ok] - (3.0, 1.75)).T))]
    assert 2.6 < nearest[0] < 3.4 and nearest[1] > 2.15
    paths = plan_parking(s, line, movers, 0.05, TransitConfig(), spots=3)
    g = paths[R0].points[-1]
    assert not (2.6 < g[0] < 3.4 and g[1] > 2.15)  # not in the pocket: the three nearest spots are
    assert shapely.LineString(line).distance(shapely.Point(g)) >= need - 1e-9


def test_the_drive_asks_for_no_more_margin_than_the_goal_guaranteed():
    """A doorway 1.0 m wide for a 0.9 m vehicle: margin 0.05 m. The search's goal (margin 0.02)
    holds. With drive_margin_m 0.08 (more than the goal guaranteed) the drive still follows a
    corridor with at least the goal's margin, never the W-wide one that hugs the door posts."""
    from pichs_drake.execution.drive import drive_corridor

    s = _hall(0.9, (0.4, 0.4), lo=([0.2, 1.0], [3.0, 0.5]), hi=([0.2, 1.0], [3.0, 2.5]))
    goal_margin = SearchConfig().corridor_margin_m
    assert Pichs(s).goal_wccg(s).query(corridor=False).connected
    margin, q = drive_corridor(s, ExecConfig(drive_margin_m=0.08), goal_margin)
    assert goal_margin <= margin <= 0.05 + 1e-9 and q.connected
    posts = shapely.union_all([shapely.box(2.9, 0.0, 3.1, 1.0), shapely.box(2.9, 2.0, 3.1, 3.0)])
    assert shapely.LineString(q.corridor).distance(posts) >= s.vehicle.radius + goal_margin - 1e-6
