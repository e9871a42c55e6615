"""The paper's experiments, run as `python run.py experiment NAME`.

Each module defines DESCRIPTION, `add_arguments(parser)` (optional), `run(args)`
returning a JSON-ready dict that carries a "paper" object with the paper's numbers,
`report(result)` (text, ours beside the paper's) and `plot(result, path)`.
"""
from __future__ import annotations

import importlib

NAMES = ("joint_fit", "tracking", "payload", "grasp_force", "approach_tolerance", "tug_stress", "holding_stiffness")


def load(name: str):
    if name not in NAMES:
        raise KeyError(name)
    return importlib.import_module(f"app.experiments.{name}")
