"""pick_towel: both grippers poke-and-pinch the towel at its edge midpoints and lift it
(paper §III-C/D, §IV-C-c, Fig. 4 and 13).

Procedure: the head camera finds the two grasp points; both grippers poke and pinch
there (`app.behaviours.poke_pinch`: open in the pinch configuration, inclined by the
approach angle, straight down to `poke_depth_mm` below the detected surface plus
`vertical_error_mm`, the lateral compliance letting the fingers give; a slow Ab/Ad
close, squeeze, Holding); both arms lift together; the towel is held for a second.

Success, from simulator state: both grippers hold a towel layer (the pinch model's
`holding`: pad faces still pressing on it) with towel nodes at the pinch, the lowest
towel node at least 5 cm above the table after the hold, and no jam: the
gripper-table force never above TABLE_FORCE_LIMIT_N (the damage threshold) and the
palm never on the table.
"""
from functools import partial

import numpy as np
import py_trees
import pybullet as p

from app.behaviours import DetectTowel, WaitSim
from app.behaviours.pinch import pinch_point
from app.behaviours.poke_pinch import APPROACH_ANGLE_DEG, PRESS_M, lift_together, poke_and_pinch
from app.gripper.layer_pinch import PinchRule
from app.sim.contact_monitor import contact_force_n
from app.sim.towel import TowelConfig
from app.task_api import Condition, Task, Verdict
from app.task_api.towel_scene import CAMERA_NOISE, towel_pose_conditions, towel_scene_config

SIDES = ("left", "right")
HOLD_S = 1.0
TABLE_FORCE_LIMIT_N = 40.0       # gripper-table contact force that would damage pads or table
MIN_LIFT_M = 0.05
HELD_RADIUS_M = 0.03             # a towel node this close to the pinch point (33 mm node spacing)


class PickTowel(Task):
    name = "pick_towel"
    description = "Both grippers poke-and-pinch the towel's edge midpoints and lift it."
    conditions = (
        *towel_pose_conditions(),
        Condition("approach_angle_deg", APPROACH_ANGLE_DEG, 0.0, 60.0, "deg", doc="gripper tilt from vertical"),
        Condition("vertical_error_mm", 0.0, -60.0, 15.0, "mm", doc="extra press beyond the nominal target"),
        Condition("poke_depth_mm", 1000 * PRESS_M, 20.0, 30.0, "mm", doc="nominal target below the detected surface"),
        CAMERA_NOISE,
        Condition("lateral_compliance", True, doc="off: the lateral DOF is pinned by a limiter"),
        Condition("pad_friction_swap", True, doc="a pad pressed through the towel onto the table takes the "
                  "towel's friction (see app/gripper/layer_pinch.py); off: the pad's own"),
        Condition("towel_mass_kg", 0.06, 0.03, 5.0, "kg", doc="towel mass; its springs stiffen in proportion, "
                  "so it stretches as the default does"),
    )
    time_limit_s = 30.0

    def scene_config(self, c):
        default = TowelConfig()
        scale = c["towel_mass_kg"] / default.mass_kg
        towel = TowelConfig(mass_kg=c["towel_mass_kg"], spring_stiffness=default.spring_stiffness * scale,
                            spring_damping=default.spring_damping * scale)
        rule = PinchRule(pad_friction_through_towel=c["pad_friction_swap"])
        return towel_scene_config(c, towel, pinch_rule=rule)

    def setup(self, ctx):
        scene, cid = ctx.scene, ctx.world.cid
        for side in SIDES:
            gripper = scene.grippers[side]
            if not ctx.conditions["lateral_compliance"]:
                gripper.lock_lateral(True)
            links = set(gripper.link_ids.values()) | {gripper.palm_link}
            ctx.record(f"table_force_{side}_n", partial(contact_force_n, cid, gripper.body, links, scene.table))
        palms = [(g.body, g.palm_link) for g in scene.grippers.values()]
        ctx.record("palm_on_table", lambda: any(bool(p.getContactPoints(body, scene.table, palm, -1,
                                                                        physicsClientId=cid)) for body, palm in palms))

    def build_tree(self, ctx):
        scene, c = ctx.scene, ctx.conditions
        board = py_trees.blackboard.Client(name="pick_towel")
        board.register_key("towel_detection", access=py_trees.common.Access.READ)

        def grasp(side):
            return board.towel_detection.grasp(side)

        press_m = (c["poke_depth_mm"] + c["vertical_error_mm"]) / 1000
        return py_trees.composites.Sequence("pick towel", memory=True, children=[
            DetectTowel("detect towel", scene, debug_dir=ctx.debug_dir),
            poke_and_pinch(scene, SIDES, grasp, c["approach_angle_deg"], lambda side: press_m),
            lift_together(scene),
            WaitSim("hold up", scene.world, HOLD_S),
        ])

    def judge(self, ctx):
        scene = ctx.scene
        nodes = scene.towel.node_positions()
        lift = float(nodes[:, 2].min() - scene.table_top_z)
        metrics = {"lowest_node_height_m": lift}
        held = {}
        grasp = scene.towel_grasp
        for side in SIDES:
            near = np.linalg.norm(nodes - pinch_point(scene.grippers[side]), axis=1) < HELD_RADIUS_M
            held[side] = bool(near.any()) and grasp.holding(side)
            pinch = grasp.pinches[side]
            metrics[f"attached_nodes_{side}"] = len(grasp.held_nodes[side])
            metrics[f"friction_limit_{side}_n"] = grasp.friction_limit_n(side)
            metrics[f"layer_{side}_mm"] = 1000 * pinch.thickness_m if pinch else 0.0
            metrics[f"slipped_{side}_mm"] = 1000 * pinch.slipped_m if pinch else 0.0
            metrics[f"peak_table_force_{side}_n"] = max(ctx.signals[f"table_force_{side}_n"].max(), 0.0)
        metrics["peak_table_force_n"] = max(metrics[f"peak_table_force_{side}_n"] for side in SIDES)
        palm_on_table = ctx.signals["palm_on_table"].max() > 0
        metrics["palm_touched_table"] = bool(palm_on_table)
        no_jam = metrics["peak_table_force_n"] <= TABLE_FORCE_LIMIT_N and not palm_on_table
        return Verdict(all(held.values()) and lift >= MIN_LIFT_M and no_jam, metrics)
