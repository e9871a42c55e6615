"""Fingertip kinematics of one finger (paper Eq. 5-7, re-derived) and the linear
pressure <-> angle maps.

In the gripper frame (see params.py), with lateral angle phi, root flexion alpha and
tip flexion beta, the finger is planar in its own closing plane before the lateral
turn:
    X = L1 sin(alpha) + L2 sin(alpha + beta)        (towards the other finger)
    Z = d + L1 cos(alpha) + L2 cos(alpha + beta)     (along the finger, d: axis offset)
and the lateral joint turns that plane about -x_G through the finger root r:
    p = r + (s X, Z sin(phi), Z cos(phi)),   s = +1 for finger a, -1 for finger b.
The paper's Eq. 5 carries a stray cos(phi) in the planar y-component and Eq. 7 an
l1 where l2 belongs; this form has neither. IK inverts it in closed form with the
tip bent inwards (beta >= 0), as the real finger is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.gripper.params import GeometryParams
from app.gripper.urdf import side_sign


@dataclass(frozen=True)
class FingerAngles:
    root_lateral: float  # rad
    root_flexion: float
    tip: float


def fingertip_position(geometry: GeometryParams, finger: str, angles: FingerAngles) -> np.ndarray:
    """Fingertip point (end of the distal link's axis) in the gripper frame, m."""
    g = geometry
    s = side_sign(finger)
    a, b, phi = angles.root_flexion, angles.tip, angles.root_lateral
    x = g.proximal_length_m * math.sin(a) + g.distal_length_m * math.sin(a + b)
    z = g.axis_offset_m + g.proximal_length_m * math.cos(a) + g.distal_length_m * math.cos(a + b)
    return np.array([-s * g.finger_root_x_m + s * x, z * math.sin(phi), g.palm_size_m[2] + z * math.cos(phi)])


def fingertip_inverse(geometry: GeometryParams, finger: str, point) -> FingerAngles | None:
    """Joint angles putting the fingertip at `point` (gripper frame); None if out of reach."""
    g = geometry
    s = side_sign(finger)
    px, py, pz = point
    dz = pz - g.palm_size_m[2]
    phi = math.atan2(py, dz)
    z = math.hypot(py, dz) - g.axis_offset_m
    x = s * (px + s * g.finger_root_x_m)
    l1, l2 = g.proximal_length_m, g.distal_length_m
    c = (x * x + z * z - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    if not -1.0 <= c <= 1.0:
        return None
    b = math.acos(c)
    a = math.atan2(x, z) - math.atan2(l2 * math.sin(b), l1 + l2 * math.cos(b))
    return FingerAngles(phi, a, b)


@dataclass(frozen=True)
class LinearMap:
    """theta = k * p + b  (theta in rad, p in kPa), the paper's decoupled joint model."""
    k: float
    b: float

    def angle(self, pressure_kpa: float) -> float:
        return self.k * pressure_kpa + self.b

    def pressure(self, angle_rad: float) -> float:
        return (angle_rad - self.b) / self.k
