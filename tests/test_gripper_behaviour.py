"""What a user of the gripper notices: swing sides, force by mode, Holding's air spring,
Cartesian fingertip targets, stability under random commands."""
import math

import numpy as np
import pybullet as p
import pytest

from app.gripper.modes import AbAd, Holding, Open, Power, Pressures, Vent
from app.gripper.params import FINGERS
from app.gripper.stand import mount_on_stand
from app.scene import FLANGE_DOWN
from app.spatial import Pose, quat_to_matrix

STAND = Pose((0.0, 0.0, 0.6), FLANGE_DOWN)  # palm facing down, as on the arm


@pytest.fixture
def gripper(world):
    return mount_on_stand(world, STAND)


def tip_in_gripper_frame(gripper, finger):
    return gripper.to_gripper_frame(gripper.fingertip_world(finger))


@pytest.mark.parametrize("finger", FINGERS)
def test_each_lateral_bellow_swings_the_finger_to_its_documented_side(world, gripper, finger):
    start = tip_in_gripper_frame(gripper, finger)
    gripper.command(Pressures((0, 0, 60, 0), finger=finger))  # root_pos only
    world.run_for(1.0)
    towards_pos = tip_in_gripper_frame(gripper, finger)
    assert towards_pos[1] - start[1] > 0.02 and gripper.joint_angles()[f"{finger}_root_lateral"] > math.radians(5)
    gripper.command(Pressures((0, 0, 0, 60), finger=finger))  # root_neg only
    world.run_for(1.0)
    towards_neg = tip_in_gripper_frame(gripper, finger)
    assert start[1] - towards_neg[1] > 0.02 and gripper.joint_angles()[f"{finger}_root_lateral"] < -math.radians(5)


@pytest.mark.parametrize("side", (-1, 1))
def test_ab_ad_reaches_the_full_lateral_range_without_moving_the_flexion(world, gripper, side):
    # +/-35 deg needs a 140 kPa pair difference: more than +/- half of it fits above
    # the vacuum floor, so the pair is offset and the middle bellow compensates.
    gripper.command(AbAd(0, 0, 0))
    world.run_for(1.0)
    centred = gripper.joint_angles()
    gripper.command(AbAd(0, side * 35, 0))
    world.run_for(1.0)
    swung = gripper.joint_angles()
    for f in FINGERS:
        assert math.degrees(side * swung[f"{f}_root_lateral"]) > 34.0
        assert abs(math.degrees(swung[f"{f}_root_flexion"] - centred[f"{f}_root_flexion"])) < 1.0


def _blocked_force(world, gripper, command) -> float:
    """Total contact normal force of the fingers on a fixed block between them, N."""
    palm = gripper.palm_pose()
    # Long enough (palm + 65 mm to past the fingertips) that the fingers close on it,
    # not on each other.
    centre = np.array(palm.position) + quat_to_matrix(palm.orientation) @ np.array([0, 0, 0.14])
    half = [0.012, 0.02, 0.075]
    block = p.createMultiBody(0, p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=world.cid),
                              -1, centre.tolist(), palm.orientation, physicsClientId=world.cid)
    gripper.command(command)
    world.run_for(1.5)
    force = sum(c[9] for c in p.getContactPoints(gripper.body, block, physicsClientId=world.cid))
    p.removeBody(block, physicsClientId=world.cid)
    return force


def test_power_grasps_harder_than_ab_ad_at_the_same_supply_pressure(world):
    power = _blocked_force(world, mount_on_stand(world, STAND), Power(1.0))
    # Ab/Ad asks for the fully closed angles: the middle and tip bellows saturate at
    # the same 120 kPa as Power, but the lateral pair stays balanced at zero.
    ab_ad = _blocked_force(world, mount_on_stand(world, Pose((1.0, 0, 0.6), FLANGE_DOWN)), AbAd(95, 0, 100))
    assert ab_ad > 5.0
    assert power > 1.3 * ab_ad


def _push_and_release(world, gripper, joint_name, force_n, seconds=0.6):
    """Push the finger's distal link open for a while, then let go; return the peak
    deflection (rad) and the angle after settling."""
    joint = gripper.joints[gripper.joint_names.index(joint_name)]
    start = gripper.joint_angles()[joint_name]
    distal = gripper.distal_links[joint_name[0]]
    opening = np.array([-1.0 if joint_name[0] == "a" else 1.0, 0, 0])
    peak = 0.0

    def push():
        s = p.getLinkState(gripper.body, distal, computeForwardKinematics=True, physicsClientId=world.cid)
        direction = quat_to_matrix(gripper.palm_pose().orientation) @ opening
        p.applyExternalForce(gripper.body, distal, (force_n * direction).tolist(), s[0], p.WORLD_FRAME,
                             physicsClientId=world.cid)

    world.add_step_hook(push)
    for _ in range(int(seconds / world.config.control_dt)):
        world.step_control_period()
        peak = max(peak, abs(gripper.joint_angles()[joint_name] - start))
    world._step_hooks.remove(push)
    world.run_for(1.5)
    del joint
    return peak, gripper.joint_angles()[joint_name]


def test_holding_springs_back_after_a_push_and_a_vented_finger_does_not(world, gripper):
    gripper.command(Open(finger="b"))  # out of finger a's way
    gripper.command(AbAd(35, 0, 20, finger="a"))
    world.run_for(1.5)
    held_angle = gripper.joint_angles()["a_root_flexion"]
    gripper.command(Holding())
    peak, after = _push_and_release(world, gripper, "a_root_flexion", force_n=4.0)
    assert peak >= math.radians(10)
    assert abs(after - held_angle) < math.radians(2)

    gripper.command(AbAd(35, 0, 20, finger="a"))
    world.run_for(1.5)
    gripper.command(Vent())
    peak, after = _push_and_release(world, gripper, "a_root_flexion", force_n=4.0)
    assert abs(after - held_angle) > math.radians(10)  # the air is gone: it falls back to rest


def test_fingertip_cartesian_target_is_reached_in_ab_ad(world, gripper):
    gripper.command(Open(finger="b"))
    target = np.array([-0.01, 0.015, 0.16])  # finger a, gripper frame
    gripper.command(gripper.fingertip_target("a", target))
    world.run_for(1.5)
    assert np.linalg.norm(tip_in_gripper_frame(gripper, "a") - target) < 0.005


def test_minute_of_random_mode_commands_stays_finite_and_loses_energy(world, gripper):
    rng = np.random.default_rng(7)
    commands = [lambda: Power(rng.uniform(0.2, 1.0)), lambda: Holding(), lambda: Open(), lambda: Vent(),
                lambda: AbAd(rng.uniform(-20, 80), rng.uniform(-25, 25), rng.uniform(0, 90)),
                lambda: Pressures(tuple(rng.uniform(-50, 120, 4)))]
    peak_speed = 0.0
    for _ in range(120):  # 60 s, a new command every 0.5 s
        gripper.command(commands[rng.integers(len(commands))]())
        for _ in range(30):
            world.step_control_period()
        speeds = [s[1] for s in p.getJointStates(gripper.body, gripper.joints, physicsClientId=world.cid)]
        assert np.all(np.isfinite(speeds)) and np.all(np.isfinite(gripper.system.board.pressure_abs))
        peak_speed = max(peak_speed, float(np.max(np.abs(speeds))))
    gripper.command(Vent())
    world.run_for(2.0)
    final = [s[1] for s in p.getJointStates(gripper.body, gripper.joints, physicsClientId=world.cid)]
    assert peak_speed < 30.0                     # no blow-up on the way
    assert np.max(np.abs(final)) < 1e-2          # and at rest once vented: no energy pumped in


def test_mode_switches_ramp_the_bellow_torque_instead_of_stepping_it(world, gripper):
    """Open -> Power is the largest switch there is (-50 to +120 kPa on every root bellow)."""
    to_torque = gripper.system.actuation._pressure_to_torque
    gripper.command(Open())
    world.run_for(0.5)
    joint = gripper.joint_names.index("a_root_flexion")
    start = (to_torque @ gripper.system.board.pressure_kpa)[joint]
    gripper.command(Power(1.0))
    torques = []
    for _ in range(100):
        world.step()
        torques.append((to_torque @ gripper.system.board.pressure_kpa)[joint])
    torques = np.array(torques)
    span = torques[-1] - start
    assert span > 2.5  # N m
    assert np.max(np.abs(np.diff(np.concatenate([[start], torques])))) < 0.2 * span
    rise = np.argmax(torques > start + 0.9 * span) - np.argmax(torques > start + 0.1 * span)
    assert rise * world.config.physics_dt > 0.010  # 10-90% over more than 10 ms
