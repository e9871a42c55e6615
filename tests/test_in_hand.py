"""In-hand manipulation by the lateral DOF, the arm still: a ball rotated in place or
carried sideways, a pen rolled about its axis (and lost when the swing outruns the pads);
the judges fail when the swing is too small, the lateral DOF is pinned, or the pen leans."""
import pytest

from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


@pytest.fixture(scope="module")
def ball():
    rotate, translate, small, pinned = run_jobs(TaskRef(name="roll_ball"), "roll_ball", [
        (0, {"motion": "rotate", "swing_deg": 25.0, "lateral_compliance": True}), (0, {"motion": "translate"}),
        (0, {"swing_deg": 5.0}), (0, {"lateral_compliance": False})], workers=2)   # in job order
    return {"rotate": rotate, "translate": translate, "small": small, "pinned": pinned}


@pytest.fixture(scope="module")
def pen():
    default, wide, off_centre = run_jobs(TaskRef(name="turn_pen"), "turn_pen", [
        (1, {"swing_deg": 4.5}), (1, {"swing_deg": 8.0}), (1, {"pen_x_offset_m": -0.003})], workers=2)
    return {4.5: default, 8.0: wide, "off_centre": off_centre}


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


def test_ball_judge_fails_with_too_small_a_swing_or_the_lateral_dof_pinned(ball):
    small, pinned = ball["small"], ball["pinned"]
    assert small.error is None and not small.success and abs(small.metrics["rotation_about_approach_deg"]) < 25.0
    assert pinned.error is None and not pinned.success and abs(pinned.metrics["rotation_about_approach_deg"]) < 5.0
    assert pinned.metrics["held"] and small.metrics["held"]   # held, but not turned: the judge says so


def test_pen_that_leans_over_in_the_pinch_fails(pen):
    r = pen["off_centre"]
    assert r.error is None and r.metrics["held"] and abs(r.metrics["roll_deg"]) >= 45.0
    assert r.metrics["tilt_deg"] > 10.0 and not r.success


def test_pen_is_lost_when_the_swing_outruns_the_pads(pen):
    # 8 deg moves each contact ~15 mm across a 22 mm wide pad: the pen no longer rolls
    # with the pads (seed 1, measured: still held, rolled 5 deg against 115 at 4.5 deg).
    assert not pen[8.0].success
