"""Figures of `pichs tune` reports (apps/tune.py): one column per report (a sweep's values side
by side), four panels each: tracking error against time with the settling band, commanded and
achieved robot speeds, contact forces against the friction cone and max_force, slip along the
face against the controller's dead band; optionally a table of the numbers below."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pichs_drake.viz.scene_plot import save_figure

_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def save_tune_png(reports: list[dict], path: str | Path, table: tuple[list[str], list[list[str]]] | None = None
                  ) -> Path:
    """Draw `reports` side by side to a PNG, with `table` (row labels, and per label one cell per
    report) across the bottom."""
    from matplotlib.figure import Figure

    n = max(1, len(reports))
    fig = Figure(figsize=(4.6 * n, 11.5 + (3.0 if table else 0.0)))
    gs = fig.add_gridspec(5 if table else 4, n, height_ratios=[1, 1, 1, 1] + ([1.1] if table else []))
    for j, rep in enumerate(reports):
        _column([fig.add_subplot(gs[i, j]) for i in range(4)], rep)
    if table:
        _table(fig.add_subplot(gs[4, :]), table)
    return save_figure(fig, path, dpi=90)


def _title(rep: dict) -> str:
    m = rep["metrics"]
    head = f"{rep['key']} = {rep['value']}" if "key" in rep else f"{rep['scene']}: {rep['obstacle']}"
    ts = "not settled" if m["settling_time_s"] is None else f"settles {m['settling_time_s']:.2f} s"
    ss = "-" if m["steady_state_error_m"] is None else f"{100 * m['steady_state_error_m']:.1f} cm"
    return f"{head}\n{ts}, overshoot {m['overshoot_pct']:.0f} %, steady-state {ss}"


def _column(ax, rep: dict) -> None:
    tr, st, lim = rep["trace"], rep["settings"], rep["limits"]
    t = np.asarray(tr["t_s"])
    e = 100 * np.asarray(tr["position_error_m"])
    a = ax[0]
    a.plot(t, e, color="k", label="position [cm]")
    a.plot(t, tr["heading_error_deg"], color="tab:purple", lw=1, label="heading [deg]")
    a.axhline(100 * st["band_m"], color="tab:green", ls="--", lw=1, label=f"band {100 * st['band_m']:g} cm")
    a.axvline(st["reference_start_s"], color="grey", ls=":", lw=1, label="step")
    ts = rep["metrics"]["settling_time_s"]
    if ts is not None:
        a.axvline(st["reference_start_s"] + ts, color="tab:green", lw=1, label="settled")
    a.set_title(_title(rep), fontsize=8)
    a.set_ylabel("tracking error")
    for i, (name, r) in enumerate(tr["robots"].items()):
        c = _COLOURS[i % len(_COLOURS)]
        ax[1].plot(t, np.hypot(*np.asarray(r["command"]).reshape(-1, 2).T), color=c, ls="--", lw=1,
                   label=f"{name} commanded")
        ax[1].plot(t, np.hypot(*np.asarray(r["velocity"]).reshape(-1, 2).T), color=c, lw=1, label=f"{name} achieved")
        fn, ft = np.asarray(r["force_normal_N"]), np.asarray(r["force_tangent_N"])
        ax[2].plot(t, fn, color=c, lw=1, label=f"{name} normal")
        ax[2].plot(t, np.abs(ft), color=c, ls="--", lw=1, label=f"{name} |tangential|")
        ax[2].plot(t, lim["mu_contact"] * np.maximum(fn, 0.0), color=c, ls=":", lw=1, label=f"{name} cone mu f_n")
        ax[2].axhline(lim["max_force_N"][name], color=c, ls="-.", lw=0.8, label=f"{name} max_force")
        ax[3].plot(t, 100 * np.asarray(r["slip_m"]), color=c, lw=1, label=name)
    ax[1].plot(t, tr["speed_along"], color="k", lw=1, label="obstacle along the twist")
    ax[1].axhline(st["commanded"], color="grey", ls=":", lw=1, label="commanded twist")
    ax[1].set_ylabel("speed [m/s]")
    ax[2].set_ylabel("contact force [N]")
    for s in (1, -1):
        ax[3].axhline(s * 100 * lim["slip_deadband_m"], color="grey", ls="--", lw=1)
    ax[3].set_ylabel("slip along the face [cm]")
    ax[3].set_xlabel("t [s] (push)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=6, loc="best")


def _table(ax, table: tuple[list[str], list[list[str]]]) -> None:
    """The numbers (row labels, one row of cells per label: a cell per column) in `ax`, across the bottom."""
    labels, cells = table
    ax.axis("off")
    t = ax.table(cellText=cells, rowLabels=labels, cellLoc="center", bbox=[0.16, 0.0, 0.84, 1.0])  # labels on the left
    t.auto_set_font_size(False)
    t.set_fontsize(7)
