"""Clearing the way for a push (search/chain.py): the neighbour a gap's obstacle runs into is
pushed off its way first, when every push of the gap's obstacles failed."""
import dataclasses

import numpy as np
import pytest
import raster_ref
from conftest import TEST_SCENES

from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.format import load_scene
from pichs_drake.scene.model import Obstacle
from pichs_drake.search.chain import chain_gaps
from pichs_drake.search.lookahead import first_blocker
from pichs_drake.search.pichs import Pichs, SearchConfig


def test_the_first_blocker_is_the_movable_obstacle_met_first_and_none_for_what_no_push_moves():
    """one_box's door (0.6 x 0.6 at (4, 3.3) in a 4 m high room, the fixed wall_lo 0.6 m below
    it): a movable box 0.3 m to its right is met first, one 0.8 m to its right when alone (and
    not within 0.5 m of travel); the fixed wall below and the room's wall above are no blocker;
    with nothing in the way, none."""
    s = load_scene(TEST_SCENES / "one_box.yaml")
    door = s.obstacle("door")
    x_right = door.pose[0] + 0.5 * door.size[0]
    near = Obstacle("near", "box", (x_right + 0.3 + 0.2, door.pose[1], 0.0), mass=30.0, size=(0.4, 0.4))
    far = Obstacle("far", "box", (x_right + 0.8 + 0.2, door.pose[1], 0.0), mass=30.0, size=(0.4, 0.4))
    both = dataclasses.replace(s, obstacles=s.obstacles + (far, near))
    assert first_blocker(both, "door", (0.3, 0.0, 0.0)) == "near"
    assert first_blocker(dataclasses.replace(s, obstacles=s.obstacles + (far,)), "door", (0.3, 0.0, 0.0)) == "far"
    assert first_blocker(dataclasses.replace(s, obstacles=s.obstacles + (far,)), "door", (0.3, 0.0, 0.0),
                         max_m=0.5) is None  # out of reach
    assert first_blocker(both, "door", (0.0, -0.3, 0.0)) is None  # wall_lo, fixed
    assert first_blocker(both, "door", (0.0, 0.3, 0.0)) is None  # the room's wall
    assert first_blocker(s, "door", (0.3, 0.0, 0.0)) is None  # nothing
    assert both.without("near").obstacle_names == s.obstacle_names + ["far"]  # what the chain asks
    assert first_blocker(both.without("near"), "door", (0.3, 0.0, 0.0)) == "far"


def test_the_neighbour_behind_a_slot_box_gets_a_gap_off_its_way():
    """chain_slot: the plug can leave its slot only forward (+x), into the box right behind it.
    The box behind gets the chain gap: its route is the plug's centre path from where it stands
    along +x, its "away" is off that path (its centre is on it: the route's left, +y)."""
    s = load_scene(TEST_SCENES / "chain_slot.yaml")
    pl = Pichs(s)
    gaps = pl.gaps_to_open(s, pl.goal_wccg(s).query(corridor=False))
    g = gaps[0][0]
    from pichs_drake.modes.intents import intents_for_gap
    from pichs_drake.search.lookahead import far_side_samples

    samples = far_side_samples(s, g.beyond_side, pl.goal_width(s))
    its = [(n, intents_for_gap(s, s.obstacle(n), g, pl.mode_cfg)) for n in g.movable]
    cgs = chain_gaps(s, g, its, pl.open_width(s), samples, 2)
    assert [cg.movable for cg in cgs] == [("behind",)]
    (x0, y0), (x1, y1) = cgs[0].route
    assert (x0, y0) == pytest.approx(s.obstacle("plug").pose[:2])
    assert y1 == pytest.approx(y0, abs=1e-6) and x1 > x0 + 0.5  # forward out of the slot
    assert cgs[0].away == pytest.approx((0.0, 1.0), abs=1e-6)
    assert cgs[0].other("behind") == "behind"  # its width never decides: the route test does
    # the failure memo tells a clearing push by its route (its success test) too
    cand = pl._candidates(s, "behind", cgs[0], None)[0]
    other_way = (cgs[0].route[0], (x1, y1 + 0.5))
    assert pl._local_key(s, "behind", cand, cgs[0].route) != pl._local_key(s, "behind", cand, other_way)
    assert pl._local_key(s, "behind", cand, cgs[0].route) == pl._local_key(s, "behind", cand, list(cgs[0].route))


def test_a_slot_box_with_a_box_behind_it_is_cleared_by_pushing_that_box_off_its_way_first():
    """chain_slot: without chain pushes every push of the plug fails (the near side's robot cannot
    push both boxes; the far side's cannot reach the plug) and the search ends infeasible. With
    them, the box behind goes first, off the plug's way, then the plug leaves the slot: the
    corridor opens (independent raster), in the world too, without a touch."""
    s = load_scene(TEST_SCENES / "chain_slot.yaml")
    assert Pichs(s, SearchConfig(chain_pushes=False)).plan().status == "infeasible"
    res = Pichs(s).plan()
    assert res.status == "success"
    first = res.plan[0]
    assert first.obstacle == "behind" and tuple(first.gap) == ("behind", "behind") and first.route
    assert "plug" in [t.obstacle for t in res.plan[1:]]
    after = s.with_poses({k: tuple(v) for k, v in first.predicted["poses"].items()})
    line = np.array(first.route)
    assert geo.footprint(after.obstacle("behind")).distance(
        geo.footprint(s.obstacle("plug")).union(geo.footprint(s.obstacle("plug"), (*line[1], 0.0))).convex_hull) > 0
    assert not raster_ref.connected(s, s.vehicle.width) and raster_ref.connected(res.state, s.vehicle.width)
    rep = run_plan(s, RunOptions())
    assert rep["status"] == "success" and rep["vehicle_reached_goal"] and not rep["vehicle_touched"]
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)
