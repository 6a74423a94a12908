"""The scene: the scenario format (typed dataclasses, loading, validation, saving), exact planar
geometry of the footprints, their batch arrays and the compiled kernels over them. Nothing here
knows about clearance graphs, search or Drake.

The names users reach for most are importable from here (`from pichs_drake.scene import
load_scene`); the package's own modules import from the module that defines a name.
"""
from pichs_drake.scene.format import (
           dump_scene,
           load_scene,
           parse_scene,
           save_scene,
           scene_to_dict,
)
from pichs_drake.scene.model import Obstacle, Physics, Robot, Scene, Vehicle, Workspace

__all__ = ["Obstacle", "Physics", "Robot", "Scene", "Vehicle", "Workspace", "dump_scene", "load_scene",
           "parse_scene", "save_scene", "scene_to_dict"]
