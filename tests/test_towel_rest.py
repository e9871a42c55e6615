"""A resting towel sleeps (pauses) and wakes the moment anything comes near it."""
import dataclasses

import numpy as np
import pybullet as p

from app.scene import FLANGE_DOWN, SceneConfig, build_scene
from app.sim.towel import TowelConfig
from app.sim.world import World
from app.spatial import Pose


def towel_scene(**towel):
    world = World()
    return world, build_scene(world, dataclasses.replace(SceneConfig(), towel=TowelConfig(**towel)))


def drop_box(world, xyz, half=0.03, mass=0.2):
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=world.cid)
    return p.createMultiBody(mass, col, -1, xyz, physicsClientId=world.cid)


def test_a_settled_towel_with_nothing_near_sleeps_and_does_not_move():
    world, scene = towel_scene()
    rest = scene.towel_rest
    assert rest.asleep and rest.sleeps == 1  # within the 1 s settle
    before = scene.towel.node_positions()
    world.run_for(1.0)
    assert rest.asleep
    np.testing.assert_array_equal(scene.towel.node_positions(), before)
    world.close()


def test_a_falling_towel_does_not_sleep():
    world, scene = towel_scene(drop_height_m=0.10, settle_s=0.0)
    rest, z0 = scene.towel_rest, scene.towel.node_positions()[:, 2].mean()
    world.run_for(0.1)
    assert scene.towel.node_positions()[:, 2].mean() < z0 - 0.03  # it is falling ...
    assert not rest.asleep and rest.sleeps == 0                    # ... awake
    world.close()


def test_a_body_dropped_on_the_sleeping_towel_wakes_it_and_dents_it():
    world, scene = towel_scene()
    before = scene.towel.node_positions()
    box = drop_box(world, (0.45, 0.0, scene.table_top_z + 0.06))
    world.run_for(0.5)
    assert not scene.towel_rest.asleep
    box_z = p.getBasePositionAndOrientation(box, physicsClientId=world.cid)[0][2]
    assert box_z > scene.table_top_z + 0.03 + 0.002        # rests on the towel, not through it
    assert np.abs(scene.towel.node_positions() - before).max() > 5e-4
    p.removeBody(box, physicsClientId=world.cid)
    world.run_for(1.0)
    assert scene.towel_rest.asleep and scene.towel_rest.sleeps == 2
    world.close()


def test_a_gripper_coming_near_wakes_the_towel_before_it_arrives():
    world, scene = towel_scene()
    arm = scene.arms["right"]
    q = arm.kinematics.inverse(Pose((0.45, -0.05, scene.table_top_z + 0.26), FLANGE_DOWN), scene.home["right"])
    arm.reset(q)  # fingertips ~9 cm above the cloth: inside the wake margin, not touching
    world.step_control_period()
    assert not scene.towel_rest.asleep
    world.close()

