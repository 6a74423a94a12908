"""The WCCG against an independent raster reference, shapely distances and hand-made cases."""
import dataclasses
import json

import numpy as np
import pytest
import raster_ref
import shapely
from conftest import SCENARIOS, base_scene_dict
from shapely.geometry import LineString
from tests_helpers import footprint

from pichs_drake.apps.cli import main
from pichs_drake.apps.generate import generate
from pichs_drake.scene.format import load_scene, parse_scene
from pichs_drake.wccg.graph import WALL, WCCG
from pichs_drake.wccg.nx_view import build_graph

fine_footprint = footprint


def component_geometry(scene, name):
    """shapely geometry of a component ("a+b"), the wall, or one wall side ("wall:left")."""
    X, Y = scene.workspace.size
    sides = {"left": [(0, 0), (0, Y)], "bottom": [(0, 0), (X, 0)], "right": [(X, 0), (X, Y)], "top": [(0, Y), (X, Y)]}
    if name == WALL:
        return shapely.box(0, 0, X, Y).exterior
    if name.startswith(WALL + ":"):
        return LineString(sides[name.split(":")[1]])
    return shapely.union_all([fine_footprint(scene.obstacle(n)) for n in name.split("+")])


def corridor_clearance(scene, corridor, step=0.01):
    X, Y = scene.workspace.size
    line = LineString(corridor)
    pts = [line.interpolate(t) for t in np.arange(0, line.length + step, step)]
    obs = shapely.union_all([fine_footprint(o) for o in scene.obstacles]) if scene.obstacles else None
    worst = np.inf
    for p in pts:
        dw = min(p.x, p.y, X - p.x, Y - p.y)
        do = obs.distance(p) if obs is not None else np.inf
        worst = min(worst, dw, do)
    return worst


def scene_from(obstacles, size=(6.0, 4.0), width=1.0, start=(0.6, 2.0), goal=(5.4, 2.0), robots=None):
    d = base_scene_dict()
    d["workspace"]["size"] = list(size)
    d["vehicle"] = {"width": width, "start": list(start), "goal": list(goal)}
    d["obstacles"] = obstacles
    if robots is not None:
        d["robots"] = robots
    return parse_scene(d)


def generated_scenes():
    """300 generated scenes of 10 to 45 obstacles."""
    out = []
    for seed in range(100):
        out.append(generate("nominal", seed))
        out.append(generate("dense30", seed))
        out.append(generate("density8x8", seed, obstacles=(15, 30, 45)[seed % 3]))
    return out


@pytest.fixture(scope="module")
def scenes():
    return generated_scenes()


def test_connectivity_agrees_with_raster_on_300_scenes(scenes):
    assert len(scenes) >= 300 and {len(s.obstacles) for s in scenes} >= {10, 15, 30, 45}
    checked = disagreements = connected_seen = 0
    for s in scenes:
        d, _, _ = raster_ref.clearance(s)
        for W in (0.45, 0.7, s.vehicle.width):
            lo, hi = raster_ref.connected_at(s, W - 0.01, d), raster_ref.connected_at(s, W + 0.01, d)
            if lo != hi:
                continue  # the bottleneck is within 1 cm of W: too close for a 1 cm raster
            q = WCCG(s, W).query(corridor=False)
            checked += 1
            connected_seen += q.connected
            disagreements += q.connected != lo
    assert disagreements == 0
    assert checked > 800 and connected_seen > 100  # both answers were exercised


def test_corridors_keep_clearance(scenes):
    n = 0
    for s in scenes[::5]:
        for W in (0.45, 0.7):
            q = WCCG(s, W).query()
            if not q.connected:
                continue
            assert q.corridor[0] == tuple(s.vehicle.start) and q.corridor[-1] == tuple(s.vehicle.goal)
            assert corridor_clearance(s, q.corridor) >= W / 2 - 1e-3
            n += 1
            if n % 4 == 1:  # reasonably short: within 10 % of an independent raster geodesic (one that
                # may not use passages within 2 cm of W, which the corridor's safety margin may avoid)
                assert LineString(q.corridor).length <= 1.1 * raster_ref.geodesic_length(s, W + 0.02) + 0.05
    assert n > 20


def test_gap_widths_equal_shapely_distances(scenes):
    n = 0
    for s in scenes[::3]:
        q = WCCG(s).query(corridor=False)
        assert not q.connected  # generated scenes are blocked at their own W
        assert q.frontier_gaps, s.name  # and something blocks the start's face
        for g in q.frontier_gaps:
            # generated obstacles never touch, so components are single obstacles; a passage to the
            # wall is measured to the wall side it faces ("wall:left", ...)
            assert all("+" not in c for c in g.between)
            ga, gb_ = (component_geometry(s, c) for c in g.bridge.obstacles)
            assert g.width == pytest.approx(ga.distance(gb_), abs=1e-3)
            if WALL not in g.between:
                assert g.width == pytest.approx(component_geometry(s, g.between[0]).distance(
                    component_geometry(s, g.between[1])), abs=1e-3)
            assert g.width < s.vehicle.width
            assert np.linalg.norm(np.subtract(*g.bridge.points)) == pytest.approx(g.width, abs=1e-9)
            n += 1
    assert n > 100


def test_removing_a_gap_obstacle_enlarges_the_start_region(scenes):
    # The raster is taken 2 cm narrower than W: a 1 cm raster cannot see the thin wedges at the
    # corners of a lens, which the exact graph may reach through.
    checked = 0
    for s in scenes[:60:2]:
        q = WCCG(s).query(corridor=False)
        W = s.vehicle.width - 0.02
        base = raster_ref.start_area(s, W)
        for g in q.frontier_gaps[:2]:
            for name in g.movable:
                smaller = dataclasses.replace(s, obstacles=tuple(o for o in s.obstacles if o.name != name))
                assert raster_ref.start_area(smaller, W) > base + 1e-3, (s.name, name)
                checked += 1
    assert checked > 30


def test_incremental_update_equals_rebuild(scenes):
    rng = np.random.default_rng(1)
    for s in scenes[:40]:
        w = WCCG(s)
        w.query()
        for _ in range(3):
            moved = {}
            for i in rng.choice(len(s.obstacles), size=int(rng.integers(1, 4)), replace=False):
                o = w.scene.obstacles[i]
                moved[o.name] = (o.pose[0] + rng.uniform(-0.3, 0.3), o.pose[1] + rng.uniform(-0.3, 0.3),
                                 o.pose[2] + rng.uniform(-0.5, 0.5))
            w.update(moved)
            ref = WCCG(w.scene)
            np.testing.assert_array_equal(w._D < w.width, ref._D < ref.width)
            np.testing.assert_allclose(np.where(np.isfinite(ref._D), w._D, 0), np.where(np.isfinite(ref._D), ref._D, 0),
                                       atol=1e-12)
            np.testing.assert_allclose(w._DW, ref._DW, atol=1e-12)
            a, b = w.query(corridor=False), ref.query(corridor=False)
            assert a.connected == b.connected
            assert [(g.between, g.width) for g in a.frontier_gaps] == [(g.between, g.width) for g in b.frontier_gaps]


def _box(name, x, y, sx, sy, th=0.0, movable=True):
    return {"name": name, "shape": "box", "size": [sx, sy], "pose": [x, y, th], "movable": movable}


def test_wall_of_boxes():
    # Four 0.5 m boxes across x = 3 over y in [0.1, 0.6], [1.2, 1.7], [2.5, 3.0], [3.4, 3.9]:
    # slots of 0.1 (wall), 0.6, 0.8, 0.4 and 0.1 (wall) m.
    obs = [_box(f"b{i}", 3.0, y0 + 0.25, 0.4, 0.5) for i, y0 in enumerate([0.1, 1.2, 2.5, 3.4])]
    s = scene_from(obs)
    q = WCCG(s).query()
    assert not q.connected and q.corridor is None
    assert sorted(round(g.width, 6) for g in q.frontier_gaps) == [0.1, 0.1, 0.4, 0.6, 0.8]
    assert all(g.beyond_face is not None for g in q.frontier_gaps)  # each opens onto the goal's side
    assert WCCG(s, 0.75).query().connected  # a narrower vehicle passes through the 0.8 m slot
    assert not WCCG(s, 0.85).query().connected


def test_slot_between_fixed_pillars():
    for slot, expect in ((1.05, True), (0.95, False)):
        r = 0.3
        obs = [{"name": "p0", "shape": "cylinder", "radius": r, "pose": [3.0, 2.0 - slot / 2 - r, 0.0], "movable": False},
               {"name": "p1", "shape": "cylinder", "radius": r, "pose": [3.0, 2.0 + slot / 2 + r, 0.0], "movable": False},
               _box("lo", 3.0, 0.4, 0.3, 0.8, movable=False), _box("hi", 3.0, 3.6, 0.3, 0.8, movable=False)]
        s = scene_from(obs)
        q = WCCG(s).query()
        assert q.connected is expect
        if not expect:
            slot_gap = [g for g in q.frontier_gaps if set(g.between) == {"p0", "p1"}]
            assert len(slot_gap) == 1 and slot_gap[0].movable == () and slot_gap[0].width == pytest.approx(slot)


def test_touching_obstacles_and_the_wall_form_components():
    obs = [_box("a", 3.0, 0.5, 0.4, 1.0), _box("b", 3.0, 1.5, 0.4, 1.0),  # a touches the wall and b
           _box("c", 3.0, 2.6, 0.4, 1.0, th=0.0), _box("d", 3.4, 2.6, 0.4, 0.6)]  # c touches d
    s = scene_from(obs)
    w = WCCG(s)
    names = w.component_names()
    assert names[w.index["a"]] == WALL and names[w.index["b"]] == WALL
    assert names[w.index["c"]] == names[w.index["d"]] == "c+d"
    q = w.query()
    # the slot between b (part of the wall's component) and c+d is 0.1 m; c+d to the top wall 0.9 m
    passages = {tuple(sorted(g.bridge.obstacles)): g for g in q.frontier_gaps}
    assert passages[("b", "c")].width == pytest.approx(0.1)
    assert passages[("b", "c")].between == ("c+d", "wall") or passages[("b", "c")].between == ("wall", "c+d")
    assert passages[("c", "wall:top")].width == pytest.approx(0.9)
    G = build_graph(w)
    kinds = {d["kind"] for _, d in G.nodes(data=True)}
    assert kinds == {"centroid", "bridge"}
    assert {n for n, d in G.nodes(data=True) if d["kind"] == "centroid"} == {("c", "wall"), ("c", "c+d")}


def test_rotated_boxes_polygons_and_cylinders():
    obs = [_box("r", 2.5, 2.0, 1.6, 0.3, th=np.pi / 2 - 0.2),
           {"name": "p", "shape": "polygon", "vertices": [[-0.4, -0.3], [0.4, -0.3], [0.0, 0.5]], "pose": [3.6, 3.4, 0.4]},
           {"name": "c", "shape": "cylinder", "radius": 0.35, "pose": [3.6, 0.6, 0.0]}]
    s = scene_from(obs, size=(6.0, 4.0))
    for W in (0.3, 0.5, 0.7, 0.9, 1.1):
        d, _, _ = raster_ref.clearance(s)
        lo, hi = raster_ref.connected_at(s, W - 0.01, d), raster_ref.connected_at(s, W + 0.01, d)
        if lo == hi:
            assert WCCG(s, W).query(corridor=False).connected is lo


def test_graph_view_bridges_carry_exact_widths():
    s = load_scene(SCENARIOS / "nominal.yaml")
    w = WCCG(s)
    G = build_graph(w)
    bridges = [d for _, d in G.nodes(data=True) if d["kind"] == "bridge"]
    assert len(bridges) > 10
    for b in bridges:
        ga, gb_ = (component_geometry(s, c) for c in b["between"])
        assert b["width"] == pytest.approx(ga.distance(gb_), abs=1e-3)
        assert b["blocked"] == (b["width"] < w.width)
    for u, v, d in G.edges(data=True):
        if d["kind"] == "bridge-bridge":
            assert set(G.nodes[u]["faces"]) & set(G.nodes[v]["faces"])


def test_wccg_command_json_and_png(tmp_path, capsys):
    for name in ("nominal.yaml", "dense30.yaml", "hardware_5x6.yaml"):
        png = tmp_path / f"{name}.png"
        assert main(["wccg", str(SCENARIOS / name), "--json", "--png", str(png)]) == 0
        out = json.loads(capsys.readouterr().out)
        assert set(out) >= {"connected", "width", "corridor", "frontier_gaps", "build_ms", "query_ms"}
        assert out["connected"] is False and out["corridor"] is None and out["frontier_gaps"]
        for g in out["frontier_gaps"]:
            assert set(g) >= {"between", "width", "points", "movable"} and len(g["points"]) == 2
        assert png.stat().st_size > 20_000
    assert main(["wccg", str(SCENARIOS / "nominal.yaml"), "--width", "0.4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["connected"] is True and len(out["corridor"]) >= 2
    assert main(["wccg", str(SCENARIOS / "nominal.yaml"), "--width", "-1"]) == 2


def test_the_corridor_through_touching_wall_pieces_keeps_its_clearance():
    """The office after its doors were pushed open: its walls are boxes that touch, and the free
    polygon's triangles once met along edges split differently on each side; the triangle path
    found no way, and the corridor was the straight line from start to goal through a wall. Now
    the polyline keeps W/2 from every footprint (independent shapely check) and goes through the
    corridor of the floor (y above 3.7 m)."""
    from conftest import TEST_SCENES
    from shapely.geometry import LineString
    from tests_helpers import footprint

    from pichs_drake.scene.format import load_scene

    s = load_scene(TEST_SCENES / "office_cleared.yaml")
    q = WCCG(s).query(corridor=True)
    assert q.connected and q.corridor is not None
    line = LineString(q.corridor)
    assert min(footprint(o).distance(line) for o in s.obstacles) >= s.vehicle.radius - 1e-6
    assert max(p[1] for p in q.corridor) > 3.7
