"""EvalSim (equation (3) of the paper): a short Drake rollout of one candidate push.

`EvalSim(scene)` builds the station, the push controller and a constant-twist reference once; each
`rollout(...)` restores a clean context, so the same inputs give the same outputs. A rollout:

1. transit: every pushing robot needs a collision-free path to its pre-contact pose, avoiding the
   other robots (plan_team_transit: robots whose ways do not cross move at the same time); none ->
   failure before any simulation. The team's transit time (to its last arrival) counts in dT. The rollout then starts the
   robots at their pre-contact poses: transit is planned clear of every obstacle, so it cannot change
   the obstacles' physics (the execution drives it in the simulation);
2. push: the controller pushes the obstacle along the intent until the target gap reaches W plus the
   safety margin (success), progress stalls, or the horizon ends;
3. settle: the robots stop and the scene comes to rest (until every joint is slower than
   `rest_speed`, at most `settle_s`).

Success needs the gap at W + margin (or the passage open), or widened by `min_widening_m` in a push
that held its contacts to the horizon, or by `partial_widening_m` in one cut short (contact lost in
clutter, stalled: the pushes stop there in execution too, and the state is what the simulation
left); every obstacle still inside the room; the robots' forces within their limits (the drive caps them).
dJ is the control effort: the integral of sum_i |F_i . v_i| over the push, sampled at every check
(every `chunk_s`, rectangle rule; F_i the drive's capped force, v_i the robot's velocity).
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
import shapely
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder

from pichs_drake.control.push_mpc import PushController
from pichs_drake.control.reference import TwistReference
from pichs_drake.errors import UnreachableError
from pichs_drake.evalsim.guard import Guard
from pichs_drake.evalsim.rules import (
    EvalSimConfig,
    PushMonitor,
    contact_held,
    informative,
    reference_delay_s,
    verdict,
)
from pichs_drake.modes import contacts as ct
from pichs_drake.modes.solve import Mode
from pichs_drake.modes.transit import TransitPlanner, plan_team_transit, team_time_s
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.world.station import StationConfig, make_station


@dataclass
class EvalResult:
    """One rollout's outcome: (s', dT, dJ), success and why, the gap's width before and after."""

    success: bool
    reason: str
    between: tuple[str, str]
    gap_width_before: float
    gap_width_after: float
    time_s: float  # dT: transit + push + settle
    effort: float  # dJ [J]
    final_poses: dict[str, tuple[float, float, float]]
    wall_ms: float
    simulated: bool = True
    transit: dict[str, np.ndarray] = field(default_factory=dict)  # robot -> (k, 2) waypoints [m]
    transit_s: float = 0.0  # [s] the part of dT spent in transit (to the team's last arrival)

    def to_json(self) -> dict:
        """The `pichs evalsim --json` object."""
        return {"success": self.success, "reason": self.reason, "between": list(self.between),
                "gap_width_before": round(self.gap_width_before, 6), "gap_width_after": round(self.gap_width_after, 6),
                "time_s": round(self.time_s, 4), "effort": round(self.effort, 4),
                "final_poses": {k: [float(x) for x in v] for k, v in self.final_poses.items()},
                "wall_ms": round(self.wall_ms, 2)}


@dataclass
class _Rig:
    """One rollout diagram: a station for (a part of) the scene, the controller and the reference."""

    scene: Scene
    station: object
    controller: PushController
    reference: TwistReference
    diagram: object
    base: object  # context at the scene's poses
    layout: dict = field(default_factory=dict)  # body -> (its position indices, its velocity indices) in the plant's state

    @staticmethod
    def build(scene: Scene, cfg: EvalSimConfig, meshcat=None) -> "_Rig":
        """Station + controller + reference for `scene`, and a context at its poses."""
        st = make_station(scene, StationConfig(time_step_s=cfg.time_step_s), meshcat=meshcat)
        b = DiagramBuilder()
        b.AddSystem(st.diagram)
        ctrl = b.AddSystem(PushController(scene, cfg.mpc))
        ref = b.AddSystem(TwistReference())
        d = st.diagram
        b.Connect(d.GetOutputPort("obstacle_poses_W"), ctrl.GetInputPort("obstacle_poses_W"))
        b.Connect(d.GetOutputPort("robot_poses_W"), ctrl.GetInputPort("robot_poses_W"))
        b.Connect(ref.get_output_port(0), ctrl.GetInputPort("obstacle_ref_W"))
        b.Connect(ctrl.GetOutputPort("robot_cmd_W"), d.GetInputPort("robot_cmd_W"))
        diagram = b.Build()
        base = diagram.CreateDefaultContext()
        st.set_poses(base, scene.poses())
        nq = st.plant.num_positions()
        layout = {}
        for name, m in {**st.obstacle_models, **st.robot_models}.items():
            q = np.array([j.position_start() + i for j in map(st.plant.get_joint, st.plant.GetJointIndices(m))
                          for i in range(j.num_positions())], dtype=int)
            v = np.array([nq + j.velocity_start() + i for j in map(st.plant.get_joint, st.plant.GetJointIndices(m))
                          for i in range(j.num_velocities())], dtype=int)
            layout[name] = (q, v)
        return _Rig(scene, st, ctrl, ref, diagram, base, layout)


@dataclass(frozen=True)
class JointPush:
    """One push of a joint rollout (`EvalSim.rollout_joint`): `obstacle` pushed along world twist
    `twist_W` [m/s, m/s, rad/s] by `robots` (robots[i] on contact i of `contacts_B`, (p_B, n_B) pairs
    in the obstacle's frame [m]) to open `gap`; `opened(scene) -> bool`: its second success test."""

    obstacle: str
    twist_W: tuple[float, float, float]
    robots: tuple[str, ...]
    contacts_B: tuple
    gap: tuple[str, str]
    opened: object = None


@dataclass
class _JointRig:
    """A whole-scene diagram with `n` push controllers (each with its own reference) summed into the
    robots' commands: several sub-teams push at once, each by its own controller instance."""

    scene: Scene
    station: object
    controllers: list
    references: list
    diagram: object
    base: object

    @staticmethod
    def build(scene: Scene, cfg: EvalSimConfig, n: int) -> "_JointRig":
        st = make_station(scene, StationConfig(time_step_s=cfg.time_step_s))
        b = DiagramBuilder()
        b.AddSystem(st.diagram)
        d = st.diagram
        add = b.AddSystem(Adder(n, 3 * len(scene.robots)))
        ctrls, refs = [], []
        for i in range(n):
            ctrl = b.AddSystem(PushController(scene, cfg.mpc))
            ref = b.AddSystem(TwistReference())
            b.Connect(d.GetOutputPort("obstacle_poses_W"), ctrl.GetInputPort("obstacle_poses_W"))
            b.Connect(d.GetOutputPort("robot_poses_W"), ctrl.GetInputPort("robot_poses_W"))
            b.Connect(ref.get_output_port(0), ctrl.GetInputPort("obstacle_ref_W"))
            b.Connect(ctrl.GetOutputPort("robot_cmd_W"), add.get_input_port(i))
            ctrls.append(ctrl)
            refs.append(ref)
        b.Connect(add.get_output_port(0), d.GetInputPort("robot_cmd_W"))
        diagram = b.Build()
        base = diagram.CreateDefaultContext()
        st.set_poses(base, scene.poses())
        return _JointRig(scene, st, ctrls, refs, diagram, base)


class EvalSim:
    """Rollouts of candidate pushes in one scene.

    The full-scene diagram is built once. With `cfg.near_m` > 0 (and no Meshcat), a rollout
    simulates only the obstacles within near_m of the pushed one or of the gap's other side (plus
    every robot): the others are left out of the plant (a diagram per such set, cached). If a
    simulated body comes within `guard_m` of a left-out obstacle, the rollout continues from the
    check before on a diagram that has the approached obstacles too (`_Live`; after guard_retries
    handovers, on the whole scene), so leaving bodies out never changes a verdict silently."""

    def __init__(self, scene: Scene, cfg: EvalSimConfig | None = None, meshcat=None):
        self.scene = scene
        self.cfg = cfg or EvalSimConfig()
        self._meshcat = meshcat
        self._full = _Rig.build(scene, self.cfg, meshcat)
        self.station, self.controller = self._full.station, self._full.controller
        self._rigs: dict[frozenset, _Rig] = {}
        self._lock = threading.Lock()  # rollouts run in parallel threads
        self.planner = TransitPlanner(scene, self.cfg.transit)
        self._planners: dict[Scene, TransitPlanner] = {scene: self.planner}
        self.stats = {"reduced": 0, "full": 0, "fallbacks": 0, "joint": 0}
        self._joint: dict[int, _JointRig] = {}  # pushes at once -> its whole-scene diagram

    def _near_set(self, state: Scene, obstacle: str, gap: tuple[str, str]) -> frozenset:
        """Names of the obstacles a rollout simulates: those within near_m of the pushed obstacle
        or of the gap's other side."""
        keys = [geo.footprint(state.obstacle(obstacle))]
        if not geo.is_wall(gap[1]):
            keys.append(geo.footprint(state.obstacle(gap[1])))
        keep = {obstacle} if geo.is_wall(gap[1]) else {obstacle, gap[1]}
        fps = [geo.footprint(o) for o in state.obstacles]
        d = np.min([shapely.distance(k, fps) for k in keys], axis=0)
        keep.update(o.name for o, di in zip(state.obstacles, d) if di <= self.cfg.near_m)
        return frozenset(keep)

    def _rig_for(self, names: frozenset) -> _Rig:
        with self._lock:
            if names not in self._rigs:
                if len(self._rigs) >= 32:
                    self._rigs.pop(next(iter(self._rigs)))
                sub = replace(self.scene, obstacles=tuple(o for o in self.scene.obstacles if o.name in names))
                self._rigs[names] = _Rig.build(sub, self.cfg)
            return self._rigs[names]

    def rollout(self, obstacle: str, twist_W, mode: Mode, robots: list[str], gap: tuple[str, str],
                on_context=None, state: Scene | None = None, opened=None, on_check=None) -> EvalResult:
        """Push `obstacle` with `mode` (robots[i] on mode contact i) along world twist `twist_W` to
        open the passage `gap` = (obstacle, other), from `state` (the scene's poses by default;
        the same bodies, other poses: a search node). `opened(scene) -> bool`, if given, is a second
        test of success (the search passes "the gap's far side joined the start's face at W + margin",
        which also covers passages whose both sides are one component, such as a door in a doorway);
        one that already holds in `state` is dropped (`rules.informative`).
        `on_check(live)`, if given, sees the running push at every check (`_Live`: its rig and
        context; the tuning report logs it)."""
        sc = self.scene if state is None else state
        opened = informative(opened, sc)
        rig, names = self._full, frozenset(o.name for o in sc.obstacles)
        if self.cfg.near_m > 0 and self._meshcat is None and on_context is None:
            names = self._near_set(sc, obstacle, gap)
            if len(names) < len(sc.obstacles):
                rig = self._rig_for(names)
        t_wall = time.perf_counter()
        try:
            pre, contacts, paths = self._transit(sc, obstacle, mode, robots)
        except UnreachableError as e:
            before = geo.gap_width(sc, gap)
            return EvalResult(False, f"unreachable: {e}", gap, before, before, 0.0, 0.0, sc.poses(),
                              1e3 * (time.perf_counter() - t_wall), simulated=False)
        res = self._run(rig, sc, obstacle, twist_W, gap, pre, contacts, paths, on_context, opened, on_check)
        res.wall_ms = 1e3 * (time.perf_counter() - t_wall)
        return res

    def rollout_joint(self, pushes: list[JointPush], state: Scene | None = None) -> list[EvalResult]:
        """Several pushes with disjoint sub-teams in ONE rollout of the whole scene from `state`: the
        union of their robots transits as one team (plan_team_transit); each push starts when its
        own robots have arrived (its robots wait at their pre-contact poses until then: transit is
        clear of every obstacle), driven by its own push controller and reference, stopped by its
        own PushMonitor (or its horizon) while the others go on; then the whole scene settles. One
        EvalResult per push (in order), each judged by `verdict` on the common final state, with
        its own time (its team's transit + its push + the settling) and effort (its robots'); the
        final poses are the joint rollout's. A transit that cannot be planned fails every push."""
        cfg = self.cfg
        sc = self.scene if state is None else state
        pushes = [replace(p, opened=informative(p.opened, sc)) for p in pushes]
        t_wall = time.perf_counter()
        goals, contacts = {}, []
        for p in pushes:
            pre, c = ct.team_precontact_W(sc, sc.obstacle(p.obstacle), list(p.robots), [q[0] for q in p.contacts_B],
                                          [q[1] for q in p.contacts_B], cfg.standoff_m)
            goals.update(pre)
            contacts.append(c)
        before = [geo.gap_width(sc, p.gap) for p in pushes]
        try:
            paths = plan_team_transit(sc, goals, planner=self._planner_for(sc))
        except UnreachableError as e:
            ms = 1e3 * (time.perf_counter() - t_wall)
            return [EvalResult(False, f"unreachable: {e}", p.gap, b, b, 0.0, 0.0, sc.poses(), ms, simulated=False)
                    for p, b in zip(pushes, before)]
        arrive = [max(paths[r].start_s + paths[r].time_s for r in c) if c else 0.0 for c in contacts]
        offset = [a - min(arrive) for a in arrive]  # [s] each push's start in the rollout
        with self._lock:
            if len(pushes) not in self._joint:
                self._joint[len(pushes)] = _JointRig.build(self.scene, cfg, len(pushes))
            rig = self._joint[len(pushes)]
        st = rig.station
        start = sc.with_poses({k: (float(v[0]), float(v[1]), 0.0) for k, v in goals.items()})
        ctx = rig.base.Clone()
        st.set_poses(ctx, start.poses())
        obs = [start.obstacle(p.obstacle) for p in pushes]
        for ctrl, ref, o, p, dt in zip(rig.controllers, rig.references, obs, pushes, offset):
            ctrl.set_mode(ctx, o, {})
            ref.set(ctx, np.array(o.pose), np.asarray(p.twist_W, float), dt + reference_delay_s(cfg))
        sim = Simulator(rig.diagram, ctx)
        sim.Initialize()
        radii = {r.name: r.radius for r in sc.robots}
        names = [r.name for r in rig.scene.robots]
        pc = st.plant_context(ctx)
        monitors = []
        for p, c in zip(pushes, contacts):
            held = partial(contact_held, obstacle=p.obstacle, contacts=c, radii={k: radii[k] for k in c},
                           tol_normal_m=cfg.contact_tol_m, tol_along_m=cfg.contact_tol_m + cfg.mpc.slip_deadband_m)
            monitors.append((PushMonitor(sc, p.obstacle, p.gap, cfg, p.opened, held), held))
        n = len(pushes)
        phase = ["wait"] * n
        effort, t_end, reached, why, held_end = [0.0] * n, [0.0] * n, [False] * n, ["horizon reached"] * n, [False] * n
        rows = [[names.index(r) for r in c] for c in contacts]
        t = 0.0
        t_max = max(offset) + cfg.horizon_s
        while any(ph != "done" for ph in phase) and t < t_max - 1e-9:
            for i in range(n):
                if phase[i] == "wait" and t >= offset[i] - 1e-9:
                    rig.controllers[i].set_mode(ctx, obs[i], contacts[i])
                    phase[i] = "push"
            t = round(min(t + cfg.chunk_s, t_max), 9)
            sim.AdvanceTo(t)
            x = st.plant.GetPositionsAndVelocities(pc)
            poses = st.scene_at(ctx).poses()
            cmd = sum(c.command(c.GetMyContextFromRoot(ctx)) for c in rig.controllers)
            power = np.array(st.drive.robot_power_W(x, np.asarray(cmd).reshape(-1, 3)))
            for i in range(n):
                if phase[i] != "push":
                    continue
                effort[i] += float(power[rows[i]].sum()) * cfg.chunk_s
                stop, ok, reason = monitors[i][0].check(poses)
                if not stop and t >= offset[i] + cfg.horizon_s - 1e-9:
                    stop, reason = True, "horizon reached"
                if stop:
                    reached[i], why[i], t_end[i] = ok, reason or why[i], t
                    held_end[i] = monitors[i][1](poses)
                    rig.controllers[i].set_mode(ctx, obs[i], {})
                    phase[i] = "done"
        for i in range(n):
            if phase[i] != "done":
                t_end[i], held_end[i] = t, monitors[i][1](st.scene_at(ctx).poses())
                rig.controllers[i].set_mode(ctx, obs[i], {})
        t_stop = t
        while t < t_stop + cfg.settle_s - 1e-9:  # settle: until every body is at rest
            t = round(min(t + cfg.settle_check_s, t_stop + cfg.settle_s), 9)
            sim.AdvanceTo(t)
            if float(np.abs(st.plant.GetVelocities(pc)).max(initial=0.0)) < cfg.rest_speed:
                break
        final = sc.with_poses(st.scene_at(ctx).poses())
        X, Y = sc.workspace.size
        inside = all(geo.inside_room(q, (X, Y)) for q in final.obstacles)
        target = sc.vehicle.width + cfg.safety_margin_m
        ms = 1e3 * (time.perf_counter() - t_wall)
        with self._lock:
            self.stats["joint"] += 1
        out = []
        for i, p in enumerate(pushes):
            after = geo.gap_width(final, p.gap)
            is_open = p.opened is not None and p.opened(final)
            ok, reason = verdict(reached[i], why[i], held_end[i], before[i], after, target, inside, is_open, cfg)
            took = arrive[i] + (t_end[i] - offset[i]) + (t - t_stop)  # its transit, its push, the settling
            out.append(EvalResult(ok, reason, p.gap, before[i], after, took, effort[i], final.poses(), ms,
                                  transit={k: paths[k].points for k in contacts[i]}, transit_s=arrive[i]))
        return out

    def _transit(self, sc: Scene, obstacle: str, mode: Mode, robots: list[str]):
        """Pre-contact poses, contacts (body frame) and the team's transit paths to them (raises
        UnreachableError): planned once per rollout, whatever body set simulates it."""
        pre, contacts = ct.team_precontact_W(sc, sc.obstacle(obstacle), robots, mode.points_B, mode.normals_B,
                                             self.cfg.standoff_m)
        return pre, contacts, plan_team_transit(sc, pre, planner=self._planner_for(sc))

    def _planner_for(self, sc: Scene) -> TransitPlanner:
        """The transit planner of a state (kept for the last few: a search node's candidates all
        start from its state, and a planner keeps its free grid per robot radius)."""
        with self._lock:
            planner = self._planners.pop(sc, None)
            if planner is None:
                planner = TransitPlanner(sc, self.cfg.transit)
            self._planners[sc] = planner  # most recent last
            while len(self._planners) > 8:
                self._planners.pop(next(iter(self._planners)))
            return planner

    def _run(self, rig: _Rig, sc: Scene, obstacle, twist_W, gap, pre, contacts, paths, on_context, opened,
             on_check=None) -> EvalResult:
        """One rollout from `sc` with the robots at their pre-contact poses `pre`: push, then settle.
        It starts on `rig`; when a moving body comes near an obstacle left out of it, the run hands
        over to a rig that has that obstacle too (`_Live`), from the last check before."""
        cfg = self.cfg
        o = sc.obstacle(obstacle)
        before = geo.gap_width(sc, gap)
        transit_s = team_time_s(paths)  # to the team's last arrival
        start = sc.with_poses({k: (float(v[0]), float(v[1]), 0.0) for k, v in pre.items()})
        live = _Live(self, start, o, contacts, np.asarray(twist_W, float), rig, on_context)

        radii = {name: sc.robot(name).radius for name in contacts}

        def held_now(poses: dict) -> bool:
            return contact_held(poses, obstacle, contacts, radii, cfg.contact_tol_m,
                                cfg.contact_tol_m + cfg.mpc.slip_deadband_m)

        monitor = PushMonitor(sc, obstacle, gap, cfg, opened, held_now)
        t, effort, reason, success = push_phase(live, monitor, cfg, on_check)
        held = held_now(live.poses())
        live.stop_robots()
        t = live.advance(t, t + cfg.settle_s, cfg.settle_check_s, lambda poses, x: live.at_rest(cfg.rest_speed))  # settle
        final = sc.with_poses(live.poses())
        with self._lock:
            self.stats["reduced" if live.rig is not self._full else "full"] += 1
            self.stats["fallbacks"] += live.handovers
        after = geo.gap_width(final, gap)
        X, Y = sc.workspace.size
        inside = all(geo.inside_room(q, (X, Y)) for q in final.obstacles)
        is_open = opened is not None and opened(final)
        target = sc.vehicle.width + cfg.safety_margin_m
        success, reason = verdict(success, reason, held, before, after, target, inside, is_open, cfg)
        return EvalResult(success, reason, gap, before, after, transit_s + t, effort,
                          final.poses(), 0.0,  # wall_ms: set by rollout
                          transit={k: p.points for k, p in paths.items()}, transit_s=transit_s)


def push_phase(live: "_Live", monitor: PushMonitor, cfg: EvalSimConfig, on_check=None
               ) -> tuple[float, float, str, bool]:
    """Advance a started push (mode and reference set) in checks of cfg.chunk_s until a
    PushMonitor rule stops it or the horizon ends, measuring the effort (and calling
    `on_check(live)` first at each check, if given). Returns (end time, effort [J], reason, reached)."""
    effort, end = 0.0, ["horizon reached", False]

    def check(poses: dict, x: np.ndarray) -> bool:
        nonlocal effort
        if on_check is not None:
            on_check(live)
        effort += live.power_W(x) * cfg.chunk_s
        stop, success, reason = monitor.check(poses)
        if stop:
            end[:] = [reason, success]
        return stop

    t = live.advance(0.0, cfg.horizon_s, cfg.chunk_s, check)
    return t, effort, end[0], end[1]


class _Live:
    """A rollout in progress: the rig that simulates it, its context and its simulator.

    `advance` moves it on in checks. When the guard trips (a body that has moved came within
    guard_m of an obstacle left out of the rig), the run goes back to the previous check, where
    every moving body was still guard_m clear of the left-out ones (so none can have touched them
    yet), and continues from there on a rig that also has the approached obstacles (after
    cfg.guard_retries such handovers: on the whole scene). The simulated bodies' poses and
    velocities and the controller's held command carry over; the joining obstacles start at rest
    where they were. Nothing simulated is thrown away."""

    def __init__(self, ev: "EvalSim", start: Scene, o, contacts: dict, twist_W: np.ndarray, rig: _Rig,
                 on_context=None):
        self.ev, self.start, self.o, self.contacts, self.twist_W = ev, start, o, contacts, twist_W
        self._start_poses = {q.name: q.pose for q in start.obstacles}
        self.pushing, self.handovers = True, 0
        self._enter(rig, None, on_context)

    def _enter(self, rig: _Rig, snap=None, on_context=None) -> None:
        """Start simulating on `rig`: from the rollout's start, or from `snap` (a `_snapshot`)."""
        st, ctrl = rig.station, rig.controller
        ctx = rig.base.Clone()
        st.set_poses(ctx, self.start.poses())
        t = 0.0
        if snap is not None:
            t, x, layout, u = snap
            x_new = st.plant.GetPositionsAndVelocities(st.plant_context(ctx)).copy()
            for name, (q_new, v_new) in rig.layout.items():  # every body of the old rig is in the new one
                if name in layout:
                    q_old, v_old = layout[name]
                    x_new[q_new], x_new[v_new] = x[q_old], x[v_old]
            st.plant.SetPositionsAndVelocities(st.plant_context(ctx), x_new)
            ctrl.GetMyMutableContextFromRoot(ctx).SetDiscreteState(u)
        ctrl.set_mode(ctx, self.o, self.contacts if self.pushing else {})
        rig.reference.set(ctx, np.array(self.o.pose), self.twist_W, reference_delay_s(self.ev.cfg))
        if on_context is not None:
            on_context(ctx)
        ctx.SetTime(t)
        self.rig, self.ctx = rig, ctx
        self.sim = Simulator(rig.diagram, ctx)
        self.sim.Initialize()
        simulated = {p.name for p in rig.scene.obstacles}
        self._pc = st.plant_context(ctx)
        self._ctrl_ctx = ctrl.GetMyContextFromRoot(ctx)
        moving = [name for name in rig.layout if len(rig.layout[name][0]) == 3]  # planar bodies: x, y, theta
        self._moving, self._moving_q = moving, np.array([rig.layout[name][0] for name in moving], dtype=int).reshape(-1, 3)
        full = rig is self.ev._full or len(simulated) == len(self.start.obstacles)
        self.guard = None if full else Guard(self.start, simulated, self.ev.cfg.guard_m)

    def _snapshot(self, t: float, x: np.ndarray | None = None):
        """(t, the rig's plant state, its layout, controller state): what a handover carries over;
        None without a guard. `x`: the plant state now, if already read."""
        if self.guard is None:
            return None
        if x is None:
            x = self.state()
        u = self._ctrl_ctx.get_discrete_state().Clone()
        return t, x, self.rig.layout, u

    def _handover(self, snap) -> None:
        names = frozenset(p.name for p in self.rig.scene.obstacles) | self.guard.near
        self.handovers += 1
        grow = self.handovers <= self.ev.cfg.guard_retries and len(names) < len(self.start.obstacles)
        self._enter(self.ev._rig_for(names) if grow else self.ev._full, snap)

    def state(self) -> np.ndarray:
        """The rig's plant state now (positions, then velocities; a copy)."""
        return self.rig.station.plant.GetPositionsAndVelocities(self._pc)

    def poses(self, x: np.ndarray | None = None) -> dict:
        """Every body's pose now, {name: (x, y, theta)} (obstacles left out of the rig where they
        started), from the plant state `x` (read if not given)."""
        if x is None:
            x = self.state()
        out = dict(self._start_poses)
        out.update(zip(self._moving, map(tuple, x[self._moving_q].tolist())))
        return out

    def power_W(self, x: np.ndarray | None = None) -> float:
        """sum_i |F_i . v_i| now: the drive's (capped) forces times the robots' velocities [W]."""
        if x is None:
            x = self.state()
        cmd = self.rig.controller.command(self._ctrl_ctx)
        return float(sum(self.rig.station.drive.robot_power_W(x, cmd.reshape(-1, 3))))

    def at_rest(self, speed: float) -> bool:
        """Every joint of the rig's plant slower than `speed` [m/s or rad/s]."""
        st = self.rig.station
        return float(np.abs(st.plant.GetVelocities(st.plant_context(self.ctx))).max(initial=0.0)) < speed

    def stop_robots(self) -> None:
        """From now on no robot pushes (also on a rig handed over to later)."""
        self.pushing = False
        self.rig.controller.set_mode(self.ctx, self.o, {})

    def advance(self, t: float, t_end: float, chunk_s: float, check=None) -> float:
        """Simulate from t to t_end in steps of chunk_s, calling `check(poses, x) -> stop` after
        each with the bodies' poses and the plant state (never on a step that the guard
        rejected). Returns the time reached."""
        snap = self._snapshot(t)
        while t < t_end - 1e-9:
            t_next = round(min(t + chunk_s, t_end), 9)
            self.sim.AdvanceTo(t_next)
            x = self.state()
            now = self.poses(x)
            if self.guard is not None and self.guard(now):
                self._handover(snap)
                continue
            t = t_next
            if check is not None and check(now, x):
                return t
            snap = self._snapshot(t, x)
        return t
