"""fold_towel: the paper's Fig. 11 pipeline (§IV-C-a) with two grippers.

Procedure: the head camera finds the towel; both grippers poke-and-pinch its edge
nearest the robot (`app.behaviours.poke_pinch`), carry it in an arc over the far
edge and lay it there (`app.behaviours.fold`), open and rise (Fig. 11 b-d). With
`folds=2` the left arm is parked out of the way, the camera looks again and the right
gripper moves the right half onto the left (step e). With `carry_away` the camera looks
once more and the left gripper picks the folded towel and carries it away (step f). Fold 1's pinches and
the carry-away's are checked by the head camera once the fingers are off the table
(`app.behaviours.grip_check`); a miss is let go and tried once more, and a second miss
fails the trial.

Judged from simulator state (the towel's nodes), each fold after the towel settled:
SoftGym's ClothFold mirror measure (`app.sim.cloth_metrics`), normalised against
the towel before that fold, >= 0.8; the half that should stay put moved <= 3 cm; the
layers rest on each other (< 5% of mirrored pairs with the moved node below its partner,
median separation 2-25 mm): `cloth_metrics.fold_passes`. The record also says how far
that half had moved after the pinch, the carry and the release (`fold1_drift_pinched_m`, ...), where the mirror error
sits (`fold1_edge_row_error_m`, `fold1_shift_along_fold_m`, `fold1_offset_along_line_m`:
`cloth_metrics.mirror_error_by_row`), how much of the mesh went through itself
(`fold1_mesh_crossings`; recorded, not judged) and how many grippers
held the towel after the pinch (`fold1_pinch_holders`) and how many pinches were tried
(`fold1_tries`, `carry_tries`). With `carry_away`: the lowest
node >= MIN_CARRY_HEIGHT_M above the table, held (the pinch model's `holding`) by one
gripper only.
"""
import dataclasses

import numpy as np
import py_trees

from app.behaviours import DetectTowel, MoveArmToPose, MoveBothArms, MoveLinear, WaitSim
from app.behaviours.fold import carry_and_lay, edge_fold
from app.behaviours.grip_check import SeeTowelInGrip, count_tries, let_go_and_clear, try_again
from app.behaviours.in_hand import Do
from app.behaviours.pinch import pinch_pose
from app.behaviours.poke_pinch import APPROACH_ANGLE_DEG, PRESS_M, poke_and_pinch
from app.gripper.layer_pinch import PinchRule
from app.scene import FLANGE_DOWN, TableConfig
from app.sim.cloth_metrics import fold_metrics, fold_passes, stationary_drift
from app.sim.towel import TowelConfig
from app.spatial import Pose
from app.task_api import Condition, Task, Verdict
from app.task_api.towel_scene import CAMERA_NOISE, towel_pose_conditions, towel_scene_config

SIDES = ("left", "right")
INSET_M = 0.04
GATHERED_M = 0.02               # cloth the pinch folds between its pads no longer reaches the fold (tuned: 0 and 0.05 scored lower)
SETTLE_S = 1.5                   # the cloth comes to rest before it is judged or seen again
# The carry-away: straight up this far, the pinch's tilt kept (a sideways carry ran the wrist
# into a singularity), then planned in joint space up to the condition `carry_height_mm`. A
# towel held by one point hangs 26-39 cm below it (its layers open; folds=1, seeds 0-9 at 50
# cm): lifted straight up 30 cm, seeds 0-3 hung 0.2-2.5 cm above the table; straight up 45-55
# cm met no IK or a singularity on some seeds.
CARRY_CLEAR_M = 0.15
MIN_CARRY_HEIGHT_M = 0.10
ONE_HAND_CARRY_SPEED = 0.06     # one pinch drags two layers: at 0.12 it slid and pulled the towel 23 cm (cloth2;
                                # cloth6, 16 x 16: at 0.12 the worst drags are less, more layers go through, session 34)
SECOND_FOLD_SWEEP_M = 0.025     # the fold-2 pinch sweeps in as it closes (poke_and_pinch: less drag)
# The carry's arc starts where the sweep left the tool, so it is centred ~1.5 cm past the fold line
# and the held cloth comes down nearly straight; centred on the line (carry shortened by the sweep) the
# flap landed short, fold 2 median 0.690 against 0.716 (16 x 16, docs/folding.md session 34).
SECOND_FOLD_LIFT_M = 0.12       # fold_arc caps it at half the carry (10 cm), the highest slack arc; 8 cm folded worse
STAGES = ("pinched", "carried", "released")   # the towel is noted after each (drift by stage)
PINCH_STALL_SPEED_M_S = 0.03    # pads closing freely move ~0.18 m/s; a two-ply stack slows them below 0.06
# The idle left arm waits here (flange, pointing down) during fold 2: at home its gripper
# stands where the right arm passes as it rises from the left half (the arms met on seed 9
# of the 16 x 16 batch, session 29, and on a 2 cm grasp, session 31).
LEFT_PARKED_FLANGE_M = (0.15, 0.45, 1.10)


class FoldTowel(Task):
    name = "fold_towel"
    description = "Both grippers fold the towel in half, one folds it again, one carries it away (Fig. 11)."
    conditions = (
        *towel_pose_conditions(x=(0.42, 0.48), y=(-0.03, 0.03), yaw_deg=10.0),
        Condition("folds", 2, 1, 2, doc="1: fold in half with both grippers; 2: then fold again with one"),
        Condition("carry_away", True, doc="finally one gripper picks the folded towel and lifts it away"),
        Condition("grasp_spread_mm", 125.0, 40.0, 140.0, "mm",
                  doc="each grasp's distance from the middle of the edge that moves (125: 2.5 cm from the corners "
                      "of the 30 cm towel; 80 laid the edge between the grasps shorter, docs/folding.md)"),
        Condition("fold2_inset_mm", 40.0, 10.0, 60.0, "mm",
                  doc="how far in from the right edge fold 2 grasps the folded strip (40, as the first fold's grasps; "
                      "on the 16 x 16 towel 20, one row in: the whole pipeline passed 2 of seeds 0-9, 1 at 40)"),
        Condition("fold2_press_back", False,
                  doc="fold 2's poke moves back against the fingers' lean as they meet the stack, so that their tips "
                      "do not skid it along (`poke_pinch.PRESS_BACK_M`); on the 16 x 16 towel the half that stays "
                      "moves less at the pinch, on the default towel it ends farther off (docs/folding.md)"),
        Condition("fold_lift_mm", 80.0, 30.0, 200.0, "mm",
                  doc="height of the first fold's arc (the second's is as high as the cloth stays slack)"),
        Condition("carry_height_mm", 500.0, 200.0, 650.0, "mm",
                  doc="the carry-away lifts the pinch this high above the table (the towel hangs below it)"),
        Condition("release_height_mm", 0.0, 0.0, 150.0, "mm",
                  doc="the fingers open this far above the towel's surface (0: on the cloth)"),
        Condition("self_collision", True, doc="towel self-collision; off: its layers sink into each other"),
        Condition("pinch_when_stopped", True, doc="a pinch also forms where a stack of plies has stopped the "
                  "closing pads (`PinchRule.stall_speed_m_s`); off: only within one ply's 10 mm, and fold 2's "
                  "pinch misses the two-ply strip on 2 of 10 seeds"),
        Condition("towel_nodes", 10, 6, 26, doc="nodes per side of the towel's grid (16 with towel_stiffness=25 "
                  "folds the first fold better and, with fold2_inset_mm=20, the second a little: the whole "
                  "pipeline passed 2 of seeds 0-9, the default 0; ~3x the wall time; docs/folding.md)"),
        Condition("towel_stiffness", 40.0, 10.0, 80.0, doc="the towel's spring stiffness (a 16 x 16 towel at 40 "
                  "was dragged away on seed 2)"),
        Condition("towel_margin_mm", 3.0, 1.5, 5.0, "mm", doc="the towel's collision margin, about half a ply's "
                  "thickness: layers rest two margins apart (3: DESIGN §4; 2 measured in docs/folding.md)"),
        CAMERA_NOISE,
    )
    time_limit_s = 120.0   # the pipeline takes ~67 s simulated; a second try at a pinch ~15 s more

    def scene_config(self, c):
        # Folding needs self-collision and damping along the springs only; a table the
        # cloth grips (mu 0.5 against it) keeps the stationary half in place (DESIGN §4).
        towel = TowelConfig(self_collision=c["self_collision"], damping_all_directions=False,
                            collision_margin_m=c["towel_margin_mm"] / 1000, nodes_per_side=c["towel_nodes"],
                            spring_stiffness=c["towel_stiffness"])
        rule = PinchRule(stall_speed_m_s=PINCH_STALL_SPEED_M_S if c["pinch_when_stopped"] else 0.0)
        return towel_scene_config(c, towel, table=dataclasses.replace(TableConfig(), friction=1.0), pinch_rule=rule)

    def setup(self, ctx):
        self.snapshots = {"flat": ctx.scene.towel.node_positions()}
        self.held_at = {}   # snapshot key -> how many grippers held the towel then
        self.tries = {}     # "fold1" | "carry" -> pinches tried (a miss the camera sees is tried again)

    def _snapshot(self, scene, key):
        def note():
            self.snapshots[key] = scene.towel.node_positions()
            self.held_at[key] = len(holders(scene))
        return Do(f"note the towel ({key})", note)

    def build_tree(self, ctx):
        scene, c = ctx.scene, ctx.conditions
        board = py_trees.blackboard.Client(name="fold_towel")
        for key in ("towel_detection", "folded_once", "folded"):
            board.register_key(key, access=py_trees.common.Access.READ)
        # The carry ends with the tool centre back at the detected surface (not pressed
        # into the stack as at the poke: that pushes the top layer through the bottom).
        lift, release = c["fold_lift_mm"] / 1000, PRESS_M + c["release_height_mm"] / 1000
        spread = c["grasp_spread_mm"] / 1000

        def first_fold():
            return edge_fold(board.towel_detection.corners_world, (1.0, 0.0),
                             {"left": spread, "right": -spread}, INSET_M, GATHERED_M)

        def second_fold():
            return edge_fold(board.folded_once.corners_world, (0.0, 1.0), {"right": 0.0}, c["fold2_inset_mm"] / 1000,
                             GATHERED_M)

        def grasp_of(fold_for):
            def grasp(side):
                fold = fold_for()
                return fold.grasps[side], fold.inward
            return grasp

        # Fold 1's pinches and the carry-away's are checked by the head camera once the
        # fingers are off the table; a miss lets go (fold 1: back where the edge was taken
        # first, so a gripper that held lays its corner down), clears the way and tries once
        # more, looking again first. Fold 2's is not checked: the right arm hides the towel
        # then (app/perception/grip_check.py), so a miss there carries on, as before.
        watches = []   # fold 1's, one per try: a retry puts a held edge back where that try took it

        def fold_1(k):
            watches.append(SeeTowelInGrip("see towel in the grip", scene, SIDES, at_peak=True))
            return [
                count_tries(self.tries, "fold1"),
                DetectTowel("detect towel", scene, debug_dir=ctx.debug_dir if k == 0 else None),
                poke_and_pinch(scene, SIDES, grasp_of(first_fold), APPROACH_ANGLE_DEG, lambda side: PRESS_M),
                self._snapshot(scene, "fold 1 pinched"),
                carry_and_lay(scene, SIDES, first_fold, lift, release, name="fold in half",
                              after_carry=self._snapshot(scene, "fold 1 carried"), watch=watches[k]),
            ]
        steps = [
            try_again("fold in half", fold_1,
                      lambda k: [let_go_and_clear(scene, SIDES, SIDES, put_back=watches[k - 1],
                                                  put_back_height_m=PRESS_M)]),
            self._snapshot(scene, "fold 1 released"),
            WaitSim("towel settles", scene.world, SETTLE_S),
            self._snapshot(scene, "fold 1"),
        ]
        # Back to the start posture between steps: out of the camera's view and of the
        # other arm's way (one gripper left over the towel blocks the next fold).
        def clear_the_way(label):
            return MoveBothArms(label, scene, {side: scene.home[side] for side in SIDES})

        def pick_folded(k):
            return [
                count_tries(self.tries, "carry"),
                DetectTowel("find the folded towel", scene, key="folded"),
                poke_and_pinch(scene, ("left",), lambda side: board.folded.grasp(side), APPROACH_ANGLE_DEG,
                               lambda side: PRESS_M, name="pinch the folded towel"),
                MoveLinear("lift clear", scene, "left", (0.0, 0.0, CARRY_CLEAR_M), may_touch=("table",),
                           speed_scale=0.15),
                SeeTowelInGrip("see towel in the grip", scene, ("left",)),
            ]
        if c["folds"] == 2:
            parked = Pose(LEFT_PARKED_FLANGE_M, FLANGE_DOWN)
            steps += [
                MoveBothArms("arms back, the left one parked", scene, {"left": parked, "right": scene.home["right"]},
                             frame="flange"),
                DetectTowel("look again", scene, key="folded_once"),
                poke_and_pinch(scene, ("right",), grasp_of(second_fold), APPROACH_ANGLE_DEG, lambda side: PRESS_M,
                               name="pinch the right half", sweep_m=SECOND_FOLD_SWEEP_M,
                               press_back=c["fold2_press_back"]),
                self._snapshot(scene, "fold 2 pinched"),
                # Rising straight up: moving on towards the left runs into the left arm.
                carry_and_lay(scene, ("right",), second_fold, SECOND_FOLD_LIFT_M, release, name="fold right onto left",
                              speed=ONE_HAND_CARRY_SPEED, after_carry=self._snapshot(scene, "fold 2 carried"),
                              rise_away_m=0.0),
                self._snapshot(scene, "fold 2 released"),
                WaitSim("towel settles again", scene.world, SETTLE_S),
                self._snapshot(scene, "fold 2"),
            ]
        if c["carry_away"]:
            steps += [
                clear_the_way("arms back again"),
                try_again("pick the folded towel", pick_folded,
                          lambda k: [let_go_and_clear(scene, ("left",), SIDES)]),
                MoveArmToPose("carry away", scene, "left", frame="tcp", speed_scale=0.15, target=lambda: hold_up_pose(
                    board.folded.grasp("left"), scene.table_top_z, c["carry_height_mm"] / 1000)),
                WaitSim("hold up", scene.world, 1.0),
            ]
        return py_trees.composites.Sequence("fold towel", memory=True, children=steps)

    def judge(self, ctx):
        scene, c = ctx.scene, ctx.conditions
        towel = scene.towel
        flat = self.snapshots["flat"]
        axis_1, axis_2 = _grid_axes(flat, towel.n)
        checks, metrics = [], {}
        stages = [("fold 1", "flat", axis_1, "fold1")]
        if c["folds"] == 2:
            stages.append(("fold 2", "fold 1", axis_2, "fold2"))
        for key, before, (across, moving), label in stages:
            if label in self.tries:
                metrics[f"{label}_tries"] = self.tries[label]
            # A pinch that closed on nothing leaves a fold with nothing to carry.
            if f"{key} pinched" in self.held_at:
                metrics[f"{label}_pinch_holders"] = self.held_at[f"{key} pinched"]
            if key not in self.snapshots:
                metrics[f"{label}_done"] = 0.0
                checks.append(False)
                continue
            m = fold_metrics(self.snapshots[key], self.snapshots[before], towel.triangles, towel.n, across, moving)
            metrics.update({f"{label}_{k}": v for k, v in m.as_dict().items()})
            # Where the stationary half's drift came from: the poke, the carry, the release.
            for stage in STAGES:
                if f"{key} {stage}" in self.snapshots:
                    metrics[f"{label}_drift_{stage}_m"] = stationary_drift(
                        self.snapshots[f"{key} {stage}"], self.snapshots[before], towel.n, across, moving)
            checks.append(fold_passes(m))
        if c["carry_away"]:
            height = towel.lowest_node_height(scene.table_top_z)
            held_by = holders(scene)
            metrics["lowest_node_height_m"] = height
            metrics["holders"] = len(held_by)
            metrics["carry_tries"] = self.tries.get("carry", 0)
            checks.append(height >= MIN_CARRY_HEIGHT_M and len(held_by) == 1)
        return Verdict(all(checks), metrics)


def holders(scene) -> list[str]:
    """The grippers holding the towel now (the pinch model's `holding`: simulator state)."""
    return [side for side in SIDES if scene.towel_grasp.holding(side)]


def hold_up_pose(grasp, table_top_z: float, height_m: float) -> Pose:
    """Where the carry-away ends: `height_m` above the table over the grasp point, the
    gripper tilted as at the pinch (pointing straight down, the left arm reaches only 45 cm
    up at x = 0.55 m; tilted, 65 cm)."""
    point, inward = grasp
    return pinch_pose((point[0], point[1], table_top_z), inward, APPROACH_ANGLE_DEG, height_m)


def _grid_axes(flat: np.ndarray, n: int):
    """(across, moving) for the first fold (the half nearest the robot, lowest world x,
    moves) and the second (the half at lowest world y, the right, moves)."""
    grid = flat.reshape(n, n, 3)
    column_dir = grid[:, -1].mean(axis=0) - grid[:, 0].mean(axis=0)   # along the towel's own x
    row_dir = grid[-1].mean(axis=0) - grid[0].mean(axis=0)            # along its own y
    if abs(column_dir[0]) >= abs(row_dir[0]):
        first = ("columns", "low" if column_dir[0] > 0 else "high")
        second = ("rows", "low" if row_dir[1] > 0 else "high")
    else:
        first = ("rows", "low" if row_dir[0] > 0 else "high")
        second = ("columns", "low" if column_dir[1] > 0 else "high")
    return first, second
