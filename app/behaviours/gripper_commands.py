"""Behaviours that command a gripper and wait for its pressures to settle.

`SetGripperMode` sends one command when it starts; with `wait=True` it then runs
until every regulated chamber is within `tolerance_kpa` of its reference, and fails
(with the worst chamber named) if that takes longer than `timeout_s`. Holding and
Vent have nothing to wait for. A grasp that blocks the fingers still settles: the
chambers reach their pressures whether or not the fingers reach their angles.
"""
from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from app.gripper.gripper import Gripper
from app.gripper.modes import AbAd, GripperCommand, Open, Power


class SetGripperMode(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, gripper: Gripper, command: GripperCommand, wait: bool = True,
                 timeout_s: float = 1.5, tolerance_kpa: float = 3.0):
        super().__init__(name)
        self.gripper, self.command, self.wait = gripper, command, wait
        self.timeout_s, self.tolerance_kpa = timeout_s, tolerance_kpa
        self._t0 = 0.0

    def initialise(self) -> None:
        self.gripper.command(self.command)
        self._t0 = self.gripper.world.sim_time
        self.feedback_message = ""

    def update(self) -> Status:
        if not self.wait or self.gripper.settled(self.tolerance_kpa):
            return Status.SUCCESS
        if self.gripper.world.sim_time - self._t0 > self.timeout_s:
            pressures = self.gripper.pressures_kpa()
            references = self.gripper.system.board.reference_kpa[self.gripper.chambers]
            worst = int(np.argmax(np.abs(np.array(list(pressures.values())) - references)))
            name = list(pressures)[worst]
            self.feedback_message = (f"pressures did not settle in {self.timeout_s:g} s "
                                     f"({name}: {pressures[name]:.1f} of {references[worst]:.1f} kPa)")
            return Status.FAILURE
        return Status.RUNNING


def OpenGripper(name: str, gripper: Gripper, **kwargs) -> SetGripperMode:
    return SetGripperMode(name, gripper, Open(), **kwargs)


def CloseGripper(name: str, gripper: Gripper, command: GripperCommand = Power(), **kwargs) -> SetGripperMode:
    """Close in Power mode by default; pass an AbAd command for a gentle pinch."""
    return SetGripperMode(name, gripper, command, **kwargs)


class GripperRamp(py_trees.behaviour.Behaviour):
    """Base of behaviours that move a gripper's command over `duration_s`: each tick
    calls `command_at(s)` with s the fraction of the time gone (0 -> 1) and succeeds
    when it reaches 1."""

    def __init__(self, name: str, gripper: Gripper, duration_s: float):
        super().__init__(name)
        self.gripper, self.duration_s = gripper, duration_s
        self._t0 = 0.0

    def initialise(self) -> None:
        self._t0 = self.gripper.world.sim_time

    def command_at(self, s: float) -> None:
        raise NotImplementedError

    def update(self) -> Status:
        s = min(1.0, (self.gripper.world.sim_time - self._t0) / self.duration_s)
        self.command_at(s)
        return Status.SUCCESS if s >= 1.0 else Status.RUNNING


class RampAbAd(GripperRamp):
    """Moves an Ab/Ad posture from `start` to `end` (all three angles, linearly) over
    `duration_s`; succeeds at the end. A slow close lets the fingertips drag what
    they press on instead of snapping shut over it."""

    def __init__(self, name: str, gripper: Gripper, start: AbAd, end: AbAd, duration_s: float):
        super().__init__(name, gripper, duration_s)
        self.start, self.end = start, end

    def command_at(self, s: float) -> None:
        a, b = self.start, self.end
        self.gripper.command(AbAd(a.root_flexion_deg + s * (b.root_flexion_deg - a.root_flexion_deg),
                                  a.lateral_deg + s * (b.lateral_deg - a.lateral_deg),
                                  a.tip_deg + s * (b.tip_deg - a.tip_deg), finger=self.end.finger))
