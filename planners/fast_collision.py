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
It also bounds distances (`safe_step`): how far a straight joint move can go from a
configuration with every pair the exact world checks staying clear. That spaces the
exact re-check's samples (planners/ompl_planner.py `edge_valid`); it never decides
validity by itself.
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
from planners.motion_bound import joint_chains, lever_arms, vertices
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
        self.distance_queries = 0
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
        self._refresh_obstacles()

    def _build_pairs(self) -> None:
        w = self.world
        always_off, never_close = set(), set()   # (body, link, body, link), both orders
        for a, la, b, lb in w.disabled_pairs:
            always_off |= {(a, la, b, lb), (b, lb, a, la)}
        for robot in w.robots.values():
            for j in range(p.getNumJoints(robot.body, physicsClientId=w.cid)):
                parent = p.getJointInfo(robot.body, j, physicsClientId=w.cid)[16]
                always_off |= {(robot.body, j, robot.body, parent), (robot.body, parent, robot.body, j)}
            for a, b in never_close_pairs(robot.urdf, robot.flags):
                never_close |= {(robot.body, a, robot.body, b), (robot.body, b, robot.body, a)}
        self.geometry.removeAllCollisionPairs()
        objs = self.geometry.geometryObjects
        # Every pair the exact world checks, never-close ones included: the clearance
        # bounds (`safe_step`) need them all; collision checks skip the never-close ones.
        sampled_out = []
        for i in range(len(objs)):
            for k in range(i + 1, len(objs)):
                if self._robot_of[i] is None and self._robot_of[k] is None:
                    continue  # obstacles never move
                if self._robot_of[i] == self._robot_of[k] and objs[i].parentJoint == objs[k].parentJoint:
                    continue  # rigidly joined: their distance never changes
                links = self._geom_link[i] + self._geom_link[k]
                if links in always_off:
                    continue
                self.geometry.addCollisionPair(pin.CollisionPair(i, k))
                sampled_out.append(links in never_close)
        self._never_close = np.array(sampled_out, dtype=bool)
        self.gdata = pin.GeometryData(self.geometry)
        self.dist_data = pin.GeometryData(self.geometry)
        self._build_spheres()
        meshes = np.array([sum(isinstance(objs[i].geometry, coal.ConvexBase) for i in (pair.first, pair.second))
                           for pair in self.geometry.collisionPairs])
        # PyBullet keeps 1 mm of margin around each convex mesh (boxes keep none); coal keeps none.
        self._mesh_pad = meshes * MESH_MARGIN_M
        for k, pad in enumerate(self._mesh_pad):
            self.gdata.collisionRequests[k].security_margin = w.margin_m + pad
        self.data = self.model.createData()
        # A brute-force AABB sweep over the ~40 geometries beats keeping a tree up to date as
        # the arm moves (bench planning checks/s: naive ~60k, dynamic AABB tree ~40k, SaP 11k,
        # interval tree 18k; the same answers on 24,000 configurations, measured).
        self.broadphase = pin.BroadPhaseManager_NaiveCollisionManager(self.model, self.geometry, self.gdata)
        self._pairs_for.clear()
        self._active_key = None
        self._step_weights: dict[tuple, np.ndarray] = {}

    def _build_spheres(self) -> None:
        """A sphere around each geometry (centre in its own frame) and, for box obstacles,
        the box itself: cheap lower bounds on each pair's distance (`safe_step`)."""
        objs = self.geometry.geometryObjects
        centres, radii = [], []
        for obj in objs:
            g = obj.geometry
            if isinstance(g, coal.Sphere):
                centre, radius = np.zeros(3), g.radius
            elif isinstance(g, (coal.Cylinder, coal.Capsule)):
                centre = np.zeros(3)
                radius = g.halfLength + g.radius if isinstance(g, coal.Capsule) else np.hypot(g.radius, g.halfLength)
            else:
                points = vertices(g)
                centre = (points.min(axis=0) + points.max(axis=0)) / 2
                radius = float(np.max(np.linalg.norm(points - centre, axis=1)))
            centres.append(centre)
            radii.append(radius)
        self._sphere_local, self._sphere_r = np.array(centres), np.array(radii)
        self._robot_geoms = [g for g in range(len(objs)) if self._robot_of[g] is not None]
        pairs = [(pair.first, pair.second) for pair in self.geometry.collisionPairs]
        # A box obstacle is bounded by itself; its pairs are sphere-to-box, the rest sphere-to-sphere.
        is_box = [self._robot_of[g] is None and isinstance(objs[g].geometry, coal.Box) for g in range(len(objs))]
        self._box_pairs = np.array([k for k, (a, b) in enumerate(pairs) if is_box[a] or is_box[b]], dtype=int)
        self._ball_pairs = np.array([k for k, (a, b) in enumerate(pairs) if not (is_box[a] or is_box[b])], dtype=int)
        ends = np.array(pairs, dtype=int).reshape(-1, 2)
        self._ball_ends = ends[self._ball_pairs]
        self._box_ends = np.array([(a, b) if is_box[b] else (b, a) for a, b in ends[self._box_pairs]],
                                  dtype=int).reshape(-1, 2)
        self._refresh_obstacles()

    def _refresh_obstacles(self) -> None:
        """World centres of the obstacles' spheres as they stand, and each box obstacle's frame."""
        objs = self.geometry.geometryObjects
        self._centres = np.zeros((len(objs), 3))
        for g, obj in enumerate(objs):
            if self._robot_of[g] is None:   # on the universe joint: the placement is the world pose
                self._centres[g] = obj.placement.rotation @ self._sphere_local[g] + obj.placement.translation
        boxes = [objs[g] for g in self._box_ends[:, 1].tolist()]
        self._box_rot = np.array([np.array(o.placement.rotation) for o in boxes]).reshape(-1, 3, 3)
        self._box_pos = np.array([np.array(o.placement.translation) for o in boxes]).reshape(-1, 3)
        self._box_half = np.array([np.asarray(o.geometry.halfSide, dtype=float) for o in boxes]).reshape(-1, 3)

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

    def copy_still_robots(self, moving) -> None:
        """Put every robot not in `moving` where it stands in the exact world (a plan moves
        only its robots; the others must be the same obstacles in both)."""
        for name, robot in self.world.robots.items():
            if name not in moving:
                states = p.getJointStates(robot.body, robot.all_joints, physicsClientId=self.world.cid)
                self.set_joints(name, [st[0] for st in states], which="all")

    def _pair_mask(self, robots: frozenset, allowed: frozenset) -> np.ndarray:
        """Per pair: involves a robot in `robots` and is not `allowed` (as `CollisionWorld`)."""
        key = (robots, allowed)
        if key not in self._pairs_for:
            mask = []
            for pair in self.geometry.collisionPairs:
                a, b = pair.first, pair.second
                moving = self._robot_of[a] in robots or self._robot_of[b] in robots
                mask.append(moving and not (allowed and _allowed(allowed, self._geom_link[a], self._geom_link[b])))
            self._pairs_for[key] = np.array(mask, dtype=bool)
        return self._pairs_for[key]

    def _activate(self, robots: frozenset, allowed: frozenset) -> None:
        key = (robots, allowed)
        if key == self._active_key:
            return
        for k, on in enumerate(self._pair_mask(robots, allowed) & ~self._never_close):
            self.gdata.activateCollisionPair(k) if on else self.gdata.deactivateCollisionPair(k)
        self._active_key = key

    def is_valid(self, configuration: dict[str, np.ndarray], allowed: frozenset = frozenset()) -> bool:
        """As `CollisionWorld.is_valid` at the world's margin, but more cautious (see above)."""
        self.checks += 1
        for robot, q in configuration.items():
            self.set_joints(robot, q)
        self._activate(frozenset(configuration), allowed)
        return not pin.computeCollisions(self.model, self.data, self.broadphase, self.q, True)

    # --- clearance bounds -------------------------------------------------------------
    def _weights(self, robots: tuple[str, ...]) -> np.ndarray:
        """(pairs, 6 x robots): for each pair, the lever arm of each planned joint that moves
        its two geometries relative to each other, 0 for the others. Turning those joints
        by dq changes the pair's distance by at most weights @ |dq| (motion_bound.py)."""
        if robots not in self._step_weights:
            chains = joint_chains(self.model)
            columns = [(r, self._joint_id[r][j], lever) for r in robots
                       for j, lever in zip(self.world.robots[r].joints, self.lever_arms(r))]
            objs = self.geometry.geometryObjects
            weights = np.zeros((len(self.geometry.collisionPairs), len(columns)))
            for k, pair in enumerate(self.geometry.collisionPairs):
                ends = [(self._robot_of[g], set(chains[objs[g].parentJoint])) for g in (pair.first, pair.second)]
                (ra, ca), (rb, cb) = ends
                for c, (robot, joint, lever) in enumerate(columns):
                    if ra == rb == robot:
                        moves = joint in (ca ^ cb)   # only joints between the two links move one against the other
                    else:
                        moves = (ra == robot and joint in ca) or (rb == robot and joint in cb)
                    weights[k, c] = lever if moves else 0.0
            self._step_weights[robots] = weights
        return self._step_weights[robots]

    def _cheap_gaps(self, robots: tuple[str, ...], q: np.ndarray) -> np.ndarray:
        """Per pair, a lower bound on PyBullet's distance with the robots at q: spheres
        around both geometries, or a sphere and the box itself, minus the mesh pads."""
        for robot, part in zip(robots, np.split(np.asarray(q, float), len(robots))):
            self.set_joints(robot, part)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.dist_data, self.q)
        centres = self._centres.copy()
        placed = np.array([self.dist_data.oMg[g].homogeneous for g in self._robot_geoms])
        centres[self._robot_geoms] = (np.einsum("gij,gj->gi", placed[:, :3, :3], self._sphere_local[self._robot_geoms])
                                      + placed[:, :3, 3])
        low = np.full(len(self.geometry.collisionPairs), np.inf)
        a, b = self._ball_ends[:, 0], self._ball_ends[:, 1]
        low[self._ball_pairs] = np.linalg.norm(centres[a] - centres[b], axis=1) - self._sphere_r[a] - self._sphere_r[b]
        if len(self._box_pairs):
            ball = self._box_ends[:, 0]
            local = np.einsum("kji,kj->ki", self._box_rot, centres[ball] - self._box_pos)   # R^T (c - t)
            outside = np.maximum(np.abs(local) - self._box_half, 0.0)
            low[self._box_pairs] = np.linalg.norm(outside, axis=1) - self._sphere_r[ball]
        return low - self._mesh_pad

    def pair_gaps(self, robots: list[str], q: np.ndarray) -> tuple[list[tuple], np.ndarray, np.ndarray]:
        """For checking the bounds: each pair's (body, link, body, link) in the exact world,
        its cheap lower bound and its coal one (as `safe_step` uses them), robots at q."""
        cheap = self._cheap_gaps(tuple(robots), q)
        fine = np.array([pin.computeDistance(self.geometry, self.dist_data, k).min_distance
                         for k in range(len(cheap))]) - self._mesh_pad
        links = [self._geom_link[pair.first] + self._geom_link[pair.second] for pair in self.geometry.collisionPairs]
        return links, cheap, fine

    def safe_step(self, robots: list[str], q: np.ndarray, dq: np.ndarray, allowed: frozenset = frozenset(),
                  clear_m: float = 0.0, wanted: float = np.inf) -> float:
        """The largest s >= 0, up to `wanted`, such that every pair the exact world checks
        (never-close pairs included) stays at least `clear_m` apart all along the straight
        joint-space move from q to q + s * dq. A pair's distance at q is bounded below by
        spheres around its geometries (or the box itself, for a box obstacle), minus the
        1 mm per mesh PyBullet adds; on the way it shrinks by at most weights @ |s dq|.
        Pairs are taken nearest-first (by that bound) and, while a pair could still limit
        s, its bound is replaced by coal's distance between them (a hull encloses the
        pieces it wraps, so that too is a lower bound): usually a handful of coal calls.
        0 when q itself is not that clear; `wanted` when nothing limits s sooner."""
        self.distance_queries += 1
        robots = tuple(robots)
        closing = self._weights(robots) @ np.abs(np.asarray(dq, float))
        live = self._pair_mask(frozenset(robots), allowed) & (closing > 0)   # pairs this move can close
        low = self._cheap_gaps(robots, q)
        with np.errstate(divide="ignore", invalid="ignore"):
            reach = np.where(live, (low - clear_m) / closing, np.inf)
        best = wanted
        for k in np.argsort(reach).tolist():   # nearest first; coal only where the spheres are not enough
            if reach[k] >= best:
                break
            gap = pin.computeDistance(self.geometry, self.dist_data, k).min_distance - self._mesh_pad[k]
            if gap < clear_m:
                return 0.0
            best = min(best, (gap - clear_m) / closing[k])
        return float(best)


def _allowed(allowed, a: tuple[int, int], b: tuple[int, int]) -> bool:
    for ba, la, bb, lb in allowed:
        if ((ba == a[0] and la in (ANY_LINK, a[1]) and bb == b[0] and lb in (ANY_LINK, b[1]))
                or (ba == b[0] and la in (ANY_LINK, b[1]) and bb == a[0] and lb in (ANY_LINK, a[1]))):
            return True
    return False
