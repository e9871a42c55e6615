"""Checking a towel grasp with the head camera, and trying it again when it missed.

A pinch can close on nothing (the fingertips at the cloth's end, or the cloth pushed
away as they close); carrying on would move empty fingers through a fold. A robot
looks: `SeeTowelInGrip` asks the camera (`app.perception.grip_check`) whether towel
hangs at each gripper once it is off the table, and fails if not; `try_again` builds
the tries (let go, clear the way, look, pinch again). Task judges never read this:
they judge from the towel's nodes.
"""
from __future__ import annotations

from typing import Callable

import numpy as np
import py_trees
from py_trees.common import ParallelPolicy, Status

from app.behaviours.arm_motion import MoveBothArms, move_linear
from app.behaviours.gripper_commands import SetGripperMode
from app.behaviours.in_hand import Do
from app.behaviours.perception import WaitSim
from app.behaviours.pinch import PINCH_OPEN
from app.behaviours.poke_pinch import each
from app.perception.grip_check import towel_at_grip

PEAK_MIN_RISE_M = 0.03   # a carry's arc counts as past its top once it rose this much and then fell
PEAK_DROP_M = 0.002


class SeeTowelInGrip(py_trees.behaviour.Behaviour):
    """FAILURE naming the grippers of `sides` where the head camera sees the space under
    the fingers and no towel there, else SUCCESS (`views` says what it saw). `at_peak`:
    RUNNING until the tool centres have risen `PEAK_MIN_RISE_M` and begun to come down
    (the top of a carry's arc, where a held edge hangs from the fingers and a missed one
    lies on the table), then look; run it beside the motion (`watched`). Otherwise it
    looks at once."""

    def __init__(self, name: str, scene, sides: tuple[str, ...], at_peak: bool = False):
        super().__init__(name)
        self.scene, self.sides, self.at_peak = scene, sides, at_peak
        self.views: dict = {}
        self.start_tcp: dict[str, np.ndarray] = {}   # where each tool centre was when the watch began
        self.missed = False                          # it looked and saw no towel at some gripper
        self._top: dict[str, float] = {}

    def _tcp(self) -> dict[str, np.ndarray]:
        return {s: np.array(self.scene.arms[s].tcp_pose().position) for s in self.sides}

    def initialise(self) -> None:
        self.feedback_message = ""
        self.missed = False
        self.start_tcp = self._tcp()
        self._top = {s: float(p[2]) for s, p in self.start_tcp.items()}

    def update(self) -> Status:
        if self.at_peak:
            z = {s: float(p[2]) for s, p in self._tcp().items()}
            self._top = {s: max(self._top[s], z[s]) for s in self.sides}
            past_top = all(self._top[s] - self.start_tcp[s][2] >= PEAK_MIN_RISE_M
                           and z[s] < self._top[s] - PEAK_DROP_M for s in self.sides)
            if not past_top:
                return Status.RUNNING
        frame = self.scene.camera.capture(watching=True)
        self.views = {s: towel_at_grip(frame, self.scene.arms[s].tcp_pose().position, self.scene.table_top_z)
                      for s in self.sides}
        # Hidden by the robot's own arm, an empty view proves nothing: carry on.
        missing = [s for s, view in self.views.items() if not view.held and view.seen]
        if missing:
            self.missed = True
            self.feedback_message = f"the head camera sees no towel at the {' and '.join(missing)} gripper"
            return Status.FAILURE
        return Status.SUCCESS


def watched(motion: py_trees.behaviour.Behaviour, check: SeeTowelInGrip) -> py_trees.behaviour.Behaviour:
    """`motion` with `check` beside it: a failed check stops the motion; the motion's
    end ends both (a check still waiting for its moment then never looks)."""
    return py_trees.composites.Parallel(f"{motion.name}, watched", children=[motion, check],
                                        policy=ParallelPolicy.SuccessOnSelected([motion], synchronise=True))


def let_go_and_clear(scene, sides: tuple[str, ...], every_side: tuple[str, ...],
                     put_back: SeeTowelInGrip | None = None, put_back_height_m: float = 0.0,
                     rise_m: float = 0.08) -> py_trees.behaviour.Behaviour:
    """After a failed try: the arms of `sides` stop where they are; if `put_back` (the
    check watching the try's motion) saw a miss, they first return to where that motion
    began, `put_back_height_m` higher, so that a gripper that did hold lays its cloth
    back where it took it from (a try that failed some other way is not undone); the
    fingers open, rise `rise_m`, and every arm goes back to its start posture (out of
    the camera's view for the next look)."""
    def stop():
        for s in sides:
            arm = scene.arms[s]
            arm.command(arm.target)   # no velocity feed-forward left over from the stopped motion

    def back(side):
        start = put_back.start_tcp[side] + (0.0, 0.0, put_back_height_m)
        return tuple(start - np.array(scene.arms[side].tcp_pose().position))

    steps = [Do("stop the arms", stop)]
    if put_back is not None:
        put = move_linear("put it back", scene, sides, back, may_touch=("table",))
        steps.append(py_trees.composites.Selector("put it back if the check saw a miss", memory=True, children=[
            Check("no miss seen", lambda: not put_back.missed), put]))
    return py_trees.composites.Sequence("let go and clear the way", memory=True, children=[
        *steps,
        each("open", sides, lambda s: SetGripperMode(f"open {s}", scene.grippers[s], PINCH_OPEN)),
        WaitSim("fingers open", scene.world, 0.5),
        move_linear("rise", scene, sides, lambda s: (0.0, 0.0, rise_m), may_touch=("table",)),
        MoveBothArms("arms back", scene, {s: scene.home[s] for s in every_side}),
    ])


def try_again(name: str, attempt: Callable[[int], list], before_retry: Callable[[int], list],
              tries: int = 2) -> py_trees.behaviour.Behaviour:
    """Up to `tries` tries: try k is `attempt(k)`'s behaviours in sequence, preceded for
    k >= 1 by `before_retry(k)`'s. The first try that succeeds ends it; when all fail,
    it fails."""
    children = []
    for k in range(tries):
        steps = (before_retry(k) if k else []) + attempt(k)
        children.append(py_trees.composites.Sequence(f"{name}: try {k + 1}", memory=True, children=steps))
    return py_trees.composites.Selector(name, memory=True, children=children)


class Check(py_trees.behaviour.Behaviour):
    """SUCCESS if `predicate()` holds now, else FAILURE."""

    def __init__(self, name: str, predicate: Callable[[], bool]):
        super().__init__(name)
        self.predicate = predicate

    def update(self) -> Status:
        return Status.SUCCESS if self.predicate() else Status.FAILURE


def count_tries(counter: dict, key: str) -> Do:
    """A step that counts a try under `key` (for the trial's record)."""
    return Do(f"count a try ({key})", lambda: counter.__setitem__(key, counter.get(key, 0) + 1))
