"""Profile target: the nominal rollouts of bench_rollout.py (seeds 0-3: 3 gaps x 2 intents each)
rolled out N times after a warm-up, for a native and a Python profiler:

    perf record -F 499 -g .venv/bin/python benchmarks/profile_rollout.py 2
    py-spy record -r 200 -f raw -o F -- .venv/bin/python benchmarks/profile_rollout.py 2

(the figures of docs/data/profile_rollout_f53dd46.txt). Prints the CPU time per rollout.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_rollout as br


def main() -> None:
    from pichs_drake.search.pichs import Pichs

    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    jobs = [(Pichs(scene), scene, c) for _, scene, cands in br.candidates([0, 1, 2, 3], False) for c in cands]

    def run(job):
        return br.roll(*job)

    for job in jobs:  # warm-up: diagrams, kernels
        run(job)
    t0 = time.process_time()
    for _ in range(reps):
        for job in jobs:
            run(job)
    print(f"{len(jobs)} rollouts x {reps}: {1e3 * (time.process_time() - t0) / (len(jobs) * reps):.1f} ms CPU each")


if __name__ == "__main__":
    main()
