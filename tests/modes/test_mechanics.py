"""Floor friction of a sliding obstacle against analytic values, and the limit surface."""
import math

import numpy as np
import pytest

from pichs_drake.modes import mechanics as mech
from pichs_drake.scene.model import Obstacle

MU, G = 0.4, 9.81


def box(a, b, mass=10.0):
    return Obstacle(name="b", shape="box", pose=(0.0, 0.0, 0.0), size=(a, b), mass=mass)


@pytest.mark.parametrize("o", [box(1.0, 1.0), box(0.8, 0.5, 7.0),
                               Obstacle(name="c", shape="cylinder", pose=(0, 0, 0), radius=0.3, mass=12.0),
                               Obstacle(name="p", shape="polygon", pose=(0, 0, 0), mass=9.0,
                                        vertices=((-0.3, -0.2), (0.4, -0.2), (0.1, 0.3)))])
@pytest.mark.parametrize("angle", [0.0, 1.0, -2.5])
def test_translation_gives_mu_m_g_against_the_motion(o, angle):
    p = mech.friction_patch(o, MU, G)
    v = np.array([0.3 * math.cos(angle), 0.3 * math.sin(angle), 0.0])
    w = mech.friction_wrench_B(p, v)
    np.testing.assert_allclose(w[:2], -MU * o.mass * G * v[:2] / 0.3, rtol=1e-9)
    # the torque about the origin is that of the force at the footprint's centroid
    c = p.centroid_B
    assert w[2] == pytest.approx(c[0] * w[1] - c[1] * w[0], abs=1e-9)


def test_rotation_of_a_square_about_its_centre():
    a = 0.8
    p = mech.friction_patch(box(a, a), MU, G)
    tau = mech.friction_wrench_B(p, np.array([0.0, 0.0, 1.0]))[2]
    assert -tau == pytest.approx(MU * 10.0 * G * a * 0.3826, rel=3e-3)
    assert np.abs(mech.friction_wrench_B(p, np.array([0.0, 0.0, 1.0]))[:2]).max() < 1e-9


def test_rotation_of_a_disk_about_its_centre():
    R = 0.35
    o = Obstacle(name="c", shape="cylinder", pose=(0, 0, 0), radius=R, mass=10.0)
    tau = mech.friction_wrench_B(mech.friction_patch(o, MU, G), np.array([0.0, 0.0, -2.0]))[2]
    assert tau == pytest.approx(2.0 / 3.0 * MU * 10.0 * G * R, rel=3e-3)


def test_friction_never_exceeds_the_limit_and_does_negative_work():
    p = mech.friction_patch(box(0.8, 0.5), MU, G)
    rng = np.random.default_rng(0)
    V = rng.normal(size=(200, 3)) * [0.3, 0.3, 0.8]
    W = mech.friction_wrench_B(p, V)
    assert np.all(np.hypot(W[:, 0], W[:, 1]) <= p.f_max_N + 1e-9)
    assert np.all((W * V).sum(1) < 0)  # dissipative


def test_limit_surface_round_trip_and_axes():
    p = mech.friction_patch(box(0.8, 0.5), MU, G)
    for v in ([0.3, 0.0, 0.0], [0.1, -0.2, 0.4], [0.0, 0.0, 1.0]):
        v = np.array(v)
        w = mech.limit_surface_wrench_B(p, v)
        back = mech.limit_surface_twist_B(p, -w, speed=math.hypot(v[0], v[1]) if v[0] or v[1] else 1.0)
        np.testing.assert_allclose(back, v, atol=1e-9)
    # pure translation: the ellipsoid gives mu m g; pure rotation: tau_max, which the exact integral matches
    w = mech.limit_surface_wrench_B(p, np.array([0.3, 0.0, 0.0]))
    assert w[0] == pytest.approx(-p.f_max_N)
    tau_exact = mech.friction_wrench_B(p, np.array([0.0, 0.0, 1.0]))[2]
    assert mech.limit_surface_wrench_B(p, np.array([0.0, 0.0, 1.0]))[2] == pytest.approx(tau_exact, rel=1e-9)


def test_frames():
    th = 0.7
    v_W = np.array([0.3, 0.1, 0.2])
    v_B = mech.twist_to_body(v_W, th)
    assert np.linalg.norm(v_B[:2]) == pytest.approx(np.linalg.norm(v_W[:2]))
    w = mech.wrench_to_world(np.array([1.0, 0.0, 0.5]), th)
    np.testing.assert_allclose(w, [math.cos(th), math.sin(th), 0.5])
