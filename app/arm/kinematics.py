"""Forward and inverse kinematics of one arm on a physics-free PyBullet client.

IK starts from PyBullet's null-space solver and refines with damped least squares
on the analytic Jacobian until the flange is within `IkTolerance` of the target.
Seeds: the caller's configuration and the rest posture; only if neither converges,
a fixed sequence of random postures. The in-limit solution nearest the caller's
configuration wins, and the same inputs always give the same answer.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from app.arm.spec import ArmSpec
from app.profiling import timed
from app.spatial import Pose, orientation_error


@dataclass(frozen=True)
class IkTolerance:
    position_m: float = 1e-3
    angle_deg: float = 0.5


class ArmKinematics:
    def __init__(self, cid: int, spec: ArmSpec, base: Pose):
        self.cid = cid
        self.spec = spec
        self.body = p.loadURDF(spec.urdf, base.position, base.orientation,
                               useFixedBase=True, physicsClientId=cid)
        names = {p.getJointInfo(self.body, j, physicsClientId=cid)[1].decode(): j
                 for j in range(p.getNumJoints(self.body, physicsClientId=cid))}
        links = {p.getJointInfo(self.body, j, physicsClientId=cid)[12].decode(): j
                 for j in range(p.getNumJoints(self.body, physicsClientId=cid))}
        self.joints = [names[n] for n in spec.joint_names]
        self.flange = links[spec.flange_link]
        info = [p.getJointInfo(self.body, j, physicsClientId=cid) for j in self.joints]
        self.lower = np.array([i[8] for i in info])
        self.upper = np.array([i[9] for i in info])

    def _set(self, q) -> None:
        for j, v in zip(self.joints, q):
            p.resetJointState(self.body, j, float(v), physicsClientId=self.cid)

    def _flange(self) -> tuple[np.ndarray, tuple]:
        s = p.getLinkState(self.body, self.flange, computeForwardKinematics=True,
                           physicsClientId=self.cid)
        return np.array(s[4]), s[5]  # the link frame, not its centre of mass

    def forward(self, q) -> Pose:
        self._set(q)
        pos, orn = self._flange()
        return Pose(tuple(float(v) for v in pos), tuple(orn))

    @timed("planning")
    def inverse(self, target: Pose, q_near, tolerance: IkTolerance = IkTolerance(),
                random_seeds: int = 8) -> np.ndarray | None:
        """Joint angles putting the flange at `target`, nearest `q_near`; None if unreachable."""
        q_near = np.asarray(q_near, dtype=float)
        rng = np.random.default_rng(0)  # fixed: same inputs, same answer
        seeds = [q_near, np.array(self.spec.rest_posture)]
        seeds += [rng.uniform(self.lower, self.upper) for _ in range(random_seeds)]
        best, best_distance = None, np.inf
        for i, seed in enumerate(seeds):
            if i == 2 and best is not None:
                break  # random restarts only when neither nearby seed converged
            q = self._solve_from(seed, target, tolerance)
            if q is None:
                continue
            q = self._nearest_equivalent(q, q_near)
            distance = float(np.linalg.norm(q - q_near))
            if distance < best_distance:
                best, best_distance = q, distance
        return best

    @timed("planning")
    def candidates(self, target: Pose, q_near, tolerance: IkTolerance = IkTolerance(),
                   random_seeds: int = 12) -> list[np.ndarray]:
        """Distinct solutions from every seed, nearest `q_near` first (for callers that
        must also pass other tests, e.g. collision-free)."""
        q_near = np.asarray(q_near, dtype=float)
        rng = np.random.default_rng(0)
        seeds = [q_near, np.array(self.spec.rest_posture)] + [rng.uniform(self.lower, self.upper)
                                                               for _ in range(random_seeds)]
        found: list[np.ndarray] = []
        for seed in seeds:
            q = self._solve_from(seed, target, tolerance)
            if q is None:
                continue
            q = self._nearest_equivalent(q, q_near)
            if all(np.max(np.abs(q - other)) > 1e-2 for other in found):
                found.append(q)
        return sorted(found, key=lambda q: float(np.linalg.norm(q - q_near)))

    def _solve_from(self, seed, target: Pose, tol: IkTolerance, iterations: int = 60):
        target_pos = np.asarray(target.position, dtype=float)
        self._set(seed)
        q = np.array(p.calculateInverseKinematics(
            self.body, self.flange, target.position, target.orientation,
            lowerLimits=list(self.lower), upperLimits=list(self.upper),
            jointRanges=list(self.upper - self.lower), restPoses=list(seed),
            maxNumIterations=50, residualThreshold=1e-5, physicsClientId=self.cid,
        )[: len(self.joints)])
        q = np.clip(q, self.lower, self.upper)
        damping = 1e-2
        zeros = [0.0] * len(self.joints)
        for _ in range(iterations):
            self._set(q)
            pos, orn = self._flange()
            error = np.concatenate([target_pos - pos, orientation_error(target.orientation, orn)])
            if (np.linalg.norm(error[:3]) < tol.position_m * 0.1
                    and np.degrees(np.linalg.norm(error[3:])) < tol.angle_deg * 0.1):
                break
            lin, ang = p.calculateJacobian(self.body, self.flange, [0, 0, 0], list(q), zeros, zeros,
                                           physicsClientId=self.cid)
            jac = np.vstack([np.array(lin), np.array(ang)])
            step = jac.T @ np.linalg.solve(jac @ jac.T + damping**2 * np.eye(6), error)
            q = np.clip(q + step, self.lower, self.upper)
        self._set(q)
        pos, orn = self._flange()
        pos_err = np.linalg.norm(target_pos - pos)
        ang_err = np.degrees(np.linalg.norm(orientation_error(target.orientation, orn)))
        if pos_err <= tol.position_m and ang_err <= tol.angle_deg:
            return q
        return None

    def _nearest_equivalent(self, q, q_near) -> np.ndarray:
        """Shift full-turn joints by 2*pi where that stays in limits and comes nearer."""
        q = q.copy()
        for i in range(len(q)):
            for shift in (-2 * np.pi, 2 * np.pi):
                candidate = q[i] + shift
                if (self.lower[i] <= candidate <= self.upper[i]
                        and abs(candidate - q_near[i]) < abs(q[i] - q_near[i])):
                    q[i] = candidate
        return q
