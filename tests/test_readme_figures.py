"""The README's headline figures, recomputed from the data files in docs/data that it names.

Each claim is a phrase as the README prints it, with a placeholder {} for the figure, the data file
and how the figure follows from it (what the median is over is part of the claim: all runs or the
successes). A figure changed in the README without its data, or data replaced without the README,
fails here."""
import csv
import json
import re
import statistics
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "docs" / "data"


def rows(name, **where):
    with open(DATA / name, newline="") as f:
        out = list(csv.DictReader(f))
    return [r for r in out if all(r[k] == v for k, v in where.items())]


def ok(r):
    return r["success"] == "True"


def n_success(name, **where):
    return sum(ok(r) for r in rows(name, **where))


def n_runs(name, **where):
    return len(rows(name, **where))


def median(name, col, successes=False, **where):
    return statistics.median(float(r[col]) for r in rows(name, **where) if ok(r) or not successes)


def pct(name, **where):
    return 100.0 * n_success(name, **where) / n_runs(name, **where)


def agreement(name):
    """The agreeing candidates of a bench_evalsim_agreement.py log (its summary line)."""
    m = re.search(r"(\d+) simulated candidates: (\d+) agree", (DATA / name).read_text())
    assert m and m.group(1) == "100"
    return int(m.group(2))


def rollout_median_ms(name, suite):
    return statistics.median(x["cpu_ms"] for x in json.loads((DATA / name).read_text()) if x["suite"] == suite)


def foreign_rooms(name: str) -> list[dict]:
    """The rooms bench_foreign_rooms.py drew (seeds with no valid room left out); none may have crashed."""
    rows = [r for r in json.loads((DATA / name).read_text()) if r["status"] != "no valid room"]
    assert not [r for r in rows if r["status"] == "crash"]
    return rows


NOM = "nominal40_pichs_d6c7331.csv"
DENSE = "dense30_20_d6c7331.csv"
D8 = "density8x8_10_d6c7331.csv"
MIS = "mismatch40_d6c7331.csv"
HW = "hardware10_d6c7331.csv"
ROB = "robots10_d6c7331.csv"
TAB = "nominal40_all_methods_1f44764.csv"
ROLL = "bench_rollout_c571fb6.json"
AGREE = "agreement_10ms_7470c16.txt"
FOREIGN = "foreign_rooms_6374ffe.json"
# (phrase with {} for the figure, printed format, the figure)
CLAIMS = [
    ("PICHS succeeded on **{} of 40**, median planning", "{:d}", lambda: n_success(NOM)),
    ("median planning **{} s** (all 40 runs)", "{:.2f}", lambda: median(NOM, "planning_time_s")),
    ("**{}** simulation calls (median, all runs)", "{:g}", lambda: median(NOM, "sim_calls")),
    ("median **{} s** simulated (successes)", "{:.1f}", lambda: median(NOM, "clearing_time_s", True)),
    ("dense30 (30 obstacles in 8 x 5 m) **{} of 20**", "{:d}", lambda: n_success(DENSE, method="pichs")),
    ("median planning **{} s** (all 20 runs", "{:.2f}", lambda: median(DENSE, "planning_time_s", method="pichs")),
    ("at 15 obstacles **{} of 10**", "{:d}", lambda: n_success(D8, obstacles="15")),
    ("at 30 **{} of 10**", "{:d}", lambda: n_success(D8, obstacles="30")),
    ("(median planning {} s), at 45", "{:.2f}", lambda: median(D8, "planning_time_s", obstacles="30")),
    ("at 45 **{} of 10**", "{:d}", lambda: n_success(D8, obstacles="45")),
    ("hardware suite **{} of 10**", "{:d}", lambda: n_success(HW)),
    ("by +-20 % **{} of 40**", "{:d}", lambda: n_success(MIS, mismatch="0.2")),
    ("by +-40 % **{} of 40**", "{:d}", lambda: n_success(MIS, mismatch="0.4")),
    ("2 robots **{} of 10**", "{:d}", lambda: n_success(ROB, robots="2")),
    ("3 robots **{} of 10**", "{:d}", lambda: n_success(ROB, robots="3")),
    ("4 robots **{} of 10**", "{:d}", lambda: n_success(ROB, robots="4")),
    ("(median clearing {} s against", "{:.1f}", lambda: median(ROB, "clearing_time_s", True, robots="4")),
    ("s against {} s), not the 0.75x", "{:.1f}", lambda: median(ROB, "clearing_time_s", True, robots="2")),
    ("PICHS succeeded on **{} of 40** scenes", "{:d}", lambda: n_success(TAB, method="pichs")),
    ("pichs-w1 (the paper's weight 1) {} of 40", "{:d}", lambda: n_success(TAB, method="pichs-w1")),
    ("no-ModeTable {} of 40", "{:d}", lambda: n_success(TAB, method="pichs-no-mode-table")),
    ("no-presearch {} %, sl-push", "{:.1f}", lambda: pct(TAB, method="pichs-no-presearch")),
    ("sl-push {} %, dfs-wccg", "{:.1f}", lambda: pct(TAB, method="sl-push")),
    ("dfs-wccg {} %, rec-namo", "{:.1f}", lambda: pct(TAB, method="dfs-wccg")),
    ("rec-namo {} %; PICHS", "{:.1f}", lambda: pct(TAB, method="rec-namo")),
    ("PICHS's median plan cost {} s (successes)", "{:.2f}", lambda: median(TAB, "plan_cost", True, method="pichs")),
    ("against pichs-w1's {} s", "{:.2f}", lambda: median(TAB, "plan_cost", True, method="pichs-w1")),
    ("a median **{} ms** on the nominal scenes", "{:.0f}", lambda: rollout_median_ms(ROLL, "nominal")),
    ("{} ms in 30-obstacle clutter", "{:.0f}", lambda: rollout_median_ms(ROLL, "dense30")),
    ("simulation {} of 100", "{:d}", lambda: agreement(AGREE)),
    ("goal in **{} of", "{:d}", lambda: sum(bool(r.get("vehicle_reached_goal")) for r in foreign_rooms(FOREIGN))),
    ("of {}** rooms, no crash", "{:d}", lambda: len(foreign_rooms(FOREIGN))),
]


@pytest.fixture(scope="module")
def readme():
    return re.sub(r"\s+", " ", (ROOT / "README.md").read_text())


@pytest.mark.parametrize("phrase, fmt, value", CLAIMS, ids=[c[0] for c in CLAIMS])
def test_a_readme_figure_is_its_data(readme, phrase, fmt, value):
    printed = phrase.format(fmt.format(value()))
    assert printed in readme, f"README should say {printed!r} (from docs/data)"


def test_every_data_file_the_readme_names_exists(readme):
    named = set(re.findall(r"docs/data/[\w.+-]+", readme))
    assert named, "the README names its data files"
    for path in named:
        assert (ROOT / path).is_file(), path
