"""Behaviour-tree leaves that tasks are built from (py_trees behaviours)."""
from app.behaviours.arm_motion import (ArmMotion, FollowTrajectory, MoveArmToJoints, MoveArmToPose, MoveBothArms, MoveBothLinear,
                                       MoveLinear)
from app.behaviours.gripper_commands import CloseGripper, OpenGripper, RampAbAd, SetGripperMode
from app.behaviours.perception import DetectTowel, WaitSim
from app.behaviours.pick_place import RIGID_GRASP, PickObject, PlaceObject

__all__ = ["ArmMotion", "CloseGripper", "DetectTowel", "FollowTrajectory", "MoveArmToJoints", "MoveArmToPose", "MoveBothArms",
           "MoveBothLinear", "MoveLinear", "OpenGripper", "PickObject", "PlaceObject", "RIGID_GRASP", "RampAbAd", "SetGripperMode",
           "WaitSim"]
