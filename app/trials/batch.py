"""Headless batches: many seeds of one task on a local pool of worker processes.

Every trial runs in a fresh process forked from a server that has the app already
imported, so a trial starts in ~10 ms, sees no state left by an earlier trial, and
can crash (segfault, os._exit, runaway memory) without taking the batch down: the
parent records it as an `error` and goes on. Each finished record is appended to
`trials.jsonl` and flushed at once, so stopping the batch loses only the trials in
flight; `resume` skips the seeds already recorded.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import multiprocessing.connection
import sys
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from app.trials.records import TrialRecord
from app.trials.registry import TaskRef
from app.trials.runner import run_trial
from app.trials.stats import summarise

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
    workers: int = 1
    resume: bool = False
    wall_limit_s: float = 600.0  # per trial; a hung trial is killed and recorded as an error
    signals: bool = False        # keep each trial's recorded signals in its record


def _trial_process(conn, ref: TaskRef, seed: int, overrides: dict, signals: bool) -> None:  # runs in the worker
    record = run_trial(ref, seed, overrides, signals=signals).to_dict()
    try:
        conn.send(record)
        conn.close()
    except (BrokenPipeError, OSError):
        pass  # the batch was stopped: nobody is left to report to


def _context():
    if sys.platform.startswith("linux"):
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["app.trials.runner"])
        return ctx
    return mp.get_context("spawn")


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
                        spec.wall_limit_s, keep, progress, spec.signals)


def run_jobs(ref: TaskRef, task_name: str, jobs: list[tuple[int, dict]], workers: int, wall_limit_s: float = 600.0,
             on_record=None, progress: bool = False, signals: bool = False) -> list[TrialRecord]:
    """Run trials (seed, condition overrides) on `workers` processes, one fresh process
    per trial; `on_record(record)` sees each record as soon as it is finished.
    `signals`: records keep the trials' recorded signals."""
    ctx = _context()
    todo = deque(jobs)
    running: dict = {}  # parent end of pipe -> (process, seed, start time)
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
            while todo and len(running) < workers:
                seed, overrides = todo.popleft()
                parent_end, child_end = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_trial_process, args=(child_end, ref, seed, overrides, signals),
                                   daemon=True)
                proc.start()
                child_end.close()  # so the parent sees EOF if the child dies
                running[parent_end] = (proc, seed, time.monotonic())
            for conn in mp.connection.wait(list(running), timeout=1.0):
                proc, seed, _ = running.pop(conn)
                keep(_collect(conn, proc, task_name, seed))
            now = time.monotonic()
            for conn, (proc, seed, start) in list(running.items()):
                if now - start > wall_limit_s:
                    proc.kill()
                    proc.join()
                    del running[conn]
                    keep(TrialRecord(task_name, seed, "error", False, wall_time_s=now - start,
                                     error=f"trial exceeded the wall-time limit of {wall_limit_s:g} s and was killed"))
    finally:
        for proc, _, _ in running.values():
            proc.kill()
        bar.close()
    return finished


def _collect(conn, proc, task_name: str, seed: int) -> TrialRecord:
    try:
        record = TrialRecord.from_dict(conn.recv())
    except (EOFError, OSError):
        proc.join()
        return TrialRecord(task_name, seed, "error", False,
                           error=f"worker process died (exit code {proc.exitcode}) before reporting")
    proc.join()
    return record
