"""Contact force between parts of two bodies, read from the last physics step.

Sampled once per control period as a signal (`ctx.record`), it is the damage
criterion of the approach experiments: gripper links against the table. Pokes are
slow (a few cm/s), so a 60 Hz sample sees the quasi-static force.
"""
from __future__ import annotations

import pybullet as p


def contact_force_n(cid: int, body_a: int, links_a: set[int] | None, body_b: int, link_b: int = -2) -> float:
    """Summed normal force (N) of the contacts between `links_a` of `body_a` (None:
    every link) and `body_b` (only its link `link_b` unless -2)."""
    contacts = p.getContactPoints(body_a, body_b, physicsClientId=cid) if link_b == -2 else \
        p.getContactPoints(body_a, body_b, -1, link_b, physicsClientId=cid)
    return float(sum(c[9] for c in contacts if links_a is None or c[3] in links_a))
