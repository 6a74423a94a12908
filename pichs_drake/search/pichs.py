"""PICHS: selective expansion search over validated pushes (Algorithm 1 of the paper).

A node holds a state (every body's pose), the partial plan that reached it and its realised cost
chi. Popping a node whose state has a W-clear corridor ends the search. Otherwise its frontier
gaps (WCCG) are ranked by Cost(g) = C(g | L, SR) + C_pre(g):

* C: the nearest robot's transit time to the gap plus the estimated time and effort to widen it
  (sliding the lightest movable obstacle beside it by the missing width: mu m g d joules);
* C_pre (presearch, `cost_to_go.py`): the cheapest way from the gap's far side to the goal over a
  grid where crossing space blocked at W by a movable obstacle costs that obstacle's sliding work.

Expansion is selective: a popped node expands its next-ranked gap only and goes back into the
queue with the one after (up to `gaps_per_node`), at f = chi + Cost(that gap). For the gap, each
movable obstacle's best modes (through the ModeTable unless it is switched off) are rolled
out by EvalSim in order until one succeeds (the obstacles' next candidates `rollouts_per_round` at a
time in parallel processes, `evalsim/pool.py`; the first success in order counts, every rollout counts
as a simulation call): that push is a child with
chi' = chi + dT + alpha dJ and priority f = chi' + min_g Cost(g). When every candidate of the gap
failed, the movable neighbours their intents run into are pushed off their way instead
(`chain.py`), each such push a child. States that repeat (poses rounded) are pruned. Time and
simulation budgets end the search with an honest status.
"""
from __future__ import annotations

import functools
import heapq
import itertools
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from pichs_drake.errors import PichsError
from pichs_drake.evalsim.pool import RolloutPool, available_cores
from pichs_drake.evalsim.rollout import EvalResult, EvalSim, JointPush
from pichs_drake.evalsim.rules import EvalSimConfig
from pichs_drake.modes import contacts as ct
from pichs_drake.modes.contacts import TRANSIT_MARGIN_M
from pichs_drake.modes.intents import intents_for_gap, modes_in_key_order, opening_direction
from pichs_drake.modes.report import mode_robots
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.modes.table import ModeTable
from pichs_drake.scene import batch as gb
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.search.chain import chain_gaps
from pichs_drake.search.concurrent import Sweep, push_sweep, stage_plan, waits_clear
from pichs_drake.search.config import SearchConfig  # also importable from here, its home before search/config.py
from pichs_drake.search.corridor_gaps import CorridorGap, corridor_gaps
from pichs_drake.search.cost_to_go import CostToGo
from pichs_drake.search.escape import Escape, escape_for
from pichs_drake.search.lookahead import (
    PassageTest,
    far_side_samples,
    free_widening,
    opening_distances,
    walled,
)
from pichs_drake.search.plan import (
    Budget,
    PushTask,
    SearchResult,
    make_task,
    plan_cost,
    state_key,
)
from pichs_drake.search.push_out import push_out
from pichs_drake.search.lanes import Lane, roll_lanes
from pichs_drake.search.repair import repair
from pichs_drake.wccg.graph import WCCG, FrontierGap


@dataclass(order=True)
class _Node:
    f: float
    tie: int
    chi: float = field(compare=False)
    state: Scene = field(compare=False)
    plan: list = field(compare=False)
    gaps: list | None = field(compare=False)  # ranked (gap, C, C_pre); None: the corridor is open
    k: int = field(default=0, compare=False)  # the next gap of `gaps` to expand
    nid: int = field(default=0, compare=False)  # the state's id (the same when it re-enters the queue)
    sweep: Sweep | None = field(default=None, compare=False)  # what the push that led here swept (its robots, the
    # bodies it moved: concurrent.push_sweep); None when no robot could be idle for the next push


def fixed_only_blocked(scene: Scene, width_m: float | None = None) -> bool:
    """True when no corridor `width_m` wide (W by default) exists even with every movable obstacle
    removed: nothing can help."""
    return not WCCG(scene.fixed_only(), width_m).query(corridor=False).connected


def end_room_m(scene: Scene) -> float:
    """How far [m] the vehicle's start and goal disks could grow before touching a fixed obstacle
    or the wall (the least of the two; 0 when one touches): no corridor is wider at its ends."""
    arrays = gb.obstacle_arrays(scene.fixed_only().obstacles)
    lo, hi = 0.0, 1.0
    ends = [scene.vehicle.start, scene.vehicle.goal]
    if gb.disks_free(arrays, scene.workspace.size, ends, scene.vehicle.radius + hi).all():
        return hi
    for _ in range(20):  # bisection to 1 micrometre
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gb.disks_free(arrays, scene.workspace.size, ends, scene.vehicle.radius + mid).all() \
            else (lo, mid)
    return lo


class Pichs:
    """The planner for one scene (one EvalSim diagram, one ModeTable, shared by replans)."""

    def __init__(self, scene: Scene, cfg: SearchConfig | None = None, mode_cfg: ModeConfig | None = None,
                 eval_cfg: EvalSimConfig | None = None, table: ModeTable | None = None):
        """`mode_cfg` given: it replaces `eval_cfg.modes` (the search and its rollouts share one)."""
        self.scene = scene
        self.cfg = cfg or SearchConfig()
        eval_cfg = eval_cfg or EvalSimConfig()
        if mode_cfg is not None:
            eval_cfg = replace(eval_cfg, modes=mode_cfg)
        self.mode_cfg = eval_cfg.modes
        self.evalsim = EvalSim(scene, eval_cfg)
        self.table = (table or ModeTable()) if self.cfg.mode_table else None
        self._mode_solves = 0
        self._margin_m = min(self.cfg.corridor_margin_m, end_room_m(scene))  # fixed obstacles never move

    # ------------------------------------------------------------------------------------ ranking

    def rank(self, state: Scene, gaps: list[FrontierGap]) -> list[tuple[FrontierGap, float, float]]:
        """Gaps with a movable side, best first, with their C and C_pre."""
        cfg = self.cfg
        need_W = self.open_width(state)
        ctg = CostToGo(state, cfg.grid_m, cfg.alpha_s_per_J, cfg.vehicle_speed_mps,
                       self.mode_cfg.push_speed_mps) if cfg.presearch else None
        speed = self.evalsim.cfg.transit.speed_mps
        out = []
        for g in gaps:
            if not g.movable:
                continue
            mid = np.mean(np.array(g.bridge.points), axis=0)
            transit = min(math.dist(r.pose[:2], mid) for r in state.robots) / speed
            miss = max(0.0, need_W - g.width)
            o = min((state.obstacle(n) for n in g.movable), key=lambda o: o.mass)
            work = state.physics.mu_ground * o.mass * state.physics.gravity * miss
            C = transit + miss / self.mode_cfg.push_speed_mps + cfg.alpha_s_per_J * work
            C_pre = ctg.at(g.beyond_side) if ctg is not None else 0.0
            if math.isfinite(C_pre):
                out.append((g, C, C_pre))
        out.sort(key=lambda t: t[1] + t[2])
        return out

    def open_width(self, scene: Scene) -> float:
        """The width [m] a push must open a gap to (EvalSim's success): W + safety_margin_m."""
        return scene.vehicle.width + self.evalsim.cfg.safety_margin_m

    def goal_width(self, scene: Scene) -> float:
        """The corridor width a plan opens: W + 2 corridor_margin_m, or less when the vehicle's start
        or goal disk has less room than that to a fixed obstacle or the wall (`end_room_m`; a start
        that touches a wall is free at W, and a corridor from it is at most W wide there)."""
        return scene.vehicle.width + 2 * self._margin_m

    def gaps_to_open(self, state: Scene, q) -> list[tuple[FrontierGap, float, float]]:
        """The ranked gaps (`rank`) a node of `state` expands: its WCCG query `q`'s frontier gaps; when
        none of them can be ranked (none has a movable side, or what lies beyond cannot reach the
        goal), the gaps of the movable obstacles in the fixed obstacles' corridor (`corridor_gaps`)."""
        return self.rank(state, q.frontier_gaps) or self.rank(state, corridor_gaps(state, self.goal_width(state)))

    def goal_wccg(self, scene: Scene) -> WCCG:
        """The WCCG of the goal test and the frontier: at `goal_width`."""
        return WCCG(scene, self.goal_width(scene))

    def alternatives(self, state: Scene, task: PushTask) -> tuple[list, np.ndarray | None, list | None]:
        """Other ways to make `task`'s push from `state`: the candidates the search would roll out
        for its obstacle and the gap it opens, when `state` has that gap (the task's own intent
        first when it is among them), with the far-side samples and the route of their success
        test; ([], None, None) when the gap is not one `state` would expand (a replan's repair:
        search/repair.py)."""
        q = self.goal_wccg(state).query(corridor=False)
        for g, _, _ in self.gaps_to_open(state, q):
            if task.obstacle in g.movable and g.other(task.obstacle) == task.gap[1]:
                samples = far_side_samples(state, g.beyond_side, self.goal_width(state))
                cands = self._candidates(state, task.obstacle, g, samples)
                cands.sort(key=lambda c: c[0].label != task.intent)  # stable: the search's order otherwise
                return cands, samples, (list(g.route) if isinstance(g, CorridorGap) else None)
        return [], None, None

    def with_scene(self, scene: Scene) -> Pichs:
        """The same planner (class, configurations) for a scene with other physics (its own
        EvalSim and ModeTable: both depend on the masses)."""
        return type(self)(scene, self.cfg, eval_cfg=self.evalsim.cfg)

    # ------------------------------------------------------------------------------------- search

    def budget(self) -> Budget:
        """A fresh budget from the configuration: time_limit_s from now, max_sim_calls rollouts."""
        return Budget.starting_now(self.cfg.time_limit_s, self.cfg.max_sim_calls)

    def plan(self, state: Scene | None = None, progress=None, budget: Budget | None = None,
             hint: list[PushTask] | None = None) -> SearchResult:
        """Algorithm 1 from `state` (the scene by default), within `budget` (default: a fresh one,
        `budget()`). `progress(dict)` is called per expansion. `hint`: the rest of a plan that the
        world departed from (a replan): validated again from `state` first (search/repair.py); when it
        still opens the corridor, that is the plan, else the search runs (with what is left), from
        `state` and from where the hint's pushes validated before the first failure leave the scene
        (its queue holds both: the plan it returns may start with those pushes)."""
        cfg = self.cfg
        t0 = time.perf_counter()
        budget = budget or self.budget()
        root = state or self.scene
        sims = expansions = 0
        self._mode_solves = 0
        self._failed: dict = {}  # _local_key -> trace index of the simulated failure
        hits0 = self.table.hits if self.table is not None else 0

        def done(status, node_plan, st, reason="", ranked=(), cost=None):
            return SearchResult(status, node_plan, st, time.perf_counter() - t0, sims, expansions, len(seen),
                                self._mode_solves, (self.table.hits - hits0) if self.table is not None else 0,
                                reason, list(ranked), trace, cost)

        trace: list[dict] = []

        seen: set = {state_key(root, cfg.pose_res_m, cfg.pose_res_rad)}
        q = self.goal_wccg(root).query(corridor=False)
        if q.connected:
            return done("already_clear", [], root, "the corridor exists", cost=0.0)
        if fixed_only_blocked(root, self.goal_width(root)):
            return done("infeasible", [], root, "fixed obstacles or walls block every corridor")
        if not (q.start_free and q.goal_free):  # a movable obstacle on the vehicle's start or goal disk
            return self.clear_ends(root, budget, progress)
        prefix = None
        if hint and cfg.repair:
            fixed, sims, prefix = repair(self, root, hint, budget)  # its rollouts count in the search's budget
            if fixed is not None:
                return fixed
        tie = itertools.count()
        ranked0 = self.gaps_to_open(root, q)
        if not ranked0:
            return done("infeasible", [], root, "no movable obstacle borders a frontier gap or lies in the corridor "
                                                "the fixed obstacles leave")
        heap = [_Node(cfg.heuristic_weight * (ranked0[0][1] + ranked0[0][2]), next(tie), 0.0, root, [], ranked0)]
        pkey = None if prefix is None else state_key(prefix.state, cfg.pose_res_m, cfg.pose_res_rad)
        if pkey is not None and pkey not in seen:
            seen.add(pkey)
            ranked = self.gaps_to_open(prefix.state, self.goal_wccg(prefix.state).query(corridor=False))
            if ranked:  # the repaired part of the hint: a node of its own, ranked as a child would be
                pid = next(tie)
                heapq.heappush(heap, _Node(prefix.chi + cfg.heuristic_weight * (ranked[0][1] + ranked[0][2]), pid,
                                           prefix.chi, prefix.state, list(prefix.tasks), ranked, 0, pid))
        # widening: a lane stops at its first validated push; (priority, tie, node, gap, lane, samples, route) of
        # lanes with candidates left, continued (next success, a new child) only once the queue runs dry
        reserve: list = []
        deep = False  # a node was left unexpanded at max_depth

        def add_children(node: _Node, g, lanes: list[Lane], samples, route) -> None:
            for ln in lanes:  # children in lane order: one validated push per obstacle and gap
                if cfg.widen and ln.k < len(ln.cands):  # candidates left (after its hit, or deferred: `_lane`):
                    # the lane goes on, all of them, once the queue runs dry
                    heapq.heappush(reserve, (node.f, next(tie), node, g, Lane(ln.name, ln.cands, ln.k, spare=ln.spare),
                                             samples, route))
                if ln.hit is None:
                    continue
                (it, mode, robots, other, escape), res, i_trace = ln.hit
                child = node.state.with_poses(res.final_poses)
                key = state_key(child, cfg.pose_res_m, cfg.pose_res_rad)
                if key in seen:
                    continue
                seen.add(key)
                chi = node.chi + res.time_s + cfg.alpha_s_per_J * res.effort
                plan = node.plan + [make_task(ln.name, (ln.name, other), it, mode, robots, res, g.beyond_side,
                                              route, escape)]
                sweep = push_sweep(node.state, child, plan[-1]) if self._idle_robots_possible(robots) else None
                cq = self.goal_wccg(child).query(corridor=False)
                if cq.start_free and cq.goal_free:  # else the push parked something on them
                    cid = next(tie)
                    trace[i_trace]["child"] = cid
                    if cq.connected:
                        heapq.heappush(heap, _Node(chi, cid, chi, child, plan, None, 0, cid, sweep))
                    else:
                        ranked = self.gaps_to_open(child, cq)
                        if ranked:
                            h = cfg.heuristic_weight * (ranked[0][1] + ranked[0][2])
                            heapq.heappush(heap, _Node(chi + h, cid, chi, child, plan, ranked, 0, cid, sweep))

        def expand(pool, node: _Node, g, lanes: list, samples, route) -> bool:
            """Roll the lanes out (search/lanes.py; Lanes, or functions that build them: roll_lanes builds
            them into `lanes`) and queue the children; False: out of budget."""
            nonlocal sims
            left = budget.sim_calls - sims
            used, stopped = roll_lanes(pool, node, lanes, samples, route, trace,
                                       lambda n: budget.out_of_time() or n >= left, left,
                                       cfg.rollouts_per_round, self._failed, self._local_key)
            sims += used
            if not stopped:
                add_children(node, g, lanes, samples, route)
            return not stopped

        def out_of_budget():
            why = "cancelled" if budget.cancelled() else "time limit" if sims < budget.sim_calls else "simulation budget"
            return done("budget_exhausted", [], root, why, ranked0)

        with RolloutPool(self, cfg.workers or available_cores()) as pool:
            while heap or reserve:
                if not heap:  # the queue ran dry: the best lane with candidates left looks for its next success
                    _, _, node, g, ln, samples, route = heapq.heappop(reserve)
                    if not expand(pool, node, g, [ln], samples, route):
                        return out_of_budget()
                    continue
                node = heapq.heappop(heap)
                if node.gaps is None:  # goal test on pop
                    staged, joints = self.staged(root, node.plan)
                    sims += joints
                    return done("success", staged, node.state, "corridor open", ranked0, node.chi)
                if len(node.plan) >= cfg.max_depth:
                    deep = True
                    continue
                # selective expansion: one gap per pop; the node returns with its next-ranked gap
                g = node.gaps[node.k][0]
                if node.k + 1 < min(len(node.gaps), cfg.gaps_per_node):
                    _, c, p = node.gaps[node.k + 1]
                    heapq.heappush(heap, _Node(node.chi + cfg.heuristic_weight * (c + p), next(tie), node.chi,
                                               node.state, node.plan, node.gaps, node.k + 1, node.nid, node.sweep))
                expansions += 1
                if progress is not None:
                    progress({"expansions": expansions, "sim_calls": sims, "depth": len(node.plan),
                              "elapsed_s": time.perf_counter() - t0})
                samples = far_side_samples(node.state, g.beyond_side, self.goal_width(node.state))
                route = list(g.route) if isinstance(g, CorridorGap) else None
                passage = self.opened_test(node.state, samples) if route is None else None
                if passage is not None and passage(node.state):
                    continue  # the face beyond it already joins the start's at W + margin: nothing to open there
                # built by roll_lanes, so that the first rollout runs while the other lanes are built
                lanes = [functools.partial(self._lane, node.state, name, g, samples, self._idle(node, name))
                         for name in g.movable]
                if not expand(pool, node, g, lanes, samples, route):
                    return out_of_budget()
                if cfg.chain_pushes and not any(ln.hit for ln in lanes):  # every push failed: clear their way
                    away = g.away if isinstance(g, CorridorGap) else None
                    its = [(n, intents_for_gap(node.state, node.state.obstacle(n), g, self.mode_cfg, away))
                           for n in g.movable]
                    for cg in chain_gaps(node.state, g, its, self.open_width(node.state), samples,
                                         cfg.chain_blockers):
                        b = cg.movable[0]
                        ln = self._lane(node.state, b, cg, None, self._idle(node, b))
                        if not expand(pool, node, cg, [ln], None, list(cg.route)):
                            return out_of_budget()
        within = f" within {cfg.max_depth} pushes" if deep else ""
        return done("infeasible", [], root, f"no validated push opens the way{within} (search space exhausted)",
                    ranked0)

    def _local_key(self, state: Scene, name: str, cand, route=None) -> tuple | None:
        """What a rollout of candidate `cand` for obstacle `name` depends on near it (the failure
        memo's key; None when the memo is off): the candidate (intent, mode, robots, goal; the
        `route` of its success test, a clearing push's own), and the poses (to 0.1 mm, 0.1 mrad)
        of the obstacle, of every movable obstacle within failure_memo_m of it and of every robot
        there that does not push."""
        R = self.cfg.failure_memo_m
        if R <= 0:
            return None
        it, mode, robots, other, escape = cand
        sa, cen, bound, index = gb.scene_arrays(state)
        i = index[name]
        d = np.hypot(*(cen - cen[i]).T) - bound - bound[i]  # bounding circles: a superset of those within R
        near = tuple(sorted((q.name, *np.round(q.pose, 4).tolist()) for q, di in zip(state.obstacles, d)
                            if q.movable and di <= R))
        idle = tuple(sorted((r.name, *np.round(r.pose[:2], 4).tolist()) for r in state.robots
                            if r.name not in robots and math.hypot(r.pose[0] - cen[i, 0], r.pose[1] - cen[i, 1])
                            <= R + bound[i] + r.radius))
        return (name, other, it.label, tuple(np.round(it.twist_W, 6).tolist()), tuple(robots),
                tuple(np.round(np.asarray(mode.points_B, float), 5).ravel().tolist()),
                None if escape is None else repr(escape), None if route is None else tuple(map(tuple, route)),
                near, idle)

    def staged(self, root: Scene, plan: list[PushTask]) -> tuple[list[PushTask], int]:
        """`plan` from `root` with its stages (`concurrent.stage_plan`; with concurrent_pushes off,
        unchanged) and the joint rollouts that took."""
        cfg = self.cfg
        if not cfg.concurrent_pushes or not plan:
            return plan, 0
        return stage_plan(root, plan, cfg.concurrent_margin_m, cfg.concurrent_joint_m, self.joint_ok,
                          self.open_width(root))

    def joint_ok(self, start: Scene, tasks: list[PushTask], tol_m: float = 0.1, tol_rad: float = 0.2) -> bool:
        """Whether one EvalSim rollout of `tasks` together from `start` (`EvalSim.rollout_joint`)
        reproduces each one's validated push: every push succeeds and leaves its obstacle within
        tol_m and tol_rad of the pose the plan predicted for it."""
        pushes = [JointPush(t.obstacle, tuple(t.twist_W), tuple(t.robots), tuple(t.contacts_B), tuple(t.gap),
                            self.task_opened(start, t)) for t in tasks]
        for t, r in zip(tasks, self.evalsim.rollout_joint(pushes, start)):
            want, got = t.predicted["poses"][t.obstacle], r.final_poses[t.obstacle]
            if not r.success or math.dist(want[:2], got[:2]) > tol_m or \
                    abs(geo.wrap_angle(want[2] - got[2])) > tol_rad:
                return False
        return True

    def rollout_job(self, state: Scene, name: str, twist_W, mode, robots: list[str], other: str,
                    samples: np.ndarray | None, escape: Escape | None = None, route=None) -> EvalResult:
        """One EvalSim rollout of a search candidate (a RolloutPool job: plain, picklable arguments)."""
        return self.evalsim.rollout(name, np.array(twist_W), mode, robots, (name, other), state=state,
                                    opened=self.opened_test(state, samples, escape, route, name))

    def clear_ends(self, root: Scene, budget: Budget, progress=None) -> SearchResult:
        """Push the movable obstacles off the vehicle's start and goal disks first (they may land
        there in execution; the WCCG has no start face then), each obstacle within half the goal
        width of an end out to W/2 + margin/2 of it, validated by EvalSim; then plan from there
        (this planner's `plan`, with what is left of `budget`). The plan starts with those pushes.
        Out of budget on the way: budget_exhausted; an obstacle no push takes off, or one pushed
        onto an end: infeasible, naming it."""
        t0 = time.perf_counter()
        R = 0.5 * self.goal_width(root)
        clear = root.vehicle.radius + self.evalsim.cfg.safety_margin_m / 2
        s, tasks, sims = root, [], 0

        def result(status: str, reason: str) -> SearchResult:
            return SearchResult(status, [], root, time.perf_counter() - t0, sims, len(tasks), len(tasks) + 1,
                                reason=reason)

        with RolloutPool(self, self.cfg.workers or available_cores()) as pool:  # as the search's rounds
            for key, end in (("start", root.vehicle.start), ("goal", root.vehicle.goal)):
                route = [tuple(end), (end[0] + 1e-3, end[1])]
                for o in root.obstacles:
                    o = s.obstacle(o.name)
                    if not o.movable or geo.footprint(o).distance(shapely.Point(end)) >= R:
                        continue
                    out, n = push_out(self.evalsim, self.mode_cfg, s, o, route, clear, stop=budget.out_of_time,
                                      max_sims=budget.sim_calls - sims, pool=pool,
                                      per_round=self.cfg.rollouts_per_round)
                    sims += n
                    if out is None:
                        if budget.out_of_time() or sims >= budget.sim_calls:
                            return result("budget_exhausted", "cancelled" if budget.cancelled() else
                                          "time limit" if budget.out_of_time() else "simulation budget")
                        return result("infeasible",
                                      f"{o.name} sits on the vehicle's {key} disk and could not be pushed off")
                    it, mode, robots, res = out
                    tasks.append(make_task(o.name, (o.name, o.name), it, mode, robots, res, route=route))
                    s = s.with_poses(res.final_poses)
        q = self.goal_wccg(s).query(corridor=False)
        if not (q.start_free and q.goal_free):
            key, end = ("start", s.vehicle.start) if not q.start_free else ("goal", s.vehicle.goal)
            on = [o.name for o in s.obstacles if geo.footprint(o).distance(shapely.Point(end)) < R]
            return result("infeasible", f"pushing obstacles off the vehicle's start and goal disks left "
                                        f"{', '.join(on) or 'an obstacle'} on its {key} disk")
        rest = self.plan(state=s, progress=progress, budget=budget.spent(sims))
        ok = rest.status in ("success", "already_clear")
        pre = plan_cost(tasks, self.cfg.alpha_s_per_J)
        return replace(rest, plan=tasks + rest.plan if ok else [],
                       cost=rest.cost + pre if ok and rest.cost is not None and pre is not None else None,
                       status="success" if rest.status == "already_clear" else rest.status,
                       planning_time_s=time.perf_counter() - t0, sim_calls=rest.sim_calls + sims,
                       expansions=rest.expansions + len(tasks), visited=rest.visited + len(tasks))

    def task_opened(self, state: Scene, task: PushTask):
        """The push-success test of a plan's task in `state` (used by execution), as the search's
        rollout had it (`opened_test`): off the route for a route task, the escape's distance
        travelled, the gap's far face joined; None: the gap width alone decides."""
        samples = None if task.beyond_side is None or task.escape is not None else \
            far_side_samples(state, task.beyond_side, self.goal_width(state))
        return self.opened_test(state, samples, task.escape, task.route, task.obstacle)

    def opened_test(self, state: Scene, samples: np.ndarray | None, escape: Escape | None = None, route=None,
                    name: str | None = None):
        """EvalSim's second success test for a push of obstacle `name` in `state`: any of the face
        beyond its gap (`samples`, from far_side_samples) joining the start's face at W + margin, the
        `escape` reached (a push along a passage: instead of the face test, which a push along the
        passage meets as soon as the start's face has followed the obstacle into it), the obstacle
        off the `route` polyline by W/2 + margin/2 (a corridor gap's, or a push off the vehicle's
        start or goal disk). None when there is none of them (`samples` None: a side plugged by
        further obstacles; the gap width decides)."""
        tests = []
        if samples is not None and len(samples) and escape is None:
            tests.append(PassageTest(state, samples, self.open_width(state)))  # keeps its clearance graph between checks
        if escape is not None:
            tests.append(escape.reached)
        if route is not None:
            line = shapely.LineString(route)
            clear = state.vehicle.radius + self.evalsim.cfg.safety_margin_m / 2
            tests.append(lambda s: geo.footprint(s.obstacle(name)).distance(line) >= clear)
        if not tests:
            return None
        return tests[0] if len(tests) == 1 else (lambda s: any(t(s) for t in tests))

    def _idle_robots_possible(self, robots) -> bool:
        """Whether, after a push by `robots`, the next push could prefer idle robots (`_idle`)."""
        return self.cfg.concurrent_pushes and self.cfg.idle_slack_m >= 0 and len(robots) < len(self.scene.robots)

    def _idle(self, node: _Node, name: str) -> tuple[tuple[str, ...], float, Sweep | None]:
        """(the robots a push of `name` from `node` prefers, the slack [m]: `assign_robots`, the last
        push's sweep): those that did not push last, when that push did not move `name` (they could
        travel to it while it ran: with concurrent_pushes on, the execution sends them), and
        idle_slack_m plus the distance they cover meanwhile; else none."""
        w = node.sweep  # set only when `_idle_robots_possible`
        if w is None or name in w.moved:
            return (), 0.0, None
        slack = self.cfg.idle_slack_m + self.evalsim.cfg.transit.speed_mps * node.plan[-1].predicted["time_s"]
        return tuple(r.name for r in node.state.robots if r.name not in w.robots), slack, w

    def _mode_robots(self, state: Scene, o, mode, prefer: tuple) -> list[str]:
        """The robots of `mode` (`mode_robots`): from `prefer` (`_idle`) when they are near enough and
        can wait clear of the last push's sweep, else the nearest."""
        robots, slack, sweep = prefer
        if robots:
            chosen = mode_robots(state, o, mode, self.mode_cfg.standoff_m, prefer=robots, slack_m=slack)
            if set(chosen) <= set(robots):
                pre, _ = ct.team_precontact_W(state, o, chosen, mode.points_B, mode.normals_B, self.mode_cfg.standoff_m)
                if waits_clear(state, [sweep], o.name, pre, self.cfg.concurrent_margin_m):
                    return chosen
        return mode_robots(state, o, mode, self.mode_cfg.standoff_m)

    def _lane(self, state: Scene, name: str, g: FrontierGap, samples: np.ndarray | None,
              prefer: tuple = ((), 0.0, None)) -> Lane:
        """The lane of `name`'s candidates (`_candidates`) for an expansion of `g`: with defer_unbalanced
        and widen, it stops before the candidates whose mode does not balance the friction (they come
        last), which wait for the widening (`plan`: a lane without a success goes into its reserve)."""
        cands = self._candidates(state, name, g, samples, prefer)
        end = sum(bool(c[1].feasible) for c in cands) if self.cfg.defer_unbalanced and self.cfg.widen else None
        return Lane(name, cands, end=end)

    def _candidates(self, state: Scene, name: str, g: FrontierGap, samples: np.ndarray | None,
                    prefer: tuple = ((), 0.0, None)):
        """(intent, mode, robots, other side, escape) for pushing `name` to open `g`: the intents
        (modes/; a corridor gap's intents turn about its `away` direction) with the modes their order
        needs (`modes.intents.modes_in_key_order`), ordered: modes
        that balance the friction first, then by the kinematic look-ahead (shortest travel that
        opens the gap at W + margin; for an obstacle boxed in by fixed geometry, a translation
        along the passage takes its escape distance instead, with that `Escape` as its goal), then
        those that cannot move at all (a fixed obstacle or the wall right in the way: `walled`)
        last, then those that open it in none: by how far the obstacle gets from the gap before it
        touches anything (`free_widening`, in steps of partial_widening_m, 0.1 m: what a push cut
        short still widens),
        most first, then J_MF; the first `modes_per_obstacle` of them. Robots from `prefer` = (robots,
        slack [m], the last push's sweep: `_idle`) where they are not more than the slack farther
        and can wait at their pre-contact poses clear of that sweep (`concurrent.waits_clear`)."""
        o = state.obstacle(name)
        other = g.other(name)
        away = g.away if isinstance(g, CorridorGap) else None
        try:
            intents = intents_for_gap(state, o, g, self.mode_cfg, away)
        except PichsError:
            return []
        width = self.open_width(state)
        twists = [it.twist_W for it in intents]
        dist = opening_distances(state, name, g, twists, width, samples)
        # beyond the passage's end, room for a robot to pass behind the obstacle (and push it aside next)
        behind = max(2 * (r.radius + TRANSIT_MARGIN_M) for r in state.robots) + self.mode_cfg.standoff_m
        escapes = [escape_for(state, name, t, width, self.cfg.escape_step_m, self.cfg.escape_reach_m, behind)
                   for t in twists]
        dist = [e.distance_m if e is not None else d for d, e in zip(dist, escapes)]
        stuck = [walled(state, name, t) for t in twists]
        a_W = opening_direction(g, name) if away is None else np.asarray(away, float)
        step = self.evalsim.cfg.partial_widening_m  # what a push cut short must widen to count
        room = [0.0 if math.isfinite(d) else round(free_widening(state, name, t, a_W) / step)
                for d, t in zip(dist, twists)]
        misses = self.table.misses if self.table is not None else 0
        try:
            modes, tried = modes_in_key_order(state, o, intents, [(d, s, -r) for d, s, r in zip(dist, stuck, room)],
                                       self.cfg.modes_per_obstacle, self.mode_cfg, self.table)
        except PichsError:  # anything but an intent without a mode (InfeasibleModeError): no candidates
            return []
        self._mode_solves += (self.table.misses - misses) if self.table is not None else tried  # fresh solves
        order = sorted(modes, key=lambda i: (not modes[i].feasible, dist[i], stuck[i], -room[i], modes[i].J_MF, i))
        out = []
        for i in order[:self.cfg.modes_per_obstacle]:
            it, mode = intents[i], modes[i]
            if len(mode.contacts) > len(state.robots):
                continue
            out.append((it, mode, self._mode_robots(state, o, mode, prefer), other, escapes[i]))
        return out
