"""Gripper commands: the paper's three control modes (§III-A-a) plus Open and Vent.

A command turns into per-chamber pressure references and valve modes on the board.
Angles are degrees, pressures kPa gauge. `finger=None` commands both fingers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.gripper.kinematics import LinearMap
from app.gripper.params import CHAMBERS_PER_FINGER, FINGERS, LARGE_BELLOW, SMALL_BELLOW, PneumaticParams
from app.gripper.pneumatics import ValveMode

TIP, MIDDLE, POS, NEG = (CHAMBERS_PER_FINGER.index(c) for c in ("tip", "root_middle", "root_pos", "root_neg"))


@dataclass(frozen=True)
class Power:
    """Mode 1: every bellow inflated towards closing, for the largest grasp force."""
    level: float = 1.0  # fraction of the highest chamber pressure


@dataclass(frozen=True)
class AbAd:
    """Mode 2: decoupled angles. Middle bellow -> root flexion, the lateral pair's
    difference -> lateral swing, tip bellow -> tip. The pair is split +/- half about
    zero; a swing too wide for that (one side below the vacuum floor) raises both by
    a common offset, and the middle bellow drops by the flexion torque that adds."""
    root_flexion_deg: float
    lateral_deg: float = 0.0
    tip_deg: float = 0.0
    finger: str | None = None


@dataclass(frozen=True)
class Pressures:
    """Raw chamber references, kPa gauge, in CHAMBERS_PER_FINGER order."""
    kpa: tuple[float, float, float, float]
    finger: str | None = None


@dataclass(frozen=True)
class Holding:
    """Mode 3: all valves shut; the trapped air holds the fingers where they are and
    springs them back when an external push is released."""


@dataclass(frozen=True)
class Open:
    """Fingers wide open: root and tip bellows to the lowest pressure, lateral centred."""
    finger: str | None = None


@dataclass(frozen=True)
class Vent:
    """All chambers open to the atmosphere: the bellows' own stiffness rules."""


GripperCommand = Power | AbAd | Pressures | Holding | Open | Vent


def _lateral_common_mode(difference_kpa: float, pneumatics: PneumaticParams) -> float:
    """Smallest offset keeping both lateral chambers within the board's range."""
    half = abs(difference_kpa) / 2
    return min(max(0.0, pneumatics.min_kpa + half), pneumatics.max_kpa - half)


def chamber_plan(command, maps: dict[str, LinearMap], pneumatics: PneumaticParams):
    """[(finger, references (4,), ValveMode)] for the fingers the command touches."""
    fingers = FINGERS if getattr(command, "finger", None) is None else (command.finger,)
    for f in fingers:
        if f not in FINGERS:
            raise ValueError(f"unknown finger '{f}' (fingers: {', '.join(FINGERS)})")
    if isinstance(command, Power):
        if not 0.0 <= command.level <= 1.0:
            raise ValueError("Power level must be within [0, 1]")
        refs = np.full(4, command.level * pneumatics.max_kpa)
        return [(f, refs, ValveMode.REGULATE) for f in fingers]
    if isinstance(command, AbAd):
        refs = np.zeros(4)
        refs[TIP] = maps["tip"].pressure(math.radians(command.tip_deg))
        refs[MIDDLE] = maps["root_flexion"].pressure(math.radians(command.root_flexion_deg))
        difference = maps["root_lateral"].pressure(math.radians(command.lateral_deg))
        common = _lateral_common_mode(difference, pneumatics)
        refs[POS], refs[NEG] = common + difference / 2, common - difference / 2
        # All three root bellows close the finger with the same moment arm.
        refs[MIDDLE] -= 2 * common * SMALL_BELLOW.area_m2 / LARGE_BELLOW.area_m2
        return [(f, refs, ValveMode.REGULATE) for f in fingers]
    if isinstance(command, Pressures):
        return [(f, np.asarray(command.kpa, dtype=float), ValveMode.REGULATE) for f in fingers]
    if isinstance(command, Open):
        refs = np.zeros(4)
        refs[TIP] = refs[MIDDLE] = pneumatics.min_kpa
        return [(f, refs, ValveMode.REGULATE) for f in fingers]
    if isinstance(command, Holding):
        return [(f, None, ValveMode.HOLD) for f in fingers]
    if isinstance(command, Vent):
        return [(f, np.zeros(4), ValveMode.VENT) for f in fingers]
    raise TypeError(f"not a gripper command: {command!r}")
