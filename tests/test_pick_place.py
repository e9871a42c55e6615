"""pick_place: the prop and grasp building blocks pick a block and put it down 10 cm
away; physics decides failures: a block wider than the open fingers is never
grasped, one too heavy for the pads' friction stays on the table."""
import pytest

from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


@pytest.fixture(scope="module")
def records():
    jobs = [(1, {}), (2, {}), (1, {"block_width_m": 0.25}), (1, {"block_mass_kg": 2.0})]
    return run_jobs(TaskRef(name="pick_place"), "pick_place", jobs, workers=2, signals=True)   # in job order


def test_block_is_carried_and_put_down_on_target_on_two_seeds(records):
    for r in records[:2]:
        assert r.status == "success", (r.seed, r.detail, r.error, r.metrics)
        assert r.metrics["miss_m"] < 0.015 and r.metrics["highest_lift_m"] > 0.05
        assert not r.metrics["touching_gripper"]


def test_block_wider_than_the_open_fingers_is_not_picked(records):
    r = records[2]
    assert r.status == "failure" and r.error is None
    assert r.metrics["highest_lift_m"] < 0.005 and r.metrics["miss_m"] > 0.05


def test_block_too_heavy_for_the_pad_friction_stays_on_the_table(records):
    r = records[3]
    assert r.status == "failure" and r.error is None
    assert r.metrics["highest_lift_m"] < 0.005   # the fingers slid up its sides: nothing welds it


def test_signals_are_in_the_record_only_when_asked(records):
    series = records[0].signals["block_lift_m"]
    assert len(series["t"]) == len(series["v"]) > 100
    assert max(series["v"]) == pytest.approx(records[0].metrics["highest_lift_m"])
    plain = run_jobs(TaskRef(name="pick_place"), "pick_place", [(1, {})], workers=1)[0]
    assert plain.signals is None and "signals" not in plain.to_dict()
    assert plain.metrics == records[0].metrics   # recording them changes nothing
