"""The record of one trial, as printed by `--json` and stored in trials.jsonl."""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any

STATUSES = ("success", "failure", "timeout", "error")


@dataclass
class TrialRecord:
    task: str
    seed: int
    status: str                      # one of STATUSES
    success: bool
    metrics: dict[str, float] = field(default_factory=dict)
    conditions: dict[str, Any] = field(default_factory=dict)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    error: str | None = None         # what went wrong, for status "error"
    detail: str | None = None        # which behaviour failed or was running, and why
    # Sampled series, name -> {"t": [s], "v": [values]}; only when asked (--signals).
    signals: dict[str, dict] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["metrics"] = {k: _json_number(v) for k, v in self.metrics.items()}
        if self.signals is None:
            del d["signals"]
        else:
            d["signals"] = {k: {"t": s["t"], "v": [_json_value(v) for v in s["v"]]} for k, s in self.signals.items()}
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=False)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "TrialRecord":
        return cls(**{k: d[k] for k in cls.__dataclass_fields__ if k in d})


def _json_value(v):
    return [_json_number(x) for x in v] if isinstance(v, list) else _json_number(v)


def _json_number(v):
    """NaN and inf are not JSON: store them as strings so the file stays parseable."""
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v
