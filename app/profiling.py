"""Where a process's wall time goes: a few named sections, timed as they run.

`run.py bench trial TASK` reads these to split one trial's wall time into physics
(`stepSimulation`), the simulated robot's per-step models (pneumatics, torque law,
the towel pinch and rest), planning (IK, OMPL, Cartesian lines, ruckig),
perception (camera frames and towel detection) and the rest (the tree, Python).
Time is exclusive: a section entered inside another pauses the outer one, so the
parts add up to the whole. The cost is two clock reads per section entered, so the
sections stay on always and are placed around whole calls, never inner loops.
"""
from __future__ import annotations

import functools
import time
from collections import defaultdict

SECTIONS = ("physics", "robot_models", "planning", "perception")

_totals: dict[str, float] = defaultdict(float)
_stack: list[list] = []  # [name, start of its current stretch]


def enter(name: str) -> None:
    now = time.perf_counter()
    if _stack:
        outer = _stack[-1]
        _totals[outer[0]] += now - outer[1]
    _stack.append([name, now])


def leave() -> None:
    now = time.perf_counter()
    name, start = _stack.pop()
    _totals[name] += now - start
    if _stack:
        _stack[-1][1] = now


def timed(name: str):
    """Decorator: the whole call counts to section `name`."""
    def wrap(fn):
        @functools.wraps(fn)
        def inner(*args, **kwargs):
            enter(name)
            try:
                return fn(*args, **kwargs)
            finally:
                leave()
        return inner
    return wrap


def reset() -> None:
    _totals.clear()


def totals() -> dict[str, float]:
    return {name: _totals.get(name, 0.0) for name in SECTIONS}
