"""Property test: on hundreds of small valid rooms of varied shapes (tests/rooms.py: walls in pieces
with doorways, corridors, slots, fixed pillars, open rooms; one to four movables of every shape),
the WCCG and the planner always answer: success, already_clear, infeasible or budget_exhausted,
never an exception, each answer true by an independent raster (tests/raster_ref.py):

* success: the predicted end state has a W-clear corridor;
* already_clear: the room has one;
* infeasible because "fixed obstacles or walls block every corridor": the room without its
  movable obstacles has none, even a little narrower than the planner's goal width.

The default run plans each room with a short budget (1 s, 2 simulations; `PICHS_ROOMS` rooms,
default 250); the slow mode (`pytest -m slow`, `PICHS_ROOMS` default 1000) gives each 10 s and
20 simulations and executes a sample of the successful plans in the world."""
import collections
import os

import pytest
import raster_ref
import rooms

from pichs_drake.apps.cli import main
from pichs_drake.scene.format import save_scene
from pichs_drake.search.pichs import Pichs, SearchConfig
from pichs_drake.wccg.graph import WCCG

STATUSES = ("success", "already_clear", "infeasible", "budget_exhausted")
SLACK_M = 0.02  # the raster is accurate to about one 1 cm cell: checked at W -+ this


def _wrong(s, r) -> str | None:
    """Why the planner's answer `r` on room `s` is not true by the raster, or None."""
    W = s.vehicle.width
    if r.status not in STATUSES:
        return f"status {r.status!r}"
    if r.status == "success" and not raster_ref.connected(r.state, W - SLACK_M):
        return "success, but the predicted end state has no corridor"
    if r.status == "already_clear" and not raster_ref.connected(s, W - SLACK_M):
        return "already_clear, but the room has no corridor"
    if r.status == "infeasible" and r.reason.startswith("fixed obstacles") and \
            raster_ref.connected(s.fixed_only(), W + 0.04 + 2 * SLACK_M):
        return "infeasible by the fixed obstacles, but without the movable ones there is a corridor"
    return None


def _run(n: int, cfg: SearchConfig) -> tuple[collections.Counter, list, list]:
    counts, bad, good = collections.Counter(), [], []
    for seed in range(n):
        s = rooms.random_room(seed)
        q = WCCG(s).query()
        W = s.vehicle.width
        if q.connected and not raster_ref.connected(s, W - SLACK_M) or \
                not q.connected and raster_ref.connected(s, W + SLACK_M):
            bad.append((s.name, "the WCCG and the raster disagree"))
        try:
            r = Pichs(s, cfg).plan()
        except Exception as e:  # the property: never
            bad.append((s.name, f"{type(e).__name__}: {e}"))
            continue
        why = _wrong(s, r)
        if why:
            bad.append((s.name, why))
        counts[r.status] += 1
        if r.status == "success":
            good.append((s, r))
    return counts, bad, good


def test_every_room_gets_a_true_answer():
    n = int(os.environ.get("PICHS_ROOMS", 250))
    counts, bad, _ = _run(n, SearchConfig(time_limit_s=1.0, max_sim_calls=2, workers=1, rollouts_per_round=1))
    assert not bad, bad[:10]
    assert sum(counts.values()) == n
    # the rooms are varied enough that every answer occurs
    assert all(counts[st] >= n // 20 for st in STATUSES), counts


def test_rooms_through_the_command_line(tmp_path, capsys):
    """Some rooms through `pichs plan --no-execute`: exit 0 or 3 (never 1, an internal error)."""
    for seed in range(0, 250, 25):
        f = tmp_path / f"room{seed}.yaml"
        save_scene(rooms.random_room(seed), f)
        code = main(["plan", str(f), "--no-execute", "--quiet", "--time-limit", "1"])
        err = capsys.readouterr().err
        assert code in (0, 3) and "internal error" not in err, (seed, err)


@pytest.mark.slow
def test_every_room_gets_a_true_answer_long():
    from pichs_drake.apps.plan import RunOptions, run_plan

    n = int(os.environ.get("PICHS_ROOMS", 1000))
    counts, bad, good = _run(n, SearchConfig(time_limit_s=10.0, max_sim_calls=20))
    assert not bad, bad[:10]
    for s, _ in good[:10]:  # executed in the world: the measured poses have the corridor too
        rep = run_plan(s, RunOptions(time_limit_s=10.0))
        if rep["status"] == "success":
            assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width - SLACK_M)
        else:
            assert rep["status"] in ("execution_failed", "budget_exhausted", "infeasible"), rep["status"]
