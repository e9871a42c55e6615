"""The towel, the perception pipeline and the poke-and-pinch pick."""
import dataclasses

import numpy as np
import pytest

from app.perception.towel_detection import detect_towel
from app.sim.camera import CameraConfig
from app.sim.scene import SceneConfig, build_scene
from app.sim.towel import TowelConfig
from app.sim.world import World
from app.trials.batch import BatchSpec, read_records, run_batch
from app.trials.registry import TaskRef
from app.trials.runner import run_trial

PICK = TaskRef("pick_towel")


def scene_with_towel(centre, yaw_deg, noise_m=0.0):
    world = World()
    config = dataclasses.replace(SceneConfig(), towel=TowelConfig(centre_xy=centre, yaw_rad=np.radians(yaw_deg)),
                                 camera=CameraConfig(depth_noise_std_m=noise_m))
    return world, build_scene(world, config, rng=np.random.default_rng(1))


def test_towel_settles_flat_and_blue():
    world, scene = scene_with_towel((0.45, 0.0), 0.0)
    nodes = scene.towel.node_positions()
    assert np.ptp(nodes[:, 2]) < 0.002 and 0.0 < scene.towel.lowest_node_height(scene.table_top_z) < 0.01
    assert np.ptp(nodes[:, 0]) == pytest.approx(0.30, abs=0.005)
    world.close()


@pytest.mark.parametrize("centre, yaw_deg, noise_m", [((0.45, 0.0), 0.0, 0.0), ((0.48, 0.03), 12.0, 0.011),
                                                      ((0.42, -0.04), -15.0, 0.011)])
def test_perception_finds_both_edge_midpoints_within_a_centimetre(centre, yaw_deg, noise_m):
    world, scene = scene_with_towel(centre, yaw_deg, noise_m)
    detection = detect_towel(scene.camera.capture())
    truth = scene.towel.edge_midpoints()
    for side, point in detection.edge_midpoints_world.items():
        nearest = min(truth.values(), key=lambda t: np.linalg.norm(t[:2] - point[:2]))
        assert np.linalg.norm(nearest[:2] - point[:2]) < 0.01, side
    assert detection.edge_midpoints_world["left"][1] > detection.edge_midpoints_world["right"][1]
    world.close()


def test_no_towel_no_detection():
    world = World()
    scene = build_scene(world)
    assert detect_towel(scene.camera.capture()) is None
    world.close()


def test_default_pick_towel_batch_succeeds_at_least_80_percent(tmp_path):
    summary = run_batch(BatchSpec(PICK, "pick_towel", [0, 1, 2, 3, 4], tmp_path, workers=2), progress=False)
    assert summary["success_rate"] >= 0.8, summary
    for record in read_records(tmp_path / "trials.jsonl")[0]:
        if record.success:
            assert record.metrics["lift_height_m"] >= 0.05
            assert record.metrics["attached_nodes_left"] > 0 and record.metrics["attached_nodes_right"] > 0
            assert record.metrics["detection_error_mm"] < 10


def test_a_gripper_that_stops_above_the_towel_picks_nothing():
    record = run_trial(PICK, seed=0, overrides={"vertical_error_mm": -60.0})
    assert not record.success
    assert record.metrics["attached_nodes_left"] == 0 and record.metrics["attached_nodes_right"] == 0
    assert record.metrics["lift_height_m"] < 0.01


def test_lateral_compliance_keeps_the_table_force_down():
    compliant = run_trial(PICK, seed=1)
    rigid = run_trial(PICK, seed=1, overrides={"lateral_compliance": False})
    assert rigid.metrics["peak_table_force_n"] > compliant.metrics["peak_table_force_n"]
