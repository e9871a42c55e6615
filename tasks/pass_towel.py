"""pass_towel: the towel passed from one gripper to the other by in-hand manipulation
(paper abstract and §IV-C-a: "without moving the manipulator arms").

Procedure: the camera finds the towel; both grippers poke and pinch its edge midpoints
and lift it, as in `pick_towel` (`app.behaviours.poke_pinch`; Fig. 11 a), and the left
lets go, so that the towel hangs from the right gripper (the giver) by one edge. Both
arms move (one OMPL plan over 12 joints, slowly: the towel swings on its pinch) to the
hand-over: the giver pointing forward (+x), pads facing along y, so the towel hangs
from its fingertips in the x-z plane and its lateral DOF swings the pinch upwards; the
receiver pointing down, open in the pinch configuration, its gap `handover_gap_mm`
beyond the giver's fingertips and `receiver_rise_mm` above them, where the hanging
cloth does not reach. Then, with both arms held still, the giver's fingers swing
`swing_deg` (same direction on both fingers) and lift the edge into the receiver's
gap; the receiver pinches (slow Ab/Ad close, squeeze, Holding); the giver opens.
Without the swing (`swing_deg=0`, or `lateral_compliance=off`: a limiter pins the
lateral DOF from the hand-over on) the receiver closes on nothing and the towel falls
when the giver opens. `in_hand=off` is the baseline a conventional gripper needs: the
giver's arm lifts the edge the same way instead of its fingers.

Success, from simulator state (robosuite TwoArmHandover's rule on our pinch): the
receiver holds a towel layer (the pinch model's `holding`), the giver holds nothing,
the towel's lowest node >= MIN_HEIGHT_M above the table, and (in-hand) no arm joint
moved more than MAX_ARM_MOTION_DEG from the hand-over pose until the end.
"""
import math

import numpy as np
import py_trees

from app.behaviours import DetectTowel, MoveBothArms, MoveLinear, SetGripperMode, WaitSim
from app.behaviours.in_hand import Do, StillnessWatch, SwingLateral
from app.behaviours.pinch import PINCH_OPEN, PINCH_SQUEEZE
from app.behaviours.poke_pinch import APPROACH_ANGLE_DEG, PRESS_M, close_pinch, lift_together, poke_and_pinch
from app.gripper.modes import AbAd
from app.spatial import Pose, matrix_to_quat
from app.task_api import Condition, Task, Verdict
from app.task_api.towel_scene import CAMERA_NOISE, towel_pose_conditions, towel_scene_config

GIVER, RECEIVER = "right", "left"
SIDES = (GIVER, RECEIVER)
HANDOVER_PINCH = np.array([0.42, -0.03, 1.20])   # the giver's pinch point: the towel hangs ~0.3 m below it
PINCH_REACH_M = 0.012                            # tool centre -> the fingertips' pinch point, along the approach
FINGER_REACH_M = 0.104                           # lateral axis -> pinch point (roll_ball measured 43 mm at 25 deg)
SWING_S = 1.5
HANDOVER_SPEED = 0.15     # fraction of the arm's limits: the hanging towel must not fling off the pinch
MIN_HEIGHT_M = 0.10
MAX_ARM_MOTION_DEG = 0.5


def gripper_pose(pinch_point, closing, approach) -> Pose:
    """Tool-centre pose whose fingertips meet at `pinch_point`: x_G along `closing`,
    z_G along `approach`."""
    x, z = np.asarray(closing, float), np.asarray(approach, float)
    x, z = x / np.linalg.norm(x), z / np.linalg.norm(z)
    y = np.cross(z, x)
    return Pose(tuple(np.asarray(pinch_point) - PINCH_REACH_M * z), matrix_to_quat(np.column_stack([x, y, z])))


class PassTowel(Task):
    name = "pass_towel"
    description = "The right gripper hands the hanging towel to the left by swinging its fingers, arms still."
    conditions = (
        *towel_pose_conditions(),
        Condition("in_hand", True, doc="off: the giver's arm lifts the edge into the receiver instead of its fingers"),
        Condition("lateral_compliance", True, doc="off: a limiter pins the lateral DOF from the hand-over on "
                  "(the pick before it needs the compliance, see pick_towel)"),
        Condition("swing_deg", 32.0, 0.0, 35.0, "deg", doc="the giver's lateral swing (the limits are +/-35)"),
        Condition("handover_gap_mm", 10.0, 0.0, 80.0, "mm", doc="the receiver's gap beyond the giver's fingertips, along x"),
        Condition("receiver_rise_mm", 40.0, 0.0, 100.0, "mm", doc="the receiver's gap above the giver's pinch"),
        CAMERA_NOISE,
        Condition("receiver_lets_go", False, doc="finally the receiver opens too: its pinch ends and the towel drops"),
    )
    time_limit_s = 45.0

    def scene_config(self, c):
        return towel_scene_config(c)

    def setup(self, ctx):
        scene = ctx.scene
        self.watches = {side: StillnessWatch(ctx, scene.arms[side], f"{side}_arm_motion_deg")
                        for side in (GIVER, RECEIVER)}
        self.pass_started_s = self.pass_ended_s = None

    def build_tree(self, ctx):
        scene, c = ctx.scene, ctx.conditions
        board = py_trees.blackboard.Client(name="pass_towel")
        board.register_key("towel_detection", access=py_trees.common.Access.READ)
        giver, receiver = scene.grippers[GIVER], scene.grippers[RECEIVER]

        # The giver points forward (+x), pads facing along y: the towel hangs from the
        # pinch in the x-z plane and its y_G is world +z, so a positive lateral swing
        # lifts the pinch by ~ finger length x sin(swing). The receiver points down just
        # beyond the giver's fingertips, its gap `receiver_rise_mm` above the pinch.
        gap = HANDOVER_PINCH + np.array([c["handover_gap_mm"], 0.0, c["receiver_rise_mm"]]) / 1000
        poses = {GIVER: gripper_pose(HANDOVER_PINCH, (0, 1, 0), (1, 0, 0)),
                 RECEIVER: gripper_pose(gap, (0, 1, 0), (0, 0, -1))}
        swing = c["swing_deg"]
        # Where the swing takes the pinch point: up, and back a little along the fingers.
        theta = math.radians(swing)
        carried = (-FINGER_REACH_M * (1 - math.cos(theta)), 0.0, FINGER_REACH_M * math.sin(theta))

        def start_pass():
            self.pass_started_s = scene.world.sim_time
            if not c["lateral_compliance"]:
                for gripper in scene.grippers.values():
                    gripper.lock_lateral(True)
            for watch in self.watches.values():
                watch.start()

        if c["in_hand"]:
            move_edge = SwingLateral("swing the edge over", giver, PINCH_SQUEEZE, {"a": (0.0, swing), "b": (0.0, swing)},
                                     SWING_S)
            swung = AbAd(PINCH_SQUEEZE.root_flexion_deg, swing, PINCH_SQUEEZE.tip_deg)
            release = AbAd(PINCH_OPEN.root_flexion_deg, swing, PINCH_OPEN.tip_deg)
        else:
            move_edge = MoveLinear("carry the edge over", scene, GIVER, carried, speed_scale=0.05)
            swung, release = PINCH_SQUEEZE, PINCH_OPEN
        steps = [
            DetectTowel("detect towel", scene, debug_dir=ctx.debug_dir),
            poke_and_pinch(scene, SIDES, lambda side: board.towel_detection.grasp(side), APPROACH_ANGLE_DEG,
                           lambda side: PRESS_M),
            lift_together(scene, SIDES),
            SetGripperMode("receiver lets go", receiver, PINCH_OPEN),
            WaitSim("towel hangs from the giver", scene.world, 1.0),
            MoveBothArms("to the hand-over", scene, poses, frame="tcp", speed_scale=HANDOVER_SPEED),
            WaitSim("towel stops swinging", scene.world, 1.0),
            Do("arms still from here", start_pass),
            move_edge,
            *close_pinch(scene, (RECEIVER,), prefix="receiver "),
            SetGripperMode("giver holds still", giver, swung),
            SetGripperMode("giver opens", giver, release),
            WaitSim("towel hangs from the receiver", scene.world, 1.0),
            Do("pass done", lambda: setattr(self, "pass_ended_s", scene.world.sim_time)),
        ]
        if c["receiver_lets_go"]:
            steps += [SetGripperMode("receiver opens again", receiver, PINCH_OPEN),
                      WaitSim("towel falls", scene.world, 1.0)]
        return py_trees.composites.Sequence("pass towel", memory=True, children=steps)

    def judge(self, ctx):
        scene, c = ctx.scene, ctx.conditions
        grasp = scene.towel_grasp
        height = scene.towel.lowest_node_height(scene.table_top_z)
        receiver_holds, giver_holds = grasp.holding(RECEIVER), grasp.holding(GIVER)
        motion = max(w.max_motion_deg for w in self.watches.values())
        metrics = {"lowest_node_height_m": height, "receiver_holds": bool(receiver_holds),
                   "giver_holds": bool(giver_holds), "transferred_nodes": len(grasp.held_nodes[RECEIVER]),
                   "receiver_friction_limit_n": grasp.friction_limit_n(RECEIVER),
                   # the receiver's own pick pinch was let go before the pass: count from its start
                   "receiver_releases": int(sum(1 for t, name, what, _ in grasp.events
                                                  if name == RECEIVER and what == "released"
                                                  and self.pass_started_s is not None and t >= self.pass_started_s))}
        if c["in_hand"]:
            metrics["max_arm_joint_motion_deg"] = motion
        if self.pass_started_s is not None and self.pass_ended_s is not None:
            metrics["pass_duration_s"] = self.pass_ended_s - self.pass_started_s
        still = not c["in_hand"] or motion < MAX_ARM_MOTION_DEG
        return Verdict(receiver_holds and not giver_holds and height >= MIN_HEIGHT_M and still, metrics)
