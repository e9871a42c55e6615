"""Bellow pressures -> joint torques, and joint motion -> bellow lengths.

One moment-arm matrix R (chambers x joints) carries both directions: a bellow i
lengthens by dL_i = sum_j R_ij dq_j when the joints move, so by virtual work its
pressure p_i on area A_i puts torque tau_j = sum_i R_ij p_i A_i on the joints. The
passive part of each joint is the bellow + hinge spring and damper:

    tau = R^T (p A) - K (q - q_rest) - c qdot

whose equilibrium is the paper's linear map, theta = k p + b with k = A r / K.
"""
from __future__ import annotations

import numpy as np

from app.gripper.kinematics import LinearMap
from app.gripper.params import (CHAMBERS_PER_FINGER, FINGERS, JOINTS_PER_FINGER, LARGE_BELLOW, SMALL_BELLOW,
                                GripperParams)

BELLOW_OF_CHAMBER = {"tip": LARGE_BELLOW, "root_middle": LARGE_BELLOW,
                     "root_pos": SMALL_BELLOW, "root_neg": SMALL_BELLOW}


def finger_moment_arms(params: GripperParams) -> np.ndarray:
    """4 x 3 moment arms (m) of one finger: rows CHAMBERS_PER_FINGER, columns JOINTS_PER_FINGER."""
    g = params.geometry
    lat, flex = g.root_lateral_arm_m, g.root_flexion_arm_m
    return np.array([
        # root_lateral, root_flexion, tip
        [0.0, 0.0, g.tip_arm_m],      # tip bellow spans the PIP
        [0.0, flex, 0.0],             # root middle: flexion only
        [lat, flex, 0.0],             # root_pos: swings towards +y_G, and closes
        [-lat, flex, 0.0],            # root_neg: swings towards -y_G, and closes
    ])


class Actuation:
    """The torque law for all chambers and finger joints of `n_grippers` grippers,
    ordered gripper by gripper, finger by finger."""

    def __init__(self, params: GripperParams, n_grippers: int = 1):
        self.params = params
        block = finger_moment_arms(params)
        n_f = len(FINGERS) * n_grippers
        self.moment_arms = np.kron(np.eye(n_f), block)  # (4 n_f) x (3 n_f), block diagonal per finger
        self.areas = np.array([BELLOW_OF_CHAMBER[c].area_m2 for c in CHAMBERS_PER_FINGER] * n_f)
        self.free_lengths = np.array([BELLOW_OF_CHAMBER[c].length_m for c in CHAMBERS_PER_FINGER] * n_f)
        self.dead_volumes = np.array([BELLOW_OF_CHAMBER[c].dead_volume_m3 for c in CHAMBERS_PER_FINGER] * n_f)
        j = params.joints
        self.rest = np.array([j.rest_rad[n] for n in JOINTS_PER_FINGER] * n_f)
        self.stiffness = np.array([j.stiffness_nm_per_rad[n] for n in JOINTS_PER_FINGER] * n_f)
        self.damping = np.array([j.damping_nms_per_rad[n] for n in JOINTS_PER_FINGER] * n_f)
        self._pressure_to_torque = self.moment_arms.T * self.areas * 1000.0  # kPa -> N m

    def chamber_volumes(self, q: np.ndarray) -> np.ndarray:
        """m^3; a bellow never compresses below a quarter of its free length."""
        lengths = self.free_lengths + self.moment_arms @ (q - self.rest)
        return self.dead_volumes + self.areas * np.maximum(lengths, 0.25 * self.free_lengths)

    def torques(self, pressures_kpa: np.ndarray, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        return self._pressure_to_torque @ pressures_kpa - self.stiffness * (q - self.rest) - self.damping * qdot

    def linear_maps(self) -> dict[str, LinearMap]:
        """The model's own theta = k p + b per joint kind (no gravity, no load):
        tip from the tip bellow, root flexion from the middle bellow, root lateral
        from the difference p_pos - p_neg applied as +/- half each."""
        g, j = self.params.geometry, self.params.joints
        k = {
            "tip": LARGE_BELLOW.area_m2 * g.tip_arm_m * 1000 / j.stiffness_nm_per_rad["tip"],
            "root_flexion": LARGE_BELLOW.area_m2 * g.root_flexion_arm_m * 1000 / j.stiffness_nm_per_rad["root_flexion"],
            "root_lateral": SMALL_BELLOW.area_m2 * g.root_lateral_arm_m * 1000
            / j.stiffness_nm_per_rad["root_lateral"],
        }
        return {name: LinearMap(k[name], j.rest_rad[name]) for name in k}
