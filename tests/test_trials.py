import json

import pytest

from app.engine import engine_version
from app.trials.batch import BatchSetupError, BatchSpec, run_batch
from app.trials.batch_folder import read_records
from app.trials.registry import TaskRef
from app.trials.runner import run_trial
from app.trials.stats import wilson_interval
from conftest import DATA

FLAKY = TaskRef(file=str(DATA / "flaky_task.py"))
SAME = ("status", "success", "metrics", "conditions", "sim_time_s", "error")


def test_reach_trial_succeeds_with_small_errors():
    record = run_trial(TaskRef("reach"), seed=0)
    assert record.status == "success" and record.success
    for side in ("left", "right"):
        assert record.metrics[f"{side}_position_error_mm"] < 5.0
        assert record.metrics[f"{side}_angle_error_deg"] < 3.0
    assert 0 < record.sim_time_s < 10


def test_reach_fails_honestly_when_the_arms_cannot_get_there_in_time(monkeypatch):
    from tasks.reach import Reach
    monkeypatch.setattr(Reach, "time_limit_s", 0.3)
    record = run_trial(TaskRef("reach"), seed=0)
    assert record.status == "timeout" and not record.success
    assert "was running" in record.detail
    assert record.metrics["left_position_error_mm"] > 5.0  # judged from where the arm really is


def test_errors_inside_a_trial_become_error_records():
    raised = run_trial(FLAKY, seed=1)
    assert raised.status == "error" and "deliberate failure in seed 1" in raised.error
    exploded = run_trial(FLAKY, seed=3)
    assert exploded.status == "error" and exploded.error.startswith("PhysicsError")
    fine = run_trial(FLAKY, seed=0)
    assert fine.status == "success"


def test_batch_survives_exceptions_explosions_and_dead_workers(tmp_path):
    spec = BatchSpec(FLAKY, "flaky", [0, 1, 2, 3, 4], tmp_path, workers=2)
    summary = run_batch(spec, progress=False)
    records = {r.seed: r for r in read_records(tmp_path / "trials.jsonl")[0]}
    assert sorted(records) == [0, 1, 2, 3, 4]
    assert records[2].status == "error" and "worker process died (exit code 7)" in records[2].error
    assert summary["statuses"] == {"success": 2, "failure": 0, "timeout": 0, "error": 3}
    assert json.loads((tmp_path / "summary.json").read_text()) == summary


def test_same_seed_same_record_whichever_worker_and_order(tmp_path):
    seeds = [0, 1, 2, 3]
    run_batch(BatchSpec(TaskRef("reach"), "reach", seeds, tmp_path, workers=2), progress=False)
    pooled = {r.seed: r for r in read_records(tmp_path / "trials.jsonl")[0]}
    for seed in reversed(seeds):  # in this process, after other trials ran in it
        local = run_trial(TaskRef("reach"), seed)
        assert {k: getattr(local, k) for k in SAME} == {k: getattr(pooled[seed], k) for k in SAME}


def test_resume_runs_only_missing_seeds_and_survives_a_torn_line(tmp_path):
    run_batch(BatchSpec(FLAKY, "flaky", [0, 4], tmp_path, workers=2), progress=False)
    with open(tmp_path / "trials.jsonl", "a") as f:
        f.write('{"task": "flaky", "seed": 9, "sta')  # a batch killed mid-write
    with pytest.raises(BatchSetupError, match="--resume"):
        run_batch(BatchSpec(FLAKY, "flaky", [0, 4, 5], tmp_path, workers=2), progress=False)
    summary = run_batch(BatchSpec(FLAKY, "flaky", [0, 4, 5, 6], tmp_path, workers=2, resume=True),
                        progress=False)
    records, torn = read_records(tmp_path / "trials.jsonl")
    assert not torn and sorted(r.seed for r in records) == [0, 4, 5, 6]
    assert summary["trials"] == 4 and summary["successes"] == 4


def test_resume_refuses_a_folder_of_another_task(tmp_path):
    run_batch(BatchSpec(FLAKY, "flaky", [0], tmp_path, workers=1), progress=False)
    with pytest.raises(BatchSetupError, match="holds trials of task flaky"):
        run_batch(BatchSpec(TaskRef("reach"), "reach", [0], tmp_path, resume=True), progress=False)


def test_resume_refuses_a_batch_with_other_overrides_or_another_task_file(tmp_path):
    run_batch(BatchSpec(TaskRef("reach"), "reach", [0], tmp_path, workers=1), progress=False)
    with pytest.raises(BatchSetupError, match="different batch.*overrides"):
        run_batch(BatchSpec(TaskRef("reach"), "reach", [0, 1], tmp_path, {"left_z": 1.1}, resume=True),
                  progress=False)
    changed = tmp_path / "flaky_copy.py"
    changed.write_text((DATA / "flaky_task.py").read_text())
    run_batch(BatchSpec(TaskRef(file=str(changed)), "flaky", [0], tmp_path / "f", workers=1), progress=False)
    changed.write_text(changed.read_text() + "\n# edited\n")
    with pytest.raises(BatchSetupError, match="task_file_sha256"):
        run_batch(BatchSpec(TaskRef(file=str(changed)), "flaky", [0, 4], tmp_path / "f", resume=True),
                  progress=False)
    assert len((tmp_path / "trials.jsonl").read_text().splitlines()) == 1   # nothing ran, nothing was mixed in


def test_resume_refuses_a_batch_that_ran_on_another_physics_engine(tmp_path):
    run_batch(BatchSpec(TaskRef("reach"), "reach", [0], tmp_path, workers=1), progress=False)
    identity = json.loads((tmp_path / "batch.json").read_text())
    assert identity["engine"] == engine_version()
    identity["engine"] = "3.2.7+another.build"   # as if run before the engine was swapped
    (tmp_path / "batch.json").write_text(json.dumps(identity))
    with pytest.raises(BatchSetupError, match="different batch.*engine"):
        run_batch(BatchSpec(TaskRef("reach"), "reach", [0, 1], tmp_path, resume=True), progress=False)
    assert len((tmp_path / "trials.jsonl").read_text().splitlines()) == 1


def test_a_records_file_with_lines_that_are_not_records_is_refused_untouched(tmp_path):
    (tmp_path / "trials.jsonl").write_text("garbage\n")
    with pytest.raises(BatchSetupError, match="line 1 is not a trial record"):
        run_batch(BatchSpec(TaskRef("reach"), "reach", [0], tmp_path, resume=True), progress=False)
    assert (tmp_path / "trials.jsonl").read_text() == "garbage\n"


def test_wilson_interval_matches_known_values():
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4) and high == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(10, 10)[1] == 1.0 and wilson_interval(0, 10)[0] == 0.0


def test_numpy_takes_one_numeric_path_on_every_avx2_x86_machine():
    """Same seed, same outcome on any worker: OpenBLAS's CPU-chosen kernels round
    differently (turn_pen seed 0 rolled 2.4 or 16.5 deg), and so do numpy's AVX-512
    exp and log (fold_towel seed 1 scored 0.825 instead of 0.812), so `app` fixes both
    to the AVX2 path before numpy loads; a user's own choice stands."""
    import os
    import subprocess
    import sys
    import app
    if not app.cpu_runs_haswell_kernels():
        pytest.skip("an x86 CPU with AVX2 and FMA")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    bits = ("import hashlib, numpy as np; x = np.linspace(0.01, 20.0, 100003); "
            "print(hashlib.md5(np.exp(-x).tobytes() + np.log(x).tobytes()).hexdigest())")

    def run(code, **extra):
        return subprocess.run([sys.executable, "-c", code], env={**env, **extra}, capture_output=True, text=True,
                              check=True).stdout.strip()
    chosen = "import app, os, numpy; print(os.environ['OPENBLAS_CORETYPE'], os.environ['NPY_DISABLE_CPU_FEATURES'])"
    assert run(chosen) == f"Haswell {app._numpy_avx512_targets()}"
    # The bits numpy computes under `app` are those of a process told the AVX2 path outright.
    assert run("import app; " + bits) == run(bits, NPY_DISABLE_CPU_FEATURES=app._numpy_avx512_targets())
    assert run(chosen, OPENBLAS_CORETYPE="Zen", NPY_DISABLE_CPU_FEATURES="AVX512_SPR") == "Zen AVX512_SPR"
    # numpy loaded first keeps the CPU's kernels, and a script that does so is told.
    def warnings_of(code):
        return subprocess.run([sys.executable, "-W", "always", "-c", code], env=env, capture_output=True, text=True,
                              check=True).stderr
    assert "numpy was imported before app" in warnings_of("import numpy, app")
    assert "numpy was imported" not in warnings_of("import app, numpy")
