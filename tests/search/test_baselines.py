"""The baselines are real planners run under the same rules as PICHS."""

import raster_ref
from conftest import TEST_SCENES

from pichs_drake.apps.plan import RunOptions, run_plan
from pichs_drake.scene.format import load_scene
from pichs_drake.search.baselines import (
    DfsWccg,
    RecNamo,
    SlPush,
    centred_mode,
    swept_route,
)

SCENES = TEST_SCENES


def test_centred_mode_pushes_through_the_face_middle():
    import numpy as np

    s = load_scene(SCENES / "one_box.yaml")
    o = s.obstacle("door")
    m = centred_mode(s, o, np.array([1.0, 0.0]), 0.03)
    np.testing.assert_allclose(m.normals_B[0], [1.0, 0.0], atol=1e-9)  # pushes +x from the -x face
    assert abs(m.points_B[0][0] + 0.3) < 1e-9 and abs(m.points_B[0][1]) <= 0.05


def test_dfs_wccg_and_sl_push_plan_with_simulations():
    s = load_scene(SCENES / "two_doors.yaml")
    for cls in (DfsWccg, SlPush):
        r = cls(s).plan()
        assert r.status == "success" and r.sim_calls >= r.pushes >= 2, cls.__name__
        assert raster_ref.connected(r.state, s.vehicle.width), cls.__name__
    route = swept_route(s)  # among the fixed walls: through both doorways
    assert len(route) > 2


def test_rec_namo_plans_without_physics_and_executes_in_the_world():
    s = load_scene(SCENES / "two_doors.yaml")
    r = RecNamo(s).plan()
    assert r.status == "success" and r.sim_calls == 0 and r.pushes >= 2
    rep = run_plan(s, RunOptions(method="rec-namo"))
    assert rep["status"] == "success" and rep["vehicle_reached_goal"]
    assert raster_ref.connected(s.with_poses(rep["final_poses"]), s.vehicle.width)
