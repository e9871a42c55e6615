"""What the towel tasks share in their declarations: the towel's randomised pose on the
table, the camera's depth noise, and the scene built from them."""
from __future__ import annotations

import dataclasses

import numpy as np

from app.sim.camera import CameraConfig
from app.scene import SceneConfig
from app.sim.towel import TowelConfig
from app.task_api.conditions import Condition

CAMERA_NOISE = Condition("camera_noise_mm", 11.0, 0.0, 20.0, "mm", doc="depth noise (Azure Kinect ~11 mm)")


def towel_pose_conditions(x=(0.40, 0.50), y=(-0.04, 0.04), yaw_deg: float = 15.0) -> tuple[Condition, ...]:
    """The towel's centre and yaw, drawn per seed from these ranges."""
    return (Condition("towel_x", 0.45, *x, "m", randomise=True, doc="towel centre, world x"),
            Condition("towel_y", 0.0, *y, "m", randomise=True, doc="towel centre, world y"),
            Condition("towel_yaw_deg", 0.0, -yaw_deg, yaw_deg, "deg", randomise=True))


def towel_scene_config(c, towel: TowelConfig = TowelConfig(), **scene_fields) -> SceneConfig:
    """The default scene with `towel` placed at the conditions' pose and the camera's
    depth noise from `camera_noise_mm`; `scene_fields` replace further SceneConfig fields."""
    placed = dataclasses.replace(towel, centre_xy=(c["towel_x"], c["towel_y"]), yaw_rad=np.radians(c["towel_yaw_deg"]))
    camera = CameraConfig(depth_noise_std_m=c["camera_noise_mm"] / 1000)
    return dataclasses.replace(SceneConfig(), towel=placed, camera=camera, **scene_fields)
