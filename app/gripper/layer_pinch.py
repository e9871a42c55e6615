"""The layer pinch: towel caught between two distal pads, held by friction.

A friction-only pinch of a towel in PyBullet does not work (DESIGN.md §4): the soft
body's nodes are 33 mm apart, the pads squeeze through the cloth between them and
meet, and nothing is left to press on. So a pinched layer gets two rigid stand-ins,
and the physics engine supplies the forces:

1. Something must be between the pads. Each control period, for a gripper that
   holds nothing, rays are cast from a grid on finger a's distal pad face along its
   normal to finger b's face and intersected with the towel's triangles (the soft
   body's contact points cannot say this: they are reported up to 37 mm off the
   pad). A pinch forms only where towel crosses at least `min_rays` rays inside both
   footprints, the faces oppose within `max_wedge_deg`, both fingers touch the towel
   (simulator contacts) and the gap there lies between `min_layer_m` (pads that have
   met hold nothing) and `max_layer_m` (two soft-body collision margins: one ply,
   which the closing pads squeeze through to this gap). A thicker stack (a folded
   edge, two plies resting two margins apart) stops the pads sooner: so, with
   `stall_speed_m_s` set, a pinch also forms where the pads have stopped closing with
   the gap no wider than the plies each ray crosses could hold them (two of the
   towel's margins more for each ply past the first, up to `max_plies`). Measured
   with no pinch allowed to form, pads closing at ~3 mm per control period: the
   fold task's two-ply strip (seed 7, fold 2) slowed them to < 1 mm per period at
   10 mm, then they squeezed it to 5.5 mm over 0.4 s; `pick_towel`'s poked loop
   (seed 0) at 13 mm, then to 7 mm over 0.7 s. Off by default: `pick_towel` stays
   20/20 with it (measured before opening pads stopped counting as stopped), but
   `pass_towel` falls from 29 to 21 of 30 seeds (the giver holds other nodes of the
   loop, and its edge no longer reaches the receiver; docs/folding.md).
2. The layer's thickness: a `spacer`, a thin box as thick as the narrowest gap it
   spans, covering the face where the towel crosses, welded to pad a and colliding
   with finger b alone. The fingers squeeze it and stop at the layer; the squeeze
   (normal force) is the contact force Bullet computes between spacer and pad b from
   the fingers' torque balance, averaged over each control period's physics steps.
3. The hold: towel nodes are anchored to a `patch` (a small body that collides with
   nothing): the nearest the spacer's centre, `max_anchored_nodes`, but at least one of
   each separate piece of towel between the pads (`pad_layer.pieces_between_pads`: a
   two-ply flap's plies are two pieces, and the pads clamp both; the nearest nodes of
   all held fold 2's bottom ply alone on seed 0, its top ply left to hang from the
   crease), and none of towel that is not joined to what lies between them. The patch
   is joined to pad a by point-to-point constraints whose `maxForce` is set every
   control period to share friction x squeeze x 2 (the layer grips on both faces),
   towel-on-silicone friction being the product of the two coefficients as in
   PyBullet. The clamped layer resists turning too (torsional
   friction, about (2/3) x friction force x radius for a disc pressed evenly): three
   constraints at three points of the patch, on a circle of that radius around it in
   the pad's plane, each capped at a third, hold the patch's orientation up to
   about friction force x radius; one point would leave the held towel free to swing
   about it. Pulled or twisted harder, the patch slides or turns with the towel; the
   pivots then move to where its points are, so a slip is kept; when the patch leaves
   pad a's footprint, or pad b stops pressing on the spacer (further than
   `squeeze_gap_m`, or less than `min_squeeze_n`), for `release_periods` periods,
   the pinch is let go. The patch's and spacer's weights are cancelled each step:
   they stand for towel that the nodes already weigh.
4. Per gripper. A gripper anchors only nodes no other gripper holds: PyBullet's
   removeConstraint on an anchor drops every anchor on that node, so a release never
   disturbs another gripper's hold.
5. A release removes the anchors, then the patch and spacer bodies, which takes their
   constraints with them. It never calls removeConstraint on the hold or the weld:
   PyBullet 3.2.7 (`processRemoveUserConstraintCommand`) reads the removed entry
   through a pointer after `btHashMap::remove` has moved the map's last entry into its
   slot, and when that entry is a soft-body anchor it drops that anchor too. Anchor
   entries are never removed from the map, so releasing the pinch made first dropped
   one of the other pinch's two nodes (`pass_towel`: the giver lost node 25 when the
   receiver let go, and held the towel by one node, free to turn).

Why two bodies and a capped constraint, not one carrier between the pads held by
contact friction (tried first, measured on a hanging towel): the contact-held
carrier crept at loads far below friction x normal force (soft-body anchors are
solved apart from rigid contacts); a free carrier squeezed in the pads' wedge was
pushed out of it; a 10 g one was pressed 3 mm into the pads by the anchors' pull.
The cap acts per world axis (DESIGN §4), not on the force's magnitude.

One more thing the thin soft body cannot resolve: a pad pressed onto the towel goes
through it to the table, and would then grip the wood (pad x table friction 0.72)
when it should slide with the towel under it (towel x table 0.3). So while a pad's
table contacts lie under the towel, that pad takes the towel's friction coefficient,
and its own again elsewhere (`pad_friction_through_towel`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.gripper.pad_layer import RAY_GRID, layer_between_pads, pad_gaps, pieces_between_pads
from app.gripper.params import FINGERS
from app.spatial import mesh_edges, quat_to_matrix


@dataclass(frozen=True)
class PinchRule:
    min_layer_m: float = 0.0015     # a gap this small has no towel in it: the pads met
    max_layer_m: float = 0.010      # one ply: two 5 mm collision margins of the soft body
    # Pads closing slower than this have been stopped by the layer (free: ~0.18 m/s); 0: off,
    # a pinch forms only within `max_layer_m` (fold_towel turns it on; docs/folding.md).
    stall_speed_m_s: float = 0.0
    max_plies: int = 2              # stopped pads: each further ply crossed adds two towel margins
    same_ply_m: float = 0.0005      # crossings closer than this along a ray are one ply (a shared edge)
    max_wedge_deg: float = 40.0     # angle between the two pad faces (0: parallel, facing)
    min_rays: int = 2               # rays of RAY_GRID that must cross towel between the pads
    spacer_mass_kg: float = 0.02
    # The hold sags elastically by about load / mass x dt^2 / erp (DESIGN §4): 50 g at
    # erp 0.8 keeps that under 1 mm at 10 N, below `slip_step_m`, so sag is not slip.
    patch_mass_kg: float = 0.05
    hold_erp: float = 0.8
    anchor_radius_m: float = 0.030  # nodes this close to the patch are anchored (33 mm spacing)
    max_anchored_nodes: int = 2     # a short hinge line, not a rigid patch of cloth
    release_periods: int = 2        # control periods not squeezed before the towel is let go
    squeeze_gap_m: float = 0.001    # pad b this far from the spacer no longer presses on it
    min_squeeze_n: float = 0.1      # ... nor does it below this (smoothed) contact force
    squeeze_grace_s: float = 0.3
    squeeze_smoothing_s: float = 0.02  # over the periods' mean contact forces
    slip_step_m: float = 0.002      # a hold point this far from its pivot has slipped (or turned)
    pad_friction_through_towel: bool = True


@dataclass
class Pinch:
    spacer: int
    weld: int                       # spacer -> pad a
    patch: int
    holds: list[int]                # patch -> pad a at `points`, each capped at a third of the friction limit
    anchors: list[int]
    nodes: list[int]
    thickness_m: float
    spacer_vertices: np.ndarray     # in the spacer's own frame
    b_links: frozenset              # finger b's distal link and pad: what presses on the spacer
    points: np.ndarray              # (3, 3) the held points, in the patch's frame
    pivots: np.ndarray              # (3, 3) where the holds keep them, in pad a's frame
    normal_n: float = -1.0          # smoothed squeeze on one face (N); < 0 until first measured
    lost_periods: int = 0
    formed_at_s: float = 0.0
    slipped_m: float = 0.0          # how far the patch has slid along the pads in total
    squeeze_sum_n: float = 0.0      # summed over this control period's physics steps
    squeeze_steps: int = 0


class LayerPinch:
    def __init__(self, towel, grippers: dict, table: int, rule: PinchRule = PinchRule()):
        self.towel, self.grippers, self.table, self.rule = towel, grippers, table, rule
        self.pinches: dict[str, Pinch | None] = {name: None for name in grippers}
        self._pad_over_towel: dict[tuple, bool] = {}
        self._gap_before: dict[str, float] = {}   # each gripper's pad gap one control period ago
        self.world = next(iter(grippers.values())).world
        self.world.add_step_hook(self._each_step)
        # (sim time, gripper, "formed" | "released", detail): what happened to each pinch
        self.events: list[tuple[float, str, str, str]] = []

    # --- what the rest of the app reads ----------------------------------------------
    @property
    def held_nodes(self) -> dict[str, list[int]]:
        return {name: (pinch.nodes if pinch else []) for name, pinch in self.pinches.items()}

    def holding(self, name: str) -> bool:
        """A pinch exists, pad b presses on its spacer (in contact, with at least
        `min_squeeze_n`) and the patch, with the towel, is still on pad a."""
        pinch = self.pinches[name]
        return (pinch is not None and pinch.normal_n >= self.rule.min_squeeze_n
                and self._squeezed(self.grippers[name], pinch))

    def squeeze_n(self, name: str) -> float:
        """Pad b's contact normal force on the spacer now (N); 0 without a pinch."""
        pinch, gripper = self.pinches[name], self.grippers[name]
        if pinch is None:
            return 0.0
        return float(sum(c[9] for c in p.getContactPoints(pinch.spacer, gripper.body, physicsClientId=gripper.world.cid)
                         if c[4] in pinch.b_links))

    def friction_coefficient(self, name: str) -> float:
        """Towel on silicone, by PyBullet's rule for two bodies: the product of their
        coefficients (the silicone's own, whatever the friction swap gave the pad for the table)."""
        return self.towel.config.friction * self.grippers[name].params.pad_friction

    def friction_limit_n(self, name: str) -> float:
        """The most this pinch holds now: friction x the smoothed squeeze, on both faces."""
        pinch = self.pinches[name]
        return 0.0 if pinch is None else 2 * self.friction_coefficient(name) * max(pinch.normal_n, 0.0)

    def torsion_limit_nm(self, name: str) -> float:
        """About the most torque about the pad's normal this pinch holds now: the
        friction limit at the hold points' radius (each point's cap acts per world
        axis, so up to sqrt 2 more, depending on how the pad is turned)."""
        pinch = self.pinches[name]
        return 0.0 if pinch is None else self.friction_limit_n(name) * float(np.linalg.norm(pinch.points[0]))

    # --- the period hook --------------------------------------------------------------
    def update(self) -> None:
        nodes = self.towel.node_positions()
        for name, gripper in self.grippers.items():
            if self.rule.pad_friction_through_towel:
                pad_friction_through_towel(gripper, self.towel, self.table, nodes, self._pad_over_towel)
            pinch = self.pinches[name]
            if pinch is None:
                self._try_to_pinch(name, gripper, nodes)
                continue
            self._limit_hold(name, gripper, pinch)
            # Just formed, the spacer sits 0.2 mm clear of pad b: the fingers get
            # `squeeze_grace_s` to close on it before a missing squeeze counts.
            young = gripper.world.sim_time - pinch.formed_at_s < self.rule.squeeze_grace_s
            pressed = pinch.normal_n >= self.rule.min_squeeze_n
            if (pressed or young) and self._squeezed(gripper, pinch):
                pinch.lost_periods = 0
                continue
            pinch.lost_periods += 1
            if pinch.lost_periods >= self.rule.release_periods:
                self.release(name, "not squeezed or slid off the pad")

    def release(self, name: str, why: str = "released") -> None:
        pinch = self.pinches[name]
        if pinch is None:
            return
        self.events.append((self.world.sim_time, name, "released", f"{why}; slipped {1000 * pinch.slipped_m:.1f} mm"))
        cid = self.world.cid
        for anchor in pinch.anchors:  # anchors first: removing the body first crashes Bullet
            p.removeConstraint(anchor, physicsClientId=cid)
        for body in (pinch.patch, pinch.spacer):  # with their hold and weld (docstring, 5.)
            p.removeBody(body, physicsClientId=cid)
        self.pinches[name] = None
        self._gap_before.pop(name, None)   # the pads' speed is measured afresh from here

    # --- forming a pinch --------------------------------------------------------------
    def layer_between_pads(self, faces: dict, nodes: np.ndarray, stopped: bool = False):
        """Where towel lies between the two distal pad faces (`Gripper.distal_pad_faces`):
        rows (y, z on pad a's face, plies crossed) for the rays that cross it, or None."""
        return layer_between_pads(faces["a"], faces["b"], nodes, self.towel.triangles,
                                  2 * self.towel.config.collision_margin_m, self.rule, stopped)

    def _pads_stopped(self, name, faces: dict) -> bool:
        """The gap at pad a's centre (`faces`: `Gripper.distal_pad_faces`) shrank by less
        than `stall_speed_m_s` over the last control period, and did not grow: opening
        fingers start slowly too, and they grasp nothing (a pinch formed for 0.08 s as
        fold 1's fingers opened)."""
        gap = float(pad_gaps(faces["a"], faces["b"], faces["a"].centre[None, :])[0])
        before, self._gap_before[name] = self._gap_before.get(name), gap
        return before is not None and 0.0 <= before - gap < self.rule.stall_speed_m_s * self.world.config.control_dt

    def _try_to_pinch(self, name, gripper, nodes) -> None:
        # The pads' speed is measured every period, touching or not: contact with the towel flickers.
        faces = gripper.distal_pad_faces() if self.rule.stall_speed_m_s > 0 else None
        stopped = faces is not None and self._pads_stopped(name, faces)
        if gripper.fingers_touching(self.towel.body, distal_only=True) != set(FINGERS):
            return
        faces = faces or gripper.distal_pad_faces()
        crossings = self.layer_between_pads(faces, nodes, stopped)
        if crossings is None:
            return
        crossings, plies = crossings[:, :2], int(crossings[:, 2].max())
        a, b = faces["a"], faces["b"]
        # The spacer covers the face where the towel crosses (half a ray spacing beyond
        # the outer rays, within the face). It is as thick as the narrowest gap it spans,
        # everywhere: a towel layer is as thick near the tips as near the palm.
        nu, nv = RAY_GRID
        pad_half = np.array([a.half_width, a.half_length])
        spacing = 2 * pad_half / (np.array([nu, nv]) - 1)
        low = np.maximum(crossings.min(axis=0) - spacing / 2, -pad_half)
        high = np.minimum(crossings.max(axis=0) + spacing / 2, pad_half)
        corners = np.array([a.centre + y * a.rotation[:, 1] + z * a.rotation[:, 2]
                            for y in (low[0], high[0]) for z in (low[1], high[1])])
        thickness = float(pad_gaps(a, b, corners).min()) - 0.0002  # just clear of pad b; the squeeze closes it
        if thickness < self.rule.min_layer_m:
            return
        vertices = np.vstack([corners, corners + thickness * a.normal])
        centre = vertices.mean(axis=0)
        held = {n for other in self.pinches.values() if other for n in other.nodes}
        pieces = pieces_between_pads(a, b, crossings, nodes, self.towel.triangles)
        chosen = self._nodes_to_hold(pieces, nodes, self.towel.triangles, centre, held)
        if not chosen:
            return
        cid = gripper.world.cid
        spacer = self._body(gripper, self.rule.spacer_mass_kg,
                            p.createCollisionShape(p.GEOM_MESH, vertices=(vertices - centre).tolist(),
                                                   physicsClientId=cid), centre)
        # The spacer is pad a's side of the layer: it meets finger b alone.
        b_links = frozenset((gripper.distal_links["b"], gripper.pad_links["b"][1]))
        for link in b_links:
            p.setCollisionFilterPair(spacer, gripper.body, -1, link, 1, physicsClientId=cid)
        weld = self._join(gripper, spacer, p.JOINT_FIXED)
        p.changeConstraint(weld, maxForce=1e4, physicsClientId=cid)
        patch = self._body(gripper, self.rule.patch_mass_kg,
                           p.createCollisionShape(p.GEOM_SPHERE, radius=0.003, physicsClientId=cid), centre)
        anchors = [p.createSoftBodyAnchor(self.towel.body, i, patch, -1, physicsClientId=cid) for i in chosen]
        # The hold points: on a circle in the pad's plane, (2/3) of the radius of the disc
        # as large as the clamped area (the patch's frame is the world's when made).
        radius = (2 / 3) * math.sqrt(float(np.prod(high - low)) / math.pi)
        angles = np.radians([90.0, 210.0, 330.0])
        points = radius * (np.outer(np.cos(angles), a.rotation[:, 1]) + np.outer(np.sin(angles), a.rotation[:, 2]))
        holds = [self._join(gripper, patch, p.JOINT_POINT2POINT, point) for point in points]
        for hold in holds:
            p.changeConstraint(hold, maxForce=0.0, erp=self.rule.hold_erp, physicsClientId=cid)  # no squeeze yet
        self.pinches[name] = Pinch(spacer, weld, patch, holds, anchors, chosen, thickness, vertices - centre, b_links,
                                   points, self._in_pad_frame(gripper, patch, points),
                                   formed_at_s=gripper.world.sim_time)
        self.events.append((gripper.world.sim_time, name, "formed", f"layer {1000 * thickness:.1f} mm, {plies} ply, nodes {chosen}"))

    def _nodes_to_hold(self, pieces: list[np.ndarray], nodes: np.ndarray, triangles: np.ndarray, centre,
                       held: set) -> list[int]:
        """The nodes to anchor, none another gripper holds, within `anchor_radius_m` of the
        spacer's centre: the nearest of each piece of towel between the pads
        (`pieces_between_pads`), then the nearest of those pieces and their neighbours in
        the mesh (towel another pinch holds is there too), `max_anchored_nodes` in all, or
        one of each piece if there are more pieces. Towel beside the pads but not joined
        to what is between them is never held."""
        between = set().union(*map(set, pieces)) if pieces else set()
        edges = mesh_edges(triangles)
        touching = np.isin(edges, list(between)).any(axis=1)
        near_pads = between | set(edges[touching].ravel().tolist())
        distance = np.linalg.norm(nodes - centre, axis=1)
        free = [int(i) for i in np.argsort(distance)
                if distance[i] < self.rule.anchor_radius_m and int(i) in near_pads and int(i) not in held]
        chosen = [next(i for i in free if i in piece) for piece in map(set, pieces) if piece & set(free)]
        chosen += [i for i in free if i not in chosen]
        return chosen[: max(self.rule.max_anchored_nodes, len(pieces))]

    def _body(self, gripper, mass: float, shape: int, position) -> int:
        cid = gripper.world.cid
        body = p.createMultiBody(mass, shape, -1, list(position), physicsClientId=cid)
        # Bullet pads a convex hull by 1 mm; the spacer's shape is the layer, so almost none.
        # Frictionless: what holds the towel is the capped hold, not these contacts.
        p.changeDynamics(body, -1, lateralFriction=0.0, collisionMargin=0.0001,
                         activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=cid)
        p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=cid)
        velocity = p.getLinkState(gripper.body, gripper.pad_links["a"][1], computeLinkVelocity=True,
                                  physicsClientId=cid)[6]
        p.resetBaseVelocity(body, velocity, physicsClientId=cid)
        return body

    def _join(self, gripper, body: int, joint_type: int, point=(0.0, 0.0, 0.0)) -> int:
        """A constraint holding `body`'s `point` (in its own frame) where it is now, relative to pad a."""
        to_pad = self._pose_in_pad_frame(gripper, body)
        local_pos = p.multiplyTransforms(*to_pad, list(point), [0, 0, 0, 1])[0]
        return p.createConstraint(body, -1, gripper.body, gripper.pad_links["a"][1], joint_type, [0, 0, 0],
                                  list(point), local_pos, childFrameOrientation=to_pad[1],
                                  physicsClientId=gripper.world.cid)

    # --- holding ----------------------------------------------------------------------
    def _limit_hold(self, name, gripper, pinch: Pinch) -> None:
        """Coulomb's law on the hold: at most friction x squeeze, and a slip or a turn is kept."""
        squeeze = pinch.squeeze_sum_n / pinch.squeeze_steps if pinch.squeeze_steps else self.squeeze_n(name)
        pinch.squeeze_sum_n, pinch.squeeze_steps = 0.0, 0
        if pinch.normal_n < 0:
            pinch.normal_n = squeeze
        alpha = 1.0 - math.exp(-gripper.world.config.control_dt / self.rule.squeeze_smoothing_s)
        pinch.normal_n += alpha * (squeeze - pinch.normal_n)
        here = self._in_pad_frame(gripper, pinch.patch, pinch.points)
        slid = float(np.linalg.norm(here - pinch.pivots, axis=1).max()) > self.rule.slip_step_m
        if slid:  # it slid or turned: hold it where it is now, not where it was
            pinch.slipped_m += float(np.linalg.norm(here.mean(axis=0) - pinch.pivots.mean(axis=0)))
            pinch.pivots = here
        share = self.friction_limit_n(name) / len(pinch.holds)
        for hold, pivot in zip(pinch.holds, pinch.pivots):
            kwargs = {"jointChildPivot": pivot.tolist()} if slid else {}
            p.changeConstraint(hold, maxForce=share, physicsClientId=gripper.world.cid, **kwargs)

    def _squeezed(self, gripper, pinch: Pinch) -> bool:
        """Geometry, not a contact sample: pad b's face within `squeeze_gap_m` of the
        spacer, and the patch (the held towel) still on pad a's face."""
        cid = gripper.world.cid
        position, orientation = p.getBasePositionAndOrientation(pinch.spacer, physicsClientId=cid)
        vertices = np.asarray(position) + pinch.spacer_vertices @ quat_to_matrix(orientation).T
        faces = gripper.distal_pad_faces()
        patch = np.asarray(p.getBasePositionAndOrientation(pinch.patch, physicsClientId=cid)[0])[None, :]
        return bool(faces["b"].local(vertices)[:, 0].min() < self.rule.squeeze_gap_m and faces["a"].covers(patch)[0])

    def _pose_in_pad_frame(self, gripper, body: int):
        """`body`'s base pose (position, quaternion) in pad a's frame."""
        cid = gripper.world.cid
        s = p.getLinkState(gripper.body, gripper.pad_links["a"][1], computeForwardKinematics=True, physicsClientId=cid)
        inv_pos, inv_orn = p.invertTransform(s[4], s[5])
        return p.multiplyTransforms(inv_pos, inv_orn, *p.getBasePositionAndOrientation(body, physicsClientId=cid))

    def _in_pad_frame(self, gripper, body: int, points) -> np.ndarray:
        """`points` (N, 3) of `body`'s own frame, in pad a's frame."""
        to_pad = self._pose_in_pad_frame(gripper, body)
        return np.array([p.multiplyTransforms(*to_pad, list(q), [0, 0, 0, 1])[0] for q in points])

    def _each_step(self) -> None:
        """Cancel the stand-ins' weights; sum the squeeze over the period's steps (one
        sample per period would flicker: the contact is sometimes empty for a step)."""
        cid, g = self.world.cid, self.world.config.gravity
        for name, pinch in self.pinches.items():
            if pinch is None:
                continue
            for body, mass in ((pinch.spacer, self.rule.spacer_mass_kg), (pinch.patch, self.rule.patch_mass_kg)):
                position = p.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
                p.applyExternalForce(body, -1, [0, 0, -mass * g], position, p.WORLD_FRAME, physicsClientId=cid)
            pinch.squeeze_sum_n += self.squeeze_n(name)
            pinch.squeeze_steps += 1


def pad_friction_through_towel(gripper, towel, table: int, nodes: np.ndarray, state: dict) -> None:
    """While a pad's table contacts lie under the towel, the pad takes the towel's
    friction coefficient, and its own again elsewhere (`state` remembers which)."""
    cid = gripper.world.cid
    spacing = towel.config.size_m / (towel.n - 1)
    for f in FINGERS:
        for link in gripper.pad_links[f] + (gripper.distal_links[f],):
            points = [c[5] for c in p.getContactPoints(gripper.body, table, link, -1, physicsClientId=cid)]
            over = bool(points) and bool(np.min(np.linalg.norm(
                nodes[:, None, :2] - np.array(points)[None, :, :2], axis=2)) < spacing)
            key = (gripper.body, link)
            if state.get(key, False) != over:
                own = gripper.params.pad_friction if link in gripper.pad_links[f] else gripper.params.link_friction
                p.changeDynamics(gripper.body, link, lateralFriction=towel.config.friction if over else own,
                                 physicsClientId=cid)
                state[key] = over
