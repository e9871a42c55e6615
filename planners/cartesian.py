"""Straight-line moves of the flange in Cartesian space: approach, poke, retreat.

Waypoints every `step_m` along the line (orientation slerped), IK at each seeded
from the previous solution, so the joints move continuously; a joint jump larger
than `max_joint_step_rad` between neighbours means the line crosses a singularity
or a branch change, and the move is refused. Every waypoint is collision-checked,
with the caller's allowed pairs (a poke may touch the table).
"""
from __future__ import annotations

import numpy as np

from app.spatial import Pose, matrix_to_quat, quat_to_matrix, rotation_vector
from planners.collision import CollisionWorld


def slerp_matrix(r0: np.ndarray, r1: np.ndarray, f: float) -> np.ndarray:
    vec = rotation_vector(r1 @ r0.T) * f
    angle = np.linalg.norm(vec)
    if angle < 1e-12:
        return r0
    k = vec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx) @ r0


def cartesian_path(kinematics, world: CollisionWorld, robot: str, q_start, start: Pose, end: Pose,
                   step_m: float = 0.005, max_joint_step_rad: float = 0.15,
                   allowed: frozenset = frozenset()) -> tuple[np.ndarray | None, str]:
    """(N x 6 joint waypoints, '') or (None, reason)."""
    p0, p1 = np.asarray(start.position), np.asarray(end.position)
    r0, r1 = quat_to_matrix(start.orientation), quat_to_matrix(end.orientation)
    angle = np.linalg.norm(rotation_vector(r1 @ r0.T))
    n = max(1, int(np.ceil(max(np.linalg.norm(p1 - p0) / step_m, angle / np.radians(2.0)))))
    q_prev = np.asarray(q_start, dtype=float)
    path = [q_prev]
    for k in range(1, n + 1):
        f = k / n
        pose = Pose(tuple(p0 + (p1 - p0) * f), matrix_to_quat(slerp_matrix(r0, r1, f)))
        q = kinematics.inverse(pose, q_prev, random_seeds=0)
        if q is None:
            return None, f"no IK solution {100 * f:.0f}% of the way along the line"
        if np.max(np.abs(q - q_prev)) > max_joint_step_rad:
            return None, f"joint jump of {np.degrees(np.max(np.abs(q - q_prev))):.0f} deg {100 * f:.0f}% of the way"
        if not world.is_valid({robot: q}, allowed):
            return None, f"collision {100 * f:.0f}% of the way along the line"
        path.append(q)
        q_prev = q
    return np.array(path), ""
