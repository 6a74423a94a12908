"""ModeTable: a persistent cache of effective pushing modes, keyed by local geometry.

Key: shape and size, mass (5 % buckets), floor and contact friction, the team's force limit and
robot radius, and the class of its J_MF weights (teams of one or two robots weigh the desired twist
only, three or more its neighbours too). Within a key, entries are (body-frame twist, contact
indices, J_MF, the team size it was solved for). An entry found for a team of n with k contacts is
served to a team of m robots only when k <= m <= n: it needs k robots, and with the same weights
the selection's answer for n robots is the answer for any m in between (the fewest contacts that
balance as well as the team can were at most m; ModeProblem.select), while a larger team might
do better (a fresh solve, then stored for it). A lookup takes the eligible entry whose twist is
nearest (direction within `angle_tol_deg`, rotation rate within `rate_tol`), checks that every
stored contact is reachable and useful *now* and that the asking team has a robot for each (never
an unreachable mode: contacts.reach_groups), then repairs the forces with one small LP on those
contacts. The repaired mode is accepted if its J_MF is within
`accept_ratio` of the stored one (plus a tolerance for zero); otherwise it is a miss and a fresh
solve replaces the entry. Bounded size (least recently used go first); JSON on disk, no pickle.
"""
from __future__ import annotations

import json
import math
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from pichs_drake.errors import InfeasibleModeError, InputError
from pichs_drake.files import atomic_write, read_input
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.solve import (
    Mode,
    ModeConfig,
    ModeProblem,
    betas_for,
    mode_from_solution,
    neighbour_twists,
    solve_mode,
    team_of,
)
from pichs_drake.scene.model import Obstacle, Robot, Scene

FORMAT = "pichs-modetable-v2"  # v2: entries carry their team size, keys the weights' class


@dataclass
class Entry:
    """One cached mode: body-frame twist (m/s, m/s, rad/s), its boundary-candidate contact indices,
    J_MF, the team size it was solved for (robots) and hits."""

    twist_B: tuple[float, float, float]
    contacts: tuple[int, ...]
    J_MF: float
    team: int
    hits: int = 0
    problem: ModeProblem | None = None  # the repair LP, built on the first hit and reused (not saved)


def geometry_key(scene: Scene, o: Obstacle, team: Sequence[Robot]) -> str:
    """The table key of an obstacle's local geometry, friction, the team's limits (least
    max_force, largest radius) and the class of its J_MF weights (`betas_for`: 1-2 or 3+ robots)."""
    return _key(o.shape, o.size, o.vertices, o.radius, float(o.mass), scene.physics.mu_ground,
                scene.physics.mu_contact, min(r.max_force for r in team), max(r.radius for r in team),
                "1-2" if len(team) <= 2 else "3+")


@lru_cache(maxsize=4096)
def _key(shape, size, vertices, radius, mass, mu_g, mu_c, f_max, r_rob, weights) -> str:
    o = Obstacle(name="_", shape=shape, pose=(0.0, 0.0, 0.0), mass=mass, size=size, vertices=vertices, radius=radius)
    if o.shape == "box":
        dims = "x".join(f"{v:.2f}" for v in o.size)  # type: ignore[union-attr]
    elif o.shape == "cylinder":
        dims = f"{o.radius:.2f}"
    else:
        dims = ";".join(f"{a:.2f},{b:.2f}" for a, b in o.vertices)  # type: ignore[union-attr]
    mass_bucket = round(math.log(o.mass) / math.log(1.05))
    return f"{o.shape}|{dims}|m{mass_bucket}|g{mu_g:.2f}|c{mu_c:.2f}|F{f_max:.0f}|r{r_rob:.2f}|w{weights}"


def _repair_problem(scene: Scene, o: Obstacle, e: Entry, v_B: np.ndarray, cfg: ModeConfig,
                    team: Sequence[Robot]) -> ModeProblem:
    """The LP over an entry's stored contacts (reused for every hit on it)."""
    cand = ct.boundary_candidates(o, cfg.spacing_m, cfg.max_candidates)
    idx = np.array(e.contacts, dtype=int)
    betas, n_nb = betas_for(cfg, len(team))
    twists = [v_B] + neighbour_twists(v_B, n_nb, cfg.neighbour_angle_deg)
    patch = mech.cached_patch(o, scene.physics.mu_ground, scene.physics.gravity)
    prob = ModeProblem(patch, cand.p_B[idx], cand.n_B[idx], twists, betas, scene.physics.mu_contact,
                       min(r.max_force for r in team), cfg.residual_weights)
    prob.solve_fixed(tuple(range(len(idx))))  # builds the program
    return prob


class ModeTable:
    """A bounded LRU cache of pushing modes keyed by local geometry, matched by nearest twist and repaired by LP."""

    def __init__(self, max_entries: int = 300, angle_tol_deg: float = 10.0, rate_tol: float = 0.1,
                 accept_ratio: float = 1.05):
        self.max_entries = max_entries
        self.angle_tol = math.radians(angle_tol_deg)
        self.rate_tol = rate_tol
        self.accept_ratio = accept_ratio
        self._entries: OrderedDict[tuple[str, int], Entry] = OrderedDict()  # LRU order
        # a geometry key's entries in the order they were stored (a dict, not a set: a set of
        # (str, int) iterates in the order of str hashes, which change with every interpreter, and
        # `_nearest` keeps the first of equally near entries)
        self._by_key: dict[str, dict[tuple[str, int], None]] = {}
        self._next = 0
        self.hits = 0
        self.misses = 0

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def hit_rate(self) -> float:
        """The fraction of `get_or_solve` calls answered from the table (0 before any call)."""
        n = self.hits + self.misses
        return self.hits / n if n else 0.0

    # ------------------------------------------------------------------------------------------

    def _nearest(self, key: str, v_B: np.ndarray, team: int) -> tuple[tuple[str, int], Entry] | None:
        """The entry of `key` nearest to twist v_B that a team of `team` robots may use."""
        best, best_d = None, math.inf
        vx, vy, w = (float(x) for x in v_B)
        speed = math.hypot(vx, vy)
        for k in self._by_key.get(key, ()):
            e = self._entries[k]
            if not len(e.contacts) <= team <= e.team:
                continue
            ex, ey, ew = e.twist_B
            es = math.hypot(ex, ey)
            if (speed > 1e-9) != (es > 1e-9) or abs(ew - w) > self.rate_tol:
                continue
            ang = 0.0
            if speed > 1e-9:
                ang = math.acos(max(-1.0, min(1.0, (ex * vx + ey * vy) / (es * speed))))
            if ang > self.angle_tol:
                continue
            dist = ang + abs(ew - w) + abs(es - speed)
            if dist < best_d:
                best, best_d = (k, e), dist
        return best

    def lookup(self, scene: Scene, o: Obstacle, v_B: np.ndarray, cfg: ModeConfig | None = None,
               n_robots: int | None = None, team: Sequence[str] | None = None) -> Mode | None:
        """A repaired mode from the nearest entry the team (`solve.team_of`) may use, or None (a
        miss). Never an unreachable mode: the stored contacts must be usable for v_B, their
        pre-contact disks clear in `scene`, and the team must have a robot that can get to each."""
        cfg = cfg or ModeConfig()
        t0 = time.perf_counter()
        v_B = np.asarray(v_B, float)
        robots = team_of(scene, n_robots, team)
        found = self._nearest(geometry_key(scene, o, robots), v_B, len(robots))
        if found is None:
            return None
        k, e = found
        prob = e.problem
        if prob is None:
            prob = e.problem = _repair_problem(scene, o, e, v_B, cfg, robots)
        sub = ct.Candidates(prob.p_B, prob.n_B)
        r_rob = max(r.radius for r in robots)
        # (the stored contacts' robots stand apart by construction: the key fixes shape and robot size)
        if not (ct.useful_mask(sub, v_B).all() and ct.reachable_mask(scene, o, sub, r_rob, cfg.standoff_m).all()):
            return None
        groups = ct.reach_groups(scene, o, sub, [r.name for r in robots], r_rob, cfg.standoff_m)
        if any(len(members) > n for members, n in groups):
            return None
        betas, n_nb = betas_for(cfg, len(robots))
        twists = [v_B] + neighbour_twists(v_B, n_nb, cfg.neighbour_angle_deg) if n_nb else [v_B]
        prob.set_twists(twists, mech.cached_patch(o, scene.physics.mu_ground, scene.physics.gravity))
        try:
            J, L = prob.solve_fixed(prob.all_contacts)
        except InfeasibleModeError:
            return None
        tol = 1e-6 * max(1.0, float(np.abs(prob.Q).max())) * sum(betas)
        if J > self.accept_ratio * e.J_MF + tol:
            return None
        e.hits += 1
        self._entries.move_to_end(k)
        return mode_from_solution(o, prob, np.asarray(e.contacts), prob.all_contacts, J, L,
                                  1e3 * (time.perf_counter() - t0))

    def insert(self, scene: Scene, o: Obstacle, mode: Mode, n_robots: int | None = None,
               cfg: ModeConfig | None = None, team: Sequence[str] | None = None) -> None:
        """Store a mode solved for the team (`solve.team_of`); its repair LP is built now, so that
        hits only update and solve it."""
        cfg = cfg or ModeConfig()
        robots = team_of(scene, n_robots, team)
        e = Entry(mode.twist_B, mode.contacts, mode.J_MF, len(robots))
        e.problem = _repair_problem(scene, o, e, np.array(mode.twist_B), cfg, robots)
        self._add((geometry_key(scene, o, robots), self._next), e)

    def _add(self, k: tuple[str, int], e: Entry) -> None:
        self._entries[k] = e
        self._by_key.setdefault(k[0], {})[k] = None
        self._next += 1
        while len(self._entries) > self.max_entries:
            old, _ = self._entries.popitem(last=False)
            self._by_key[old[0]].pop(old, None)

    def get_or_solve(self, scene: Scene, o: Obstacle, v_B: np.ndarray, cfg: ModeConfig | None = None,
                     n_robots: int | None = None, team: Sequence[str] | None = None) -> Mode:
        """A table hit if there is one, else a fresh solve that is then stored."""
        mode = self.lookup(scene, o, v_B, cfg, n_robots, team)
        if mode is not None:
            self.hits += 1
            return mode
        self.misses += 1
        mode = solve_mode(scene, o, v_B, cfg, n_robots, team=team)
        self.insert(scene, o, mode, n_robots, cfg, team)
        return mode

    # ------------------------------------------------------------------------------------------

    def to_json(self) -> dict:
        """A JSON-ready dict of the table (format tag, size bound and entries; repair LPs are not saved)."""
        return {"format": FORMAT, "max_entries": self.max_entries, "entries": [
            {"key": k[0], "twist_B": list(e.twist_B), "contacts": list(e.contacts), "J_MF": e.J_MF, "team": e.team,
             "hits": e.hits}
            for k, e in self._entries.items()]}

    def save(self, path: str | Path) -> None:
        """Write the table as JSON to `path` (atomically), creating parent directories as needed."""
        atomic_write(path, json.dumps(self.to_json(), indent=1))

    @staticmethod
    def load(path: str | Path, **kw) -> "ModeTable":
        """Read a table written by `save` (`kw`: ModeTable tolerances); raises InputError on a bad file."""
        try:
            data = json.loads(read_input(path, "ModeTable file"))
        except (ValueError, RecursionError) as e:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            raise InputError(f"{path}: not a ModeTable file ({str(e)[:80]})") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise InputError(f"{path}: not a {FORMAT} file")
        t = ModeTable(max_entries=int(data.get("max_entries", 300)), **kw)
        for e in data["entries"]:
            t._add((str(e["key"]), t._next), Entry(tuple(float(x) for x in e["twist_B"]),
                                                   tuple(int(c) for c in e["contacts"]), float(e["J_MF"]),
                                                   int(e["team"]), int(e.get("hits", 0))))
        return t
