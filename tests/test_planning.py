"""Planning: collision model, OMPL paths, Cartesian moves, timing, determinism."""
import time

import numpy as np
import pybullet as p
import pytest
from py_trees.common import Status

from app.behaviours import MoveArmToPose, MoveLinear
from app.scene import FLANGE_DOWN, build_scene
from app.spatial import Pose
from app.trials.seeding import seed_everything
from planners.ompl_planner import PlannerSettings, edge_valid, plan_joint_path
from planners.trajectory import time_parametrise, time_parametrise_path
from app.behaviours.arm_motion import arm_limits
from conftest import tick


def crossing_goal(scene):
    """Left gripper hanging just behind the wall: the straight joint-space move from
    home sweeps the fingers through it."""
    return scene.arms["left"].solve_ik(Pose((0.50, 0.15, 0.98), FLANGE_DOWN), scene.home["left"])


def wall_clearance(ps, path, step_rad=0.001) -> float:
    """Smallest true distance between the left arm and the wall along a path, checked
    every 1 mrad of summed joint change by closest-point queries (independent of the
    planner's own contact-point checks)."""
    lowest = 1.0
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.sum(np.abs(b - a)) / step_rad)))
        for k in range(n + 1):
            ps.world.set_joints("left", a + (b - a) * k / n)
            lowest = min(lowest, ps.world.clearance("left", "wall"))
    return lowest


def plan(scene, ps, goal, **settings):
    arm = scene.arms["left"]
    return plan_joint_path(ps.world, ["left"], scene.home["left"], goal, arm.lower, arm.upper,
                           PlannerSettings(**settings))


def test_goal_in_collision_fails_at_once_with_the_reason(wall_scene):
    scene, ps = wall_scene
    t0 = time.perf_counter()
    result = plan(scene, ps, np.array([0.0, 0.8, -0.5, 0.0, 0.0, 0.0]))  # down through the table (only)
    assert result.status == "goal_in_collision" and "table" in result.message
    assert time.perf_counter() - t0 < 0.1


def test_planned_path_goes_around_the_wall_under_a_dense_recheck(wall_scene):
    scene, ps = wall_scene
    goal = crossing_goal(scene)
    assert not edge_valid(ps.world, ["left"], scene.home["left"], goal, 0.004)  # the direct way is blocked
    result = plan(scene, ps, goal, time_budget_s=3.0)
    assert result.ok and len(result.path) > 2
    assert wall_clearance(ps, result.path) > 0.0  # no contact anywhere


def test_the_other_arm_is_an_obstacle(wall_scene):
    scene, ps = wall_scene
    # Left flange right where the right arm's gripper hangs at home.
    into_right = scene.arms["left"].solve_ik(scene.arms["right"].flange_pose(), scene.home["left"])
    assert into_right is not None and not ps.valid({"left": into_right})
    right_body = ps.world.robots["right"].body
    assert any(right_body in (h[0], h[2]) for h in ps.world.colliding_pairs())


@pytest.mark.parametrize("planner", ["PRMstar", "BITstar"])  # RRT*: see run.py bench planning
def test_other_planners_solve_the_crossing_query(wall_scene, planner):
    scene, ps = wall_scene
    # Seeded: unseeded, the outcome hung on how much of OMPL's stream earlier tests had
    # drawn (PRM* missed its 3 s budget once in a full run); seed 0 solves in ~0.9 s.
    seed_everything(0)
    result = plan(scene, ps, crossing_goal(scene), planner=planner, try_direct=False, time_budget_s=3.0)
    assert result.ok and wall_clearance(ps, result.path) > 0.0


def test_a_query_the_planner_cannot_solve_fails_within_its_budget(wall_scene):
    scene, ps = wall_scene
    # RRT* does not get over the wall in 3 s (above); with 0.3 s it must give up in time.
    t0 = time.perf_counter()
    result = plan(scene, ps, crossing_goal(scene), planner="RRTstar", try_direct=False, time_budget_s=0.3)
    elapsed = time.perf_counter() - t0
    assert result.status == "no_solution" and "0.3 s" in result.message
    assert elapsed < 0.5


def test_same_seed_same_path(wall_scene):
    scene, ps = wall_scene
    paths = []
    for _ in range(2):
        seed_everything(11)
        paths.append(plan(scene, ps, crossing_goal(scene), try_direct=False).path)
    assert np.array_equal(paths[0], paths[1])


def test_trajectories_respect_velocity_acceleration_and_jerk_limits(wall_scene):
    scene, ps = wall_scene
    arms = [scene.arms["left"]]
    limits = arm_limits(arms)
    # A roomy budget (the search stops when it has a path): at the default 2 s RRTConnect
    # found none once, beside the suite and two other trials on 2 cores.
    path = plan(scene, ps, crossing_goal(scene), time_budget_s=10.0).path
    for trajectory in (time_parametrise(path, limits), time_parametrise_path(np.linspace(path[0], path[-1], 40), limits)):
        dt = 1e-3
        t = np.arange(0, trajectory.duration, dt)
        q = np.array([trajectory.sample(x)[0] for x in t])
        v = np.array([trajectory.sample(x)[1] for x in t])
        a = np.array([trajectory.sample(x)[2] for x in t])
        assert np.all(np.abs(v) <= np.array(limits.velocity) * 1.001)
        assert np.all(np.abs(a) <= np.array(limits.acceleration) * 1.001)
        jerk = np.diff(a, axis=0) / dt
        assert np.percentile(np.abs(jerk), 99, axis=0).max() <= max(limits.jerk) * 1.01
        assert np.allclose(q[-1], path[-1], atol=1e-3) and np.allclose(np.diff(q, axis=0) / dt, v[1:], atol=0.05)


def test_the_gripper_is_part_of_the_collision_model(wall_scene):
    scene, ps = wall_scene
    arm = scene.arms["left"]
    # Flange 10 cm above the table: the bare arm would be clear, the gripper is not.
    q = arm.solve_ik(Pose((0.45, 0.2, scene.table_top_z + 0.10), FLANGE_DOWN), scene.home["left"])
    assert not ps.valid({"left": q})
    hits = ps.world.colliding_pairs()
    gripper_links = ps.world.robots["left"].gripper_links
    assert any(h[1] in gripper_links or h[3] in gripper_links for h in hits)


def test_poke_into_the_table_needs_permission_and_unreachable_poses_fail_fast(world):
    scene = build_scene(world)
    table = scene.table_top_z
    above = Pose((0.45, 0.2, table + 0.03), FLANGE_DOWN)  # fingertips 2 cm over the table
    assert tick(world, MoveArmToPose("above", scene, "left", above, frame="tcp")) == Status.SUCCESS
    forbidden = MoveLinear("poke", scene, "left", (0, 0, -0.04))
    assert tick(world, forbidden) == Status.FAILURE and "collision" in forbidden.feedback_message
    allowed = MoveLinear("poke", scene, "left", (0, 0, -0.04), may_touch=("table",))
    tick(world, allowed)  # straight fingers pressed along their axis may jam: issue 5's business
    assert allowed.trajectory is not None  # planned with permission
    touching = p.getContactPoints(scene.arms["left"].body, scene.table, physicsClientId=world.cid)
    assert touching  # and executed: the fingers are on the table
    far = MoveArmToPose("far", scene, "left", Pose((1.6, 0.2, 1.0), FLANGE_DOWN))
    t0 = time.perf_counter()
    assert tick(world, far) == Status.FAILURE and "no IK solution" in far.feedback_message
    assert time.perf_counter() - t0 < 2.0
