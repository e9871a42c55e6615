"""Folding a towel in half by carrying one of its edges over the opposite one.

Geometry from the detected rectangle (`TowelDetection.corners_world`): the edge that
moves is the one facing away from the fold's direction; its grasp points sit
`inset_m` inside it, and each lands on its mirror image across the fold line (the
rectangle's midline parallel to that edge). The carry is an arc over the fold line
(`fold_arc`), timed as one motion; then the fingers open and rise clear, moving
away from the fold line as they rise.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import py_trees

from app.behaviours.arm_motion import move_linear
from app.behaviours.grip_check import watched
from app.behaviours.gripper_commands import SetGripperMode
from app.behaviours.perception import WaitSim
from app.behaviours.pinch import PINCH_OPEN
from app.behaviours.poke_pinch import each

CARRY_SPEED = 0.12     # fraction of the arm's limits (0.06 folded no better, seeds 0-3; 0.2 worse)
OPEN_WAIT_S = 0.5
RISE_AFTER_M = 0.08
# ...while moving away from the fold line. The open fingers stand in the loop the pinch
# gathered; rising straight up dragged the half under it by up to 3 cm, mostly back towards
# the crease (build, seeds 0-9), rising 3 cm towards the crease more, away less (docs/folding.md).
RISE_AWAY_M = 0.06
ARC_POINTS = 12


@dataclass(frozen=True)
class EdgeFold:
    grasps: dict[str, np.ndarray]   # side -> grasp point on the towel's surface (world)
    inward: np.ndarray              # unit xy vector from the moving edge into the towel
    carry_m: float                  # how far each grasp point travels to its mirror image

    def target(self, side: str) -> np.ndarray:
        return self.grasps[side] + np.append(self.inward * self.carry_m, 0.0)


def edge_fold(corners_world: np.ndarray, direction_xy, along_m: dict[str, float], inset_m: float,
              gathered_m: float = 0.0) -> EdgeFold:
    """The fold that moves the rectangle's edge facing away from `direction_xy` onto the
    opposite edge. `along_m`: side -> grasp offset from the edge's midpoint along it
    (positive towards +y, or +x for an edge across the robot). `gathered_m`: cloth the
    pinch gathers between its pads, which no longer reaches towards the fold line, so
    the carry is that much shorter."""
    corners = np.asarray(corners_world, dtype=float)
    centre = corners.mean(axis=0)
    direction = np.asarray(direction_xy, dtype=float) / np.linalg.norm(direction_xy)
    best = None
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        mid = (a + b) / 2
        inward = centre[:2] - mid[:2]
        width = 2 * np.linalg.norm(inward)
        inward /= np.linalg.norm(inward)
        score = float(inward @ direction)
        if best is None or score > best[0]:
            best = (score, a, b, mid, inward, width)
    _, a, b, mid, inward, width = best
    along = (b - a)[:2] / np.linalg.norm((b - a)[:2])
    if along[np.argmax(np.abs(along))] < 0:
        along = -along
    grasps = {side: mid + np.append(along * s + inward * inset_m, 0.0) for side, s in along_m.items()}
    return EdgeFold(grasps, inward, width - 2 * inset_m - gathered_m)


def fold_arc(fold: EdgeFold, lift_m: float, release_height_m: float, points: int = ARC_POINTS) -> np.ndarray:
    """(points, 3) offsets from the pinch along half an ellipse over the fold line:
    `lift_m` high at the top (at most half the carry), ending `release_height_m` above
    the start, over the grasp's mirror image. It starts straight up and never strays
    farther from the fold line than the grasp was, so the cloth between the grasp and
    the fold stays slack and does not drag the half that stays. The offsets apply from
    wherever the tool is: a tool that has moved towards the fold line since the grasp
    (fold 2's sweep) carries the whole arc that far past it."""
    theta = np.linspace(0.0, np.pi, points + 1)[1:]
    radius = fold.carry_m / 2
    horizontal = radius * (1 - np.cos(theta))
    vertical = min(lift_m, radius) * np.sin(theta) + release_height_m * (1 - np.cos(theta)) / 2
    return np.column_stack([fold.inward[0] * horizontal, fold.inward[1] * horizontal, vertical])


def rise_clear_offset(fold: EdgeFold, away_m: float = RISE_AWAY_M) -> np.ndarray:
    """Where the open fingers go after letting go: up, and `away_m` away from the fold line."""
    return np.append(fold.inward * away_m, RISE_AFTER_M)


def carry_and_lay(scene, sides: tuple[str, ...], fold_for, lift_m: float, release_height_m: float,
                  name: str = "fold over", speed: float = CARRY_SPEED,
                  after_carry: py_trees.behaviour.Behaviour | None = None,
                  rise_away_m: float = RISE_AWAY_M,
                  watch: py_trees.behaviour.Behaviour | None = None) -> py_trees.behaviour.Behaviour:
    """Carry the pinched edge over the fold line (`fold_arc`), open the fingers and
    rise. `fold_for()` gives the EdgeFold when the carry starts (it may read what
    perception found); `speed`: fraction of the arm's limits; `after_carry` runs
    between the carry and the release (e.g. to note the towel's state); `rise_away_m`:
    how far the open fingers move away from the fold line as they rise; `watch` runs
    beside the carry and stops it by failing (`grip_check.SeeTowelInGrip`)."""
    def arc():
        return fold_arc(fold_for(), lift_m, release_height_m)

    def move(label, offset, speed_scale):
        return move_linear(label, scene, sides, lambda side: offset(), may_touch=("table",), speed_scale=speed_scale)

    def rise_clear():
        straight_up = move("rise straight up", lambda: rise_clear_offset(fold_for(), 0.0), None)
        if not rise_away_m:
            return straight_up
        # Straight up where the arm cannot reach that far away (seen on one seed of 20).
        return py_trees.composites.Selector("rise clear", memory=True, children=[
            move("rise up and away", lambda: rise_clear_offset(fold_for(), rise_away_m), None), straight_up])

    grippers = scene.grippers
    carry = move("carry over", arc, speed)
    return py_trees.composites.Sequence(name, memory=True, children=[
        carry if watch is None else watched(carry, watch),
        *([after_carry] if after_carry is not None else []),
        each("let go", sides, lambda s: SetGripperMode(f"open {s}", grippers[s], PINCH_OPEN)),
        WaitSim("fingers open", scene.world, OPEN_WAIT_S),
        rise_clear(),
    ])
