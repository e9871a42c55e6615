"""Peak contact force between parts of two bodies, sampled once per control period.

Used as the damage criterion of the approach experiments: gripper links against the
table. Pokes are slow (a few cm/s), so a 60 Hz sample sees the quasi-static force.
"""
from __future__ import annotations

import pybullet as p


class ContactMonitor:
    def __init__(self, cid: int, body_a: int, links_a: set[int] | None, body_b: int):
        self.cid, self.body_a, self.links_a, self.body_b = cid, body_a, links_a, body_b
        self.peak_n = 0.0
        self.last_n = 0.0

    def sample(self) -> None:
        total = 0.0
        for c in p.getContactPoints(self.body_a, self.body_b, physicsClientId=self.cid):
            if self.links_a is None or c[3] in self.links_a:
                total += c[9]
        self.last_n = total
        self.peak_n = max(self.peak_n, total)
