"""The towel pinch: an honest, contact-gated attachment of towel nodes to the fingers.

A friction-only pinch of a towel lying flat does not lift it in PyBullet (DESIGN.md
§4): the fingers slide over it, as they would in any simulator that attaches cloth
particles kinematically. So a gripper holds the towel by anchoring nodes to its
distal links, and only when a real pinch is happening (all in `PinchRule`):
- the simulator reports contact between the towel and the distal pad (or distal
  link) of both fingers: the towel is between them;
- the two fingers' distal pieces (pad and link) have closed to within
  `max_pad_gap_m` of each other (surface to surface): a single towel layer between
  them keeps them two soft-body collision margins (2 x 5 mm) apart;
- each finger's bellows push its root closed with at least `min_closing_torque_nm`
  (about 3 N of pinch at the distal pads): the gripper is squeezing, not resting.
The anchored nodes are the towel nodes nearest each contact (at most
`anchor_radius_m` away: a 10 x 10 towel has 33 mm between nodes), each pinned where
it is in its pad's frame (no jump). They are released when the pads open past
`release_pad_gap_m` (surface to surface) or the squeeze drops below half the
closing torque.
No contact, no grasp: a gripper that stops above the towel holds nothing.

One more thing the thin soft body cannot resolve: a pad pressed onto the towel goes
through it to the table, and would then grip the wood (pad x table friction 0.72)
when it should slide with the towel under it (towel x table 0.3). So while a pad's
table contacts lie under the towel, that pad takes the towel's friction coefficient
(PyBullet multiplies the two bodies' coefficients), and its own again elsewhere.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.gripper.params import FINGERS


@dataclass(frozen=True)
class PinchRule:
    anchor_radius_m: float = 0.025
    max_pad_gap_m: float = 0.014
    min_closing_torque_nm: float = 0.25
    release_pad_gap_m: float = 0.030
    max_nodes_per_gripper: int = 8


class TowelGrasp:
    def __init__(self, towel, grippers: dict, table: int, rule: PinchRule = PinchRule()):
        self.towel, self.grippers, self.table, self.rule = towel, grippers, table, rule
        self.anchors: dict[str, list[int]] = {name: [] for name in grippers}
        self.held_nodes: dict[str, list[int]] = {name: [] for name in grippers}
        self._pad_over_towel: dict[tuple, bool] = {}

    def contacts_by_finger(self, gripper) -> dict[str, np.ndarray]:
        """Towel contact points (world) on each finger's distal pad or distal link."""
        cid = gripper.world.cid
        links = {f: {gripper.pad_links[f][1], gripper.distal_links[f]} for f in FINGERS}
        found = {f: [] for f in FINGERS}
        for c in p.getContactPoints(bodyA=self.towel.body, bodyB=gripper.body, physicsClientId=cid):
            for f in FINGERS:
                if c[4] in links[f]:
                    found[f].append(c[6])
        return {f: np.array(v).reshape(-1, 3) for f, v in found.items()}

    def pad_gap(self, gripper) -> float:
        """Smallest surface distance between the two fingers' distal pads and links."""
        cid = gripper.world.cid
        a = gripper.pad_links["a"][1], gripper.distal_links["a"]
        b = gripper.pad_links["b"][1], gripper.distal_links["b"]
        gaps = [c[8] for la in a for lb in b
                for c in p.getClosestPoints(gripper.body, gripper.body, 0.1, la, lb, physicsClientId=cid)]
        return float(min(gaps)) if gaps else 0.1

    def closing_torques(self, gripper) -> list[float]:
        system = gripper.system
        torques = system.actuation._pressure_to_torque @ system.board.pressure_kpa
        names = [f"{f}_root_flexion" for f in FINGERS]
        return [float(torques[gripper.joint_slice][gripper.joint_names.index(n)]) for n in names]

    def _pad_friction_through_towel(self, gripper, nodes: np.ndarray) -> None:
        pad_friction_through_towel(gripper, self.towel, self.table, nodes, self._pad_over_towel)

    def update(self) -> None:
        nodes = self.towel.node_positions()
        for name, gripper in self.grippers.items():
            self._pad_friction_through_towel(gripper, nodes)
            gap = self.pad_gap(gripper)
            squeeze = min(self.closing_torques(gripper))
            if self.anchors[name]:
                if gap > self.rule.release_pad_gap_m or squeeze < self.rule.min_closing_torque_nm / 2:
                    self.release(name)
                continue
            if gap >= self.rule.max_pad_gap_m or squeeze < self.rule.min_closing_torque_nm:
                continue
            touching = self.contacts_by_finger(gripper)
            if all(len(points) for points in touching.values()):
                self._attach(name, gripper, touching, nodes)

    def _attach(self, name, gripper, touching, nodes) -> None:
        cid = gripper.world.cid
        chosen, taken = [], set()
        for f in FINGERS:
            distance = np.min(np.linalg.norm(nodes[:, None, :] - touching[f][None, :, :], axis=2), axis=1)
            order = [i for i in np.argsort(distance) if distance[i] < self.rule.anchor_radius_m and i not in taken]
            for i in order[: self.rule.max_nodes_per_gripper // 2]:
                chosen.append((int(i), f))
                taken.add(int(i))
        for node, f in chosen:
            link = gripper.pad_links[f][1]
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
