import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/raster_ref.py and helpers
os.environ.setdefault("MPLBACKEND", "Agg")

SCENARIOS = ROOT / "models" / "scenarios"
TEST_SCENES = Path(__file__).resolve().parent / "scenes"  # small hand-made scenes of the tests


@pytest.fixture
def repo_root() -> Path:
    return ROOT


def base_scene_dict() -> dict:
    """A small valid scene as the YAML mapping, for tests to spoil one field at a time."""
    return {
        "name": "t",
        "workspace": {"size": [6.0, 4.0]},
        "vehicle": {"width": 1.0, "start": [0.6, 2.0], "goal": [5.4, 2.0]},
        "robots": [{"name": "r0", "radius": 0.18, "pose": [0.4, 0.4, 0.0]},
                   {"name": "r1", "radius": 0.18, "pose": [0.4, 3.6, 0.0]}],
        "obstacles": [
            {"name": "b0", "shape": "box", "size": [0.8, 0.5], "pose": [3.0, 2.0, 0.3], "mass": 8.0},
            {"name": "p0", "shape": "polygon", "vertices": [[-0.3, -0.2], [0.4, -0.2], [0.1, 0.3]],
             "pose": [4.5, 1.0, 0.0]},
            {"name": "c0", "shape": "cylinder", "radius": 0.25, "pose": [4.5, 3.2, 0.0], "movable": False},
        ],
    }


def wide_room_dict() -> dict:
    """base_scene_dict in an 8 x 4 m room, the vehicle from (0.6, 3.4) to (7.4, 2.0): room for pushes along x."""
    d = base_scene_dict()
    d["workspace"]["size"] = [8.0, 4.0]
    d["vehicle"]["goal"] = [7.4, 2.0]
    d["vehicle"]["start"] = [0.6, 3.4]
    return d


def slot_scene_dict(mass: float, robots_xy, box_x: float = 3.0) -> dict:
    """A fixed wall across x = 3 with a 1.2 m slot, a 0.5 x 1.0 box of `mass` in it at x = box_x,
    robots of radius 0.18 at `robots_xy` on the start side (6 x 4 m room, W = 1 m)."""
    d = base_scene_dict()
    d["workspace"]["size"] = [6.0, 4.0]
    d["vehicle"] = {"width": 1.0, "start": [0.6, 2.0], "goal": [5.4, 2.0]}
    d["obstacles"] = [
        {"name": "lo", "shape": "box", "size": [0.4, 1.4], "pose": [3.0, 0.7, 0.0], "movable": False},
        {"name": "hi", "shape": "box", "size": [0.4, 1.4], "pose": [3.0, 3.3, 0.0], "movable": False},
        {"name": "b", "shape": "box", "size": [0.5, 1.0], "pose": [box_x, 2.0, 0.0], "mass": mass}]
    d["robots"] = [{"name": f"r{i}", "radius": 0.18, "pose": [x, y, 0.0]} for i, (x, y) in enumerate(robots_xy)]
    return d


def slow_planner(scene, spin_s: float):
    """PICHS on `scene` whose every plan first keeps the CPU busy in Python for spin_s [s] (a long
    search, without its results), honouring its budget meanwhile (a cancelled plan returns
    budget_exhausted, "cancelled", at once), then plans as PICHS does."""
    import time

    from pichs_drake.search.pichs import Pichs
    from pichs_drake.search.plan import SearchResult

    class SlowPichs(Pichs):
        def plan(self, state=None, progress=None, budget=None, hint=None):
            budget, t0 = budget or self.budget(), time.perf_counter()
            while time.perf_counter() < t0 + spin_s:
                if budget.out_of_time():
                    return SearchResult("budget_exhausted", [], state or self.scene, time.perf_counter() - t0,
                                        0, 0, 0, reason="cancelled")
                sum(range(10_000))
            return super().plan(state, progress, budget, hint)

    return SlowPichs(scene)
