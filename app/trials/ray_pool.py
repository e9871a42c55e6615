"""The Ray backend of the trial pool: each trial a Ray task in a fresh worker process.

Same interface as `app.trials.local_pool.LocalPool`, so batches, experiments,
`--resume`, the progress bar and the summary work unchanged. A trial is a task with
`num_cpus=1` (one trial per core) and `max_calls=1` (its worker process exits
afterwards: no state carries over, as locally); it runs `run_trial` with the same
seed, so it gives the same record as the local pool up to wall time. A worker
killed mid-trial (its node lost, os._exit, a segfault) is retried once by Ray, then
recorded as an `error`; a trial past the wall-time limit is cancelled (its worker
process killed). The limit counts from the trial's start on its worker, not from its
submission: each task is a streaming generator that yields a start marker before the
trial, so a trial that waits in Ray's queue (more trials than free CPUs, nodes still
joining, a runtime environment being set up) is not timed out for waiting. A task file
given with `--task-file` travels with each trial as text, so the cluster's nodes need
not have it.

Connecting: `address` (default: `RAY_ADDRESS`) joins a running cluster, shipping
this project's code to it as the job's `working_dir` (every node still needs the
dependencies installed: `pip install -e '.[cluster]'`); without one, a local Ray
instance is started for the batch and shut down after it, which ends every worker
it started; its workers run at the driver's own priority (Ray's default lowers
theirs). Ray's token authentication stays on: a cluster refuses a driver without
its token (`~/.ray/auth_token`, or the file `RAY_AUTH_TOKEN_PATH` names).
"""
from __future__ import annotations

import logging
import os
import tempfile
import time
from pathlib import Path

from app.gripper.calibration import PARAMS_ENV
from app.native_output import silenced
from app.trials.records import TrialRecord
from app.trials.registry import TaskRef

PROJECT_ROOT = Path(__file__).resolve().parents[2]
# Not shipped to a cluster: results, caches the nodes rebuild, the virtual environment.
UPLOAD_EXCLUDES = [".git", ".venv", "results", "assets/generated", "__pycache__", "*.mp4", "*.png"]


class RaySetupError(Exception):
    """Ray is missing or the cluster cannot be joined; one line for the user."""


def _ray():
    try:
        import ray
    except ImportError:
        raise RaySetupError("--backend ray needs Ray: pip install -e '.[cluster]'") from None
    return ray


STARTED = "started"  # the first thing a trial's task yields: it has a worker and begins


def _ray_trial(name: str | None, file_name: str | None, source: str | None, seed: int, overrides: dict,
               signals: bool):
    """Runs in the Ray worker: yields STARTED, then the trial's record as a dict."""
    yield STARTED
    from app.trials.runner import run_trial
    if source is None:
        yield run_trial(TaskRef(name=name), seed, overrides, signals=signals).to_dict()
        return
    with tempfile.TemporaryDirectory(prefix="bhg6-task-") as folder:
        path = Path(folder) / file_name
        path.write_text(source)
        yield run_trial(TaskRef(file=str(path)), seed, overrides, signals=signals).to_dict()


class RayPool:
    """Handles are the trials' Ray object-reference generators (start marker, then record)."""

    def __init__(self, workers: int | None, address: str | None = None):
        ray = self.ray = _ray()
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage reports over the network
        os.environ.setdefault("RAY_BACKEND_LOG_LEVEL", "error")  # the C++ core's warnings stay off the terminal
        address = address or os.environ.get("RAY_ADDRESS") or None
        quiet = dict(log_to_driver=False, logging_level=logging.ERROR, configure_logging=True)
        try:
            # Ray's C++ core logs connection warnings to fd 2 while it connects (before any log
            # setting applies); our own one-line error says what failed.
            with silenced((2,)):
                if address:
                    env = {PARAMS_ENV: os.environ[PARAMS_ENV]} if os.environ.get(PARAMS_ENV) else {}
                    ray.init(address=address, runtime_env={"working_dir": str(PROJECT_ROOT),
                                                           "excludes": UPLOAD_EXCLUDES, "env_vars": env}, **quiet)
                else:
                    # Ray starts its workers at nice 15: beside any other load here (a local
                    # pool, the test suite) a trial got ~3% of a core and hit the wall-time
                    # limit (an import of 1.5 s took 37 s beside two busy processes).
                    ray.init(num_cpus=workers or os.cpu_count() or 1, _node_ip_address="127.0.0.1",
                             include_dashboard=False, _system_config={"worker_niceness": 0}, **quiet)
        except ray.exceptions.AuthenticationError:
            raise RaySetupError(f"the Ray cluster at {address} refused this driver's token: copy the head node's "
                                f"`ray get-auth-token` into ~/.ray/auth_token (or RAY_AUTH_TOKEN_PATH)") from None
        except (OSError, RuntimeError, ValueError) as e:
            first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise RaySetupError(f"cannot start or join Ray at {address or 'a local instance'}: {first}") from None
        self.capacity = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = ray.remote(num_cpus=1, max_calls=1, max_retries=1, retry_exceptions=False)(_ray_trial)
        self._sources: dict[str, str] = {}
        self._started: dict = {}  # handle -> time.monotonic() when its start marker arrived
        self._failed: dict = {}   # handle -> the Ray error that ended it before its marker

    def submit(self, ref: TaskRef, seed: int, overrides: dict, signals: bool):
        source = None
        if ref.file:
            source = self._sources.setdefault(ref.file, Path(ref.file).read_text())
        file_name = Path(ref.file).name if ref.file else None
        return self._remote.remote(ref.name, file_name, source, seed, overrides, signals)

    def ready(self, handles: list, timeout_s: float) -> list:
        """The handles whose record (or final error) is ready, waiting up to timeout_s;
        start markers that arrive meanwhile are noted for `started`."""
        deadline = time.monotonic() + timeout_s
        while handles:
            arrived = self.ray.wait(handles, num_returns=1, timeout=max(0.0, deadline - time.monotonic()))[0]
            if arrived:
                rest = [h for h in handles if h not in arrived]
                arrived += self.ray.wait(rest, num_returns=len(rest), timeout=0)[0] if rest else []
            done = [h for h in arrived if h in self._started or h in self._failed]
            for handle in [h for h in arrived if h not in done]:  # what arrived is its start marker
                try:
                    self.ray.get(next(handle))
                    self._started[handle] = time.monotonic()
                except self.ray.exceptions.RayError as e:  # died (twice) before it could start
                    self._failed[handle] = e
                    done.append(handle)
            if done or time.monotonic() >= deadline:
                return done
        return []

    def started(self, handle) -> float | None:
        """When the trial began on its worker (time.monotonic()), or None while it waits."""
        return self._started.get(handle)

    def result(self, handle, task_name: str, seed: int) -> TrialRecord:
        self._started.pop(handle, None)
        error = self._failed.pop(handle, None)
        try:
            if error is None:
                return TrialRecord.from_dict(self.ray.get(next(handle)))
        except self.ray.exceptions.RayError as e:  # the worker died twice, its node was lost, ...
            error = e
        first = str(error).strip().splitlines()[0] if str(error).strip() else ""
        return TrialRecord(task_name, seed, "error", False,
                           error=f"Ray worker died before reporting (retried once): {type(error).__name__}: {first}")

    def cancel(self, handle) -> None:
        self._started.pop(handle, None)
        self._failed.pop(handle, None)
        self.ray.cancel(handle, force=True)  # kills the worker process running it

    def close(self) -> None:
        self.ray.shutdown()
