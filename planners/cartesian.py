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
from app.profiling import timed
from planners.collision import CollisionWorld


def slerp_matrix(r0: np.ndarray, r1: np.ndarray, f: float) -> np.ndarray:
    vec = rotation_vector(r1 @ r0.T) * f
    angle = np.linalg.norm(vec)
    if angle < 1e-12:
        return r0
    k = vec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return (np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx) @ r0


@timed("planning")
def line_joint_path(kinematics, q_start, start: Pose, end: Pose, steps: int,
                    max_joint_step_rad: float = 0.15) -> tuple[np.ndarray | None, str]:
    """`steps` + 1 joint waypoints along the straight line (IK continuity only; the
    caller checks collisions). Near a singularity the joints move fast for a small
    step: a step is split (down to 1/8) before it counts as a jump."""
    p0, p1 = np.asarray(start.position), np.asarray(end.position)
    r0, r1 = quat_to_matrix(start.orientation), quat_to_matrix(end.orientation)

    def solve(f, q_near):
        pose = Pose(tuple(p0 + (p1 - p0) * f), matrix_to_quat(slerp_matrix(r0, r1, f)))
        return kinematics.inverse(pose, q_near, random_seeds=0)

    q_prev = np.asarray(q_start, dtype=float)
    path = [q_prev]
    for k in range(1, steps + 1):
        f0, f1 = (k - 1) / steps, k / steps
        reached = None
        for pieces in (1, 2, 4, 8):
            q = q_prev
            for j in range(1, pieces + 1):
                candidate = solve(f0 + (f1 - f0) * j / pieces, q)
                if candidate is None or np.max(np.abs(candidate - q)) > max_joint_step_rad:
                    break
                q = candidate
            else:
                reached = q
                break
        if reached is None:
            if solve(f1, q_prev) is None:
                return None, f"no IK solution {100 * f1:.0f}% of the way along the line"
            return None, f"joint jump {100 * f1:.0f}% of the way along the line (singular?)"
        path.append(reached)
        q_prev = reached
    return np.array(path), ""


def line_steps(start: Pose, end: Pose, step_m: float) -> int:
    angle = np.linalg.norm(rotation_vector(quat_to_matrix(end.orientation) @ quat_to_matrix(start.orientation).T))
    distance = np.linalg.norm(np.subtract(end.position, start.position))
    return max(1, int(np.ceil(max(distance / step_m, angle / np.radians(2.0)))))


@timed("planning")
def first_collision(world: CollisionWorld, robots: list[str], paths: list[np.ndarray],
                    allowed: frozenset = frozenset()) -> str:
    """'' when the robots' paths, taken together, are clear between their waypoints as
    well as at them (dense re-check, as for planned paths), else why not."""
    from planners.ompl_planner import PlannerSettings, describe_collision, edge_valid
    step = PlannerSettings().dense_step_rad
    joined = np.hstack(paths)
    n = len(joined)
    for k in range(1, n):
        if not edge_valid(world, robots, joined[k - 1], joined[k], step, allowed):
            return f"collision {100 * k / (n - 1):.0f}% of the way along the line: {describe_collision(world)}"
    return ""
