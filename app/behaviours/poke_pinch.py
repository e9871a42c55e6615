"""The paper's poke-and-pinch (§III-D) as one subtree, for any grippers and grasp points.

Open in the pinch configuration, move above the grasp points with the grippers
inclined by the approach angle (so that pressing on the table bends the fingers
into their lateral compliance), press straight down, close slowly (the fingertips
drag the cloth into a fold between the pads), squeeze, and shut the valves
(Holding). Used by `pick_towel` and the towel tasks that re-grasp.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import py_trees
from py_trees.common import ParallelPolicy

from app.behaviours.arm_motion import MoveArmToPose, MoveBothArms, MoveBothLinear, MoveLinear, move_linear
from app.behaviours.gripper_commands import RampAbAd, SetGripperMode
from app.behaviours.perception import WaitSim
from app.behaviours.pinch import (PINCH_CLOSE_S, PINCH_CLOSED, PINCH_OPEN, PINCH_SETTLE_S, PINCH_SQUEEZE,
                                  pinch_pose)
from app.gripper.modes import Holding

PRE_POKE_HEIGHT_M = 0.06
POKE_SPEED = 0.08   # fraction of the arm's datasheet limits: a slow, careful press
APPROACH_ANGLE_DEG = 45.0   # the paper's default gripper tilt (Fig. 13)
PRESS_M = 0.025             # tool centre below the detected surface: the nominal 25 mm poke depth
LIFT_M = 0.25               # a towel held at two edge midpoints hangs ~15 cm below them
LIFT_SPREAD_M = 0.02
LIFT_SPEED = 0.15
# The sweep takes ~4 s, the close 1 s: the fingers go on moving in after the pinch formed.
# Fold 2 on the build, seeds 0-3, the half that stays moved at the pinch: 1.0, 1.6, 5.3, 3.1
# cm at this speed; 2.7-3.8 at 4x; 3.9-4.7 without a sweep.
SWEEP_SPEED = 0.05
# Pressed straight down, the leaning fingertips skid away from the flange as the press bends
# the fingers sideways (fold 2 on the 16 x 16 towel, seeds 1-2: 2.4 cm, and the stack under
# them went 1.9-2.4 cm that way). With `press_back`, from PRESS_CONTACT_ABOVE_M above the
# surface (about where the tips meet the cloth) the tool also moves PRESS_BACK_M back against
# its lean: the tips stay within 1.5 mm of where they touched (seeds 1-8) and the fingers
# still bend into their lateral compliance, pivoting on them. Not for fold 1: there what
# follows undoes the skid along the edge (with it the half that stays moved 1.3 cm at the
# pinch instead of ~3, but 2.4-5.6 by the judging: 0 of seeds 0-9 passed, without it 9).
PRESS_BACK_M = 0.024
PRESS_CONTACT_ABOVE_M = 0.005

# side -> (point on the towel's surface, world; inward direction, xy: from the edge into the towel)
GraspFor = Callable[[str], tuple[np.ndarray, np.ndarray]]


def each(name: str, sides, make) -> py_trees.behaviour.Behaviour:
    """`make(side)` for every side at once (one side: just that behaviour)."""
    if len(sides) == 1:
        return make(sides[0])
    return py_trees.composites.Parallel(name, policy=ParallelPolicy.SuccessOnAll(),
                                        children=[make(side) for side in sides])


def poke_and_pinch(scene, sides: tuple[str, ...], grasp_for: GraspFor, approach_angle_deg: float,
                   press_m: Callable[[str], float], name: str = "poke and pinch",
                   sweep_m: float = 0.0, press_back: bool = False) -> py_trees.behaviour.Behaviour:
    """The subtree for `sides` ("left", "right" or both): `grasp_for(side)` and
    `press_m(side)` (how far below the surface point the tool centre goes) are
    called when the motions start, so they may read what perception found.
    `sweep_m` (one side only): while the fingers close, the tool moves this far
    inward, so that the inner fingertip stays where it pressed and the outer one
    pushes the edge up into the pinch; closing in place, the inner fingertip drags
    the cloth under it out towards the edge (docs/folding.md: the half that stays of
    a two-layer stack moved 3.9-4.7 cm at the pinch, 2.3-3.1 cm of it that way).
    `press_back`: the press moves the tool back against its lean (PRESS_BACK_M)."""
    def pre_poke(side):
        point, inward = grasp_for(side)
        return pinch_pose(point, inward, approach_angle_deg, PRE_POKE_HEIGHT_M)

    if len(sides) == 2:
        above = MoveBothArms("pre-poke", scene, {s: (lambda s=s: pre_poke(s)) for s in sides}, frame="tcp")
    else:
        above = MoveArmToPose("pre-poke", scene, sides[0], lambda: pre_poke(sides[0]), frame="tcp")
    grippers = scene.grippers
    closing = close_pinch(scene, sides)
    if sweep_m:
        if len(sides) != 1:
            raise ValueError("sweep_m is for one gripper")
        def inward_offset():
            inward = np.asarray(grasp_for(sides[0])[1], dtype=float)
            return (*(sweep_m * inward / np.linalg.norm(inward)), 0.0)
        sweep = MoveLinear("sweep in", scene, sides[0], inward_offset, may_touch=("table",), speed_scale=SWEEP_SPEED)
        closing[0] = py_trees.composites.Parallel("pinch, sweeping in", policy=ParallelPolicy.SuccessOnAll(),
                                                  children=[closing[0], sweep])
    return py_trees.composites.Sequence(name, memory=True, children=[
        each("open to pinch", sides, lambda s: SetGripperMode(f"open {s}", grippers[s], PINCH_OPEN)),
        above,
        poke(scene, sides, grasp_for, press_m, press_back),
        *closing,
    ])


def poke(scene, sides: tuple[str, ...], grasp_for: GraspFor, press_m: Callable[[str], float],
         press_back: bool = False) -> MoveLinear:
    """From above the grasp points, down until the tool centre is `press_m(side)` below
    the surface point (the table may be touched); with `press_back`, the last
    PRESS_CONTACT_ABOVE_M + press_m of it also PRESS_BACK_M back against the tool's lean."""
    def offset(side):
        tcp = scene.arms[side].tcp_pose()
        target_z = grasp_for(side)[0][2] - press_m(side)
        straight = np.array([0.0, 0.0, target_z - tcp.position[2]])
        if not press_back:
            return straight
        axis = tcp.matrix()[:3, 2]                                   # the tool axis, leaning
        lean = np.array([axis[0], axis[1], 0.0]) / np.linalg.norm(axis[:2])
        contact = straight + np.array([0.0, 0.0, press_m(side) + PRESS_CONTACT_ABOVE_M])
        return np.array([contact, straight - PRESS_BACK_M * lean])   # a polyline: down, then down and back
    return move_linear("poke", scene, sides, offset, may_touch=("table",), speed_scale=POKE_SPEED)


def close_pinch(scene, sides: tuple[str, ...], prefix: str = "") -> list[py_trees.behaviour.Behaviour]:
    """From open in the pinch configuration: the slow Ab/Ad close, the squeeze, Holding."""
    grippers = scene.grippers
    return [
        each(f"{prefix}pinch", sides,
             lambda s: RampAbAd(f"{prefix}pinch {s}", grippers[s], PINCH_OPEN, PINCH_CLOSED, PINCH_CLOSE_S)),
        each(f"{prefix}squeeze", sides, lambda s: SetGripperMode(f"{prefix}squeeze {s}", grippers[s], PINCH_SQUEEZE)),
        WaitSim(f"{prefix}fingers close", scene.world, PINCH_SETTLE_S),
        each(f"{prefix}hold", sides, lambda s: SetGripperMode(f"{prefix}hold {s}", grippers[s], Holding())),
    ]


def lift_together(scene, sides=("left", "right"), lift_m: float = LIFT_M,
                  spread_m: float = LIFT_SPREAD_M) -> MoveBothLinear:
    """Both arms up by `lift_m` together, each also `spread_m` outward (wrists clear,
    towel taut). `sides` orders the arms in the joint motion, as the caller's pinch did."""
    outward = {"left": spread_m, "right": -spread_m}
    return MoveBothLinear("lift", scene, {s: (0.0, outward[s], lift_m) for s in sides},
                          may_touch=("table",), speed_scale=LIFT_SPEED)
