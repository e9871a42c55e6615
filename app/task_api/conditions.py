"""Randomisable task conditions: declared by a task, sampled per trial seed, set by users.

A condition's type is its default's type (float, int, bool or str). Numbers have a
[low, high] range; strings may list their `choices`. With `randomise=True` each trial
draws the value uniformly from the range with the trial's seed; otherwise it takes
the default. `--set name=value` overrides either, after validation.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np


class ConditionError(ValueError):
    """A condition declaration or a user's value is not acceptable."""


@dataclass(frozen=True)
class Condition:
    name: str
    default: Any
    low: float | None = None
    high: float | None = None
    unit: str = ""
    randomise: bool = False
    choices: tuple = ()
    doc: str = ""

    @property
    def kind(self) -> type:
        return type(self.default)

    def validate_declaration(self) -> None:
        if self.kind not in (float, int, bool, str):
            raise ConditionError(f"condition '{self.name}': default must be float, int, bool or str")
        if self.kind in (float, int):
            if self.low is None or self.high is None or not self.low <= self.default <= self.high:
                raise ConditionError(f"condition '{self.name}': needs low <= default <= high")
        if self.randomise and self.kind not in (float, int):
            raise ConditionError(f"condition '{self.name}': only numbers can be randomised")
        if self.choices and self.default not in self.choices:
            raise ConditionError(f"condition '{self.name}': default is not one of its choices")

    def parse(self, text: str) -> Any:
        """Turn a user's text into a checked value, or raise ConditionError."""
        if self.kind is bool:
            lowered = text.strip().lower()
            if lowered not in ("1", "0", "true", "false", "on", "off", "yes", "no"):
                raise ConditionError(f"{self.name}={text!r} is not on or off (accepted: on, off, true, false, "
                                     f"yes, no, 1, 0)")
            return self.check(lowered in ("1", "true", "on", "yes"))
        try:
            if self.kind is int:
                value = int(text)
            elif self.kind is float:
                value = float(text)
                if not np.isfinite(value):
                    raise ValueError
            else:
                value = text
        except ValueError:
            raise ConditionError(f"{self.name}={text!r} is not a valid {self.kind.__name__}") from None
        return self.check(value)

    def check(self, value: Any) -> Any:
        value = self._of_kind(value)
        if self.kind in (float, int) and not self.low <= value <= self.high:
            raise ConditionError(f"{self.name}={value} is outside its range [{self.low}, {self.high}]"
                                 f"{' ' + self.unit if self.unit else ''}")
        if self.choices and value not in self.choices:
            raise ConditionError(f"{self.name}={value!r} is not one of {', '.join(map(str, self.choices))}")
        return value

    def _of_kind(self, value: Any) -> Any:
        """`value` as this condition's type: overrides given in Python (`run_trial`, a
        batch spec) skip `parse`, and a 16.0 for a grid size or "2" for a count would
        otherwise fail deep inside the trial."""
        number = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
        if self.kind is int and number and float(value).is_integer():
            return int(value)
        if self.kind is float and number and np.isfinite(value):
            return float(value)
        if self.kind is bool and isinstance(value, (bool, np.bool_)):
            return bool(value)
        if self.kind is str and isinstance(value, str):
            return value
        raise ConditionError(f"{self.name}={value!r} is not a valid {self.kind.__name__}")

    def sample(self, rng: np.random.Generator) -> Any:
        if self.kind is int:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        return float(rng.uniform(self.low, self.high))

    def describe(self) -> str:
        rng = f" in [{self.low}, {self.high}]" if self.low is not None else ""
        choice = f" one of {{{', '.join(map(str, self.choices))}}}" if self.choices else ""
        choice = " on/off" if self.kind is bool else choice
        default = ("on" if self.default else "off") if self.kind is bool else self.default
        how = "random per seed" if self.randomise else f"default {default}"
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.name}{rng}{choice}{unit} ({how}){': ' + self.doc if self.doc else ''}"


    def as_dict(self) -> dict:
        """The declaration as JSON-ready data (`--conditions --json`)."""
        return {"name": self.name, "type": self.kind.__name__, "default": self.default, "low": self.low,
                "high": self.high, "choices": list(self.choices) if self.choices else None, "unit": self.unit,
                "randomise": self.randomise, "doc": self.doc}


def parse_overrides(conditions: tuple[Condition, ...], assignments: list[str]) -> dict[str, Any]:
    """`["name=value", ...]` -> checked values; unknown names raise ConditionError."""
    by_name = {c.name: c for c in conditions}
    values: dict[str, Any] = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConditionError(f"--set expects name=value, got {item!r}")
        if name not in by_name:
            known = ", ".join(sorted(by_name)) or "none"
            raise ConditionError(f"unknown condition '{name}' (this task has: {known})")
        values[name] = by_name[name].parse(text)
    return values


def resolve(conditions: tuple[Condition, ...], overrides: Mapping[str, Any],
            rng: np.random.Generator) -> dict[str, Any]:
    """The trial's values. Every randomised condition draws from `rng` in declaration
    order, overridden or not, so setting one never shifts the others' samples."""
    values = {}
    for c in conditions:
        drawn = c.sample(rng) if c.randomise else c.default
        values[c.name] = c.check(overrides[c.name]) if c.name in overrides else drawn
    return values
