"""What a shorter stall window would change: every rollout of a planning-only search recorded with
the stop rules of a reference window, then replayed with shorter ones.

    python benchmarks/stall_window.py --suite density8x8 --obstacles 45 --seeds 0-1 --max-sims 250 \
        [--reference 1.5] [--records F.jsonl] [--from-records]

Each rollout's pushed-obstacle positions at every check (PushMonitor's history, every 50 ms) and its
verdict are recorded while the search plans with `stall_window_s = --reference` (workers 1, the
simulation cap instead of a clock, so the record does not depend on the machine). A window of k
checks would have stopped a push at the first check i >= k where the obstacle moved under
stall_move_m since check i - k. Printed per window: the control periods the recorded rollouts would
no longer simulate, and how many pushes that did not stall under the reference would have been cut
(and how many of those were successes, whose widening then ends where the cut falls). Data:
docs/data/stall_window_d368a71.txt.
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace

import numpy as np

WINDOWS_S = (0.5, 0.6, 0.75, 1.0, 1.25)


def record(suite: str, obstacles: int | None, seeds: range, max_sims: int, reference_s: float) -> list[dict]:
    """The monitor history and verdict of every push the searches roll out."""
    from pichs_drake.apps.controllers import ControllerSet
    from pichs_drake.apps.generate import generate
    from pichs_drake.evalsim import rules
    from pichs_drake.search.pichs import Pichs

    rows: list[dict] = []
    check = rules.PushMonitor.check

    def recorded(self, poses):
        out = check(self, poses)
        if out[0]:
            rows.append({"reason": out[2], "success": out[1], "h": np.round(self.history, 5).tolist()})
        return out

    rules.PushMonitor.check = recorded  # a measurement only: the rule itself is unchanged
    try:
        cs = ControllerSet.load()
        cfg = replace(cs.search, workers=1, max_sim_calls=max_sims, time_limit_s=1e4)
        ev = replace(cs.evalsim, stall_window_s=reference_s)
        for s in seeds:
            r = Pichs(generate(suite, s, obstacles=obstacles), cfg, eval_cfg=ev).plan()
            print(f"{suite} seed {s}: {r.status}, {r.sim_calls} rollouts", flush=True)
    finally:
        rules.PushMonitor.check = check
    return rows


def first_stall(h: np.ndarray, k: int, move_m: float) -> int | None:
    """The first check index at which a window of k checks calls the push stalled (PushMonitor's
    rule, `rules.stalled`), or None."""
    from pichs_drake.evalsim.rules import stalled

    return next((i for i in range(k, len(h)) if stalled(h[:i + 1], k, move_m)), None)


def report(rows: list[dict]) -> str:
    """Per window: the checks saved and the non-stalled pushes it would have cut (the check period
    and the distance of the shipped rules, search.yaml's evalsim)."""
    from pichs_drake.apps.controllers import ControllerSet

    ev = ControllerSet.load().evalsim
    chunk_s, move_m = ev.chunk_s, ev.stall_move_m
    total = sum(len(r["h"]) for r in rows)
    lines = [f"{len(rows)} pushes, {total} checks; by reason: "
             + ", ".join(f"{k} {v}" for k, v in sorted(_reasons(rows).items()))]
    for w in WINDOWS_S:
        k = max(1, int(round(w / chunk_s)))
        saved = cut = cut_ok = 0
        for r in rows:
            h = np.asarray(r["h"], float)
            i = first_stall(h, k, move_m)
            if i is not None and i < len(h) - 1:
                saved += len(h) - 1 - i
                if not r["reason"].startswith("stalled"):
                    cut += 1
                    cut_ok += bool(r["success"])
        lines.append(f"  window {w:.2f} s: {100 * saved / max(1, total):.0f} % fewer checks; {cut} pushes that did not "
                     f"stall would have been cut ({cut_ok} of them successes)")
    return "\n".join(lines)


def _reasons(rows: list[dict]) -> dict:
    out: dict = {}
    for r in rows:
        key = r["reason"].split(":")[0].split(" (")[0]
        out[key] = out.get(key, 0) + 1
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--suite", default="density8x8")
    ap.add_argument("--obstacles", type=int, default=None)
    ap.add_argument("--seeds", default="0-1", help="LO-HI")
    ap.add_argument("--max-sims", type=int, default=250, help="rollouts per search")
    ap.add_argument("--reference", type=float, default=1.5, help="the stall window [s] the rollouts are recorded with")
    ap.add_argument("--records", default=None, help="write (or with --from-records read) the records as JSON lines")
    ap.add_argument("--from-records", action="store_true", help="only replay the records of --records")
    a = ap.parse_args()
    if a.from_records:
        rows = [json.loads(line) for line in open(a.records)]
    else:
        lo, hi = (int(x) for x in a.seeds.split("-"))
        rows = record(a.suite, a.obstacles, range(lo, hi + 1), a.max_sims, a.reference)
        if a.records:
            with open(a.records, "w") as f:
                f.writelines(json.dumps(r) + "\n" for r in rows)
    print(report(rows))


if __name__ == "__main__":
    main()
