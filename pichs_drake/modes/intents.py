"""Motion intents for an obstacle beside a frontier gap: a few twists biased toward opening the gap,
and the best (twist, mode) pairs among them."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pichs_drake.errors import InfeasibleModeError, NoFrontierGapError
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.solve import Mode, ModeConfig, solve_mode
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene

# translation directions relative to "away from the gap"; +-90 slides the obstacle out of a
# passage whose both sides belong to one component (a door in a doorway)
TURNS_DEG = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0)


@dataclass(frozen=True)
class Intent:
    """A candidate motion of one obstacle: its twist at the pose origin in world and body frames, and a label."""

    obstacle: str
    twist_W: tuple[float, float, float]  # [m/s, m/s, rad/s] at the obstacle's pose origin
    twist_B: tuple[float, float, float]
    label: str


def opening_direction(gap, obstacle: str) -> np.ndarray:
    """Unit direction that moves `obstacle` away from the gap's other side (world frame)."""
    (a, b), names = gap.bridge.points, gap.bridge.obstacles
    if obstacle not in names:
        raise NoFrontierGapError(f"{obstacle} does not border the gap {names[0]} | {names[1]}")
    mine, other = (np.array(a), np.array(b)) if names[0] == obstacle else (np.array(b), np.array(a))
    d = mine - other
    n = float(np.linalg.norm(d))
    return d / n if n > 1e-9 else np.array([1.0, 0.0])


def intents_for_gap(scene: Scene, obstacle: Obstacle, gap, cfg: ModeConfig | None = None, away=None) -> list[Intent]:
    """Away from the gap's other side (or along `away`, a unit world direction, when given),
    oblique variants (+-30, +-60, +-90 deg: the last two along the passage), and two turning pushes."""
    cfg = cfg or ModeConfig()
    d = opening_direction(gap, obstacle.name) if away is None else np.asarray(away, float)
    out = []
    for turn in TURNS_DEG:
        u = geo.rotate(d, math.radians(turn))
        out.append(_intent(obstacle, (*(cfg.push_speed_mps * u), 0.0), f"away{turn:+.0f}deg"))
    for sg in (1.0, -1.0):
        out.append(_intent(obstacle, (*(cfg.push_speed_mps * d), sg * cfg.intent_rotation_radps),
                           f"away-turn{'+' if sg > 0 else '-'}"))
    return out


def _intent(o: Obstacle, v_W, label: str) -> Intent:
    v_B = mech.twist_to_body(np.asarray(v_W, float), o.pose[2])
    return Intent(o.name, tuple(float(x) for x in v_W), tuple(float(x) for x in v_B), label)


def best_modes_for_gap(scene: Scene, obstacle: Obstacle, gap, cfg: ModeConfig | None = None, table=None,
                       away=None, team: Sequence[str] | None = None) -> list[tuple[Intent, Mode]]:
    """The `keep_best` (intent, mode) pairs of lowest J_MF for pushing `obstacle` to open `gap`
    (intents_for_gap's, with `away`), with the robots named in `team` (default: all)."""
    cfg = cfg or ModeConfig()
    found = []
    for it in intents_for_gap(scene, obstacle, gap, cfg, away):
        mode = mode_for(scene, obstacle, it, cfg, table, team)
        if mode is not None:
            found.append((it, mode))
    found.sort(key=lambda im: im[1].J_MF)
    return found[:cfg.keep_best]


def mode_for(scene: Scene, obstacle: Obstacle, it: Intent, cfg: ModeConfig, table=None,
             team: Sequence[str] | None = None) -> Mode | None:
    """The mode of one intent (through `table` when given), or None when it has none."""
    v_B = np.array(it.twist_B)
    try:
        return table.get_or_solve(scene, obstacle, v_B, cfg, team=team) if table is not None else \
            solve_mode(scene, obstacle, v_B, cfg, team=team)
    except InfeasibleModeError:
        return None


def modes_in_key_order(scene: Scene, obstacle: Obstacle, intents: list[Intent], keys: list, need: int,
                       cfg: ModeConfig, table=None) -> tuple[dict[int, Mode], int]:
    """({intent index: Mode}, intents tried) for enough of `intents` to take the first `need` by the order (modes that
    balance the friction first, then `keys`, then J_MF): solved a group of equal keys at a time, in
    key order, until `need` of them balance; a later group could only come after them. The same
    first `need` as solving every intent, with fewer solves (intents without a mode are left out);
    with a ModeTable, the entries it is not given can change a later hit (and so a plan)."""
    out: dict[int, Mode] = {}
    rank = sorted(range(len(intents)), key=lambda i: keys[i])
    k = 0  # intents tried (the first k of rank)
    while k < len(rank) and sum(m.feasible for m in out.values()) < need:
        group = [i for i in rank[k:] if keys[i] == keys[rank[k]]]
        k += len(group)
        for i in group:
            mode = mode_for(scene, obstacle, intents[i], cfg, table)
            if mode is not None:
                out[i] = mode
    return out, k
