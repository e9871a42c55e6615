"""Is the simulation still physical? NaN and runaway bodies end a trial as an error."""
from __future__ import annotations

import math

import numpy as np
import pybullet as p

MAX_JOINT_SPEED_RAD_S = 50.0   # an order of magnitude above any motor's limit
MAX_BODY_SPEED_M_S = 20.0
MAX_DISTANCE_M = 10.0          # a body this far from the robot has flown off


class PhysicsError(RuntimeError):
    pass


def check_health(scene) -> None:
    """Raise PhysicsError naming the first body that went non-finite or exploded."""
    cid = scene.world.cid
    for arm in scene.arms.values():
        joints = arm.joints + (scene.grippers[arm.name].joints if arm.name in scene.grippers else [])
        states = p.getJointStates(arm.body, joints, physicsClientId=cid)
        q = np.array([s[0] for s in states])
        v = np.array([s[1] for s in states])
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            raise PhysicsError(f"arm '{arm.name}' joint state is not finite: q={q.tolist()}")
        if np.max(np.abs(v)) > MAX_JOINT_SPEED_RAD_S:
            raise PhysicsError(f"arm '{arm.name}' joint speed {np.max(np.abs(v)):.1f} rad/s: exploded")
    for gripper in scene.grippers.values():
        if not np.all(np.isfinite(gripper.system.board.pressure_abs[gripper.chambers])):
            raise PhysicsError(f"gripper '{gripper.name}' chamber pressure is not finite")
    if scene.towel is not None:
        nodes = scene.towel.node_positions()
        if not np.all(np.isfinite(nodes)):
            raise PhysicsError("towel node positions are not finite")
        if np.max(np.linalg.norm(nodes, axis=1)) > MAX_DISTANCE_M:
            raise PhysicsError("towel nodes flew off: the soft body exploded")
    for name, prop in scene.props.items():
        pos, _ = p.getBasePositionAndOrientation(prop.body, physicsClientId=cid)
        lin, _ = p.getBaseVelocity(prop.body, physicsClientId=cid)
        if not all(math.isfinite(c) for c in pos + lin):
            raise PhysicsError(f"prop '{name}' state is not finite")
        if math.dist(pos, (0, 0, 0)) > MAX_DISTANCE_M or math.hypot(*lin) > MAX_BODY_SPEED_M_S:
            raise PhysicsError(f"prop '{name}' flew off (at {pos}, speed {math.hypot(*lin):.1f} m/s)")
