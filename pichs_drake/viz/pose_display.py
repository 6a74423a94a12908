"""Meshcat view of *estimated* poses (hardware and replay: there is no plant or scene graph there).

Bodies are drawn as prisms of their footprint's bounding box (cylinders for disks); robots orange,
obstacles tan. `PoseDisplay` is a LeafSystem that updates them live and keeps an animation that
`save_html` writes as a self-contained page.
"""
from __future__ import annotations

from pathlib import Path

from pydrake.geometry import Box, Cylinder, MeshcatAnimation, Rgba
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from pichs_drake.scene import geometry as geo
from pichs_drake.scene.model import Scene
from pichs_drake.viz.meshcat_viz import set_top_camera, start_meshcat, write_html

PREFIX = "estimated"


def add_body_shapes(meshcat, scene: Scene) -> set[str]:
    """Meshcat objects for every body of `scene` under /estimated/; returns their names."""
    for o in scene.obstacles:
        if o.shape == "cylinder":
            shape = Cylinder(o.radius, 0.5)
        else:
            v = geo.core_vertices_B(o)
            ext = v.max(0) - v.min(0)
            shape = Box(float(ext[0]), float(ext[1]), 0.5)
        meshcat.SetObject(f"{PREFIX}/{o.name}", shape, Rgba(0.8, 0.6, 0.35, 1.0 if o.movable else 0.6))
    for r in scene.robots:
        meshcat.SetObject(f"{PREFIX}/{r.name}", Cylinder(r.radius, 0.3), Rgba(0.95, 0.55, 0.15, 1))
    return {o.name for o in scene.obstacles} | {r.name for r in scene.robots}


def X_WB(pose) -> RigidTransform:
    """The 3-D transform of a planar pose (x, y, theta) [m, m, rad], lifted to the bodies' mid-height."""
    x, y, th = pose
    return RigidTransform(RotationMatrix.MakeZRotation(th), [x, y, 0.25])


class PoseDisplay(LeafSystem):
    """Draws the estimated poses in Meshcat every `period_s` and records them as an animation.

    .. pydrake_system::

        name: PoseDisplay
        input_ports:
        - obstacle_poses_W (3 per obstacle)
        - robot_poses_W    (3 per robot)

    The animation (a Meshcat object, not simulation state) only grows; one display per run.
    """

    def __init__(self, scene: Scene, meshcat, period_s: float = 0.1):
        super().__init__()
        self._scene, self._mc, self._period = scene, meshcat, period_s
        add_body_shapes(meshcat, scene)
        self._obs = self.DeclareVectorInputPort("obstacle_poses_W", 3 * len(scene.obstacles))
        self._rob = self.DeclareVectorInputPort("robot_poses_W", 3 * len(scene.robots))
        self.animation = MeshcatAnimation(1.0 / period_s)
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._draw)

    def _draw(self, context) -> None:
        frame = int(round(context.get_time() / self._period))
        P = list(self._obs.Eval(context).reshape(-1, 3)) + list(self._rob.Eval(context).reshape(-1, 3))
        names = [o.name for o in self._scene.obstacles] + [r.name for r in self._scene.robots]
        for name, p in zip(names, P):
            X = X_WB(p)
            self._mc.SetTransform(f"{PREFIX}/{name}", X)
            self.animation.SetTransform(frame, f"{PREFIX}/{name}", X)

    def save_html(self, path: str | Path) -> Path:
        """The recorded animation as one self-contained HTML page."""
        self._mc.SetAnimation(self.animation)
        return write_html(self._mc, path)


def save_animation_html(scene: Scene, samples, path: str | Path) -> Path:
    """A self-contained Meshcat page animating the bodies through `samples` [(t, poses)] (10 Hz)."""
    mc = start_meshcat()
    set_top_camera(mc, scene.workspace.size)
    names = add_body_shapes(mc, scene)
    anim = MeshcatAnimation(10.0)
    for k, (_, poses) in enumerate(samples):
        for name, pose in poses.items():
            if name in names:
                anim.SetTransform(k, f"{PREFIX}/{name}", X_WB(pose))
    mc.SetAnimation(anim)
    return write_html(mc, path)
