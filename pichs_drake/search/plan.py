"""What a search returns and spends: the plan's push tasks, the result with its counts, and the
budget (a wall-clock deadline and simulation calls) that every planner honours."""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from pichs_drake.evalsim.rollout import EvalResult
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.search.escape import Escape
from pichs_drake.wccg.graph import FrontierGap


@dataclass(frozen=True)
class Budget:
    """What a search may still spend: until `deadline_s` (a time.perf_counter() reading [s]) and
    `sim_calls` EvalSim rollouts, unless `cancel()` says stop first (the execution's planner worker
    after an e-stop). Passed down explicitly, so a planner holds no budget of its own. Every planner
    checks `out_of_time()` between rollouts, so a cancelled search ends within one batch of rollouts."""

    deadline_s: float
    sim_calls: int
    cancel: Callable[[], bool] | None = None  # True: stop now (the result is budget_exhausted, "cancelled")

    @staticmethod
    def starting_now(time_limit_s: float, sim_calls: int, cancel: Callable[[], bool] | None = None) -> "Budget":
        """A budget of `time_limit_s` [s] from now and `sim_calls` rollouts (`cancel`: see the class)."""
        return Budget(time.perf_counter() + time_limit_s, int(sim_calls), cancel)

    def cancelled(self) -> bool:
        """The caller asked the search to stop."""
        return self.cancel is not None and bool(self.cancel())

    def out_of_time(self) -> bool:
        """The deadline has passed, or the search was cancelled."""
        return time.perf_counter() > self.deadline_s or self.cancelled()

    def spent(self, sim_calls: int) -> "Budget":
        """What is left after `sim_calls` more rollouts (the deadline stays)."""
        return replace(self, sim_calls=max(0, self.sim_calls - int(sim_calls)))


@dataclass
class PushTask:
    """One push of a plan, as it was validated in EvalSim."""

    gap: tuple[str, str]  # the passage it opens (obstacle, other side)
    obstacle: str
    intent: str
    twist_W: tuple[float, float, float]  # [m/s, m/s, rad/s]
    robots: list[str]
    contacts_B: list[tuple[tuple[float, float], tuple[float, float]]]  # (p_B, n_B) per robot
    transit: dict[str, list[tuple[float, float]]]  # robot -> waypoints [m]
    predicted: dict  # gap_width_before/after [m], time_s, effort [J], poses {name: [x, y, theta]}
    beyond_side: tuple[float, float] | None = None  # a free point beyond the gap [m]
    route: list[tuple[float, float]] | None = None  # the route the obstacle must leave [m] (sl-push, a push
    # off the vehicle's start or goal disk, a corridor gap's: the fixed obstacles' corridor)
    escape: Escape | None = None  # a push along a passage: the distance the obstacle must travel
    stage: int | None = None  # the plan's stage it runs in (search/concurrent.py: the pushes of one stage run
    # at the same time, each with its own sub-team); None: one after another, as planned
    ahead: bool = False  # its robots can travel to their pre-contact poses while the stage before runs
    # (search/concurrent.py `waits_clear`): its transit overlaps that stage

    def to_json(self) -> dict:
        """JSON-ready dict (the `plan` entries of `pichs plan --json`)."""
        return {"gap": list(self.gap), "obstacle": self.obstacle, "intent": self.intent,
                "twist_W": [float(x) for x in self.twist_W], "robots": list(self.robots),
                "contacts_B": [[list(map(float, p)), list(map(float, n))] for p, n in self.contacts_B],
                "transit": {k: [list(map(float, q)) for q in v] for k, v in self.transit.items()},
                "predicted": self.predicted,
                "beyond_side": None if self.beyond_side is None else list(map(float, self.beyond_side)),
                "route": None if self.route is None else [list(map(float, q)) for q in self.route],
                "escape": None if self.escape is None else self.escape.to_json(),
                "stage": self.stage, "ahead": self.ahead}


@dataclass
class SearchResult:
    """A search's outcome: status, the plan and its predicted end state, and the counts."""

    status: str  # success | already_clear | infeasible | budget_exhausted
    plan: list[PushTask]
    state: Scene  # the predicted state at the end of the plan (the start when none)
    planning_time_s: float
    sim_calls: int
    expansions: int
    visited: int
    mode_solves: int = 0
    table_hits: int = 0
    reason: str = ""
    ranked: list[tuple[FrontierGap, float, float]] = field(default_factory=list)  # root: (gap, C, C_pre)
    trace: list[dict] = field(default_factory=list)  # every rollout: node, child, gap, obstacle, intent, outcome
    # (and `spare`: rolled out beside an earlier candidate of its obstacle that succeeded; not used)
    cost: float | None = None  # [s] PICHS: the goal node's chi (unrounded), plus that of its pushes off the
    # vehicle's start or goal disk; None for the other planners (`plan_cost` gives theirs from the tasks)

    @property
    def pushes(self) -> int:
        """Pushes in the plan."""
        return len(self.plan)

    @property
    def plan_time_s(self) -> float:
        """The plan's predicted time [s] (transit + push + settle): the sum over its stages of each
        stage's longest push (`plan_time_s`); pushes without a stage count one after another."""
        return plan_time_s(self.plan)


def plan_time_s(plan: list[PushTask]) -> float:
    """The predicted time [s] of `plan`: pushes of one stage (the same `stage`, consecutive) run at
    the same time and take the longest of them; the stages and the pushes without one, one after
    another. A push marked `ahead` travels while the stage before runs: its transit (up to that
    stage's time) is not counted again. Pushes not simulated (no predicted time) count 0."""
    total, prev = 0.0, 0.0
    for group in stages(plan):
        took = [float(t.predicted.get("time_s") or 0.0)
                - (min(float(t.predicted.get("transit_s") or 0.0), prev) if t.ahead else 0.0) for t in group]
        prev = max(took)
        total += prev
    return total


def stages(plan: list[PushTask]) -> list[list[PushTask]]:
    """The plan's consecutive pushes grouped by stage (a push without one is a stage of its own)."""
    out: list[list[PushTask]] = []
    for t in plan:
        if out and t.stage is not None and out[-1][-1].stage == t.stage:
            out[-1].append(t)
        else:
            out.append([t])
    return out


def plan_cost(plan: list[PushTask], alpha_s_per_J: float) -> float | None:
    """A plan's cost chi [s] as the search counts it (chi' = chi + dT + alpha dJ per push): the
    sum of its tasks' predicted time_s plus alpha_s_per_J times their predicted effort [J]. 0 for
    an empty plan; None when a task has no EvalSim prediction (rec-namo's displacements)."""
    total = 0.0
    for t in plan:
        dt, dj = t.predicted.get("time_s"), t.predicted.get("effort")
        if dt is None or dj is None:
            return None
        total += float(dt) + alpha_s_per_J * float(dj)
    return total


def state_key(scene: Scene, res_m: float, res_rad: float) -> tuple:
    """Movable obstacles' poses rounded: two states with equal keys are the same for the search."""
    return tuple((o.name, round(o.pose[0] / res_m), round(o.pose[1] / res_m),
                  round(geo.wrap_angle(o.pose[2]) / res_rad)) for o in scene.obstacles if o.movable)


def make_task(name: str, gap: tuple[str, str], intent, mode, robots: list[str], res: EvalResult | None,
              beyond=None, route=None, escape: Escape | None = None) -> PushTask:
    """The plan entry for pushing `name` with `mode` along `intent`, as rollout `res` validated it
    (None: not simulated, rec-namo), with its success tests (`beyond`, `route`, `escape`: see
    Pichs.opened_test)."""
    return PushTask(
        gap=gap, obstacle=name, intent=intent.label, twist_W=tuple(intent.twist_W), robots=list(robots),
        contacts_B=[(tuple(map(float, p)), tuple(map(float, n))) for p, n in zip(mode.points_B, mode.normals_B)],
        transit={k: [tuple(map(float, q)) for q in v] for k, v in res.transit.items()} if res is not None else {},
        predicted=({} if res is None else
                   {"gap_width_before": round(res.gap_width_before, 4), "gap_width_after": round(res.gap_width_after, 4),
                    "time_s": round(res.time_s, 3), "transit_s": round(res.transit_s, 3), "effort": round(res.effort, 3),
                    "poses": {k: [round(float(x), 4) for x in v] for k, v in res.final_poses.items()}}),
        beyond_side=None if beyond is None else tuple(map(float, beyond)), route=route, escape=escape)
