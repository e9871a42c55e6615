"""In-hand manipulation by the lateral DOF, the arm still: a ball rotated in place or
carried sideways, a pen rolled about its axis (and lost when the swing outruns the pads)."""
import pytest

from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


@pytest.fixture(scope="module")
def ball():
    jobs = [(0, {"motion": "rotate"}), (0, {"motion": "translate"})]
    return {r.conditions["motion"]: r for r in run_jobs(TaskRef(name="roll_ball"), "roll_ball", jobs, workers=2)}


@pytest.fixture(scope="module")
def pen():
    jobs = [(0, {}), (0, {"swing_deg": 8.0})]
    return {r.conditions["swing_deg"]: r for r in run_jobs(TaskRef(name="turn_pen"), "turn_pen", jobs, workers=2)}


def test_opposite_swings_turn_the_ball_in_place(ball):
    r = ball["rotate"]
    assert r.error is None and r.success
    assert abs(r.metrics["rotation_about_approach_deg"]) >= 25.0
    assert abs(r.metrics["translation_mm"]) < 5.0
    assert r.metrics["max_arm_joint_motion_deg"] < 0.5


def test_same_direction_swings_carry_the_ball_sideways(ball):
    r = ball["translate"]
    assert r.error is None and r.success
    assert r.metrics["translation_mm"] >= 20.0
    assert abs(r.metrics["rotation_about_approach_deg"]) < 5.0


def test_pen_rolls_about_its_own_axis_and_stays_upright(pen):
    r = pen[4.5]
    assert r.error is None and r.success
    assert abs(r.metrics["roll_deg"]) >= 45.0 and r.metrics["tilt_deg"] < 10.0
    assert r.metrics["max_arm_joint_motion_deg"] < 0.5


def test_pen_is_lost_when_the_swing_outruns_the_pads(pen):
    # 8 deg moves each contact ~15 mm across a 22 mm wide pad: the pinch slips off.
    assert not pen[8.0].success
