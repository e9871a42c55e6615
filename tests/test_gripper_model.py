"""The generated URDF and the fingertip kinematics."""
import math

import numpy as np
import pybullet as p
import pytest
import yourdfpy

from app.gripper.kinematics import FingerAngles, fingertip_inverse, fingertip_position
from app.gripper.params import FINGERS, GripperParams
from app.gripper.stand import mount_on_stand
from app.gripper.urdf import STANDALONE_PATH, standalone_urdf

GEOMETRY = GripperParams().geometry


def random_angles(rng) -> FingerAngles:
    j = GripperParams().joints
    return FingerAngles(*(rng.uniform(j.lower_rad[n], j.upper_rad[n]) for n in ("root_lateral", "root_flexion", "tip")))


def test_committed_urdf_is_what_the_generator_writes():
    assert STANDALONE_PATH.read_text() == standalone_urdf(), "run: python -m app.gripper.urdf"


def test_urdf_loads_in_pybullet_with_named_joints_and_the_papers_weight(world):
    body = p.loadURDF(str(STANDALONE_PATH), physicsClientId=world.cid)  # free base: its mass counts
    infos = [p.getJointInfo(body, j, physicsClientId=world.cid) for j in range(p.getNumJoints(body, physicsClientId=world.cid))]
    revolute = [i[1].decode() for i in infos if i[2] == p.JOINT_REVOLUTE]
    assert revolute == ["a_root_lateral", "a_root_flexion", "a_tip", "b_root_lateral", "b_root_flexion", "b_tip"]
    mass = sum(p.getDynamicsInfo(body, link, physicsClientId=world.cid)[0] for link in range(-1, len(infos)))
    assert mass == pytest.approx(0.39, abs=1e-6)


def test_urdf_parses_with_a_standard_parser():
    robot = yourdfpy.URDF.load(str(STANDALONE_PATH), load_meshes=False)
    assert robot.validate()
    assert len(robot.actuated_joint_names) == 6


@pytest.mark.parametrize("finger", FINGERS)
def test_fingertip_ik_inverts_fk(finger):
    rng = np.random.default_rng(1)
    for _ in range(200):
        angles = random_angles(rng)
        point = fingertip_position(GEOMETRY, finger, angles)
        solved = fingertip_inverse(GEOMETRY, finger, point)
        if angles.tip < 0:  # IK returns the inward-bent branch only
            continue
        assert np.linalg.norm(fingertip_position(GEOMETRY, finger, solved) - point) < 1e-4


def test_fingertip_out_of_reach_has_no_solution():
    assert fingertip_inverse(GEOMETRY, "a", (0.0, 0.0, 0.5)) is None


def test_closed_form_fk_matches_the_urdf_in_pybullet_and_yourdfpy(world):
    gripper = mount_on_stand(world)
    robot = yourdfpy.URDF.load(str(STANDALONE_PATH), load_meshes=False)
    rng = np.random.default_rng(2)
    for _ in range(20):
        config = {}
        for finger in FINGERS:
            angles = random_angles(rng)
            for name in ("root_lateral", "root_flexion", "tip"):
                joint = gripper.joints[gripper.joint_names.index(f"{finger}_{name}")]
                p.resetJointState(gripper.body, joint, getattr(angles, name), physicsClientId=world.cid)
                config[f"{finger}_{name}"] = getattr(angles, name)
            config[finger] = angles
        robot.update_cfg({k: v for k, v in config.items() if k not in FINGERS})
        for finger in FINGERS:
            model = fingertip_position(GEOMETRY, finger, config[finger])
            simulated = gripper.to_gripper_frame(gripper.fingertip_world(finger))
            distal = robot.get_transform(f"{finger}_distal", "palm")
            parsed = (distal @ np.array([0, 0, GEOMETRY.distal_length_m, 1.0]))[:3]
            assert np.linalg.norm(model - simulated) < 1e-4
            assert np.linalg.norm(model - parsed) < 1e-4


def test_linear_maps_are_the_torque_laws_equilibrium(world):
    maps = mount_on_stand(world).maps
    assert maps["root_flexion"].angle(maps["root_flexion"].pressure(0.5)) == pytest.approx(0.5)
    # Table II-sized design: 120 kPa bends the tip about 90 degrees, the root about 60.
    assert math.degrees(maps["tip"].angle(120) - maps["tip"].b) == pytest.approx(90, abs=3)
    assert math.degrees(maps["root_flexion"].angle(120) - maps["root_flexion"].b) == pytest.approx(60, abs=3)


def test_bellow_spheres_follow_the_joint_angle_in_proportion(world):
    from app.scene import build_scene
    scene = build_scene(world)
    bodies_before = p.getNumBodies(physicsClientId=world.cid)
    assert not scene.bellows  # headless and unwatched: not drawn, no cost
    scene.watch()
    assert p.getNumBodies(physicsClientId=world.cid) > bodies_before
    visuals = scene.bellows[0]
    assert len(visuals.bodies) == 8 and all(len(spheres) == 5 for spheres in visuals.bodies.values())
    straight = FingerAngles(0.0, 0.0, 0.0)
    bent = FingerAngles(0.0, 0.0, np.radians(60))
    rest, moved = (visuals.sphere_points("a", "tip", a) for a in (straight, bent))
    shift = np.linalg.norm(moved - rest, axis=1)
    assert shift[0] < 1e-9                      # the proximal end sphere stays with its link
    assert np.all(np.diff(shift) > 0)           # the others move more the further along they are
