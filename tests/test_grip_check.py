"""The head camera's grasp check (app/perception/grip_check.py) on synthetic frames."""
import numpy as np

from app.perception.grip_check import towel_at_grip
from app.sim.camera import RGBDFrame

TABLE_Z = 0.75


def _frame_looking_down(cloth_height_m: float | None) -> RGBDFrame:
    """A 100 x 100 camera 1 m above the table looking straight down; blue cloth under its
    centre (a 4 cm square) `cloth_height_m` above the table, grey table elsewhere."""
    k = np.array([[100.0, 0.0, 50.0], [0.0, 100.0, 50.0], [0.0, 0.0, 1.0]])
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])   # OpenCV axes: z along the view, down
    pose[:3, 3] = (0.0, 0.0, TABLE_Z + 1.0)
    rgb = np.full((100, 100, 3), 128, np.uint8)
    depth = np.full((100, 100), 1.0, np.float32)
    if cloth_height_m is not None:
        patch = slice(48, 52)   # 4 px at 1 m: 4 cm
        rgb[patch, patch] = (20, 40, 200)
        depth[patch, patch] = 1.0 - cloth_height_m
    return RGBDFrame(rgb, depth, np.zeros((100, 100), np.int32), k, pose)


def test_cloth_hanging_at_the_fingertips_is_seen_and_a_flat_towel_or_nothing_is_not():
    tcp = (0.0, 0.0, TABLE_Z + 0.10)
    held = towel_at_grip(_frame_looking_down(0.08), tcp, TABLE_Z, min_pixels=10)
    assert held.held and held.pixels == 16
    assert not towel_at_grip(_frame_looking_down(0.006), tcp, TABLE_Z, min_pixels=10).held   # lying flat
    assert not towel_at_grip(_frame_looking_down(None), tcp, TABLE_Z, min_pixels=10).held


def test_a_heap_under_empty_fingers_held_high_is_not_a_grasp():
    # A crumpled stack stands up to 7 cm; fingers lifted 15 cm with nothing in them
    # stand over it: only cloth within 5 cm below the tool centre counts.
    frame = _frame_looking_down(0.06)
    assert not towel_at_grip(frame, (0.0, 0.0, TABLE_Z + 0.15), TABLE_Z, min_pixels=10).held
    assert towel_at_grip(frame, (0.0, 0.0, TABLE_Z + 0.09), TABLE_Z, min_pixels=10).held


def test_a_view_hidden_by_the_arm_is_no_evidence_of_a_miss():
    # Empty fingers 10 cm up over a flat towel: seen, and a miss. The same with something
    # grey 50 cm below the camera, over the fingers (the robot's own arm): not seen.
    tcp = (0.0, 0.0, TABLE_Z + 0.10)
    flat = towel_at_grip(_frame_looking_down(0.006), tcp, TABLE_Z, min_pixels=10)
    assert flat.seen and not flat.held
    hidden = _frame_looking_down(0.006)
    hidden.rgb[40:60, 40:60] = 128
    hidden.depth_m[40:60, 40:60] = 0.5
    view = towel_at_grip(hidden, tcp, TABLE_Z, min_pixels=10)
    assert not view.seen and not view.held


def test_cloth_beside_the_gripper_is_not_in_it():
    tcp = (0.20, 0.0, TABLE_Z + 0.10)
    assert not towel_at_grip(_frame_looking_down(0.08), tcp, TABLE_Z, min_pixels=10).held
