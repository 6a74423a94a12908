"""Fingerprint of the planner's behaviour, for "no behaviour change" checks across refactors.

    python benchmarks/plan_fingerprint.py -o fingerprint.json [--seeds 0 1 2] [--execute] [--hash-seed N]

Runs `pichs plan SCENE --no-execute --json` (the command-line contract, so the script works on any
commit) on models/scenarios/nominal.yaml and on generated nominal scenes, and writes every field of
the reports except wall-clock timings. Two commits behave the same when their files are equal
(`diff` them; poses are printed with full float precision). `--hash-seed N` runs the commands with
PYTHONHASHSEED=N: two files of one commit with different hash seeds must be equal too, else the
planner depends on the iteration order of a set of strings (which Python randomises per process).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TIMING = ("planning_time_s", "execution_time_s", "wall_time_s", "build_ms", "query_ms", "wall_ms", "solve_ms")


def _strip(obj):
    if isinstance(obj, dict):
        return {k: _strip(v) for k, v in obj.items() if k not in TIMING}
    if isinstance(obj, list):
        return [_strip(v) for v in obj]
    return obj


def pichs(*args: str, env: dict | None = None) -> None:
    # the CLI's main itself: the console script's entry point is the allocator's re-execution
    # (apps/allocator.py), which takes no arguments
    subprocess.run([sys.executable, "-c", "import sys; from pichs_drake.apps.cli import main; "
                    "sys.exit(main(sys.argv[1:]))", *args], check=False, cwd=ROOT,
                   stdout=subprocess.DEVNULL, env=env)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--execute", action="store_true", help="also execute the plans (the world's final poses)")
    ap.add_argument("--hash-seed", type=int, default=None, help="PYTHONHASHSEED of the commands (default: inherited)")
    a = ap.parse_args()
    env = None if a.hash_seed is None else dict(os.environ, PYTHONHASHSEED=str(a.hash_seed))
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        scenes = {"nominal.yaml": str(ROOT / "models/scenarios/nominal.yaml")}
        for s in a.seeds:
            f = str(Path(tmp) / f"nominal-{s:03d}.yaml")
            pichs("generate", "--suite", "nominal", "--seed", str(s), "-o", f, env=env)
            scenes[f"nominal-{s:03d}"] = f
        for name, f in scenes.items():
            j = str(Path(tmp) / "r.json")
            pichs("plan", f, *([] if a.execute else ["--no-execute"]), "--json", j, "--quiet", env=env)
            out[name] = _strip(json.loads(Path(j).read_text()))
            print(name, out[name]["status"], out[name]["sim_calls"], out[name]["pushes"], flush=True)
    Path(a.out).write_text(json.dumps(out, indent=1, sort_keys=True, default=repr) + "\n")


if __name__ == "__main__":
    main()
