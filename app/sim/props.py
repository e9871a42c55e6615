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


def make_ball(cid: int, centre, radius_m: float = 0.05, mass_kg: float = 0.06, friction: float = 0.9) -> int:
    """A 10 cm ball (paper Fig. 9(d)-(e)), light like a foam or plastic ball, with a
    dark band round one meridian so its rotation shows in pictures."""
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=radius_m, physicsClientId=cid)
    band = [radius_m * 0.12, radius_m * 1.005, radius_m * 1.005]
    visual = p.createVisualShapeArray([p.GEOM_SPHERE, p.GEOM_BOX], radii=[radius_m, 0], halfExtents=[[0, 0, 0], band],
                                      rgbaColors=[[0.95, 0.55, 0.15, 1], [0.2, 0.2, 0.25, 1]],
                                      fileNames=["", ""], meshScales=[[1, 1, 1]] * 2, physicsClientId=cid)
    body = p.createMultiBody(mass_kg, shape, visual, centre, physicsClientId=cid)
    # Rolling friction off, anchors on: the ball rolls between the pads instead of creeping.
    p.changeDynamics(body, -1, lateralFriction=friction, rollingFriction=0.0, spinningFriction=0.0,
                     frictionAnchor=1, physicsClientId=cid)
    return body


def make_pen(cid: int, centre, orientation=(0, 0, 0, 1), radius_m: float = 0.005, length_m: float = 0.14,
             mass_kg: float = 0.012, friction: float = 0.7, spinning_friction_m: float = 0.0025) -> int:
    """A round pen (paper Fig. 9(f)) along its local z axis, with a marker tab so its
    roll shows in pictures."""
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius_m, height=length_m, physicsClientId=cid)
    # The marker is a flat tab through the pen's middle, sticking out on both sides
    # (an off-centre one, given by visualFramePositions, did not show when rendered).
    tab = [radius_m * 1.7, radius_m * 0.3, length_m * 0.12]
    visual = p.createVisualShapeArray([p.GEOM_CYLINDER, p.GEOM_BOX], radii=[radius_m, 0], lengths=[length_m, 0],
                                      halfExtents=[[0, 0, 0], tab],
                                      rgbaColors=[[0.15, 0.25, 0.7, 1], [0.9, 0.85, 0.2, 1]],
                                      fileNames=["", ""], meshScales=[[1, 1, 1]] * 2, physicsClientId=cid)
    body = p.createMultiBody(mass_kg, shape, visual, centre, orientation, physicsClientId=cid)
    # A point contact lets a pinched pen pivot freely about the pinch line; the
    # silicone pads really press a patch a few mm wide onto it, which resists that
    # twist. Bullet combines it as spinning x the pad's friction: ~1.2 x 2.5 mm.
    p.changeDynamics(body, -1, lateralFriction=friction, rollingFriction=0.0, spinningFriction=spinning_friction_m,
                     frictionAnchor=1, physicsClientId=cid)
    return body


def hold_in_place(cid: int, body: int) -> int:
    """A fixed constraint keeping a prop where it is (someone handing it over) until
    it is removed: `p.removeConstraint`."""
    position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    return p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                              childFrameOrientation=orientation, physicsClientId=cid)
