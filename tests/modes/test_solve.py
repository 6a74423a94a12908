"""Pushing modes: balance of forces, exact sparse selection, the ModeTable, intents, the command."""
import json
import math

import numpy as np
import pytest
from conftest import SCENARIOS, base_scene_dict
from shapely.geometry import Point
from tests_helpers import footprint

from pichs_drake.apps.cli import main
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.intents import best_modes_for_gap, intents_for_gap
from pichs_drake.modes.solve import ModeConfig, solve_mode
from pichs_drake.modes.table import ModeTable
from pichs_drake.scene.format import load_scene, parse_scene, scene_to_dict
from pichs_drake.wccg.graph import WCCG


def scene_with(obstacles, robots=2, size=(6.0, 4.0)):
    d = base_scene_dict()
    d["workspace"]["size"] = list(size)
    d["vehicle"] = {"width": 1.0, "start": [0.6, 0.6], "goal": [size[0] - 0.6, 0.6]}
    d["obstacles"] = obstacles
    d["robots"] = d["robots"][:robots] + [{"name": f"r{i}", "radius": 0.18, "pose": [0.4 + 0.5 * i, 3.6, 0.0]}
                                         for i in range(2, robots)]
    return parse_scene(d)


def box(mass, theta=0.0, name="b", x=3.0, y=2.0, size=(0.6, 0.4)):
    return {"name": name, "shape": "box", "size": list(size), "pose": [x, y, theta], "mass": mass}


def test_centred_push_of_a_light_box_balances_exactly():
    s = scene_with([box(10.0, theta=0.4)], robots=1)
    o = s.obstacles[0]
    m = solve_mode(s, o, np.array([0.3, 0.0, 0.0]))
    assert m.feasible and m.J_F < 1e-6
    np.testing.assert_allclose(m.points_B, [[-0.3, 0.0]], atol=1e-12)  # the back face's centre
    q = mech.contact_wrench_B(m.points_B, m.forces_B).sum(0)
    np.testing.assert_allclose(q, -m.friction_B, atol=1e-6)  # the forces reproduce the friction wrench
    assert m.friction_B[0] == pytest.approx(-0.4 * 10.0 * 9.81)


def test_too_heavy_for_the_team_is_clearly_infeasible():
    s = scene_with([box(50.0)], robots=2)  # 0.4 * 50 * 9.81 = 196 N > 2 x 80 N
    m = solve_mode(s, s.obstacles[0], np.array([0.3, 0.0, 0.0]))
    assert not m.feasible
    assert m.J_F >= 0.4 * 50.0 * 9.81 - 2 * 80.0 - 1e-6  # at least the force the team lacks
    assert np.all(np.linalg.norm(m.forces_B, axis=1) <= 80.0 + 1e-6)


def test_chosen_contacts_are_usable_reachable_and_apart():
    s = load_scene(SCENARIOS / "nominal.yaml")
    rng = np.random.default_rng(3)
    for o in s.obstacles[:6]:
        a = rng.uniform(-math.pi, math.pi)
        v_B = np.array([0.3 * math.cos(a), 0.3 * math.sin(a), rng.uniform(-0.3, 0.3)])
        m = solve_mode(s, o, v_B)
        useful = ct.useful_mask(ct.Candidates(m.points_B, m.normals_B), v_B)
        assert useful.all()
        centres = ct.precontact_centres_W(o, ct.Candidates(m.points_B, m.normals_B), 0.18, 0.03)
        for c in centres:
            disk = Point(c).buffer(0.18)
            for q in s.obstacles:
                if q.name != o.name:
                    assert disk.distance(footprint(q)) > 0.0
        if len(centres) == 2:
            assert np.linalg.norm(centres[0] - centres[1]) >= 0.36


@pytest.mark.parametrize("robots", [2, 3])
def test_exact_selection_equals_enumeration(robots):
    rng = np.random.default_rng(robots)
    cfg = ModeConfig(solver_candidates=8)
    n = 0
    while n < 100:
        kind = rng.integers(3)
        mass = float(rng.uniform(5, 45))
        if kind == 0:
            ob = box(mass, theta=float(rng.uniform(-3, 3)), size=(float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.3, 0.8))))
        elif kind == 1:
            ob = {"name": "b", "shape": "cylinder", "radius": float(rng.uniform(0.15, 0.45)), "pose": [3.0, 2.0, 0.0],
                  "mass": mass}
        else:
            ob = {"name": "b", "shape": "polygon", "vertices": [[-0.35, -0.25], [0.4, -0.2], [0.1, 0.35]],
                  "pose": [3.0, 2.0, float(rng.uniform(-3, 3))], "mass": mass}
        s = scene_with([ob], robots=robots)
        a = rng.uniform(-math.pi, math.pi)
        v_B = np.array([0.3 * math.cos(a), 0.3 * math.sin(a), float(rng.uniform(-0.4, 0.4))])
        exact = solve_mode(s, s.obstacles[0], v_B, cfg)
        brute = solve_mode(s, s.obstacles[0], v_B, cfg, exact=False)
        scale = 0.4 * mass * 9.81
        assert exact.J_MF == pytest.approx(brute.J_MF, abs=1e-6 * scale), (n, ob, v_B)
        assert len(exact.contacts) <= robots
        n += 1


def test_mode_table_hits_are_close_to_fresh_and_never_unreachable(tmp_path):
    s = load_scene(SCENARIOS / "nominal.yaml")
    table = ModeTable()
    rng = np.random.default_rng(0)
    hits = 0
    for o in s.obstacles:
        for _ in range(3):
            a = rng.uniform(-math.pi, math.pi)
            v = np.array([0.3 * math.cos(a), 0.3 * math.sin(a), 0.0])
            table.get_or_solve(s, o, v)
            near = np.array([0.3 * math.cos(a + 0.06), 0.3 * math.sin(a + 0.06), 0.0])
            got = table.lookup(s, o, near)
            if got is None:
                continue
            hits += 1
            fresh = solve_mode(s, o, near)
            assert got.J_MF <= 1.05 * fresh.J_MF + 1e-6 * 0.4 * o.mass * 9.81 * 10
    assert hits >= 10
    # a box placed where a stored mode's robot would stand makes that entry unusable
    o = s.obstacle("o2")
    v = np.array([0.0, 0.3, 0.0])
    m = table.get_or_solve(s, o, v)
    c = ct.precontact_centres_W(o, ct.Candidates(m.points_B, m.normals_B), 0.18, 0.03)[0]
    blocker = {"name": "blk", "shape": "cylinder", "radius": 0.08, "pose": [float(c[0]), float(c[1]), 0.0]}
    d = scene_to_dict(s)
    d["obstacles"].append(blocker)
    s2 = parse_scene(d)  # (the blocker fits there: that is where a robot would have stood)
    assert table.lookup(s2, s2.obstacle("o2"), v) is None
    m2 = table.get_or_solve(s2, s2.obstacle("o2"), v)
    c2 = ct.precontact_centres_W(o, ct.Candidates(m2.points_B, m2.normals_B), 0.18, 0.03)
    assert np.all(np.linalg.norm(c2 - [c[0], c[1]], axis=1) > 0.18 + 0.08)
    # persistence: JSON round trip keeps every entry; size stays bounded
    path = tmp_path / "modes.json"
    table.save(path)
    back = ModeTable.load(path)
    assert len(back) == len(table) and back.to_json()["entries"] == table.to_json()["entries"]
    small = ModeTable(max_entries=3)
    for k in range(5):
        small.get_or_solve(s, s.obstacles[k], v)
    assert len(small) == 3 and small.hit_rate == 0.0


def test_intents_open_the_gap():
    s = load_scene(SCENARIOS / "nominal.yaml")
    q = WCCG(s).query(corridor=False)
    g = next(g for g in q.frontier_gaps if g.movable)
    name = g.movable[0]
    o = s.obstacle(name)
    its = intents_for_gap(s, o, g)
    i0 = g.bridge.obstacles.index(name)
    away = np.array(g.bridge.points[i0]) - np.array(g.bridge.points[1 - i0])
    assert len(its) == 9
    assert all(np.dot(it.twist_W[:2], away) > 0 for it in its if "60" not in it.label and "90" not in it.label)
    side = [it for it in its if "90" in it.label]  # slide along the gap: perpendicular to "away"
    assert len(side) == 2 and all(abs(np.dot(it.twist_W[:2], away)) < 1e-9 * np.linalg.norm(away) for it in side)
    best = best_modes_for_gap(s, o, g, table=ModeTable())
    assert 1 <= len(best) <= 3 and best[0][1].J_MF <= best[-1][1].J_MF


def test_modes_command(tmp_path, capsys):
    png = tmp_path / "m.png"
    f = str(SCENARIOS / "nominal.yaml")
    assert main(["modes", f, "--obstacle", "o2", "--twist", "0.3", "0", "0", "--json", "--png", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"obstacle", "twist_world", "twist_body", "friction_wrench", "J_F", "J_MF", "contacts",
                        "solve_ms"}
    assert out["friction_wrench"][0] == pytest.approx(-0.4 * 17.68 * 9.81, rel=1e-6)
    total = np.sum([c["force"] for c in out["contacts"]], axis=0)
    assert total[0] == pytest.approx(-out["friction_wrench"][0], abs=1e-4)  # the robots' forces balance it
    for c in out["contacts"]:
        assert set(c) == {"robot", "point", "normal", "force"} and c["robot"] in ("r0", "r1")
    assert png.stat().st_size > 20_000
    assert main(["modes", f, "--obstacle", "nope", "--twist", "0.3", "0", "0"]) == 2
    assert main(["modes", f, "--obstacle", "o2", "--twist", "0", "0", "0"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 2


def test_intent_sweep_of_a_free_box_is_feasible_all_round():
    from pichs_drake.control.tuning import box_scene
    from pichs_drake.modes.report import intent_sweep

    s = box_scene((0.6, 1.0), robots=2)
    rows = intent_sweep(s, "b", n=8)
    assert [round(r["angle_deg"]) for r in rows] == [0, 45, 90, 135, 180, 225, 270, 315]
    assert all(r["J_F"] is not None and r["J_F"] < 1e-6 for r in rows)  # two robots can push it any way


def test_equally_near_mode_table_entries_resolve_the_same_in_every_interpreter():
    """Of two entries equally near a twist, the table takes the one stored first, whatever the
    interpreter's string hashing: the entries of a key were a set of (key, n), iterated in the order
    of str hashes, which Python randomises per process (PYTHONHASHSEED), so the same `pichs plan`
    made other plans from one run to the next (density8x8-001 at 30 obstacles: 130 or 468 rollouts)."""
    import os
    import subprocess
    import sys
    code = ("from pichs_drake.modes.table import ModeTable, Entry\n"
            "import numpy as np\n"
            "t = ModeTable()\n"
            "for c in range(8):\n"
            "    t._add(('box|0.60x0.40|m70', t._next), Entry((0.3, 0.0, 0.0), (c,), 1.0, 2))\n"
            "k, e = t._nearest('box|0.60x0.40|m70', np.array([0.3, 0.0, 0.0]), 2)\n"
            "print(e.contacts[0])\n")
    chosen = set()
    for seed in range(6):
        env = dict(os.environ, PYTHONHASHSEED=str(seed))
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        chosen.add(out.stdout.strip())
    assert chosen == {"0"}  # the first stored, in all six
