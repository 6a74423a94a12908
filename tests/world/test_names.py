"""The format's reserved names cover every name the Drake world and the execution use themselves."""
from conftest import base_scene_dict
from pydrake.multibody.tree import ModelInstanceIndex

from pichs_drake.execution.config import VEHICLE
from pichs_drake.execution.drive import with_vehicle
from pichs_drake.scene.format import RESERVED_NAMES, parse_scene
from pichs_drake.world.station import make_station


def test_reserved_names_cover_the_worlds_own_names():
    scene = parse_scene(base_scene_dict())
    st = make_station(with_vehicle(scene))
    plant, inspector = st.plant, st.scene_graph.model_inspector()
    instances = {plant.GetModelInstanceName(ModelInstanceIndex(i)) for i in range(plant.num_model_instances())}
    world_frame = plant.GetBodyFrameIdOrThrow(plant.world_body().index())
    world_geometries = {inspector.GetName(g) for g in inspector.GetGeometries(world_frame)}
    users = {o.name for o in scene.obstacles} | {r.name for r in scene.robots}
    own = (instances | world_geometries) - users
    assert {"WorldModelInstance", "DefaultModelInstance", "wall_left", "floor", VEHICLE} <= own
    assert own <= RESERVED_NAMES, own - RESERVED_NAMES
