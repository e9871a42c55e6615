"""One BHG-6 on a simulated body: a view onto the `GripperSystem` that drives it.

The finger joints' default velocity motors are disabled (force 0); the system
applies the torque law with TORQUE_CONTROL before every physics step (it lasts one
step). Commands set this gripper's chambers on the shared control board.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.gripper.kinematics import FingerAngles, fingertip_inverse
from app.gripper.modes import AbAd, GripperCommand, chamber_plan
from app.gripper.params import CHAMBERS_PER_FINGER, FINGERS, JOINTS_PER_FINGER
from app.gripper.pneumatics import ValveMode
from app.gripper.urdf import finger_link_inertias, side_sign
from app.spatial import Pose, quat_to_matrix


@dataclass(frozen=True)
class PadFace:
    """The inner (gripping) face of a distal pad, in world coordinates: its centre,
    the pad's rotation (columns: pad x = across the pad, y = across the finger,
    z = along the finger), the face's inward normal, and the face's half-size
    along pad y and z."""
    centre: np.ndarray
    rotation: np.ndarray
    normal: np.ndarray
    half_width: float
    half_length: float

    def local(self, points) -> np.ndarray:
        """Points (N, 3) in face coordinates: (height above the face, pad y, pad z)."""
        d = np.atleast_2d(points) - self.centre
        return np.column_stack([d @ self.normal, d @ self.rotation[:, 1], d @ self.rotation[:, 2]])

    def covers(self, points, margin: float = 0.0) -> np.ndarray:
        """Which points (N, 3) project inside the face's footprint."""
        local = self.local(points)
        return (np.abs(local[:, 1]) <= self.half_width + margin) & (np.abs(local[:, 2]) <= self.half_length + margin)


class Gripper:
    def __init__(self, system, name: str, body: int, chambers: slice, joint_slice: slice):
        self.system, self.name, self.body = system, name, body
        self.params = system.params
        self.world = system.world
        self.chambers, self.joint_slice = chambers, joint_slice
        cid = self.world.cid
        infos = [p.getJointInfo(body, j, physicsClientId=cid) for j in range(p.getNumJoints(body, physicsClientId=cid))]
        by_name = {i[1].decode(): i[0] for i in infos}
        self.link_ids = {i[12].decode(): i[0] for i in infos}
        self.joint_names = [f"{f}_{j}" for f in FINGERS for j in JOINTS_PER_FINGER]
        self.joints = [by_name[n] for n in self.joint_names]
        self.palm_link = self.link_ids.get("palm", -1)  # -1: the gripper is the body's base
        self.distal_links = {f: self.link_ids[f"{f}_distal"] for f in FINGERS}
        self.pad_links = {f: (self.link_ids[f"{f}_proximal_pad"], self.link_ids[f"{f}_distal_pad"]) for f in FINGERS}
        self.maps = system.actuation.linear_maps()
        self._set_link_properties()
        p.setJointMotorControlArray(body, self.joints, p.VELOCITY_CONTROL, forces=[0.0] * len(self.joints),
                                    physicsClientId=cid)
        rest = system.actuation.rest[joint_slice]
        for j, q in zip(self.joints, rest):
            p.resetJointState(body, j, float(q), physicsClientId=cid)
        self._lateral_locked = False

    def _set_link_properties(self) -> None:
        cid = self.world.cid
        inertias = finger_link_inertias(self.params)
        for f in FINGERS:
            for link in self.pad_links[f]:
                p.changeDynamics(self.body, link, lateralFriction=self.params.pad_friction, physicsClientId=cid)
            # A finger's two silicone pads meet in the inner corner when the tip bends far;
            # the soft silicone squashes there instead of stopping the joint.
            p.setCollisionFilterPair(self.body, self.body, *self.pad_links[f], 0, physicsClientId=cid)
            for part, inertia in inertias.items():
                p.changeDynamics(self.body, self.link_ids[f"{f}_{part}"], localInertiaDiagonal=inertia,
                                 lateralFriction=self.params.link_friction, physicsClientId=cid)

    # --- commands ----------------------------------------------------------------------
    def command(self, command: GripperCommand) -> None:
        n = len(CHAMBERS_PER_FINGER)
        board = self.system.board
        for finger, refs, mode in chamber_plan(command, self.maps, self.params.pneumatics):
            start = self.chambers.start + FINGERS.index(finger) * n
            chambers = slice(start, start + n)
            if mode == ValveMode.HOLD:
                board.hold(chambers)
            else:
                board.set_reference(refs, mode, chambers)

    def fingertip_target(self, finger: str, point_in_gripper) -> AbAd | None:
        """Ab/Ad command that puts one fingertip at a gripper-frame point, via IK."""
        angles = fingertip_inverse(self.params.geometry, finger, point_in_gripper)
        if angles is None:
            return None
        return AbAd(math.degrees(angles.root_flexion), math.degrees(angles.root_lateral),
                    math.degrees(angles.tip), finger=finger)

    def lock_lateral(self, locked: bool = True) -> None:
        """A rigid limiter on the lateral DOF (paper Fig. 7(a)): both root_lateral
        joints pinned at 0 by their joint limits."""
        cid = self.world.cid
        lo, hi = self.params.joints.lower_rad["root_lateral"], self.params.joints.upper_rad["root_lateral"]
        for f in FINGERS:
            j = self.joints[self.joint_names.index(f"{f}_root_lateral")]
            if locked:
                p.resetJointState(self.body, j, 0.0, physicsClientId=cid)
            p.changeDynamics(self.body, j, jointLowerLimit=0.0 if locked else lo,
                             jointUpperLimit=0.0 if locked else hi, jointLimitForce=1e4 if locked else 1e3,
                             physicsClientId=cid)
        self._lateral_locked = locked

    @property
    def lateral_locked(self) -> bool:
        return self._lateral_locked

    # --- state -------------------------------------------------------------------------
    def joint_angles(self) -> dict[str, float]:
        """Finger joint angles (rad) by name, e.g. 'a_root_flexion'."""
        states = p.getJointStates(self.body, self.joints, physicsClientId=self.world.cid)
        return {n: s[0] for n, s in zip(self.joint_names, states)}

    def finger_angles(self, finger: str) -> FingerAngles:
        q = self.joint_angles()
        return FingerAngles(q[f"{finger}_root_lateral"], q[f"{finger}_root_flexion"], q[f"{finger}_tip"])

    def pressures_kpa(self) -> dict[str, float]:
        """True chamber pressures (kPa gauge) by name, e.g. 'a_root_middle'."""
        pressures = self.system.board.pressure_kpa[self.chambers]
        names = [f"{f}_{c}" for f in FINGERS for c in CHAMBERS_PER_FINGER]
        return {n: float(v) for n, v in zip(names, pressures)}

    @property
    def torques(self) -> np.ndarray:
        """Joint torques applied this step (N m), in `joint_names` order."""
        return self.system.torques[self.joint_slice]

    def palm_pose(self) -> Pose:
        cid = self.world.cid
        if self.palm_link == -1:
            # The base's reported pose is its centre of mass; undo the inertial offset.
            com_pos, com_orn = p.getBasePositionAndOrientation(self.body, physicsClientId=cid)
            local_pos, local_orn = p.getDynamicsInfo(self.body, -1, physicsClientId=cid)[3:5]
            inv_pos, inv_orn = p.invertTransform(local_pos, local_orn)
            pos, orn = p.multiplyTransforms(com_pos, com_orn, inv_pos, inv_orn)
            return Pose(tuple(pos), tuple(orn))
        s = p.getLinkState(self.body, self.palm_link, computeForwardKinematics=True, physicsClientId=cid)
        return Pose(tuple(s[4]), tuple(s[5]))

    def fingertip_world(self, finger: str) -> np.ndarray:
        """Fingertip point as the simulator has it (end of the distal link axis)."""
        s = p.getLinkState(self.body, self.distal_links[finger], computeForwardKinematics=True,
                           physicsClientId=self.world.cid)
        return np.array(s[4]) + quat_to_matrix(s[5]) @ np.array([0, 0, self.params.geometry.distal_length_m])

    def distal_pad_faces(self) -> dict[str, PadFace]:
        """Each finger's distal pad face, where a pinch holds what lies between them."""
        g = self.params.geometry
        span = g.distal_pad_span
        faces = {}
        for f in FINGERS:
            s = p.getLinkState(self.body, self.pad_links[f][1], computeForwardKinematics=True,
                               physicsClientId=self.world.cid)
            rotation = quat_to_matrix(s[5])
            normal = side_sign(f) * rotation[:, 0]
            centre = np.array(s[4]) + normal * g.pad_thickness_m / 2
            faces[f] = PadFace(centre, rotation, normal, g.link_width_m / 2, (span[1] - span[0]) * g.distal_length_m / 2)
        return faces

    def fingers_touching(self, body: int, distal_only: bool = False) -> set[str]:
        """The fingers whose distal link or pads (only the distal pad if `distal_only`)
        touch `body` (simulator contacts)."""
        finger_of = {link: f for f in FINGERS
                     for link in (self.distal_links[f], *self.pad_links[f][1 if distal_only else 0:])}
        return {finger_of[c[3]] for c in p.getContactPoints(self.body, body, physicsClientId=self.world.cid)
                if c[3] in finger_of}

    def holds(self, thing) -> bool:
        """Both fingers touch `thing` (a body id, or a Prop) with a pad or their distal
        link (simulator contacts of the last step). What counts as held for every
        built-in judge: one finger, or the palm, touching is not a hold."""
        return self.fingers_touching(getattr(thing, "body", thing)) == set(FINGERS)

    # --- geometry ----------------------------------------------------------------------
    @property
    def tcp_offset_m(self) -> float:
        """Flange to tool centre point, along the flange z axis (0.165 m): where the
        fingertips meet in a pinch. `frame="tcp"` in arm motions means this point,
        with the flange's orientation."""
        return self.params.geometry.tcp_offset_m

    @property
    def fingertip_reach_m(self) -> float:
        """Flange to the fingertips with the fingers straight (0.177 m): how far below
        a palm-down flange the gripper reaches. Open fingers splay and reach less."""
        g = self.params.geometry
        return g.palm_size_m[2] + g.axis_offset_m + g.proximal_length_m + g.distal_length_m

    @staticmethod
    def frame_axes(orientation) -> dict[str, np.ndarray]:
        """The world direction of each gripper axis for a flange orientation (the
        gripper frame is the flange frame): x = the closing direction (finger a sits
        at -x and closes towards +x), y = across the fingers (the lateral swing moves
        the tips along it), z = from the palm towards the fingertips. With
        `FLANGE_DOWN`: x -> world +x, y -> world -y, z -> world -z."""
        r = quat_to_matrix(orientation)
        return {"x": r[:, 0], "y": r[:, 1], "z": r[:, 2]}

    def to_gripper_frame(self, point_world) -> np.ndarray:
        palm = self.palm_pose()
        return quat_to_matrix(palm.orientation).T @ (np.asarray(point_world) - np.asarray(palm.position))

    def settled(self, tolerance_kpa: float = 3.0) -> bool:
        """Every regulated chamber within tolerance of its reference."""
        b = self.system.board
        regulated = b.mode[self.chambers] == ValveMode.REGULATE
        error = np.abs(b.pressure_kpa[self.chambers] - b.reference_kpa[self.chambers])
        return bool(np.all(error[regulated] < tolerance_kpa))
