"""Clearing the way for a push (a plugged gap's chain, issue #22): when every push of a gap's
obstacles failed, push the movable neighbours they ran into off their way first.

In clutter a box beside a gap often has room to open it in some direction only once a neighbour
has gone: pushed straight, it meets that neighbour and the team cannot push the two along (it
stalls). For the gap's candidates that the look-ahead slides into a movable neighbour first
(`lookahead.first_blocker`), and that would open the gap with that neighbour gone
(`opening_distances` of `Scene.without` it), the neighbour becomes a `CorridorGap` of its own:
its route is the path the gap's obstacle would take (its centre, from where it stands to where
the gap opens), its intents turn about "off that path", and its push succeeds once it is off the
path by the vehicle's radius plus half the safety margin (the route test of `Pichs.opened_test`:
room for the obstacle, whose half-width is less than that, to pass). Its gap is the neighbour
with itself, so its width never decides (as a push off the vehicle's start or goal disk). The
child state then holds the same gap, now with room to open it.
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from pichs_drake.scene.model import Scene
from pichs_drake.search.corridor_gaps import CorridorGap
from pichs_drake.search.lookahead import first_blocker, moved_pose, opening_distances
from pichs_drake.wccg.graph import Bridge

REACH_M = 1.0  # [m] how far along an intent the look-ahead looks for the neighbour in the way


def chain_gaps(state: Scene, gap, intents: list[tuple[str, list]], width: float, samples: np.ndarray | None,
               max_n: int) -> list[CorridorGap]:
    """Up to `max_n` gaps of neighbours in the way of `gap`'s pushes: `intents` are (obstacle, its
    Intents for `gap`), lanes in order. For each translating intent whose obstacle meets a movable
    neighbour first within REACH_M and would open `gap` at `width` with that neighbour gone, the
    neighbour's CorridorGap (see the module's docstring), shortest opening first; each neighbour
    once."""
    found = []
    for name, its in intents:
        o = state.obstacle(name)
        for it in its:
            twist = np.asarray(it.twist_W, float)
            if math.hypot(twist[0], twist[1]) < 1e-9:
                continue
            b = first_blocker(state, name, twist, REACH_M)
            if b is None or b in gap.bridge.obstacles:
                continue
            d = opening_distances(state.without(b), name, gap, [twist], width, samples)[0]
            if math.isfinite(d):
                end = moved_pose(o.pose, twist, d)
                found.append((d, b, (tuple(map(float, o.pose[:2])), (float(end[0]), float(end[1])))))
    out, seen = [], set()
    for d, b, route in sorted(found, key=lambda f: f[0]):
        if b not in seen:
            seen.add(b)
            out.append(_gap_of(state, b, route))
    return out[:max_n]


def _gap_of(state: Scene, name: str, route) -> CorridorGap:
    """The CorridorGap of obstacle `name` off the straight `route`: away from its nearest point
    (to the route's left when the obstacle's centre is on it)."""
    p = np.asarray(state.obstacle(name).pose[:2], float)
    line = shapely.LineString(route)
    foot = np.asarray(line.interpolate(line.project(shapely.Point(p))).coords[0])
    a = p - foot
    if np.linalg.norm(a) < 1e-6:
        t = np.asarray(route[1], float) - np.asarray(route[0], float)
        a = np.array([-t[1], t[0]])
    a = a / np.linalg.norm(a)
    pt = tuple(map(float, p))
    br = Bridge(between=(name, name), obstacles=(name, name), width=0.0, points=(pt, pt), movable=(name,))
    return CorridorGap(bridge=br, start_side=pt, beyond_side=None, beyond_face=None,
                       away=(float(a[0]), float(a[1])), route=tuple(route))
