"""Behaviours for manipulating with the fingers while the arm holds still: lateral
swings, letting go of a handed prop, and a watch on the arm's stillness."""
from __future__ import annotations

from typing import Callable

import numpy as np
import py_trees
import pybullet as p
from py_trees.common import Status

from app.behaviours.arm_motion import MoveArmToPose, MoveLinear
from app.behaviours.gripper_commands import GripperRamp, SetGripperMode
from app.behaviours.perception import WaitSim
from app.gripper.modes import AbAd
from app.sim.props import hold_in_place
from app.scene import FLANGE_DOWN
from app.spatial import Pose, quat_to_matrix, rotation_vector


class SwingLateral(GripperRamp):
    """Ramps each finger's lateral angle (deg) from `start` to `end` over
    `duration_s`, root flexion and tip held as in `grasp`; succeeds at the end.
    `lateral`: finger -> (start, end), e.g. {"a": (0, 20), "b": (0, -20)} swings
    the fingers in opposite directions."""

    def __init__(self, name: str, gripper, grasp: AbAd, lateral: dict[str, tuple[float, float]], duration_s: float):
        super().__init__(name, gripper, duration_s)
        self.grasp, self.lateral = grasp, lateral

    def command_at(self, s: float) -> None:
        for finger, (start, end) in self.lateral.items():
            self.gripper.command(AbAd(self.grasp.root_flexion_deg, start + s * (end - start), self.grasp.tip_deg,
                                      finger=finger))


class LetGo(py_trees.behaviour.Behaviour):
    """Removes the constraint that held a handed prop in place (`props.hold_in_place`)."""

    def __init__(self, name: str, cid: int, constraint: int):
        super().__init__(name)
        self.cid, self.constraint = cid, constraint

    def update(self) -> Status:
        p.removeConstraint(self.constraint, physicsClientId=self.cid)
        return Status.SUCCESS


class StillnessWatch:
    """From `start()` on, the largest excursion of any of the arm's joints from where
    they were at the start, recorded once per control period as the signal `name`
    (deg) on the task context."""

    def __init__(self, ctx, arm, name: str = "arm_motion_deg"):
        self.ctx, self.arm, self.name = ctx, arm, name
        self.signal = None

    def start(self) -> None:
        q0 = self.arm.joint_positions()
        excursion = lambda: float(np.degrees(np.max(np.abs(self.arm.joint_positions() - q0))))  # noqa: E731
        self.signal = self.ctx.record(self.name, excursion)

    @property
    def max_motion_deg(self) -> float:
        return self.signal.max() if self.signal is not None else float("nan")


class Do(py_trees.behaviour.Behaviour):
    """Calls `action()` once and succeeds (start a watch, take a reading)."""

    def __init__(self, name: str, action: Callable[[], None]):
        super().__init__(name)
        self.action = action

    def update(self) -> Status:
        self.action()
        return Status.SUCCESS


class HandedProp:
    """A prop handed over to one gripper and then moved by its fingers only: held in
    place (at `pose`) until the pinch, pinched palm-down from above, then let go of by
    the 'hand'; `record_start()` starts the arm-stillness watch and notes the prop's pose."""

    def __init__(self, ctx, side: str, name: str, spec, pose):
        self.side, self.name, self.cid = side, name, ctx.world.cid
        self.prop = ctx.scene.add_prop(name, spec, pose)
        self.body = self.prop.body
        self.holder = hold_in_place(self.cid, self.body)
        self.watch = StillnessWatch(ctx, ctx.scene.arms[side])
        self.start_pose = None

    def record_start(self) -> None:
        self.watch.start()
        self.start_pose = p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)

    def motion_since_start(self):
        """(displacement m (3,), world rotation vector rad (3,), start orientation as a
        matrix) of the prop since `record_start()`, from the simulator; None before it."""
        if self.start_pose is None:
            return None
        (p0, q0) = self.start_pose
        p1, q1 = p.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)
        r0 = quat_to_matrix(q0)
        return np.subtract(p1, p0), rotation_vector(quat_to_matrix(q1) @ r0.T), r0

    def take(self, scene, flange_position, open_command: AbAd, grasp: AbAd, descent_m: float) -> list:
        """Behaviours: open, over the prop, straight down round it, pinch, let go, settle,
        start the watch. `flange_position`: where the flange pinches (palm down)."""
        gripper = scene.grippers[self.side]
        above = Pose(tuple(np.add(flange_position, (0, 0, descent_m))), FLANGE_DOWN)
        return [
            SetGripperMode("open", gripper, open_command),
            MoveArmToPose(f"above the {self.name}", scene, self.side, above),
            MoveLinear(f"fingers round the {self.name}", scene, self.side, (0, 0, -descent_m),
                       may_touch=(self.name,), speed_scale=0.1),
            SetGripperMode("pinch", gripper, grasp),
            WaitSim("squeeze", scene.world, 0.5),
            LetGo(f"take the {self.name}", self.cid, self.holder),
            WaitSim("settle", scene.world, 0.5),
            Do("arm still from here", self.record_start),
        ]
