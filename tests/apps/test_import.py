"""`pichs import svg` and `pichs import map`: a small file of each to the expected scene (which
round-trips through the scenario format), and malformed ones refused with exit 2 in one line,
nothing written."""
import math
import random
from pathlib import Path

import numpy as np
import pytest

from pichs_drake.apps.cli import main
from pichs_drake.apps.import_map import MapOptions, import_map, read_image
from pichs_drake.apps.import_svg import import_svg
from pichs_drake.errors import InputFileError
from pichs_drake.scene.convex import convex_pieces, grid_rectangles
from pichs_drake.scene.format import load_scene

DATA = Path(__file__).resolve().parent / "data"


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _shapes(scene) -> dict:
    return {o.name: (o.shape, tuple(round(v, 6) for v in o.pose), o.size, o.radius, o.vertices, o.mass, o.movable)
            for o in scene.obstacles}


# --------------------------------------------------------------------------------------------- svg


def test_svg_floor_plan_to_the_expected_scene(tmp_path, capsys):
    """tests/apps/data/small_plan.svg, drawn in millimetres with y down, a room rectangle inside a
    larger viewBox: walls (a group's class), an L-shaped path (two boxes), a thick line (a box), a
    grey rect without class (fixed), a movable rect turned by 30 degrees in the drawing (-30 in the
    scene, y up: a box at 60 degrees with its sides swapped), a tan circle (movable), a polygon;
    robots, start and goal circles, masses and limits from data- attributes."""
    out = tmp_path / "plan.yaml"
    assert main(["import", "svg", str(DATA / "small_plan.svg"), "-o", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out} (small_plan: 10 obstacles, 4 movable, 2 robots, W = 0.8 m)"
    s = load_scene(out)
    assert s.workspace.size == (6.0, 4.0)
    assert s.vehicle.width == 0.8 and s.vehicle.start == (1.0, 2.0) and s.vehicle.goal == (5.0, 2.0)
    assert s.vehicle.goal_radius == 0.25
    assert [(r.name, r.pose, r.radius, r.max_force) for r in s.robots] == [
        ("r0", (1.5, 0.5, 0.0), 0.18, 60.0), ("r1", (1.5, 3.5, 0.0), 0.18, 80.0)]
    assert _shapes(s) == {
        "wall_n": ("box", (3.0, 3.25, 0.0), (0.2, 1.5), None, None, 50.0, False),
        "wall_s": ("box", (3.0, 0.75, 0.0), (0.2, 1.5), None, None, 50.0, False),
        "ell-1": ("box", (5.35, 2.85, 0.0), (0.3, 0.7), None, None, 50.0, False),
        "ell-2": ("box", (5.0, 3.35, 0.0), (1.0, 0.3), None, None, 50.0, False),
        "rail": ("box", (5.0, 0.4, 0.0), (1.0, 0.1), None, None, 50.0, False),
        "pillar": ("box", (0.95, 3.55, 0.0), (0.3, 0.3), None, None, 10.0, False),
        "door": ("box", (3.0, 2.0, 0.0), (0.6, 0.9), None, None, 6.0, True),
        "crate": ("box", (4.0, 2.0, round(math.pi / 3, 6)), (0.3, 0.4), None, None, 4.0, True),
        "drum": ("cylinder", (2.0, 1.0, 0.0), None, 0.25, None, 8.0, True),
        "wedge": ("polygon", (4.233333, 0.866667, 0.0), None, None,
                  ((-0.233333, 0.133333), (-0.033333, -0.266667), (0.266667, 0.133333)), 10.0, True)}
    # --scale and --width: the same drawing read at 2 mm per unit is twice as large
    big = tmp_path / "big.yaml"
    assert main(["import", "svg", str(DATA / "small_plan.svg"), "-o", str(big), "--scale", "0.002",
                 "--width", "1.0"]) == 0
    b = load_scene(big)
    assert b.workspace.size == (12.0, 8.0) and b.vehicle.width == 1.0 and b.obstacle("door").size == (1.2, 1.8)
    assert b.obstacle("door").pose == (6.0, 4.0, 0.0)


def test_overlapping_walls_are_merged_into_convex_pieces(tmp_path):
    """Two wall rectangles that cross at a corner (drawn overlapping, as floor plans are) and a
    relative path: one outline, cut into boxes that touch but do not overlap (the format's rule)."""
    f = tmp_path / "walls.svg"
    f.write_text('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 5 4">'
                 '<rect class="wall" id="a" x="1" y="0" width="0.2" height="3"/>'
                 '<rect class="wall" id="b" x="0.5" y="2.8" width="3" height="0.2"/>'
                 '<path class="wall" d="m 4 0 l 0.5 0 l 0 1 l -0.5 0 z"/>'
                 '<circle class="robot" cx="0.4" cy="0.4" r="0.18"/><circle class="start" cx="0.5" cy="2" r="0.3"/>'
                 '<circle class="goal" cx="4" cy="2" r="0.3"/></svg>')
    s = import_svg(f, _opt(scale=1.0))
    fixed = [o for o in s.obstacles if not o.movable]
    assert len(fixed) == 3 + 1 and all(o.shape == "box" for o in fixed)  # the cross cut at its corner: 3 boxes
    import shapely

    from pichs_drake.scene import geometry as geo

    fps = [geo.footprint(o) for o in fixed]
    assert sum(p.area for p in fps) == pytest.approx(0.2 * 3 + 3 * 0.2 - 0.2 * 0.2 + 0.5)
    assert shapely.union_all(fps[:3]).area == pytest.approx(0.2 * 3 + 3 * 0.2 - 0.2 * 0.2)


def _opt(**kw):
    from pichs_drake.apps.import_svg import SvgOptions

    return SvgOptions(scale_m=kw.get("scale", 0.001))


SVG_OK = ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 6000 4000">{body}'
          '<circle class="robot" cx="500" cy="500" r="180"/><circle class="start" cx="1000" cy="2000" r="400"/>'
          '<circle class="goal" cx="5000" cy="2000" r="400"/></svg>')
BAD_SVG = [
    ("not xml", "<svg><rect></svg", "not valid SVG"),
    ("not svg", "<html/>", "not <svg>"),
    ("entity", '<!DOCTYPE svg [<!ENTITY a "b">]><svg/>', "entity declarations"),
    ("curve", SVG_OK.format(body='<path class="wall" d="M 0 0 C 10 10 20 20 30 0 z"/>'), "curve"),
    ("concave movable", SVG_OK.format(body='<polygon class="movable" points="3000,1000 3600,1000 3300,1200 3600,1400 3000,1400"/>'),
     "must be one convex outline"),
    ("ellipse", SVG_OK.format(body='<ellipse class="movable" cx="3000" cy="1000" rx="300" ry="100"/>'), "not a circle"),
    ("no start", '<svg viewBox="0 0 10 10"><circle class="robot" cx="5" cy="5" r="1"/></svg>', "no vehicle start"),
    ("no robot", SVG_OK.format(body="").replace('class="robot"', 'class="fixed"'), "no robot"),
    ("overlap", SVG_OK.format(body='<rect class="movable" x="800" y="1800" width="400" height="400"/>'), "overlaps"),
    ("outside", SVG_OK.format(body='<rect class="wall" x="5900" y="0" width="400" height="400"/>'), "leaves the workspace"),
    ("bad number", SVG_OK.format(body='<rect class="wall" x="abc" y="0" width="400" height="400"/>'), "not a finite"),
    ("bad transform", SVG_OK.format(body='<rect class="wall" x="0" y="0" width="4" height="4" transform="spin(3)"/>'),
     "transform"),
    ("bad mass", SVG_OK.format(body='<rect class="movable" data-mass="heavy" x="3000" y="0" width="400" height="400"/>'),
     "data-mass"),
    ("no area", SVG_OK.format(body='<polygon class="wall" points="3000,0 3100,0 3200,0"/>'), "no area"),
]


@pytest.mark.parametrize("case,text,message", BAD_SVG, ids=[c[0] for c in BAD_SVG])
def test_a_malformed_svg_is_refused_in_one_line(tmp_path, capsys, case, text, message):
    f = tmp_path / "bad.svg"
    f.write_text(text)
    out = tmp_path / "out.yaml"
    assert main(["import", "svg", str(f), "-o", str(out)]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"error: {f}") and message in line, line
    assert not out.exists()


def test_mutated_svgs_are_imported_or_refused_never_crash(tmp_path, capsys):
    """300 seeded mutations of the small plan (characters, attributes, numbers, elements dropped or
    doubled): exit 0 or 2, always one line on failure, never a traceback."""
    text = (DATA / "small_plan.svg").read_text()
    rng = random.Random(7)
    counts = {}
    for i in range(300):
        t = _mutate(rng, text)
        f = tmp_path / f"m{i}.svg"
        f.write_text(t, errors="surrogateescape")
        rc = main(["import", "svg", str(f), "-o", str(tmp_path / f"m{i}.yaml")])
        std = capsys.readouterr()
        assert rc in (0, 2), (i, rc, std.err)
        if rc:
            assert len(std.err.strip().splitlines()) == 1 and std.err.startswith("error:"), (i, std.err)
        counts[rc] = counts.get(rc, 0) + 1
    assert counts.get(0, 0) >= 20 and counts.get(2, 0) >= 100


def _mutate(rng: random.Random, text: str) -> str:
    op = rng.randrange(6)
    if op == 0:  # a character replaced
        i = rng.randrange(len(text))
        return text[:i] + rng.choice('<>"=/ -.e0123456789zZMmLlHhVvCx#') + text[i + 1:]
    if op == 1:  # a number replaced by a wild one
        import re

        nums = list(re.finditer(r"-?\d+(\.\d+)?", text))
        m = rng.choice(nums)
        return text[:m.start()] + rng.choice(["0", "-1", "1e309", "nan", "1e-9", "99999999", ""]) + text[m.end():]
    lines = text.splitlines(keepends=True)
    i = rng.randrange(len(lines))
    if op == 2:  # a line dropped
        return "".join(lines[:i] + lines[i + 1:])
    if op == 3:  # a line doubled
        return "".join(lines[:i + 1] + lines[i:])
    if op == 4:  # an attribute's value emptied
        import re

        attrs = list(re.finditer(r'="[^"]*"', text))
        m = rng.choice(attrs)
        return text[:m.start()] + '=""' + text[m.end():]
    return text[: rng.randrange(len(text))]  # cut short


# --------------------------------------------------------------------------------------------- map


def _write_map(tmp_path: Path, img: np.ndarray, kind: str = "P5", meta: str | None = None) -> Path:
    h, w = img.shape
    if kind == "P5":
        (tmp_path / "m.pgm").write_bytes(b"P5\n# test map\n%d %d\n255\n" % (w, h) + img.astype(np.uint8).tobytes())
        image = "m.pgm"
    elif kind == "P2":
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in img)
        (tmp_path / "m.pgm").write_text(f"P2\n{w} {h}\n255\n{body}\n")
        image = "m.pgm"
    else:
        import matplotlib.image as mpimg

        mpimg.imsave(tmp_path / "m.png", img.astype(np.uint8), cmap="gray", vmin=0, vmax=255)
        image = "m.png"
    f = tmp_path / "map.yaml"
    f.write_text(meta or f"image: {image}\nresolution: 0.1\norigin: [-2.0, 1.0, 0.0]\nnegate: 0\n"
                         "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return f


def _map_image() -> np.ndarray:
    """A 4 x 3 m map at 10 cm (40 x 30 pixels, row 0 at the top): a border wall one cell thick, a
    wall at x = 2.0-2.2 with a doorway at y = 1.0-2.0, the door box seen by the mapper in it, and
    an unknown patch (grey 205)."""
    img = np.full((30, 40), 254)
    img[0, :] = img[-1, :] = 0
    img[:, 0] = img[:, -1] = 0
    img[:, 20:22] = 0
    img[10:20, 20:22] = 254  # the doorway: rows 10-19 are y 2.0 down to 1.0
    img[11:19, 19:23] = 0  # the door as the mapper saw it (x 1.9-2.3, y 1.1-1.9)
    img[3:5, 30:33] = 205  # unknown: y 2.5-2.7, x 3.0-3.3
    return img


@pytest.mark.parametrize("kind", ["P5", "P2", "png"])
def test_map_to_the_expected_scene(tmp_path, capsys, kind):
    """The blocked cells (occupied and unknown) merged into few boxes at the expected places, the
    cells under the movable door freed, the extras and the command line's robot moved from the map
    frame (origin (-2, 1)) to the scene's."""
    f = _write_map(tmp_path, _map_image(), kind)
    extras = tmp_path / "extras.yaml"
    extras.write_text("name: two rooms\n"
                      "vehicle: {width: 0.6, start: [-1.0, 2.5], goal: [1.2, 2.5]}\n"
                      "obstacles:\n  - {name: door, shape: box, size: [0.4, 0.8], pose: [0.1, 2.5, 0.0], mass: 5.0}\n")
    out = tmp_path / "scene.yaml"
    assert main(["import", "map", str(f), "--extras", str(extras), "--robot", "-1.5", "1.5", "-o", str(out)]) == 0
    s = load_scene(out)
    assert s.name == "two rooms" and s.workspace.size == pytest.approx((4.0, 3.0))
    assert s.vehicle.start == pytest.approx((1.0, 1.5)) and s.vehicle.goal == pytest.approx((3.2, 1.5))
    assert [(r.name, r.pose) for r in s.robots] == [("r0", pytest.approx((0.5, 0.5, 0.0)))]
    assert s.obstacle("door").pose == pytest.approx((2.1, 1.5, 0.0)) and s.obstacle("door").movable
    import shapely

    from pichs_drake.scene import geometry as geo

    boxes = [geo.footprint(o) for o in s.obstacles if not o.movable]
    expected = shapely.union_all([shapely.box(0, 0, 4, 3).difference(shapely.box(0.1, 0.1, 3.9, 2.9)),
                                  shapely.box(2.0, 2.0, 2.2, 2.9), shapely.box(2.0, 0.1, 2.2, 1.0),
                                  shapely.box(3.0, 2.5, 3.3, 2.7)])
    assert all(o.shape == "box" and o.pose[2] == 0.0 for o in s.obstacles if not o.movable)
    assert len(boxes) <= 8 and sum(b.area for b in boxes) == pytest.approx(expected.area)  # they do not overlap
    assert shapely.union_all(boxes).symmetric_difference(expected).area < 1e-9
    # the same map without the door in the extras: its cells stay a fixed box in the doorway
    bare = import_map(f, MapOptions(width_m=0.6, start=(-1.0, 2.5), goal=(1.2, 2.5), robots=[(-1.5, 1.5)]))
    assert not any(o.movable for o in bare.obstacles)
    door_cells = shapely.box(1.9, 1.1, 2.3, 1.9)
    assert shapely.union_all([geo.footprint(o) for o in bare.obstacles]).symmetric_difference(
        shapely.union_all([expected, door_cells])).area < 1e-9


BAD_META = [
    ("resolution", "image: m.pgm\nresolution: -1\n", "resolution"),
    ("yaw", "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0.5]\n", "yaw"),
    ("field", "image: m.pgm\nresolution: 0.1\nfloor: 2\n", "unknown field"),
    ("no image", "image: missing.pgm\nresolution: 0.1\n", "no such file"),
    ("thresholds", "image: m.pgm\nresolution: 0.1\nfree_thresh: 0.9\noccupied_thresh: 0.5\n", "free_thresh"),
    ("raw mode", "image: m.pgm\nresolution: 0.1\nmode: raw\n", "mode"),
    ("huge", "image: m.pgm\nresolution: 5.0\n", "more than the format's"),
    ("not a map", "- 1\n- 2\n", "expected a mapping"),
]


@pytest.mark.parametrize("case,meta,message", BAD_META, ids=[c[0] for c in BAD_META])
def test_a_malformed_map_is_refused_in_one_line(tmp_path, capsys, case, meta, message):
    f = _write_map(tmp_path, _map_image(), "P5", meta)
    out = tmp_path / "out.yaml"
    assert main(["import", "map", str(f), "--width", "0.6", "--start", "-1", "2.5", "--goal", "1.2", "2.5",
                 "--robot", "-1.5", "1.5", "-o", str(out)]) == 2
    line = _one_error_line(capsys)
    assert line.startswith("error: ") and message in line, line
    assert not out.exists()


def test_bad_images_and_extras_are_refused_in_one_line(tmp_path, capsys):
    f = _write_map(tmp_path, _map_image())
    out = tmp_path / "out.yaml"
    base = ["import", "map", str(f), "-o", str(out)]
    good = ["--width", "0.6", "--start", "-1", "2.5", "--goal", "1.2", "2.5", "--robot", "-1.5", "1.5"]
    cases = [
        (b"P5\n40 30\n255\n" + b"\0" * 10, good, "ends early"),
        (b"P5\n40 x\n255\n", good, "width, height and maxval"),
        (b"GIF89a", good, "not a PGM"),
        (b"\x89PNG\r\n\x1a\n broken", good, "PNG"),
    ]
    for data, opts, message in cases:
        (tmp_path / "m.pgm").write_bytes(data)
        assert main(base + opts) == 2
        assert message in _one_error_line(capsys)
    _write_map(tmp_path, _map_image())
    assert main(base + ["--robot", "-1.5", "1.5"]) == 2
    assert "no vehicle" in _one_error_line(capsys)
    assert main(base + ["--width", "0.6", "--start", "-1", "2.5", "--goal", "1.2", "2.5"]) == 2
    assert "no robots" in _one_error_line(capsys)
    assert main(base + ["--width", "0.6", "--start", "-1.85", "2.5", "--goal", "1.2", "2.5", "--robot", "-1.5", "1.5"]) == 2
    assert "start" in _one_error_line(capsys)  # its disk overlaps the border wall
    extras = tmp_path / "x.yaml"
    extras.write_text("vehicle: {width: 0.6, start: [-1.0, 2.5], goal: [1.2, 2.5]}\nrobots: oops\n")
    assert main(base + ["--extras", str(extras)]) == 2
    assert "robots" in _one_error_line(capsys)
    assert main(base + good + ["--width", "nan"]) == 2
    assert not out.exists()


# --------------------------------------------------------------------------------------------- pieces


def test_convex_pieces_and_grid_rectangles():
    """An L is two rectangles; a square ring is cut through its hole into boxes; a notched pentagon
    into convex parts; the union is the outline each time. Grid rectangles cover exactly the True
    cells without overlap."""
    import shapely

    from pichs_drake.scene.convex import is_convex

    L = shapely.Polygon([(0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (0, 3)])
    ring = shapely.box(0, 0, 4, 4).difference(shapely.box(1, 1, 3, 3))
    notch = shapely.Polygon([(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)])
    for poly, n in ((L, 2), (ring, None), (notch, 2)):
        pieces = convex_pieces(poly)
        assert all(is_convex(p) for p in pieces)
        assert shapely.union_all(pieces).symmetric_difference(poly).area < 1e-9
        assert sum(p.area for p in pieces) == pytest.approx(poly.area)
        if n is not None:
            assert len(pieces) == n
    rng = np.random.default_rng(0)
    for _ in range(20):
        g = rng.random((12, 15)) < 0.4
        cover = np.zeros(g.shape, int)
        for r0, c0, r1, c1 in grid_rectangles(g):
            cover[r0:r1, c0:c1] += 1
        assert (cover == g).all()


def test_read_image_reads_16_bit_pgm(tmp_path):
    img = np.array([[0, 65535], [32768, 1000]], dtype=">u2")
    (tmp_path / "m.pgm").write_bytes(b"P5 2 2 65535\n" + img.tobytes())
    np.testing.assert_allclose(read_image(tmp_path / "m.pgm"), img.astype(float) / 65535)
    with pytest.raises(InputFileError):
        read_image(tmp_path / "missing.pgm")


# --------------------------------------------------------------------------------------------- the office


def test_office_yaml_is_what_the_importer_makes_of_the_floor_plan(tmp_path, repo_root):
    """models/scenarios/office.yaml is `pichs import svg models/floorplans/office.svg` exactly."""
    out = tmp_path / "office.yaml"
    assert main(["import", "svg", str(repo_root / "models/floorplans/office.svg"), "-o", str(out)]) == 0
    assert load_scene(out) == load_scene(repo_root / "models/scenarios/office.yaml")


def test_pichs_plan_office_succeeds(tmp_path, repo_root, capsys):
    """Two offices off a corridor, a box in each doorway, walls in pieces: `pichs plan` plans and
    executes it (the world's 5 ms step), the vehicle reaches its goal without touching anything,
    both doors are out of their doorways and the measured end state has the corridor by the
    independent raster (the start had none)."""
    import json

    import raster_ref

    f = repo_root / "models/scenarios/office.yaml"
    out = tmp_path / "office.json"
    assert main(["plan", str(f), "--quiet", "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["status"] == "success" and rep["vehicle_reached_goal"] and not rep["vehicle_touched"]
    s = load_scene(f)
    end = s.with_poses(rep["final_poses"])
    for door in ("door_a", "door_b"):
        assert math.dist(end.obstacle(door).pose[:2], s.obstacle(door).pose[:2]) > 0.5
    assert not raster_ref.connected(s, s.vehicle.width) and raster_ref.connected(end, s.vehicle.width)
