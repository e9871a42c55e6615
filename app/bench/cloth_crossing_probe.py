"""Do two edges of one cloth stop each other where no node lies over the other's faces?

Bullet's cloth self-contact is a node against a face. A folded towel's crease laid over
another crease, or a ply sliding off the stack's fold, meets the other ply edge to edge,
between nodes, where no node-face contact is found: traced step by step through fold 2,
nearly every place where the towel began to go through itself began so (docs/folding.md).
The probe isolates that case: one ribbon of the towel's cloth (20 mm wide, 60 mm between
rungs) whose first part A lies along x, anchored at both ends; it loops round well clear
of the crossing, its loop's end anchored, and its last part B runs along y 20 mm above A's
middle. B's nodes lie 30 mm either side of A and A's 30 mm either side of B, so the only
contact possible is edge against edge. Released, B falls onto A: it rests there (its
edges two margins over A's at the four crossings) on the engine build with edge-edge
contact (`cloth6`, app/engine_edits.py), and falls through A on PyPI's wheel and on the
builds before. Moved beside A (`crossing=False`), B falls past on every engine: the
contact needs the edges to meet.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np
import pybullet as p

from app.bench.cloth_contact_bench import HZ, TOWEL, _nodes
from app.sim.towel import TowelConfig, cloth_material

HALF_WIDTH_M, RUNG_M, RISE_M = 0.01, 0.06, 0.02
# A along x: rungs 0-3 (nodes 2k at y = -10 mm, 2k + 1 at +10); the loop: rungs 4-6; B along y: rungs 7-10.
A_ANCHORED = (0, 1, 6, 7)        # A's two end rungs
LOOP_ANCHORED = (12, 13)         # the loop's last rung, where B begins
A_EDGES = ((2, 4), (3, 5))       # A's long edges across the crossing (rungs 1-2)
B_EDGES = ((16, 18), (17, 19))   # B's (rungs 8-9)


def _ribbon(b_x: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and triangles: each rung a centre and a width direction, its nodes either side."""
    centres, widths = [], []
    for x in (-1.5, -0.5, 0.5, 1.5):
        centres.append((x * RUNG_M, 0.0, 0.0))
        widths.append((0.0, 1.0, 0.0))
    for centre, turn_deg in (((0.14, -0.03, RISE_M / 2), 30), ((0.13, -0.10, RISE_M), 60), ((0.06, -0.14, RISE_M), 80)):
        centres.append(centre)
        widths.append((np.sin(np.radians(turn_deg)), np.cos(np.radians(turn_deg)), 0.0))
    for y in (-1.5, -0.5, 0.5, 1.5):
        centres.append((b_x, y * RUNG_M, RISE_M))
        widths.append((1.0, 0.0, 0.0))
    centres, widths = np.array(centres), np.array(widths)
    nodes = np.stack([centres - HALF_WIDTH_M * widths, centres + HALF_WIDTH_M * widths], axis=1).reshape(-1, 3)
    quads = [(2 * k, 2 * k + 1, 2 * k + 3, 2 * k + 2) for k in range(len(centres) - 1)]
    triangles = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    return nodes, triangles


def _closest_points(p0, p1, q0, q1):
    """Closest points of segments p0-p1 and q0-q1 (parameters in [0, 1] each)."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e, f, c, b = d1 @ d1, d2 @ d2, d2 @ r, d1 @ r, d1 @ d2
    s = np.clip((b * f - c * e) / (a * e - b * b), 0.0, 1.0)
    t = np.clip((b * s + f) / e, 0.0, 1.0)
    s = np.clip((b * t - c) / a, 0.0, 1.0)
    return p0 + s * d1, q0 + t * d2, s, t


def crossing_heights(nodes: np.ndarray) -> list[float | None]:
    """How far each of B's two long edges lies above each of A's (m) where they pass closest,
    or None where B no longer passes over that edge (closest at an end of either)."""
    out = []
    for a in A_EDGES:
        for b in B_EDGES:
            pa, pb, s, t = _closest_points(nodes[a[0]], nodes[a[1]], nodes[b[0]], nodes[b[1]])
            out.append(float(pb[2] - pa[2]) if 0 < s < 1 and 0 < t < 1 else None)
    return out


def crossing_probe(crossing: bool = True, seconds: float = 1.0, material: TowelConfig = TOWEL) -> dict:
    """B released 20 mm over A (or, `crossing=False`, 13 cm aside, past A's end); after
    `seconds`: B's height over A at the four crossings (mm; None: not over it), and whether
    B rests on A (all four between one and three margins up)."""
    nodes, triangles = _ribbon(0.0 if crossing else -0.13)
    node_mass = material.mass_kg / material.nodes_per_side ** 2
    cid = p.connect(p.DIRECT)
    fd, path = tempfile.mkstemp(suffix=".obj")
    try:
        with os.fdopen(fd, "w") as f:
            f.write("".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in nodes)
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in triangles))
        p.resetSimulation(p.RESET_USE_DEFORMABLE_WORLD, physicsClientId=cid)
        p.setGravity(0, 0, -9.81, physicsClientId=cid)
        p.setTimeStep(1 / HZ, physicsClientId=cid)
        body = p.loadSoftBody(path, basePosition=[0, 0, 0.5], mass=node_mass * len(nodes), physicsClientId=cid,
                              **cloth_material(material))
        for node in A_ANCHORED + LOOP_ANCHORED:
            p.createSoftBodyAnchor(body, node, -1, -1, physicsClientId=cid)
        for _ in range(int(seconds * HZ)):
            p.stepSimulation(physicsClientId=cid)
        positions = _nodes(cid, body)
    finally:
        p.disconnect(cid)
        os.unlink(path)
    heights = crossing_heights(positions)
    margin = material.collision_margin_m
    rests = all(h is not None and margin < h < 3 * margin for h in heights)
    b_nodes = positions[2 * 7:]
    return {"crossing": crossing, "heights_mm": [None if h is None else round(h * 1000, 1) for h in heights],
            "b_lowest_below_a_mm": round(float(positions[:8, 2].min() - b_nodes[:, 2].min()) * 1000, 1),
            "rests_on_a": rests}
