"""The layer pinch (work in progress, issue 10): a layer of towel caught between two
distal pads, held by friction. Not yet the scene's default (`SceneConfig.pinch`): the
poke-and-pinch of `pick_towel` does not yet succeed with it; see issue 10's notes.


A friction-only pinch of a towel in PyBullet does not work (DESIGN.md §4): the soft
body's nodes are 33 mm apart, the pads squeeze through the cloth between them and
meet, and nothing is left to press on. So the pinched layer gets a rigid stand-in
that the pads really squeeze, and the physics engine decides the rest:

1. Something must be between the pads. Each control period, for a gripper that
   holds nothing, rays are cast from a grid on finger a's distal pad face along its
   normal to finger b's face. A pinch forms only where the towel's surface (its
   triangles) crosses such a ray inside both pads' footprints, the two faces oppose
   (`max_wedge_deg`), both pads touch the towel (simulator contacts) and the gap
   there lies between `min_layer_m` (pads that have met hold nothing) and
   `max_layer_m` (two soft-body collision margins: where the towel first stops a pad).
2. The layer. A thin box (`carrier`) as thick as the narrowest gap it spans is put
   between the faces where the towel crosses, and the nearest towel nodes are
   anchored to it. It collides with this gripper's distal links and pads only, so
   the fingers squeeze a rigid body and stop at the layer's thickness; the normal
   force is the contact force Bullet computes from the fingers' torque balance.
   Those contacts are frictionless: the carrier is held to finger a's pad by a
   point-to-point constraint whose `maxForce` is set each control period to
   friction x the squeeze (both faces' normal forces, smoothed over
   `squeeze_smoothing_s`: contact forces on a squeezed light body flicker per
   step). Pulled harder, it slides; the pivot then moves to where the carrier is,
   so a slip is kept. Its weight is cancelled each step (it stands for towel that
   the nodes already weigh).
3. Let go. When the pad faces no longer press on the carrier (geometry, within
   `squeeze_gap_m`) or it has left a footprint, for `release_periods` control
   periods, its anchors, hold and body are removed. Each gripper anchors only
   nodes no other gripper holds: PyBullet's removeConstraint on an anchor drops
   every anchor on that node, so a release never disturbs the other gripper's hold.

Why not Bullet's contact friction for the hold: measured on a hanging towel, a
carrier held by pad friction crept down at loads far below friction x normal force
(the soft-body anchors are solved apart from the rigid contacts), so the limit is
a constraint's force cap, as DESIGN §4 measured it (slip within 1-3% of the load).
Known gaps (issue 10): the cap acts per world axis, not on the force's magnitude;
the towel's own soft contacts with the pads add friction the cap does not count.

One more thing the thin soft body cannot resolve: a pad pressed onto the towel goes
through it to the table, and would then grip the wood (pad x table friction 0.72)
when it should slide with the towel under it (towel x table 0.3). So while a pad's
table contacts lie under the towel, that pad takes the towel's friction coefficient
(PyBullet multiplies the two bodies' coefficients), and its own again elsewhere
(`pad_friction_through_towel`; `approach_tolerance` reports both).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.gripper.params import FINGERS
from app.gripper.towel_grasp import pad_friction_through_towel
from app.spatial import quat_to_matrix


@dataclass(frozen=True)
class PinchRule:
    min_layer_m: float = 0.0015     # a gap this small has no towel in it: the pads met
    max_layer_m: float = 0.010      # two 5 mm collision margins of the soft body
    max_wedge_deg: float = 40.0     # angle between the two pad faces (0: parallel, facing)
    min_rays: int = 2               # rays of RAY_GRID that must cross towel between the pads
    # Heavy enough for the contact solver to hold it between two stiff fingers with the
    # towel's anchors pulling (10 g carriers were pressed 3 mm into the pads); its
    # weight is cancelled, so the towel carries no more than its own.
    carrier_mass_kg: float = 0.03
    anchor_radius_m: float = 0.030  # nodes this close to the carrier are anchored (33 mm spacing)
    max_anchored_nodes: int = 2     # a short hinge line, not a rigid patch
    release_periods: int = 2       # control periods not squeezed before the towel is let go
    squeeze_gap_m: float = 0.001   # a face this far from the carrier no longer presses on it
    squeeze_smoothing_s: float = 0.05  # contact forces on a squeezed light body flicker per step
    slip_step_m: float = 0.0003    # a carrier this far from its pivot has slipped
    pad_friction_through_towel: bool = True


RAY_GRID = (5, 9)   # rays across x along pad a's face: 5.5 mm x 5 mm apart


@dataclass
class Pinch:
    carrier: int
    anchors: list[int]
    nodes: list[int]
    thickness_m: float
    vertices: np.ndarray            # the carrier's shape in its own frame
    hold: int = -1                  # the friction-limited constraint carrier -> finger a's pad
    pivot: np.ndarray | None = None  # where the hold keeps the carrier, in pad a's frame
    normal_n: float = 0.0           # smoothed squeeze: both faces' contact normal forces
    lost_periods: int = 0
    formed_at_s: float = 0.0
    slipped_m: float = 0.0          # how far the carrier has slid along the pads in total


def ray_triangle_hits(origins, direction, max_t, vertices, triangles) -> np.ndarray:
    """Distance along `direction` to the first triangle each ray crosses within
    (0, max_t) (Moller-Trumbore), or inf: origins (R, 3), max_t (R,)."""
    v0, v1, v2 = (vertices[triangles[:, k]] for k in range(3))
    e1, e2 = v1 - v0, v2 - v0
    h = np.cross(direction, e2)                      # (T, 3)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origins[:, None, :] - v0[None, :, :]        # (R, T, 3)
    u = np.einsum("rtj,tj->rt", s, h) * inv
    q = np.cross(s, e1[None, :, :])
    v = np.einsum("j,rtj->rt", direction, q) * inv
    t = np.einsum("tj,rtj->rt", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0) & (t < max_t[:, None])
    return np.where(hit, t, np.inf).min(axis=1) if len(triangles) else np.full(len(origins), np.inf)


class LayerPinch:
    def __init__(self, towel, grippers: dict, table: int, rule: PinchRule = PinchRule()):
        self.towel, self.grippers, self.table, self.rule = towel, grippers, table, rule
        self.pinches: dict[str, Pinch | None] = {name: None for name in grippers}
        self._pad_over_towel: dict[tuple, bool] = {}
        self.world = next(iter(grippers.values())).world
        self.world.add_step_hook(self._cancel_carrier_weight)

    # --- what the rest of the app reads ----------------------------------------------
    @property
    def held_nodes(self) -> dict[str, list[int]]:
        return {name: (pinch.nodes if pinch else []) for name, pinch in self.pinches.items()}

    def holding(self, name: str) -> bool:
        """A pinch exists and both pad faces still press on its carrier, inside their footprints."""
        pinch = self.pinches[name]
        return pinch is not None and self._squeezed(self.grippers[name], pinch)

    def squeeze_n(self, name: str) -> dict[str, float]:
        """Normal force (N) of each finger's contacts on the carrier; zeros without a pinch."""
        forces = {f: 0.0 for f in FINGERS}
        pinch, gripper = self.pinches[name], self.grippers[name]
        if pinch is None:
            return forces
        finger_of = self._finger_links(gripper)
        for c in p.getContactPoints(pinch.carrier, gripper.body, physicsClientId=gripper.world.cid):
            if c[4] in finger_of:
                forces[finger_of[c[4]]] += c[9]
        return forces

    def friction_coefficient(self, name: str) -> float:
        """Towel on silicone: PyBullet's rule for two bodies, the product of their coefficients."""
        gripper = self.grippers[name]
        pad = p.getDynamicsInfo(gripper.body, gripper.pad_links["a"][1], physicsClientId=gripper.world.cid)[1]
        return self.towel.config.friction * pad

    def friction_limit_n(self, name: str) -> float:
        """The most this pinch holds now: friction x the smoothed squeeze, both faces."""
        pinch = self.pinches[name]
        return 0.0 if pinch is None else self.friction_coefficient(name) * pinch.normal_n

    # --- the period hook --------------------------------------------------------------
    def update(self) -> None:
        nodes = self.towel.node_positions()
        for name, gripper in self.grippers.items():
            if self.rule.pad_friction_through_towel:
                pad_friction_through_towel(gripper, self.towel, self.table, nodes, self._pad_over_towel)
            pinch = self.pinches[name]
            if pinch is not None:
                if self._squeezed(gripper, pinch):
                    pinch.lost_periods = 0
                    self._limit_hold(name, gripper, pinch)
                else:
                    pinch.lost_periods += 1
                    if pinch.lost_periods >= self.rule.release_periods:
                        self.release(name)
                continue
            self._try_to_pinch(name, gripper, nodes)

    def release(self, name: str) -> None:
        pinch = self.pinches[name]
        if pinch is None:
            return
        cid = self.towel.cid
        for anchor in pinch.anchors:  # anchors first: removing the body first crashes Bullet
            p.removeConstraint(anchor, physicsClientId=cid)
        p.removeConstraint(pinch.hold, physicsClientId=cid)
        p.removeBody(pinch.carrier, physicsClientId=cid)
        self.pinches[name] = None

    # --- forming a pinch --------------------------------------------------------------
    def layer_between_pads(self, gripper, nodes: np.ndarray):
        """Where towel lies between the two distal pad faces: the (y, z) coordinates on
        pad a's face of the rays that cross it, or None."""
        faces = gripper.distal_pad_faces()
        a, b = faces["a"], faces["b"]
        if a.normal @ b.normal > -math.cos(math.radians(self.rule.max_wedge_deg)):
            return None
        nu, nv = RAY_GRID
        y, z = (g.ravel() for g in np.meshgrid(np.linspace(-1, 1, nu) * a.half_width,
                                                np.linspace(-1, 1, nv) * a.half_length))
        origins = a.centre + np.outer(y, a.rotation[:, 1]) + np.outer(z, a.rotation[:, 2])
        gap = self._gaps(a, b, origins)
        usable = (gap > self.rule.min_layer_m) & (gap < self.rule.max_layer_m) & b.covers(origins + np.outer(gap, a.normal))
        if usable.sum() < self.rule.min_rays:
            return None
        near = np.linalg.norm(nodes - (a.centre + b.centre) / 2, axis=1) < 0.08
        triangles = self.towel.triangles[near[self.towel.triangles].any(axis=1)]
        crossed = np.isfinite(ray_triangle_hits(origins[usable], a.normal, gap[usable], nodes, triangles))
        if crossed.sum() < self.rule.min_rays:
            return None
        return np.column_stack([y[usable][crossed], z[usable][crossed]])

    @staticmethod
    def _gaps(a, b, points) -> np.ndarray:
        """Distance from points on face a, along a's normal, to face b's plane."""
        return ((b.centre - points) @ b.normal) / (a.normal @ b.normal)

    def _try_to_pinch(self, name, gripper, nodes) -> None:
        if self._touching_fingers(gripper, self.towel.body) != set(FINGERS):
            return
        crossings = self.layer_between_pads(gripper, nodes)
        if crossings is None:
            return
        faces = gripper.distal_pad_faces()
        a, b = faces["a"], faces["b"]
        # The carrier covers the face where the towel crosses (half a ray spacing
        # beyond the outer rays, within the face) and fills the gap there.
        nu, nv = RAY_GRID
        pad_half = np.array([a.half_width, a.half_length])
        spacing = 2 * pad_half / (np.array([nu, nv]) - 1)
        low = np.maximum(crossings.min(axis=0) - spacing / 2, -pad_half)
        high = np.minimum(crossings.max(axis=0) + spacing / 2, pad_half)
        corners = np.array([a.centre + y * a.rotation[:, 1] + z * a.rotation[:, 2]
                            for y in (low[0], high[0]) for z in (low[1], high[1])])
        gaps = self._gaps(a, b, corners)
        if gaps.min() < self.rule.min_layer_m:
            return
        # As thick as the narrowest gap it spans, everywhere: a towel layer is as thick
        # pulled towards the tips as towards the palm (a wedge-shaped one would jam).
        skin = 0.0002  # starts just clear of both faces; the squeeze closes it
        bottom = corners + skin * a.normal
        top = corners + (gaps.min() - skin) * a.normal
        vertices = np.vstack([bottom, top])
        carrier = self._make_carrier(gripper, vertices)
        centre = vertices.mean(axis=0)
        held = {n for other in self.pinches.values() if other for n in other.nodes}
        distance = np.linalg.norm(nodes - centre, axis=1)
        chosen = [int(i) for i in np.argsort(distance)
                  if distance[i] < self.rule.anchor_radius_m and int(i) not in held][: self.rule.max_anchored_nodes]
        if not chosen:
            p.removeBody(carrier, physicsClientId=gripper.world.cid)
            return
        cid = gripper.world.cid
        anchors = [p.createSoftBodyAnchor(self.towel.body, i, carrier, -1, physicsClientId=cid) for i in chosen]
        pivot = self._in_pad_frame(gripper, carrier)
        hold = p.createConstraint(carrier, -1, gripper.body, gripper.pad_links["a"][1], p.JOINT_POINT2POINT,
                                  [0, 0, 0], [0, 0, 0], pivot.tolist(), physicsClientId=cid)
        p.changeConstraint(hold, maxForce=0.0, physicsClientId=cid)  # no squeeze yet, no hold
        self.pinches[name] = Pinch(carrier, anchors, chosen, float(gaps.min()), vertices - centre, hold, pivot,
                                   formed_at_s=gripper.world.sim_time)

    def _limit_hold(self, name, gripper, pinch: Pinch) -> None:
        """Coulomb's law on the hold: at most friction x squeeze, and a slip is kept."""
        cid = gripper.world.cid
        squeeze = sum(self.squeeze_n(name).values())
        alpha = 1.0 - math.exp(-gripper.world.config.control_dt / self.rule.squeeze_smoothing_s)
        pinch.normal_n += alpha * (squeeze - pinch.normal_n)
        here = self._in_pad_frame(gripper, pinch.carrier)
        moved = float(np.linalg.norm(here - pinch.pivot))
        kwargs = {}
        if moved > self.rule.slip_step_m:  # it slid: hold it where it is now, not where it was
            pinch.slipped_m += moved
            pinch.pivot = here
            kwargs["jointChildPivot"] = here.tolist()
        p.changeConstraint(pinch.hold, maxForce=self.friction_limit_n(name), physicsClientId=cid, **kwargs)

    def _in_pad_frame(self, gripper, body: int) -> np.ndarray:
        cid = gripper.world.cid
        s = p.getLinkState(gripper.body, gripper.pad_links["a"][1], computeForwardKinematics=True, physicsClientId=cid)
        position = p.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
        inv_pos, inv_orn = p.invertTransform(s[4], s[5])
        return np.array(p.multiplyTransforms(inv_pos, inv_orn, position, [0, 0, 0, 1])[0])

    def _make_carrier(self, gripper, vertices: np.ndarray) -> int:
        """A convex body with these world vertices: the layer's wedge between the faces."""
        cid = gripper.world.cid
        centre = vertices.mean(axis=0)
        shape = p.createCollisionShape(p.GEOM_MESH, vertices=(vertices - centre).tolist(), physicsClientId=cid)
        body = p.createMultiBody(self.rule.carrier_mass_kg, shape, -1, centre.tolist(), physicsClientId=cid)
        # Bullet pads a convex hull by 1 mm; its shape is the layer, so almost none.
        # Frictionless: the hold's friction is the constraint's force limit, not the contacts'.
        p.changeDynamics(body, -1, lateralFriction=0.0, collisionMargin=0.0001,
                         activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
        # It is the towel's layer between the pads: it meets those pads, nothing else.
        p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)
        for link in self._finger_links(gripper):
            p.setCollisionFilterPair(body, gripper.body, -1, link, 1, physicsClientId=cid)
        velocity = p.getLinkState(gripper.body, gripper.pad_links["a"][1], computeLinkVelocity=True,
                                  physicsClientId=cid)[6]
        p.resetBaseVelocity(body, velocity, physicsClientId=cid)
        return body

    # --- helpers ----------------------------------------------------------------------
    def _cancel_carrier_weight(self) -> None:
        lift = [0.0, 0.0, -self.rule.carrier_mass_kg * self.world.config.gravity]
        for pinch in self.pinches.values():
            if pinch is not None:
                position = p.getBasePositionAndOrientation(pinch.carrier, physicsClientId=self.world.cid)[0]
                p.applyExternalForce(pinch.carrier, -1, lift, position, p.WORLD_FRAME, physicsClientId=self.world.cid)

    def _squeezed(self, gripper, pinch: Pinch) -> bool:
        """Geometry, not a contact sample (contacts between a squeezed light body and
        two compliant fingers flicker from step to step): both faces within
        `squeeze_gap_m` of the carrier, and its centre inside both footprints."""
        position, orientation = p.getBasePositionAndOrientation(pinch.carrier, physicsClientId=gripper.world.cid)
        vertices = np.asarray(position) + pinch.vertices @ quat_to_matrix(orientation).T
        centre = np.asarray(position)[None, :]
        faces = gripper.distal_pad_faces().values()
        return all(face.local(vertices)[:, 0].min() < self.rule.squeeze_gap_m and face.covers(centre)[0]
                   for face in faces)

    @staticmethod
    def _finger_links(gripper) -> dict[int, str]:
        """Distal link and distal pad of each finger -> the finger's name."""
        return {link: f for f in FINGERS for link in (gripper.distal_links[f], gripper.pad_links[f][1])}

    def _touching_fingers(self, gripper, body: int) -> set[str]:
        finger_of = self._finger_links(gripper)
        return {finger_of[c[4]] for c in p.getContactPoints(body, gripper.body, physicsClientId=gripper.world.cid)
                if c[4] in finger_of}
