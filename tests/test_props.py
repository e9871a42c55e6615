"""Props as one API: specs build bodies that stand where asked, the scene names and
registers them, the planner sees props added at any time (meshes too)."""
import numpy as np
import pytest
import trimesh
from py_trees.common import Status

from app.behaviours import MoveArmToPose
from app.scene import FLANGE_DOWN, build_scene
from app.sim.props import Box, Cylinder, Mesh, Sphere
from app.sim.world import World
from app.spatial import Pose
from conftest import tick
from planners.ompl_planner import edge_valid
from planners.planning_scene import planning_scene


@pytest.fixture
def scene():
    w = World()
    yield build_scene(w)
    w.close()


def test_specs_stand_on_the_table_where_on_table_puts_them(scene):
    specs = {"box": Box((0.04, 0.06, 0.03)), "can": Cylinder(0.02, 0.08), "ball": Sphere(0.03, friction=1.0)}
    for i, (name, spec) in enumerate(specs.items()):
        scene.add_prop(name, spec, scene.on_table(spec, 0.40, -0.2 + 0.1 * i, yaw_deg=30))
    scene.world.run_for(1.0)
    for i, (name, spec) in enumerate(specs.items()):
        prop = scene.props[name]
        assert abs(prop.lowest_point_z() - scene.table_top_z) < 0.001
        assert np.allclose(prop.position(), (0.40, -0.2 + 0.1 * i, scene.table_top_z + spec.rest_height_m), atol=0.002)


def test_a_prop_name_is_taken_once_and_never_a_scene_part(scene):
    scene.add_prop("block", Box(), (0.4, 0.0, 0.9))
    for name in ("block", "table"):
        with pytest.raises(ValueError, match="already in the scene"):
            scene.add_prop(name, Box(), (0.4, 0.2, 0.9))


def test_fixed_prop_stays_put_and_free_one_falls(scene):
    fixed = scene.add_prop("shelf", Box((0.1, 0.1, 0.02), fixed=True), (0.40, 0.15, 1.0))
    free = scene.add_prop("brick", Box((0.05, 0.05, 0.05)), (0.40, -0.15, 1.0))
    scene.world.run_for(0.8)
    assert fixed.position()[2] == pytest.approx(1.0, abs=1e-6)
    assert abs(free.lowest_point_z() - scene.table_top_z) < 0.002


def test_prop_added_after_the_first_motion_is_avoided_by_the_next_plan(scene):
    arm = scene.arms["left"]
    first = MoveArmToPose("first", scene, "left", Pose((0.35, 0.25, 1.05), FLANGE_DOWN))
    assert tick(scene.world, first) == Status.SUCCESS   # the planning scene now exists
    goal_pose = Pose((0.55, 0.15, 0.98), FLANGE_DOWN)
    q_goal = arm.solve_ik(goal_pose, arm.joint_positions())
    wall = Box((0.01, 0.9, 0.27), fixed=True)
    scene.add_prop("wall", wall, scene.on_table(wall, 0.45, 0.0))
    ps = planning_scene(scene)
    ps.sync()
    assert not edge_valid(ps.world, ["left"], arm.joint_positions(), q_goal, 0.004)  # the wall is in the way
    touched = []
    scene.world.add_period_hook(lambda: touched.append(bool(scene.props["wall"].contacts_with(arm))))
    assert tick(scene.world, MoveArmToPose("over the wall", scene, "left", goal_pose)) == Status.SUCCESS
    assert "wall" in ps.world.obstacles and not any(touched)


def test_mesh_prop_collides_as_its_hull_in_both_planning_checkers(scene, tmp_path):
    path = tmp_path / "wedge.obj"
    trimesh.creation.box(extents=(0.12, 0.12, 0.30)).export(path)
    mesh = Mesh(str(path), fixed=True)
    assert mesh.rest_height_m == pytest.approx(0.15)
    scene.add_prop("post", mesh, scene.on_table(mesh, 0.45, 0.25))
    ps = planning_scene(scene)
    ps.sync()
    arm = scene.arms["left"]
    inside = arm.solve_ik(Pose((0.45, 0.25, 1.0), FLANGE_DOWN), scene.home["left"])  # fingers in the post
    assert not ps.world.is_valid({"left": inside})
    ps.set_joints("left", inside)
    assert not ps.fast.is_valid({"left": inside})
    assert ps.world.is_valid({"left": scene.home["left"]}) and ps.fast.is_valid({"left": scene.home["left"]})


def test_a_held_prop_is_carried_by_the_planner_only_while_held(scene):
    from app.behaviours import OpenGripper, PickObject
    block = Box((0.04, 0.04, 0.04), friction=0.8)
    prop = scene.add_prop("block", block, scene.on_table(block, 0.45, -0.15))
    assert tick(scene.world, PickObject("pick", scene, "right", prop), 12.0) == Status.SUCCESS
    ps = planning_scene(scene)
    ps.sync()
    assert scene.grippers["right"].holds(prop) and ps.attached() == {"block": "right"}
    assert tick(scene.world, OpenGripper("open", scene.grippers["right"])) == Status.SUCCESS
    scene.world.run_for(1.0)   # the block falls back onto the table
    ps.sync()
    assert not scene.grippers["right"].holds(prop) and ps.attached() == {}
