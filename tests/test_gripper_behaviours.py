"""The gripper's behaviour-tree nodes, ticked as a task would tick them."""
import numpy as np
import py_trees
from py_trees.common import Status

from app.behaviours import CloseGripper, OpenGripper, SetGripperMode
from app.gripper.modes import AbAd, Holding
from app.gripper.pneumatics import ValveMode
from app.gripper.stand import mount_on_stand
from conftest import tick


def fingertip_gap(gripper):
    return float(np.linalg.norm(gripper.fingertip_world("a") - gripper.fingertip_world("b")))


def test_open_close_hold_sequence_succeeds_and_leaves_the_gripper_closed(world):
    gripper = mount_on_stand(world)
    opened = OpenGripper("open", gripper)
    assert tick(world, opened) == Status.SUCCESS
    open_gap = fingertip_gap(gripper)
    tree = py_trees.composites.Sequence("grasp", memory=True, children=[
        CloseGripper("close", gripper), SetGripperMode("hold", gripper, Holding())])
    assert tick(world, tree, seconds=5.0) == Status.SUCCESS
    assert fingertip_gap(gripper) < 0.3 * open_gap           # the fingers came together
    assert min(gripper.pressures_kpa().values()) > 110       # Power: every chamber near 120 kPa
    assert np.all(gripper.system.board.mode[gripper.chambers] == ValveMode.HOLD)


def test_settling_that_cannot_happen_fails_with_a_reason(world):
    gripper = mount_on_stand(world)
    # The supply tank (200 kPa) can reach the 120 kPa limit, but not within 10 ms.
    node = SetGripperMode("close fast", gripper, AbAd(60, 0, 80), timeout_s=0.01)
    assert tick(world, node) == Status.FAILURE
    assert "did not settle" in node.feedback_message


def test_ramp_abad_moves_the_posture_gradually_and_ends_at_the_target(world):
    from app.behaviours.gripper_commands import RampAbAd
    gripper = mount_on_stand(world)
    start, end = AbAd(root_flexion_deg=-10, tip_deg=5), AbAd(root_flexion_deg=10, tip_deg=-5)  # pads meet at 13.5
    ramp = RampAbAd("ramp", gripper, start, end, duration_s=1.0)
    assert tick(world, ramp, seconds=0.5) == Status.RUNNING
    halfway = np.degrees(gripper.joint_angles()["a_root_flexion"])
    assert tick(world, ramp, seconds=1.5) == Status.SUCCESS
    world.run_for(0.5)
    final = np.degrees(gripper.joint_angles()["a_root_flexion"])
    assert -6 < halfway < 6 and abs(final - 10) < 1.5
