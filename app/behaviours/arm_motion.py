"""Behaviours that move an arm along a timed joint trajectory.

Each move is solved when the behaviour starts (not when the tree is built), so a
target that depends on what the robot has seen by then is read at the right time.
The trajectory is sampled at the control rate and sent to the joint motors with
velocity feed-forward; the move succeeds once the joints have settled on the goal.
Expected failures (no IK solution, goal not reached) return FAILURE with the
reason in `feedback_message`.
"""
from __future__ import annotations

from typing import Callable, Union

import numpy as np
import py_trees
from py_trees.common import Status

from app.arm.arm import Arm
from app.spatial import Pose
from planners.trajectory import JointLimits, JointTrajectory, time_parametrise

PoseSource = Union[Pose, Callable[[], Pose]]


def arm_limits(arm: Arm) -> JointLimits:
    s = arm.spec
    return JointLimits(s.max_velocity, s.max_acceleration, s.max_jerk).scaled(s.speed_scale)


class FollowJointTrajectory(py_trees.behaviour.Behaviour):
    """Moves `arm` to the joint goal given by `goal()`, along a ruckig trajectory."""

    settle_timeout_s = 1.0  # after the trajectory ends, time allowed to settle on the goal

    def __init__(self, name: str, arm: Arm, goal: Callable[[], np.ndarray | None]):
        super().__init__(name)
        self.arm = arm
        self._goal = goal
        self.trajectory: JointTrajectory | None = None
        self.goal_q: np.ndarray | None = None
        self._t0 = 0.0

    def initialise(self) -> None:
        self.trajectory = None
        self.goal_q = self._goal()
        if self.goal_q is None:
            return
        start = self.arm.joint_positions()
        self.trajectory = time_parametrise([start, self.goal_q], arm_limits(self.arm))
        self._t0 = self.arm.world.sim_time

    def update(self) -> Status:
        if self.trajectory is None:
            return Status.FAILURE
        t = self.arm.world.sim_time - self._t0
        q, v, _ = self.trajectory.sample(t)
        self.arm.command(q, v)
        if t < self.trajectory.duration:
            return Status.RUNNING
        if self.arm.reached(self.goal_q):
            return Status.SUCCESS
        if t > self.trajectory.duration + self.settle_timeout_s:
            self.feedback_message = "joints did not settle on the goal"
            return Status.FAILURE
        return Status.RUNNING


class MoveArmToJoints(FollowJointTrajectory):
    def __init__(self, name: str, arm: Arm, joints):
        goal = np.asarray(joints, dtype=float)
        super().__init__(name, arm, lambda: goal)


class MoveArmToPose(FollowJointTrajectory):
    """Moves the flange of `arm` to `target` (a Pose, or a callable returning one)."""

    def __init__(self, name: str, arm: Arm, target: PoseSource):
        self._target = target
        super().__init__(name, arm, self._solve)

    def _solve(self) -> np.ndarray | None:
        pose = self._target() if callable(self._target) else self._target
        q = self.arm.solve_ik(pose)
        if q is None:
            self.feedback_message = f"no IK solution for flange at {np.round(pose.position, 3).tolist()}"
        return q
