"""A cup of liquid (a flared cup holding small spheres) and a target container, for
the pour task.

Liquid is a few dozen low-friction spheres: it flows, splashes a little and stays
countable, so "how much landed in the target" is read straight off the simulator.
Shapes are compounds of convex pieces (PyBullet's dynamic bodies cannot be concave).
Each body's base frame is its centre of mass (PyBullet reports that pose), so the
shapes are laid out relative to it and the cup records where its bottom is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pybullet as p
import trimesh

from app.sim.props import PropSpec
from app.spatial import Pose, quat_to_matrix, rpy_to_quat


@dataclass(frozen=True, kw_only=True)
class CupSpec(PropSpec):
    """A flared cup; its frame is the outside bottom centre, z up its axis (the
    body's base pose, which PyBullet reports, is its centre of mass: `com_height_m`
    above that)."""
    inner_bottom_radius_m: float = 0.024
    inner_rim_radius_m: float = 0.032      # flared like a drinking cup (9 deg)
    inner_depth_m: float = 0.050
    wall_m: float = 0.003
    bottom_m: float = 0.004
    sides: int = 16                        # the wall is a polygon of this many flat panels
    mass_kg: float = 0.040
    friction: float = 0.8
    rgba: tuple[float, float, float, float] = (0.85, 0.85, 0.95, 1.0)

    @property
    def flare_rad(self) -> float:
        return math.atan2(self.inner_rim_radius_m - self.inner_bottom_radius_m, self.inner_depth_m)

    @property
    def height_m(self) -> float:
        return self.bottom_m + self.inner_depth_m

    @property
    def rest_height_m(self) -> float:
        return 0.0

    @cached_property   # the pour's tilt signal reads the cup's axis every control period
    def com_height_m(self) -> float:
        """Centre of mass above the outside bottom."""
        parts = _cup_parts(self)
        volumes = np.array([v for *_, v in parts])
        return float(np.dot(volumes, [pos[2] for _, _, pos, _, _ in parts]) / volumes.sum())

    def outer_radius_at(self, height_m: float) -> float:
        """Outer wall radius (to a panel's face) at a height above the outside bottom."""
        z = min(max(height_m - self.bottom_m, 0.0), self.inner_depth_m)
        return self.inner_bottom_radius_m + z * math.tan(self.flare_rad) + self.wall_m / math.cos(self.flare_rad)

    def build(self, cid: int, pose: Pose) -> int:
        parts = _cup_parts(self)
        com_z = self.com_height_m
        collision = p.createCollisionShapeArray(**_shape_arrays(parts, (0, 0, com_z)), physicsClientId=cid)
        visual = _visual_mesh(cid, parts, (0, 0, com_z), self.rgba)
        position = p.multiplyTransforms(pose.position, pose.orientation, (0, 0, com_z), (0, 0, 0, 1))[0]
        body = p.createMultiBody(0.0 if self.fixed else self.mass_kg, collision, visual, position, pose.orientation,
                                 physicsClientId=cid)
        # Friction anchors: without them a pinched cup creeps round the pinch axis under
        # its own weight once tilted (PyBullet's static friction drifts; see props.py).
        p.changeDynamics(body, -1, lateralFriction=self.friction, frictionAnchor=1, physicsClientId=cid)
        return body


def _cup_parts(spec: CupSpec):
    """(type, half extents or (radius, length), position, orientation, volume) in the
    frame at the outside bottom centre, z up the cup's axis."""
    parts = [(p.GEOM_CYLINDER, (spec.inner_bottom_radius_m + spec.wall_m, spec.bottom_m), (0, 0, spec.bottom_m / 2),
              (0, 0, 0, 1), math.pi * (spec.inner_bottom_radius_m + spec.wall_m) ** 2 * spec.bottom_m)]
    flare = spec.flare_rad
    slant = spec.inner_depth_m / math.cos(flare)
    mid_radius = (spec.inner_bottom_radius_m + spec.inner_rim_radius_m) / 2 + spec.wall_m / (2 * math.cos(flare))
    # Wide enough to close the polygon at the rim; the panels overlap lower down.
    width = 2 * (spec.inner_rim_radius_m + spec.wall_m) * math.tan(math.pi / spec.sides) * 1.05
    for i in range(spec.sides):
        a = 2 * math.pi * i / spec.sides
        position = (mid_radius * math.cos(a), mid_radius * math.sin(a), spec.bottom_m + spec.inner_depth_m / 2)
        orientation = p.multiplyTransforms((0, 0, 0), rpy_to_quat(0, 0, a), (0, 0, 0), rpy_to_quat(0, flare, 0))[1]
        parts.append((p.GEOM_BOX, (spec.wall_m / 2, width / 2, slant / 2), position, orientation,
                      spec.wall_m * width * slant))
    return parts


def cup_axis(cid: int, cup) -> tuple[np.ndarray, np.ndarray]:
    """(outside bottom centre, unit axis towards the rim), world frame. `cup`: a Prop
    whose spec is a CupSpec."""
    pos, orn = p.getBasePositionAndOrientation(cup.body, physicsClientId=cid)
    axis = quat_to_matrix(orn)[:, 2]
    return np.asarray(pos) - cup.spec.com_height_m * axis, axis


def cup_tilt_deg(cid: int, cup) -> float:
    """Angle of the cup's axis from the vertical."""
    _, axis = cup_axis(cid, cup)   # (com_height_m is cached: no parts rebuilt per call)
    return math.degrees(math.acos(float(np.clip(axis[2], -1.0, 1.0))))


@dataclass(frozen=True)
class LiquidSpec:
    count: int = 36
    radius_m: float = 0.006
    density_kg_m3: float = 1000.0
    friction: float = 0.1       # low: the "liquid" flows at a tilt a granular pile would hold
    rgba: tuple = (0.2, 0.45, 0.95, 1.0)


def fill_cup(cid: int, cup, liquid: LiquidSpec = LiquidSpec()) -> list[int]:
    """Spheres stacked in layers inside the (upright) cup; let them settle before use."""
    bottom, _ = cup_axis(cid, cup)
    spec, r = cup.spec, liquid.radius_m
    spacing = 2.1 * r
    positions = []
    z = spec.bottom_m + 1.05 * r
    layer = 0
    while len(positions) < liquid.count:
        if z > spec.height_m + r:  # one loose layer may start above the rim: it settles into the gaps
            raise ValueError(f"{liquid.count} spheres of {1000 * r:g} mm do not fit in the cup")
        inner = spec.inner_bottom_radius_m + (z - spec.bottom_m) * math.tan(spec.flare_rad) - 1.1 * r
        shift = spacing / 2 if layer % 2 else 0.0  # alternate layers nest in the gaps below
        n = int(inner // spacing) + 1
        for i in range(-n, n + 1):
            for j in range(-n, n + 1):
                x, y = i * spacing + shift, j * spacing + shift
                if math.hypot(x, y) <= inner and len(positions) < liquid.count:
                    positions.append((bottom[0] + x, bottom[1] + y, bottom[2] + z))
        z += spacing
        layer += 1
    mass = liquid.density_kg_m3 * 4 / 3 * math.pi * r ** 3
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=r, physicsClientId=cid)
    visual = p.createVisualShape(p.GEOM_SPHERE, radius=r, rgbaColor=list(liquid.rgba), physicsClientId=cid)
    bodies = []
    for position in positions:
        body = p.createMultiBody(mass, shape, visual, position, physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=liquid.friction, rollingFriction=0.0, spinningFriction=0.0,
                         restitution=0.0, physicsClientId=cid)
        bodies.append(body)
    return bodies


@dataclass(frozen=True, kw_only=True)
class ContainerSpec(PropSpec):
    """A fixed open box; its frame is the outside bottom centre."""
    inner_half_m: tuple[float, float] = (0.08, 0.08)
    wall_height_m: float = 0.05
    wall_m: float = 0.005
    fixed: bool = True
    friction: float = 0.5   # PyBullet's default
    rgba: tuple[float, float, float, float] = (0.35, 0.6, 0.35, 1.0)

    @property
    def rest_height_m(self) -> float:
        return 0.0

    def build(self, cid: int, pose: Pose) -> int:
        hx, hy = self.inner_half_m
        t, h = self.wall_m, self.wall_height_m
        boxes = [((hx + t, hy + t, t / 2), (0, 0, t / 2)),
                 ((t / 2, hy + t, h / 2), (hx + t / 2, 0, t + h / 2)),
                 ((t / 2, hy + t, h / 2), (-hx - t / 2, 0, t + h / 2)),
                 ((hx, t / 2, h / 2), (0, hy + t / 2, t + h / 2)), ((hx, t / 2, h / 2), (0, -hy - t / 2, t + h / 2))]
        parts = [(p.GEOM_BOX, half, pos, (0, 0, 0, 1), 0.0) for half, pos in boxes]
        collision = p.createCollisionShapeArray(**_shape_arrays(parts, (0, 0, 0)), physicsClientId=cid)
        visual = _visual_mesh(cid, parts, (0, 0, 0), self.rgba)
        body = p.createMultiBody(0.0 if self.fixed else self.mass_kg, collision, visual, pose.position,
                                 pose.orientation, physicsClientId=cid)
        p.changeDynamics(body, -1, lateralFriction=self.friction, physicsClientId=cid)
        return body


def inside_container(spec: ContainerSpec, bottom_centre, points) -> np.ndarray:
    """Which points (n x 3, world) are within an upright container's walls and below
    its rim; `bottom_centre`: its outside bottom centre (world)."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    offset = points - np.add(bottom_centre, (0, 0, spec.wall_m))
    hx, hy = spec.inner_half_m
    return ((np.abs(offset[:, 0]) <= hx) & (np.abs(offset[:, 1]) <= hy)
            & (offset[:, 2] >= -0.001) & (offset[:, 2] <= spec.wall_height_m))


def body_positions(cid: int, bodies) -> np.ndarray:
    return np.array([p.getBasePositionAndOrientation(b, physicsClientId=cid)[0] for b in bodies])


def _shape_arrays(parts, origin):
    """createCollisionShapeArray keywords for parts laid out about `origin`."""
    types, halves, radii, lengths, positions, orientations = [], [], [], [], [], []
    for kind, dims, pos, orn, _ in parts:
        types.append(kind)
        halves.append(list(dims) if kind == p.GEOM_BOX else [0, 0, 0])
        radii.append(dims[0] if kind == p.GEOM_CYLINDER else 0.0)
        lengths.append(dims[1] if kind == p.GEOM_CYLINDER else 0.0)
        positions.append([pos[k] - origin[k] for k in range(3)])
        orientations.append(list(orn))
    return dict(shapeTypes=types, halfExtents=halves, radii=radii, lengths=lengths,
                collisionFramePositions=positions, collisionFrameOrientations=orientations)


def _visual_mesh(cid: int, parts, origin, rgba) -> int:
    """One triangle mesh of all parts: PyBullet's createVisualShapeArray crashes
    beyond 16 shapes."""
    meshes = []
    for kind, dims, pos, orn, _ in parts:
        if kind == p.GEOM_BOX:
            mesh = trimesh.creation.box(extents=[2 * d for d in dims])
        else:
            mesh = trimesh.creation.cylinder(radius=dims[0], height=dims[1], sections=24)
        transform = np.eye(4)
        transform[:3, :3] = quat_to_matrix(orn)
        transform[:3, 3] = np.subtract(pos, origin)
        meshes.append(mesh.apply_transform(transform))
    mesh = trimesh.util.concatenate(meshes)
    return p.createVisualShape(p.GEOM_MESH, vertices=mesh.vertices.tolist(), indices=mesh.faces.ravel().tolist(),
                               rgbaColor=list(rgba), physicsClientId=cid)
