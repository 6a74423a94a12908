"""Top-down matplotlib pictures of a scene (read-only): room, obstacles, robots, vehicle start/goal.

Figures are made with `new_figure` (matplotlib's Figure, no pyplot and no backend: nothing here
changes a notebook's or a user's matplotlib settings); `draw_*` functions draw on given axes.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib.patches as mpatches
import numpy as np
from matplotlib.figure import Figure

from pichs_drake.files import AtomicFile
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene

MOVABLE = "#d19a5b"
FIXED = "#5a5a66"
ROBOT = "#f28c1c"
VEHICLE = "#3366d9"


def draw_scene(ax, scene: Scene, labels: bool = True, alpha: float = 1.0) -> None:
    """Draw `scene` on matplotlib axes `ax` (equal aspect, metres)."""
    X, Y = scene.workspace.size
    ax.add_patch(mpatches.Rectangle((0, 0), X, Y, fill=False, lw=3, ec="k"))
    for o in scene.obstacles:
        fp = geo.footprint(o)
        xs, ys = fp.exterior.xy
        ax.fill(xs, ys, fc=MOVABLE if o.movable else FIXED, ec="k", lw=0.8, alpha=alpha,
                hatch=None if o.movable else "//")
        if labels:
            c = fp.centroid
            ax.text(c.x, c.y, f"{o.name}\n{o.mass:g} kg" if o.movable else f"{o.name}\nfixed",
                    ha="center", va="center", fontsize=6, color="k" if o.movable else "w")
    for r in scene.robots:
        x, y, th = r.pose
        ax.add_patch(mpatches.Circle((x, y), r.radius, fc=ROBOT, ec="k", lw=0.8, alpha=alpha))
        ax.plot([x, x + r.radius * np.cos(th)], [y, y + r.radius * np.sin(th)], "k-", lw=1)
        if labels:
            ax.text(x, y - 1.6 * r.radius, r.name, ha="center", va="center", fontsize=7)
    v = scene.vehicle
    for key, c in (("start", v.start), ("goal", v.goal)):
        ax.add_patch(mpatches.Circle(c, v.radius, fc=VEHICLE, ec=VEHICLE, alpha=0.25, lw=1.5))
        ax.add_patch(mpatches.Circle(c, v.radius, fill=False, ec=VEHICLE, lw=1.5))
        if labels:
            ax.text(c[0], c[1], key, ha="center", va="center", fontsize=8, color=VEHICLE, weight="bold")
    ax.add_patch(mpatches.Circle(v.goal, v.goal_radius, fill=False, ec=VEHICLE, ls="--", lw=1))
    ax.set_xlim(-0.2, X + 0.2)
    ax.set_ylim(-0.2, Y + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def legend_handles(width: float) -> list:
    """Legend patches for scene pictures: movable/fixed obstacles, robots, vehicle start/goal of width [m]."""
    return [
        mpatches.Patch(fc=MOVABLE, ec="k", label="movable obstacle"),
        mpatches.Patch(fc=FIXED, ec="k", hatch="//", label="fixed obstacle"),
        mpatches.Patch(fc=ROBOT, ec="k", label="robot"),
        mpatches.Patch(fc=VEHICLE, alpha=0.4, label=f"vehicle start/goal (W = {width:g} m)"),
    ]


def scene_figure(scene: Scene, title: str | None = None):
    """A figure of the scene with a legend; the caller saves or shows it."""
    X, Y = scene.workspace.size
    fig, ax = new_figure((min(12.0, 1.2 * X + 2.5), min(10.0, 1.2 * Y + 1.0)))
    draw_scene(ax, scene)
    ax.legend(handles=legend_handles(scene.vehicle.width), loc="upper left", bbox_to_anchor=(1.01, 1.0),
              fontsize=8, frameon=False)
    n_mov = sum(o.movable for o in scene.obstacles)
    ax.set_title(title or f"{scene.name}: {len(scene.obstacles)} obstacles ({n_mov} movable), "
                 f"{len(scene.robots)} robots, W = {scene.vehicle.width:g} m", fontsize=10)
    fig.tight_layout()
    return fig


def save_scene_png(scene: Scene, path: str | Path, title: str | None = None, dpi: int = 120) -> Path:
    """Write a picture of `scene` (with legend and title) to `path` as PNG; returns the path."""
    return save_figure(scene_figure(scene, title), path, dpi)


def new_figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, squeeze: bool = True):
    """(figure, axes) of a new matplotlib Figure of `figsize` [in] with rows x cols axes."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, squeeze=squeeze)


def save_figure(fig, path: str | Path, dpi: int = 120) -> Path:
    """Lay out and write a figure under exactly the name `path` (making the folder), atomically; the
    format follows the suffix, PNG when there is none (matplotlib would append ".png" to the name).
    Returns the path written."""
    fig.tight_layout()
    fmt = Path(path).suffix.lower().lstrip(".") or "png"
    with AtomicFile(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)
    return Path(path)
