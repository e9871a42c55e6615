"""The Ray backend: the same records as the local pool, faults become records, resume,
a real head node with token authentication, Ctrl-C leaves no workers behind.

Every Ray here binds to 127.0.0.1 where Ray lets it (Ray 2.61 still reports the
machine's address for its node), keeps its token and temp dir in a temporary folder
(HOME, RAY_TMPDIR) and sends no usage statistics.
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from app.trials.batch import BatchSpec, run_batch
from app.trials.registry import TaskRef
from conftest import DATA, ROOT, run_cli

ray = pytest.importorskip("ray", reason="the cluster extra is not installed")
FLAKY = TaskRef(file=str(DATA / "flaky_task.py"))
RAY = str(Path(sys.executable).with_name("ray"))


@pytest.fixture(scope="module", autouse=True)
def ray_home():
    # Short: Ray's socket paths under it must stay within the 107-byte AF_UNIX limit.
    home = Path(tempfile.mkdtemp(prefix="ray-", dir="/tmp"))
    saved = {k: os.environ.get(k) for k in ("HOME", "RAY_TMPDIR", "RAY_USAGE_STATS_ENABLED", "RAY_ADDRESS")}
    os.environ.update(HOME=str(home), RAY_TMPDIR=str(home / "tmp"), RAY_USAGE_STATS_ENABLED="0")
    os.environ.pop("RAY_ADDRESS", None)
    (home / "tmp").mkdir()
    yield home
    shutil.rmtree(home, ignore_errors=True)
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _records(folder: Path) -> dict:
    return {r["seed"]: r for r in map(json.loads, (folder / "trials.jsonl").read_text().splitlines())}


def _without_wall_time(record: dict) -> dict:
    return {k: v for k, v in record.items() if k != "wall_time_s"}


def _ray_processes() -> set[int]:
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout.splitlines()[1:]
    return {int(line.split()[0]) for line in out
            if any(word in line for word in ("raylet", "gcs_server", "ray::", "ray/_private"))}


def test_ray_records_equal_the_local_pools_and_resume_runs_only_missing_seeds(tmp_path):
    run_batch(BatchSpec(TaskRef("reach"), "reach", [0, 1, 2, 3], tmp_path / "local", workers=2), progress=False)
    ray_dir = tmp_path / "ray"
    run_batch(BatchSpec(TaskRef("reach"), "reach", [0, 1], ray_dir, workers=2, backend="ray"), progress=False)
    first = _records(ray_dir)
    summary = run_batch(BatchSpec(TaskRef("reach"), "reach", [0, 1, 2, 3], ray_dir, workers=2, backend="ray",
                                  resume=True), progress=False)
    local, remote = _records(tmp_path / "local"), _records(ray_dir)
    assert len((ray_dir / "trials.jsonl").read_text().splitlines()) == 4   # seeds 0, 1 were not run again
    assert {s: remote[s] for s in (0, 1)} == first
    assert summary["trials"] == 4 and summary["successes"] == 4
    assert {s: _without_wall_time(r) for s, r in remote.items()} == {s: _without_wall_time(r) for s, r in local.items()}


def test_faults_on_ray_become_error_records_and_the_batch_goes_on(tmp_path):
    spec = BatchSpec(FLAKY, "flaky", [0, 1, 2, 4, 9], tmp_path, workers=2, backend="ray", wall_limit_s=25.0)
    summary = run_batch(spec, progress=False)
    records = _records(tmp_path)
    assert [records[s]["status"] for s in (0, 4)] == ["success", "success"]
    assert "deliberate failure" in records[1]["error"]
    assert "retried once" in records[2]["error"]                        # os._exit: the worker died twice
    assert "wall-time limit" in records[9]["error"]                     # the hang was cancelled
    assert summary["statuses"]["error"] == 3


SLOW_TASK = """
import time
import py_trees
from py_trees.common import Status
from app.task_api import Task, Verdict

class Wait(py_trees.behaviour.Behaviour):
    def update(self):
        time.sleep(6.0)  # wall-clock time, no simulated time
        return Status.SUCCESS

class Slow(Task):
    name = "slow"
    description = "Takes six seconds of wall time and succeeds."

    def build_tree(self, ctx):
        return Wait("wait")

    def judge(self, ctx):
        return Verdict(True, {})
"""


def test_a_trial_waiting_in_rays_queue_is_not_timed_out_for_waiting(tmp_path, monkeypatch):
    # Two trials offered to a one-CPU Ray (as `--workers` above a cluster's free CPUs): the
    # second waits ~8 s for the first one's CPU, then runs ~8 s, so a limit of 14 s from
    # submission would kill it; from its start it has 6 s to spare.
    from app.trials import batch
    from app.trials.ray_pool import RayPool

    def one_cpu_two_slots(backend, workers, address):
        pool = RayPool(1)
        pool.capacity = 2
        return pool

    monkeypatch.setattr(batch, "make_pool", one_cpu_two_slots)
    task_file = tmp_path / "slow_task.py"
    task_file.write_text(SLOW_TASK)
    records = batch.run_jobs(TaskRef(file=str(task_file)), "slow", [(0, {}), (1, {})], wall_limit_s=14.0)
    assert [r.status for r in records] == ["success", "success"], [r.error for r in records]


PRIORITY_TASK = """
import os
import py_trees
from app.task_api import Task, Verdict

class Priority(Task):
    name = "priority"
    description = "Reports its worker's niceness."

    def build_tree(self, ctx):
        return py_trees.behaviours.Success("nothing")

    def judge(self, ctx):
        return Verdict(True, {"niceness": float(os.nice(0))})
"""


def test_trials_on_a_local_ray_run_at_the_drivers_priority(tmp_path):
    # Ray's default puts its workers at nice 15, where any other load starves them into
    # the wall-time limit (seen: the test above failed beside the rest of the suite).
    task_file = tmp_path / "priority_task.py"
    task_file.write_text(PRIORITY_TASK)
    run_batch(BatchSpec(TaskRef(file=str(task_file)), "priority", [0], tmp_path / "out", backend="ray"),
              progress=False)
    record = _records(tmp_path / "out")[0]
    assert record["status"] == "success", record
    assert record["metrics"]["niceness"] == os.nice(0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_batch_on_a_head_node_with_its_token_and_a_driver_without_it_is_refused(tmp_path, ray_home):
    env = {**os.environ, "HOME": str(ray_home)}
    subprocess.run([RAY, "get-auth-token", "--generate"], env=env, capture_output=True, check=True, timeout=60)
    port = _free_port()
    head = subprocess.Popen([RAY, "start", "--head", "--block", "--port", str(port), "--node-ip-address", "127.0.0.1",
                             "--temp-dir", str(ray_home / "head"), "--include-dashboard", "false", "--num-cpus", "2"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.5)
        address = f"127.0.0.1:{port}"
        result = run_cli("reach", "--trials", "2", "--backend", "ray", "--address", address,
                         "--out", str(tmp_path / "out"), "--json", timeout=300)
        assert result.returncode == 0, result.stderr
        assert json.loads(result.stdout)["successes"] == 2
        wrong = tmp_path / "wrong_token"
        wrong.write_text("0" * 64)
        os.environ["RAY_AUTH_TOKEN_PATH"] = str(wrong)
        try:
            refused = run_cli("reach", "--trials", "2", "--backend", "ray", "--address", address,
                              "--out", str(tmp_path / "refused"), timeout=120)
        finally:
            del os.environ["RAY_AUTH_TOKEN_PATH"]
        assert refused.returncode == 2 and "token" in refused.stderr
        assert refused.stderr.startswith("run.py: error:") and refused.stderr.count("\n") == 1
    finally:   # only the process group started here: never `ray stop`, which ends every Ray on the machine
        os.killpg(head.pid, signal.SIGINT)
        try:
            head.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()


def test_ctrl_c_keeps_finished_records_and_leaves_no_ray_workers(tmp_path):
    before = _ray_processes()
    out = tmp_path / "out"
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    batch = subprocess.Popen([sys.executable, "run.py", "reach", "--trials", "40", "--backend", "ray", "--workers", "2",
                              "--out", str(out)], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not ((out / "trials.jsonl").exists()
                                               and (out / "trials.jsonl").read_text().count("\n") >= 2):
        time.sleep(0.5)
    batch.send_signal(signal.SIGINT)
    _, err = batch.communicate(timeout=60)
    assert batch.returncode == 130 and "interrupted" in err
    records = (out / "trials.jsonl").read_text().splitlines()
    assert 2 <= len(records) < 40 and all(json.loads(line)["status"] == "success" for line in records)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and _ray_processes() - before:
        time.sleep(0.5)
    assert not _ray_processes() - before


def test_without_ray_the_backend_asks_for_the_cluster_extra(tmp_path):
    hide_ray = ("import runpy, sys; sys.modules['ray'] = None; sys.argv = ['run.py'] + sys.argv[1:]; "
                "runpy.run_path('run.py', run_name='__main__')")
    result = subprocess.run([sys.executable, "-c", hide_ray, "reach", "--trials", "2", "--backend", "ray",
                             "--out", str(tmp_path / "out")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    assert "pip install -e '.[cluster]'" in result.stderr
