"""Rigid props for the manipulation tasks."""
from __future__ import annotations

from dataclasses import dataclass

import pybullet as p

from app.spatial import Pose


@dataclass(frozen=True)
class SensorRod:
    body: int
    sensor_joint: int     # the fixed joint between the halves, with force/torque sensing
    half_length_m: float


def make_sensor_rod(cid: int, centre: Pose, half_length_m: float = 0.15, side_m: float = 0.02,
                    mass_per_half_kg: float = 0.12, friction: float = 0.6) -> SensorRod:
    """Two square aluminium profiles (2 x 2 cm, paper Fig. 12) end to end along the
    pose's y axis, joined by a fixed joint that reads the force and torque between
    them (PyBullet joint force/torque sensor: the constraint force of the joint)."""
    half = [side_m / 2, half_length_m / 2, side_m / 2]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.75, 0.76, 0.78, 1], physicsClientId=cid)
    # Base: the +y half; its child, the -y half, hangs off the joint at the rod's middle.
    base_offset = [0, half_length_m / 2, 0]
    body = p.createMultiBody(
        baseMass=mass_per_half_kg, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual,
        basePosition=p.multiplyTransforms(centre.position, centre.orientation, base_offset, [0, 0, 0, 1])[0],
        baseOrientation=centre.orientation,
        linkMasses=[mass_per_half_kg], linkCollisionShapeIndices=[shape], linkVisualShapeIndices=[visual],
        linkPositions=[[0, -half_length_m, 0]], linkOrientations=[[0, 0, 0, 1]],
        linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
        linkParentIndices=[0], linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]], physicsClientId=cid)
    p.enableJointForceTorqueSensor(body, 0, True, physicsClientId=cid)
    for link in (-1, 0):
        # Friction anchors: without them PyBullet's static friction creeps under a
        # steady pull, and a clamped rod slides at a fraction of mu * N.
        p.changeDynamics(body, link, lateralFriction=friction, frictionAnchor=1, physicsClientId=cid)
    return SensorRod(body, 0, half_length_m)


def rod_axial_force(cid: int, rod: SensorRod) -> float:
    """Tension (+) or compression (-) between the halves, N, along the rod axis."""
    fx, fy, fz, mx, my, mz = p.getJointState(rod.body, rod.sensor_joint, physicsClientId=cid)[2]
    return float(fy)
