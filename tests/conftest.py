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


def slow_planner(scene, spin_s: float):
    """PICHS on `scene` whose every plan first keeps the CPU busy in Python for spin_s [s] (a long
    search, without its results), honouring its budget meanwhile (a cancelled plan returns
    budget_exhausted, "cancelled", at once), then plans as PICHS does."""
    import time

    from pichs_drake.search.pichs import Pichs
    from pichs_drake.search.plan import SearchResult

    class SlowPichs(Pichs):
        def plan(self, state=None, progress=None, budget=None):
            budget, t0 = budget or self.budget(), time.perf_counter()
            while time.perf_counter() < t0 + spin_s:
                if budget.out_of_time():
                    return SearchResult("budget_exhausted", [], state or self.scene, time.perf_counter() - t0,
                                        0, 0, 0, reason="cancelled")
                sum(range(10_000))
            return super().plan(state, progress, budget)

    return SlowPichs(scene)
