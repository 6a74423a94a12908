"""The online push controller in the Drake world: tracking and recovery, with the motion cone."""
import math

import numpy as np
import pytest

from pichs_drake.control import tuning
from pichs_drake.control.push_mpc import PushMpcConfig, motion_cone
from pichs_drake.modes import mechanics as mech


def test_motion_cone_of_a_centred_push():
    from pichs_drake.scene.model import Obstacle

    o = Obstacle(name="b", shape="box", pose=(0, 0, 0), size=(0.6, 0.4), mass=10.0)
    patch = mech.friction_patch(o, 0.4)
    G = motion_cone(patch, np.array([[-0.3, 0.0]]), np.array([[1.0, 0.0]]), 0.0)  # frictionless contact
    np.testing.assert_allclose(G[:, 0], [1.0, 0.0, 0.0], atol=1e-9)  # pure forward translation
    G = motion_cone(patch, np.array([[-0.3, 0.0]]), np.array([[1.0, 0.0]]), 0.5)
    assert G[0, 0] > 0 and G[0, 1] > 0 and G[1, 0] == pytest.approx(-G[1, 1])  # mirror-symmetric edges
    assert G[2, 0] * G[1, 0] < 0  # tilting the push left turns the box right (point pushed behind the centre)


def test_tracks_a_straight_reference_with_one_robot():
    s = tuning.box_scene((0.6, 0.4), robots=1)
    r = tuning.closed_loop(s, tuning.line(1.2))
    assert r.max_position_error_m < 0.03 and r.position_error_m[-1] < 0.01 and r.heading_error_deg.max() < 1.0
    assert r.poses[-1, 0] > 3.15  # it really went 1.2 m


def test_recovers_after_a_kick_with_two_robots():
    s = tuning.box_scene((0.6, 1.0), robots=2)
    r = tuning.closed_loop(s, tuning.line(1.2), kick_at_s=2.0, kick=(0.0, 0.6, 0.9))
    after = slice(19, 30)  # 2.0 s to 3.0 s
    assert r.position_error_m[after].max() > 0.015 and r.heading_error_deg[after].max() > 2.0  # knocked off
    assert r.position_error_m[-1] < 0.025 and r.heading_error_deg[-1] < 0.5  # and it came back
    # both robots are pressing on their face (within 1 cm of touching), and along the face no
    # farther from their contact points than the slip the controller tolerates (+1 cm)
    fin = r.final_scene
    p = np.array(fin.obstacle("b").pose)
    c, sn = math.cos(p[2]), math.sin(p[2])
    for name, (pB, nB) in tuning.contacts(s).items():
        target = p[:2] + np.array([c * pB[0] - sn * pB[1], sn * pB[0] + c * pB[1]]) - 0.18 * np.array([c, sn])
        d = np.array(fin.robot(name).pose[:2]) - target
        assert abs(d @ [c, sn]) < 0.01 and abs(d @ [-sn, c]) < PushMpcConfig().slip_deadband_m + 0.01


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_tracks_a_curved_reference(sign):
    """A 1.5 m arc of radius 2.5 m, left and right. Two robots steer the box by pushing
    unequally (position within 4 cm, heading within 1.5 degrees, measured 2.6 cm / 0.5 deg); one
    robot can only steer by turning the box and pushing it forward, so it trades heading for path
    (position within 5 cm, measured 3.3 cm, heading 13 deg)."""
    two = tuning.box_scene((0.6, 1.0), robots=2)
    r = tuning.closed_loop(two, tuning.arc(sign))
    assert r.max_position_error_m < 0.04 and r.heading_error_deg.max() < 1.5
    assert sign * r.poses[-1, 2] > 0.55  # it really turned (0.6 rad on the arc)
    one = tuning.box_scene((0.6, 0.4), robots=1)
    r = tuning.closed_loop(one, tuning.arc(sign))
    assert r.max_position_error_m < 0.05 and r.position_error_m[-1] < 0.03 and r.heading_error_deg.max() < 15.0


def test_closed_form_prediction_equals_the_recursion():
    """The constant-twist preview's closed form (used in every rollout) against the general
    horizon recursion, on random poses, references (turning ones included) and generators."""
    from pichs_drake.control.push_mpc import PushController, PushMpcConfig

    c = PushController(tuning.box_scene((0.6, 1.0), robots=2), PushMpcConfig())
    rng = np.random.default_rng(7)
    for _ in range(50):
        G = rng.normal(size=(3, 4))
        x = rng.normal(size=3) * [1.0, 1.0, 3.0]
        ref = np.concatenate([rng.normal(size=3) * [1.0, 1.0, 3.0], rng.normal(size=3) * [0.3, 0.3, 0.5]])
        for a, b in zip(c._prediction_const(x, ref, G), c._prediction_loop(x, ref, G)):
            np.testing.assert_allclose(a, b, atol=1e-12)


def test_compiled_qp_is_the_dense_qp_of_its_definition():
    """kernels.mpc_qp (which sums S'QS only over the later block's rows) against the QP written out
    with dense numpy from its definition: Hm = 2 S'QS + 2 blockdiag(G'RG) + 1e-6 I,
    gv = 2 S'Qf - 2 (G'R nu_k)_k, the contact points' velocity rows at every step and the bounds;
    random predictions from the recursion, 1 to 3 contacts."""
    from pichs_drake.control.push_mpc import PushController, PushMpcConfig
    from pichs_drake.scene import kernels as kn

    cfg = PushMpcConfig()
    c = PushController(tuning.box_scene((0.6, 1.0), robots=2), cfg)
    H = cfg.horizon
    Q = np.tile([cfg.q_position, cfg.q_position, cfg.q_heading], H)
    R = np.asarray(cfg.r_twist, float)
    rng = np.random.default_rng(11)
    for _ in range(60):
        k = int(rng.integers(1, 4))
        G, P = rng.normal(size=(3, 2 * k)), 0.3 * rng.normal(size=(k, 2))
        n = H * G.shape[1]
        x = rng.normal(size=3)
        ref = np.concatenate([rng.normal(size=3), 0.3 * rng.normal(size=3)])
        S, f, nu = c._prediction_loop(x, ref, G)
        Hm, gv, Ac, up, lo = kn.mpc_qp(S, f, nu, G, P, c._qw, c._rw, float(cfg.max_speed_mps))
        blk = np.kron(np.eye(H), G.T @ np.diag(R) @ G)
        np.testing.assert_allclose(Hm, 2 * S.T @ np.diag(Q) @ S + 2 * blk + 1e-6 * np.eye(n), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(gv, 2 * S.T @ (Q * f) - 2 * np.concatenate([G.T @ (R * nu[3 * j:3 * j + 3])
                                                                               for j in range(H)]), atol=1e-9)
        rows = np.vstack([np.vstack([G[0] - p[1] * G[2], G[1] + p[0] * G[2]]) for p in P])  # (2k, m)
        np.testing.assert_array_equal(Ac, np.kron(np.eye(H), rows))
        assert np.all(up[:n] == np.inf) and np.all(lo[:n] == 0.0)
        assert np.all(up[n:] == cfg.max_speed_mps) and np.all(lo[n:] == -cfg.max_speed_mps)
