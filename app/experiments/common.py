"""Shared pieces of the gripper experiments: the test stand, settling, fits."""
from __future__ import annotations

import numpy as np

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
