"""`run.py bench trial TASK`: one trial's wall time, split where it goes.

The trial runs in this process exactly as `run.py TASK --seed S` runs it, once per
variant, one after the other; `app.profiling` sections split its wall time into
physics (`stepSimulation`), the robot's per-step models (pneumatics, torque law,
towel pinch and rest), planning (IK, OMPL, Cartesian lines, ruckig), perception
(camera, detection) and the rest (behaviour tree, Python, scene building).
Variants change one engine setting on the same seed, so their records can be
compared: `rest` is the default scene, `awake` the same with the towel never
put to sleep (`SceneConfig.towel_rest = None`). Each variant runs in a fresh process,
as a batch's trials do: PyPI's PyBullet keeps the order in which it visits cloth
contacts in one static variable, so a second trial in a process with cloth touching
cloth does not repeat the first (app/engine_edits.py, change 5).
"""
from __future__ import annotations

import dataclasses
from concurrent.futures import ProcessPoolExecutor

from app import profiling
from app.sim.world import WorldConfig
from app.trials.local_pool import fresh_process_context
from app.trials.registry import TaskRef
from app.trials.runner import run_trial

VARIANTS = {
    "rest": None,
    "awake": lambda config: dataclasses.replace(config, towel_rest=None),
}


def bench_trial(ref: TaskRef, seed: int, overrides: dict, variant: str) -> dict:
    profiling.reset()
    record = run_trial(ref, seed, overrides, scene_patch=VARIANTS[variant])
    split = profiling.totals()
    split["rest"] = max(0.0, record.wall_time_s - sum(split.values()))
    steps = round(record.sim_time_s / WorldConfig().physics_dt)
    return {"variant": variant, "status": record.status, "success": record.success,
            "wall_s": record.wall_time_s, "sim_s": record.sim_time_s,
            "realtime_factor": record.sim_time_s / record.wall_time_s if record.wall_time_s else 0.0,
            "split_s": split, "physics_ms_per_step": split["physics"] / steps * 1e3 if steps else 0.0,
            "metrics": record.metrics, "error": record.error}


def run_trial_bench(ref: TaskRef, seed: int, overrides: dict, variants=("rest", "awake")) -> dict:
    runs = []
    for variant in variants:   # one after the other, each in a process of its own
        with ProcessPoolExecutor(1, mp_context=fresh_process_context()) as pool:
            runs.append(pool.submit(bench_trial, ref, seed, overrides, variant).result())
    return {"task": ref.name or str(ref.file), "seed": seed, "overrides": overrides, "runs": runs}


def format_report(r: dict) -> str:
    parts = ["physics", "robot_models", "planning", "perception", "rest"]
    lines = [f"{r['task']} seed {r['seed']}: wall time split, seconds (physics per 480 Hz step in ms)",
             f"{'variant':<8} {'status':<8} {'wall':>6} {'sim':>6} {'x real':>7} "
             + " ".join(f"{p:>12}" for p in parts) + f" {'ms/step':>8}"]
    for run in r["runs"]:
        s = run["split_s"]
        lines.append(f"{run['variant']:<8} {run['status']:<8} {run['wall_s']:6.1f} {run['sim_s']:6.1f}"
                     f" {run['realtime_factor']:7.2f} " + " ".join(f"{s[p]:12.2f}" for p in parts)
                     + f" {run['physics_ms_per_step']:8.3f}")
    return "\n".join(lines)
