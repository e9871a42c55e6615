"""What we know about the arm model: its URDF, joints, flange and motion limits."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ArmSpec:
    urdf: str = "xarm/xarm6_robot_white.urdf"  # pybullet_data; the blue-based one would pass the towel mask
    joint_names: tuple[str, ...] = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
    flange_link: str = "link6"
    # Motion limits per joint. Velocity: xArm6 datasheet, 180 deg/s on every joint.
    # Acceleration: the xArm SDK's joint acceleration cap, 20 rad/s^2. Jerk is not
    # specified by UFactory; 200 rad/s^3 reaches full acceleration in 0.1 s.
    max_velocity: tuple[float, ...] = (math.pi,) * 6
    max_acceleration: tuple[float, ...] = (20.0,) * 6
    max_jerk: tuple[float, ...] = (200.0,) * 6
    # Task motions run at a fraction of the datasheet limits, as a careful lab would.
    speed_scale: float = 0.35
    # A comfortable elbow-up posture: IK seeds from here, so solutions stay in this branch.
    rest_posture: tuple[float, ...] = (0.0, -0.5, -1.0, 0.0, 1.5, 0.0)
    # POSITION_CONTROL gains of PyBullet's joint motors.
    position_gain: float = 0.3
    velocity_gain: float = 1.0
