"""Behaviour-tree leaves that tasks are built from (py_trees behaviours)."""
from app.behaviours.arm_motion import (ArmMotion, FollowTrajectory, MoveArmToJoints, MoveArmToPose, MoveBothArms, MoveBothLinear,
                                       MoveLinear)
from app.behaviours.gripper_commands import CloseGripper, OpenGripper, RampAbAd, SetGripperMode
from app.behaviours.perception import DetectTowel, WaitSim

__all__ = ["ArmMotion", "CloseGripper", "DetectTowel", "FollowTrajectory", "MoveArmToJoints", "MoveArmToPose", "MoveBothArms",
           "MoveBothLinear", "MoveLinear", "OpenGripper", "RampAbAd", "SetGripperMode", "WaitSim"]
