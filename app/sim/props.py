"""Rigid props: shape specs that build PyBullet bodies, and the handle a task holds.

A spec is a frozen dataclass saying what a prop is (`Box`, `Cylinder`, `Sphere`,
`Mesh`, and the tasks' own `Ball`, `Pen`, `SensorRod`; the cup and container live
in app/sim/vessels.py); `spec.build(cid, pose)` makes the body with the spec's
frame at `pose`. For the plain shapes the frame is the shape's centre, z along a
cylinder's axis; `rest_height_m` is how far the frame sits above the lowest point
when the prop stands upright, so `Pose((x, y, table_top + rest_height_m))` sets it on
the table. Scenes add props by name (`Scene.add_prop`), which registers them with
the planner and the health check; the returned `Prop` reads their state.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pybullet as p
import trimesh

from app.spatial import Pose


@dataclass(frozen=True, kw_only=True)
class PropSpec:
    mass_kg: float = 0.1
    friction: float = 0.6
    rgba: tuple[float, float, float, float] = (0.85, 0.35, 0.2, 1.0)
    fixed: bool = False   # a fixed prop never moves (mass 0), like the table

    @property
    def rest_height_m(self) -> float:
        """Height of the spec's frame above its lowest point, standing upright."""
        raise NotImplementedError

    def collision(self, cid: int) -> int:
        raise NotImplementedError

    def visual(self, cid: int) -> int:
        raise NotImplementedError

    def dynamics(self, cid: int, body: int) -> None:
        # Friction anchors: without them PyBullet's static friction creeps under a
        # steady load, and a clamped object slides at a fraction of mu * N.
        p.changeDynamics(body, -1, lateralFriction=self.friction, frictionAnchor=1, physicsClientId=cid)

    def build(self, cid: int, pose: Pose) -> int:
        body = p.createMultiBody(0.0 if self.fixed else self.mass_kg, self.collision(cid), self.visual(cid),
                                 pose.position, pose.orientation, physicsClientId=cid)
        self.dynamics(cid, body)
        return body


@dataclass(frozen=True)
class Box(PropSpec):
    size_m: tuple[float, float, float] = (0.04, 0.04, 0.04)  # full edge lengths along the frame's x, y, z

    @property
    def rest_height_m(self) -> float:
        return self.size_m[2] / 2

    def collision(self, cid):
        return p.createCollisionShape(p.GEOM_BOX, halfExtents=[s / 2 for s in self.size_m], physicsClientId=cid)

    def visual(self, cid):
        return p.createVisualShape(p.GEOM_BOX, halfExtents=[s / 2 for s in self.size_m], rgbaColor=list(self.rgba),
                                   physicsClientId=cid)


@dataclass(frozen=True)
class Cylinder(PropSpec):
    radius_m: float = 0.02
    length_m: float = 0.08   # along the frame's z axis

    @property
    def rest_height_m(self) -> float:
        return self.length_m / 2

    def collision(self, cid):
        return p.createCollisionShape(p.GEOM_CYLINDER, radius=self.radius_m, height=self.length_m,
                                      physicsClientId=cid)

    def visual(self, cid):
        return p.createVisualShape(p.GEOM_CYLINDER, radius=self.radius_m, length=self.length_m,
                                   rgbaColor=list(self.rgba), physicsClientId=cid)


@dataclass(frozen=True)
class Sphere(PropSpec):
    radius_m: float = 0.03

    @property
    def rest_height_m(self) -> float:
        return self.radius_m

    def collision(self, cid):
        return p.createCollisionShape(p.GEOM_SPHERE, radius=self.radius_m, physicsClientId=cid)

    def visual(self, cid):
        return p.createVisualShape(p.GEOM_SPHERE, radius=self.radius_m, rgbaColor=list(self.rgba), physicsClientId=cid)


@dataclass(frozen=True)
class Mesh(PropSpec):
    """A mesh file (OBJ, STL) scaled by `scale`, frame = the mesh's own origin. It
    collides as its convex hull (PyBullet does that for every moving mesh; the
    planner does the same); build a concave object from several props or boxes."""
    path: str
    scale: float = 1.0

    @property
    def rest_height_m(self) -> float:
        return -float(trimesh.load(self.path, force="mesh").bounds[0][2]) * self.scale

    def collision(self, cid):
        return p.createCollisionShape(p.GEOM_MESH, fileName=self.path, meshScale=[self.scale] * 3, physicsClientId=cid)

    def visual(self, cid):
        return p.createVisualShape(p.GEOM_MESH, fileName=self.path, meshScale=[self.scale] * 3,
                                   rgbaColor=list(self.rgba), physicsClientId=cid)


@dataclass(frozen=True, kw_only=True)
class Ball(Sphere):
    """A 10 cm ball (paper Fig. 9(d)-(e)), light like a foam or plastic ball, with a
    dark band round one meridian so its rotation shows in pictures."""
    radius_m: float = 0.05
    mass_kg: float = 0.06
    friction: float = 0.9
    rgba: tuple[float, float, float, float] = (0.95, 0.55, 0.15, 1.0)

    def visual(self, cid):
        r = self.radius_m
        band = [r * 0.12, r * 1.005, r * 1.005]
        return p.createVisualShapeArray([p.GEOM_SPHERE, p.GEOM_BOX], radii=[r, 0], halfExtents=[[0, 0, 0], band],
                                        rgbaColors=[list(self.rgba), [0.2, 0.2, 0.25, 1]],
                                        fileNames=["", ""], meshScales=[[1, 1, 1]] * 2, physicsClientId=cid)

    def dynamics(self, cid, body):
        # Rolling friction off, anchors on: the ball rolls between the pads instead of creeping.
        p.changeDynamics(body, -1, lateralFriction=self.friction, rollingFriction=0.0, spinningFriction=0.0,
                         frictionAnchor=1, physicsClientId=cid)


@dataclass(frozen=True, kw_only=True)
class Pen(Cylinder):
    """A round pen (paper Fig. 9(f)) along its frame's z axis, with a marker tab so
    its roll shows in pictures."""
    radius_m: float = 0.005
    length_m: float = 0.14
    mass_kg: float = 0.012
    friction: float = 0.7
    rgba: tuple[float, float, float, float] = (0.15, 0.25, 0.7, 1.0)
    # A point contact lets a pinched pen pivot freely about the pinch line; the
    # silicone pads really press a patch a few mm wide onto it, which resists that
    # twist. Bullet combines it as spinning x the pad's friction: ~1.2 x 2.5 mm.
    spinning_friction_m: float = 0.0025

    def visual(self, cid):
        # The marker is a flat tab through the pen's middle, sticking out on both sides
        # (an off-centre one, given by visualFramePositions, did not show when rendered).
        r, length = self.radius_m, self.length_m
        tab = [r * 1.7, r * 0.3, length * 0.12]
        return p.createVisualShapeArray([p.GEOM_CYLINDER, p.GEOM_BOX], radii=[r, 0], lengths=[length, 0],
                                        halfExtents=[[0, 0, 0], tab], rgbaColors=[list(self.rgba), [0.9, 0.85, 0.2, 1]],
                                        fileNames=["", ""], meshScales=[[1, 1, 1]] * 2, physicsClientId=cid)

    def dynamics(self, cid, body):
        p.changeDynamics(body, -1, lateralFriction=self.friction, rollingFriction=0.0,
                         spinningFriction=self.spinning_friction_m, frictionAnchor=1, physicsClientId=cid)


ROD_SENSOR_JOINT = 0  # the fixed joint between a SensorRod's halves


@dataclass(frozen=True, kw_only=True)
class SensorRod(PropSpec):
    """Two square aluminium profiles (2 x 2 cm, paper Fig. 12) end to end along the
    frame's y axis (frame at the rod's middle), joined by a fixed joint that reads
    the force and torque between them (PyBullet's joint force/torque sensor: the
    constraint force of the joint). `mass_kg` is per half."""
    half_length_m: float = 0.15
    side_m: float = 0.02
    mass_kg: float = 0.12
    rgba: tuple[float, float, float, float] = (0.75, 0.76, 0.78, 1.0)

    @property
    def rest_height_m(self) -> float:
        return self.side_m / 2

    def build(self, cid, pose):
        half = [self.side_m / 2, self.half_length_m / 2, self.side_m / 2]
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(self.rgba), physicsClientId=cid)
        mass = 0.0 if self.fixed else self.mass_kg
        # Base: the +y half; its child, the -y half, hangs off the joint at the rod's middle.
        base_offset = [0, self.half_length_m / 2, 0]
        body = p.createMultiBody(
            baseMass=mass, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual,
            basePosition=p.multiplyTransforms(pose.position, pose.orientation, base_offset, [0, 0, 0, 1])[0],
            baseOrientation=pose.orientation,
            linkMasses=[mass], linkCollisionShapeIndices=[shape], linkVisualShapeIndices=[visual],
            linkPositions=[[0, -self.half_length_m, 0]], linkOrientations=[[0, 0, 0, 1]],
            linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
            linkParentIndices=[0], linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]], physicsClientId=cid)
        p.enableJointForceTorqueSensor(body, ROD_SENSOR_JOINT, True, physicsClientId=cid)
        for link in (-1, 0):
            p.changeDynamics(body, link, lateralFriction=self.friction, frictionAnchor=1, physicsClientId=cid)
        return body


class Contact(NamedTuple):
    position: tuple[float, float, float]   # on the prop, world frame
    normal: tuple[float, float, float]     # from the other body towards the prop
    force_n: float
    other_link: int                        # the other body's link index


@dataclass(frozen=True)
class Prop:
    """A named prop in a scene: read its state from the simulator.
    `planned`: the planner avoids it (False for loose bits like a cup's liquid)."""
    name: str
    body: int
    spec: PropSpec | None
    cid: int
    planned: bool = True

    def pose(self) -> Pose:
        """The base pose (for a spec's body: its frame, which is also the centre of mass
        for the plain shapes)."""
        pos, orn = p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        return Pose(tuple(pos), tuple(orn))

    def position(self) -> np.ndarray:
        return np.asarray(self.pose().position)

    def lowest_point_z(self) -> float:
        """Bottom of the prop's bounding box over all its links (world z, m)."""
        links = range(-1, p.getNumJoints(self.body, physicsClientId=self.cid))
        return min(p.getAABB(self.body, link, physicsClientId=self.cid)[0][2] for link in links)

    def contacts_with(self, other) -> list[Contact]:
        """Contacts between this prop and `other` (a body id, or anything with a
        `.body`: a gripper, an arm, another prop), from the last physics step."""
        body = getattr(other, "body", other)
        return [Contact(tuple(c[6]), tuple(c[7]), float(c[9]), int(c[3]))
                for c in p.getContactPoints(body, self.body, physicsClientId=self.cid)]


def rod_axial_force(cid: int, rod) -> float:
    """Tension (+) or compression (-) between a SensorRod's halves, N, along its axis.
    `rod`: the rod's body id or its Prop."""
    body = getattr(rod, "body", rod)
    fx, fy, fz, mx, my, mz = p.getJointState(body, ROD_SENSOR_JOINT, physicsClientId=cid)[2]
    return float(fy)


def hold_in_place(cid: int, body: int) -> int:
    """A fixed constraint keeping a prop where it is (someone handing it over) until
    it is removed: `p.removeConstraint`."""
    position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=cid)
    return p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], position,
                              childFrameOrientation=orientation, physicsClientId=cid)
