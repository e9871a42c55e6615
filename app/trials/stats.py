"""Batch summary statistics."""
from __future__ import annotations

import math
import statistics
from typing import Iterable

from app.trials.records import STATUSES, TrialRecord


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval for a binomial proportion (good at small n and near 0/1)."""
    if trials == 0:
        return 0.0, 1.0
    phat = successes / trials
    denom = 1 + z * z / trials
    centre = (phat + z * z / (2 * trials)) / denom
    half = z * math.sqrt(phat * (1 - phat) / trials + z * z / (4 * trials * trials)) / denom
    # At 0 or n successes the bound is exactly 0 or 1; say so rather than 0.9999999.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def summarise(task: str, records: Iterable[TrialRecord]) -> dict:
    records = list(records)
    n = len(records)
    successes = sum(r.success for r in records)
    low, high = wilson_interval(successes, n)
    return {
        "task": task,
        "trials": n,
        "successes": successes,
        "success_rate": successes / n if n else 0.0,
        "ci95_low": low,
        "ci95_high": high,
        "statuses": {s: sum(r.status == s for r in records) for s in STATUSES},
        "median_wall_time_s": statistics.median(r.wall_time_s for r in records) if n else 0.0,
    }
