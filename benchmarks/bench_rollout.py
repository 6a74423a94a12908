"""Benchmark: where the time of one EvalSim rollout goes.

    python benchmarks/bench_rollout.py [--seeds 0-9] [--dense] [--json FILE] [--md FILE --label TEXT]

Candidates (fixed, so two commits can be compared): on generated nominal scenes with 15
obstacles (seeds 0-9 by default) the first 3 frontier gaps' first movable obstacle and its best 2
intents (`evalsim.candidates.frontier_candidates`), and the same on the curated 30-obstacle scene
(models/scenarios/dense30.yaml, 5 gaps). Each candidate is rolled out once as the search rolls it
out (`Pichs.rollout_job`: EvalSim with the planner's settings and the search's second success
test, the face beyond the gap joining the start's) after one untimed warm-up rollout per scene
(diagram building and numba compilation are not rollout costs).

The time of a rollout is split by wrapping the package's functions from outside (nothing in the
package changes): Drake stepping (Simulator.AdvanceTo minus the Python systems called inside it),
the push controller and the reference (their periodic updates and outputs), the robots' drive
(if it is a Python system), the pose outputs (the plant state to poses), the checks between
chunks (monitor, guard, contact test), transit planning, and everything else (context restore,
mode vectors, verdict). Prints a table of medians per rollout (ms) and the median share of each
part; `--md` appends it to a markdown file with a label. The parts are timed by the wall clock, or
with `--clock cpu` by the rollout thread's CPU time (steady when the machine is shared; the shares
are then of the rollout's CPU time).
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ACC: dict[str, float] = defaultdict(float)
CLOCK = time.perf_counter  # --clock cpu: time.thread_time (the rollout's own CPU time: steady on a shared machine)
PARTS = ("drake_step", "controller", "drive", "pose_outputs", "checks", "transit", "other")


def _timed(key: str, fn):
    def wrapper(*a, **k):
        t0 = CLOCK()
        try:
            return fn(*a, **k)
        finally:
            ACC[key] += CLOCK() - t0
    wrapper.__name__ = getattr(fn, "__name__", key)
    return wrapper


def instrument() -> None:
    """Wrap the Python systems and the rollout's phases (before any diagram is built)."""
    from pichs_drake.control import push_mpc, reference
    from pichs_drake.evalsim import rollout
    from pichs_drake.world import systems

    push_mpc.PushController._update = _timed("controller", push_mpc.PushController._update)
    reference.TwistReference._calc = _timed("controller", reference.TwistReference._calc)
    for name in ("RobotDrive", "PlanarDrive"):
        cls = getattr(systems, name, None)
        if cls is not None and hasattr(cls, "_calc"):
            cls._calc = _timed("drive", cls._calc)
    for m in ("_calc_obstacles", "_calc_robots", "_calc_robot_v"):
        if hasattr(systems.PoseOutputs, m):
            setattr(systems.PoseOutputs, m, _timed("pose_outputs", getattr(systems.PoseOutputs, m)))
    real_sim = rollout.Simulator

    class TimedSimulator:
        def __init__(self, *a):
            self._s = real_sim(*a)

        def AdvanceTo(self, t):  # noqa: N802
            t0, s0 = CLOCK(), self._s.get_context().get_time()
            try:
                return self._s.AdvanceTo(t)
            finally:
                ACC["advance"] += CLOCK() - t0
                ACC["simulated_s"] += self._s.get_context().get_time() - s0

        def __getattr__(self, k):
            return getattr(self._s, k)

    rollout.Simulator = TimedSimulator
    live = [c for c in vars(rollout).values() if isinstance(c, type) and hasattr(c, "advance")][0]
    live.advance = _timed("advance_total", live.advance)
    rollout.EvalSim._transit = _timed("transit", rollout.EvalSim._transit)


def breakdown(wall_s: float) -> dict[str, float]:
    """The parts of one rollout [ms] from the accumulators (reset by the caller)."""
    inside = ACC["controller"] + ACC["drive"] + ACC["pose_outputs"]
    step = max(0.0, ACC["advance"] - inside)
    checks = max(0.0, ACC["advance_total"] - ACC["advance"])
    parts = {"drake_step": step, "controller": ACC["controller"], "drive": ACC["drive"],
             "pose_outputs": ACC["pose_outputs"], "checks": checks, "transit": ACC["transit"]}
    parts["other"] = max(0.0, wall_s - sum(parts.values()))
    return {k: 1e3 * v for k, v in parts.items()}


def candidates(seeds: list[int], dense: bool):
    from pichs_drake.apps.generate import generate
    from pichs_drake.config import SCENARIOS_DIR
    from pichs_drake.evalsim.candidates import frontier_candidates
    from pichs_drake.scene.format import load_scene

    def with_gaps(s, n_gaps):
        try:
            return frontier_candidates(s, n_gaps, 2, with_gap=True)
        except TypeError:  # an older commit: find each candidate's gap the same way
            from pichs_drake.wccg import WCCG
            gaps = WCCG(s).query(corridor=False).frontier_gaps[:n_gaps]
            out = []
            for c in frontier_candidates(s, n_gaps, 2):
                g = next(g for g in gaps if g.movable and g.movable[0] == c[0] and g.other(c[0]) == c[1])
                out.append((*c, g))
            return out

    out = []
    for seed in seeds:
        s = generate("nominal", seed, obstacles=15)
        out.append(("nominal", s, with_gaps(s, 3)))
    if dense:
        s = load_scene(SCENARIOS_DIR / "dense30.yaml")
        out.append(("dense30", s, with_gaps(s, 5)))
    return out


def parse_seeds(text: str) -> list[int]:
    """--seeds: a range "0-9" or a list "0,3,5"."""
    if "-" in text:
        lo, hi = (int(x) for x in text.split("-"))
        return list(range(lo, hi + 1))
    return [int(x) for x in text.split(",")]


def roll(planner, scene, c):
    """One candidate `c` (obstacle, other side, intent, mode, robots, gap) of `candidates` rolled out
    as the search rolls it out, with its passage test."""
    from pichs_drake.search.lookahead import far_side_samples

    name, other, it, mode, robots, g = c
    samples = far_side_samples(scene, g.beyond_side, planner.goal_width(scene))
    return planner.rollout_job(scene, name, it.twist_W, mode, robots, other, samples)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0-9", help="nominal seeds, e.g. 0-9 or 0,3,5")
    ap.add_argument("--dense", action="store_true", help="also the curated dense30 scene")
    ap.add_argument("--json", default=None, help="write every rollout's figures here")
    ap.add_argument("--md", default=None, help="append the table to this markdown file")
    ap.add_argument("--label", default="", help="the table's heading in --md")
    ap.add_argument("--set", nargs="*", default=[], help="controller settings, key=value (as pichs plan --set), "
                    "e.g. search.evalsim.time_step_s=0.0125")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time the parts by the wall clock or by the rollout thread's CPU time")
    a = ap.parse_args()
    global CLOCK
    if a.clock == "cpu":
        CLOCK = time.thread_time
    seeds = parse_seeds(a.seeds)
    instrument()
    from pichs_drake.search.pichs import Pichs

    kw = {}
    if a.set:  # (a commit before --set takes the shipped set)
        from pichs_drake.apps.controllers import ControllerSet
        cs = ControllerSet.load().with_settings(a.set)
        kw = {"cfg": cs.search, "eval_cfg": cs.evalsim}
    rows = []
    for suite, scene, cands in candidates(seeds, a.dense):
        planner = Pichs(scene, **kw)

        if cands:  # warm-up: builds the reduced diagrams, compiles kernels
            roll(planner, scene, cands[0])
        for c in cands:
            name, it = c[0], c[2]
            ACC.clear()
            t0, c0, k0 = time.perf_counter(), time.process_time(), CLOCK()
            res = roll(planner, scene, c)
            wall, cpu, own = time.perf_counter() - t0, time.process_time() - c0, CLOCK() - k0
            if not res.simulated:
                continue
            rows.append({"suite": suite, "scene": scene.name, "obstacle": name, "intent": it.label,
                         "success": res.success, "reason": res.reason, "simulated_s": ACC["simulated_s"],
                         "wall_ms": 1e3 * wall, "cpu_ms": 1e3 * cpu, "timed_ms": 1e3 * own, **breakdown(own)})
        print(f"{scene.name}: {sum(r['scene'] == scene.name for r in rows)} rollouts", file=sys.stderr, flush=True)
    lines = ["| suite | rollouts | median wall [ms] | median CPU [ms] | " + " | ".join(PARTS) + " |",
             "|---|---|---|---|" + "---|" * len(PARTS)]
    for suite in dict.fromkeys(r["suite"] for r in rows):
        rs = [r for r in rows if r["suite"] == suite]
        med = statistics.median(r["wall_ms"] for r in rs)
        cells = []
        for p in PARTS:
            share = statistics.median(r[p] / r["timed_ms"] for r in rs)
            cells.append(f"{statistics.median(r[p] for r in rs):.0f} ({100 * share:.0f} %)")
        cpu = statistics.median(r["cpu_ms"] for r in rs)
        lines.append(f"| {suite} | {len(rs)} | {med:.0f} | {cpu:.0f} | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    print(table)
    sim = [r["simulated_s"] for r in rows]
    print(f"simulated time per rollout (push + settle): median {statistics.median(sim):.2f} s, "
          f"wall per simulated second: median {statistics.median(r['wall_ms'] / max(r['simulated_s'], 1e-9) for r in rows):.0f} ms")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    if a.md:
        with open(a.md, "a") as fh:
            fh.write(f"\n{a.label}\n\n{table}\n")


if __name__ == "__main__":
    main()
