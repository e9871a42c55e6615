"""Behaviour-tree leaves that tasks are built from (py_trees behaviours)."""
from app.behaviours.arm_motion import FollowJointTrajectory, MoveArmToJoints, MoveArmToPose
from app.behaviours.gripper_commands import CloseGripper, OpenGripper, SetGripperMode

__all__ = ["CloseGripper", "FollowJointTrajectory", "MoveArmToJoints", "MoveArmToPose", "OpenGripper",
           "SetGripperMode"]
