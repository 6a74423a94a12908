"""Tables and plots of a `pichs bench` sweep: Table I of the paper (success with a 95 % Wilson
interval, median planning and execution time, sim calls, pushes) with the paper's row beside
ours, the failures by cause, success against obstacle count, and planning-time distributions per
method."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pichs_drake.apps.bench import FAILURES, failure_class

OTHER_LISTED = 20  # the reasons of at most this many runs classed `other` are listed under the table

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


def table_md(rows: list[dict], title: str, with_paper: bool = True) -> str:
    """Markdown Table I: one row per method (ours), the paper's beside it when it reports one."""
    out = [f"### {title}", "",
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
    return "\n".join(out) + "\n\n" + failures_md(rows)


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
