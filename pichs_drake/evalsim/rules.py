"""The rules of a rollout, shared by EvalSim and the execution: its settings, the stop rules of a
running push (PushMonitor) and the verdict on how it ended."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pichs_drake.control.push_mpc import PushMpcConfig
from pichs_drake.modes.solve import ModeConfig
from pichs_drake.modes.transit import TransitConfig
from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene


@dataclass
class EvalSimConfig:
    """Rollout rules and numerics (the paper's width margin; a 10 ms step, docs/physics.md)."""

    time_step_s: float = 0.01  # [s] plant step of rollouts
    horizon_s: float = 8.0  # [s] longest push
    chunk_s: float = 0.05  # [s] the stop rules (gap, contact, stall) are checked this often: every control period
    slow_check_s: float = 0.25  # [s] ... and those that need the whole scene (an obstacle left the room, the
    # passage beyond the gap open: a clearance graph) this often
    contact_lost_s: float = 0.3  # [s] a push whose contacts were off their faces this long has lost them
    stall_window_s: float = 0.75  # [s] ... the obstacle must have moved in this window (0.4-0.45 s of it: the standoff closing)
    stall_move_m: float = 0.01  # [m] ... by at least this much
    safety_margin_m: float = 0.1  # [m] the gap must reach W + this
    min_widening_m: float = 0.05  # [m] success needs at least this much widening otherwise
    contact_tol_m: float = 0.03  # [m] a robot this far off its face (or slipped this much beyond the
    # controller's slip dead band along it) has lost its contact: the push stops there
    partial_widening_m: float = 0.1  # [m] a push cut short (contact lost, stalled) still succeeds if the
    # gap widened this much: the state it leaves is a real, simulated step toward the corridor
    settle_s: float = 0.5  # [s] settling after the push at most ...
    settle_check_s: float = 0.1  # [s] ... checked this often: it ends when every body is at rest
    rest_speed: float = 0.01  # [m/s, rad/s] at rest: every joint speed of the plant below this
    near_m: float = 0.3  # [m] simulate only obstacles this close to the pushed one or the gap's other side (0: all)
    guard_m: float = 0.05  # [m] ... and add an obstacle once a moving body comes this close to it:
    guard_retries: int = 8  # [-] ... hand the run over this many times to a diagram with the approached ones, then to the whole scene
    mpc: PushMpcConfig = field(default_factory=PushMpcConfig)
    transit: TransitConfig = field(default_factory=TransitConfig)
    modes: ModeConfig = field(default_factory=ModeConfig)  # the pushing modes whose candidates it rolls out

    @property
    def standoff_m(self) -> float:
        """The robots' pre-contact gap [m]: the modes' (pre-contact poses are theirs)."""
        return self.modes.standoff_m


def reference_delay_s(cfg: EvalSimConfig) -> float:
    """How long a push's reference waits at the obstacle's start pose [s]: the time the robots take
    to close the pre-contact standoff at their approach speed (a reference that leaves at once puts
    the obstacle behind it before anyone touches it, and the controller then pushes to catch up)."""
    return cfg.standoff_m / cfg.mpc.approach_speed_mps


def informative(opened, start: Scene):
    """A push's second success test `opened` (scene -> bool), or None when it already holds in the
    state `start` the push starts from: a passage open before the push says nothing about the push
    (it would "succeed" standing still, and stop at once), so the gap's width alone decides then."""
    return None if opened is None or opened(start) else opened


def verdict(reached: bool, reason: str, held: bool, before: float, after: float, target: float,
            inside: bool, is_open: bool, cfg: EvalSimConfig) -> tuple[bool, str]:
    """A rollout's success and why, from how its push ended (`reached`: the gap got to `target`
    during the push; `reason`: push_phase's) and the settled scene (gap width `after`, every
    obstacle `inside` the room, the passage `is_open`). A push cut short (contact lost, stalled)
    counts if it widened the gap by cfg.partial_widening_m; one held to the horizon by min_widening_m."""
    widened = after - before
    whole = reason == "horizon reached" and held  # pushed to the end with the contacts held
    if not inside:
        return False, "an obstacle left the room"
    if not reached and is_open:
        return True, f"passage open at W + {cfg.safety_margin_m:g} m"
    if not reached:
        if widened >= (cfg.min_widening_m if whole else cfg.partial_widening_m):
            return True, f"gap widened by {widened:.3f} m" + ("" if whole else f" ({reason})")
        return False, reason if reason != "horizon reached" or held else "contact lost during the push"
    if widened < cfg.min_widening_m and after < target and not is_open:
        return False, "the gap did not widen"
    return True, reason


class PushMonitor:
    """The stop rules of a running push, checked every cfg.chunk_s (EvalSim and the execution
    supervisor share them): the gap reached W + margin or `opened(scene)` holds (success), an
    obstacle left the room, `held(poses)` failed for cfg.contact_lost_s (contact lost), or the
    obstacle stalled (moved under stall_move_m in stall_window_s). The rules that need the whole
    scene (an obstacle left the room, `opened`) run every cfg.slow_check_s. The horizon is the
    caller's. A value object: it lives in the supervisor's state, so `copy` copies its history."""

    def __init__(self, sc: Scene, obstacle: str, gap: tuple[str, str], cfg: EvalSimConfig, opened=None, held=None):
        self.scene, self.obstacle, self.gap, self.opened, self.held = sc, obstacle, gap, opened, held
        self.target_m = sc.vehicle.width + cfg.safety_margin_m
        self.margin_m, self.stall_move_m = cfg.safety_margin_m, cfg.stall_move_m
        self.k = max(1, int(round(cfg.stall_window_s / cfg.chunk_s)))
        self.slow_every = max(1, int(round(cfg.slow_check_s / cfg.chunk_s)))
        self.miss_limit = max(1, int(round(cfg.contact_lost_s / cfg.chunk_s)))
        self.history = [np.array(sc.obstacle(obstacle).pose[:2])]
        self.misses = self.count = 0
        size = sc.workspace.size
        self._start = {o.name: (o.pose, geo.inside_room(o, size)) for o in sc.obstacles}  # an unmoved one stays as it was

    def __copy__(self):
        out = object.__new__(PushMonitor)
        out.__dict__.update(self.__dict__)
        out.history = list(self.history)
        return out

    def _was_inside(self, name: str, pose) -> bool:
        start_pose, inside = self._start[name]
        if tuple(pose) == tuple(start_pose):
            return inside
        return geo.inside_room(self.scene.obstacle(name).with_pose(pose), self.scene.workspace.size)

    def check(self, poses: dict) -> tuple[bool, bool, str]:
        """(stop, success, reason) at one check; `poses` ({name: (x, y, theta)}) holds every body's
        observed pose (bodies not in it: where they were)."""
        slow = self.count % self.slow_every == 0
        self.count += 1
        if slow and not all(self._was_inside(n, poses.get(n, p0)) for n, (p0, _) in self._start.items()):
            return True, False, "an obstacle left the room"
        if geo.gap_width(self.scene, self.gap, poses) >= self.target_m:
            return True, True, f"gap reached W + {self.margin_m:g} m"
        if slow and self.opened is not None and self.opened(self.scene.with_poses(poses)):
            return True, True, f"passage open at W + {self.margin_m:g} m"
        if self.held is not None:
            self.misses = 0 if self.held(poses) else self.misses + 1
            if self.misses >= self.miss_limit:
                return True, False, "contact lost during the push"
        self.history.append(np.array(poses.get(self.obstacle, self.history[-1])[:2]))
        if stalled(self.history, self.k, self.stall_move_m):
            return True, False, "stalled: the obstacle stopped moving"
        return False, False, ""


def stalled(history, k: int, move_m: float) -> bool:
    """The stall rule on the pushed obstacle's positions at every check so far (`history`, (x, y)
    [m]): it moved under `move_m` over the last `k` checks (stall_window_s / chunk_s)."""
    return len(history) > k and float(np.linalg.norm(np.subtract(history[-1], history[-1 - k]))) < move_m


def contact_held(poses: dict, obstacle: str, contacts: dict, radii: dict, tol_normal_m: float,
                 tol_along_m: float) -> bool:
    """Every robot still touches its face (within tol_normal_m) near its contact point (within
    tol_along_m along the face: the controller tolerates some slip there). `poses` {name: pose},
    `contacts` {robot: (p_B, n_B)}, `radii` {robot: radius [m]}."""
    for name, (p_B, n_B) in contacts.items():
        off_n, off_t = contact_offset(poses[obstacle], poses[name], p_B, n_B, radii[name])
        if abs(off_n) > tol_normal_m or abs(off_t) > tol_along_m:
            return False
    return True


def contact_offset(obstacle_pose, robot_pose, p_B, n_B, radius_m: float) -> tuple[float, float]:
    """Where a robot is against its contact (p_B, inward normal n_B, body frame): the offset [m] of
    its centre from the touching pose, along the normal (< 0: off the face) and along the face
    (the slip from the planned point)."""
    x, y, th = (float(v) for v in obstacle_pose[:3])
    c, s = math.cos(th), math.sin(th)
    nx, ny = float(n_B[0]), float(n_B[1])
    dx, dy = float(robot_pose[0]) - x, float(robot_pose[1]) - y  # plain floats: this runs at every check
    bx = c * dx + s * dy - (float(p_B[0]) - nx * radius_m)
    by = -s * dx + c * dy - (float(p_B[1]) - ny * radius_m)
    return bx * nx + by * ny, -bx * ny + by * nx
