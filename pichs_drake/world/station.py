"""The Drake world of a scene: MultibodyPlant + SceneGraph, robot drives, and pose outputs.

`make_station(scene)` builds one diagram per scene. Rollouts and executions restore contexts of it
rather than rebuilding (docs/physics.md). Contact set-up, as measured there:

* discrete plant, `lagged` contact approximation;
* movable obstacles are planar bodies (x, y, yaw: a planar joint at a fixed height). The floor (a
  half-space on the world body) touches each only at `floor_points` small spheres under its
  footprint, the equal-weight quadrature of the uniform-pressure patch (mechanics.patch_quadrature_B):
  they press into the floor by the depth at which their compliant point contacts carry the
  obstacle's weight, and with the height held by the joint those normal loads stay equal and
  constant. So the floor friction is that of the patch: exact for a slide and for a spin about the
  centroid (the modes' friction model), within a few per cent of mu m g otherwise. The prism's own
  collision is lifted off the floor and touches obstacles, robots and walls (point contact);
* fixed obstacles and the room's walls are geometry on the world body (welded); with
  `StationConfig.lockable` (the execution world, whose resting obstacles sleep: world/sleep.py) on a
  body welded to the world, the floor a slab (`_ground`);
* robots are holonomic disks (prismatic x, y and a yaw joint) with rigid collision cylinders, driven
  by `RobotDrive`: a velocity servo whose planar force is capped at the robot's `max_force`.

Drake combines two friction coefficients as 2 m1 m2 / (m1 + m2); `friction_materials` picks
per-material values so that floor-contact, robot-box and box-box pairs get the scene's `mu_ground`,
`mu_contact` and `mu_obstacle`.
"""
from __future__ import annotations

import hashlib
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    Convex,
    Cylinder,
    HalfSpace,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex, SpatialInertia, default_model_instance
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

from pichs_drake.config import MODELS_DIR
from pichs_drake.modes.mechanics import patch_quadrature_B
from pichs_drake.scene.model import Obstacle, Physics, Scene
from pichs_drake.world.systems import PoseOutputs, RobotDrive

FLOOR_SLAB_M = 1.0  # [m] thickness of the floor's collision slab
FLOOR_STIFFNESS_N_PER_M = 1e12  # the floor's own point stiffness: in series with a floor contact's, nothing
MOVABLE_RGBA = (0.80, 0.62, 0.38, 1.0)
FIXED_RGBA = (0.35, 0.35, 0.40, 1.0)


@dataclass
class StationConfig:
    """Numerics of the Drake world (the defaults' measurements: docs/physics.md)."""

    time_step_s: float = 0.005  # [s] discrete plant step
    contact_approximation: str = "lagged"  # Drake's discrete contact approximation (lagged, similar, sap)
    floor_points: int = 4  # [-] floor contacts per movable obstacle (the patch's quadrature points)
    floor_stiffness_N_per_m_kg: float = 3.0e4  # [N/m per kg] point stiffness of each floor contact, per kg of
    # the obstacle (so every obstacle sinks the same 9.81 / (floor_points x this) = 0.08 mm, far from Drake's
    # near-rigid regime whatever its mass)
    floor_sphere_m: float = 0.005  # [m] radius of the floor-contact spheres
    prism_lift_m: float = 0.01  # [m] the prism's collision starts this far above the floor
    obstacle_height_m: float = 0.5  # [m] height of every obstacle prism
    robot_mass_kg: float = 20.0  # [kg]
    robot_height_m: float = 0.30  # [m] collision cylinder height (bottom 2 cm above the floor)
    drive_gain_N_per_mps: float = 1000.0  # [N/(m/s)] velocity servo gain of the robot drive
    drive_yaw_gain_Nm_per_radps: float = 20.0  # [N m/(rad/s)]
    max_yaw_torque_Nm: float = 20.0  # [N m]
    wall_thickness_m: float = 0.2  # [m] walls sit outside the room
    lockable: bool = False  # [-] the floor (a slab), the walls and the fixed obstacles on a body welded to the
    # world instead of the world body, so that obstacles' joints may be locked (world/sleep.py; Drake 1.51
    # crashes on a locked joint with contacts on world-body geometry). The same physics, a slightly dearer step.


def friction_materials(ph: Physics) -> tuple[float, float, float, float]:
    """Per-material friction (floor and floor contacts, obstacle, robot) realising the scene's pair
    coefficients.

    With Drake's rule h(a, b) = 2ab/(a+b): the floor and the obstacles' floor contacts both mu_ground
    (they touch only each other), obstacle = mu_obstacle, robot solves h(obstacle, robot) =
    mu_contact. That needs mu_obstacle > mu_contact / 2; otherwise mu_obstacle is raised just enough
    (returned as the 4th value, with a warning).
    """
    need = 0.5 * ph.mu_contact * 1.02
    mu_o = ph.mu_obstacle
    if mu_o <= need:
        mu_o = need
        warnings.warn(f"mu_obstacle={ph.mu_obstacle} cannot be realised with Drake's friction combination "
                      f"beside mu_contact={ph.mu_contact}; using {mu_o:.3f}")
    return ph.mu_ground, mu_o, ph.mu_contact * mu_o / (2.0 * mu_o - ph.mu_contact), mu_o


def combined_friction(a: float, b: float) -> float:
    """Drake's combination of two friction coefficients."""
    return 2.0 * a * b / (a + b)


@dataclass
class Station:
    """A built world: the diagram, its plant and scene graph, and how scene names map onto it."""

    scene: Scene
    config: StationConfig
    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    obstacle_models: dict[str, ModelInstanceIndex]  # movable obstacles only
    robot_models: dict[str, ModelInstanceIndex]
    drive: RobotDrive
    pose_outputs: PoseOutputs
    meshcat: object | None = None
    visualizer: object | None = None
    friction: tuple[float, float, float, float] = field(default=(0, 0, 0, 0))

    def create_context(self) -> Context:
        """A fresh context at the scene's poses, every body at rest."""
        ctx = self.diagram.CreateDefaultContext()
        self.set_poses(ctx, self.scene.poses())
        return ctx

    def plant_context(self, ctx: Context) -> Context:
        """The plant's subcontext of the diagram context `ctx`."""
        return self.plant.GetMyContextFromRoot(ctx)

    def set_poses(self, ctx: Context, poses: dict[str, tuple[float, float, float]], zero_velocity: bool = True) -> None:
        """Place named obstacles and robots (fixed obstacles cannot move and are ignored)."""
        pc = self.plant_context(ctx)
        for name, pose in poses.items():
            if name in self.obstacle_models:
                m = self.obstacle_models[name]
                self.plant.SetPositions(pc, m, list(pose))
                if zero_velocity:
                    self.plant.SetVelocities(pc, m, np.zeros(3))
            elif name in self.robot_models:
                m = self.robot_models[name]
                self.plant.SetPositions(pc, m, list(pose))
                if zero_velocity:
                    self.plant.SetVelocities(pc, m, np.zeros(3))

    def set_obstacle_velocity(self, ctx: Context, name: str, v_W: tuple[float, float, float]) -> None:
        """Set a movable obstacle's planar velocity (vx, vy, wz) [m/s, m/s, rad/s]."""
        pc = self.plant_context(ctx)
        self.plant.SetVelocities(pc, self.obstacle_models[name], list(v_W))

    def obstacle_poses(self, ctx: Context) -> dict[str, tuple[float, float, float]]:
        """Every obstacle's planar pose (x [m], y [m], theta [rad]) in `ctx`, by name (fixed ones constant)."""
        arr = self.pose_outputs.get_output_port(0).Eval(self.pose_outputs.GetMyContextFromRoot(ctx))
        return {o.name: tuple(arr[3 * i:3 * i + 3]) for i, o in enumerate(self.scene.obstacles)}

    def robot_poses(self, ctx: Context) -> dict[str, tuple[float, float, float]]:
        """Every robot's planar pose (x [m], y [m], theta [rad]) in `ctx`, by name."""
        arr = self.pose_outputs.get_output_port(1).Eval(self.pose_outputs.GetMyContextFromRoot(ctx))
        return {r.name: tuple(arr[3 * i:3 * i + 3]) for i, r in enumerate(self.scene.robots)}

    def scene_at(self, ctx: Context) -> Scene:
        """The scene with every body at its pose in `ctx`."""
        poses = self.obstacle_poses(ctx)
        poses.update(self.robot_poses(ctx))
        return self.scene.with_poses(poses)


def floor_depth_m(cfg: StationConfig, gravity: float = 9.81) -> float:
    """How far an obstacle's floor contacts press into the floor [m] so that their point contacts
    carry its weight: m g / (floor_points x stiffness), the stiffness being per kg of it."""
    return gravity / (cfg.floor_points * cfg.floor_stiffness_N_per_m_kg)


# ------------------------------------------------------------------------------------------------
# Model text


def _mesh_dir() -> Path:
    d = Path(tempfile.gettempdir()) / "pichs_drake_meshes"
    d.mkdir(parents=True, exist_ok=True)
    return d


def prism_obj(vertices_B: np.ndarray, height: float) -> Path:
    """A convex prism OBJ file for a polygon footprint, centred in z (cached by content)."""
    v = np.asarray(vertices_B, float)
    n = len(v)
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for z in (-0.5 * height, 0.5 * height) for x, y in v]
    lines.append("f " + " ".join(str(i + 1) for i in reversed(range(n))))
    lines.append("f " + " ".join(str(n + i + 1) for i in range(n)))
    for i in range(n):
        j = (i + 1) % n
        lines.append(f"f {i + 1} {j + 1} {n + j + 1} {n + i + 1}")
    text = "\n".join(lines) + "\n"
    path = _mesh_dir() / f"prism_{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        tmp = path.with_suffix(f".{np.random.randint(1 << 30)}.tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return path


def _geometry_element(o: Obstacle, height: float) -> ET.Element:
    g = ET.Element("geometry")
    if o.shape == "box":
        ET.SubElement(g, "box", size=f"{o.size[0]!r} {o.size[1]!r} {height!r}")  # type: ignore[index]
    elif o.shape == "cylinder":
        ET.SubElement(g, "cylinder", radius=repr(float(o.radius)), length=repr(height))  # type: ignore[arg-type]
    else:
        m = ET.SubElement(g, "mesh", filename=prism_obj(np.array(o.vertices), height).as_uri())
        ET.SubElement(m, "{http://drake.mit.edu}declare_convex")
    return g


def planar_inertia(o: Obstacle, height: float) -> tuple[np.ndarray, float]:
    """Centre of mass (body frame, xy) and yaw inertia Izz about it [kg m^2] of a uniform prism."""
    if o.shape == "box":
        a, b = o.size  # type: ignore[misc]
        return np.zeros(2), o.mass * (a * a + b * b) / 12.0
    if o.shape == "cylinder":
        return np.zeros(2), 0.5 * o.mass * float(o.radius) ** 2  # type: ignore[arg-type]
    v = np.array(o.vertices, float)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = 0.5 * cr.sum()
    cx = ((x + xn) * cr).sum() / (6 * area)
    cy = ((y + yn) * cr).sum() / (6 * area)
    j0 = ((x * x + x * xn + xn * xn + y * y + y * yn + yn * yn) * cr).sum() / 12.0  # polar moment / density
    jc = j0 / area - (cx * cx + cy * cy)
    return np.array([cx, cy]), o.mass * jc


_URDF_CACHE: dict = {}  # (obstacle at the origin, config, mu) -> URDF text: rollouts build many stations


def obstacle_urdf(o: Obstacle, cfg: StationConfig, mu_obstacle: float, mu_ground: float, gravity: float = 9.81) -> str:
    """URDF text for a movable obstacle, made from models/box.urdf (the pose is not in it)."""
    key = (replace(o, pose=(0.0, 0.0, 0.0)), repr(cfg), mu_obstacle, mu_ground, gravity)
    if key not in _URDF_CACHE:
        if len(_URDF_CACHE) > 4096:
            _URDF_CACHE.clear()
        _URDF_CACHE[key] = _obstacle_urdf(o, cfg, mu_obstacle, mu_ground, gravity)
    return _URDF_CACHE[key]


def _drake(tag: str) -> str:
    return f"{{http://drake.mit.edu}}{tag}"


def _obstacle_urdf(o: Obstacle, cfg: StationConfig, mu_obstacle: float, mu_ground: float, gravity: float) -> str:
    ET.register_namespace("drake", "http://drake.mit.edu")
    tree = ET.parse(MODELS_DIR / "box.urdf")
    root = tree.getroot()
    root.set("name", o.name)
    h = cfg.obstacle_height_m
    body = root.find("link[@name='body']")
    com, izz = planar_inertia(o, h)
    ixy = float(0.5 * izz + o.mass * h * h / 12.0)
    izz = float(izz)
    inertial = body.find("inertial")
    ET.SubElement(inertial, "origin", xyz=f"{float(com[0])!r} {float(com[1])!r} 0")
    inertial.find("mass").set("value", repr(float(o.mass)))
    inertial.find("inertia").attrib.update(ixx=repr(ixy), iyy=repr(ixy), izz=repr(izz))
    vis, col = body.find("visual"), body.find("collision")
    vis.remove(vis.find("geometry"))
    vis.insert(0, _geometry_element(o, h))
    col.remove(col.find("geometry"))
    col.append(_geometry_element(o, h - cfg.prism_lift_m))  # lifted off the floor
    col.find("origin").set("xyz", f"0 0 {0.5 * cfg.prism_lift_m!r}")
    props = col.find(_drake("proximity_properties"))
    col.remove(props)
    col.append(props)  # URDF order: origin, geometry, properties
    for tag in ("mu_dynamic", "mu_static"):
        props.find(_drake(tag)).set("value", repr(mu_obstacle))
    r = cfg.floor_sphere_m
    stiffness = cfg.floor_stiffness_N_per_m_kg * o.mass
    for k, (x, y) in enumerate(patch_quadrature_B(o, cfg.floor_points, inset_m=r)):
        c = ET.SubElement(body, "collision", name=f"floor_contact_{k}")
        ET.SubElement(c, "origin", xyz=f"{float(x)!r} {float(y)!r} {-0.5 * h + r!r}")
        ET.SubElement(ET.SubElement(c, "geometry"), "sphere", radius=repr(r))
        pp = ET.SubElement(c, _drake("proximity_properties"))
        ET.SubElement(pp, _drake("point_contact_stiffness"), value=repr(stiffness))
        ET.SubElement(pp, _drake("hunt_crossley_dissipation"), value="0.0")
        for tag in ("mu_dynamic", "mu_static"):
            ET.SubElement(pp, _drake(tag), value=repr(mu_ground))
    z = 0.5 * h - floor_depth_m(cfg, gravity)  # the floor contacts press in by their equilibrium depth
    root.find("joint[@name='planar']").find("origin").set("xyz", f"0 0 {z!r}")
    return ET.tostring(root, encoding="unicode")


def robot_urdf(name: str, radius: float, max_force: float, cfg: StationConfig, mu_robot: float) -> str:
    """URDF text for one disk robot, made from models/robot.urdf."""
    ET.register_namespace("drake", "http://drake.mit.edu")
    root = ET.parse(MODELS_DIR / "robot.urdf").getroot()
    root.set("name", name)
    base = root.find("link[@name='base']")
    m = cfg.robot_mass_kg
    izz = 0.5 * m * radius * radius
    base.find("inertial/mass").set("value", repr(m))
    base.find("inertial/inertia").attrib.update(ixx=repr(izz), iyy=repr(izz), izz=repr(izz))
    zc = 0.02 + 0.5 * cfg.robot_height_m
    for el in (base.find("visual[@name='body']"), base.find("collision[@name='body']")):
        el.find("origin").set("xyz", f"0 0 {zc!r}")
        el.find("geometry/cylinder").attrib.update(radius=repr(radius), length=repr(cfg.robot_height_m))
    head = base.find("visual[@name='heading']")
    head.find("origin").set("xyz", f"{0.5 * radius!r} 0 {0.03 + cfg.robot_height_m!r}")
    head.find("geometry/box").set("size", f"{radius!r} 0.03 0.01")
    props = base.find("collision[@name='body']/{http://drake.mit.edu}proximity_properties")
    for tag in ("mu_dynamic", "mu_static"):
        props.find(f"{{http://drake.mit.edu}}{tag}").set("value", repr(mu_robot))
    for j in root.findall("joint"):
        j.find("limit").set("effort", repr(max_force if j.get("name") in ("x", "y") else cfg.max_yaw_torque_Nm))
    return ET.tostring(root, encoding="unicode")


# ------------------------------------------------------------------------------------------------
# Building


def _proximity(mu: float, dissipation: float | None = None) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(dissipation=dissipation, point_stiffness=None, friction=CoulombFriction(mu, mu),
                       properties=props)
    return props


def _ground(plant: MultibodyPlant, cfg: StationConfig):
    """The body that carries the floor, the walls and the fixed obstacles: the world body, or with
    `cfg.lockable` a new body welded to it (the same to the physics; Drake 1.51 crashes when a joint
    is locked and a contact involves geometry on the world body, drake#24773)."""
    if not cfg.lockable:
        return plant.world_body()
    ground = plant.AddRigidBody("ground", default_model_instance(), SpatialInertia.SolidBoxWithMass(1.0, 1.0, 1.0, 1.0))
    plant.WeldFrames(plant.world_frame(), ground.body_frame())
    return ground


def _register_static(plant: MultibodyPlant, ground, name: str, X_WG: RigidTransform, shape, mu: float,
                     rgba: tuple[float, ...]) -> None:
    plant.RegisterCollisionGeometry(ground, X_WG, shape, name, _proximity(mu))
    plant.RegisterVisualGeometry(ground, X_WG, shape, name, np.array(rgba))


def _static_shape(o: Obstacle, h: float):
    if o.shape == "box":
        return Box(o.size[0], o.size[1], h)  # type: ignore[index]
    if o.shape == "cylinder":
        return Cylinder(float(o.radius), h)  # type: ignore[arg-type]
    return Convex(str(prism_obj(np.array(o.vertices), h)))


def make_station(scene: Scene, config: StationConfig | None = None, meshcat=None) -> Station:
    """Build the simulated Drake world of `scene` (drawn in `meshcat` if one is given). The LCM
    back end with the same ports is `world.lcm_station.make_hardware_station`.

    Exported ports of the diagram:

    .. pydrake_system::

        name: Station
        input_ports:
        - robot_cmd_W        (3 per robot: vx [m/s], vy [m/s], wz [rad/s], world frame)
        output_ports:
        - obstacle_poses_W   (3 per obstacle, scene order: x, y, theta)
        - robot_poses_W      (3 per robot: x, y, theta)
        - robot_velocities_W (3 per robot)
        - plant_state
        - contact_results
        - query_object
    """
    cfg = config or StationConfig()
    mu_floor, mu_obst, mu_robot, mu_obst_eff = friction_materials(scene.physics)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=cfg.time_step_s, discrete_contact_approximation=cfg.contact_approximation,
                             use_sampled_output_ports=False), builder)  # outputs from the state: no contact
    # results stored at every step (nothing reads them per step; about 10 % of a step)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -scene.physics.gravity])
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(MODELS_DIR / "package.xml"))

    # Floor: a half-space on the world body; with cfg.lockable a slab on the ground body, its top face
    # at z = 0 and 1 m beyond the room on every side (a half-space on another body crashes Drake 1.51).
    X, Y = scene.workspace.size
    ground = _ground(plant, cfg)
    floor = ProximityProperties()  # touched only by the obstacles' floor contacts: rigid against them
    AddContactMaterial(dissipation=0.0, point_stiffness=FLOOR_STIFFNESS_N_PER_M, friction=CoulombFriction(mu_floor, mu_floor),
                       properties=floor)
    if cfg.lockable:
        plant.RegisterCollisionGeometry(ground, RigidTransform([0.5 * X, 0.5 * Y, -0.5 * FLOOR_SLAB_M]),
                                        Box(X + 2.0, Y + 2.0, FLOOR_SLAB_M), "floor", floor)
    else:
        plant.RegisterCollisionGeometry(ground, RigidTransform(), HalfSpace(), "floor", floor)
    plant.RegisterVisualGeometry(ground, RigidTransform([0.5 * X, 0.5 * Y, -0.01]),
                                 Box(X, Y, 0.02), "floor_visual", np.array([0.93, 0.93, 0.9, 1.0]))

    # Walls outside the room, and fixed obstacles, on the ground.
    h, t = cfg.obstacle_height_m, cfg.wall_thickness_m
    walls = {
        "wall_left": ([-0.5 * t, 0.5 * Y], (t, Y + 2 * t)),
        "wall_bottom": ([0.5 * X, -0.5 * t], (X + 2 * t, t)),
        "wall_right": ([X + 0.5 * t, 0.5 * Y], (t, Y + 2 * t)),
        "wall_top": ([0.5 * X, Y + 0.5 * t], (X + 2 * t, t)),
    }
    for name, (c, (sx, sy)) in walls.items():
        _register_static(plant, ground, name, RigidTransform([c[0], c[1], 0.5 * h]), Box(sx, sy, h), mu_obst, FIXED_RGBA)

    obstacle_models: dict[str, ModelInstanceIndex] = {}
    for o in scene.obstacles:
        if o.movable:
            (m,) = parser.AddModelsFromString(obstacle_urdf(o, cfg, mu_obst, mu_floor, scene.physics.gravity), "urdf")
            obstacle_models[o.name] = m
        else:
            X_WG = RigidTransform(RotationMatrix.MakeZRotation(o.pose[2]), [o.pose[0], o.pose[1], 0.5 * h])
            _register_static(plant, ground, o.name, X_WG, _static_shape(o, h), mu_obst, FIXED_RGBA)

    robot_models: dict[str, ModelInstanceIndex] = {}
    for r in scene.robots:
        (m,) = parser.AddModelsFromString(robot_urdf(r.name, r.radius, r.max_force, cfg, mu_robot), "urdf")
        robot_models[r.name] = m
    plant.Finalize()

    drive = builder.AddSystem(RobotDrive(plant, scene, robot_models, cfg))
    drive.set_name("robot_drive")
    builder.Connect(plant.get_state_output_port(), drive.GetInputPort("plant_state"))
    builder.Connect(drive.GetOutputPort("actuation"), plant.get_actuation_input_port())
    builder.ExportInput(drive.GetInputPort("robot_cmd_W"), "robot_cmd_W")

    poses = builder.AddSystem(PoseOutputs(plant, scene, obstacle_models, robot_models))
    poses.set_name("pose_outputs")
    builder.Connect(plant.get_state_output_port(), poses.get_input_port(0))
    builder.ExportOutput(poses.get_output_port(0), "obstacle_poses_W")
    builder.ExportOutput(poses.get_output_port(1), "robot_poses_W")
    builder.ExportOutput(poses.get_output_port(2), "robot_velocities_W")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")

    visualizer = None
    if meshcat is not None:  # the illustration geometry, at 30 frames a second
        vp = MeshcatVisualizerParams()
        vp.role, vp.publish_period = Role.kIllustration, 1.0 / 30.0
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, vp)
    diagram = builder.Build()
    diagram.set_name(f"station[{scene.name}]")
    return Station(scene=scene, config=cfg, diagram=diagram, plant=plant, scene_graph=scene_graph,
                   obstacle_models=obstacle_models, robot_models=robot_models, drive=drive,
                   pose_outputs=poses, meshcat=meshcat, visualizer=visualizer,
                   friction=(mu_floor, mu_obst, mu_robot, mu_obst_eff))


def stop_distance(v0_mps: float, mu: float, g: float = 9.81) -> float:
    """Coulomb slide distance v^2 / (2 mu g) [m] of a box launched at v0."""
    return v0_mps * v0_mps / (2.0 * mu * g)


