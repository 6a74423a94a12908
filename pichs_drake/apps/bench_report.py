"""Tables and plots of a `pichs bench` sweep: the rules every method ran under, Table I of the
paper (success with a 95 % Wilson interval, median planning and execution time, sim calls, pushes)
with the paper's row beside ours, the medians of planning time, clearing time and plan cost with
95 % bootstrap intervals, PICHS against each other method scene by scene (wins, ties, losses), the
failures by cause, success against obstacle count, and planning-time distributions per method."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pichs_drake.apps.bench import FAILURES, failure_class
from pichs_drake.apps.provenance import library_versions

OTHER_LISTED = 20  # the reasons of at most this many runs classed `other` are listed under the table
BOOTSTRAP_RESAMPLES = 2000  # [-] resamples of a bootstrap interval
BOOTSTRAP_SEED = 0  # the bootstrap's seed: table.md is the same for the same rows
COST_TIE_S = 1e-3  # [s] plan costs closer than this are a tie (results.csv rounds them to 1 ms)
REFERENCE = "pichs"  # the method the paired comparison sets against each other one
RULE_KEYS = ("time_limit_s", "max_sim_calls", "rollouts_per_round", "rollout_workers")  # results.csv's rule columns

# Table I of the paper (nominal suite), and the longer version's figures where they exist
PAPER = {
    "pichs": {"success": 0.925, "planning_time_s": 10.3, "execution_time_s": 28.6, "sim_calls": 121.5, "pushes": 6},
    "pichs-no-presearch": {"success": 0.85, "planning_time_s": 16.9, "execution_time_s": 35.2, "sim_calls": 178,
                           "pushes": 7},
    "pichs-no-mode-table": {"success": 0.80, "planning_time_s": 15.1, "execution_time_s": 33.4, "sim_calls": 164,
                            "pushes": 6},
    "dfs-wccg": {"success": 0.25, "planning_time_s": 100.0, "execution_time_s": 51.2, "sim_calls": 500, "pushes": 8},
    "sl-push": {"success": 0.75, "planning_time_s": 18.2, "execution_time_s": 64.6, "sim_calls": 20, "pushes": 10},
    "rec-namo": {"success": 0.375, "planning_time_s": 13.3, "execution_time_s": 42.4, "sim_calls": 0, "pushes": 7},
}


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def _med(rows, key, ok_only=False) -> float:
    v = [float(r[key]) for r in rows if r.get(key) is not None and (not ok_only or r["success"])
         and not math.isnan(float(r[key]))]
    return float(np.median(v)) if v else math.nan


def _num(x) -> float:
    """A cell as a float: nan for None, "" and anything that is not a number."""
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _ok(r: dict) -> bool:
    """A row's success (a bool, or results.csv's "True")."""
    return r.get("success") in (True, "True", "true", 1, "1")


def _values(rows: list[dict], key: str, ok_only: bool = False) -> list[float]:
    """The finite values of column `key` (of the successes only with `ok_only`)."""
    v = [_num(r.get(key)) for r in rows if not ok_only or _ok(r)]
    return [x for x in v if math.isfinite(x)]


def bootstrap_median(values, resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED,
                     level: float = 0.95) -> tuple[float, float, float]:
    """(median, lo, hi): the median of `values` (the non-finite ones left out) and its percentile
    bootstrap interval at `level`: the medians of `resamples` resamples with replacement (a
    generator seeded with `seed`: the same values give the same interval). (nan, nan, nan)
    without values."""
    v = np.asarray([x for x in map(_num, values) if math.isfinite(x)], float)
    if not len(v):
        return (math.nan, math.nan, math.nan)
    rng = np.random.default_rng(seed)
    meds = np.median(v[rng.integers(0, len(v), size=(int(resamples), len(v)))], axis=1)
    a = (1.0 - level) / 2.0
    lo, hi = np.quantile(meds, [a, 1.0 - a])
    return (float(np.median(v)), float(lo), float(hi))


def _ci_cell(values, digits: int) -> str:
    m, lo, hi = bootstrap_median(values)
    if math.isnan(m):
        return "-"
    return f"{m:.{digits}f} ({lo:.{digits}f}-{hi:.{digits}f})"


def medians_md(rows: list[dict]) -> str:
    """Per method: the median planning time (every run), clearing time and plan cost (successes)
    with 95 % bootstrap intervals (`bootstrap_median`)."""
    out = [f"#### medians with 95 % bootstrap intervals ({BOOTSTRAP_RESAMPLES} resamples, seed {BOOTSTRAP_SEED})", "",
           "| method | planning s (all runs) | clearing s (successes) | plan cost s (successes) | n | successes |",
           "|---|---|---|---|---|---|"]
    for m in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == m]
        out.append(f"| {m} | {_ci_cell(_values(rs, 'planning_time_s'), 2)} | "
                   f"{_ci_cell(_values(rs, 'clearing_time_s', True), 1)} | {_ci_cell(_values(rs, 'plan_cost', True), 2)} | "
                   f"{len(rs)} | {sum(map(_ok, rs))} |")
    out += ["", "Plan cost: the plan's chi = predicted time + alpha_s_per_J x effort, as the search counts it "
                "(rec-namo's pushes are not simulated: no cost)."]
    return "\n".join(out) + "\n"


def scene_key(r: dict) -> tuple:
    """The scene a row ran (name, obstacle count, team size, mismatch): the pairs of `paired`."""
    return tuple(str(r.get(k)) for k in ("scene", "obstacles", "robots")) + (_num(r.get("mismatch")) or 0.0,)


def paired(rows: list[dict], ref: str, other: str, tie_s: float = COST_TIE_S) -> dict:
    """`ref` against `other` on the scenes both ran (the first row of a method on a scene counts):
    {"scenes": n, "success": (wins, ties, losses), "cost_scenes": n, "cost": (wins, ties, losses)}.
    Success: a win when `ref` succeeds and `other` does not, a tie when both or neither do. Plan
    cost, among the scenes both solved with a cost: a win when `ref`'s is lower by more than tie_s."""
    by: dict[str, dict] = {ref: {}, other: {}}
    for r in rows:
        if r.get("method") in by:
            by[r["method"]].setdefault(scene_key(r), r)
    both = [k for k in by[ref] if k in by[other]]
    succ = [0, 0, 0]
    cost = [0, 0, 0]
    n_cost = 0
    for k in both:
        a, b = by[ref][k], by[other][k]
        succ[0 if _ok(a) and not _ok(b) else 2 if _ok(b) and not _ok(a) else 1] += 1
        ca, cb = _num(a.get("plan_cost")), _num(b.get("plan_cost"))
        if _ok(a) and _ok(b) and math.isfinite(ca) and math.isfinite(cb):
            n_cost += 1
            cost[0 if ca < cb - tie_s else 2 if cb < ca - tie_s else 1] += 1
    return {"scenes": len(both), "success": tuple(succ), "cost_scenes": n_cost, "cost": tuple(cost)}


def paired_md(rows: list[dict], ref: str = REFERENCE) -> str:
    """`paired`'s counts of `ref` against every other method as a table ("" when `ref` did not run
    or ran alone)."""
    methods = [m for m in dict.fromkeys(r["method"] for r in rows) if m != ref]
    if not methods or not any(r["method"] == ref for r in rows):
        return ""
    out = [f"#### paired per scene: {ref} against each method", "",
           f"| method | scenes | success: {ref} wins / ties / losses | plan cost: {ref} wins / ties / losses "
           f"(both solved) |", "|---|---|---|---|"]
    for m in methods:
        p = paired(rows, ref, m)
        out.append(f"| {m} | {p['scenes']} | {' / '.join(map(str, p['success']))} | "
                   f"{' / '.join(map(str, p['cost'])) if p['cost_scenes'] else '-'} ({p['cost_scenes']} scenes) |")
    out += ["", f"A win on success: {ref} succeeds on the scene and the method fails; on plan cost: {ref}'s plan "
                f"costs less by more than {COST_TIE_S * 1000:g} ms (scenes both solved, the method's plan simulated)."]
    return "\n".join(out) + "\n"


def _rule(r: dict) -> tuple | None:
    """A row's rules (RULE_KEYS) as numbers; None when its row has none (an older journal's)."""
    v = tuple(_num(r.get(k)) for k in RULE_KEYS)
    return None if any(math.isnan(x) for x in v) else v


def rules_md(rows: list[dict]) -> str:
    """The one-paragraph rules header: the time limit, simulation cap, rollout parallelism and
    success test every method ran under, read from the rows' rule columns; when the rows differ
    (or some do not say), the paragraph says so, per method."""
    rules = {r_: None for r_ in (_rule(r) for r in rows)}
    success = ("success: the plan executed in the same Drake world for every method (apps.plan.run_plan: the same "
               "contact model, execution supervisor and replans) leaves a corridor W + 2 x corridor_margin_m wide "
               "and the vehicle drives through it to its goal touching no obstacle or robot (status success, or "
               "already_clear when it was open from the start)")
    if len(rules) == 1 and None not in rules:
        t, cap, k, w = next(iter(rules))
        return (f"**Rules (the same for every method):** planning time limit {t:g} s per plan (each replan gets the "
                f"same budget); simulation cap {cap:.0f} EvalSim rollouts per plan (search.yaml's max_sim_calls); "
                f"rollouts {k:.0f} a round side by side in {w:.0f} process{'es' if w != 1 else ''}, read in order "
                f"(the first success in order counts, every rollout counts as a simulation call; rec-namo by design "
                f"simulates none); {success}.\n")
    per = []
    for m in dict.fromkeys(r["method"] for r in rows):
        got = {_rule(r) for r in rows if r["method"] == m}
        per.append(f"{m}: " + "; ".join("not recorded" if g is None else
                                         ", ".join(f"{k} {v:g}" for k, v in zip(RULE_KEYS, g)) for g in got))
    return "**Rules DIFFER between runs (or some runs do not record them):** " + " | ".join(per) + \
        f". Otherwise {success}.\n"


def code_md(rows: list[dict]) -> str:
    """The code behind the rows: the commit every run recorded (or each commit with its runs, when
    a resumed sweep's rows come from several, or "not recorded" for an older journal's), and the
    libraries of the process writing the table."""
    counts: dict[str, int] = {}
    for r in rows:
        c = str(r.get("commit") or "not recorded")
        counts[c] = counts.get(c, 0) + 1
    libs = ", ".join(f"{k} {v}" for k, v in library_versions().items())
    if len(counts) == 1:
        (c, n), = counts.items()
        ran = f"commit {c} (all {n} runs)"
    else:
        ran = "commits DIFFER between runs: " + ", ".join(f"{c} ({n} run{'s' * (n != 1)})" for c, n in counts.items())
    return f"**Code:** {ran}; libraries of the process that wrote this table: {libs}.\n"


def table_md(rows: list[dict], title: str, with_paper: bool = True) -> str:
    """Markdown: the rules, the code (commit, libraries), Table I (one row per method, ours, the
    paper's beside it when it reports one), the medians with bootstrap intervals, the paired
    comparison, the failures by cause."""
    out = [f"### {title}", "", rules_md(rows), code_md(rows),
           "| method | success (95 % CI) | planning s (median) | execution s (median, successes) | "
           "sim calls (median) | pushes (median, successes) | n |",
           "|---|---|---|---|---|---|---|"]
    for m in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == m]
        k, n = sum(bool(r["success"]) for r in rs), len(rs)
        lo, hi = wilson(k, n)
        out.append(f"| {m} | {100 * k / n:.1f} % ({100 * lo:.0f}-{100 * hi:.0f}) | {_med(rs, 'planning_time_s'):.2f} | "
                   f"{_med(rs, 'execution_time_s', True):.1f} | {_med(rs, 'sim_calls'):.0f} | "
                   f"{_med(rs, 'pushes', True):.0f} | {n} |")
        if with_paper and m in PAPER:
            p = PAPER[m]
            out.append(f"| *{m}, paper* | *{100 * p['success']:.1f} %* | *{p['planning_time_s']:g}* | "
                       f"*{p['execution_time_s']:g}* | *{p['sim_calls']:g}* | *{p['pushes']:g}* | *40* |")
    paired_text = paired_md(rows)
    return "\n".join(out) + "\n\n" + medians_md(rows) + "\n" + (paired_text + "\n" if paired_text else "") + \
        failures_md(rows)


def row_failure(r: dict) -> str:
    """A row's failure class: its `failure` column, or for a row without one (a journal of an
    earlier version) the class its status alone gives; "" for a success."""
    if r.get("success") in (True, "True"):
        return ""
    return r.get("failure") or failure_class(str(r.get("status", "")), "") or "other"


def failures_md(rows: list[dict]) -> str:
    """Every run that is not a success counted by its cause (`bench.FAILURES`), one row per
    method, then the reasons of the runs classed `other` (at most OTHER_LISTED)."""
    out = ["#### failures by cause", "", "| method | " + " | ".join(FAILURES) + " | failed |",
           "|---|" + "---|" * (len(FAILURES) + 1)]
    others = []
    for m in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == m]
        classes = [row_failure(r) for r in rs]
        counts = [classes.count(c) for c in FAILURES]
        out.append(f"| {m} | " + " | ".join(map(str, counts)) + f" | {sum(counts)} of {len(rs)} |")
        others += [f"- {m}, {r.get('scene', '?')}: {r.get('failure_reason') or r.get('status', '')}"
                   for r, c in zip(rs, classes) if c == "other"]
    if others:
        out += ["", "other:"] + others[:OTHER_LISTED]
        if len(others) > OTHER_LISTED:
            out.append(f"- ... and {len(others) - OTHER_LISTED} more (results.csv, column failure_reason)")
    return "\n".join(out) + "\n"


def table_rows(rows: list[dict]) -> list[list[str]]:
    """Table I's cells per method (ours, then the paper's where it reports one)."""
    out = []
    for m in dict.fromkeys(r["method"] for r in rows):
        rs = [r for r in rows if r["method"] == m]
        k, n = sum(bool(r["success"]) for r in rs), len(rs)
        lo, hi = wilson(k, n)
        out.append([m, f"{100 * k / n:.1f} % ({100 * lo:.0f}-{100 * hi:.0f})", f"{_med(rs, 'planning_time_s'):.2f}",
                    f"{_med(rs, 'execution_time_s', True):.1f}", f"{_med(rs, 'sim_calls'):.0f}",
                    f"{_med(rs, 'pushes', True):.0f}"])
        if m in PAPER:
            p = PAPER[m]
            out.append([f"{m} (paper)", f"{100 * p['success']:.1f} %", f"{p['planning_time_s']:g}",
                        f"{p['execution_time_s']:g}", f"{p['sim_calls']:g}", f"{p['pushes']:g}"])
    return out


def save_plots(rows: list[dict], out_dir: Path, with_paper: bool = True) -> list[Path]:
    """success_vs_obstacles.png, planning_time.png, table.png (Table I) and counts.png (Fig. 5:
    median expansions, visited nodes, simulation calls and pushes per method)."""
    from pichs_drake.viz.scene_plot import new_figure, save_figure

    methods = list(dict.fromkeys(r["method"] for r in rows))
    paths = []
    fig, ax = new_figure((6.5, 4.0))
    for m in methods:
        rs = [r for r in rows if r["method"] == m]
        ks = sorted({int(r["obstacles"]) for r in rs})
        rate = [np.mean([bool(r["success"]) for r in rs if int(r["obstacles"]) == k]) * 100 for k in ks]
        ax.plot(ks, rate, "o-", label=m)
    ax.set_xlabel("obstacles in the scene [-]")
    ax.set_ylabel("success [%]")
    ax.set_ylim(-5, 105)
    ax.set_title("success against obstacle count")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    paths.append(save_figure(fig, out_dir / "success_vs_obstacles.png"))
    fig, ax = new_figure((6.5, 4.0))
    data = [[float(r["planning_time_s"]) for r in rows if r["method"] == m
             and not math.isnan(float(r["planning_time_s"]))] for m in methods]
    ax.boxplot(data, showfliers=True)
    ax.set_xticks(range(1, len(methods) + 1), methods, rotation=15, fontsize=8)
    ax.set_ylabel("planning time [s]")
    ax.set_yscale("log")
    ax.set_title("planning time per method (all trials)")
    ax.grid(alpha=0.3, axis="y")
    paths.append(save_figure(fig, out_dir / "planning_time.png"))
    cells = table_rows(rows) if with_paper else [c for c in table_rows(rows) if not c[0].endswith("(paper)")]
    fig, ax = new_figure((9.0, 0.45 * len(cells) + 0.9))
    ax.axis("off")
    tab = ax.table(cellText=cells, colLabels=["method", "success (95 % CI)", "planning [s]", "execution [s]",
                                              "sim calls", "pushes"], loc="center", cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    tab.scale(1.0, 1.3)
    for (i, _), cell in tab.get_celld().items():
        if i > 0 and cells[i - 1][0].endswith("(paper)"):
            cell.set_facecolor("#eeeeee")
    ax.set_title("Table I: medians (execution and pushes over successes); grey rows: the paper", fontsize=9)
    paths.append(save_figure(fig, out_dir / "table.png"))
    fig, ax = new_figure((7.0, 3.8))
    keys = ("expansions", "visited", "sim_calls", "pushes")
    w = 0.8 / len(keys)
    for j, key in enumerate(keys):
        vals = [_med([r for r in rows if r["method"] == m], key) for m in methods]
        ax.bar(np.arange(len(methods)) + j * w, vals, w, label=key.replace("_", " "))
    ax.set_xticks(np.arange(len(methods)) + 0.4 - w / 2, methods, rotation=15, fontsize=8)
    ax.set_ylabel("median count [-]")
    ax.set_title("search effort per method (as in the paper's Fig. 5)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    paths.append(save_figure(fig, out_dir / "counts.png"))
    return paths
