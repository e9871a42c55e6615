"""pass_towel: the giver's lateral swing carries the hanging towel's edge into the
receiver's open fingers with both arms still; with the lateral DOF pinned (the swing
commanded, the fingers unable to follow) the receiver catches nothing; the receiver's
pinch ends only when it opens."""
import math

import pytest

from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


@pytest.fixture(scope="module")
def passes():
    # Seeds 1 and 3 hand over; the task does on 29 of seeds 0-29 (README), so two seeds
    # picked blind may hold a failure.
    # Four jobs: two rounds on two workers (a swing_deg=0 job, the same claim as the
    # pinned DOF, was dropped to keep the suite inside its time budget).
    jobs = [(1, {}), (3, {}), (1, {"lateral_compliance": False}), (1, {"receiver_lets_go": True})]
    return run_jobs(TaskRef(name="pass_towel"), "pass_towel", jobs, workers=2)  # in job order


def test_the_swing_hands_the_towel_over_with_the_arms_still(passes):
    for record in passes[:2]:
        assert record.error is None and record.success, record.detail
        m = record.metrics
        assert m["receiver_holds"] == 1.0 and m["giver_holds"] == 0.0 and m["transferred_nodes"] >= 1
        assert m["lowest_node_height_m"] >= 0.10
        assert math.isfinite(m["max_arm_joint_motion_deg"]) and m["max_arm_joint_motion_deg"] < 0.5
        assert m["receiver_releases"] == 0.0


def test_with_the_lateral_dof_pinned_the_receiver_catches_nothing(passes):
    record = passes[2]
    assert record.error is None and not record.success
    assert record.metrics["receiver_holds"] == 0.0 and record.metrics["transferred_nodes"] == 0.0
    assert record.metrics["lowest_node_height_m"] < 0.05          # the giver let go: the towel is down


def test_the_receiver_lets_go_only_by_opening(passes):
    record = passes[3]
    assert record.error is None and not record.success
    assert record.metrics["receiver_releases"] == 1.0 and record.metrics["receiver_holds"] == 0.0
    assert record.metrics["lowest_node_height_m"] < 0.05
