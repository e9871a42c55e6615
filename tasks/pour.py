"""pour: the right gripper picks a cup of "liquid" (small spheres) off the table,
carries it over a target container and empties it by the lateral swing of its
fingers alone; the arm holds still during the pour (paper §IV-B, Fig. 10).

Geometry. The lateral DOF turns both fingers about one line through their roots,
parallel to the closing direction, so a cup pinched between the fingers turns
with them about a horizontal line: the swing tilts the cup. The swing spans
+/-35 deg; an upright cup tilted 35 deg keeps most of its contents, so before the
grasp the arm rolls the palm by the lower end of the range and the fingers swing
against it to hang straight down. The pour then sweeps the whole range, 70 deg of
tilt, with every arm joint held. Even 70 deg empties only a wide, flared cup: a
tall cylinder keeps ~40% below its lip at 70 deg (fluid estimate), so the cup is
a 9 cm-wide, 4.9 cm-deep flared one. The cup is held on its flared wall by the
distal pads, set parallel to the wall.

`lateral_compliance` off pins the lateral DOF at 0 (the rigid limiter): there is
nothing to roll against and nothing to swing, as for a rigid gripper that must
tilt the cup with its wrist; the pour then tips nothing.

Success, from simulator state: at least 80% of the spheres inside the target and
below its rim after the pour, the cup still in the gripper, and no arm joint moved
more than 0.5 deg from the start of the pour to the end of the judging wait.
"""
import math

import numpy as np
import py_trees
import pybullet as p

from app.behaviours import MoveArmToPose, MoveLinear, SetGripperMode, WaitSim
from app.behaviours.in_hand import Do, StillnessWatch, SwingLateral
from app.gripper.modes import AbAd
from app.gripper.params import FINGERS
from app.scene import FLANGE_DOWN
from app.sim.vessels import ContainerSpec, CupSpec, LiquidSpec, body_positions, cup_tilt_deg, fill_cup, inside_container
from app.spatial import Pose, quat_to_matrix, rpy_to_quat
from app.task_api import Condition, Task, Verdict

SIDE = "right"
CUP_XY = (0.42, -0.12)
TARGET_XY = (0.42, -0.40)
CUP = CupSpec(inner_bottom_radius_m=0.024, inner_rim_radius_m=0.040, inner_depth_m=0.045)
TARGET = ContainerSpec()
LATERAL_RANGE_DEG = 35.0      # the joint's stops
PRESS_DEG = 5.0               # commands reach this far past a stop, so the load cannot lift the finger off it
POUR_HEIGHT_M = 0.30          # lateral axis above the target's bottom during the pour
# The distal pads lie on the cup's flared wall: the distal link leans inwards by the
# flare; the root opens to ROOT_GRASP_DEG, which sets how far below the finger roots
# the rim sits (see `rim_below_axis`). The grasp command asks for more closing than
# that, and the shortfall is the squeeze.
ROOT_GRASP_DEG = -18.0
SQUEEZE_ROOT_DEG, SQUEEZE_TIP_DEG = 60.0, 50.0
# Open around the rim: the root as far open as it goes with the lateral pair at the
# end of its range (both small bellows then push it closed: about -23 deg), the tip
# only half bent, so the fingertips pass ~8 mm outside the rim.
ROOT_OPEN_DEG, TIP_OPEN_DEG = -30.0, 15.0
LIFT_M = 0.10
SETTLE_S, DRAIN_S = 0.6, 2.5
MAX_ARM_MOTION_DEG = 0.5
MIN_FRACTION = 0.8


def rim_below_axis(geometry, cup: CupSpec, root_rad: float) -> float:
    """Depth of the cup's rim below the fingers' root line when the distal pads lie
    flat on the outer wall with the root flexed `root_rad` (the distal link then
    leans inwards by the flare). Fingers hanging straight down, in their closing plane."""
    g, flare = geometry, cup.flare_rad
    r_pip = g.finger_root_x_m - g.proximal_length_m * math.sin(root_rad)
    z_pip = g.axis_offset_m + g.proximal_length_m * math.cos(root_rad)
    face = g.link_depth_m / 2 + g.pad_thickness_m   # distal axis to pad surface
    # Pad surface and outer wall are parallel lines; make them the same line.
    rim = cup.outer_radius_at(cup.height_m)
    return ((r_pip - rim) * math.cos(flare) - face + z_pip * math.sin(flare)) / math.sin(flare)


class Pour(Task):
    name = "pour"
    description = "Pick a cup of spheres and empty it into a target by finger swing alone, arm still."
    conditions = (
        Condition("lateral_compliance", True, doc="off: the lateral DOF is pinned by a limiter"),
        Condition("particles", 36, 1, 60, doc="spheres of 'liquid' in the cup (6 mm radius)"),
        Condition("pour_time_s", 3.0, 0.5, 10.0, "s", doc="duration of the lateral sweep"),
        Condition("cup_x_offset_m", 0.0, -0.005, 0.005, "m", randomise=True, doc="cup placement error, world x"),
        Condition("cup_y_offset_m", 0.0, -0.005, 0.005, "m", randomise=True, doc="cup placement error, world y"),
    )
    time_limit_s = 30.0

    def setup(self, ctx):
        scene, cid = ctx.scene, ctx.world.cid
        c = ctx.conditions
        top = scene.table_top_z
        self.cup = scene.add_prop("cup", CUP, (CUP_XY[0] + c["cup_x_offset_m"], CUP_XY[1] + c["cup_y_offset_m"], top))
        self.target = scene.add_prop("target", TARGET, (TARGET_XY[0], TARGET_XY[1], top))
        self.liquid = fill_cup(cid, self.cup, LiquidSpec(count=int(c["particles"])))
        for i, body in enumerate(self.liquid):  # the planner ignores the drops, as it does the towel
            scene.adopt_prop(f"liquid_{i}", body, planned=False)
        gripper = scene.grippers[SIDE]
        free = bool(c["lateral_compliance"])
        gripper.lock_lateral(not free)
        # The swing available: the whole range, or none when the limiter pins it.
        self.swing = (-LATERAL_RANGE_DEG, LATERAL_RANGE_DEG) if free else (0.0, 0.0)
        self.watch = StillnessWatch(ctx, scene.arms[SIDE])

    def _palm_pose(self, lateral_axis_point) -> Pose:
        """Palm (= flange) pose putting the finger-root line at a world point, rolled
        so that the fingers at the swing's start hang straight down."""
        roll = math.radians(self.swing[0])
        orientation = p.multiplyTransforms((0, 0, 0), FLANGE_DOWN, (0, 0, 0), rpy_to_quat(roll, 0, 0))[1]
        root = np.array([0, 0, self.scene.grippers[SIDE].params.geometry.palm_size_m[2]])
        position = np.asarray(lateral_axis_point) - quat_to_matrix(orientation) @ root
        return Pose(tuple(position), orientation)

    def _start_watching(self, ctx):
        """From the pour on: the arm's stillness and the cup's tilt, as signals."""
        self.watch.start()
        ctx.record("cup_tilt_deg", lambda: cup_tilt_deg(ctx.world.cid, self.cup))

    def build_tree(self, ctx):
        scene = self.scene = ctx.scene
        gripper = scene.grippers[SIDE]
        geometry = gripper.params.geometry
        top = scene.table_top_z
        flare = math.degrees(CUP.flare_rad)
        start, end = self.swing
        if end > start:
            start, end = start - PRESS_DEG, end + PRESS_DEG
        grasp = AbAd(ROOT_GRASP_DEG + SQUEEZE_ROOT_DEG, start, flare - ROOT_GRASP_DEG + SQUEEZE_TIP_DEG)
        pre_grasp = AbAd(ROOT_OPEN_DEG, self.swing[0], TIP_OPEN_DEG)  # no press: it would close the root
        axis_at_grasp = (CUP_XY[0], CUP_XY[1], top + CUP.height_m + rim_below_axis(geometry, CUP, math.radians(ROOT_GRASP_DEG)))
        above = np.add(axis_at_grasp, (0, 0, 0.08))
        # Over the target: the lip, where the liquid leaves, sits roughly 5 cm beyond
        # the root line in the swing direction (world -y) over most of the pour.
        over_target = (TARGET_XY[0], TARGET_XY[1] + 0.05, top + POUR_HEIGHT_M)
        return py_trees.composites.Sequence("pour", memory=True, children=[
            WaitSim("liquid settles", scene.world, SETTLE_S),
            SetGripperMode("open around the rim", gripper, pre_grasp),
            MoveArmToPose("above the cup", scene, SIDE, self._palm_pose(above)),
            MoveLinear("down around the cup", scene, SIDE, (0, 0, -0.08), may_touch=("cup",), speed_scale=0.1),
            SetGripperMode("grasp the cup", gripper, grasp),
            WaitSim("squeeze", scene.world, 0.5),
            MoveLinear("lift", scene, SIDE, (0, 0, LIFT_M), speed_scale=0.05),
            MoveArmToPose("over the target", scene, SIDE, self._palm_pose(over_target)),
            WaitSim("liquid calms", scene.world, 0.5),
            Do("arm still from here", lambda: self._start_watching(ctx)),
            SwingLateral("swing the fingers", gripper, grasp, {f: (start, end) for f in FINGERS},
                         ctx.conditions["pour_time_s"]),
            WaitSim("liquid lands", scene.world, DRAIN_S),
        ])

    def judge(self, ctx):
        cid = ctx.world.cid
        positions = body_positions(cid, self.liquid)
        inside = inside_container(TARGET, self.target.pose().position, positions)
        fraction = float(inside.mean())
        held = ctx.scene.grippers[SIDE].holds(self.cup) and self.cup.lowest_point_z() > ctx.scene.table_top_z + 0.05
        motion = self.watch.max_motion_deg
        tilt = ctx.signals.get("cup_tilt_deg")
        metrics = {"fraction_poured": fraction, "max_arm_joint_motion_deg": motion,
                   "tilt_reached_deg": max(tilt.max(), 0.0) if tilt is not None else 0.0, "cup_held": bool(held),
                   "spilled_fraction": float(np.mean(~inside & (positions[:, 2] < ctx.scene.table_top_z + 0.02)))}
        success = fraction >= MIN_FRACTION and held and motion < MAX_ARM_MOTION_DEG
        return Verdict(success, metrics)
