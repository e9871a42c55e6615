"""Collision checking for planning, on a physics-free copy of the rigid scene.

A `CollisionWorld` is its own PyBullet DIRECT client: robots loaded from the same
URDFs at the same base poses, obstacles copied shape by shape from the simulation.
A check sets joint angles, runs collision detection and looks at every contact
closer than the clearance margin. It never touches the simulated world.

Pairs that may touch (never a collision):
- links of one gripper with each other (fingers meet when they close);
- pairs already in contact in the robot's reference posture (the allowed-collision
  matrix, as MoveIt builds it from the default pose);
- an attached object with the robot holding it;
- pairs a caller allows for one motion (a poke into the table).
Those fixed for good are switched off in the engine, so they cost nothing per check.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pybullet as p

from app.spatial import Pose


ANY_LINK = -2  # in an allowed pair: every link of that body
COPYABLE = (p.GEOM_BOX, p.GEOM_SPHERE, p.GEOM_CYLINDER, p.GEOM_CAPSULE, p.GEOM_MESH)


class ObstacleShape(NamedTuple):
    kind: int                  # p.GEOM_*
    dims: tuple                # PyBullet's dimensions (a mesh: its scale)
    position: tuple            # in the body's base (centre of mass) frame
    orientation: tuple
    mesh_points: tuple = ()    # a mesh: its convex hull's points, in the shape's frame
# Contacts are reported up to Bullet's breaking threshold (2 cm); only those inside
# the margin count. The threshold is left alone: it is one global of the Bullet
# library, shared by every client in the process, the simulation's too. (Lowered
# here to 3 mm, it changed the simulation's contacts from the first plan on: the
# pinch rig's slip load went 2.9 -> 5.1 N. Lowering it for each check and putting it
# back cost more than the fewer contact points saved.)


@dataclass
class RobotModel:
    name: str
    body: int
    joints: list[int]                    # the planned joints, in order
    all_joints: list[int]                # every movable joint (fingers too)
    gripper_links: set[int] = field(default_factory=set)
    fixed_links: set[int] = field(default_factory=set)   # moved by no joint (base, mounting)
    urdf: str = ""
    base: Pose | None = None
    flags: int = 0


@dataclass
class Attachment:
    body: int            # the copy in the collision world
    robot: str
    link: int
    local: tuple         # object pose in the link frame (pos, orn)


class CollisionWorld:
    def __init__(self, margin_m: float = 0.002):
        self.cid = p.connect(p.DIRECT)
        self.margin_m = margin_m
        self.robots: dict[str, RobotModel] = {}
        self.obstacles: dict[str, int] = {}
        self.attachments: dict[str, Attachment] = {}
        self.checks = 0
        self.last_hits: list[tuple] = []  # contacts that made the last check fail
        # What other checkers need to mirror this one (planners/fast_collision.py):
        self.obstacle_shapes: dict[str, list[ObstacleShape]] = {}
        self.disabled_pairs: set[tuple] = set()            # (body, link, body, link) switched off for good

    # --- building -------------------------------------------------------------------
    def add_robot(self, name: str, urdf: str, base: Pose, joint_names: list[str],
                  gripper_link_prefixes: tuple[str, ...] = (), flags: int = 0) -> RobotModel:
        cid = self.cid
        body = p.loadURDF(urdf, base.position, base.orientation, useFixedBase=True, flags=flags,
                          physicsClientId=cid)
        infos = [p.getJointInfo(body, j, physicsClientId=cid) for j in range(p.getNumJoints(body, physicsClientId=cid))]
        by_name = {i[1].decode(): i[0] for i in infos}
        gripper = {i[0] for i in infos if i[12].decode().startswith(gripper_link_prefixes)} if gripper_link_prefixes else set()
        fixed = {-1}
        for i in infos:  # joints come parent-first: a fixed joint under a fixed link stays fixed
            if i[2] == p.JOINT_FIXED and i[16] in fixed:
                fixed.add(i[0])
        robot = RobotModel(name, body, [by_name[n] for n in joint_names],
                           [i[0] for i in infos if i[2] != p.JOINT_FIXED], gripper, fixed, urdf, base, flags)
        for a in gripper:  # fingers, pads and palm may touch each other
            for b in gripper:
                if a < b:
                    self.disable_pair(body, a, body, b)
        self.robots[name] = robot
        return robot

    def add_obstacle_copy(self, name: str, sim_cid: int, sim_body: int) -> int:
        """Copy a rigid body's collision shapes and pose from the simulation (its base
        link only: tables, boxes, props)."""
        shapes = p.getCollisionShapeData(sim_body, -1, physicsClientId=sim_cid)
        types = [s[2] for s in shapes]
        if any(t not in COPYABLE for t in types) or (p.GEOM_MESH in types and len(shapes) > 1):
            raise ValueError(f"obstacle '{name}': only boxes, spheres, cylinders, capsules and single meshes "
                             f"can be copied")
        if types == [p.GEOM_MESH]:  # PyBullet keeps the (scaled) hull's points, not the file
            points = p.getMeshData(sim_body, -1, collisionShapeIndex=0, physicsClientId=sim_cid)[1]
            records = [ObstacleShape(p.GEOM_MESH, (1.0, 1.0, 1.0), tuple(shapes[0][5]), tuple(shapes[0][6]),
                                     tuple(map(tuple, points)))]
            col = p.createCollisionShape(p.GEOM_MESH, vertices=[list(v) for v in points],
                                         collisionFramePosition=shapes[0][5],
                                         collisionFrameOrientation=shapes[0][6], physicsClientId=self.cid)
        else:
            records = [ObstacleShape(s[2], tuple(s[3]), tuple(s[5]), tuple(s[6])) for s in shapes]
            halves, radii, lengths = [], [], []
            for s in shapes:
                dims = s[3]
                halves.append([d / 2 for d in dims] if s[2] == p.GEOM_BOX else [0, 0, 0])
                radii.append(dims[0] if s[2] == p.GEOM_SPHERE else dims[1] if s[2] in (p.GEOM_CYLINDER, p.GEOM_CAPSULE)
                             else 0)
                lengths.append(dims[0] if s[2] in (p.GEOM_CYLINDER, p.GEOM_CAPSULE) else 0)
            col = p.createCollisionShapeArray(types, radii=radii, halfExtents=halves, lengths=lengths,
                                              collisionFramePositions=[s[5] for s in shapes],
                                              collisionFrameOrientations=[s[6] for s in shapes],
                                              physicsClientId=self.cid)
        pos, orn = p.getBasePositionAndOrientation(sim_body, physicsClientId=sim_cid)
        # The base pose is the centre of mass; shape frames are given relative to it.
        body = p.createMultiBody(0, col, -1, pos, orn, physicsClientId=self.cid)
        self.obstacles[name] = body
        self.obstacle_shapes[name] = records
        return body

    def disable_pair(self, body_a: int, link_a: int, body_b: int, link_b: int) -> None:
        p.setCollisionFilterPair(body_a, body_b, link_a, link_b, 0, physicsClientId=self.cid)
        self.disabled_pairs.add((body_a, link_a, body_b, link_b))

    def move_obstacle(self, name: str, pose: Pose) -> None:
        p.resetBasePositionAndOrientation(self.obstacles[name], pose.position, pose.orientation,
                                          physicsClientId=self.cid)

    def allow_reference_contacts(self) -> list[tuple]:
        """Switch off the pairs touching right now (call with the robots in their
        reference posture): robot-robot and robot-self pairs, and the contacts of a
        robot's fixed links (those no joint moves: its mounting) with obstacles."""
        cid = self.cid
        p.performCollisionDetection(physicsClientId=cid)
        robots = {r.body: r for r in self.robots.values()}
        allowed = []
        for c in p.getContactPoints(physicsClientId=cid):
            if c[8] >= self.margin_m:
                continue
            both_robots = c[1] in robots and c[2] in robots
            mounting = ((c[1] in robots and c[3] in robots[c[1]].fixed_links)
                        or (c[2] in robots and c[4] in robots[c[2]].fixed_links))
            if both_robots or mounting:
                self.disable_pair(c[1], c[3], c[2], c[4])
                allowed.append((c[1], c[3], c[2], c[4]))
        return allowed

    def attach(self, name: str, obstacle: str, robot: str, link: int) -> None:
        """Carry an obstacle with a robot link from now on (a grasped rigid object)."""
        cid = self.cid
        body = self.obstacles[obstacle]
        r = self.robots[robot]
        link_state = p.getLinkState(r.body, link, computeForwardKinematics=True, physicsClientId=cid)
        obj_pos, obj_orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        inv_pos, inv_orn = p.invertTransform(link_state[4], link_state[5])
        local = p.multiplyTransforms(inv_pos, inv_orn, obj_pos, obj_orn)
        for j in [-1] + list(range(p.getNumJoints(r.body, physicsClientId=cid))):
            if j in r.gripper_links:
                p.setCollisionFilterPair(body, r.body, -1, j, 0, physicsClientId=cid)
        self.attachments[name] = Attachment(body, robot, link, local)

    def detach(self, name: str) -> None:
        a = self.attachments.pop(name)
        r = self.robots[a.robot]
        for j in r.gripper_links:
            p.setCollisionFilterPair(a.body, r.body, -1, j, 1, physicsClientId=self.cid)

    # --- queries -----------------------------------------------------------------------
    def set_joints(self, robot: str, q, which: str = "planned") -> None:
        r = self.robots[robot]
        joints = r.joints if which == "planned" else r.all_joints
        # One call: each resetJointState redoes the whole body's kinematics (6 calls
        # cost 3x this one, measured).
        n = min(len(joints), len(q))
        p.resetJointStatesMultiDof(r.body, joints[:n], [[float(v)] for v in q[:n]], physicsClientId=self.cid)

    def _carry_attachments(self) -> None:
        cid = self.cid
        for a in self.attachments.values():
            s = p.getLinkState(self.robots[a.robot].body, a.link, computeForwardKinematics=True, physicsClientId=cid)
            pos, orn = p.multiplyTransforms(s[4], s[5], *a.local)
            p.resetBasePositionAndOrientation(a.body, pos, orn, physicsClientId=cid)

    def colliding_pairs(self, allowed: frozenset = frozenset(), moving: set | None = None,
                        margin_m: float | None = None) -> list[tuple]:
        """(bodyA, linkA, bodyB, linkB, distance) of contacts closer than the margin
        in the current configuration, except `allowed` (body, link, body, link) pairs
        (ANY_LINK in an allowed pair matches every link of that body). With `moving`
        (body ids), only contacts involving one of those bodies count: a plan is not
        answerable for two things it does not move touching each other."""
        self.checks += 1
        cid = self.cid
        if self.attachments:
            self._carry_attachments()
        margin = self.margin_m if margin_m is None else margin_m
        p.performCollisionDetection(physicsClientId=cid)
        hits = []
        for c in p.getContactPoints(physicsClientId=cid):
            if c[8] >= margin:
                continue
            if moving is not None and c[1] not in moving and c[2] not in moving:
                continue
            if allowed and _is_allowed(allowed, c[1], c[3], c[2], c[4]):
                continue
            hits.append((c[1], c[3], c[2], c[4], c[8]))
        return hits

    def is_valid(self, configuration: dict[str, np.ndarray], allowed: frozenset = frozenset(),
                 margin_m: float | None = None) -> bool:
        """Is this configuration of the named robots clear by the margin (others stay
        where they are)? `margin_m=0` asks only for no real contact."""
        for robot, q in configuration.items():
            self.set_joints(robot, q)
        moving = {self.robots[r].body for r in configuration}
        moving |= {a.body for a in self.attachments.values() if a.robot in configuration}
        self.last_hits = self.colliding_pairs(allowed, moving, margin_m)
        return not self.last_hits

    def clearance(self, robot: str, obstacle: str, max_distance_m: float = 0.05) -> float:
        """Distance (m, negative when they overlap) between a robot and an obstacle in
        the current configuration, from closest-point queries: exact near contact,
        where the contact points behind `colliding_pairs` are not (box-box pairs
        report nothing at 1 mm and spurious 0.1 mm overlaps)."""
        points = p.getClosestPoints(self.robots[robot].body, self.obstacles[obstacle], max_distance_m,
                                    physicsClientId=self.cid)
        return min((c[8] for c in points), default=max_distance_m)

    def link_name(self, body: int, link: int) -> str:
        if link == -1:
            return "base"
        return p.getJointInfo(body, link, physicsClientId=self.cid)[12].decode()

    def close(self) -> None:
        p.disconnect(physicsClientId=self.cid)


def _is_allowed(allowed, body_a, link_a, body_b, link_b) -> bool:
    for ba, la, bb, lb in allowed:
        if ((ba == body_a and la in (ANY_LINK, link_a) and bb == body_b and lb in (ANY_LINK, link_b))
                or (ba == body_b and la in (ANY_LINK, link_b) and bb == body_a and lb in (ANY_LINK, link_a))):
            return True
    return False
