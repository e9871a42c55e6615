"""Behaviours that move arms by planned, collision-free, jerk-limited motion.

Each move is planned when the behaviour starts (not when the tree is built), from
where the robot really is, against the planning scene synced from the simulation
(other arm, both grippers' fingers, table, torso, props). Joint-space goals go
through OMPL and ruckig, rest to rest at every waypoint; straight-line moves go
through per-waypoint IK and one path-timed profile. The trajectory is sampled at the
control rate and sent to the joint motors with velocity feed-forward; the move
succeeds once the joints have settled on the goal. Expected failures (no IK, goal in
collision, no path within the budget, joints not settling) return FAILURE with the
reason in `feedback_message`; planning never runs past its time budget.
"""
from __future__ import annotations

import itertools
from typing import Callable, Union

import numpy as np
import py_trees
from py_trees.common import Status

from app.arm.arm import Arm
from app.spatial import Pose
from planners.cartesian import first_collision, line_joint_path, line_steps
from planners.ompl_planner import PlannerSettings, plan_joint_path
from planners.planning_scene import planning_scene
from planners.trajectory import JointLimits, time_parametrise, time_parametrise_path

PoseSource = Union[Pose, Callable[[], Pose]]
Goal = Union[Pose, np.ndarray, Callable[[], Union[Pose, np.ndarray]]]


def arm_limits(arms: list[Arm]) -> JointLimits:
    parts = [JointLimits(a.spec.max_velocity, a.spec.max_acceleration, a.spec.max_jerk).scaled(a.spec.speed_scale)
             for a in arms]
    return JointLimits(*(tuple(v for part in parts for v in getattr(part, f)) for f in ("velocity", "acceleration",
                                                                                         "jerk")))


class ArmMotion(py_trees.behaviour.Behaviour):
    """Plans in `initialise` (subclasses' `plan()`), then tracks the trajectory."""

    settle_timeout_s = 1.0  # after the trajectory ends, time allowed to settle on the goal
    plans = True            # sync the planning scene before `plan()`

    def __init__(self, name: str, scene, sides: list[str], settings: PlannerSettings = PlannerSettings(),
                 speed_scale: float | None = None):
        super().__init__(name)
        self.scene, self.sides, self.settings = scene, sides, settings
        self.speed_scale = speed_scale  # fraction of the datasheet limits; None: the arm's own
        self.arms = [scene.arms[s] for s in sides]
        self.trajectory = None
        self.goal_q: np.ndarray | None = None
        self.tracking_error_rad = 0.0  # largest |commanded - actual| joint error so far
        self._t0 = 0.0
        self._q_prev: np.ndarray | None = None

    def plan(self):
        """Return a trajectory over the concatenated joints of `self.arms`, or a reason (str)."""
        raise NotImplementedError

    def initialise(self) -> None:
        self.feedback_message = ""
        self.tracking_error_rad = 0.0
        if self.plans:
            planning_scene(self.scene).sync()
        planned = self.plan()
        if isinstance(planned, str):
            self.trajectory, self.feedback_message = None, planned
            return
        self.trajectory = planned
        self.goal_q = planned.waypoints[-1]
        self._t0 = self.scene.world.sim_time
        self._q_prev = None

    def current(self) -> np.ndarray:
        return np.concatenate([a.joint_positions() for a in self.arms])

    def update(self) -> Status:
        if self.trajectory is None:
            return Status.FAILURE
        t = self.scene.world.sim_time - self._t0
        q, v, _ = self.trajectory.sample(t)
        # How far the joints are from what they were told to hold last tick.
        held = np.concatenate([a.target for a in self.arms])
        now = self.current()
        self.tracking_error_rad = max(self.tracking_error_rad, float(np.max(np.abs(held - now))))
        mean_velocity = None if self._q_prev is None else (now - self._q_prev) / self.scene.world.config.control_dt
        self._q_prev = now
        for i, arm in enumerate(self.arms):
            arm.command(q[6 * i:6 * i + 6], v[6 * i:6 * i + 6])
        if t < self.trajectory.duration:
            return Status.RUNNING
        if mean_velocity is not None and all(
                arm.reached(self.goal_q[6 * i:6 * i + 6], velocity=mean_velocity[6 * i:6 * i + 6])
                for i, arm in enumerate(self.arms)):
            return Status.SUCCESS
        if t > self.trajectory.duration + self.settle_timeout_s:
            self.feedback_message = "joints did not settle on the goal"
            return Status.FAILURE
        return Status.RUNNING

    # --- shared planning steps ---------------------------------------------------------
    def _joint_goal(self, arm: Arm, goal, frame: str, q_near) -> np.ndarray | str:
        """A collision-free joint goal for one arm, nearest its start; or a reason."""
        found = self._joint_goals([arm], [goal], frame, [q_near])
        return found if isinstance(found, str) else found[0]

    def _joint_goals(self, arms: list[Arm], goals: list, frame: str, q_nears: list) -> list[np.ndarray] | str:
        """Joint goals for `arms`, nearest their starts, collision-free together (each
        arm at its goal, not where the other one is now); or a reason."""
        options, places = [], []
        for arm, goal, q_near in zip(arms, goals, q_nears):
            goal = goal() if callable(goal) else goal
            if not isinstance(goal, Pose):
                options.append([np.asarray(goal, dtype=float)])
                places.append(f"'{arm.name}' at its joint goal")
                continue
            places.append(f"'{arm.name}' at {np.round(goal.position, 3).tolist()}")
            flange = arm.tcp_to_flange(goal) if frame == "tcp" else goal
            candidates = arm.kinematics.candidates(flange, q_near)
            if not candidates:
                return f"no IK solution for the {frame} of '{arm.name}' at {np.round(goal.position, 3).tolist()}"
            options.append(candidates)
        world = planning_scene(self.scene).world
        for combination in itertools.product(*options):
            if world.is_valid({arm.name: q for arm, q in zip(arms, combination)}):
                return list(combination)
        return f"every IK solution for {' and '.join(places)} is in collision"

    def _limits(self) -> JointLimits:
        limits = arm_limits(self.arms)
        if self.speed_scale is not None:
            limits = limits.scaled(self.speed_scale / self.arms[0].spec.speed_scale)
        return limits

    def _plan_to(self, goals: list[np.ndarray]):
        ps = planning_scene(self.scene)
        start = self.current()
        goal = np.concatenate(goals)
        lower = np.concatenate([a.lower for a in self.arms])
        upper = np.concatenate([a.upper for a in self.arms])
        result = plan_joint_path(ps.world, self.sides, start, goal, lower, upper, self.settings, checker=ps.fast)
        self.last_plan = result
        if not result.ok:
            return result.message
        return time_parametrise(result.path, self._limits())


class FollowTrajectory(ArmMotion):
    """Plays a trajectory computed beforehand (over the joints of `sides`, in order):
    no planning when it starts. The caller answers for the trajectory being clear."""

    plans = False

    def __init__(self, name: str, scene, sides: list[str], trajectory):
        super().__init__(name, scene, sides)
        self._trajectory = trajectory

    def plan(self):
        return self._trajectory


class MoveArmToJoints(ArmMotion):
    def __init__(self, name: str, scene, side: str, joints, settings: PlannerSettings = PlannerSettings()):
        super().__init__(name, scene, [side], settings)
        self._joints = joints

    def plan(self):
        goal = self._joint_goal(self.arms[0], self._joints, "flange", self.current())
        return goal if isinstance(goal, str) else self._plan_to([goal])


class MoveArmToPose(ArmMotion):
    """Moves one arm's flange (frame='flange') or tool centre point (frame='tcp') to
    `target` (a Pose, or a callable returning one when the move starts). `speed_scale`:
    fraction of the arm's datasheet limits (default: the arm's own)."""

    def __init__(self, name: str, scene, side: str, target: PoseSource, frame: str = "flange",
                 settings: PlannerSettings = PlannerSettings(), speed_scale: float | None = None):
        super().__init__(name, scene, [side], settings, speed_scale)
        self._target, self.frame = target, frame

    def plan(self):
        goal = self._joint_goal(self.arms[0], self._target, self.frame, self.current())
        return goal if isinstance(goal, str) else self._plan_to([goal])


class MoveBothArms(ArmMotion):
    """Moves both arms at once, planned together over 12 joints and timed together
    (they start and arrive at the same moment). `goals`: side -> Pose or joints."""

    def __init__(self, name: str, scene, goals: dict[str, Goal], frame: str = "tcp",
                 settings: PlannerSettings = PlannerSettings(), speed_scale: float | None = None):
        super().__init__(name, scene, list(goals), settings, speed_scale)
        self._goals, self.frame = goals, frame

    def plan(self):
        start = self.current()
        goals = self._joint_goals(self.arms, list(self._goals.values()), self.frame,
                                  [start[6 * i:6 * i + 6] for i in range(len(self.arms))])
        return goals if isinstance(goals, str) else self._plan_to(goals)


class MoveLinear(ArmMotion):
    """Moves one arm's flange in a straight line by `offset` (m, world frame; or a
    callable returning it when the move starts), keeping its orientation. An (K, 3)
    offset is a polyline through K waypoints (each offset from the start), timed as
    one motion: an arc without stops at its corners.
    `may_touch`: obstacles its gripper may touch on the way (a poke into the table).
    `speed_scale`: fraction of the arm's datasheet limits (default: the arm's own)."""

    def __init__(self, name: str, scene, side: str, offset, may_touch: tuple[str, ...] = (),
                 step_m: float = 0.005, speed_scale: float | None = None,
                 settings: PlannerSettings = PlannerSettings()):
        super().__init__(name, scene, [side], settings, speed_scale)
        self._offsets = {side: offset}
        self.may_touch, self.step_m = may_touch, step_m

    def plan(self):
        ps = planning_scene(self.scene)
        allowed = frozenset().union(*(ps.gripper_touching(side, o) for side in self.sides for o in self.may_touch))
        poses = {}
        for arm in self.arms:
            offset = self._offsets[arm.name]
            offsets = np.atleast_2d(np.asarray(offset() if callable(offset) else offset, dtype=float))
            start = arm.flange_pose()
            poses[arm.name] = [start] + [Pose(tuple(np.add(start.position, o)), start.orientation) for o in offsets]
        segments = len(poses[self.sides[0]]) - 1
        if any(len(poses[s]) - 1 != segments for s in self.sides):
            return "the arms' polylines have different numbers of waypoints"
        paths = []
        for arm in self.arms:
            q, pieces = arm.joint_positions(), []
            for k in range(segments):
                steps = max(line_steps(poses[s][k], poses[s][k + 1], self.step_m) for s in self.sides)
                piece, reason = line_joint_path(arm.kinematics, q, poses[arm.name][k], poses[arm.name][k + 1], steps)
                if piece is None:
                    return f"straight move of '{arm.name}' refused: {reason}"
                pieces.append(piece if k == 0 else piece[1:])
                q = piece[-1]
            paths.append(np.vstack(pieces))
        blocked = first_collision(ps.world, self.sides, paths, allowed)
        if blocked:
            return f"straight move of {' and '.join(self.sides)} refused: {blocked}"
        return time_parametrise_path(np.hstack(paths), self._limits())


class MoveBothLinear(MoveLinear):
    """Both arms in straight lines at once, checked together at every waypoint and
    timed as one motion (a dual-arm lift of something they both hold).
    `offsets`: side -> offset (or callable)."""

    def __init__(self, name: str, scene, offsets: dict, may_touch: tuple[str, ...] = (),
                 step_m: float = 0.005, speed_scale: float | None = None,
                 settings: PlannerSettings = PlannerSettings()):
        ArmMotion.__init__(self, name, scene, list(offsets), settings, speed_scale)
        self._offsets = dict(offsets)
        self.may_touch, self.step_m = may_touch, step_m


def move_linear(label: str, scene, sides, offset_of, **kwargs) -> MoveLinear:
    """`offset_of(side)` (called when the motion starts) for each of `sides`: one arm's
    MoveLinear, or both arms' MoveBothLinear (checked and timed together)."""
    if len(sides) == 1:
        return MoveLinear(label, scene, sides[0], lambda: offset_of(sides[0]), **kwargs)
    return MoveBothLinear(label, scene, {s: (lambda s=s: offset_of(s)) for s in sides}, **kwargs)
