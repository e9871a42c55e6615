"""Signals: values sampled over a trial (a joint angle, a force, a tilt).

`SignalRecorder.record(name, fn, every_s)` calls `fn()` after the control period in
which it was asked for and then every `every_s` of simulated time (default: every
control period, 60 Hz), and keeps (time, value) pairs in a `Signal`. Values are
numbers, bools or short sequences of numbers. Judges read them (`signal.max()`);
trial records carry them when asked (`run.py TASK --signals`).
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np


class Signal:
    def __init__(self, name: str, fn: Callable[[], Any], every_s: float | None, start_s: float):
        self.name, self.fn, self.every_s = name, fn, every_s
        self.times: list[float] = []
        self.values: list = []
        self._next_s = start_s

    def sample(self, t: float) -> None:
        if t + 1e-9 < self._next_s:
            return
        value = self.fn()
        if isinstance(value, (np.ndarray, list, tuple)):
            value = [float(v) for v in np.ravel(value)]
        elif not isinstance(value, (bool, int)):
            value = float(value)
        self.times.append(t)
        self.values.append(value)
        if self.every_s is not None:
            self._next_s += self.every_s * max(1, math.floor((t + 1e-9 - self._next_s) / self.every_s) + 1)

    def __len__(self) -> int:
        return len(self.values)

    def max(self) -> float:
        """Largest value (NaN before the first sample)."""
        return float(np.max(self.values)) if self.values else float("nan")

    def min(self) -> float:
        return float(np.min(self.values)) if self.values else float("nan")

    def last(self):
        return self.values[-1] if self.values else float("nan")

    def to_dict(self) -> dict:
        return {"t": [round(t, 6) for t in self.times], "v": list(self.values)}


class SignalRecorder:
    """The signals of one trial, sampled by one period hook on the world."""

    def __init__(self, world):
        self.world = world
        self.signals: dict[str, Signal] = {}
        world.add_period_hook(self._sample)

    def record(self, name: str, fn: Callable[[], Any], every_s: float | None = None) -> Signal:
        if name in self.signals:
            raise ValueError(f"a signal called '{name}' is already recorded")
        if every_s is not None and not every_s > 0:
            raise ValueError(f"signal '{name}': every_s must be > 0, got {every_s}")
        signal = Signal(name, fn, every_s, self.world.sim_time)
        self.signals[name] = signal
        return signal

    def _sample(self) -> None:
        t = self.world.sim_time
        for signal in self.signals.values():
            signal.sample(t)

    def to_dict(self) -> dict:
        return {name: s.to_dict() for name, s in self.signals.items()}
