"""Picture of a pushing mode: the obstacle, its contact candidates (reachable or not), the chosen
contacts with the robots' pre-contact disks and force arrows, and the intended motion."""
from __future__ import annotations

from pathlib import Path

import matplotlib.patches as mpatches
import numpy as np

from pichs_drake.scene import geometry as geo
from pichs_drake.viz.scene_plot import draw_scene, new_figure, save_figure


def save_mode_png(scene, obstacle, cand_W, reachable, useful, result: dict, path: str | Path,
                  robot_radius: float, dpi: int = 120) -> Path:
    """Write a close-up PNG of a pushing mode on `obstacle` (`result`: the mode as JSON); returns the path.

    Shows the candidates `cand_W` (reachable/useful masks), robots' pre-contact disks, forces [N] and the twist."""
    fig, ax = new_figure((8, 6.5))
    draw_scene(ax, scene, labels=False, alpha=0.35)
    fp = geo.footprint(obstacle)
    xs, ys = fp.exterior.xy
    ax.fill(xs, ys, fc="#d19a5b", ec="k", lw=1.5)
    ok = reachable & useful
    ax.plot(cand_W[~reachable, 0], cand_W[~reachable, 1], "x", color="#999999", ms=4, label="unreachable")
    ax.plot(cand_W[reachable & ~useful, 0], cand_W[reachable & ~useful, 1], ".", color="#7f7f7f", ms=5,
            label="reachable, cannot push this way")
    ax.plot(cand_W[ok, 0], cand_W[ok, 1], "o", color="#2ca02c", ms=4, label="usable candidate")
    fmax = max([np.linalg.norm(c["force"]) for c in result["contacts"]] + [1e-9])
    scale = 0.5 / fmax
    for c in result["contacts"]:
        p, n, f = np.array(c["point"]), np.array(c["normal"]), np.array(c["force"])
        centre = p - n * (robot_radius + 0.03)
        ax.add_patch(mpatches.Circle(centre, robot_radius, fill=False, ec="#f28c1c", lw=2, ls="--"))
        ax.annotate("", xy=p + f * scale, xytext=p, arrowprops=dict(arrowstyle="->", color="#d62728", lw=2.5))
        ax.text(*(centre - [0, 1.5 * robot_radius]), f"{c['robot']}: {np.linalg.norm(f):.0f} N", ha="center",
                fontsize=8, color="#b35900", clip_on=True)
    x, y, _ = obstacle.pose
    ax.text(x, y, f"{obstacle.name}\n{obstacle.mass:g} kg", ha="center", va="center", fontsize=8)
    v = np.array(result["twist_world"])
    sp = float(np.hypot(v[0], v[1]))
    if sp > 0:
        ax.annotate("", xy=(x + v[0] / sp * 0.6, y + v[1] / sp * 0.6), xytext=(x, y),
                    arrowprops=dict(arrowstyle="-|>", color="#1f77b4", lw=2))
    ax.set_title(f"{result['obstacle']}: twist {np.round(v, 3).tolist()}  J_F = {result['J_F']:.3g}  "
                 f"J_MF = {result['J_MF']:.3g}", fontsize=9)
    pad = 1.2
    ax.set_xlim(x - pad - 0.6, x + pad + 0.6)
    ax.set_ylim(y - pad, y + pad)
    ax.legend(loc="upper left", fontsize=7)
    return save_figure(fig, path, dpi)
