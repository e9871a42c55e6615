import numpy as np

from app.scene import FLANGE_DOWN
from app.spatial import Pose
from tasks.reach import Reach, flange_target
from app.task_api.conditions import resolve


def test_ik_solution_puts_flange_on_target(scene):
    arm = scene.arms["left"]
    target = Pose((0.5, 0.15, 1.0), FLANGE_DOWN)
    q = arm.solve_ik(target)
    reached = arm.kinematics.forward(q)
    assert np.linalg.norm(np.subtract(reached.position, target.position)) < 1e-3
    assert np.all(q >= arm.lower) and np.all(q <= arm.upper)


def test_unreachable_pose_has_no_ik_solution(scene):
    assert scene.arms["right"].solve_ik(Pose((1.5, -0.2, 1.0), FLANGE_DOWN)) is None


def test_ik_does_not_move_the_simulated_arm(scene):
    arm = scene.arms["left"]
    before = arm.joint_positions()
    arm.solve_ik(Pose((0.4, 0.3, 0.95), FLANGE_DOWN))
    assert np.array_equal(before, arm.joint_positions())


def test_every_sampled_reach_target_is_reachable(scene):
    for seed in range(60):
        conditions = resolve(Reach.conditions, {}, np.random.default_rng(seed))
        for side in ("left", "right"):
            assert scene.arms[side].solve_ik(flange_target(conditions, side)) is not None, (seed, side)


def test_commands_are_clipped_to_joint_limits(scene):
    arm = scene.arms["right"]
    arm.command(arm.upper + 1.0)
    assert np.array_equal(arm.target, arm.upper)
    arm.command(scene.home["right"])


def test_position_control_holds_the_arm_against_gravity(world):
    from app.scene import build_scene
    s = build_scene(world)
    home = s.arms["left"].flange_pose()
    world.run_for(2.0)
    error_m, error_deg = s.arms["left"].flange_error(home)
    assert error_m < 1e-3 and error_deg < 0.2


def test_reached_judges_rest_by_the_velocity_it_is_given(world):
    from app.scene import build_scene
    s = build_scene(world)
    arm = s.arms["left"]
    world.run_for(0.5)
    q = arm.joint_positions()
    assert arm.reached(q) and arm.reached(q, velocity=np.zeros(6))
    assert not arm.reached(q, velocity=np.full(6, 0.02))    # moving, though at the goal
    assert not arm.reached(q + 0.01, velocity=np.zeros(6))  # at rest, but 10 mrad off
