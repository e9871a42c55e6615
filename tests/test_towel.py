"""The towel, the perception pipeline and the poke-and-pinch pick."""
import dataclasses

import numpy as np
import pytest

from app.perception.towel_detection import detect_towel
from app.sim.camera import CameraConfig
from app.sim.props import Box
from app.scene import SceneConfig, build_scene
from app.sim.towel import TowelConfig
from app.sim.world import World
from app.spatial import Pose
from app.trials.batch import BatchSpec, run_batch
from app.trials.batch_folder import read_records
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


def test_perception_finds_an_edge_that_stands_above_the_rest_of_the_towel():
    """A folded towel's laid-over edge stands 2-3 cm above the rest of it. Here the far edge
    lies on a 2.5 cm bar: every edge pixel cut at one plane, the blob's median height, put it
    32 mm too far from the camera; cut at its own height it lies within a centimetre (7 mm)."""
    world = World()
    bar = Box(size_m=(0.04, 0.5, 0.025), fixed=True, rgba=(0.5, 0.5, 0.5, 1.0))
    table_top = SceneConfig().table.height_m
    bar.build(world.cid, Pose((0.60, 0.0, table_top + bar.rest_height_m)))
    config = dataclasses.replace(SceneConfig(), towel=TowelConfig(centre_xy=(0.45, 0.0), drop_height_m=0.035,
                                                                  settle_s=2.0),
                                 camera=CameraConfig(depth_noise_std_m=0.011))
    scene = build_scene(world, config, rng=np.random.default_rng(1))
    nodes = scene.towel.node_positions()
    far_edge = nodes[np.argsort(nodes[:, 0])[-scene.towel.n:]]
    assert np.median(far_edge[:, 2]) - table_top > 0.02          # the edge does lie up on the bar
    corners = detect_towel(scene.camera.capture()).corners_world
    assert abs(corners[:, 0].max() - nodes[:, 0].max()) < 0.01
    assert abs(corners[:, 0].min() - nodes[:, 0].min()) < 0.01
    world.close()


def test_the_video_weave_shows_only_in_video_frames(tmp_path):
    from app.sim.video import VideoRecorder
    world = World()
    scene = build_scene(world, SceneConfig(towel=TowelConfig()))
    scene.watch()   # what a video adds besides the weave (the bellows' visuals), so compare like with like
    before = scene.camera.capture().rgb
    recorder = VideoRecorder(scene, str(tmp_path / "v.mp4"), view="overview")
    frames = []
    recorder._writer = type("Sink", (), {"send": lambda self, f: frames.append(f), "close": lambda self: None})()
    recorder.sample()
    after = scene.camera.capture().rgb
    assert np.array_equal(before, after)           # the head camera (and its detection) sees the plain towel
    blues = frames[0][(frames[0][:, :, 2] > 120) & (frames[0][:, :, 0] < 60)]
    dark = frames[0][(frames[0][:, :, 2] > 50) & (frames[0][:, :, 2] < 150) & (frames[0][:, :, 0] < 30)]
    assert len(blues) > 500 and len(dark) > 500     # the video frame shows the checker's two blues
    world.close()


def test_the_towel_bends_as_stiffly_as_its_bending_springs():
    """`TowelConfig.bending_stiffness` reaches the engine (bench cloth_contact's cantilever):
    one cell of a sheet past the table's edge hangs straight down without bending springs,
    droops less the stiffer they are, and with the towel's (PyBullet's default, 0.1 N/m,
    400x softer than its stretch) still droops most of the way (~68 deg)."""
    from app.bench.cloth_contact_bench import TOWEL, cantilever_probe
    angles = [cantilever_probe(material=dataclasses.replace(TOWEL, bending_stiffness=k))["angle_deg"]
              for k in (0.0, TOWEL.bending_stiffness, 10.0)]
    limp, towel, stiff = angles
    assert limp > 85
    assert 55 < towel < limp - 10
    assert stiff < towel - 10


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
            assert record.metrics["lowest_node_height_m"] >= 0.05
            assert record.metrics["attached_nodes_left"] > 0 and record.metrics["attached_nodes_right"] > 0
        # counts are ints and flags bools, through the JSON records too
        assert type(record.metrics["attached_nodes_left"]) is int
        assert type(record.metrics["palm_touched_table"]) is bool


def test_without_the_lateral_dof_the_poke_jams_and_the_pick_fails():
    record = run_trial(PICK, seed=0, overrides={"lateral_compliance": False})
    assert record.error is None and not record.success
    assert record.metrics["peak_table_force_n"] > 40.0   # the damage limit: the rigid fingers jam on the table


def test_a_gripper_that_stops_above_the_towel_picks_nothing():
    record = run_trial(PICK, seed=0, overrides={"vertical_error_mm": -60.0})
    assert not record.success
    assert record.metrics["attached_nodes_left"] == 0 and record.metrics["attached_nodes_right"] == 0
    assert record.metrics["lowest_node_height_m"] < 0.01


def test_lateral_compliance_keeps_the_table_force_down():
    compliant = run_trial(PICK, seed=1)
    rigid = run_trial(PICK, seed=1, overrides={"lateral_compliance": False})
    assert rigid.metrics["peak_table_force_n"] > compliant.metrics["peak_table_force_n"]
    assert compliant.success and not rigid.success  # the rigid poke jams (over the 40 N damage limit)


# --- the pinch decides, not a rule: grippers that should lift nothing lift nothing ---

def press_and_lift(point, inward, close_before: bool, close_at_bottom: bool, press_m=0.025):
    """The left gripper over `point` (fingers closing along `inward`, inclined 45 deg
    as in the pick), straight down to `press_m` below the towel's surface, optionally
    closing there, then up 20 cm: the towel's highest node above the table after."""
    import py_trees
    from app.behaviours import MoveArmToPose, MoveLinear, RampAbAd, SetGripperMode, WaitSim
    from app.behaviours.pinch import PINCH_CLOSED, PINCH_CLOSE_S, PINCH_OPEN, PINCH_SQUEEZE, pinch_pose
    from app.gripper.modes import Holding
    from conftest import tick
    world = World()
    config = dataclasses.replace(SceneConfig(), towel=TowelConfig())
    scene = build_scene(world, config, rng=np.random.default_rng(1))
    gripper, surface = scene.grippers["left"], scene.table_top_z + 0.005
    steps = [SetGripperMode("posture", gripper, PINCH_SQUEEZE if close_before else PINCH_OPEN),
             MoveArmToPose("above", scene, "left", pinch_pose((*point, surface), inward, 45.0, 0.06), frame="tcp"),
             MoveLinear("press", scene, "left", (0.0, 0.0, -0.06 - press_m), may_touch=("table",), speed_scale=0.08)]
    if close_at_bottom:
        steps += [RampAbAd("close", gripper, PINCH_OPEN, PINCH_CLOSED, PINCH_CLOSE_S),
                  SetGripperMode("squeeze", gripper, PINCH_SQUEEZE), WaitSim("settle", world, 0.3)]
    steps += [SetGripperMode("hold", gripper, Holding()),
              MoveLinear("lift", scene, "left", (0.0, 0.0, 0.20), may_touch=("table",), speed_scale=0.15),
              WaitSim("hang", world, 1.0)]
    status = tick(world, py_trees.composites.Sequence("press and lift", memory=True, children=steps), seconds=20.0)
    highest = float(scene.towel.node_positions()[:, 2].max() - scene.table_top_z)
    world.close()
    assert status.name == "SUCCESS"
    return highest


def test_fingers_closed_in_the_air_pressed_on_the_towel_lift_nothing():
    assert press_and_lift((0.45, 0.0), (0.0, -1.0), close_before=True, close_at_bottom=False) < 0.02


def test_fingers_closing_beside_the_towel_edge_lift_nothing():
    assert press_and_lift((0.45, 0.19), (0.0, -1.0), close_before=False, close_at_bottom=True) < 0.02


def test_the_same_close_at_the_towel_edge_lifts_it():
    """The control for the two above: the same motion, closing 4 cm inside the edge.
    (Open fingers that never close hold nothing: tests/test_layer_pinch.py.)"""
    assert press_and_lift((0.45, 0.11), (0.0, -1.0), close_before=False, close_at_bottom=True) > 0.10


def test_a_towel_too_heavy_for_the_pinch_is_not_lifted():
    record = run_trial(PICK, seed=0, overrides={"towel_mass_kg": 5.0})
    assert not record.success and record.metrics["lowest_node_height_m"] < 0.01


def poke_at_the_edge(press_back: bool):
    """The right gripper open over a flat towel 4 cm in from its right edge, leaning 45 deg
    as fold 2's pinch does, poked 25 mm below the surface: how far the fingertips and the
    towel under them moved (horizontally, m) from before the poke to its end."""
    import py_trees
    from app.behaviours import MoveArmToPose, SetGripperMode
    from app.behaviours.pinch import PINCH_OPEN, pinch_point, pinch_pose
    from app.behaviours.poke_pinch import PRESS_M, poke
    from conftest import tick
    world, scene = scene_with_towel((0.45, 0.0), 0.0)
    point, inward = np.array([0.45, -0.11, scene.table_top_z + 0.005]), np.array([0.0, 1.0])
    gripper, before = scene.grippers["right"], scene.towel.node_positions()
    near = np.linalg.norm(before[:, :2] - point[:2], axis=1) < 0.05
    steps = [SetGripperMode("open", gripper, PINCH_OPEN),
             MoveArmToPose("above", scene, "right", pinch_pose(point, inward, 45.0, 0.06), frame="tcp")]
    assert tick(world, py_trees.composites.Sequence("above", memory=True, children=steps)).name == "SUCCESS"
    tips = pinch_point(gripper)
    status = tick(world, poke(scene, ("right",), lambda side: (point, inward), lambda side: PRESS_M, press_back))
    tips_moved = np.linalg.norm((pinch_point(gripper) - tips)[:2])
    towel_moved = np.linalg.norm((scene.towel.node_positions()[near] - before[near])[:, :2].mean(axis=0))
    world.close()
    assert status.name == "SUCCESS"
    return tips_moved, towel_moved


def test_a_poke_pressed_back_against_its_lean_keeps_the_fingertips_where_they_touched():
    # Pressed straight down, the leaning fingers bend sideways and their tips skid across the
    # towel, taking it with them (fold 2's two-ply stack, 16 x 16, seeds 1-2: tips 2.4 cm,
    # stack 1.9-2.4 cm); pressed back against the lean as they meet it, the tips pivot there.
    # Measured here (one ply, flat): tips 2.8 cm, towel under them 2.2 cm; pressed back 0.4 / 0.6.
    straight, back = poke_at_the_edge(False), poke_at_the_edge(True)
    assert straight[0] > 0.02 and back[0] < 0.01
    assert back[1] < straight[1] / 2
