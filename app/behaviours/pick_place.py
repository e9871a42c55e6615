"""Pick and place a rigid prop from above: sequences whose steps you can see in the tree.

`PickObject`: open, move above the prop, descend straight with the fingers round it,
close in the given mode, wait for the squeeze, switch to Holding, lift straight up.
`PlaceObject`: carry the held prop over a table point, lower it straight until it
almost touches, open, back off upwards. Both compute their poses when each step
starts, from where the prop really is (it may have settled or slipped).

Geometry (palm down, `Gripper.frame_axes`): the fingers close along the gripper's x
axis, which PickObject lines up with the prop's own x axis (turn it by `yaw_deg`).
The distal pads' middles sit `PAD_DEPTH` below the flange when the fingers are
nearly straight, as they are on anything narrower than the palm; the pads are
put at the prop's centre height, but never so low that the fingertips (22 mm
further down) come closer than `TIP_CLEARANCE_M` to the prop's lowest point.

Which mode: a rigid object wants Ab/Ad with the root flexion commanded well past
the object and the tips nearly straight (`RIGID_GRASP`): the pads meet the faces
and the shortfall is the squeeze. Power inflates the tip bellows too, which curls
the fingertips past a narrow object until they meet each other (tasks/tug_of_war.py).
Holding then shuts every valve, so the trapped air keeps the squeeze without the
regulator (paper §III-A-a). Whether the prop comes up is physics: friction at the
pads against its weight; nothing here welds it.
"""
from __future__ import annotations

import numpy as np
import py_trees
import pybullet as p

from app.behaviours.arm_motion import MoveArmToPose, MoveLinear
from app.behaviours.gripper_commands import SetGripperMode
from app.behaviours.perception import WaitSim
from app.gripper.modes import AbAd, GripperCommand, Holding, Open
from app.scene import FLANGE_DOWN
from app.spatial import Pose, quat_to_matrix, rpy_to_quat

RIGID_GRASP = AbAd(root_flexion_deg=70.0, lateral_deg=0.0, tip_deg=10.0)
TIP_CLEARANCE_M = 0.005
SQUEEZE_S = 0.5


def pad_depth_m(gripper) -> float:
    """Flange to the middle of the distal pads, fingers straight."""
    g = gripper.params.geometry
    pad_middle = g.distal_length_m * float(np.mean(g.distal_pad_span))
    return g.palm_size_m[2] + g.axis_offset_m + g.proximal_length_m + pad_middle


def _prop(scene, prop):
    return scene.props[prop] if isinstance(prop, str) else prop


def _yaw(orientation) -> float:
    x = quat_to_matrix(orientation)[:, 0]
    return float(np.arctan2(x[1], x[0]))


class PickObject(py_trees.composites.Sequence):
    """Pick `prop` (a Prop or its name) from above with the gripper on `side`.
    `mode`: the closing command (see the module notes); `hold`: switch to Holding
    once squeezed. Succeeds when the lift is done; whether the prop came along is
    for the judge (`Gripper.holds`, `Prop.lowest_point_z`)."""

    def __init__(self, name: str, scene, side: str, prop, mode: GripperCommand = RIGID_GRASP,
                 approach_m: float = 0.08, lift_m: float = 0.10, yaw_deg: float = 0.0, hold: bool = True,
                 speed_scale: float = 0.25):
        self.scene, self.side, self.prop = scene, side, _prop(scene, prop)
        self.approach_m, self.yaw_deg = approach_m, yaw_deg
        gripper = scene.grippers[side]
        what = self.prop.name
        steps = [
            SetGripperMode("open", gripper, Open()),
            MoveArmToPose(f"above the {what}", scene, side, self.above),
            MoveLinear(f"down round the {what}", scene, side, (0.0, 0.0, -approach_m), may_touch=(what,),
                       speed_scale=speed_scale),
            SetGripperMode("close", gripper, mode),
            WaitSim("squeeze", scene.world, SQUEEZE_S),
        ]
        if hold:
            steps.append(SetGripperMode("hold", gripper, Holding()))
        steps.append(MoveLinear("lift", scene, side, (0.0, 0.0, lift_m), speed_scale=speed_scale))
        super().__init__(name, memory=True, children=steps)

    def grasp_pose(self) -> Pose:
        """Flange pose that puts the pad middles on the prop's centre (or as low as the
        fingertips' clearance allows), palm down, closing along the prop's x axis."""
        gripper = self.scene.grippers[self.side]
        pose = self.prop.pose()
        reach = gripper.fingertip_reach_m
        depth = pad_depth_m(gripper)
        z = max(pose.position[2], self.prop.lowest_point_z() + TIP_CLEARANCE_M + reach - depth)
        yaw = _yaw(pose.orientation) + np.radians(self.yaw_deg)
        orientation = _turned(FLANGE_DOWN, yaw)
        return Pose((pose.position[0], pose.position[1], z + depth), orientation)

    def above(self) -> Pose:
        grasp = self.grasp_pose()
        return Pose(tuple(np.add(grasp.position, (0.0, 0.0, self.approach_m))), grasp.orientation)


def _turned(orientation, yaw: float):
    """`orientation` turned by `yaw` about the world vertical."""
    return p.multiplyTransforms((0, 0, 0), rpy_to_quat(0.0, 0.0, yaw), (0, 0, 0), orientation)[1]


class PlaceObject(py_trees.composites.Sequence):
    """Put the prop that the gripper on `side` holds down on the table at `at` (x, y):
    carry it `clearance_m` above its resting height (the planner carries it along),
    lower it straight to `gap_m` above the table, open, and back off upwards."""

    def __init__(self, name: str, scene, side: str, prop, at: tuple[float, float], clearance_m: float = 0.05,
                 gap_m: float = 0.003, retreat_m: float = 0.08, speed_scale: float = 0.25):
        self.scene, self.side, self.prop, self.at = scene, side, _prop(scene, prop), at
        self.clearance_m, self.gap_m = clearance_m, gap_m
        gripper = scene.grippers[side]
        what = self.prop.name
        super().__init__(name, memory=True, children=[
            MoveArmToPose(f"over {tuple(round(v, 3) for v in at)}", scene, side, self.over),
            MoveLinear(f"lower the {what}", scene, side, self.lowering, may_touch=(what,),
                       speed_scale=speed_scale),
            SetGripperMode("let go", gripper, Open()),
            WaitSim("settle", scene.world, 0.3),
            MoveLinear("back off", scene, side, (0.0, 0.0, retreat_m), speed_scale=speed_scale),
        ])

    def over(self) -> Pose:
        """Flange pose with the prop (as it hangs now) above the target point."""
        flange = self.scene.arms[self.side].flange_pose()
        centre = self.prop.position()
        height = centre[2] - self.prop.lowest_point_z()   # centre above the prop's bottom
        target = np.array([self.at[0], self.at[1], self.scene.table_top_z + height + self.clearance_m])
        return Pose(tuple(np.asarray(flange.position) + target - centre), flange.orientation)

    def lowering(self) -> tuple[float, float, float]:
        return (0.0, 0.0, -(self.prop.lowest_point_z() - self.scene.table_top_z - self.gap_m))
