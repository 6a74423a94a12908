"""The scene generator: deterministic, valid, and blocked (checked against the raster reference)."""
import pytest
import raster_ref

from pichs_drake.apps.cli import main
from pichs_drake.apps.generate import SUITES, generate
from pichs_drake.errors import InputError
from pichs_drake.scene.format import dump_scene, load_scene, parse_scene, scene_to_dict
from pichs_drake.wccg.graph import WCCG

# The raster is accurate to about one cell; checking a slightly narrower vehicle keeps the answer
# certain for W itself (blocked for W - 2 cm implies blocked for W).
RASTER_SLACK_M = 0.02


def test_raster_reference_on_known_cases():
    from conftest import base_scene_dict

    d = base_scene_dict()
    d["obstacles"] = []
    empty = parse_scene(d)
    assert raster_ref.connected(empty, 1.0)
    assert not raster_ref.connected(empty, 3.9)  # wider than the 4 m room allows between walls (Y - W)
    # A wall of boxes across x = 3 with one slot of width g at y in [2, 2 + g].
    for g, expect in ((0.9, False), (1.1, True)):
        obs = [{"name": "lo", "shape": "box", "size": [0.4, 2.0], "pose": [3.0, 1.0, 0.0]},
               {"name": "hi", "shape": "box", "size": [0.4, 2.0 - g], "pose": [3.0, 2.0 + g + (2.0 - g) / 2, 0.0]}]
        d["obstacles"] = obs
        assert raster_ref.connected(parse_scene(d), 1.0) is expect


@pytest.mark.parametrize("suite", sorted(SUITES))
def test_suite_seeds_0_to_99_valid_and_blocked(suite):
    spec = SUITES[suite]
    for seed in range(100):
        s = generate(suite, seed)
        assert len(s.obstacles) in spec.obstacles
        assert s.workspace.size == spec.room and len(s.robots) == spec.robots
        parse_scene(scene_to_dict(s), f"{suite}-{seed}")  # valid by the scenario rules
        q = WCCG(s).query(corridor=False)  # and its ends free by the clearance graph's (the same) test
        assert q.start_free and q.goal_free
        W = s.vehicle.width
        assert not raster_ref.connected(s, W - RASTER_SLACK_M), f"{suite} seed {seed} is not blocked"
        if suite == "density8x8":
            assert all(20.0 <= o.mass <= 30.0 for o in s.obstacles)
        if suite == "nominal":
            assert all(o.shape == "box" and o.movable for o in s.obstacles)


def test_start_and_goal_on_opposite_short_sides():
    for suite in SUITES:
        s = generate(suite, 7)
        X, Y = s.workspace.size
        ax = 0 if X >= Y else 1
        L = s.workspace.size[ax]
        assert s.vehicle.start[ax] < 0.2 * L and s.vehicle.goal[ax] > 0.8 * L


def test_deterministic_and_obstacle_count(tmp_path):
    a, b = generate("nominal", 5), generate("nominal", 5)
    assert dump_scene(a) == dump_scene(b)
    assert dump_scene(generate("nominal", 6)) != dump_scene(a)
    assert len(generate("density8x8", 2, obstacles=45).obstacles) == 45
    out = tmp_path / "s.yaml"
    assert main(["generate", "--suite", "dense30", "--seed", "4", "-o", str(out)]) == 0
    assert dump_scene(load_scene(out)) == dump_scene(generate("dense30", 4))


def test_bad_suite_and_count():
    with pytest.raises(InputError):
        generate("moon", 0)
    with pytest.raises(InputError):
        generate("nominal", 0, obstacles=0)


@pytest.mark.parametrize("suite,obstacles", [("density8x8", 30), ("density8x8", 45), ("nominal", None)])
def test_every_robot_can_reach_the_start(suite, obstacles):
    """Independent raster: at the robot's width (disk + 2 cm), each robot's cell is connected to the
    vehicle's start cell (a team walled in elsewhere could never start clearing)."""
    import raster_ref
    from scipy import ndimage

    for seed in range(4):
        s = generate(suite, seed, obstacles=obstacles)
        d, xs, ys = raster_ref.clearance(s)
        for r in s.robots:
            labels, _ = ndimage.label(d > r.radius + 0.02)
            at = lambda p: labels[min(int(p[1] / raster_ref.CELL_M), labels.shape[0] - 1),  # noqa: E731
                                  min(int(p[0] / raster_ref.CELL_M), labels.shape[1] - 1)]
            assert at(r.pose) and at(r.pose) == at(s.vehicle.start), (s.name, r.name)


def test_teams_of_2_3_4_share_the_room_and_extend_each_other():
    """The robots suite compares team sizes on the same scenes: the obstacles and vehicle are the
    suite's own for the seed, a larger team is the smaller one plus robots, and every added robot is
    off the obstacles by the generator's clearance, off the other robots and the vehicle's start
    disk (shapely distances), and can reach the start region (independent raster)."""
    import math

    from scipy import ndimage
    from shapely.geometry import Point
    from tests_helpers import footprint

    from pichs_drake.apps.generate import ROBOT_CLEARANCE_M

    for seed in range(6):
        base = generate("dense30", seed)
        teams = {k: generate("dense30", seed, robots=k) for k in (2, 3, 4)}
        assert teams[2] == base
        for k in (3, 4):
            s = teams[k]
            assert len(s.robots) == k and s.obstacles == base.obstacles and s.vehicle == base.vehicle
            assert s.robots[:k - 1] == teams[k - 1].robots
            d, _, _ = raster_ref.clearance(s)
            r = s.robots[-1]
            disk = Point(r.pose[:2]).buffer(r.radius)
            assert min(disk.distance(footprint(o)) for o in s.obstacles) >= ROBOT_CLEARANCE_M - 1e-6
            assert math.dist(r.pose[:2], s.vehicle.start) > s.vehicle.radius + r.radius
            assert all(math.dist(r.pose[:2], q.pose[:2]) >= 2 * r.radius + 0.1 for q in s.robots[:-1])
            labels, _ = ndimage.label(d > r.radius + 0.02)
            at = lambda p: labels[min(int(p[1] / raster_ref.CELL_M), labels.shape[0] - 1),  # noqa: E731
                                  min(int(p[0] / raster_ref.CELL_M), labels.shape[1] - 1)]
            assert at(r.pose) and at(r.pose) == at(s.vehicle.start), (s.name, r.name)
