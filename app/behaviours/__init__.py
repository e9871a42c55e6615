"""Behaviour-tree leaves that tasks are built from (py_trees behaviours)."""
from app.behaviours.arm_motion import ArmMotion, MoveArmToJoints, MoveArmToPose, MoveBothArms, MoveLinear
from app.behaviours.gripper_commands import CloseGripper, OpenGripper, SetGripperMode

__all__ = ["ArmMotion", "CloseGripper", "MoveArmToJoints", "MoveArmToPose", "MoveBothArms", "MoveLinear",
           "OpenGripper", "SetGripperMode"]
