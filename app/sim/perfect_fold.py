"""A perfect hand folding the towel in half: a reference for what the towel model and the
fold judge allow a manipulator (a model check, not a robot; `run.py bench fold_ceiling`).

The hand anchors nodes of the fold's moving half, each to its own small handle driven by a
fixed constraint, and turns them half a turn about the fold line (the line midway between
the moving nodes and their mirror partners), at `axis_height_m` above the table, with a
smooth start and stop; it holds them there for a moment and lets go. Which nodes it holds:

- "all": every node of the moving half (the whole half turned as a rigid sheet, the crease
  cell squeezed to the layers' spacing and left to spring back when let go);
- "edge": the row of the moving half farthest from the fold line (a bar the towel's width);
- "point": the nodes nearest the middle (in the world) of the grid line `rows_in` lines in
  from that edge, one per ply (one pinch, as the robot's single gripper at fold 2).

Turned about an axis h above the table, a node z above it ends 2h - z up: h = 6 mm would lay
one ply (3 mm up: the fold towel's margin) one layer spacing over the other, but squeezes the
crease cell flat, and let go it springs back and pulls the half 3.5 cm short (7 mm, measured);
12 mm lays it 15 mm higher and it falls into place (docs/folding.md, session 31).
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.sim.cloth_metrics import mirror_pairs

HANDS = ("all", "edge", "point")
DRIVE_FORCE_N = 20.0        # per handle: far above a node's weight (0.6 g) and its springs' pull
HANDLE_MASS_KG = 0.02
HANDLE_RADIUS_M = 0.003


def held_nodes(nodes: np.ndarray, n: int, across: str, moving: str, hand: str, rows_in: int = 0) -> np.ndarray:
    """Indices of the nodes the hand holds (see the module's docstring). The grid line comes
    from the grid; the point from where that line's nodes lie: a folded towel stacks its
    plies, so the middle of the edge in the world holds one node of each ply there."""
    if hand not in HANDS:
        raise ValueError(f"hand must be one of {HANDS}, not {hand!r}")
    moved, _ = mirror_pairs(n, across, moving)
    if hand == "all":
        return moved
    row, column = np.divmod(moved, n)
    index = column if across == "columns" else row            # counts across the fold line
    from_edge = index if moving == "low" else n - 1 - index
    line = moved[from_edge == min(rows_in, n // 2 - 1)]
    if hand == "edge":
        return line
    frame = fold_frame(nodes, n, across, moving, 0.0)
    along = (nodes[line] - frame["origin"]) @ frame["axis"]
    off_middle = np.abs(along - (along.min() + along.max()) / 2)
    # One cell along the line: neighbours along a row are 1 apart in index, along a column n.
    cell = np.linalg.norm(nodes[1 if across == "rows" else n] - nodes[0])
    return line[off_middle <= off_middle.min() + cell / 4]


def fold_frame(nodes: np.ndarray, n: int, across: str, moving: str, origin_z: float) -> dict[str, np.ndarray]:
    """The fold line from the nodes: `origin` on it (at height `origin_z`), `axis` along it,
    `normal` horizontal, from the moving half towards the stationary one."""
    moved, partners = mirror_pairs(n, across, moving)
    towards = (nodes[partners] - nodes[moved])[:, :2].mean(axis=0)
    towards /= np.linalg.norm(towards)
    middle = ((nodes[moved] + nodes[partners]) / 2)[:, :2].mean(axis=0)
    return {"origin": np.array([middle[0], middle[1], origin_z]),
            "normal": np.array([towards[0], towards[1], 0.0]),
            "axis": np.array([-towards[1], towards[0], 0.0])}


def turned(points: np.ndarray, frame: dict[str, np.ndarray], theta: float) -> np.ndarray:
    """`points` turned by `theta` about the fold line, up and over towards the stationary half
    (theta = pi: mirrored across the line and across the axis's height)."""
    rel = points - frame["origin"]
    a, z, s = rel @ frame["normal"], rel[:, 2], rel @ frame["axis"]
    c, sn = np.cos(theta), np.sin(theta)
    a2, z2 = a * c + z * sn, -a * sn + z * c
    return frame["origin"] + np.outer(s, frame["axis"]) + np.outer(a2, frame["normal"]) + np.outer(z2, [0.0, 0.0, 1.0])


def fold_by_hand(world, towel, table_top_z: float, across: str, moving: str, hand: str = "all",
                 axis_height_m: float = 0.012, rows_in: int = 0, turn_s: float = 3.0, hold_s: float = 0.5) -> None:
    """Fold `towel` in half with the perfect hand, advancing `world` until it has let go."""
    cid = world.cid
    nodes = towel.node_positions()
    frame = fold_frame(nodes, towel.n, across, moving, table_top_z + axis_height_m)
    held = held_nodes(nodes, towel.n, across, moving, hand, rows_in)
    start = nodes[held]
    ball = p.createCollisionShape(p.GEOM_SPHERE, radius=HANDLE_RADIUS_M, physicsClientId=cid)
    handles, drives, anchors = [], [], []
    for node, point in zip(held, start):
        handle = p.createMultiBody(HANDLE_MASS_KG, ball, -1, point.tolist(), physicsClientId=cid)
        p.setCollisionFilterGroupMask(handle, -1, 0, 0, physicsClientId=cid)   # touches nothing
        drives.append(p.createConstraint(handle, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0], point.tolist(),
                                         physicsClientId=cid))
        anchors.append(p.createSoftBodyAnchor(towel.body, int(node), handle, -1, physicsClientId=cid))
        handles.append(handle)
    t0 = world.sim_time
    while world.sim_time - t0 < turn_s + hold_s:
        progress = min(1.0, (world.sim_time - t0) / turn_s)
        theta = np.pi * (1 - np.cos(np.pi * progress)) / 2      # smooth start and stop
        for drive, target in zip(drives, turned(start, frame, theta)):
            p.changeConstraint(drive, target.tolist(), maxForce=DRIVE_FORCE_N, physicsClientId=cid)
        world.step_control_period()
    for constraint in anchors + drives:
        p.removeConstraint(constraint, physicsClientId=cid)
    for handle in handles:
        p.removeBody(handle, physicsClientId=cid)
