"""Team size against clearing time (the robots suite: the same rooms with teams of 2, 3 and 4):
success per team size, the clearing-time median, and the per-scene ratio to the smallest team on
the scenes both teams cleared (paired: the rooms are the same), as a table and a plot."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pichs_drake.apps.bench_report import wilson


def _ok(r: dict) -> bool:
    return bool(r["success"]) and r["success"] != "False"


def team_sizes(rows: list[dict]) -> list[int]:
    """The team sizes in `rows`, smallest first."""
    return sorted({int(r["robots"]) for r in rows})


def team_summary(rows: list[dict]) -> list[dict]:
    """One dict per team size k (the rows of one method): runs `n`, successes `k_ok`, the Wilson
    interval, planning median (all runs), clearing median (successes), and against the smallest team
    on the scenes both cleared: `pairs`, `ratio_median` (median of per-scene clearing(k) /
    clearing(smallest)) and `ratio_of_medians`."""
    sizes = team_sizes(rows)
    by = {k: {r["scene"]: r for r in rows if int(r["robots"]) == k} for k in sizes}
    ref = by[sizes[0]] if sizes else {}
    out = []
    for k in sizes:
        rs = list(by[k].values())
        ok = [r for r in rs if _ok(r)]
        lo, hi = wilson(len(ok), len(rs))
        pairs = [(float(r["clearing_time_s"]), float(ref[s]["clearing_time_s"])) for s, r in by[k].items()
                 if _ok(r) and s in ref and _ok(ref[s])]
        out.append({"robots": k, "n": len(rs), "k_ok": len(ok), "ci": (lo, hi),
                    "planning_median_s": float(np.median([float(r["planning_time_s"]) for r in rs])) if rs else math.nan,
                    "clearing_median_s": float(np.median([float(r["clearing_time_s"]) for r in ok])) if ok else math.nan,
                    "pairs": len(pairs),
                    "ratio_median": float(np.median([a / b for a, b in pairs])) if pairs else math.nan,
                    "ratio_of_medians": float(np.median([a for a, _ in pairs]) / np.median([b for _, b in pairs]))
                    if pairs else math.nan})
    return out


def teams_md(rows: list[dict]) -> str:
    """Markdown table of `team_summary`."""
    s = team_summary(rows)
    if not s:
        return ""
    k0 = s[0]["robots"]
    out = ["#### clearing time against team size (the same rooms)", "",
           f"| robots | success (95 % CI) | planning s (median, all) | clearing s (median, successes) | "
           f"scenes cleared by both {k0} and this team | clearing / {k0} robots' (median per scene) | "
           f"ratio of medians (those scenes) |",
           "|---|---|---|---|---|---|---|"]
    for t in s:
        lo, hi = t["ci"]
        out.append(f"| {t['robots']} | {t['k_ok']} of {t['n']} ({100 * lo:.0f}-{100 * hi:.0f} %) | "
                   f"{t['planning_median_s']:.2f} | {t['clearing_median_s']:.1f} | {t['pairs']} | "
                   f"{t['ratio_median']:.2f} | {t['ratio_of_medians']:.2f} |")
    return "\n".join(out) + "\n"


def save_team_plot(rows: list[dict], path: Path) -> Path:
    """clearing_vs_team.png: each scene's clearing time per team size (lines join one room's teams),
    the medians, and success per team size above."""
    from pichs_drake.viz.scene_plot import new_figure, save_figure

    s = team_summary(rows)
    sizes = [t["robots"] for t in s]
    fig, ax = new_figure((6.0, 4.2))
    for scene in sorted({r["scene"] for r in rows}):
        pts = sorted((int(r["robots"]), float(r["clearing_time_s"])) for r in rows
                     if r["scene"] == scene and _ok(r))
        if pts:
            ax.plot(*zip(*pts), "-o", color="0.75", lw=0.8, ms=3, zorder=1)
    ax.plot(sizes, [t["clearing_median_s"] for t in s], "-s", color="C0", lw=2.2, ms=7, label="median (successes)",
            zorder=2)
    for t in s:
        ax.annotate(f"{t['k_ok']}/{t['n']}", (t["robots"], t["clearing_median_s"]), textcoords="offset points",
                    xytext=(8, 6), color="C0")
    ax.set_xticks(sizes)
    ax.set_xlabel("robots in the team")
    ax.set_ylabel("clearing time, simulated [s]")
    ax.set_title("the same rooms, teams of different size (grey: one room)")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
