"""Shared pieces of the experiments: the test stand, settling, fits, trial-pool options."""
from __future__ import annotations

import numpy as np

from app.cli_args import positive_int
from app.scene import FLANGE_DOWN
from app.spatial import Pose

# Palm facing down, 0.6 m above the floor, as the gripper hangs on the arm.
STAND_POSE = Pose((0.0, 0.0, 0.6), FLANGE_DOWN)


def linear_fit(x, y) -> tuple[float, float, float]:
    """Least-squares y = k x + b; returns (k, b, rmse)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    k, b = np.polyfit(x, y, 1)
    rmse = float(np.sqrt(np.mean((k * x + b - y) ** 2)))
    return float(k), float(b), rmse


def new_figure(rows: int = 1, cols: int = 1, size=(6.4, 4.0)):
    import matplotlib
    matplotlib.use("Agg")  # headless: no display here or in CI
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False)
    return fig, axes


def add_pool_arguments(parser) -> None:
    """--workers, --backend, --address for experiments that run trial pools (app/trials/batch.py)."""
    from app.trials.batch import BACKENDS
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="concurrent trials (default: the CPU count, or the Ray cluster's CPUs)")
    parser.add_argument("--backend", choices=BACKENDS, default="local", help="local processes (default) or Ray")
    parser.add_argument("--address", metavar="HOST:PORT",
                        help="--backend ray: the cluster's head (default: RAY_ADDRESS, else a local Ray instance)")


def pool_options(args) -> dict:
    """run_jobs keywords from the parsed pool arguments (defaults when run without them)."""
    return {"workers": getattr(args, "workers", None), "backend": getattr(args, "backend", "local"),
            "address": getattr(args, "address", None)}
