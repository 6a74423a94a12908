"""The execution's settings (controllers/execution.yaml) and the names its modules share."""
from __future__ import annotations

import math
from dataclasses import dataclass

VEHICLE = "vehicle"
OK_PLANS = ("success", "already_clear")


@dataclass
class ExecConfig:
    """controllers/execution.yaml"""

    time_step_s: float = 0.005  # [s] world plant step (finer than EvalSim's 10 ms)
    sleep_margin_m: float = 0.05  # [m] world obstacles at rest this clear (plus what the robots can close before the
    # next check) of everything that moves are locked until something comes nearer (world/sleep.py; 0: off)
    tick_s: float = 0.05  # [s] the supervisor's update period
    push_horizon_s: float = 10.0  # [s] longest push
    transit_timeout_s: float = 60.0  # [s]
    arrive_tol_m: float = 0.03  # [m] a robot has arrived at its pre-contact pose
    replan_dist_m: float = 0.3  # [m] deviation from the prediction that triggers a replan
    replan_angle_rad: float = math.pi / 4  # [rad]
    gap_tol_m: float = 0.05  # [m] the gap "did not open" when this much short of its prediction
    max_replans: int = 6  # [-]
    vehicle_dwell_s: float = 1.0  # [s] the vehicle's reference waits this long at each corner of its corridor
    drive_timeout_s: float = 120.0  # [s]
    drive_margin_m: float = 0.02  # [m] the vehicle drives a corridor at least this much wider on each side when one exists
    # (at most the search's corridor_margin_m: the goal guarantees no more),
    drive_margin_max_m: float = 0.25  # [m] ... and as wide as one exists up to this (room at the corners)
    drive_stop_m: float = 0.01  # [m] an obstacle half this near the vehicle's way ahead (beyond its radius) stops it (one crept
    # into the corridor after it was recorded): it drives on along a new corridor this much wider than W on each side
    # from where it stands ...
    drive_reroutes: int = 3  # [-] ... at most this many times, else the run fails (execution_failed), the vehicle stopped
    park_clearance_m: float = 0.05  # [m] idle robots keep this clear of the vehicle's swept corridor
    # (one that stopped within arrive_tol_m of that has parked)
    park_spots: int = 8  # [-] parking spots tried per robot, nearest first, until one has a collision-free path
    park_replans: int = 2  # [-] parkings planned again (from where the robots stopped, to other spots) when one is still in the way
    adapt_stuck_fraction: float = 0.5  # [-] a pushed obstacle that moved less than this fraction of its
    # predicted displacement is harder to push than the planner believes: ...
    adapt_mass_factor: float = 1.5  # [-] ... replans assume it this much heavier,
    adapt_max_factor: float = 3.0  # [-] ... up to this multiple of its modelled mass
    adapt_global_factor: float = 1.25  # [-] ... and every other movable obstacle this much heavier (floor friction
    # and the robots' force limit are the same for every box: the world's friction-to-force ratio is the model's
    # times an unknown factor common to all; 1: learn about the pushed obstacle alone)
    mismatch: float = 0.0  # [-] relative perturbation of mass, floor friction and force limit
    seed: int = 0  # [-] draws the perturbation's signs
    estop_hold_s: float = 0.5  # [s] after an e-stop the robots are held (zero commands) this long before the run ends
