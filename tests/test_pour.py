"""Pour: the lateral finger swing alone empties the cup into the target; the arm
holds still; with the lateral DOF pinned nothing is poured."""
import math

import numpy as np
import pybullet as p
import pytest

from app.sim.props import Prop
from app.sim.vessels import ContainerSpec, CupSpec, LiquidSpec, body_positions, cup_tilt_deg, fill_cup, inside_container
from app.spatial import Pose
from app.trials.batch import run_jobs
from app.trials.registry import TaskRef


def _cup(world, spec):
    return Prop("cup", spec.build(world.cid, Pose((0.0, 0.0, 0.0))), spec, world.cid)


def test_container_counts_only_points_inside_its_walls_and_below_its_rim():
    spec = ContainerSpec(inner_half_m=(0.08, 0.05), wall_height_m=0.05, wall_m=0.005)
    points = [(1.0, 0.0, 0.71), (1.07, 0.04, 0.74), (1.09, 0.0, 0.71), (1.0, 0.06, 0.71), (1.0, 0.0, 0.76)]
    assert inside_container(spec, (1.0, 0.0, 0.695), points).tolist() == [True, True, False, False, False]


def test_filled_cup_settles_upright_with_all_its_liquid_inside(world):
    spec = CupSpec()
    cup = _cup(world, spec)
    floor = p.createCollisionShape(p.GEOM_BOX, halfExtents=[1, 1, 0.01], physicsClientId=world.cid)
    p.createMultiBody(0, floor, -1, [0, 0, -0.01], physicsClientId=world.cid)
    liquid = fill_cup(world.cid, cup, LiquidSpec(count=36))
    world.run_for(1.0)
    assert cup_tilt_deg(world.cid, cup) < 1.0
    positions = body_positions(world.cid, liquid)
    radial = np.hypot(positions[:, 0], positions[:, 1])
    assert len(liquid) == 36
    assert np.all(positions[:, 2] < spec.height_m) and np.all(radial < spec.inner_rim_radius_m)


def test_too_much_liquid_for_the_cup_is_refused(world):
    cup = _cup(world, CupSpec())
    with pytest.raises(ValueError, match="do not fit"):
        fill_cup(world.cid, cup, LiquidSpec(count=400))


@pytest.fixture(scope="module")
def pours():
    records = run_jobs(TaskRef(name="pour"), "pour", [(0, {}), (0, {"lateral_compliance": False})], workers=2)
    return {r.conditions["lateral_compliance"]: r for r in records}


def test_finger_swing_alone_pours_the_cup_into_the_target(pours):
    record = pours[True]
    assert record.error is None and record.success
    assert record.metrics["fraction_poured"] >= 0.8
    assert record.metrics["tilt_reached_deg"] > 60.0


def test_arm_does_not_move_during_the_pour(pours):
    motion = pours[True].metrics["max_arm_joint_motion_deg"]
    assert math.isfinite(motion) and motion < 0.5


def test_pour_fails_with_the_lateral_dof_locked(pours):
    record = pours[False]
    assert record.error is None and not record.success
    assert record.metrics["fraction_poured"] < 0.1
    assert record.metrics["tilt_reached_deg"] < 15.0
