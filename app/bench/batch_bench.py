"""`run.py bench batch [TASK]`: batch throughput of each trial-pool backend, side by side.

The same seeds of one task (default `reach`) run on each backend in turn. For each:
the batch's wall time from the call to its last record (Ray's start-up included),
trials per minute, the mean trial wall time its records report, and the overhead
per trial: the worker time not spent inside a trial (`workers x elapsed - sum of
trial wall times`, over the trials), which is process start, imports, scheduling and
result transfer. Whether records agree across backends is reported too (they
should, up to wall time: same seed, same record).
"""
from __future__ import annotations

import time

from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


def bench_backend(ref: TaskRef, task_name: str, seeds: list[int], backend: str, workers: int) -> tuple[dict, list]:
    start = time.perf_counter()
    records = run_jobs(ref, task_name, [(s, {}) for s in seeds], workers, backend=backend)
    elapsed = time.perf_counter() - start
    inside = sum(r.wall_time_s for r in records)
    return {"backend": backend, "trials": len(records), "workers": workers, "elapsed_s": elapsed,
            "trials_per_minute": 60.0 * len(records) / elapsed, "mean_trial_wall_s": inside / len(records),
            "overhead_per_trial_s": max(0.0, (workers * elapsed - inside) / len(records)),
            "statuses": {s: sum(r.status == s for r in records) for s in sorted({r.status for r in records})}}, records


def run_batch_bench(task: str = "reach", trials: int = 8, backends=("local", "ray"), workers: int = 2) -> dict:
    ref = TaskRef(name=task)
    name = ref.load().name
    seeds = list(range(trials))
    results, by_backend = [], {}
    for backend in backends:
        summary, records = bench_backend(ref, name, seeds, backend, workers)
        results.append(summary)
        by_backend[backend] = {r.seed: {k: v for k, v in r.to_dict().items() if k != "wall_time_s"} for r in records}
    same = None
    if len(by_backend) > 1:
        first, *others = by_backend.values()
        same = all(other == first for other in others)
    return {"task": name, "trials": trials, "workers": workers, "backends": results, "records_identical": same}


def format_report(r: dict) -> str:
    lines = [f"{r['task']}: {r['trials']} trials on {r['workers']} workers per backend",
             f"{'backend':<8} {'elapsed s':>10} {'trials/min':>11} {'trial s':>8} {'overhead s/trial':>17}  statuses"]
    for b in r["backends"]:
        statuses = ", ".join(f"{k} {v}" for k, v in b["statuses"].items())
        lines.append(f"{b['backend']:<8} {b['elapsed_s']:10.1f} {b['trials_per_minute']:11.1f} "
                     f"{b['mean_trial_wall_s']:8.2f} {b['overhead_per_trial_s']:17.2f}  {statuses}")
    if r["records_identical"] is not None:
        lines.append("records identical across backends (up to wall time): "
                     + ("yes" if r["records_identical"] else "NO"))
    return "\n".join(lines)
