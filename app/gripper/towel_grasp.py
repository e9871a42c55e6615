"""The towel pinch: an honest, contact-gated attachment of towel nodes to the fingers.

A friction-only pinch of a towel lying flat does not lift it in PyBullet (DESIGN.md
§4): the fingers slide over it, as they would in any simulator that attaches cloth
particles kinematically. So a gripper holds the towel by anchoring nodes to its
distal links, and only when a real pinch is happening (all in `PinchRule`):
- both distal pads have towel nodes at their inner faces (within `contact_distance_m`
  of the face, inside its outline): the towel is between the pads;
- the pads' inner faces are closer than `max_pad_gap_m`: they have closed on it;
- each finger's bellows push its root closed with at least `min_closing_torque_nm`
  (about 3 N of pinch at the distal pads): the gripper is squeezing, not resting.
The anchored nodes are those touching either pad, each pinned where it is in its
pad's frame (no jump). They are released when the pads open past
`release_pad_gap_m` or the squeeze drops below half the closing torque.
No contact, no grasp: a gripper that stops above the towel holds nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.gripper.params import FINGERS
from app.gripper.urdf import side_sign
from app.spatial import quat_to_matrix


@dataclass(frozen=True)
class PinchRule:
    contact_distance_m: float = 0.009     # towel collision margin (5 mm) + 4 mm
    max_pad_gap_m: float = 0.020
    min_closing_torque_nm: float = 0.25
    release_pad_gap_m: float = 0.035
    max_nodes_per_gripper: int = 8


class TowelGrasp:
    def __init__(self, towel, grippers: dict, rule: PinchRule = PinchRule()):
        self.towel, self.grippers, self.rule = towel, grippers, rule
        self.anchors: dict[str, list[int]] = {name: [] for name in grippers}
        self.held_nodes: dict[str, list[int]] = {name: [] for name in grippers}

    def pad_faces(self, gripper) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, int]]:
        """Per finger: inner face centre, inward normal, rotation of the pad, pad link."""
        g = gripper.params.geometry
        faces = {}
        for f in FINGERS:
            link = gripper.pad_links[f][1]
            s = p.getLinkState(gripper.body, link, computeForwardKinematics=True, physicsClientId=gripper.world.cid)
            rotation = quat_to_matrix(s[5])
            normal = rotation @ np.array([side_sign(f), 0.0, 0.0])
            faces[f] = (np.array(s[4]) + normal * g.pad_thickness_m / 2, normal, rotation, link)
        return faces

    def nodes_at(self, face, nodes: np.ndarray, gripper) -> np.ndarray:
        centre, normal, rotation, _ = face
        g = gripper.params.geometry
        local = (nodes - centre) @ rotation
        along = local @ (rotation.T @ normal)
        half_w = g.link_width_m / 2 + self.rule.contact_distance_m
        half_l = (g.distal_pad_span[1] - g.distal_pad_span[0]) * g.distal_length_m / 2 + self.rule.contact_distance_m
        inside = (np.abs(local[:, 1]) <= half_w) & (np.abs(local[:, 2]) <= half_l)
        return np.nonzero(inside & (along > -g.pad_thickness_m) & (along < self.rule.contact_distance_m))[0]

    def closing_torques(self, gripper) -> list[float]:
        system = gripper.system
        torques = system.actuation._pressure_to_torque @ system.board.pressure_kpa
        names = [f"{f}_root_flexion" for f in FINGERS]
        return [float(torques[gripper.joint_slice][gripper.joint_names.index(n)]) for n in names]

    def update(self) -> None:
        nodes = self.towel.node_positions()
        for name, gripper in self.grippers.items():
            faces = self.pad_faces(gripper)
            gap = float(abs((faces["b"][0] - faces["a"][0]) @ faces["a"][1]))
            squeeze = min(self.closing_torques(gripper))
            if self.anchors[name]:
                if gap > self.rule.release_pad_gap_m or squeeze < self.rule.min_closing_torque_nm / 2:
                    self.release(name)
                continue
            touching = {f: self.nodes_at(faces[f], nodes, gripper) for f in FINGERS}
            if (all(len(t) for t in touching.values()) and gap < self.rule.max_pad_gap_m
                    and squeeze >= self.rule.min_closing_torque_nm):
                self._attach(name, gripper, faces, touching, nodes)

    def _attach(self, name, gripper, faces, touching, nodes) -> None:
        cid = gripper.world.cid
        chosen = []
        for f in FINGERS:
            centre, _, _, _ = faces[f]
            order = sorted(touching[f], key=lambda i: np.linalg.norm(nodes[i] - centre))
            chosen += [(i, f) for i in order[: self.rule.max_nodes_per_gripper // 2]]
        for node, f in chosen:
            link = faces[f][3]
            s = p.getLinkState(gripper.body, link, computeForwardKinematics=True, physicsClientId=cid)
            inv_pos, inv_orn = p.invertTransform(s[4], s[5])
            local, _ = p.multiplyTransforms(inv_pos, inv_orn, nodes[node].tolist(), [0, 0, 0, 1])
            self.anchors[name].append(p.createSoftBodyAnchor(self.towel.body, int(node), gripper.body, link,
                                                             list(local), physicsClientId=cid))
            self.held_nodes[name].append(int(node))

    def release(self, name: str) -> None:
        for anchor in self.anchors[name]:
            p.removeConstraint(anchor, physicsClientId=self.towel.cid)
        self.anchors[name], self.held_nodes[name] = [], []
