"""turn_pen: in-hand rotation of a pen about its own axis by opposite lateral swings
of the two fingers, the arm still (paper §IV-B, Fig. 9(f)).

The pen is handed over upright (held in place until the grasp). The right gripper,
palm down, pinches it between the distal pads; the fingers then swing laterally in
opposite directions, so the two contacts move apart across the pen and roll it
between them, like rolling a pencil between finger and thumb. Rolling without slip
turns a pen of radius r by d/r for a contact travel d: 10 deg of swing at ~0.11 m
from the lateral axis is ~19 mm, over three turns of a 5 mm pen, so the threshold
(MIN_ROLL_DEG) leaves a wide margin for slip.
Success, from simulator state: the pen still pinched by both fingers, rolled at
least MIN_ROLL_DEG about its own axis while staying within MAX_TILT_DEG of upright
(a hand-over 3 mm off centre, pen_x_offset_m=0.003, rolls it but leans it 14 deg:
a failure), and no arm joint moved more than 0.5 deg.
"""
import math

import numpy as np
import py_trees
import pybullet as p

from app.behaviours import WaitSim
from app.behaviours.in_hand import HandedProp, SwingLateral
from app.gripper.modes import AbAd
from app.sim.props import Pen
from app.spatial import quat_to_matrix
from app.task_api import Condition, Task, Verdict

SIDE = "right"
PEN_CENTRE_XY = (0.45, -0.15)
PEN_HEIGHT_M = 0.25            # pen centre above the table, where it is handed over
PEN_BELOW_FLANGE_M = 0.16      # the pen's middle level with the distal pads
OPEN = AbAd(root_flexion_deg=-20.0, lateral_deg=0.0, tip_deg=0.0)
# Straight fingers meet a 1 cm pen at about 10 deg of root flexion; ask for 20 more.
GRASP = AbAd(root_flexion_deg=30.0, lateral_deg=0.0, tip_deg=10.0)
SWING_DEG = 4.5
SWING_S = 2.0
MIN_ROLL_DEG = 45.0
MAX_TILT_DEG = 10.0   # a pen that leans over in the pinch is not being rolled about its axis
MAX_ARM_MOTION_DEG = 0.5


class TurnPen(Task):
    name = "turn_pen"
    description = "Roll a pen about its axis between the fingertips by opposite lateral swings, arm still."
    conditions = (
        Condition("swing_deg", SWING_DEG, 2.0, 30.0, "deg", doc="lateral swing of each finger, in opposite directions"),
        Condition("pen_x_offset_m", 0.0, -0.003, 0.003, "m", randomise=True, doc="hand-over error, world x"),
    )
    time_limit_s = 20.0

    def setup(self, ctx):
        centre = (PEN_CENTRE_XY[0] + ctx.conditions["pen_x_offset_m"], PEN_CENTRE_XY[1],
                  ctx.scene.table_top_z + PEN_HEIGHT_M)
        self.prop = HandedProp(ctx, SIDE, "pen", Pen(), centre)

    def build_tree(self, ctx):
        scene = ctx.scene
        gripper = scene.grippers[SIDE]
        flange = (PEN_CENTRE_XY[0], PEN_CENTRE_XY[1], scene.table_top_z + PEN_HEIGHT_M + PEN_BELOW_FLANGE_M)
        swing = ctx.conditions["swing_deg"]
        return py_trees.composites.Sequence("turn pen", memory=True, children=[
            *self.prop.take(scene, flange, OPEN, GRASP, 0.06),
            SwingLateral("roll", gripper, GRASP, {"a": (0.0, swing), "b": (0.0, -swing)}, SWING_S),
            WaitSim("rest", scene.world, 0.5),
        ])

    def judge(self, ctx):
        cid = ctx.world.cid
        gripper = ctx.scene.grippers[SIDE]
        held = gripper.holds(self.prop.prop)
        metrics = {"held": bool(held), "max_arm_joint_motion_deg": self.prop.watch.max_motion_deg,
                   "roll_deg": float("nan"), "tilt_deg": float("nan"), "drop_mm": float("nan")}
        motion = self.prop.motion_since_start()
        if motion is not None:
            moved, turn, start = motion
            axis0 = start[:, 2]
            axis1 = quat_to_matrix(p.getBasePositionAndOrientation(self.prop.body, physicsClientId=cid)[1])[:, 2]
            metrics["roll_deg"] = math.degrees(float(np.dot(turn, axis0)))
            metrics["tilt_deg"] = math.degrees(math.acos(float(np.clip(abs(np.dot(axis0, axis1)), 0.0, 1.0))))
            metrics["drop_mm"] = -1000.0 * float(moved[2])
        rolled = abs(metrics["roll_deg"]) >= MIN_ROLL_DEG
        upright = metrics["tilt_deg"] < MAX_TILT_DEG
        still = metrics["max_arm_joint_motion_deg"] < MAX_ARM_MOTION_DEG
        return Verdict(bool(held and rolled and upright and still), metrics)
