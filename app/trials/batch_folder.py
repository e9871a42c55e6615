"""A batch's output folder: its records (`trials.jsonl`), its identity (`batch.json`)
and its summary (`summary.json`).

The identity says what the records are trials of: the task, the task file and its
content hash, the condition overrides, whether signals are kept, and the code that
ran them (a hash of the app's sources; the git commit too, when there is one) on
which physics engine (`app.engine`: PyPI's PyBullet or this project's build).
`--resume` continues a batch only with the same identity, so one summary never
mixes two experiments. A records file is refused rather than rewritten when any
line is not a trial record, except a torn last one (the start of a record: a batch
killed mid-write), which is dropped.
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
from pathlib import Path

from app.engine import engine_version
from app.gripper.calibration import PARAMS_ENV
from app.trials.records import TrialRecord

TRIALS_FILE = "trials.jsonl"
SUMMARY_FILE = "summary.json"
IDENTITY_FILE = "batch.json"
PROJECT_ROOT = Path(__file__).resolve().parents[2]
SOURCE_FOLDERS = ("app", "tasks", "planners")


class BatchSetupError(Exception):
    """The batch cannot start (output folder, resume mismatch); one line for the user."""


def code_version() -> str:
    """sha256 (first 16 hex digits) of every Python source of the app, tasks and planners."""
    digest = hashlib.sha256()
    for folder in SOURCE_FOLDERS:
        for path in sorted((PROJECT_ROOT / folder).rglob("*.py")):
            digest.update(str(path.relative_to(PROJECT_ROOT)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=PROJECT_ROOT, capture_output=True, text=True,
                             timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def batch_identity(task_name: str, task_file: str | None, overrides: dict, signals: bool) -> dict:
    file_hash = hashlib.sha256(Path(task_file).read_bytes()).hexdigest()[:16] if task_file else None
    params = os.environ.get(PARAMS_ENV)   # a calibrated gripper (--params)
    return {"task": task_name, "task_file": str(Path(task_file).resolve()) if task_file else None,
            "task_file_sha256": file_hash, "overrides": overrides, "signals": signals,
            "gripper_params_sha256": hashlib.sha256(params.encode()).hexdigest()[:16] if params else None,
            "code_version": code_version(), "engine": engine_version(), "git_commit": _git_commit()}


# What must match for --resume (the file's path and the git commit are for people).
MUST_MATCH = ("task", "task_file_sha256", "overrides", "signals", "gripper_params_sha256", "code_version", "engine")


def read_records(path: Path) -> tuple[list[TrialRecord], bool]:
    """Records in a trials.jsonl, and whether a torn last line had to be dropped.
    Raises BatchSetupError if any other line is not a trial record."""
    if not path.exists():
        return [], False
    lines = path.read_text().splitlines()
    records, torn = [], False
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            records.append(TrialRecord.from_dict(json.loads(line)))
        except (json.JSONDecodeError, TypeError, KeyError, AttributeError):
            # A batch killed mid-write leaves the start of a record (they begin with "task").
            if number < len(lines) or not line.startswith('{"task"'):
                raise BatchSetupError(f"{path} line {number} is not a trial record: refusing to touch "
                                      f"that file (choose another --out)") from None
            torn = True
    return records, torn


def prepare_folder(out_dir: Path, identity: dict, resume: bool) -> list[TrialRecord]:
    """Check the folder can hold this batch; the records already there (resume)."""
    path = out_dir / TRIALS_FILE
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        with open(path, "a"):
            pass
    except OSError as e:
        raise BatchSetupError(f"cannot write to --out {out_dir}: {e.strerror}") from None
    existing, torn = read_records(path)
    if existing and not resume:
        raise BatchSetupError(f"{path} already holds {len(existing)} trials: pass --resume to continue "
                              f"that batch, or choose another --out")
    other = {r.task for r in existing} - {identity["task"]}
    if other:
        raise BatchSetupError(f"{path} holds trials of task {', '.join(sorted(other))}, not {identity['task']}")
    saved_path = out_dir / IDENTITY_FILE
    if existing and saved_path.exists():
        saved = json.loads(saved_path.read_text())
        differ = [k for k in MUST_MATCH if saved.get(k) != identity[k]]
        if differ:
            what = ", ".join(f"{k} {saved.get(k)!r} there, {identity[k]!r} now" for k in differ)
            raise BatchSetupError(f"--resume: {out_dir} is a different batch ({what}); choose another --out")
    if torn:
        path.write_text("".join(r.to_json() + "\n" for r in existing))
    saved_path.write_text(json.dumps(identity, indent=2) + "\n")
    return existing
