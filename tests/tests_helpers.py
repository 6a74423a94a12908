"""Independent shapely footprints for tests (written from the dataclasses, not the package)."""
import numpy as np
import shapely
from shapely.geometry import Point


def footprint(o, quad_segs=64):
    x, y, th = o.pose
    if o.shape == "cylinder":
        return Point(x, y).buffer(o.radius, quad_segs=quad_segs)
    if o.shape == "box":
        a, b = o.size[0] / 2, o.size[1] / 2
        pts = [(-a, -b), (a, -b), (a, b), (-a, b)]
    else:
        pts = o.vertices
    c, s = np.cos(th), np.sin(th)
    return shapely.Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in pts])
