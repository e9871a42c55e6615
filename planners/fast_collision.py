"""A collision checker built for planning: Pinocchio kinematics, coal geometry, one C++ call per check.

`CollisionWorld` (planners/collision.py) is exact but slow for a planner's inner
loop: every check is three PyBullet calls, and setting the joints alone costs more
than the geometry (measured: ~20 of ~55 us, and ~40 us with no collision pair at
all). This checker mirrors that world — the same robots from the same URDFs at the
same bases, the same obstacle shapes and poses, the same switched-off pairs — in
Pinocchio (forward kinematics) and coal (narrow phase), so a check is one
`computeCollisions` call that stops at the first pair closer than the margin.

What it gives up for speed, and why that is safe:
- each arm link's collision meshes (a few convex pieces from V-HACD) become one
  convex hull: it encloses them, so the checker can only be more cautious (the
  margin grows by the 1 mm PyBullet keeps around each mesh);
- self pairs that 10,000 random configurations never brought within 2 cm are
  skipped (planners/pair_filter.py, cached per robot model);
- while a rigid object is attached to a robot, it is not modelled: `usable` is
  False and the planner checks with the exact world.
A planner using it re-checks its final path densely in the exact world
(planners/ompl_planner.py), so nothing it returns collides there.
Pairs that may touch are as in the exact world (its `disabled_pairs`, the parent
links PyBullet excludes, a caller's `allowed` pairs for one motion); only pairs with
a moving robot's link count, as in `CollisionWorld.is_valid`.
"""
from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pybullet as p
import trimesh

from app.spatial import quat_to_matrix
from planners.collision import ANY_LINK, CollisionWorld
from planners.motion_bound import lever_arms
from planners.pair_filter import never_close_pairs


MESH_MARGIN_M = 0.001


def _se3(position, orientation) -> pin.SE3:
    return pin.SE3(quat_to_matrix(orientation), np.asarray(position, dtype=float))


def _shape(kind: int, dims, mesh_points=()) -> coal.CollisionGeometry:
    if kind == p.GEOM_MESH:  # PyBullet collides a moving mesh as its convex hull; so do we
        hull = trimesh.convex.convex_hull(np.asarray(mesh_points, dtype=float))
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(hull.faces), len(hull.vertices))
        model.addVertices(np.asarray(hull.vertices, dtype=float))
        model.addTriangles(np.asarray(hull.faces, dtype=np.int64))
        model.endModel()
        model.buildConvexHull(True, "Qt")
        return model.convex
    if kind == p.GEOM_BOX:
        return coal.Box(*dims[:3])
    if kind == p.GEOM_SPHERE:
        return coal.Sphere(dims[0])
    if kind == p.GEOM_CYLINDER:
        return coal.Cylinder(dims[1], dims[0])
    if kind == p.GEOM_CAPSULE:
        return coal.Capsule(dims[1], dims[0])
    raise ValueError(f"no coal shape for PyBullet geometry type {kind}")


class FastChecker:
    def __init__(self, world: CollisionWorld):
        self.world = world
        self.model, self.geometry = pin.Model(), pin.GeometryModel()
        self._q_index: dict[str, dict[int, int]] = {}     # robot -> PyBullet joint -> index in q
        self._joint_id: dict[str, dict[int, int]] = {}    # robot -> PyBullet joint -> Pinocchio joint
        self._levers: dict[str, np.ndarray] = {}
        self._geom_link: list[tuple[int, int]] = []       # per geometry: (exact-world body, link)
        self._robot_of: list[str | None] = []
        self._obstacle_geoms: dict[str, list[tuple[int, pin.SE3]]] = {}
        self.checks = 0
        self._built = False
        for name, robot in world.robots.items():
            self._add_robot(name, robot)
        for name in world.obstacles:
            self.add_obstacle(name)
        self.data = self.model.createData()
        self.q = pin.neutral(self.model)
        for name, robot in world.robots.items():  # start where the exact world's robots are
            states = p.getJointStates(robot.body, robot.all_joints, physicsClientId=world.cid)
            self.set_joints(name, [st[0] for st in states], which="all")
        self._pairs_for: dict[tuple, np.ndarray] = {}
        self._active_key = None
        self._build_pairs()
        self._built = True

    # --- building -------------------------------------------------------------------
    def _add_robot(self, name: str, robot) -> None:
        cid = self.world.cid
        model, geometry = pin.buildModelsFromUrdf(robot.urdf, geometry_types=[pin.GeometryType.COLLISION])[:2]
        prefix = f"{name}/"
        for i in range(1, len(model.names)):
            model.names[i] = prefix + model.names[i]
        for frame in model.frames:
            frame.name = prefix + frame.name
        link_index = {p.getBodyInfo(robot.body, physicsClientId=cid)[0].decode(): -1}
        for j in range(p.getNumJoints(robot.body, physicsClientId=cid)):
            link_index[p.getJointInfo(robot.body, j, physicsClientId=cid)[12].decode()] = j
        links = []
        for g in geometry.geometryObjects:
            links.append(link_index[g.name.rsplit("_", 1)[0]])
            g.name = prefix + g.name
            if isinstance(g.geometry, coal.BVHModelBase):  # a mesh: its convex hull
                g.geometry.buildConvexHull(True, "Qt")  # a true hull: coal's support search needs one
                g.geometry = g.geometry.convex
        first_joint = self.model.njoints
        self.model, self.geometry = pin.appendModel(self.model, model, self.geometry, geometry, 0,
                                                    _se3(robot.base.position, robot.base.orientation))
        self._geom_link += [(robot.body, link) for link in links]
        self._robot_of += [name] * len(links)
        by_name = {p.getJointInfo(robot.body, j, physicsClientId=cid)[1].decode(): j for j in robot.all_joints}
        self._q_index[name], self._joint_id[name] = {}, {}
        for jid in range(first_joint, self.model.njoints):
            joint_name = self.model.names[jid][len(prefix):]
            if joint_name in by_name:
                self._q_index[name][by_name[joint_name]] = self.model.joints[jid].idx_q
                self._joint_id[name][by_name[joint_name]] = jid

    def add_obstacle(self, name: str) -> None:
        """Mirror an obstacle of the exact world (call after `CollisionWorld.add_obstacle_copy`)."""
        body = self.world.obstacles[name]
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.world.cid)
        base = _se3(pos, orn)
        entries = []
        for k, shape in enumerate(self.world.obstacle_shapes[name]):
            local = _se3(shape.position, shape.orientation)
            obj = pin.GeometryObject(f"obstacle/{name}_{k}", 0, 0, base * local,
                                     _shape(shape.kind, shape.dims, shape.mesh_points))
            entries.append((self.geometry.addGeometryObject(obj), local))
            self._geom_link.append((body, -1))
            self._robot_of.append(None)
        self._obstacle_geoms[name] = entries
        if self._built:  # added after construction: new data and pairs
            self._build_pairs()

    def move_obstacle(self, name: str, position, orientation) -> None:
        base = _se3(position, orientation)
        for index, local in self._obstacle_geoms[name]:
            self.geometry.geometryObjects[index].placement = base * local

    def _build_pairs(self) -> None:
        w = self.world
        disabled = set()
        for a, la, b, lb in w.disabled_pairs:
            disabled |= {(a, la, b, lb), (b, lb, a, la)}
        for robot in w.robots.values():
            for j in range(p.getNumJoints(robot.body, physicsClientId=w.cid)):
                parent = p.getJointInfo(robot.body, j, physicsClientId=w.cid)[16]
                disabled |= {(robot.body, j, robot.body, parent), (robot.body, parent, robot.body, j)}
            for a, b in never_close_pairs(robot.urdf, robot.flags):
                disabled |= {(robot.body, a, robot.body, b), (robot.body, b, robot.body, a)}
        self.geometry.removeAllCollisionPairs()
        objs = self.geometry.geometryObjects
        for i in range(len(objs)):
            for k in range(i + 1, len(objs)):
                if self._robot_of[i] is None and self._robot_of[k] is None:
                    continue  # obstacles never move
                if self._robot_of[i] == self._robot_of[k] and objs[i].parentJoint == objs[k].parentJoint:
                    continue  # rigidly joined: their distance never changes
                if self._geom_link[i] + self._geom_link[k] in disabled:
                    continue
                self.geometry.addCollisionPair(pin.CollisionPair(i, k))
        self.gdata = pin.GeometryData(self.geometry)
        for k, pair in enumerate(self.geometry.collisionPairs):
            # PyBullet keeps 1 mm of margin around each convex mesh (boxes keep none); coal keeps none.
            meshes = sum(isinstance(objs[i].geometry, coal.ConvexBase) for i in (pair.first, pair.second))
            self.gdata.collisionRequests[k].security_margin = w.margin_m + meshes * MESH_MARGIN_M
        self.data = self.model.createData()
        self.broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, self.geometry, self.gdata)
        self._pairs_for.clear()
        self._active_key = None

    def lever_arms(self, robot: str) -> np.ndarray:
        """Per planned joint, the farthest any of the robot's collision geometry can be
        from that joint's axis (m): planners/motion_bound.py."""
        if robot not in self._levers:
            r = self.world.robots[robot]
            self._levers[robot] = lever_arms(self.model, self.geometry, [self._joint_id[robot][j] for j in r.joints])
        return self._levers[robot]

    # --- queries ----------------------------------------------------------------------
    @property
    def usable(self) -> bool:
        return not self.world.attachments

    def set_joints(self, robot: str, q, which: str = "planned") -> None:
        r, index = self.world.robots[robot], self._q_index[robot]
        joints = r.joints if which == "planned" else r.all_joints
        for j, v in zip(joints, q):
            self.q[index[j]] = v

    def _activate(self, robots: frozenset, allowed: frozenset) -> None:
        key = (robots, allowed)
        if key == self._active_key:
            return
        if key not in self._pairs_for:
            mask = []
            for pair in self.geometry.collisionPairs:
                a, b = pair.first, pair.second
                moving = self._robot_of[a] in robots or self._robot_of[b] in robots
                mask.append(moving and not (allowed and _allowed(allowed, self._geom_link[a], self._geom_link[b])))
            self._pairs_for[key] = np.array(mask)
        for k, on in enumerate(self._pairs_for[key]):
            self.gdata.activateCollisionPair(k) if on else self.gdata.deactivateCollisionPair(k)
        self._active_key = key

    def is_valid(self, configuration: dict[str, np.ndarray], allowed: frozenset = frozenset()) -> bool:
        """As `CollisionWorld.is_valid` at the world's margin, but more cautious (see above)."""
        self.checks += 1
        for robot, q in configuration.items():
            self.set_joints(robot, q)
        self._activate(frozenset(configuration), allowed)
        return not pin.computeCollisions(self.model, self.data, self.broadphase, self.q, True)


def _allowed(allowed, a: tuple[int, int], b: tuple[int, int]) -> bool:
    for ba, la, bb, lb in allowed:
        if ((ba == a[0] and la in (ANY_LINK, a[1]) and bb == b[0] and lb in (ANY_LINK, b[1]))
                or (ba == b[0] and la in (ANY_LINK, b[1]) and bb == a[0] and lb in (ANY_LINK, a[1]))):
            return True
    return False
