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


def _bodies(scene: Scene) -> list[Obstacle]:
    """The obstacles of `scene`, then its robots as disks: the order of `_asleep`'s arrays."""
    return list(scene.obstacles) + [Obstacle(r.name, "cylinder", r.pose, radius=r.radius) for r in scene.robots]


def _asleep(sa: gb.ShapeArrays, n_obs: int, up: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Which of the first `n_obs` bodies of the posed arrays `sa` may sleep: those no awake body
    (`up`, robots last and always awake) comes within its margin `m` [m] of, the closure taken (a
    body woken so is awake itself)."""
    up = up.copy()
    if up[:n_obs].all():
        return ~up[:n_obs]
    n = len(up)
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
    return ~up[:n_obs]


def resting(scene: Scene, awake: set[str], margin_m, reach_m: dict[str, float] | None = None) -> set[str]:
    """The obstacles of `scene` that may sleep: not in `awake` and clear of every awake obstacle and
    every robot by at least `margin_m` plus that body's `reach_m` (name -> how far it can move
    before the next check [m]; 0 if not given). The closure: an obstacle that an awake body can
    reach is awake itself, and may be pushed on as far as its own reach."""
    bodies = _bodies(scene)
    n_obs = len(scene.obstacles)
    up = np.array([o.name in awake for o in scene.obstacles] + [True] * (len(bodies) - n_obs), dtype=bool)
    reach = reach_m or {}
    m = np.array([margin_m + reach.get(b.name, 0.0) for b in bodies])
    sleeps = _asleep(gb.ShapeArrays.from_obstacles(bodies), n_obs, up, m)
    return {o.name for o, z in zip(scene.obstacles, sleeps) if z}


class Sleep:
    """Which movable obstacles of a lockable station's world are locked (`asleep`), kept right by
    `update(ctx, horizon_s)` before every advance of the world (module docstring).

    An obstacle sleeps when it is slower than `rest_speed` (m/s and rad/s) and at least the margin
    clear of every robot and of every obstacle that does not sleep; the margin is `margin_m` plus
    how far that body can move before the next update (`horizon_s` from now): a robot at its
    drive's `max_speed`, an obstacle at the fastest robot's (the vehicle's, 1 m/s). A sleeping body
    does not move, so only the other's motion closes the gap. The bodies' shapes, joints and
    state indices are gathered once; an update re-poses them."""

    def __init__(self, station, margin_m: float = 0.05, rest_speed: float = 0.002):
        if not station.config.lockable:
            raise ValueError("Sleep needs a station built with StationConfig(lockable=True)")
        self.st = station
        plant = station.plant
        sc = station.scene
        movable = replace(sc, obstacles=tuple(o for o in sc.obstacles if o.name in station.obstacle_models))
        self._names = [o.name for o in movable.obstacles]  # fixed obstacles never move: they neither sleep nor wake anything
        self._robots = [r.name for r in sc.robots]
        self._sa = gb.ShapeArrays.from_obstacles(_bodies(movable))
        self._joints, v_idx = [], []
        for name in self._names:
            (j,) = [j for j in map(plant.get_joint, plant.GetJointIndices(station.obstacle_models[name]))
                    if j.num_velocities() == 3]
            self._joints.append(j)
            v_idx.append(range(j.velocity_start(), j.velocity_start() + 3))
        self._v_idx = np.array(v_idx, dtype=int).reshape(-1, 3)
        v_robot = [float(r.max_speed) for r in sc.robots]  # [m/s] the drives' limits
        v_obstacle = max(v_robot + [0.0])  # [m/s] an obstacle moves no faster than what pushes it
        self._v_cap = np.array([v_obstacle] * len(self._names) + v_robot)
        self.margin_m = margin_m
        self.rest_speed = rest_speed
        self._locked = np.zeros(len(self._names), dtype=bool)
        self.locks = 0  # [-] obstacles put to sleep, in all
        self.wakes = 0  # [-] obstacles woken, in all

    @property
    def asleep(self) -> set[str]:
        """The obstacles locked now."""
        return {n for n, z in zip(self._names, self._locked) if z}

    def update(self, ctx, horizon_s: float) -> set[str]:
        """Lock the obstacles that may sleep until the next update (at most `horizon_s` [s] of
        simulated time from now), unlock those that may not; returns `asleep`."""
        st = self.st
        pc = st.plant_context(ctx)
        v = np.abs(st.plant.GetVelocities(pc))[self._v_idx].max(axis=1, initial=0.0)
        moving = ~self._locked & (v >= self.rest_speed)
        poses = st.obstacle_poses(ctx)
        poses.update(st.robot_poses(ctx))
        n = len(self._names)
        self._sa.set_poses(np.arange(n + len(self._robots)),
                           np.array([poses[k] for k in self._names + self._robots], dtype=float).reshape(-1, 3))
        up = np.concatenate([moving, np.ones(len(self._robots), dtype=bool)])
        sleeps = _asleep(self._sa, n, up, self.margin_m + self._v_cap * horizon_s)
        for i in np.flatnonzero(self._locked & ~sleeps):
            self._joints[i].Unlock(pc)
            self.wakes += 1
        for i in np.flatnonzero(sleeps & ~self._locked):
            self._joints[i].Lock(pc)
            self.locks += 1
        self._locked = sleeps
        return self.asleep
