"""Geometry of the paper's poke-and-pinch (§III-D) for one gripper at a towel edge."""
from __future__ import annotations

import numpy as np

from app.gripper.modes import AbAd
from app.spatial import Pose, matrix_to_quat

# Ab/Ad postures. The distal pads face each other only while root + tip ~ 0; with the
# tip's -5 deg limit they meet near the fingertips at root ~13.5 deg, 17 deg apart.
# Open: fingertips ~6 cm apart. The close is ramped (`RampAbAd`) towards a posture
# past contact, so the tips drag the cloth into a fold between the pads instead of
# snapping shut over it (one step closes them in two control periods and catches
# nothing); then the root bellows squeeze the layer.
PINCH_OPEN = AbAd(root_flexion_deg=-5.0, lateral_deg=0.0, tip_deg=5.0)
PINCH_CLOSED = AbAd(root_flexion_deg=40.0, lateral_deg=0.0, tip_deg=-5.0)
PINCH_SQUEEZE = AbAd(root_flexion_deg=60.0, lateral_deg=0.0, tip_deg=-5.0)
PINCH_CLOSE_S = 1.0
PINCH_SETTLE_S = 0.3
FACING_ROBOT_SIN = 0.5   # an edge within 30 deg of facing the robot (its lean is along y)


def pinch_pose(point, inward_xy, approach_angle_deg: float, height_m: float) -> Pose:
    """Tool-centre pose `height_m` above `point`: fingers closing along `inward_xy`
    (horizontal, from the edge into the towel), the gripper axis tilted from
    straight down by the approach angle about that closing axis (leaning away from
    the robot; for an edge facing the robot, towards -y), so that pressing on the table
    bends the fingers sideways, into their lateral compliance."""
    x = np.array([inward_xy[0], inward_xy[1], 0.0])
    x /= np.linalg.norm(x)
    down = np.array([0.0, 0.0, -1.0])
    theta = np.radians(approach_angle_deg)
    lean = np.cross(x, down)  # horizontal, along the edge
    if lean[0] < 0:
        lean = -lean  # lean away from the robot: the flange stays nearer the shoulders
    if abs(lean[0]) < FACING_ROBOT_SIN:
        # An edge facing the robot: "away" is no choice, and the sign of the towel's yaw
        # would pick the way. Always -y: both ways drag the towel ~2.6 cm along the edge
        # at the poke, but seeds 2, 5 and 8 failed their fold leaning +y and pass leaning
        # -y (docs/folding.md).
        lean = lean if lean[1] < 0 else -lean
    z = down * np.cos(theta) + lean * np.sin(theta)
    y = np.cross(z, x)
    position = np.asarray(point, dtype=float) + np.array([0.0, 0.0, height_m])
    return Pose(tuple(position), matrix_to_quat(np.column_stack([x, y, z])))


def pinch_point(gripper) -> np.ndarray:
    """Midway between the two fingertips, where a pinch closes (simulator state)."""
    return (gripper.fingertip_world("a") + gripper.fingertip_world("b")) / 2
