"""Robot transit: exact straight lines when free, detours around obstacles, refusals before simulating."""
import numpy as np
import pytest
from conftest import SCENARIOS, base_scene_dict
from shapely.geometry import LineString
from tests_helpers import footprint

from pichs_drake.errors import UnreachableError
from pichs_drake.modes.transit import TransitConfig, TransitPlanner, plan_team_transit
from pichs_drake.scene.format import load_scene, parse_scene


def scene_with(obstacles, robots=None):
    d = base_scene_dict()
    d["obstacles"] = obstacles
    if robots is not None:
        d["robots"] = robots
    return parse_scene(d)


def min_clearance(scene, pts, step=0.005):
    line = LineString(pts)
    obs = [footprint(o) for o in scene.obstacles]
    X, Y = scene.workspace.size
    worst = np.inf
    for t in np.arange(0, line.length + step, step):
        p = line.interpolate(t)
        worst = min([worst, p.x, p.y, X - p.x, Y - p.y] + [o.distance(p) for o in obs])
    return worst


def test_free_straight_line_is_exact():
    s = scene_with([])
    path = TransitPlanner(s).plan("r0", (3.0, 2.0))
    assert len(path.points) == 2
    assert path.length_m == pytest.approx(np.hypot(3.0 - 0.4, 2.0 - 0.4))
    assert path.time_s == pytest.approx(path.length_m / 0.5)


def test_detour_around_a_wall_keeps_clearance():
    wall = [{"name": f"w{i}", "shape": "box", "size": [0.3, 0.6], "pose": [2.0, 0.3 + 0.6 * i, 0.0]} for i in range(5)]
    s = scene_with(wall)  # a wall at x = 2 from y = 0 to 3: go around its top end (room is 4 m high)
    path = TransitPlanner(s).plan("r0", (3.5, 0.5))
    straight = np.hypot(3.1, 0.1)
    assert path.length_m > straight + 1.0
    assert path.points[:, 1].max() > 3.0 + 0.18  # it went over the top
    assert min_clearance(s, path.points) >= 0.18 + 0.02 - 2e-3
    # reasonably short: the taut path round the corner is about 2 x hypot(1.6, 2.7)
    assert path.length_m < 1.15 * (np.hypot(1.6, 2.8) + np.hypot(1.5, 2.8))


def test_unreachable_poses_raise():
    s = scene_with([{"name": "b", "shape": "box", "size": [0.6, 0.6], "pose": [3.0, 2.0, 0.0]}])
    with pytest.raises(UnreachableError):
        TransitPlanner(s).plan("r0", (3.0, 2.0))  # inside the box
    # a pocket closed by four boxes
    ring = [{"name": "a", "shape": "box", "size": [1.2, 0.2], "pose": [4.0, 1.4, 0.0]},
            {"name": "b", "shape": "box", "size": [1.2, 0.2], "pose": [4.0, 2.6, 0.0]},
            {"name": "c", "shape": "box", "size": [0.2, 1.0], "pose": [3.5, 2.0, 0.0]},
            {"name": "d", "shape": "box", "size": [0.2, 1.0], "pose": [4.5, 2.0, 0.0]}]
    with pytest.raises(UnreachableError, match="no collision-free path"):
        TransitPlanner(scene_with(ring)).plan("r0", (4.0, 2.0))


def test_a_robot_pressed_into_a_box_backs_out_and_never_goes_deeper():
    """A robot (radius 0.18) left 4 cm inside a box's footprint (squeezed there at the end of a push)
    still gets a path to a free goal: its disk's overlap with the box never grows along the path
    (sampled every 5 mm against the exact footprint), and from the first free grid cell on the path
    keeps the full clearance (radius + margin). A robot pressed in by more than three quarters of its
    radius has none."""
    box = {"name": "b", "shape": "box", "size": [0.6, 0.6], "pose": [3.0, 2.0, 0.0]}
    for depth, reachable in ((0.04, True), (0.10, True), (0.15, False)):
        x0 = 3.0 - 0.3 - 0.18 + depth  # the robot's centre: its disk reaches `depth` past the box's left face
        s = scene_with([box]).with_poses({"r0": (x0, 2.0, 0.0)})  # a state after a push (a scene file refuses it)
        if not reachable:
            with pytest.raises(UnreachableError):
                TransitPlanner(s).plan("r0", (1.0, 3.5))
            continue
        path = TransitPlanner(s).plan("r0", (1.0, 3.5))
        fp = footprint(s.obstacles[0])
        line = LineString(path.points)
        overlap = [0.18 - fp.distance(line.interpolate(t)) for t in np.arange(0.0, line.length, 0.005)]
        assert overlap[0] == pytest.approx(depth, abs=1e-9)
        assert all(b <= a + 1e-9 for a, b in zip(overlap, overlap[1:]))  # never deeper
        assert min_clearance(s, path.points[1:]) >= 0.18 + 0.02 - 2e-3  # clear from the first free cell on


def test_team_transit_avoids_the_other_robot():
    robots = [{"name": "r0", "radius": 0.18, "pose": [0.4, 2.0, 0.0]},
              {"name": "r1", "radius": 0.18, "pose": [2.0, 2.0, 0.0]}]
    s = scene_with([], robots)
    paths = plan_team_transit(s, {"r0": (3.5, 2.0)})
    p = paths["r0"].points
    d = LineString(p).distance(LineString([(2.0, 2.0), (2.0, 2.0001)]))
    assert d >= 0.36 + 0.02 - 2e-3


def test_curated_scene_paths_to_every_reachable_contact():
    s = load_scene(SCENARIOS / "nominal.yaml")
    planner = TransitPlanner(s, TransitConfig())
    from pichs_drake.modes import contacts as ct

    o = s.obstacle("o2")
    cand = ct.boundary_candidates(o)
    centres = ct.precontact_centres_W(o, cand, 0.18, 0.03)
    ok = ct.reachable_mask(s, o, cand, 0.18, 0.03)
    n = 0
    for c in centres[ok][:6]:
        try:
            path = planner.plan("r1", c)
        except UnreachableError:
            continue
        assert min_clearance(s, path.points) >= 0.18 + 0.02 - 2e-3
        n += 1
    assert n >= 3


def test_timed_path_dwells_at_corners():
    """(0,0) -> (1,0) -> (1,1) at 0.5 m/s with a 1 s dwell: 2 s, wait at the corner, 2 s; the
    reference stands still at the corner (zero velocity) and the end is at 5 s."""
    import numpy as np

    from pichs_drake.control.transit_follower import timed_path

    p = timed_path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.5, 10.0, dwell_s=1.0)
    assert p.end_time_s == pytest.approx(15.0)
    pos, vel = p.sample(12.5)
    np.testing.assert_allclose(pos[:2], [1.0, 0.0])
    np.testing.assert_allclose(vel, 0.0, atol=1e-12)
    pos, vel = p.sample(14.0)
    np.testing.assert_allclose(pos[:2], [1.0, 0.5])
    np.testing.assert_allclose(vel[:2], [0.0, 0.5])
    assert timed_path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.5, 10.0).end_time_s == pytest.approx(14.0)


def test_team_transit_tries_another_order_when_the_first_blocks_the_way():
    """A dead-end passage 0.45 m wide (a robot and its margins fit, two abreast do not): r0's goal is
    at its mouth, r1's at its end. In the order given, r0 would stand in r1's way; the team goes in
    the other order (the result's order), and each path keeps clear of the goal reached before it."""
    walls = [{"name": "lo", "shape": "box", "size": [2.2, 0.6], "pose": [3.0, 1.475, 0.0], "movable": False},
             {"name": "hi", "shape": "box", "size": [2.2, 0.6], "pose": [3.0, 2.525, 0.0], "movable": False},
             {"name": "end", "shape": "box", "size": [0.2, 0.45], "pose": [4.0, 2.0, 0.0], "movable": False}]
    robots = [{"name": "r0", "radius": 0.18, "pose": [0.5, 1.0, 0.0]},
              {"name": "r1", "radius": 0.18, "pose": [0.5, 3.0, 0.0]}]
    s = scene_with(walls, robots)
    goals = {"r0": (2.2, 2.0), "r1": (3.6, 2.0)}
    with pytest.raises(UnreachableError):
        TransitPlanner(s).plan("r1", goals["r1"], [(np.array(goals["r0"]), 0.18)])
    paths = plan_team_transit(s, goals)
    assert list(paths) == ["r1", "r0"]
    assert LineString(paths["r0"].points).distance(LineString([goals["r1"], (3.6, 2.0001)])) >= 0.36 + 0.02 - 2e-3


def test_only_contacts_the_team_can_travel_to_are_offered():
    """A box jammed in a slot between two fixed obstacles (the robots on its left): every contact
    candidate offered is on its left face; the right face, walled off from the team, is none."""
    from pichs_drake.modes import contacts as ct

    walls = [{"name": "lo", "shape": "box", "size": [0.6, 1.5], "pose": [3.0, 0.75, 0.0], "movable": False},
             {"name": "hi", "shape": "box", "size": [0.6, 1.5], "pose": [3.0, 3.25, 0.0], "movable": False},
             {"name": "b", "shape": "box", "size": [0.6, 1.0], "pose": [3.0, 2.0, 0.0]}]
    s = scene_with(walls)
    o = s.obstacle("b")
    cand = ct.boundary_candidates(o)
    ok = ct.reachable_mask(s, o, cand, 0.18, 0.03)
    left = cand.n_B[:, 0] > 0.9  # inward normal +x: the left face
    assert ok.any() and not ok[~left].any() and ok[left].all()
    # two robots abreast need their disks and the transit margin apart
    c = np.array([[0.0, 0.0], [0.37, 0.0], [0.0, 0.39]])
    assert ct.overlapping_pairs(c, 0.18) == [(0, 1)]


def _closest_while_moving(scene, paths, dt=0.001):
    """Least distance between two robots' disks (minus radii) at any instant where one of them
    moves along its timed path, sampled every millisecond (an independent check of the schedule)."""
    from itertools import combinations

    worst = np.inf
    for a, b in combinations(paths.values(), 2):
        t = np.arange(0.0, max(a.start_s + a.time_s, b.start_s + b.time_s) + dt, dt)
        moving = ((t >= a.start_s) & (t <= a.start_s + a.time_s)) | ((t >= b.start_s) & (t <= b.start_s + b.time_s))
        d = np.hypot(*(a.at(t) - b.at(t)).T) - scene.robot(a.robot).radius - scene.robot(b.robot).radius
        worst = min(worst, float(d[moving].min()))
    return worst


def test_robots_whose_ways_do_not_cross_move_at_the_same_time():
    """Two robots, each going straight to its own side of the room: both start at once and the
    team's transit takes the longer path's time, not the sum."""
    from pichs_drake.modes.transit import team_time_s

    robots = [{"name": "r0", "radius": 0.18, "pose": [0.5, 0.5, 0.0]},
              {"name": "r1", "radius": 0.18, "pose": [0.5, 3.5, 0.0]}]
    s = scene_with([], robots)
    paths = plan_team_transit(s, {"r0": (5.0, 0.5), "r1": (5.0, 3.5)})
    assert paths["r0"].start_s == 0.0 and paths["r1"].start_s == 0.0
    assert team_time_s(paths) == pytest.approx(max(p.time_s for p in paths.values()))
    assert team_time_s(paths) < 0.6 * sum(p.time_s for p in paths.values())


def test_robots_whose_ways_cross_wait_their_turn_and_stay_apart():
    """Two robots swap sides of the room (their straight ways cross in the middle): the second
    starts later, and at every millisecond of either's motion they are at least their radii plus
    the transit margin apart; so also for random teams of 2-4 robots in a room with boxes."""
    robots = [{"name": "r0", "radius": 0.18, "pose": [0.5, 0.5, 0.0]},
              {"name": "r1", "radius": 0.18, "pose": [5.0, 3.5, 0.0]}]
    s = scene_with([], robots)
    cfg = TransitConfig()
    paths = plan_team_transit(s, {"r0": (5.0, 3.0), "r1": (0.5, 1.0)}, cfg)
    assert max(p.start_s for p in paths.values()) > 0.0
    assert _closest_while_moving(s, paths) >= cfg.margin_m
    rng = np.random.default_rng(7)
    checked = 0
    concurrent = 0
    for trial in range(40):
        n = int(rng.integers(2, 5))
        obstacles = [{"name": f"b{i}", "shape": "box", "size": [0.5, 0.5],
                      "pose": [float(rng.uniform(1.5, 4.5)), float(rng.uniform(1.0, 3.0)), 0.0]} for i in range(2)]
        starts = [(0.4 + 1.3 * i, 0.4) for i in range(n)]
        robots = [{"name": f"r{i}", "radius": 0.18, "pose": [x, y, 0.0]} for i, (x, y) in enumerate(starts)]
        try:
            s = scene_with(obstacles, robots)
        except Exception:  # an obstacle on a robot: not a valid scene
            continue
        goals = {f"r{i}": (float(rng.uniform(0.4, 5.6)), float(rng.uniform(3.0, 3.6))) for i in range(n)}
        try:
            paths = plan_team_transit(s, goals, cfg)
        except UnreachableError:
            continue
        checked += 1
        spans = [(p.start_s, p.start_s + p.time_s) for p in paths.values()]
        concurrent += any(min(a[1], b[1]) - max(a[0], b[0]) > 0.1 for i, a in enumerate(spans) for b in spans[i + 1:])
        assert _closest_while_moving(s, paths) >= cfg.margin_m - 1e-9, trial
    assert checked >= 15 and concurrent >= 5


def test_segment_test_is_the_point_test_at_every_check_point():
    """segments_clear (compiled, stopping at the first blocked point) against `clear` on the
    segment's check points (check_step_m apart, ends included), with another robot's disk as an
    obstacle: the same answer on 400 random segments of the curated scene, blocked and clear."""
    s = load_scene(SCENARIOS / "nominal.yaml")
    pl = TransitPlanner(s)
    rng = np.random.default_rng(3)
    X, Y = s.workspace.size
    other = [(np.array([0.5 * X, 0.5 * Y]), 0.25)]
    verdicts = []
    for _ in range(40):
        a = rng.uniform((0, 0), (X, Y))
        B = rng.uniform((0, 0), (X, Y), (10, 2))
        got = pl.segments_clear(a, B, 0.2, other)
        for b, g in zip(B, got):
            n = max(2, int(np.ceil(np.linalg.norm(b - a) / pl.cfg.check_step_m)) + 1)
            pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
            want = bool(pl.clear(pts, 0.2, other).all())
            assert bool(g) == want
            verdicts.append(want)
    assert 20 < sum(verdicts) < 380  # both kinds were tested


def test_a_squeeze_takes_the_tight_margin_and_keeps_it():
    """A wall of two fixed boxes across the room with a slot 2 r + 3 cm wide: no way at the 2 cm
    margin (2 r + 4 cm would be needed), one at the 1 cm tight margin, and the path found keeps at
    least 1 cm from the boxes and the walls everywhere (sampled every 5 mm, shapely distances) and
    comes within 2 cm of them in the slot. Without the tight margin it is unreachable; a slot of
    2 r + 1 cm is unreachable at either margin. (Other robots keep the full margin: the random
    teams of test_robots_whose_ways_cross_wait_their_turn_and_stay_apart.)"""
    r = 0.18

    def wall(slot):
        lo = 1.8
        return [{"name": "a", "shape": "box", "size": [0.2, lo], "pose": [3.0, lo / 2, 0.0], "movable": False},
                {"name": "b", "shape": "box", "size": [0.2, 4.0 - lo - slot], "pose": [3.0, (4.0 + lo + slot) / 2, 0.0],
                 "movable": False}]

    robots = [{"name": "r0", "radius": r, "pose": [0.5, 2.0, 0.0]}]
    s = scene_with(wall(2 * r + 0.03), robots)
    path = TransitPlanner(s, TransitConfig()).plan("r0", (5.5, 2.0))
    clearance = min_clearance(s, path.points) - r
    assert 0.01 - 1e-6 <= clearance < 0.02
    with pytest.raises(UnreachableError, match="no collision-free path"):
        TransitPlanner(s, TransitConfig(tight_margin_m=0.02)).plan("r0", (5.5, 2.0))
    with pytest.raises(UnreachableError):
        TransitPlanner(scene_with(wall(2 * r + 0.01), robots), TransitConfig()).plan("r0", (5.5, 2.0))
