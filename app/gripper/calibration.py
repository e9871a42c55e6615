"""Calibration from lab data: fit each joint's pressure-angle map from a real
gripper's measurements and turn it into the model's parameters.

The CSV has a header and rows `joint,pressure_kpa,angle_deg` (joint: tip,
root_flexion or root_lateral; for root_lateral the pressure is the difference
p_pos - p_neg). Per joint, a least-squares line angle = k * pressure + b. The model's
own map is k = A r / K_b (bellow area x moment arm over the joint's stiffness) and
b = the rest angle (app/gripper/actuation.py `linear_maps`), so a fitted (k, b) sets
`JointParams.stiffness_nm_per_rad` and `rest_rad` with areas and moment arms kept.

A parameter file (`run.py calibrate joint_fit --out PARAMS.json`) holds the fit and
those overrides; `run.py --params PARAMS.json ...` puts it in the environment
(PARAMS_ENV, the file's text, so worker processes and Ray workers see it too), and
`active_params()` builds every gripper from it.
"""
from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from app.gripper.params import JOINTS_PER_FINGER, LARGE_BELLOW, SMALL_BELLOW, GripperParams

PARAMS_ENV = "BHG6_GRIPPER_PARAMS"
COLUMNS = ("joint", "pressure_kpa", "angle_deg")


class CalibrationError(ValueError):
    """A CSV or parameter file that cannot be used; one line for the user."""


def read_rows(path: str | Path) -> dict[str, list[tuple[float, float]]]:
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
            if missing:
                raise CalibrationError(f"{path}: missing column(s) {', '.join(missing)} (need {','.join(COLUMNS)})")
            rows: dict[str, list[tuple[float, float]]] = {}
            for line, row in enumerate(reader, start=2):
                joint = (row["joint"] or "").strip()
                if joint not in JOINTS_PER_FINGER:
                    raise CalibrationError(f"{path} line {line}: unknown joint {joint!r} "
                                           f"(one of {', '.join(JOINTS_PER_FINGER)})")
                try:
                    values = float(row["pressure_kpa"]), float(row["angle_deg"])
                except (TypeError, ValueError):
                    raise CalibrationError(f"{path} line {line}: pressure_kpa and angle_deg must be numbers") from None
                if not all(math.isfinite(v) for v in values):
                    raise CalibrationError(f"{path} line {line}: pressure_kpa and angle_deg must be finite")
                rows.setdefault(joint, []).append(values)
    except OSError as e:
        raise CalibrationError(f"cannot read {path}: {e.strerror}") from None
    if not rows:
        raise CalibrationError(f"{path}: no data rows")
    return rows


def fit_joint_maps(rows: dict[str, list[tuple[float, float]]]) -> dict[str, dict]:
    """Per joint: k (deg/kPa), b (deg), RMSE (deg), number of rows."""
    fits = {}
    for joint, points in rows.items():
        p, angle = np.array(points).T
        if len(points) < 2 or np.ptp(p) == 0:
            raise CalibrationError(f"joint {joint}: need at least two rows at different pressures to fit a line")
        k, b = np.polyfit(p, angle, 1)
        rmse = float(np.sqrt(np.mean((k * p + b - angle) ** 2)))
        fits[joint] = {"k_deg_per_kpa": float(k), "b_deg": float(b), "rmse_deg": rmse, "rows": len(points)}
    return fits


def _lever(params: GripperParams, joint: str) -> float:
    """Bellow area x moment arm (m^3) of the chamber driving `joint`."""
    g = params.geometry
    return {"tip": LARGE_BELLOW.area_m2 * g.tip_arm_m, "root_flexion": LARGE_BELLOW.area_m2 * g.root_flexion_arm_m,
            "root_lateral": SMALL_BELLOW.area_m2 * g.root_lateral_arm_m}[joint]


def joint_overrides(fits: dict[str, dict], base: GripperParams = GripperParams()) -> dict:
    """JointParams fields (stiffness, rest) that give the fitted maps; other joints keep the base's."""
    stiffness = dict(base.joints.stiffness_nm_per_rad)
    rest = dict(base.joints.rest_rad)
    for joint, fit in fits.items():
        k_rad_per_kpa = math.radians(fit["k_deg_per_kpa"])
        if k_rad_per_kpa <= 0:
            raise CalibrationError(f"joint {joint}: the fitted slope must be positive (more pressure, more angle)")
        stiffness[joint] = _lever(base, joint) * 1000.0 / k_rad_per_kpa
        rest[joint] = math.radians(fit["b_deg"])
    return {"stiffness_nm_per_rad": stiffness, "rest_rad": rest}


def params_with(overrides: dict, base: GripperParams = GripperParams()) -> GripperParams:
    return replace(base, joints=replace(base.joints, **overrides))


def load_params_file(path: str | Path) -> str:
    """The parameter file's text, checked (CalibrationError otherwise)."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise CalibrationError(f"--params: cannot read {path}: {e.strerror}") from None
    try:
        overrides = json.loads(text)["gripper"]["joints"]
        params_with({k: {j: float(v) for j, v in overrides[k].items()} for k in ("stiffness_nm_per_rad", "rest_rad")})
    except (json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError):
        raise CalibrationError(f"--params: {path} is not a parameter file from `run.py calibrate`") from None
    return text


def active_params() -> GripperParams:
    """The gripper parameters every scene and stand uses: the defaults, or those of the
    parameter file given with `--params` (PARAMS_ENV)."""
    text = os.environ.get(PARAMS_ENV)
    if not text:
        return GripperParams()
    overrides = json.loads(text)["gripper"]["joints"]
    return params_with({k: {j: float(v) for j, v in overrides[k].items()} for k in ("stiffness_nm_per_rad", "rest_rad")})
