"""The search's configuration (controllers/search.yaml): budgets, costs, the rollout rounds and the
switches of the search's rules. Its own module so that what configures the search is read apart
from the search (search/pichs.py, which re-exports it)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SearchConfig:
    """controllers/search.yaml"""

    time_limit_s: float = 100.0  # [s] planning budget (wall time)
    max_sim_calls: int = 5000  # [-] simulation budget (EvalSim rollouts): far above what the time limit
    # allows (0.1-0.3 s a rollout), so the time limit is the budget, as in the paper
    gaps_per_node: int = 8  # [-] ranked frontier gaps a node may expand (best first, one per pop)
    alpha_s_per_J: float = 0.02  # [s/J] weight of effort in the cost: chi' = chi + dT + alpha dJ
    heuristic_weight: float = 4.0  # [-] f = chi + weight * min_g Cost(g) (1: the paper's; more dives deeper sooner)
    presearch: bool = True  # [-] add C_pre (cost to go beyond the gap) to the gap ranking
    mode_table: bool = True  # [-] reuse modes through a ModeTable
    pose_res_m: float = 0.05  # [m] states closer than this (and pose_res_rad) are the same state
    pose_res_rad: float = 0.1  # [rad]
    max_depth: int = 24  # [-] pushes in one plan at most (clutter of 30-45 obstacles takes 10-15)
    rollouts_per_round: int = 2  # [-] candidates rolled out side by side in each round of an expansion (read in
    # order: the plan depends on this, not on the machine)
    workers: int = 0  # [-] processes that run a round's rollouts (this one and workers - 1 forked ones); 0: one per core
    modes_per_obstacle: int = 3  # [-] (intent, mode) candidates simulated per obstacle and gap, at most
    grid_m: float = 0.1  # [m] presearch grid
    vehicle_speed_mps: float = 0.4  # [m/s] the vehicle's cruise speed: its drive in the execution, and the
    # presearch's travel cost
    failure_memo_m: float = 1.0  # [m] a push that failed (simulated) is not simulated again from a node where the
    # pushed obstacle, every movable obstacle and idle robot within this of it, the mode and the intent are
    # the same (poses to 0.1 mm): the same local situation (0: always simulate)
    corridor_margin_m: float = 0.02  # [m] the goal: a corridor this much wider than W on each side
    # (room to spare for the vehicle's drive; one exactly W wide is touched by a disk of diameter W;
    # less where the vehicle's start or goal disk has less room than that: `goal_width`)
    escape_step_m: float = 2.0  # [m] a push along a passage (escape.py) goes at most this far (the rollout's
    # horizon covers about 2.4 m at the push speed); a longer passage takes several pushes
    escape_reach_m: float = 6.0  # [m] how far along a passage its way out is looked for
    concurrent_pushes: bool = True  # [-] group consecutive pushes of a plan whose sub-teams and swept regions
    # are disjoint into stages that run at the same time (search/concurrent.py; false: one after another)
    concurrent_margin_m: float = 0.3  # [m] pushes of one stage keep their swept regions (moved obstacles,
    # the robots' transits and pushing poses) at least this far apart
    concurrent_joint_m: float = 1.0  # [m] ... and when they come closer than this, one EvalSim rollout of the
    # stage's pushes together must reproduce each push's success (else they run one after another)
    idle_slack_m: float = 0.5  # [m] a push of an obstacle the last push did not move takes robots that did not
    # push last when their longest transit is no longer than the nearest robots' longest plus what they cover
    # while the last push runs (its time at the transit speed: they travel meanwhile) plus this (< 0: the nearest)
    repair: bool = True  # [-] a replan first rolls out the rest of the plan again from the observed state, and keeps
    # it when it still opens the corridor (false: always search afresh)
    chain_pushes: bool = True  # [-] when every push of an expanded gap's obstacles failed, push the movable
    # neighbours their look-ahead runs into off their way (search/chain.py): a child with room to open the gap
    chain_blockers: int = 2  # [-] ... at most this many neighbours per expansion
    widen: bool = True  # [-] when the queue runs dry, lanes that stopped at their first validated push go on to their
    # next one (best node first), so a first success that leads nowhere does not end the search (false: infeasible)
    defer_unbalanced: bool = False  # [-] a gap's candidates whose mode cannot balance the floor friction (the quasi-static
    # model says the team cannot push the obstacle so) are not rolled out when the gap is expanded, only with the
    # widening once the queue runs dry (they wait only when `widen` is on). At 45 obstacles most rollouts were such and
    # few succeeded: on, 4 of 10 rooms planned instead of 3; on dense30 it cost 8 % more planning and 13 % more
    # rollouts, so it is off by default (docs/benchmarks.md, Part 15)
