"""Exact planar distances, checked against shapely on finely discretised shapes and by hand."""
import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle


def box(name, pose, size=(0.8, 0.5)):
    return Obstacle(name=name, shape="box", pose=pose, size=size)


def test_known_distances():
    a = geo.shape2d(box("a", (0.0, 0.0, 0.0)))
    b = geo.shape2d(box("b", (2.0, 0.0, 0.0)))
    d, pa, pb = geo.closest_points(a, b)
    assert d == pytest.approx(1.2)
    assert pa[0] == pytest.approx(0.4) and pb[0] == pytest.approx(1.6)
    c = geo.disk((0.0, 2.0), 0.5)
    assert geo.distance(a, c) == pytest.approx(2.0 - 0.25 - 0.5)
    # corner to corner: the box rotated 45 degrees points a corner at the other
    r = geo.shape2d(box("r", (3.0, 0.0, math.pi / 4), size=(1.0, 1.0)))
    assert geo.distance(a, r) == pytest.approx(3.0 - math.sqrt(0.5) - 0.4)
    # overlap is negative, touching is zero
    assert geo.distance(a, geo.shape2d(box("t", (0.8, 0.0, 0.0)))) == pytest.approx(0.0, abs=1e-12)
    assert geo.distance(a, geo.shape2d(box("o", (0.7, 0.0, 0.0)))) == pytest.approx(-0.1)
    assert geo.point_distance(a, (0.0, 0.0)) == pytest.approx(-0.25)


def test_against_shapely_random():
    rng = np.random.default_rng(0)
    for _ in range(300):
        shapes = []
        for _k in range(2):
            kind = rng.integers(3)
            pose = (rng.uniform(0, 3), rng.uniform(0, 3), rng.uniform(-3, 3))
            if kind == 0:
                o = box("b", pose, (rng.uniform(0.2, 1), rng.uniform(0.2, 1)))
            elif kind == 1:
                o = Obstacle(name="c", shape="cylinder", pose=pose, radius=rng.uniform(0.1, 0.5))
            else:
                ang = np.sort(rng.uniform(0, 2 * np.pi, 5))
                o = Obstacle(name="p", shape="polygon", pose=pose,
                             vertices=tuple((0.4 * math.cos(t), 0.4 * math.sin(t)) for t in ang))
                if not Polygon(o.vertices).convex_hull.equals(Polygon(o.vertices)):
                    continue
            shapes.append(geo.shape2d(o))
        if len(shapes) < 2:
            continue
        a, b = shapes
        fine = [geo.to_shapely(s, quad_segs=256) for s in (a, b)]
        d, pa, pb = geo.closest_points(a, b)
        ref = fine[0].distance(fine[1])
        if ref > 0:
            assert d == pytest.approx(ref, abs=2e-4)
            assert np.linalg.norm(pb - pa) == pytest.approx(d, abs=1e-9)
            assert fine[0].distance(Point(pa)) < 2e-4 and fine[1].distance(Point(pb)) < 2e-4
        else:
            assert d <= 1e-4


def test_wall_distances():
    s = geo.shape2d(box("a", (1.0, 2.0, 0.0)))
    np.testing.assert_allclose(geo.wall_distances(s, (8.0, 5.0)), [0.6, 1.75, 6.6, 2.75])


def test_overlap_is_found_for_degenerate_cores():
    """A zero-length edge (a repeated vertex) has no normal: its NaN axis made every overlap test
    pass. An edge of 1e-300 m has one (hypot does not underflow). Either shape placed through a box
    overlaps it by the box's half width along the box's own axes."""
    a = geo.shape2d(box("a", (0.0, 0.0, 0.0)))  # 0.8 x 0.5
    repeated = np.array([[-1.0, -0.1], [1.0, -0.1], [1.0, -0.1], [0.0, 0.1]])
    assert geo.sat_penetration(a.core_W, repeated) == pytest.approx(0.35)
    thin = geo.shape2d(box("t", (0.0, 0.0, 0.0), size=(2.0, 1e-300)))
    pen = geo.sat_penetration(a.core_W, thin.core_W)
    assert np.isfinite(pen) and pen == pytest.approx(0.25)
    assert geo.distance(a, thin) < 0
    point_like = np.array([[0.1, 0.0], [0.1, 0.0], [0.1, 0.0]])  # every edge zero: bounding boxes
    assert geo.sat_penetration(a.core_W, point_like) >= 0.0


def test_a_remembered_footprint_follows_the_obstacle():
    """footprint(o) is remembered per obstacle (pose and shape included): a box moved, turned or
    resized gets its own polygon, with the corners worked out by hand."""
    b = box("b", (1.0, 2.0, 0.0))
    first = geo.footprint(b)
    assert geo.footprint(b) is first  # the same obstacle: the polygon built once
    corners = np.array(sorted(set(first.exterior.coords)))
    assert corners == pytest.approx(np.array([(0.6, 1.75), (0.6, 2.25), (1.4, 1.75), (1.4, 2.25)]))
    moved = geo.footprint(b.with_pose((2.0, 2.0, 0.0)))
    assert moved.bounds == pytest.approx((1.6, 1.75, 2.4, 2.25))
    turned = geo.footprint(b.with_pose((1.0, 2.0, math.pi / 2)))
    assert turned.bounds == pytest.approx((0.75, 1.6, 1.25, 2.4))
    assert geo.footprint(box("b", (1.0, 2.0, 0.0), size=(0.4, 0.4))).area == pytest.approx(0.16)
    assert geo.footprint(b, pose=(2.0, 2.0, 0.0)).equals(moved)  # an explicit pose: the same shape
    listed = Obstacle(name="b", shape="box", pose=[1.0, 2.0, 0.0], size=np.array([0.8, 0.5]))
    assert listed == b and geo.footprint(listed) is first  # lists and arrays are held as tuples
    poly = Obstacle(name="p", shape="polygon", pose=(0.0, 0.0, 0.0), vertices=[[0, 0], [1, 0], [0, 1]])
    assert poly.vertices == ((0, 0), (1, 0), (0, 1)) and geo.footprint(poly).area == pytest.approx(0.5)
