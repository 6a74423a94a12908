"""The WCCG overlay in the style of the paper's Fig. 3: obstacles, bridges coloured by width (blocked
ones stand out), the start's reachable face shaded, frontier gaps labelled, the corridor if any."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib import cm, colormaps, colors
from matplotlib.lines import Line2D
from shapely.geometry import Point

from pichs_drake.viz.scene_plot import draw_scene, new_figure, save_figure
from pichs_drake.wccg.corridor import free_polygon
from pichs_drake.wccg.nx_view import build_graph

START_FACE = "#4a7fd6"


def _fill(ax, geom, **kw) -> None:
    for g in getattr(geom, "geoms", [geom]):
        if g.is_empty:
            continue
        xs, ys = g.exterior.xy
        ax.fill(xs, ys, **kw)
        for hole in g.interiors:
            hx, hy = hole.xy
            ax.fill(hx, hy, fc="white", ec="none")


def draw_wccg(ax, w, q) -> None:
    """Draw WCCG `w` and its query result `q` on axes `ax`."""
    scene = w.scene
    free = free_polygon(scene, w.width, margin=0.0)
    s = Point(scene.vehicle.start)
    for piece in getattr(free, "geoms", [free]):
        if piece.distance(s) < 1e-3:
            _fill(ax, piece, fc=START_FACE, ec="none", alpha=0.22, zorder=0)
        else:
            _fill(ax, piece, fc="#9a9a9a", ec="none", alpha=0.12, zorder=0)
    draw_scene(ax, scene, labels=True, alpha=0.9)
    G = build_graph(w)
    norm = colors.Normalize(vmin=0.0, vmax=2.0 * w.width)
    cmap = colormaps["viridis"]
    for node, data in G.nodes(data=True):
        if data["kind"] != "bridge":
            continue
        (x0, y0), (x1, y1) = data["points"]
        if data["blocked"]:
            ax.plot([x0, x1], [y0, y1], "-", color="#d62728", lw=2.5, zorder=5)
        else:
            ax.plot([x0, x1], [y0, y1], "-", color=cmap(norm(data["width"])), lw=1.2, alpha=0.8, zorder=4)
    for k, g in enumerate(q.frontier_gaps):
        (x0, y0), (x1, y1) = g.bridge.points
        ax.plot([x0, x1], [y0, y1], "-", color="#ff7f0e", lw=5, alpha=0.7, zorder=6)
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        ax.annotate(f"g{k}: {g.width:.2f} m", (mx, my), xytext=(6, 6), textcoords="offset points",
                    fontsize=8, color="#b35900", weight="bold", zorder=7,
                    bbox=dict(fc="white", ec="#ff7f0e", alpha=0.85, boxstyle="round,pad=0.2"))
    if q.corridor:
        c = np.array(q.corridor)
        ax.plot(c[:, 0], c[:, 1], "-", color="#2ca02c", lw=3, zorder=8)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    ax.figure.colorbar(sm, ax=ax, fraction=0.03, pad=0.01, label="bridge width [m]")
    handles = [
        Line2D([], [], color="#d62728", lw=2.5, label=f"blocked bridge (< W = {w.width:g} m)"),
        Line2D([], [], color="#ff7f0e", lw=5, alpha=0.7, label="frontier gap"),
        Line2D([], [], color=START_FACE, lw=8, alpha=0.3, label="start's reachable face"),
    ]
    if q.corridor:
        handles.append(Line2D([], [], color="#2ca02c", lw=3, label="W-clear corridor"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=4, fontsize=8,
              frameon=False)
    state = "connected" if q.connected else f"blocked: {len(q.frontier_gaps)} frontier gap(s)"
    ax.set_title(f"WCCG of {scene.name} at W = {w.width:g} m: {state}", fontsize=10)


def save_wccg_png(w, q, path: str | Path, dpi: int = 120) -> Path:
    """Write the WCCG picture of `w` and its query result `q` to `path` as PNG; returns the path."""
    X, Y = w.scene.workspace.size
    fig, ax = new_figure((min(13.0, 1.3 * X + 2.0), min(10.0, 1.2 * Y + 1.5)))
    draw_wccg(ax, w, q)
    return save_figure(fig, path, dpi)
