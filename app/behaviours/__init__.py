"""Behaviour-tree leaves that tasks are built from (py_trees behaviours)."""
from app.behaviours.arm_motion import FollowJointTrajectory, MoveArmToJoints, MoveArmToPose

__all__ = ["FollowJointTrajectory", "MoveArmToJoints", "MoveArmToPose"]
