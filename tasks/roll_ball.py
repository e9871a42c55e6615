"""roll_ball: in-hand rotation or translation of a 10 cm ball by the fingers' lateral
swing, the arm still (paper §IV-B, Fig. 9(d)-(e)).

The ball is handed over (held in place until the grasp). The right gripper, palm
down, pinches it at its equator between the distal pads. Each finger's lateral
joint moves its pad along y_G, across the closing direction:
- `motion=rotate`: the fingers swing in opposite directions, so the two pads move
  apart along y_G and turn the ball about the approach axis, its centre staying
  put. Measured (seed 0): it rolls until the contacts reach the 22 mm pads' edges
  (11 mm, ~13 deg), then the pad edges carry it round like a knob while the roots
  close in (-23 -> -8 deg): ~75 deg for 25 deg of swing, more than pure rolling
  (d/R = 0.104 sin 25 / 0.05, ~50 deg) would give. Real silicone pads are rounded
  and deform; ours are boxes, so treat the edge phase as approximate;
- `motion=translate`: both swing the same way and carry the ball sideways
  (~4 cm for 25 deg).
Success, from simulator state: the ball still pinched by both fingers after the
motion, no arm joint moved more than 0.5 deg, and the ball turned at least
MIN_ROTATION_DEG about the approach axis (rotate) or moved at least
MIN_TRANSLATION_MM along y_G (translate). Thresholds are about half of what the
rolling geometry gives, leaving room for slip. It fails, as it should, with too small
a swing (`swing_deg=5`: ~10 deg of turn) and with the lateral DOF pinned
(`lateral_compliance=off`: the commanded swing moves nothing).
"""
import math

import numpy as np
import py_trees

from app.behaviours import WaitSim
from app.behaviours.in_hand import HandedProp, SwingLateral
from app.gripper.modes import AbAd
from app.sim.props import Ball
from app.spatial import quat_to_matrix
from app.task_api import Condition, Task, Verdict

SIDE = "right"
BALL_CENTRE_XY = (0.45, -0.15)
BALL_HEIGHT_M = 0.25          # centre above the table, where it is handed over
BALL_RADIUS_M = 0.05
# Open: root at its stop, distal links upright, pads 13 mm outside the ball's equator.
OPEN = AbAd(root_flexion_deg=-35.0, lateral_deg=0.0, tip_deg=35.0)
# The distal pads meet the ball's equator at a root angle of about -23 deg with the
# distal link upright; the grasp asks for 25 deg more closing, the tip 20 deg more.
GRASP = AbAd(root_flexion_deg=2.0, lateral_deg=0.0, tip_deg=43.0)
BALL_BELOW_FLANGE_M = 0.149   # palm 45 mm + root axis offset and proximal link + half the distal pad
SWING_DEG = 25.0
SWING_S = 2.0
MIN_ROTATION_DEG = 25.0
MIN_TRANSLATION_MM = 20.0
MAX_ARM_MOTION_DEG = 0.5


class RollBall(Task):
    name = "roll_ball"
    description = "In-hand rotation or translation of a 10 cm ball by lateral finger swing, arm still."
    conditions = (
        Condition("motion", "rotate", choices=("rotate", "translate"), doc="opposite or same-direction swing"),
        Condition("swing_deg", SWING_DEG, 5.0, 35.0, "deg", doc="lateral swing of each finger"),
        Condition("ball_x_offset_m", 0.0, -0.005, 0.005, "m", randomise=True, doc="hand-over error, world x"),
        Condition("lateral_compliance", True, doc="off: the lateral DOF is pinned by a limiter (nothing can swing)"),
    )
    time_limit_s = 20.0

    def setup(self, ctx):
        centre = (BALL_CENTRE_XY[0] + ctx.conditions["ball_x_offset_m"], BALL_CENTRE_XY[1],
                  ctx.scene.table_top_z + BALL_HEIGHT_M)
        self.prop = HandedProp(ctx, SIDE, "ball", Ball(radius_m=BALL_RADIUS_M), centre)
        ctx.scene.grippers[SIDE].lock_lateral(not ctx.conditions["lateral_compliance"])

    def build_tree(self, ctx):
        scene = ctx.scene
        gripper = scene.grippers[SIDE]
        x = BALL_CENTRE_XY[0]
        flange = (x, BALL_CENTRE_XY[1], scene.table_top_z + BALL_HEIGHT_M + BALL_BELOW_FLANGE_M)
        swing = ctx.conditions["swing_deg"]
        other = -swing if ctx.conditions["motion"] == "rotate" else swing
        return py_trees.composites.Sequence("roll ball", memory=True, children=[
            *self.prop.take(scene, flange, OPEN, GRASP, 0.08),
            SwingLateral("roll", gripper, GRASP, {"a": (0.0, swing), "b": (0.0, other)}, SWING_S),
            WaitSim("rest", scene.world, 0.5),
        ])

    def judge(self, ctx):
        gripper = ctx.scene.grippers[SIDE]
        held = gripper.holds(self.prop.prop)
        metrics = {"held": bool(held), "max_arm_joint_motion_deg": self.prop.watch.max_motion_deg,
                   "rotation_deg": float("nan"), "rotation_about_approach_deg": float("nan"),
                   "translation_mm": float("nan")}
        motion = self.prop.motion_since_start()
        if motion is not None:
            moved, turn, _ = motion
            palm = quat_to_matrix(gripper.palm_pose().orientation)
            metrics["rotation_deg"] = math.degrees(float(np.linalg.norm(turn)))
            metrics["rotation_about_approach_deg"] = math.degrees(float(np.dot(turn, palm[:, 2])))
            metrics["translation_mm"] = 1000.0 * float(np.dot(moved, palm[:, 1]))   # along y_G

        if ctx.conditions["motion"] == "rotate":
            moved = abs(metrics["rotation_about_approach_deg"]) >= MIN_ROTATION_DEG
        else:
            moved = abs(metrics["translation_mm"]) >= MIN_TRANSLATION_MM
        still = metrics["max_arm_joint_motion_deg"] < MAX_ARM_MOTION_DEG
        return Verdict(bool(held and moved and still), metrics)
