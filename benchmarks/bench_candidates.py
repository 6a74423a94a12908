"""What a gap's candidates cost (Pichs._candidates), measured by alternating calls in one process.

    python benchmarks/bench_candidates.py [--nominal 10] [--dense30 5] [--old-escape OLD/escape.py]

For the first 4 frontier gaps of each start state (nominal seeds 0..n-1, dense30 seeds 0..m-1) and
each movable obstacle beside them, `_candidates` with only the modes its order needs solved (the
planner's) and with every intent's mode solved (the reference, modes_per_obstacle 99), called in
turn, twice, without a ModeTable (every mode a fresh solve). With `--old-escape` (escape.py of an
older commit, e.g. from `git show a407503:pichs_drake/search/escape.py > OLD.py`) also
escape_distance of that file and of the package, in turn, on every movable obstacle and 7
directions. Alternating the two versions in one process makes the ratio robust to the machine's
drift; the absolute times are not.
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import time


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--nominal", type=int, default=10, help="nominal seeds 0..N-1")
    ap.add_argument("--dense30", type=int, default=5, help="dense30 seeds 0..N-1")
    ap.add_argument("--old-escape", default=None, help="an older escape.py to compare escape_distance with")
    a = ap.parse_args()

    from pichs_drake.apps.generate import generate
    from pichs_drake.search import escape as new
    from pichs_drake.search.lookahead import far_side_samples
    from pichs_drake.search.pichs import Pichs, SearchConfig
    from pichs_drake.wccg import WCCG

    old = None
    if a.old_escape:
        spec = importlib.util.spec_from_file_location("old_escape", a.old_escape)
        old = importlib.util.module_from_spec(spec)
        sys.modules["old_escape"] = old
        spec.loader.exec_module(old)
    T = {"esc_old": 0.0, "esc_new": 0.0, "cand_all": 0.0, "cand_lazy": 0.0}
    N = {"esc": 0, "cand": 0}
    for suite, seeds in (("nominal", range(a.nominal)), ("dense30", range(a.dense30))):
        for seed in seeds:
            s = generate(suite, seed)
            if old is not None:
                for rep in range(2):
                    for o in (o for o in s.obstacles if o.movable):
                        for k in range(7):
                            u = (math.cos(2 * math.pi * k / 7), math.sin(2 * math.pi * k / 7))
                            new.passage_geometry.cache_clear()
                            pair = ((old, "esc_old"), (new, "esc_new"))
                            for mod, key in pair if (k + rep) % 2 else pair[::-1]:
                                t0 = time.perf_counter()
                                mod.escape_distance(s, o.name, u, 1.1, 6.0, 0.43)
                                T[key] += time.perf_counter() - t0
                            N["esc"] += 1
            lazy = Pichs(s, SearchConfig(mode_table=False))
            full = Pichs(s, SearchConfig(mode_table=False, modes_per_obstacle=99))
            for g in WCCG(s, lazy.goal_width(s)).query(corridor=False).frontier_gaps[:4]:
                samples = far_side_samples(s, g.beyond_side, lazy.goal_width(s))
                for name in g.movable:
                    for rep in range(2):
                        pair = ((lazy, "cand_lazy"), (full, "cand_all"))
                        for pl, key in pair if rep else pair[::-1]:
                            new.passage_geometry.cache_clear()
                            t0 = time.perf_counter()
                            pl._candidates(s, name, g, samples)
                            T[key] += time.perf_counter() - t0
                        N["cand"] += 1
    print(N, {k: round(v, 3) for k, v in T.items()})
    if N["esc"]:
        print("escape_distance: %.2f ms -> %.2f ms a call (%.2fx)"
              % (1e3 * T["esc_old"] / N["esc"], 1e3 * T["esc_new"] / N["esc"], T["esc_old"] / T["esc_new"]))
    print("a gap's candidates, every mode -> the modes the order needs: %.1f ms -> %.1f ms a call (%.2fx)"
          % (1e3 * T["cand_all"] / N["cand"], 1e3 * T["cand_lazy"] / N["cand"], T["cand_all"] / T["cand_lazy"]))


if __name__ == "__main__":
    main()
