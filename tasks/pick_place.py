"""pick_place: the right gripper picks a block off the table and puts it down 10 cm
further along the table (world -y), using the props and grasp building blocks a
task file would use (`Scene.add_prop`, `PickObject`, `PlaceObject`, `ctx.record`).

The block's placement and turn are randomised per seed. Success, from simulator
state after the gripper has backed off: the block's centre within 1.5 cm of the
target point, standing on the table (lowest point within 3 mm of the top, tilt
under 10 deg), no longer touching the gripper, and it was carried (its lowest point
rose at least 3 cm above the table on the way: a push along the table fails).
A block wider than the open fingers (`block_width_m` above ~0.2 m) cannot be
picked: the fingertips land on its top and nothing is lifted.
"""
import math

import numpy as np
import py_trees

from app.behaviours import PickObject, PlaceObject
from app.sim.props import Box
from app.spatial import quat_to_matrix
from app.task_api import Condition, Task, Verdict

SIDE = "right"
START_XY = (0.45, -0.15)
MOVE_Y_M = -0.10
MIN_LIFT_M = 0.03


class PickPlace(Task):
    name = "pick_place"
    description = "Pick a block off the table with the right gripper and put it down 10 cm away."
    conditions = (
        Condition("block_width_m", 0.04, 0.02, 0.30, "m", doc="the block's size across the fingers' closing direction"),
        Condition("block_mass_kg", 0.10, 0.01, 2.0, "kg", doc="the block's mass"),
        Condition("x_offset_m", 0.0, -0.02, 0.02, "m", randomise=True, doc="block placement error, world x"),
        Condition("y_offset_m", 0.0, -0.02, 0.02, "m", randomise=True, doc="block placement error, world y"),
        Condition("yaw_deg", 0.0, -20.0, 20.0, "deg", randomise=True, doc="block turn about the vertical"),
    )
    time_limit_s = 20.0

    def setup(self, ctx):
        c, scene = ctx.conditions, ctx.scene
        block = Box((c["block_width_m"], 0.04, 0.04), mass_kg=c["block_mass_kg"], friction=0.8)
        start = (START_XY[0] + c["x_offset_m"], START_XY[1] + c["y_offset_m"])
        self.block = scene.add_prop("block", block, scene.on_table(block, *start, yaw_deg=c["yaw_deg"]))
        self.target = (start[0], start[1] + MOVE_Y_M)
        # Height of the block's bottom over the table, sampled through the trial.
        ctx.record("block_lift_m", lambda: self.block.lowest_point_z() - scene.table_top_z, every_s=0.05)

    def build_tree(self, ctx):
        scene = ctx.scene
        return py_trees.composites.Sequence("pick and place", memory=True, children=[
            PickObject("pick the block", scene, SIDE, self.block),
            PlaceObject("place the block", scene, SIDE, self.block, at=self.target),
        ])

    def judge(self, ctx):
        scene = ctx.scene
        position = self.block.position()
        miss = float(np.hypot(position[0] - self.target[0], position[1] - self.target[1]))
        tilt = math.degrees(math.acos(float(np.clip(quat_to_matrix(self.block.pose().orientation)[2, 2], -1, 1))))
        resting = abs(self.block.lowest_point_z() - scene.table_top_z) < 0.003
        lifted = ctx.signals["block_lift_m"].max()
        touching = bool(self.block.contacts_with(scene.grippers[SIDE]))
        metrics = {"miss_m": miss, "tilt_deg": tilt, "highest_lift_m": lifted, "resting_on_table": resting,
                   "touching_gripper": touching}
        success = miss < 0.015 and resting and tilt < 10.0 and lifted >= MIN_LIFT_M and not touching
        return Verdict(bool(success), metrics)
