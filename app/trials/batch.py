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

from app.trials.local_pool import LocalPool
from app.trials.records import TrialRecord
from app.trials.registry import TaskRef
from app.trials.stats import summarise

BACKENDS = ("local", "ray")

TRIALS_FILE = "trials.jsonl"
SUMMARY_FILE = "summary.json"


class BatchSetupError(Exception):
    """The batch cannot start (output folder, resume mismatch); one line for the user."""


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


def read_records(path: Path) -> tuple[list[TrialRecord], bool]:
    """Records in a trials.jsonl, and whether a torn last line had to be dropped."""
    records, torn = [], False
    if not path.exists():
        return records, torn
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        try:
            records.append(TrialRecord.from_dict(json.loads(line)))
        except (json.JSONDecodeError, TypeError, KeyError):
            torn = True  # a batch killed mid-write leaves a partial line
    return records, torn


def _prepare_output(spec: BatchSpec) -> list[TrialRecord]:
    path = spec.out_dir / TRIALS_FILE
    try:
        spec.out_dir.mkdir(parents=True, exist_ok=True)
        with open(path, "a"):
            pass
    except OSError as e:
        raise BatchSetupError(f"cannot write to --out {spec.out_dir}: {e.strerror}") from None
    existing, torn = read_records(path)
    if existing and not spec.resume:
        raise BatchSetupError(f"{path} already holds {len(existing)} trials: pass --resume to continue "
                              f"that batch, or choose another --out")
    other = {r.task for r in existing} - {spec.task_name}
    if other:
        raise BatchSetupError(f"{path} holds trials of task {', '.join(sorted(other))}, not {spec.task_name}")
    if torn:
        path.write_text("".join(r.to_json() + "\n" for r in existing))
    return existing


def run_batch(spec: BatchSpec, progress: bool = True) -> dict:
    existing = _prepare_output(spec)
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
    trial; `on_record(record)` sees each record as soon as it is finished (records
    come back in that order). `signals`: records keep the trials' recorded signals."""
    pool = make_pool(backend, workers, address)
    todo = deque(jobs)
    running: dict = {}  # pool handle -> (seed, start time)
    finished: list[TrialRecord] = []
    bar = tqdm(total=len(todo), desc=task_name, unit="trial", disable=True if not progress else None,
               file=sys.stderr)

    def keep(record: TrialRecord) -> None:
        if on_record is not None:
            on_record(record)
        finished.append(record)
        bar.update(1)

    try:
        while todo or running:
            while todo and len(running) < pool.capacity:
                seed, overrides = todo.popleft()
                running[pool.submit(ref, seed, overrides, signals)] = (seed, time.monotonic())
            for handle in pool.ready(list(running), 1.0):
                seed, _ = running.pop(handle)
                keep(pool.result(handle, task_name, seed))
            now = time.monotonic()
            for handle, (seed, start) in list(running.items()):
                if now - start > wall_limit_s:
                    pool.cancel(handle)
                    del running[handle]
                    keep(TrialRecord(task_name, seed, "error", False, wall_time_s=now - start,
                                     error=f"trial exceeded the wall-time limit of {wall_limit_s:g} s and was killed"))
    finally:
        for handle in running:
            pool.cancel(handle)
        pool.close()
        bar.close()
    return finished
