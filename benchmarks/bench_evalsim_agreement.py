"""Benchmark: do fast rollouts agree with fine ones?

    python benchmarks/bench_evalsim_agreement.py [--scenes 20] [--fine-step 0.002] [--step 0.01]

Candidates: for generated nominal scenes (15 obstacles), up to 3 frontier gaps each and the best
2 intents (modes/) for the gap's first movable obstacle. Each candidate is rolled out with the
rollout settings (10 ms step, only the bodies near the push simulated) and with a fine step (2 ms)
on the full scene. Agreement: the
same success, the final gap width within 5 cm, the pushed obstacle's final pose within 5 cm and
5 degrees. Unreachable candidates (no simulation) are skipped.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from pichs_drake.apps.generate import generate
from pichs_drake.evalsim import EvalSim, EvalSimConfig
from pichs_drake.evalsim.candidates import frontier_candidates


ROOT = Path(__file__).resolve().parent.parent


def _source_hash(fine_step: float) -> str:
    """What the fine rollouts depend on: the package's source, the models and the fine step."""
    h = hashlib.sha1(repr(fine_step).encode())
    for f in sorted([*(ROOT / "pichs_drake").rglob("*.py"), *(ROOT / "models").rglob("*.urdf")]):
        h.update(f.read_bytes())
    return h.hexdigest()


def _load_cache(path: str | None, fine_step: float) -> tuple[dict, str]:
    key = _source_hash(fine_step)
    if path and Path(path).exists():
        data = json.loads(Path(path).read_text())
        if data.get("key") == key:
            return data["rollouts"], key
    return {}, key


def _save_cache(path: str | None, key: str, rollouts: dict) -> None:
    if path:
        Path(path).write_text(json.dumps({"key": key, "rollouts": rollouts}))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--fine-step", type=float, default=0.002)
    ap.add_argument("--step", type=float, default=EvalSimConfig().time_step_s, help="the rollouts' step [s]")
    ap.add_argument("--max-candidates", type=int, default=100)
    ap.add_argument("--verbose", action="store_true", help="print every candidate that disagrees")
    ap.add_argument("--json", default=None, help="write every candidate's figures here")
    ap.add_argument("--fine-cache", default=None,
                    help="keep the fine rollouts' outcomes in this JSON file and reuse them while the package's "
                         "source, the models and the fine step are unchanged (comparing several --step values)")
    a = ap.parse_args()
    cache, cache_key = _load_cache(a.fine_cache, a.fine_step)
    n = agree = same_success = 0
    rows = []
    gap_err, pos_err, yaw_err, fast_ms, fine_ms = [], [], [], [], []
    for seed in range(a.scenes):
        s = generate("nominal", seed, obstacles=15)
        fast, fine = EvalSim(s, EvalSimConfig(time_step_s=a.step)), EvalSim(s, EvalSimConfig(time_step_s=a.fine_step, near_m=0.0))
        for name, other, it, mode, robots in frontier_candidates(s, 3, 2):
            r1 = fast.rollout(name, it.twist_W, mode, robots, (name, other))
            if not r1.simulated:
                continue
            key = f"{s.name}/{name}/{it.label}"
            if key not in cache:
                r2 = fine.rollout(name, it.twist_W, mode, robots, (name, other))
                cache[key] = {"success": r2.success, "reason": r2.reason, "time_s": r2.time_s,
                              "gap_width_after": r2.gap_width_after, "pose": list(r2.final_poses[name]),
                              "wall_ms": r2.wall_ms}
                _save_cache(a.fine_cache, cache_key, cache)
            r2 = SimpleNamespace(**cache[key])
            p1, p2 = np.array(r1.final_poses[name]), np.array(r2.pose)
            ge = abs(r1.gap_width_after - r2.gap_width_after)
            pe = float(np.hypot(*(p1[:2] - p2[:2])))
            ye = abs(math.degrees((p1[2] - p2[2] + math.pi) % (2 * math.pi) - math.pi))
            ok = r1.success == r2.success and ge <= 0.05 and pe <= 0.05 and ye <= 5.0
            rows.append({"scene": s.name, "obstacle": name, "intent": it.label, "agree": bool(ok),
                         "fast": [r1.success, r1.reason, round(r1.time_s, 2)], "fine": [r2.success, r2.reason, round(r2.time_s, 2)],
                         "gap_diff_m": ge, "pos_diff_m": pe, "yaw_diff_deg": ye})
            if a.verbose and not ok:
                print(f"  {s.name} {name} {it.label}: fast {r1.success} '{r1.reason}' {r1.time_s:.2f} s | fine {r2.success} "
                      f"'{r2.reason}' {r2.time_s:.2f} s | gap {ge:.3f} pos {pe:.3f} yaw {ye:.1f}", flush=True)
            n += 1
            agree += ok
            same_success += r1.success == r2.success
            gap_err.append(ge)
            pos_err.append(pe)
            yaw_err.append(ye)
            fast_ms.append(r1.wall_ms)
            fine_ms.append(r2.wall_ms)
            if n >= a.max_candidates:
                break
        if n >= a.max_candidates:
            break
    print(f"{n} simulated candidates: {agree} agree ({100 * agree / max(n, 1):.0f} %), same verdict {same_success}")
    print(f"  final gap |diff|: median {np.median(gap_err):.3f} m, p90 {np.percentile(gap_err, 90):.3f} m")
    print(f"  pushed obstacle: position |diff| median {np.median(pos_err):.3f} m, p90 {np.percentile(pos_err, 90):.3f} m;"
          f" heading median {np.median(yaw_err):.1f} deg, p90 {np.percentile(yaw_err, 90):.1f} deg")
    print(f"  wall per rollout: fast median {np.median(fast_ms):.0f} ms, fine median {np.median(fine_ms):.0f} ms")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
