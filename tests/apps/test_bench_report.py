"""table.md's uncertainty and fairness parts: bootstrap intervals of medians, the paired per-scene
comparison of PICHS against each method, and the rules header."""
import math

import numpy as np
import pytest

from pichs_drake.apps.bench_report import bootstrap_median, paired, paired_md, rules_md, table_md


def test_bootstrap_interval_of_a_known_small_example():
    """[0, 10]: a resample's median is 0, 5 or 10 (1/4, 1/2, 1/4), so the 95 % interval is 0-10;
    one value or equal values: no spread; nothing: nan; non-finite values left out."""
    assert bootstrap_median([0.0, 10.0]) == (5.0, 0.0, 10.0)
    assert bootstrap_median([3.0]) == (3.0, 3.0, 3.0)
    assert bootstrap_median([2.0] * 7) == (2.0, 2.0, 2.0)
    assert all(math.isnan(x) for x in bootstrap_median([]))
    assert bootstrap_median([1.0, float("nan"), None, "", 3.0]) == bootstrap_median([1.0, 3.0])
    m, lo, hi = bootstrap_median([1, 2, 3, 4, 5])
    assert m == 3.0 and 1.0 <= lo < 3.0 < hi <= 5.0


def test_bootstrap_interval_contains_the_median_is_seeded_and_shrinks_with_data():
    rng = np.random.default_rng(7)
    small, large = rng.lognormal(0.0, 0.5, 20), rng.lognormal(0.0, 0.5, 2000)
    m1, lo1, hi1 = bootstrap_median(small)
    m2, lo2, hi2 = bootstrap_median(large)
    assert lo1 <= m1 <= hi1 and lo2 <= m2 <= hi2
    assert m1 == pytest.approx(float(np.median(small)))
    assert (hi2 - lo2) < 0.4 * (hi1 - lo1)  # 100 times the data: about a tenth of the width
    assert bootstrap_median(small) == (m1, lo1, hi1)  # deterministic (seeded)
    assert bootstrap_median(small, seed=1) != (m1, lo1, hi1)  # and the seed is what fixes it
    _, l99, h99 = bootstrap_median(small, level=0.99)
    assert l99 <= lo1 and h99 >= hi1


def test_bootstrap_interval_covers_the_true_median_about_95_percent_of_the_time():
    """300 samples of 41 from a lognormal (true median 1): the 95 % interval holds 1 in about 95 %
    of them (binomial spread: 0.90-0.99)."""
    rng = np.random.default_rng(3)
    hits = [lo <= 1.0 <= hi for _, lo, hi in (bootstrap_median(rng.lognormal(0.0, 0.5, 41), resamples=500, seed=i)
                                              for i in range(300))]
    assert 0.90 <= np.mean(hits) <= 0.99, np.mean(hits)


def _row(method, scene, ok, cost=None, mismatch=0.0):
    return {"method": method, "scene": scene, "obstacles": 6, "robots": 2, "mismatch": mismatch, "success": ok,
            "plan_cost": cost, "planning_time_s": 1.0, "execution_time_s": 1.0, "sim_calls": 1, "pushes": 1}


def test_paired_comparison_counts_a_hand_made_results_list():
    rows = [_row("pichs", "a", True, 5.0), _row("sl-push", "a", True, 6.0),  # cost win
            _row("pichs", "b", True, 4.0), _row("sl-push", "b", False),  # success win
            _row("pichs", "c", False), _row("sl-push", "c", True, 3.0),  # success loss
            _row("pichs", "d", True, 7.0),  # sl-push did not run d: not paired
            _row("pichs", "f", True, 5.0), _row("sl-push", "f", True, 5.0004),  # cost tie (within 1 ms)
            _row("pichs", "g", True, 9.0), _row("sl-push", "g", True, 2.0),  # cost loss
            _row("pichs", "h", False), _row("sl-push", "h", False),  # success tie
            _row("pichs", "a", False, mismatch=0.4), _row("sl-push", "a", True, 1.0, mismatch=0.4),  # another scene
            _row("pichs", "k", True, 1.0), _row("rec-namo", "k", True, None),  # no cost: no cost pair
            _row("pichs", "e", True, 1.0)]
    p = paired(rows, "pichs", "sl-push")
    assert p["scenes"] == 7
    assert p["success"] == (1, 4, 2)  # b | a, f, g, h | c, a at 0.4
    assert p["cost_scenes"] == 3 and p["cost"] == (1, 1, 1)  # a | f | g
    q = paired(rows, "pichs", "rec-namo")
    assert q == {"scenes": 1, "success": (0, 1, 0), "cost_scenes": 0, "cost": (0, 0, 0)}
    # the same from results.csv's strings
    csv_rows = [{k: ("" if v is None else str(v)) for k, v in r.items()} for r in rows]
    assert paired(csv_rows, "pichs", "sl-push") == p
    t = paired_md(rows)
    assert "| sl-push | 7 | 1 / 4 / 2 | 1 / 1 / 1 (3 scenes) |" in t
    assert "| rec-namo | 1 | 0 / 1 / 0 | - (0 scenes) |" in t
    assert paired_md([r for r in rows if r["method"] != "pichs"]) == ""


def test_rules_header_states_the_shared_rules_or_the_differences():
    rules = {"time_limit_s": 30.0, "max_sim_calls": 5000, "rollouts_per_round": 2, "rollout_workers": 2}
    rows = [{**_row(m, "a", True, 1.0), **rules} for m in ("pichs", "dfs-wccg", "rec-namo")]
    h = rules_md(rows)
    assert h.startswith("**Rules (the same for every method):**")
    assert "time limit 30 s" in h and "cap 5000 EvalSim rollouts" in h and "2 a round" in h and "2 processes" in h
    assert "success:" in h and "touching no obstacle or robot" in h
    rows[1] = {**rows[1], "max_sim_calls": 20}
    h = rules_md(rows)
    assert "DIFFER" in h and "dfs-wccg: time_limit_s 30, max_sim_calls 20" in h
    del rows[2]["time_limit_s"]
    assert "rec-namo: not recorded" in rules_md(rows)


def test_table_md_has_every_part_and_is_deterministic():
    rules = {"time_limit_s": 3.0, "max_sim_calls": 5000, "rollouts_per_round": 2, "rollout_workers": 2}
    rows = [{**_row("pichs", s, True, c), "clearing_time_s": ct, **rules}
            for s, c, ct in (("a", 5.0, 20.0), ("b", 7.0, 30.0), ("c", 6.0, 25.0))]
    rows += [{**_row("pichs-w1", "a", True, 4.0), "clearing_time_s": 21.0, **rules}]
    t = table_md(rows, "x")
    assert t.startswith("### x\n\n**Rules (the same for every method):**")
    assert "| pichs | 1.00 (1.00-1.00) | 25.0 (20.0-30.0) | 6.00 (5.00-7.00) | 3 | 3 |" in t
    assert "| pichs-w1 | 1 | 0 / 1 / 0 | 0 / 0 / 1 (1 scenes) |" in t
    assert t.index("Rules") < t.index("| method | success") < t.index("bootstrap") < t.index("paired") \
        < t.index("failures by cause")
    assert table_md(rows, "x") == t
