"""Candidates whose mode cannot balance the floor friction wait for the widening (SearchConfig.
defer_unbalanced, off by default): an expansion does not roll them out, the search still does once its
queue runs dry."""
import dataclasses
from collections import Counter

from conftest import TEST_SCENES

from pichs_drake.scene.format import load_scene
from pichs_drake.scene.model import Obstacle
from pichs_drake.search.pichs import Pichs, SearchConfig


def _simulated(result) -> Counter:
    return Counter((t["obstacle"], t["intent"]) for t in result.trace if t["simulated"])


def _gap_of_a_light_and_a_heavy_box():
    """one_box's room with a doorway between fixed walls (y 0-1.5 and 3.5-4) holding a 6 kg box (y
    1.5-2.1, against the lower wall) and a 200 kg one (2.4-3.0; mu m g far beyond the team's 2 x
    max_force: no mode balances): the best gap is the 0.3 m between the two boxes, and it opens by
    pushing the light one out of the doorway."""
    s = load_scene(TEST_SCENES / "one_box.yaml")
    wall = s.obstacle("wall_lo")
    hi = Obstacle("wall_hi", "box", (4.0, 3.75, 0.0), movable=False, size=(0.2, 0.5))
    heavy = Obstacle("heavy", "box", (4.0, 2.7, 0.0), mass=200.0, size=(0.6, 0.6))
    light = Obstacle("light", "box", (4.0, 1.8, 0.0), mass=6.0, size=(0.6, 0.6))
    low = dataclasses.replace(wall, size=(0.2, 1.5), pose=(4.0, 0.75, 0.0))
    return dataclasses.replace(s, obstacles=(low, hi, heavy, light))


def test_an_unbalanced_box_beside_the_gap_is_not_rolled_out_while_its_neighbour_opens_it():
    s = _gap_of_a_light_and_a_heavy_box()
    on = Pichs(s, SearchConfig(workers=1, defer_unbalanced=True)).plan()
    off = Pichs(s, SearchConfig(workers=1)).plan()
    assert on.status == off.status == "success"
    assert [t.obstacle for t in on.plan] == ["light"]
    assert not [k for k in _simulated(on) if k[0] == "heavy"]
    assert [k for k in _simulated(off) if k[0] == "heavy"]  # without the rule they were rolled out (and failed)
    assert sum(_simulated(on).values()) < sum(_simulated(off).values())


def test_a_door_no_mode_can_push_is_still_tried_once_nothing_else_is_left():
    """The door of one_box at 200 kg: every candidate waits, the queue runs dry, the widening rolls
    them out: the same rollouts as without the rule, the same honest verdict."""
    s = load_scene(TEST_SCENES / "one_box.yaml")
    s = dataclasses.replace(s, obstacles=tuple(dataclasses.replace(o, mass=200.0) if o.name == "door" else o
                                               for o in s.obstacles))
    on = Pichs(s, SearchConfig(workers=1, defer_unbalanced=True)).plan()
    off = Pichs(s, SearchConfig(workers=1)).plan()
    assert on.status == off.status == "infeasible"
    assert _simulated(on) == _simulated(off) and sum(_simulated(on).values()) > 0
