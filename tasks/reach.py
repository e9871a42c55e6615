"""reach: both arms move their flanges to seeded random poses over the table.

Each flange target is a point above the table with the tool axis tilted from
straight down by `tilt` (about the world y axis) and turned by `yaw` about the
vertical. Success: both flanges within 5 mm and 3 degrees of their targets, as the
simulator has them when the tree finishes.
"""
import numpy as np

from app.behaviours import MoveBothArms
from app.scene import FLANGE_DOWN
from app.spatial import Pose, matrix_to_quat, quat_to_matrix
from app.task_api import Condition, Task, Verdict

POSITION_TOLERANCE_M = 0.005
ANGLE_TOLERANCE_DEG = 3.0


def _arm_conditions(side: str, y_range: tuple[float, float]) -> tuple[Condition, ...]:
    return (
        Condition(f"{side}_x", 0.45, 0.30, 0.58, "m", randomise=True, doc="flange target, world x"),
        Condition(f"{side}_y", sum(y_range) / 2, *y_range, "m", randomise=True, doc="flange target, world y"),
        # Flange 0.23 m or more above the table top: the gripper hangs 0.18 m below it.
        Condition(f"{side}_z", 1.05, 0.98, 1.15, "m", randomise=True, doc="flange target height (table top 0.75)"),
        Condition(f"{side}_tilt_deg", 0.0, 0.0, 30.0, "deg", randomise=True, doc="tool axis tilt from straight down"),
        Condition(f"{side}_yaw_deg", 0.0, -45.0, 45.0, "deg", randomise=True, doc="turn about the vertical"),
    )


def flange_target(conditions: dict, side: str) -> Pose:
    tilt, yaw = np.radians(conditions[f"{side}_tilt_deg"]), np.radians(conditions[f"{side}_yaw_deg"])
    rot_y = np.array([[np.cos(tilt), 0, np.sin(tilt)], [0, 1, 0], [-np.sin(tilt), 0, np.cos(tilt)]])
    rot_z = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    orientation = matrix_to_quat(rot_z @ rot_y @ quat_to_matrix(FLANGE_DOWN))
    position = (conditions[f"{side}_x"], conditions[f"{side}_y"], conditions[f"{side}_z"])
    return Pose(position, orientation)


class Reach(Task):
    name = "reach"
    description = "Both arms move their flanges to seeded random poses over the table."
    conditions = _arm_conditions("left", (0.08, 0.35)) + _arm_conditions("right", (-0.35, -0.08))
    time_limit_s = 10.0

    def build_tree(self, ctx):
        targets = {side: flange_target(ctx.conditions, side) for side in ("left", "right")}
        return MoveBothArms("reach both", ctx.scene, targets, frame="flange")

    def judge(self, ctx):
        metrics, success = {}, True
        for side in ("left", "right"):
            position_error, angle_error = ctx.scene.arms[side].flange_error(flange_target(ctx.conditions, side))
            metrics[f"{side}_position_error_mm"] = position_error * 1000.0
            metrics[f"{side}_angle_error_deg"] = angle_error
            success &= position_error < POSITION_TOLERANCE_M and angle_error < ANGLE_TOLERANCE_DEG
        return Verdict(bool(success), metrics)
