"""The scene model: typed, frozen dataclasses of a scenario (format v1, docs/scenario-format.md).

Nothing here reads files or checks rules (`scene.format` does); every other layer of the project
passes these values around.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Iterable

SHAPES = ("box", "polygon", "cylinder")


@dataclass(frozen=True)
class Workspace:
    """The rectangular room: its size [m] along x and y, with the origin at one corner."""

    size: tuple[float, float]  # [m] the room is [0, size[0]] x [0, size[1]]


@dataclass(frozen=True)
class Vehicle:
    """The vehicle to route: a disk of diameter `width` [m] going from `start` to within `goal_radius` of `goal`."""

    width: float  # [m] W: the vehicle is a disk of diameter W
    start: tuple[float, float]  # [m]
    goal: tuple[float, float]  # [m]
    goal_radius: float = 0.3  # [m] arrived when the centre is inside this disk

    @property
    def radius(self) -> float:
        """Half the vehicle's width [m]: the radius of its disk footprint."""
        return 0.5 * self.width


@dataclass(frozen=True)
class Robot:
    """A pushing robot: name, disk radius [m], pose (x [m], y [m], theta [rad]), speed and force limits."""

    name: str
    radius: float  # [m] disk footprint
    pose: tuple[float, float, float]  # [m, m, rad]
    max_speed: float = 0.5  # [m/s]
    max_force: float = 80.0  # [N] largest pushing force


@dataclass(frozen=True)
class Obstacle:
    """An obstacle: name, shape (box, polygon or cylinder) with its dimensions, pose, mass [kg], movability."""

    name: str
    shape: str  # box | polygon | cylinder
    pose: tuple[float, float, float]  # [m, m, rad] body frame in the world
    mass: float = 10.0  # [kg]
    movable: bool = True
    size: tuple[float, float] | None = None  # [m] box extents along body x, y
    vertices: tuple[tuple[float, float], ...] | None = None  # [m] polygon, body frame, CCW
    radius: float | None = None  # [m] cylinder

    def __post_init__(self):
        # tuples whatever sequence was given (a list, an array): an obstacle is a value, hashable
        # like one (geometry.footprint remembers footprints by obstacle)
        for k in ("pose", "size"):
            v = getattr(self, k)
            if v is not None and not isinstance(v, tuple):
                object.__setattr__(self, k, tuple(v))
        if self.vertices is not None and not (isinstance(self.vertices, tuple)
                                              and all(isinstance(q, tuple) for q in self.vertices)):
            object.__setattr__(self, "vertices", tuple(tuple(q) for q in self.vertices))

    def with_pose(self, pose: Iterable[float]) -> "Obstacle":
        """A copy of this obstacle moved to `pose` (x [m], y [m], theta [rad])."""
        x, y, th = (float(v) for v in pose)
        return dataclasses.replace(self, pose=(x, y, th))


@dataclass(frozen=True)
class Physics:
    """Friction coefficients [-] of the scene's contacts and gravity [m/s^2]."""

    mu_ground: float = 0.4  # [-] obstacle-floor friction
    mu_contact: float = 0.5  # [-] robot-obstacle friction
    mu_obstacle: float = 0.3  # [-] obstacle-obstacle friction
    gravity: float = 9.81  # [m/s^2]


@dataclass(frozen=True)
class Scene:
    """One scenario: workspace, vehicle, robots, obstacles and physics, as read from a v1 scenario file."""

    name: str
    workspace: Workspace
    vehicle: Vehicle
    robots: tuple[Robot, ...]
    obstacles: tuple[Obstacle, ...]
    physics: Physics = field(default_factory=Physics)

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called `name`; raises KeyError if there is none."""
        for o in self.obstacles:
            if o.name == name:
                return o
        raise KeyError(f"no obstacle named {name!r} in scene {self.name!r}")

    def robot(self, name: str) -> Robot:
        """The robot called `name`; raises KeyError if there is none."""
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(f"no robot named {name!r} in scene {self.name!r}")

    @property
    def obstacle_names(self) -> list[str]:
        """The obstacles' names, in file order."""
        return [o.name for o in self.obstacles]

    def with_poses(self, poses: dict[str, Iterable[float]]) -> "Scene":
        """A copy with the named obstacles and robots moved to `poses` ({name: [x, y, theta]})."""
        obstacles = tuple(o.with_pose(poses[o.name]) if o.name in poses else o for o in self.obstacles)
        robots = tuple(
            dataclasses.replace(r, pose=tuple(float(v) for v in poses[r.name])) if r.name in poses else r
            for r in self.robots
        )
        return dataclasses.replace(self, obstacles=obstacles, robots=robots)

    def poses(self) -> dict[str, tuple[float, float, float]]:
        """Every obstacle and robot pose, by name."""
        out = {o.name: o.pose for o in self.obstacles}
        out.update({r.name: r.pose for r in self.robots})
        return out

    def fixed_only(self) -> "Scene":
        """A copy without the movable obstacles: what no push can change."""
        return dataclasses.replace(self, obstacles=tuple(o for o in self.obstacles if not o.movable))

    def without(self, *names: str) -> "Scene":
        """A copy without the named obstacles (the look-ahead asking what a push could do with one gone)."""
        return dataclasses.replace(self, obstacles=tuple(o for o in self.obstacles if o.name not in names))

    def with_physics(self, **changes: float) -> "Scene":
        """A copy with the given Physics fields (e.g. mu_ground=0.5) replaced."""
        return dataclasses.replace(self, physics=dataclasses.replace(self.physics, **changes))
