"""Teams of more than two robots: a mode uses the robots it needs, checked by the quasi-static
force balance and in the Drake rollout (a box two robots cannot move, three can)."""
import numpy as np
import pytest
from conftest import slot_scene_dict

from pichs_drake.evalsim.rollout import EvalSim
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.report import assign_robots
from pichs_drake.modes.solve import solve_mode
from pichs_drake.scene.format import parse_scene

MU_GROUND, F_MAX_N, G = 0.4, 80.0, 9.81


def slot_scene(mass, robots=3):
    """A fixed wall across x = 3 with a 1.2 m slot; a 0.5 x 1.0 box of `mass` sits in it. The
    robots wait on the start side, where every contact of the box's back face is reachable."""
    s = parse_scene(slot_scene_dict(mass, [(0.5, 0.5), (0.5, 3.5), (0.5, 2.0), (0.5, 1.2)][:robots]))
    assert s.physics.mu_ground == MU_GROUND and all(r.max_force == F_MAX_N for r in s.robots)
    return s


def push(scene, team=None):
    """The mode for pushing b out of the slot along +x with `team`, and its rollout."""
    o = scene.obstacle("b")
    v_W = np.array([0.3, 0.0, 0.0])
    mode = solve_mode(scene, o, mech.twist_to_body(v_W, o.pose[2]), team=team)
    centres = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B), 0.18, 0.03)
    robots = assign_robots(scene, centres, team)
    return mode, robots, EvalSim(scene).rollout("b", tuple(v_W), mode, robots, ("b", "hi"))


@pytest.fixture(scope="module")
def heavy():
    return slot_scene(50.0)  # friction 0.4 * 50 * 9.81 = 196 N: more than 2 x 80 N, less than 3 x 80 N


def test_a_box_two_robots_cannot_move_is_pushed_by_three(heavy):
    friction_N = MU_GROUND * 50.0 * G
    assert 2 * F_MAX_N < friction_N < 3 * F_MAX_N
    mode, robots, res = push(heavy)
    assert mode.feasible and len(mode.contacts) == 3 and len(set(robots)) == 3
    # the three forces hold the friction wrench within each robot's limit
    assert np.all(np.linalg.norm(mode.forces_B, axis=1) <= F_MAX_N + 1e-6)
    assert mech.contact_wrench_B(mode.points_B, mode.forces_B).sum(0)[0] == pytest.approx(friction_N, rel=1e-4)
    # and in Drake it moves out of the slot
    assert res.success, res.reason
    assert res.final_poses["b"][0] > 3.4


def test_two_of_the_three_cannot(heavy):
    mode, robots, res = push(heavy, team=["r0", "r1"])
    assert not mode.feasible and len(mode.contacts) <= 2
    assert mode.J_F >= MU_GROUND * 50.0 * G - 2 * F_MAX_N - 1e-6  # at least the force two lack
    assert set(robots) <= {"r0", "r1"}
    assert not res.success
    moved = np.hypot(res.final_poses["b"][0] - 3.0, res.final_poses["b"][1] - 2.0)
    assert moved < 0.02  # the simulated robots, at their force limit, do not move it either


@pytest.mark.parametrize("robots", [2, 3, 4])
def test_a_light_box_takes_one_robot_whatever_the_team(robots):
    s = slot_scene(8.0, robots=robots)  # 31 N: one robot at the back face's centre balances it
    o = s.obstacle("b")
    mode = solve_mode(s, o, np.array([0.3, 0.0, 0.0]))
    assert mode.feasible and mode.J_F < 1e-6
    assert len(mode.contacts) == 1
    np.testing.assert_allclose(mode.points_B, [[-0.25, 0.0]], atol=1e-9)


def test_robots_that_did_not_push_last_are_taken_when_they_are_ready_no_later():
    """The light box's one contact (back face centre, pre-contact centre (2.54, 2.0)) and four
    robots at x = 0.5: r2 straight behind it (2.04 m), r3 0.8 m off that line (2.19 m), r0 and r1
    1.5 m off it (2.53 m). The nearest is r2; with r2 busy (prefer the others) r3 is taken when the
    slack covers its 0.15 m more, r2 when it does not; with only r0, r1 preferred (0.49 m more) a
    0.3 m slack keeps r2 and a 0.6 m one takes r0 (r0 and r1 tie: the team's order)."""
    s = slot_scene(8.0, robots=4)
    o = s.obstacle("b")
    mode = solve_mode(s, o, np.array([0.3, 0.0, 0.0]))
    c = ct.precontact_centres_W(o, ct.Candidates(mode.points_B, mode.normals_B), 0.18, 0.03)
    np.testing.assert_allclose(c, [[2.54, 2.0]], atol=1e-9)
    straight = {r.name: float(np.hypot(*(np.array(r.pose[:2]) - c[0]))) for r in s.robots}
    assert straight["r3"] - straight["r2"] == pytest.approx(0.147, abs=0.005)
    assert straight["r0"] - straight["r2"] == pytest.approx(0.49, abs=0.005)
    assert assign_robots(s, c) == ["r2"]
    assert assign_robots(s, c, prefer=["r0", "r1", "r3"], slack_m=0.0) == ["r2"]
    assert assign_robots(s, c, prefer=["r0", "r1", "r3"], slack_m=0.3) == ["r3"]
    assert assign_robots(s, c, prefer=["r0", "r1"], slack_m=0.3) == ["r2"]
    assert assign_robots(s, c, prefer=["r0", "r1"], slack_m=0.6) == ["r0"]
