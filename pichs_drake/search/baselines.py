"""The paper's baselines, each a real planner whose plan runs in the same world as PICHS (same
EvalSim, success test, execution and vehicle drive: `apps.plan.run_plan`), under the same rules
(the budget's time limit and simulation cap, checked before each round of rollouts; the rollouts
`rollouts_per_round` at a time in a RolloutPool of `workers` processes, read in order: the first
success in order counts and every rollout counts as a simulation call, as in PICHS's expansions).

* `dfs-wccg`: simulation-in-the-loop depth-first search over the WCCG's frontier gaps, in the
  order the WCCG lists them, with a fixed set of pushes per adjacent obstacle: one robot at the
  middle of the face whose normal best matches each of four directions (away from the gap's other
  side, +-90 degrees, towards it). No ranking, no optimised modes, no ModeTable.
* `sl-push`: a route from start to goal ignoring the movable obstacles (the W-corridor among the
  fixed ones, straight when nothing fixed is in the way); the movable obstacles that intrude on
  its W-wide swept band are pushed out of it one by one, in order along the route, perpendicular
  to the route (the side their centre is on first, then the other), each push validated by
  EvalSim.
* `rec-namo`: NAMO-style: repeatedly take the narrowest frontier gap, displace its lightest
  movable obstacle geometrically away from the other side by the missing width (checking only that
  it lands free and that the robots can reach it), until the WCCG connects; no physics
  validation (0 simulation calls). The displacements become push tasks executed in the world.
"""
from __future__ import annotations

import math
import time

import numpy as np
import shapely

from pichs_drake.errors import InfeasibleModeError, PichsError
from pichs_drake.evalsim.pool import RolloutPool, available_cores
from pichs_drake.modes import contacts as ct
from pichs_drake.modes import mechanics as mech
from pichs_drake.modes.intents import opening_direction
from pichs_drake.modes.report import mode_robots
from pichs_drake.modes.solve import Mode, solve_mode
from pichs_drake.modes.transit import TransitPlanner, plan_team_transit
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Obstacle, Scene
from pichs_drake.search.corridor_gaps import fixed_corridor
from pichs_drake.search.lookahead import far_side_samples, moved_pose
from pichs_drake.search.pichs import Pichs, fixed_only_blocked
from pichs_drake.search.plan import Budget, SearchResult, make_task, state_key
from pichs_drake.search.push_out import intent_along, push_out


def centred_mode(scene: Scene, o: Obstacle, d_W: np.ndarray, standoff_m: float) -> Mode:
    """One robot at the middle of the face whose inward normal best matches direction d_W (a fixed
    push primitive, no optimisation). Raises InfeasibleModeError when no such contact is reachable."""
    cand = ct.boundary_candidates(o, 0.1, 100)
    d_B = mech.twist_to_body(np.array([d_W[0], d_W[1], 0.0]), o.pose[2])[:2]
    r = max(rb.radius for rb in scene.robots)
    ok = ct.reachable_mask(scene, o, cand, r, standoff_m)
    align = cand.n_B @ d_B
    lateral = np.abs(cand.p_B @ np.array([-d_B[1], d_B[0]]))
    score = np.where(ok & (align > 0.7), lateral - align, np.inf)
    i = int(np.argmin(score))
    if not np.isfinite(score[i]):
        raise InfeasibleModeError(f"no reachable face of {o.name} pushes along {list(np.round(d_W, 2))}")
    v_B = np.array([*(0.3 * d_B), 0.0])
    return Mode(obstacle=o.name, twist_B=tuple(v_B), contacts=(i,), points_B=cand.p_B[[i]], normals_B=cand.n_B[[i]],
                forces_B=np.zeros((1, 2)), J_F=0.0, J_MF=0.0, friction_B=np.zeros(3))


class _Baseline(Pichs):
    """Shares EvalSim, the success tests and the budgets with PICHS; overrides `plan`. A replan's
    `hint` (the rest of the plan, PICHS's repair) is ignored: a baseline always plans afresh."""

    def _result(self, status, plan, state, t0, sims, expansions, visited, reason="") -> SearchResult:
        return SearchResult(status, plan, state, time.perf_counter() - t0, sims, expansions, visited, reason=reason)

    def _begin(self, state: Scene | None, budget: Budget | None):
        """(t0, root state, budget, a finished result or None) for the start of a plan."""
        t0 = time.perf_counter()
        root = state or self.scene
        budget = budget or self.budget()
        return t0, root, budget, self._trivial(root, t0, budget)

    def _trivial(self, root: Scene, t0: float, budget: Budget) -> SearchResult | None:
        q = self.goal_wccg(root).query(corridor=False)
        if q.connected:
            return self._result("already_clear", [], root, t0, 0, 0, 1, "the corridor exists")
        if fixed_only_blocked(root, self.goal_width(root)):
            return self._result("infeasible", [], root, t0, 0, 0, 1, "fixed obstacles or walls block every corridor")
        if not (q.start_free and q.goal_free):  # the same first pushes as PICHS's, then this planner
            return self.clear_ends(root, budget)
        return None


class DfsWccg(_Baseline):
    """dfs-wccg: depth-first over frontier gaps in WCCG order, fixed centred pushes, EvalSim-validated."""

    DIRECTIONS_DEG = (0.0, 90.0, -90.0, 180.0)  # relative to "away from the gap's other side"

    def plan(self, state: Scene | None = None, progress=None, budget: Budget | None = None,
             hint=None) -> SearchResult:
        """Depth-first search from `state` (the scene by default) within `budget`."""
        t0, root, budget, done = self._begin(state, budget)
        if done is not None:
            return done
        cfg = self.cfg
        stats = {"sims": 0, "exp": 0}
        seen: set = set()

        def check_budget() -> None:
            if budget.out_of_time() or stats["sims"] >= budget.sim_calls:
                raise TimeoutError

        def dfs(s: Scene, plan: list) -> list | None:
            check_budget()
            q = self.goal_wccg(s).query(corridor=False)
            if q.connected:
                return plan
            if len(plan) >= cfg.max_depth:
                return None
            stats["exp"] += 1
            for g in q.frontier_gaps:
                samples = far_side_samples(s, g.beyond_side, self.goal_width(s))
                for name in g.movable:
                    o = s.obstacle(name)
                    other = g.other(name)
                    away = opening_direction(g, name)
                    cands = []  # (intent, mode, robots) per fixed direction with a reachable face
                    for deg in self.DIRECTIONS_DEG:
                        d = geo.rotate(away, math.radians(deg))
                        try:
                            mode = centred_mode(s, o, d, self.mode_cfg.standoff_m)
                        except PichsError:
                            continue
                        cands.append((intent_along(o, d, f"fixed{deg:+.0f}deg"), mode,
                                      mode_robots(s, o, mode, self.mode_cfg.standoff_m)))
                    results: list = []  # rolled out rollouts_per_round at a time, read in order
                    for i, (it, mode, robots) in enumerate(cands):
                        if i == len(results):
                            check_budget()  # before each round: a node has up to 4 per obstacle and gap
                            n = max(1, min(cfg.rollouts_per_round, budget.sim_calls - stats["sims"]))
                            batch = cands[i:i + n]
                            got = pool.map([(s, name, tuple(c[0].twist_W), c[1], c[2], other, samples, None, None)
                                            for c in batch])
                            stats["sims"] += sum(r.simulated for r in got)
                            results += got
                        res = results[i]
                        if not res.success:
                            continue
                        child = s.with_poses(res.final_poses)
                        key = state_key(child, cfg.pose_res_m, cfg.pose_res_rad)
                        if key in seen or not self.goal_wccg(child).query(corridor=False).start_free:
                            continue
                        seen.add(key)
                        out = dfs(child, plan + [make_task(name, (name, other), it, mode, robots, res, g.beyond_side)])
                        if out is not None:
                            return out
            return None

        try:
            with RolloutPool(self, cfg.workers or available_cores()) as pool:  # the rounds PICHS rolls out
                plan = dfs(root, [])
        except TimeoutError:
            return self._result("budget_exhausted", [], root, t0, stats["sims"], stats["exp"], len(seen), "budget")
        if plan is None:
            return self._result("infeasible", [], root, t0, stats["sims"], stats["exp"], len(seen), "exhausted")
        end = root.with_poses(plan[-1].predicted["poses"]) if plan else root
        return self._result("success", plan, end, t0, stats["sims"], stats["exp"], len(seen), "corridor open")


def swept_route(scene: Scene) -> list[tuple[float, float]]:
    """The vehicle's route ignoring movable obstacles: the corridor among the fixed ones."""
    route = fixed_corridor(scene, scene.vehicle.width)
    return route if route else [tuple(scene.vehicle.start), tuple(scene.vehicle.goal)]


class SlPush(_Baseline):
    """sl-push: clear the route's W-wide band, obstacle by obstacle in route order."""

    #: push directions tried per intruder, relative to "straight away from the route" (degrees);
    #: then the other side. An intruder none of them clears waits for a later pass.
    SIDE_ANGLES_DEG = (0.0, 45.0, -45.0)

    def plan(self, state: Scene | None = None, progress=None, budget: Budget | None = None,
             hint=None) -> SearchResult:
        """Push each intruding obstacle out of the band (validated by EvalSim), in route order; one
        that cannot be pushed out now is retried after the others moved; infeasible when a whole
        pass clears none."""
        t0, root, budget, done = self._begin(state, budget)
        if done is not None:
            return done
        route = swept_route(root)
        line = shapely.LineString(route)
        clear = root.vehicle.radius + self.evalsim.cfg.safety_margin_m / 2  # = the pool's route test
        waiting = [o.name for o in sorted((o for o in root.obstacles if o.movable and
                                           geo.footprint(o).distance(line) < clear),
                                          key=lambda o: line.project(shapely.Point(o.pose[:2])))]
        with RolloutPool(self, self.cfg.workers or available_cores()) as pool:  # the rounds PICHS rolls out
            return self._clear_band(root, t0, budget, route, line, clear, waiting, pool)

    def _clear_band(self, root, t0, budget, route, line, clear, waiting, pool) -> SearchResult:
        """`plan`'s passes over the intruders `waiting`, their rollouts in `pool`."""
        s, plan, sims, passes = root, [], 0, 0
        while waiting:
            passes += 1
            left = []
            for name in waiting:
                o = s.obstacle(name)
                if geo.footprint(o).distance(line) >= clear:
                    continue  # an earlier push moved it out already
                if budget.out_of_time() or sims >= budget.sim_calls:
                    return self._result("budget_exhausted", [], root, t0, sims, len(plan), len(plan) + passes, "budget")
                out, n = push_out(self.evalsim, self.mode_cfg, s, o, route, clear, self.SIDE_ANGLES_DEG,
                                  stop=budget.out_of_time, max_sims=budget.sim_calls - sims, pool=pool,
                                  per_round=self.cfg.rollouts_per_round)
                sims += n
                if out is None:
                    left.append(name)
                else:
                    it, mode, robots, res = out
                    plan.append(make_task(name, (name, name), it, mode, robots, res, route=route))
                    s = s.with_poses(res.final_poses)
            if left and (budget.out_of_time() or sims >= budget.sim_calls):  # a push_out cut short by a limit
                return self._result("budget_exhausted", [], root, t0, sims, len(plan), len(plan) + passes, "budget")
            if len(left) == len(waiting):
                return self._result("infeasible", [], root, t0, sims, len(plan), len(plan) + passes,
                                    f"{', '.join(left)} could not be pushed out of the route")
            waiting = left
        status = "success" if self.goal_wccg(s).query(corridor=False).connected else "infeasible"
        return self._result(status, plan if status == "success" else [], s, t0, sims, len(plan), len(plan) + passes,
                            "route cleared" if status == "success" else "route cleared, corridor still closed")


class RecNamo(_Baseline):
    """rec-namo: geometric displacements of the narrowest gaps' lightest obstacles, no physics."""

    def clear_ends(self, root: Scene, budget: Budget, progress=None) -> SearchResult:
        """No physics here, so no validated push off the start or goal disk: infeasible."""
        return self._result("infeasible", [], root, time.perf_counter(), 0, 0, 1,
                            "an obstacle sits on the vehicle's start or goal disk")

    def plan(self, state: Scene | None = None, progress=None, budget: Budget | None = None,
             hint=None) -> SearchResult:
        """Displace obstacles geometrically until the WCCG connects (0 simulation calls)."""
        t0, root, budget, done = self._begin(state, budget)
        if done is not None:
            return done
        s, plan, tried = root, [], 0
        margin = self.evalsim.cfg.safety_margin_m
        while len(plan) < self.cfg.max_depth:
            q = self.goal_wccg(s).query(corridor=False)
            if q.connected:
                end = s
                return self._result("success", plan, end, t0, 0, tried, len(plan) + 1, "corridor open (geometric)")
            if budget.out_of_time():
                return self._result("budget_exhausted", [], root, t0, 0, tried, len(plan) + 1, "time limit")
            step = None
            for g in sorted((g for g in q.frontier_gaps if g.movable), key=lambda g: g.width):
                for name in sorted(g.movable, key=lambda n: s.obstacle(n).mass):
                    tried += 1
                    step = self._displace(s, g, name, s.vehicle.width + margin - g.width + 0.05)
                    if step is not None:
                        break
                if step is not None:
                    break
            if step is None:
                return self._result("infeasible", [], root, t0, 0, tried, len(plan) + 1, "no free displacement")
            s, task = step
            plan.append(task)
        return self._result("budget_exhausted", [], root, t0, 0, tried, len(plan) + 1, "depth limit")

    def _displace(self, s: Scene, g, name: str, dist_m: float):
        """Move `name` away from the gap's other side by dist_m if it lands free and robots can
        reach the push; returns (new state, task) or None."""
        o = s.obstacle(name)
        other = g.other(name)
        d = opening_direction(g, name)
        for deg in (0.0, 30.0, -30.0, 90.0, -90.0):
            u = geo.rotate(d, math.radians(deg))
            it = intent_along(o, u, f"namo{deg:+.0f}deg")
            pose = moved_pose(o.pose, it.twist_W, dist_m)
            fp = geo.footprint(o, pose)
            X, Y = s.workspace.size
            if not shapely.box(0, 0, X, Y).contains(fp):
                continue
            if any(fp.intersects(geo.footprint(p)) for p in s.obstacles if p.name != name):
                continue
            v = s.vehicle
            if fp.distance(shapely.Point(v.start)) < v.radius or fp.distance(shapely.Point(v.goal)) < v.radius:
                continue
            try:
                mode = solve_mode(s, o, np.array(it.twist_B), self.mode_cfg)
                robots = mode_robots(s, o, mode, self.mode_cfg.standoff_m)
                pre, _ = ct.team_precontact_W(s, o, robots, mode.points_B, mode.normals_B, self.mode_cfg.standoff_m)
                paths = plan_team_transit(s, pre, planner=TransitPlanner(s, self.evalsim.cfg.transit))
            except PichsError:
                continue
            new = s.with_poses({name: pose})
            task = make_task(name, (name, other), it, mode, robots, None, g.beyond_side)
            task.transit = {k: [tuple(map(float, q)) for q in p.points] for k, p in paths.items()}
            task.predicted = {"gap_width_before": round(g.width, 4), "gap_width_after": None, "time_s": None,
                              "effort": None, "poses": {name: [round(float(x), 4) for x in pose]}}
            return new, task
        return None


PLANNERS = {"pichs": Pichs, "dfs-wccg": DfsWccg, "sl-push": SlPush, "rec-namo": RecNamo}
