"""Headless batches: many seeds of one task on a pool of trial workers.

`run_jobs` drives a pool backend: `local` (app/trials/local_pool.py, one fresh
process per trial on this machine) or `ray` (app/trials/ray_pool.py, one fresh Ray
worker process per trial on a cluster). Either way a trial that crashes its worker
is recorded as an `error` and the batch goes on, and one still running after the
wall-time limit is cancelled and recorded as an error. Each finished record is
appended to `trials.jsonl` and flushed at once, so stopping the batch loses only
the trials in flight; `resume` skips the seeds already recorded.
"""
from __future__ import annotations

import json
import os
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from app.trials.batch_folder import SUMMARY_FILE, TRIALS_FILE, BatchSetupError, batch_identity, prepare_folder
from app.trials.local_pool import LocalPool
from app.trials.records import TrialRecord
from app.trials.registry import TaskRef
from app.trials.stats import summarise

BACKENDS = ("local", "ray")


@dataclass
class BatchSpec:
    ref: TaskRef
    task_name: str
    seeds: list[int]
    out_dir: Path
    overrides: dict = field(default_factory=dict)
    workers: int | None = 1      # concurrent trials (None: every CPU of the machine or cluster)
    resume: bool = False
    wall_limit_s: float = 600.0  # per trial; a hung trial is killed and recorded as an error
    signals: bool = False        # keep each trial's recorded signals in its record
    backend: str = "local"       # one of BACKENDS
    address: str | None = None   # ray: the cluster (default RAY_ADDRESS, else a local Ray instance)


def run_batch(spec: BatchSpec, progress: bool = True) -> dict:
    identity = batch_identity(spec.task_name, spec.ref.file, spec.overrides, spec.signals)
    existing = prepare_folder(spec.out_dir, identity, spec.resume)
    done = {r.seed for r in existing}
    todo = deque(s for s in spec.seeds if s not in done)
    new_records = _run_pool(spec, todo, progress)
    by_seed = {r.seed: r for r in existing + new_records}
    summary = summarise(spec.task_name, [by_seed[s] for s in spec.seeds if s in by_seed])
    (spec.out_dir / SUMMARY_FILE).write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _run_pool(spec: BatchSpec, todo: deque, progress: bool) -> list[TrialRecord]:
    with open(spec.out_dir / TRIALS_FILE, "a") as out:
        def keep(record: TrialRecord) -> None:
            out.write(record.to_json() + "\n")
            out.flush()

        return run_jobs(spec.ref, spec.task_name, [(seed, spec.overrides) for seed in todo], spec.workers,
                        spec.wall_limit_s, keep, progress, spec.signals, spec.backend, spec.address)


def make_pool(backend: str, workers: int | None, address: str | None = None):
    """The pool behind `run_jobs`. `workers`: concurrent trials (default: this
    machine's CPUs locally, the cluster's CPUs on Ray)."""
    if backend == "ray":
        from app.trials.ray_pool import RayPool, RaySetupError
        try:
            return RayPool(workers, address)
        except RaySetupError as e:
            raise BatchSetupError(str(e)) from None
    if backend != "local":
        raise BatchSetupError(f"unknown backend '{backend}' (available: {', '.join(BACKENDS)})")
    if address is not None:
        raise BatchSetupError("--address is for --backend ray")
    return LocalPool(workers or os.cpu_count() or 1)


def run_jobs(ref: TaskRef, task_name: str, jobs: list[tuple[int, dict]], workers: int | None = None,
             wall_limit_s: float = 600.0, on_record=None, progress: bool = False, signals: bool = False,
             backend: str = "local", address: str | None = None) -> list[TrialRecord]:
    """Run trials (seed, condition overrides) on a pool, one fresh worker process per
    trial; `on_record(record)` sees each record as soon as it is finished. Returns the
    records in job order. `signals`: records keep the trials' recorded signals. A trial
    running longer than `wall_limit_s` since it started on its worker (not since it was
    submitted: on Ray it may wait in a queue first) is killed and recorded as an error."""
    pool = make_pool(backend, workers, address)
    todo = deque(enumerate(jobs))
    running: dict = {}  # pool handle -> (job index, seed)
    finished: dict[int, TrialRecord] = {}
    bar = tqdm(total=len(todo), desc=task_name, unit="trial", disable=True if not progress else None,
               file=sys.stderr)

    def keep(index: int, record: TrialRecord) -> None:
        if on_record is not None:
            on_record(record)
        finished[index] = record
        bar.update(1)

    try:
        while todo or running:
            while todo and len(running) < pool.capacity:
                index, (seed, overrides) = todo.popleft()
                running[pool.submit(ref, seed, overrides, signals)] = (index, seed)
            for handle in pool.ready(list(running), 1.0):
                index, seed = running.pop(handle)
                keep(index, pool.result(handle, task_name, seed))
            now = time.monotonic()
            for handle, (index, seed) in list(running.items()):
                start = pool.started(handle)  # None while it waits for a worker (Ray's queue)
                if start is not None and now - start > wall_limit_s:
                    pool.cancel(handle)
                    del running[handle]
                    keep(index, TrialRecord(task_name, seed, "error", False, wall_time_s=now - start,
                                            error=f"trial exceeded the wall-time limit of {wall_limit_s:g} s "
                                                  f"and was killed"))
    finally:
        for handle in running:
            pool.cancel(handle)
        pool.close()
        bar.close()
    return [finished[i] for i in sorted(finished)]
