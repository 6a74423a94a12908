"""Resting obstacles of the execution world locked out of its dynamics (Drake joint locking).

An obstacle at rest that nothing touches feels no force but its weight, which its planar joint and
floor contacts carry: it stays where it is, exactly. Simulated, it still costs every step its three
velocities and four floor contacts: in a 45-obstacle room at rest a 10 ms step takes about 1.1 ms
with every obstacle free and 0.24 ms with every one locked (docs/benchmarks.md, Part 10). `Sleep`
locks the planar joint of every obstacle that is at rest and clear of everything that may move
(Drake's `Joint.Lock`: its velocities are held at zero and its contacts leave the solver), and
unlocks it before anything can reach it: the check runs before every advance of the world, with a
margin that no body can cross before the next check at its speed limit (robots and vehicle: their drives'
`max_speed`; an obstacle: the fastest of them), so a locked obstacle is never touched and the world moves as it would with none
locked. The station must be built `lockable` (StationConfig).

Rollouts do not sleep: their reduced diagrams hold only the obstacles near the push, which are the
ones that get touched, and locking them gained 2 % at 45 obstacles and lost 2-5 % on nominal and
dense30 candidates (the wake-ups' re-simulation; docs/data/sleep_rollouts_ab.txt).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from pichs_drake.scene import batch as gb
from pichs_drake.scene import kernels as kn
from pichs_drake.scene.model import Obstacle, Scene


def resting(scene: Scene, awake: set[str], margin_m, reach_m: dict[str, float] | None = None) -> set[str]:
    """The obstacles of `scene` that may sleep: not in `awake` and clear of every awake obstacle and
    every robot by at least `margin_m` plus that body's `reach_m` (name -> how far it can move
    before the next check [m]; 0 if not given). The closure: an obstacle that an awake body can
    reach is awake itself, and may be pushed on as far as its own reach."""
    obs = list(scene.obstacles)
    bodies = obs + [Obstacle(r.name, "cylinder", r.pose, radius=r.radius) for r in scene.robots]
    n, n_obs = len(bodies), len(obs)
    up = np.array([o.name in awake for o in obs] + [True] * (n - n_obs), dtype=bool)
    if up[:n_obs].all():
        return set()
    reach = reach_m or {}
    m = np.array([margin_m + reach.get(b.name, 0.0) for b in bodies])  # [m] how near each body may come
    sa = gb.ShapeArrays.from_obstacles(bodies)
    cen, bound = np.zeros((n, 2)), np.zeros(n)
    kn.centres(sa.V, sa.k, sa.rho, np.arange(n), cen, bound)
    I, J = np.triu_indices(n, 1)
    q = kn.near_pairs(cen, bound, I, J, float(m.max()))
    close = np.zeros((n, n), dtype=bool)  # close[i, j]: i, awake, could reach j before the next check
    if len(q):
        d, _, _ = kn.pair_clearance(sa.V, sa.E, sa.rho, sa.k, I[q], J[q])
        a, b = I[q], J[q]
        close[a, b] = d < m[a]
        close[b, a] = d < m[b]
    while True:  # wake whatever something awake can reach, until nothing changes
        woken = close[up].any(axis=0) & ~up
        if not woken.any():
            break
        up |= woken
    return {o.name for o, u in zip(obs, up[:n_obs]) if not u}


class Sleep:
    """Which movable obstacles of a lockable station's world are locked (`asleep`), kept right by
    `update(ctx, horizon_s)` before every advance of the world (module docstring).

    An obstacle sleeps when it is slower than `rest_speed` (m/s and rad/s) and at least the margin
    clear of every robot and of every obstacle that does not sleep; the margin is `margin_m` plus
    how far that body can move before the next update (`horizon_s` from now): a robot at its
    drive's `max_speed`, an obstacle at the fastest robot's (the vehicle's, 1 m/s). A sleeping body
    does not move, so only the other's motion closes the gap."""

    def __init__(self, station, margin_m: float = 0.05, rest_speed: float = 0.002):
        if not station.config.lockable:
            raise ValueError("Sleep needs a station built with StationConfig(lockable=True)")
        self.st = station
        plant = station.plant
        self._joints = {}
        for name, m in station.obstacle_models.items():
            (self._joints[name],) = [j for j in map(plant.get_joint, plant.GetJointIndices(m)) if j.num_velocities() == 3]
        self._models = dict(station.obstacle_models)
        self._v_robot = {r.name: float(r.max_speed) for r in station.scene.robots}  # [m/s] the drives' limits
        self._v_obstacle = max(list(self._v_robot.values()) + [0.0])  # [m/s] an obstacle moves no faster than what pushes it
        self.margin_m = margin_m
        self.rest_speed = rest_speed
        self.asleep: set[str] = set()
        self.locks = 0  # [-] obstacles put to sleep, in all
        self.wakes = 0  # [-] obstacles woken, in all

    def update(self, ctx, horizon_s: float) -> set[str]:
        """Lock the obstacles that may sleep until the next update (at most `horizon_s` [s] of
        simulated time from now), unlock those that may not; returns `asleep`."""
        st, plant = self.st, self.st.plant
        pc = st.plant_context(ctx)
        moving = {n for n, m in self._models.items()
                  if n not in self.asleep and float(np.abs(plant.GetVelocities(pc, m)).max()) >= self.rest_speed}
        now = st.scene_at(ctx)  # fixed obstacles never move: they neither sleep nor wake anything
        reach = {n: self._v_obstacle * horizon_s for n in self._models}
        reach.update({n: v * horizon_s for n, v in self._v_robot.items()})
        sleepers = resting(replace(now, obstacles=tuple(o for o in now.obstacles if o.name in self._models)),
                           moving, self.margin_m, reach)
        for n in self.asleep - sleepers:
            self._joints[n].Unlock(pc)
            self.wakes += 1
        for n in sleepers - self.asleep:
            self._joints[n].Lock(pc)
            self.locks += 1
        self.asleep = sleepers
        return sleepers

