import numpy as np
import pybullet as p
import pytest

from app.sim.camera import CameraConfig, RGBDCamera, deproject


def test_table_top_deprojects_to_its_height(scene):
    frame = scene.camera.capture()
    points = deproject(frame)
    on_table = points[frame.segmentation.ravel() == scene.table]
    top = on_table[on_table[:, 2] > scene.table_top_z - 0.01]
    assert len(top) > 1000
    assert np.median(top[:, 2]) == pytest.approx(scene.table_top_z, abs=0.003)


def test_box_on_table_is_found_where_it_stands(world):
    cid = world.cid
    half = 0.03
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=cid)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[half] * 3, rgbaColor=[1, 0, 0, 1], physicsClientId=cid)
    box = p.createMultiBody(0, col, vis, [0.5, 0.1, 0.03], physicsClientId=cid)
    cam = RGBDCamera(cid, CameraConfig(position=(0.5, 0.1, 1.0), target=(0.5, 0.1, 0.0), up=(1, 0, 0)))
    frame = cam.capture()
    mask = frame.segmentation == box
    assert mask.sum() > 100
    top = deproject(frame, np.argwhere(mask)[:, ::-1])  # (row, col) -> (u, v)
    assert np.median(top[:, 2]) == pytest.approx(0.06, abs=0.002)
    assert top[:, 0].mean() == pytest.approx(0.5, abs=0.003)
    assert top[:, 1].mean() == pytest.approx(0.1, abs=0.003)
    # The red box is red in the RGB image.
    r, g, b = frame.rgb[mask].mean(axis=0)
    assert r > 150 and g < 80 and b < 80


def test_intrinsics_project_a_world_point_onto_its_pixel(scene):
    frame = scene.camera.capture()
    point = np.array([0.45, 0.1, scene.table_top_z, 1.0])
    cam = np.linalg.inv(frame.world_from_camera) @ point
    u, v, w = frame.intrinsics @ cam[:3]
    u, v = u / w - 0.5, v / w - 0.5
    back = deproject(frame, np.array([[u, v]]))[0]
    assert np.linalg.norm(back - point[:3]) < 0.005


def test_depth_noise_is_seeded(world):
    config = CameraConfig(depth_noise_std_m=0.011)
    a = RGBDCamera(world.cid, config, np.random.default_rng(5)).capture().depth_m
    b = RGBDCamera(world.cid, config, np.random.default_rng(5)).capture().depth_m
    c = RGBDCamera(world.cid, config, np.random.default_rng(6)).capture().depth_m
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_a_watching_frame_leaves_the_other_frames_noise_unchanged(world):
    # Grasp checks (app.behaviours.grip_check) take frames of their own: adding one must
    # not change what the next detection frame sees, or a check would change outcomes.
    config = CameraConfig(depth_noise_std_m=0.011)
    plain = RGBDCamera(world.cid, config, np.random.default_rng(5), np.random.default_rng(9))
    watched = RGBDCamera(world.cid, config, np.random.default_rng(5), np.random.default_rng(9))
    plain.capture()
    watched.capture()
    check = watched.capture(watching=True).depth_m
    after_plain, after_watch = plain.capture().depth_m, watched.capture().depth_m
    assert np.array_equal(after_plain, after_watch)
    assert not np.array_equal(check, after_watch)
