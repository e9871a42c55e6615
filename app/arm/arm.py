"""One simulated 6-DOF arm: joint position control, state, flange pose, IK."""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.arm.kinematics import ArmKinematics, IkTolerance
from app.arm.spec import ArmSpec
from app.sim.world import World
from app.spatial import Pose, angle_between_deg, quat_to_matrix

# Self-collision with EXCLUDE_PARENT: EXCLUDE_ALL_PARENTS would miss wrist-vs-shoulder
# contacts (DESIGN.md §5). Not URDF_USE_INERTIA_FROM_FILE: the xArm file's tensors for
# link2 and link3 are invalid and PyBullet would zero them.
ARM_LOAD_FLAGS = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT


class Arm:
    def __init__(self, world: World, name: str, base: Pose, spec: ArmSpec = ArmSpec(),
                 body_urdf: str | None = None, tcp_offset_m: float = 0.0):
        """`body_urdf`: what to load for the simulated body (e.g. the arm with its
        gripper joined on the flange); the kinematics always use the bare arm.
        `tcp_offset_m`: the tool centre point's distance along the flange z axis."""
        self.tcp_offset_m = tcp_offset_m
        self.world = world
        self.name = name
        self.base = base
        self.spec = spec
        self.body_urdf = body_urdf or spec.urdf
        cid = world.cid
        self.body = p.loadURDF(self.body_urdf, base.position, base.orientation, useFixedBase=True,
                               flags=ARM_LOAD_FLAGS, physicsClientId=cid)
        infos = [p.getJointInfo(self.body, j, physicsClientId=cid)
                 for j in range(p.getNumJoints(self.body, physicsClientId=cid))]
        by_name = {i[1].decode(): i for i in infos}
        self.joints = [by_name[n][0] for n in spec.joint_names]
        self.flange_link = next(i[0] for i in infos if i[12].decode() == spec.flange_link)
        self.lower = np.array([by_name[n][8] for n in spec.joint_names])
        self.upper = np.array([by_name[n][9] for n in spec.joint_names])
        self.max_force = [by_name[n][10] for n in spec.joint_names]  # URDF effort limits, N*m
        self.kinematics = ArmKinematics(world.kinematics_cid, spec, base)
        self._gains = ([spec.position_gain] * len(self.joints), [spec.velocity_gain] * len(self.joints))
        self._target = np.array(spec.rest_posture)

    # --- state -------------------------------------------------------------------
    def joint_positions(self) -> np.ndarray:
        states = p.getJointStates(self.body, self.joints, physicsClientId=self.world.cid)
        return np.array([s[0] for s in states])

    def joint_velocities(self) -> np.ndarray:
        states = p.getJointStates(self.body, self.joints, physicsClientId=self.world.cid)
        return np.array([s[1] for s in states])

    def flange_pose(self) -> Pose:
        """The flange frame as the simulator has it now."""
        s = p.getLinkState(self.body, self.flange_link, computeForwardKinematics=True,
                           physicsClientId=self.world.cid)
        return Pose(tuple(s[4]), tuple(s[5]))

    def tcp_pose(self) -> Pose:
        return self.flange_to_tcp(self.flange_pose())

    def flange_to_tcp(self, flange: Pose) -> Pose:
        offset = quat_to_matrix(flange.orientation) @ np.array([0.0, 0.0, self.tcp_offset_m])
        return Pose(tuple(np.add(flange.position, offset)), flange.orientation)

    def tcp_to_flange(self, tcp: Pose) -> Pose:
        offset = quat_to_matrix(tcp.orientation) @ np.array([0.0, 0.0, self.tcp_offset_m])
        return Pose(tuple(np.subtract(tcp.position, offset)), tcp.orientation)

    @property
    def target(self) -> np.ndarray:
        return self._target.copy()

    # --- control -----------------------------------------------------------------
    def command(self, q, velocity=None) -> None:
        """Joint position set-point (clipped to the joint limits), with optional
        velocity feed-forward; the motors hold it until the next command."""
        q = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        self._target = q
        kwargs = {}
        if velocity is not None:
            kwargs["targetVelocities"] = [float(v) for v in velocity]
        p.setJointMotorControlArray(
            self.body, self.joints, p.POSITION_CONTROL, targetPositions=q.tolist(),
            forces=self.max_force, positionGains=self._gains[0], velocityGains=self._gains[1],
            physicsClientId=self.world.cid, **kwargs)

    def reset(self, q) -> None:
        """Teleport the joints (scene set-up only) and hold the new posture."""
        q = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        for j, v in zip(self.joints, q):
            p.resetJointState(self.body, j, float(v), physicsClientId=self.world.cid)
        self.command(q)

    def solve_ik(self, target: Pose, q_near=None, tolerance: IkTolerance = IkTolerance()):
        """Joint angles for a flange pose, nearest `q_near` (default: the current
        joints); None when no in-limit solution is within tolerance."""
        if q_near is None:
            q_near = self.joint_positions()
        return self.kinematics.inverse(target, q_near, tolerance)

    def flange_error(self, target: Pose) -> tuple[float, float]:
        """(position error m, orientation error deg) of the simulated flange."""
        now = self.flange_pose()
        return (float(np.linalg.norm(np.subtract(now.position, target.position))),
                angle_between_deg(target.orientation, now.orientation))

    def reached(self, q_target, position_tol_rad: float = 2e-3, velocity_tol: float = 1e-2,
                velocity=None) -> bool:
        """At `q_target` and at rest. `velocity`: the joints' mean velocity over the last
        control period, if the caller has it; the instantaneous one picks up physics-step
        jitter (a held towel dragging on the table shakes the wrist at ~0.01 rad/s)."""
        states = p.getJointStates(self.body, self.joints, physicsClientId=self.world.cid)
        q = np.array([s[0] for s in states])
        v = np.array([s[1] for s in states]) if velocity is None else np.asarray(velocity)
        return bool(np.max(np.abs(q - q_target)) < position_tol_rad and np.max(np.abs(v)) < velocity_tol)
