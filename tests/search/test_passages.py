"""Boxes boxed in by fixed geometry: jammed in a slot, in a doorway, down a corridor. The gaps the
fixed obstacles' corridor gives (corridor_gaps.py), the pushes along a passage (escape.py), and the
plans they make, checked by the independent raster and executed in the world."""
import dataclasses
import math

import numpy as np
import pytest
import raster_ref
from conftest import TEST_SCENES

from pichs_drake.apps.cli import main
from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.scene.format import load_scene
from pichs_drake.search.corridor_gaps import CorridorGap, corridor_gaps
from pichs_drake.scene.model import Obstacle
from pichs_drake.search.escape import STEP_M, escape_distance, escape_for
from pichs_drake.search.pichs import Pichs
from pichs_drake.wccg.graph import WCCG


def test_escape_distance_out_of_a_slot():
    """The jammed box (x 2.7-3.3) is out of its slot when its left face passes the slot's end at
    x = 3.3 (0.6 m to the right), or its right face passes x = 2.7 (0.6 m to the left); out, it
    goes on by `beyond_m` (room for a robot behind it). Up or down it cannot move; a box in the
    open is not boxed in (a plain push moves it)."""
    s = load_scene(TEST_SCENES / "jammed_slot.yaml")
    clear = s.vehicle.width + 0.1
    assert escape_distance(s, "box", (1.0, 0.0), clear, 6.0) == pytest.approx(0.6)
    assert escape_distance(s, "box", (-1.0, 0.0), clear, 6.0) == pytest.approx(0.6)
    # out from 0.6 m on (0.55 m is the last position in the slot), then 0.43 m on: 1.0 m in 5 cm steps
    assert escape_distance(s, "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == pytest.approx(1.0)
    assert escape_distance(s, "box", (0.0, 1.0), clear, 6.0) == math.inf
    assert escape_distance(s, "box", (1.0, 0.0), clear, 0.5) == math.inf  # not out within 0.5 m
    opened = s.with_poses({"box": (4.5, 2.0, 0.0)})
    assert escape_distance(opened, "box", (1.0, 0.0), clear, 6.0) == math.inf
    # a push that stopped 0.2 m past the slot's end (0.25 m behind, it was still in it): the
    # positions behind it count, and it goes on to 0.43 m past the last one in the slot
    past = s.with_poses({"box": (3.8, 2.0, 0.0)})
    assert escape_distance(past, "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == pytest.approx(0.2)
    assert escape_distance(past, "box", (1.0, 0.0), clear, 6.0, beyond_m=0.2) == math.inf  # done: out 0.2 m
    assert STEP_M == 0.05


def test_an_escape_blocked_at_once_is_none():
    """A push along the passage that cannot move (a box stands right against the way out) is no
    escape: not one of distance 0, which holds before the push starts; nor one shorter than
    MIN_ESCAPE_M. The same push with the way clear still has its 0.2 m."""
    s = load_scene(TEST_SCENES / "jammed_slot.yaml")
    clear = s.vehicle.width + 0.1
    past = s.with_poses({"box": (3.8, 2.0, 0.0)})  # 0.2 m past the slot's end, as above
    plug = Obstacle("plug", "box", (4.35, 2.0, 0.0), mass=20.0, size=(0.5, 1.0))  # touching its front face
    blocked = dataclasses.replace(past, obstacles=past.obstacles + (plug,))
    assert escape_distance(past, "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == pytest.approx(0.2)
    assert escape_distance(blocked, "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == math.inf
    assert escape_for(blocked, "box", (0.3, 0.0, 0.0), clear, 2.0, 6.0, 0.43) is None
    # the plug 0.1 m ahead: 0.1 m of travel is less than MIN_ESCAPE_M, none; 0.3 m ahead: out first
    def plug_ahead(gap_m):
        return dataclasses.replace(past, obstacles=past.obstacles + (plug.with_pose((4.35 + gap_m, 2.0, 0.0)),))
    assert escape_distance(plug_ahead(0.1), "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == math.inf
    assert escape_distance(plug_ahead(0.3), "box", (1.0, 0.0), clear, 6.0, beyond_m=0.43) == pytest.approx(0.2)


def test_a_jammed_box_borders_no_frontier_gap_but_is_in_the_fixed_corridor():
    """Touching both sides of the slot, the box is one component with them: no frontier gap names a
    movable obstacle. The corridor of the fixed obstacles alone runs through the slot and the box;
    its CorridorGap points off the corridor (away) and lies before the goal's side (far side beyond
    the slot, priced by the presearch)."""
    s = load_scene(TEST_SCENES / "jammed_slot.yaml")
    q = WCCG(s, s.vehicle.width + 0.04).query(corridor=False)
    assert not q.connected and not any(g.movable for g in q.frontier_gaps)
    (g,) = corridor_gaps(s, s.vehicle.width + 0.04)
    assert isinstance(g, CorridorGap) and g.movable == ("box",) and g.other("box") in ("lo", "hi")
    assert abs(g.away[0]) < 1e-6 and abs(abs(g.away[1]) - 1.0) < 1e-6  # across the slot
    assert g.start_side[0] < 2.7 and g.beyond_side[0] > 3.3
    route = np.array(g.route)
    assert ((route[:, 0] > 2.0) & (route[:, 0] < 4.0)).any() or route.shape[0] == 2
    ranked = Pichs(s).gaps_to_open(s, q)
    assert [r[0].movable for r in ranked] == [("box",)] and all(math.isfinite(c + p) and p > 0 for _, c, p in ranked)


def test_a_box_jammed_in_a_slot_is_pushed_out_of_it_and_the_corridor_opens(tmp_path):
    """It used to end in "internal error: IndexError" (a node with no ranked gap). Now: pushed out
    of the slot along it (the robots' side is the start's, so toward the goal's room), then aside;
    the predicted end state has the corridor by the raster, the start had none; executed in the
    world, the measured poses have it too and the vehicle reached its goal."""
    f = TEST_SCENES / "jammed_slot.yaml"
    s = load_scene(f)
    assert main(["plan", str(f), "--no-execute", "--quiet"]) == 0
    r = Pichs(s).plan()
    assert r.status == "success" and r.plan[0].obstacle == "box"
    first = r.plan[0]
    assert first.escape is not None and first.escape.direction[0] == pytest.approx(1.0)
    assert first.predicted["poses"]["box"][0] - 0.3 >= 3.3  # its left face past the slot's end
    assert not raster_ref.connected(s, s.vehicle.width) and raster_ref.connected(r.state, s.vehicle.width)
    rep = run_plan(s, RunOptions())
    assert rep["status"] == "success" and rep["vehicle_reached_goal"] and not rep["vehicle_touched"]
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)


def test_a_box_in_a_doorway_is_pushed_through_it_into_the_next_room():
    """The door has 5 cm to spare on each side of the 1 m doorway: no sideways push opens it. The plan
    pushes it through into the next room (x > 3.1 + 0.3: wholly past the wall); in the world too,
    where the vehicle then drives to its goal."""
    s = load_scene(TEST_SCENES / "doorway_through.yaml")
    r = Pichs(s).plan()
    assert r.status == "success" and {t.obstacle for t in r.plan} == {"door"}
    assert r.plan[0].escape is not None and r.plan[0].twist_W[0] > 0
    assert r.state.obstacle("door").pose[0] > 3.4
    assert raster_ref.connected(r.state, s.vehicle.width) and not raster_ref.connected(s, s.vehicle.width)
    rep = run_plan(s, RunOptions())
    assert rep["status"] == "success" and rep["vehicle_reached_goal"]
    final = s.with_poses(rep["final_poses"])
    assert final.obstacle("door").pose[0] > 3.4 and raster_ref.connected(final, s.vehicle.width)


def test_a_box_goes_down_a_long_corridor_in_several_pushes():
    """A 4 m corridor with the box 0.9 m inside it: out of it is 3.5 m + room behind, more than one
    push's 2 m: two pushes along it (the second from where the first stopped), then one aside."""
    s = load_scene(TEST_SCENES / "long_corridor.yaml")
    r = Pichs(s).plan()
    assert r.status == "success"
    along = [t for t in r.plan if t.escape is not None]
    assert len(along) >= 2 and all(t.escape.direction[0] == pytest.approx(1.0) for t in along)
    assert along[0].escape.distance_m == pytest.approx(2.0)
    assert r.state.obstacle("box").pose[0] - 0.3 > 7.0  # out of the corridor
    assert raster_ref.connected(r.state, s.vehicle.width)


def test_the_swept_region_is_the_hull_of_both_footprints():
    """PassageGeometry's sweep test (the hull of the two footprints' vertices) against the hull of
    their union, and its translated footprint against shapely.affinity's, on a box, a cylinder and an
    L-shaped (non-convex) polygon, at random offsets and shifts beside fixed obstacles."""
    import shapely
    from shapely import affinity

    from pichs_drake.search.escape import PassageGeometry

    s = load_scene(TEST_SCENES / "jammed_slot.yaml")
    shapes = [dict(shape="box", size=(0.5, 0.3)), dict(shape="cylinder", radius=0.2),
              dict(shape="polygon", vertices=((0, 0), (0.6, 0), (0.6, 0.2), (0.2, 0.2), (0.2, 0.5), (0, 0.5)))]
    rng = np.random.default_rng(3)
    checked = {True: 0, False: 0}
    for kw in shapes:
        o = Obstacle("probe", kw.pop("shape"), (3.0, 2.0, 0.4), mass=10.0, **kw)
        pg = PassageGeometry(dataclasses.replace(s, obstacles=s.obstacles + (o,)), "probe")
        for _ in range(150):
            off, shift = rng.uniform(-1.5, 1.5, 2), rng.uniform(-1.0, 1.0, 2)
            a = affinity.translate(pg.fp, *off)
            assert shapely.equals_exact(pg._at(off), a, 0.0)
            ref = shapely.convex_hull(shapely.union(a, affinity.translate(pg.fp, *(off + shift))))
            want = bool(pg.room.contains(ref) and not pg.fixed.intersects(ref))
            assert pg._swept_free(off, shift) == want
            checked[want] += 1
    assert min(checked.values()) > 20  # both answers occur
