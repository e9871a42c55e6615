"""The bellows drawn as the paper's simulation model draws them (§III-B, Fig. 5).

Each bellow is five spheres: the end ones fixed to the two links it joins, the three
between them turned about the spanned joint axes by 1/4, 2/4 and 3/4 of the joint
angles. They are visual-only bodies, placed just before a frame is rendered. Even without
collision shapes, 80 bodies cost every physics step ~25 us, so they are created only
when someone watches (the GUI, a video), never in plain headless trials; and never
removed again (PyBullet reuses the ids of removed bodies while its renderer keeps
their shapes).
"""
from __future__ import annotations

import numpy as np
import pybullet as p

from app.gripper.actuation import BELLOW_OF_CHAMBER
from app.gripper.params import CHAMBERS_PER_FINGER, FINGERS
from app.gripper.urdf import side_sign
from app.spatial import matrix_to_quat, quat_to_matrix

SPHERES = 5
BELLOW_RGBA = (0.93, 0.92, 0.80, 0.95)  # EVA, translucent off-white
SPAN_M = 0.022  # length of finger a bellow covers either side of the joint it crosses


def _rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


class BellowVisuals:
    def __init__(self, gripper):
        self.gripper = gripper
        self.bodies = {}
        self._create()
        self.update()

    def _create(self) -> None:
        cid = self.gripper.world.cid
        for finger in FINGERS:
            for chamber in CHAMBERS_PER_FINGER:
                radius = (BELLOW_OF_CHAMBER[chamber].area_m2 / np.pi) ** 0.5 * 0.55
                shape = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=BELLOW_RGBA,
                                            physicsClientId=cid)
                self.bodies[(finger, chamber)] = p.createMultiBody(
                    0, -1, shape, batchPositions=[[0, 0, -10]] * SPHERES, physicsClientId=cid)

    def sphere_points(self, finger: str, chamber: str, angles) -> np.ndarray:
        """(5, 3) sphere centres in the gripper frame for one bellow."""
        g = self.gripper.params.geometry
        s = side_sign(finger)
        phi, alpha, beta = angles.root_lateral, angles.root_flexion, angles.tip
        root = np.array([-s * g.finger_root_x_m, 0.0, g.palm_size_m[2]])
        flex_axis = np.array([0.0, 0.0, g.axis_offset_m])
        points = []
        for k in range(SPHERES):
            f = k / (SPHERES - 1)
            height = -SPAN_M / 2 + f * SPAN_M  # crosses the joint at the middle sphere
            lateral, flexion = _rot_x(-f * phi), _rot_y(s * f * alpha)
            if chamber == "tip":
                proximal = _rot_x(-phi) @ _rot_y(s * alpha)
                local = _rot_y(s * f * beta) @ np.array([-s * g.tip_arm_m, 0, height])
                point = root + _rot_x(-phi) @ flex_axis + proximal @ (np.array([0, 0, g.proximal_length_m]) + local)
            else:
                offset_y = {"root_middle": 0.0, "root_pos": -g.root_lateral_arm_m,
                            "root_neg": g.root_lateral_arm_m}[chamber]
                local = np.array([-s * g.root_flexion_arm_m, offset_y, height + SPAN_M / 2])
                point = root + lateral @ (flex_axis * f + flexion @ local)
            points.append(point)
        return np.array(points)

    def update(self) -> None:
        """Place every sphere for the current joint angles (call before rendering)."""
        cid = self.gripper.world.cid
        palm = self.gripper.palm_pose()
        rotation, origin = quat_to_matrix(palm.orientation), np.array(palm.position)
        orientation = matrix_to_quat(rotation)
        for finger in FINGERS:
            angles = self.gripper.finger_angles(finger)
            for chamber in CHAMBERS_PER_FINGER:
                world_points = origin + self.sphere_points(finger, chamber, angles) @ rotation.T
                for body, point in zip(self.bodies[(finger, chamber)], world_points):
                    p.resetBasePositionAndOrientation(body, point.tolist(), orientation, physicsClientId=cid)
