"""The local backend of the trial pool: one fresh process per trial on this machine.

Every trial runs in a process forked from a server that has the app already
imported, so a trial starts in ~10 ms, sees no state left by an earlier trial, and
can crash (segfault, os._exit, runaway memory) without taking the batch down: its
record says so. The pool interface (`submit`, `ready`, `started`, `result`, `cancel`,
`close`, `capacity`) is what `app.trials.batch.run_jobs` drives; `app.trials.ray_pool`
is the same interface on a Ray cluster.
"""
from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection
import sys
import time

from app.trials.records import TrialRecord
from app.trials.registry import TaskRef
from app.trials.runner import run_trial


def _trial_process(conn, ref: TaskRef, seed: int, overrides: dict, signals: bool) -> None:  # runs in the worker
    record = run_trial(ref, seed, overrides, signals=signals).to_dict()
    try:
        conn.send(record)
        conn.close()
    except (BrokenPipeError, OSError):
        pass  # the batch was stopped: nobody is left to report to


def fresh_process_context():
    """Processes that start with the app imported and nothing simulated (a forkserver on Linux)."""
    if sys.platform.startswith("linux"):
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["app.trials.runner"])
        return ctx
    return mp.get_context("spawn")


class LocalPool:
    """Handles are the parent ends of the trials' result pipes."""

    def __init__(self, workers: int):
        self.capacity = workers
        self._ctx = fresh_process_context()
        self._procs: dict = {}   # handle -> process
        self._started: dict = {}  # handle -> time.monotonic() at its start

    def submit(self, ref: TaskRef, seed: int, overrides: dict, signals: bool):
        parent_end, child_end = self._ctx.Pipe(duplex=False)
        proc = self._ctx.Process(target=_trial_process, args=(child_end, ref, seed, overrides, signals), daemon=True)
        proc.start()
        child_end.close()  # so the parent sees EOF if the child dies
        self._procs[parent_end] = proc
        self._started[parent_end] = time.monotonic()
        return parent_end

    def ready(self, handles: list, timeout_s: float) -> list:
        return mp.connection.wait(handles, timeout=timeout_s)

    def started(self, handle) -> float | None:
        return self._started[handle]  # its process started when it was submitted

    def result(self, handle, task_name: str, seed: int) -> TrialRecord:
        self._started.pop(handle)
        proc = self._procs.pop(handle)
        try:
            record = TrialRecord.from_dict(handle.recv())
        except (EOFError, OSError):
            proc.join()
            return TrialRecord(task_name, seed, "error", False,
                               error=f"worker process died (exit code {proc.exitcode}) before reporting")
        proc.join()
        return record

    def cancel(self, handle) -> None:
        self._started.pop(handle)
        proc = self._procs.pop(handle)
        proc.kill()
        proc.join()

    def close(self) -> None:
        for proc in self._procs.values():
            proc.kill()
        self._procs.clear()
        self._started.clear()
