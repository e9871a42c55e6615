"""The task interface: what a task file defines and what it is given.

A task is a subclass of `Task` with a `name`, a one-line `description`, its
`conditions`, `build_tree(ctx)` returning a py_trees behaviour (the root), and
`judge(ctx)` returning a `Verdict` computed from simulator state only. `ctx.world`
and `ctx.scene` are the simulation; the tree's own beliefs (its blackboard) are not
part of the context on purpose.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import py_trees

from app.scene import Scene, SceneConfig
from app.sim.signals import Signal, SignalRecorder
from app.sim.world import World
from app.task_api.conditions import Condition


@dataclass
class Verdict:
    success: bool
    metrics: dict[str, float | int | bool] = field(default_factory=dict)  # counts as ints, flags as bools


@dataclass
class TaskContext:
    world: World
    scene: Scene
    conditions: dict[str, Any]
    seed: int
    rng: np.random.Generator  # the task's own random stream, seeded from the trial seed
    debug_dir: str | None = None  # where behaviours may write debug images (--debug-dir)
    recorder: SignalRecorder | None = None  # made on construction

    def __post_init__(self):
        if self.recorder is None:
            self.recorder = SignalRecorder(self.world)

    def record(self, name: str, fn: Callable[[], Any], every_s: float | None = None) -> Signal:
        """Sample `fn()` from now on, every `every_s` simulated seconds (default: every
        control period); the judge reads `ctx.signals[name]`, and the trial record
        keeps the series with `--signals`."""
        return self.recorder.record(name, fn, every_s)

    @property
    def signals(self) -> dict[str, Signal]:
        return self.recorder.signals


class Task:
    name: str = ""
    description: str = ""
    conditions: tuple[Condition, ...] = ()
    time_limit_s: float = 30.0  # simulated seconds before the trial is a timeout

    def scene_config(self, conditions: dict[str, Any]) -> SceneConfig:
        """The scene this trial needs; override to add props or change the layout."""
        return SceneConfig()

    def setup(self, ctx: TaskContext) -> None:
        """Place or randomise things after the scene is built (optional)."""

    def build_tree(self, ctx: TaskContext) -> py_trees.behaviour.Behaviour:
        raise NotImplementedError

    def judge(self, ctx: TaskContext) -> Verdict:
        raise NotImplementedError


def missing_parts(task_class: type) -> list[str]:
    """What a task class still lacks (empty when it is complete)."""
    missing = [a for a in ("name", "description") if not getattr(task_class, a, "")]
    missing += [m for m in ("build_tree", "judge") if getattr(task_class, m, None) is getattr(Task, m)]
    return missing
