"""How far a joint move can carry any point of a robot: one lever arm per joint.

A path is re-checked at samples close enough that no point moves more than a few
millimetres between them. Turning joint i by dq moves a point at distance r from its
axis by at most r * |dq|, so a straight joint-space step moves no point of the robot
more than sum_i r_i * |dq_i|, where r_i bounds the distance from joint i's axis of
everything it carries. (Between two links of one arm only the joints between them
count, each with a lever no longer than r_i: the same sum bounds their relative
motion.) Each r_i is a bound, not a sample: along the kinematic chain below joint i,

    r_i <= |offset to the next joint, across the axis| + the lengths of the later
           offsets + the farthest collision vertex from its own joint (+ 1 mm, the
           margin PyBullet puts around a convex mesh),

because the first offset turns about the axis itself and a rigid motion moves no
point of a convex shape further than its farthest vertex. For the xArm6 with the
BHG-6 the levers run from ~0.9 m (shoulder) to ~0.2 m (wrist roll): a wrist move
needs a fifth of the samples that "1 m for every joint" asked for.
"""
from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

MESH_PAD_M = 0.001


def vertices(geometry) -> np.ndarray:
    """A box's corners or a convex shape's points, in the shape's own frame."""
    if isinstance(geometry, coal.Box):
        h = np.asarray(geometry.halfSide)
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    if isinstance(geometry, coal.ConvexBase):
        return np.asarray(geometry.points())
    raise ValueError(f"no vertex set for {type(geometry).__name__}")


def _axis(joint) -> np.ndarray:
    kind = joint.shortname()
    if kind.startswith("JointModelR") and kind[-1] in "XYZ" and "Unaligned" not in kind:
        return np.eye(3)["XYZ".index(kind[-1])]
    if hasattr(joint, "axis"):
        return np.asarray(joint.axis) / np.linalg.norm(joint.axis)
    raise ValueError(f"joint type {kind} is not a revolute joint")


def _across(v: np.ndarray, axis: np.ndarray) -> float:
    return float(np.linalg.norm(v - np.dot(v, axis) * axis))


def joint_chains(model: pin.Model) -> dict[int, list[int]]:
    """Joint id -> the joints from the root down to it (itself last)."""
    chains: dict[int, list[int]] = {}
    for j in range(model.njoints):
        chains[j] = (chains[model.parents[j]] if j else []) + [j]
    return chains


def lever_arms(model: pin.Model, geometry: pin.GeometryModel, joint_ids: list[int]) -> np.ndarray:
    """r_i (m) for each joint id in `joint_ids` (revolute joints of `model`)."""
    chains = joint_chains(model)
    arms = []
    for i in joint_ids:
        axis, reach = _axis(model.joints[i]), 0.0
        for g in geometry.geometryObjects:
            chain = chains[g.parentJoint]
            if i not in chain:
                continue  # joint i does not carry it
            points = (g.placement.rotation @ vertices(g.geometry).T).T + g.placement.translation
            below = chain[chain.index(i) + 1:]
            if not below:
                r = max(_across(v, axis) for v in points)
            else:
                r = _across(np.asarray(model.jointPlacements[below[0]].translation), axis)
                r += sum(float(np.linalg.norm(model.jointPlacements[k].translation)) for k in below[1:])
                r += float(np.max(np.linalg.norm(points, axis=1)))
            reach = max(reach, r + MESH_PAD_M)
        arms.append(reach)
    return np.array(arms)
