"""Folding geometry (app.behaviours.fold) and the fold judge (app.sim.cloth_metrics.fold_passes)."""
import numpy as np
import pytest

from app.behaviours.fold import RISE_AFTER_M, edge_fold, fold_arc, rise_clear_offset
from app.behaviours.pinch import pinch_pose
from app.spatial import quat_to_matrix
from app.sim.cloth_metrics import LAYER_SEPARATION_M, MAX_PASS_THROUGH, fold_metrics, fold_passes, mirror_pairs
from app.sim.towel import grid_triangles
from tasks.fold_towel import MIN_CARRY_HEIGHT_M

N, SIZE = 10, 0.30
SQUARE = np.array([[0.30, -0.15, 0.76], [0.60, -0.15, 0.76], [0.60, 0.15, 0.76], [0.30, 0.15, 0.76]])


def test_a_fold_away_from_the_robot_grasps_the_near_edge_and_lands_on_the_mirror_image():
    fold = edge_fold(SQUARE, (1.0, 0.0), {"left": 0.08, "right": -0.08}, inset_m=0.04)
    assert fold.grasps["left"] == pytest.approx([0.34, 0.08, 0.76])
    assert fold.grasps["right"] == pytest.approx([0.34, -0.08, 0.76])
    assert fold.target("left") == pytest.approx([0.56, 0.08, 0.76])   # mirrored across x = 0.45
    shorter = edge_fold(SQUARE, (1.0, 0.0), {"left": 0.0}, inset_m=0.04, gathered_m=0.02)
    assert shorter.carry_m == pytest.approx(0.20)


def test_a_fold_towards_the_left_grasps_the_right_edge():
    fold = edge_fold(SQUARE, (0.0, 1.0), {"right": 0.0}, inset_m=0.04)
    assert fold.grasps["right"] == pytest.approx([0.45, -0.11, 0.76])
    assert fold.inward == pytest.approx([0.0, 1.0])


def test_the_carry_arc_rises_first_stays_within_the_fold_radius_and_ends_on_the_target():
    fold = edge_fold(SQUARE, (1.0, 0.0), {"left": 0.0}, inset_m=0.04)
    arc = fold_arc(fold, lift_m=0.08, release_height_m=0.025)
    assert arc[-1] == pytest.approx([fold.carry_m, 0.0, 0.025])
    assert arc[0][2] > 3 * arc[0][0]                       # starts mostly upwards
    radius = fold.carry_m / 2
    from_fold_line = np.hypot(arc[:, 0] - radius, arc[:, 2])
    assert from_fold_line.max() <= radius + 0.025 + 1e-9   # the cloth to the fold line stays slack
    assert fold_arc(fold, lift_m=0.5, release_height_m=0.0)[:, 2].max() == pytest.approx(radius, rel=0.02)


def _cloth(lift_m, drift_m=0.0, n=N):
    xs = np.linspace(-SIZE / 2, SIZE / 2, n)
    flat = np.array([[x, y, 0.003] for y in xs for x in xs])
    nodes = flat.copy()
    moved, partners = mirror_pairs(n, "columns", "low")
    stationary = np.setdiff1d(np.arange(n * n), moved)
    nodes[stationary] += [drift_m, 0.0, 0.0]
    nodes[moved] = nodes[partners] + [0.0, 0.0, lift_m]
    return fold_metrics(nodes, flat, grid_triangles(n), n)


def test_the_open_fingers_rise_away_from_the_fold_line():
    fold = edge_fold(SQUARE, (1.0, 0.0), {"left": 0.0}, inset_m=0.04)
    up_and_away = rise_clear_offset(fold)
    assert up_and_away[2] == pytest.approx(RISE_AFTER_M) and up_and_away[0] > 0.03 and abs(up_and_away[1]) < 1e-9


@pytest.mark.parametrize("yaw_deg", [-8.0, -0.5, 0.5, 8.0])
def test_grippers_at_an_edge_facing_the_robot_lean_the_same_way_whatever_the_towels_yaw(yaw_deg):
    # The lean is along the edge; which way used to follow the sign of the towel's yaw.
    inward = (np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg)))
    tool_axis = quat_to_matrix(pinch_pose((0.4, 0.0, 0.76), inward, 45.0, 0.06).orientation)[:, 2]
    assert tool_axis[2] == pytest.approx(-np.cos(np.radians(45.0)))
    assert tool_axis[1] < -0.6


@pytest.mark.parametrize("inward", [(0.0, 1.0), (0.0, -1.0)])
def test_grippers_at_a_side_edge_lean_away_from_the_robot(inward):
    tool_axis = quat_to_matrix(pinch_pose((0.4, 0.0, 0.76), inward, 45.0, 0.06).orientation)[:, 2]
    assert tool_axis[0] > 0.6


def test_the_judge_passes_a_layer_resting_on_the_other_and_fails_merged_or_dragged_halves():
    assert fold_passes(_cloth(0.006))
    assert not fold_passes(_cloth(0.0))          # merged: a perfect mirror score, no layer
    assert not fold_passes(_cloth(-0.006))       # sunk through
    assert not fold_passes(_cloth(0.006, drift_m=0.05))   # the stationary half was dragged


def test_the_towel_grid_and_margin_are_conditions_and_the_judge_reads_a_denser_grid():
    from tasks.fold_towel import FoldTowel
    conditions = {c.name: c.default for c in FoldTowel.conditions} | {"towel_nodes": 16, "towel_stiffness": 25.0,
                                                                      "towel_margin_mm": 2.0}
    towel = FoldTowel().scene_config(conditions).towel
    assert (towel.nodes_per_side, towel.spring_stiffness, towel.self_collision) == (16, 25.0, True)
    assert towel.collision_margin_m == pytest.approx(0.002)
    assert fold_passes(_cloth(0.006, n=16))
    assert not fold_passes(_cloth(0.0, n=16)) and not fold_passes(_cloth(-0.006, n=16))


@pytest.fixture(scope="module")
def folds():
    from app.trials.batch import run_jobs
    from app.trials.registry import TaskRef
    once = {"folds": 1, "carry_away": False}
    # Jobs 0 and 2 go on to the carry-away (judged after fold 1 is: its metrics are unchanged).
    jobs = [(1, {**once, "carry_away": True}), (1, {**once, "release_height_mm": 100.0}),
            (0, {**once, "carry_away": True, "carry_height_mm": 300.0})]
    return run_jobs(TaskRef(name="fold_towel"), "fold_towel", jobs, workers=2)   # in job order


def test_the_two_gripper_fold_lays_the_near_half_over_the_far_one(folds):
    record = folds[0]
    assert record.error is None, record.error
    m = record.metrics
    assert m["fold1_fold_performance"] > 0.55 and m["fold1_stationary_drift_m"] < 0.04
    assert 0.4 < m["fold1_footprint_ratio"] < 0.6          # half the towel's area: it is folded
    # The drift by stage: the poke already drags the towel along the edge, the way both
    # grippers' fingers lean (measured on the build, seeds 0-9: 2.8-3.5 cm of the 3 cm allowed).
    assert 0.01 < m["fold1_drift_pinched_m"] < 0.05
    assert m["fold1_pinch_holders"] == 2 and "fold2_pinch_holders" not in m
    assert m["fold1_tries"] == 1   # the head camera saw the towel in both grippers: no second try
    assert {"fold1_drift_carried_m", "fold1_drift_released_m"} <= set(m)
    # Each part of the mirror error is no larger than the mean distance it is part of.
    assert abs(m["fold1_shift_along_fold_m"]) < m["fold1_fold_error_m"]
    assert m["fold1_offset_along_line_m"] < m["fold1_fold_error_m"] and m["fold1_edge_row_error_m"] > 0


def test_a_pinch_that_holds_nothing_is_seen_tried_again_and_then_given_up():
    # Closed fingers lift nothing: with a pinch rule no towel can meet, the head camera sees
    # no towel at either gripper at the top of the carry; the grippers let go, the arms clear
    # the way, the camera looks again and the fold is tried once more, then the task fails.
    import dataclasses
    from app.gripper.layer_pinch import PinchRule
    from app.trials.registry import TaskRef
    from app.trials.runner import run_trial
    record = run_trial(TaskRef(name="fold_towel"), 1, {"folds": 1, "carry_away": False},
                       scene_patch=lambda config: dataclasses.replace(config, pinch_rule=PinchRule(min_rays=10**6)))
    assert record.error is None, record.error
    m = record.metrics
    assert m["fold1_tries"] == 2 and m["fold1_pinch_holders"] == 0
    # The left is always seen empty. On the engine build the right fingers, closed on a fold
    # of cloth, carry some of it up by the pads' friction and the layers' (seed 1: cloth 10-14
    # cm above the table at the top of the carry, the tool centre 6-7 cm), which the camera
    # counts as held; on the wheel it is seen empty too.
    assert record.status == "failure" and "sees no towel at the left" in record.detail
    assert m["fold1_done"] == 0.0 and not record.success   # the fold never finished


def test_the_layer_check_follows_the_engine_the_layers_sink_on_the_wheel_and_rest_on_the_build(folds):
    # PyPI's PyBullet lets parts of the laid half sink into the other (docs/folding.md): the
    # judge's layer check catches it. This project's engine build (`run.py engine build`)
    # keeps them apart, and there this fold passes the judge: measured seed 1, none through,
    # 8.9 mm apart, mirror 0.823, drift 0.7 cm (`cloth5`: 6.9 mm, 0.805, 1.3 cm; the wheel: 14%
    # through, mirror 0.814; 31 of the mesh's 261 edges through one of its triangles, the build 2).
    # This trial's success includes its carry-away (which holds on both: next test).
    from app.engine import cloth_layers_patched
    record = folds[0]
    m = record.metrics
    low, high = LAYER_SEPARATION_M
    rests = m["fold1_layer_pass_through"] < MAX_PASS_THROUGH and low <= m["fold1_layer_separation_m"] <= high
    if cloth_layers_patched():
        assert rests and record.success
    else:
        assert not rests and not record.success
    # The same seen on the whole mesh: edges through its own triangles (build 0.8%, wheel 12%).
    assert (m["fold1_mesh_crossings"] < 0.03) == cloth_layers_patched()


def test_letting_go_high_above_the_cloth_folds_worse(folds):
    low, high, _ = folds
    assert high.error is None
    assert high.metrics["fold1_fold_performance"] < low.metrics["fold1_fold_performance"] - 0.05


def test_a_folded_towel_left_alone_stays_where_it_was_laid(folds):
    # Seed 6 on the first engine build (`cloth1`, which doubled a cloth-cloth impulse on one
    # side where the other side touched the table, and gave that side none): its fold
    # (mirror 0.82) slid away by itself once the grippers had left, 11 cm by the end of
    # their rise and 27.5 cm by the judging; later 1.6 / 1.6 cm on the build (impulses
    # equal and opposite, app/engine.py), 1.7 / 1.7 cm on the wheel. This trial is seed 0
    # since `cloth6` (whose folded stack seed 6's carry-away pinch misses once): 0.6 / 0.6
    # cm on the build, 1.3 / 1.3 on the wheel.
    record = folds[2]
    assert record.error is None, record.error
    m = record.metrics
    assert m["fold1_drift_released_m"] < 0.03
    assert abs(m["fold1_stationary_drift_m"] - m["fold1_drift_released_m"]) < 0.01   # lying on the table, it stays


def test_the_carry_away_holds_the_towel_clear_only_when_lifted_above_its_hanging_length(folds):
    # One gripper holds the folded towel by one point; its layers open and it hangs 26-39 cm
    # below the pinch. Measured, seed 1 lifted to 50 cm: lowest node 14.6 cm (build; 24.4 on
    # `cloth5`), 25.1 (wheel); seed 0 lifted to 30 cm: 0.3 cm (build) / 4.1 (wheel), still held (the judge
    # wants >= 10 cm).
    held, low = folds[0], folds[2]
    for record in (held, low):
        assert record.error is None, record.error
        assert record.metrics["holders"] == 1
        # Held, the towel is never let go for a second try, even where the left arm hides
        # it from the camera after the lift (seed 1, measured on the build: 0 pixels seen).
        assert record.metrics["carry_tries"] == 1
    assert held.metrics["lowest_node_height_m"] >= MIN_CARRY_HEIGHT_M
    assert low.metrics["lowest_node_height_m"] < MIN_CARRY_HEIGHT_M and not low.success


def test_pybullet_holds_a_cloth_layer_on_another_until_part_of_it_touches_the_table():
    """Why real folds fail the judge on PyPI's PyBullet (bench cloth_contact): a sheet lying wholly
    over another rests about two margins up, aligned or shifted half a cell; shifted so that its
    edge overhangs onto the table, it sinks into the lower sheet (Bullet gives no cloth-cloth
    impulse where both sides touch a rigid body; a fold's crease always does). On this project's
    engine build (`run.py engine build`, app/engine.py) the overhanging sheet rests too, its
    fallen edge on the table. If this starts failing after a PyBullet upgrade, cloth contact
    may have changed: re-measure the fold."""
    from app.bench.cloth_contact_bench import probe
    from app.engine import cloth_layers_patched
    aligned, inside, overhanging = probe(0.0), probe(0.014, overhang=False), probe(0.014)
    patched = cloth_layers_patched()
    # measured: 5.39 / 5.4 mm on the build, 5.7 / 5.62 on the wheel
    resting = (4.5, 6.5) if patched else (5.0, 6.5)
    for sheet in (aligned, inside):
        assert sheet["held"] and resting[0] < sheet["separation_mm"] < resting[1]
    if patched:   # 4.81 mm: the fallen edge on the table, the rest on the lower sheet
        assert overhanging["held"] and 3.5 < overhanging["separation_mm"] < 5.3
    else:         # 0.0 mm: sunk
        assert not overhanging["held"] and overhanging["lowest_upper_node_mm"] < 3.0


def test_two_edges_of_the_towel_hold_each_other_up_only_on_the_build_with_edge_contact():
    """bench cloth_contact's edge-on-edge probe: part B of one ribbon dropped across part A where
    no node of either lies over the other's faces. Bullet's cloth self-contact is node against
    face only, so B falls through A (PyPI's wheel, and the builds before `cloth6`); with the
    build's edge-edge contact (app/engine_edits.py, change 3) B rests on A two margins up.
    Beside A, B falls past on every engine: nothing holds it but an edge it meets."""
    from app.bench.cloth_crossing_probe import crossing_probe
    from app.engine import cloth_layers_patched
    across, beside = crossing_probe(True), crossing_probe(False)
    assert not beside["rests_on_a"] and beside["heights_mm"] == [None] * 4 and beside["b_lowest_below_a_mm"] > 100
    if cloth_layers_patched():   # measured 5.9 mm at all four
        assert across["rests_on_a"] and all(4.5 < h < 7.5 for h in across["heights_mm"])
    else:                        # measured -56 / -49 / -63 / -58 mm: through A, hanging from the loop
        assert not across["rests_on_a"] and all(h is None or h < -10 for h in across["heights_mm"])


def test_a_weaker_cloth_repulsion_lets_a_layer_sink_into_the_one_under_it():
    # TowelConfig.repulsion_stiffness reaches the engine: at a tenth of PyBullet's default
    # (0.05 N/m) the upper sheet sinks (measured 0.0 mm apart on the wheel, 2.1 on the build),
    # at the default it rests (5.7 / 5.4 mm).
    import dataclasses
    from app.bench.cloth_contact_bench import TOWEL, probe
    weak = probe(0.0, material=dataclasses.replace(TOWEL, repulsion_stiffness=0.05))
    default = probe(0.0)
    assert default["held"] and not weak["held"]
    assert weak["separation_mm"] < default["separation_mm"] - 2.5


def test_a_cloth_dragged_across_another_on_the_table_moves_it_as_coulomb_says_only_on_the_build():
    """bench cloth_contact's drag probe: the upper sheet pulled 6 cm across the lower one. By
    Coulomb the lower one stays on a grippy table (its friction 0.5 x both weights against the
    layers' 0.25 x one) and slides on a slippery one. PyPI's wheel never moves it (a node
    touching a rigid body takes no cloth impulse, app/engine.py). The build solves cloth on
    cloth with the table's contacts (app/engine_edits.py) and does what Coulomb says; before
    that (`cloth2`, impulses after the solve) the lower sheet crept 8.9 mm on the grippy table
    and a second fold dragged the stack it was laid on (docs/folding.md, sessions 22-23). The
    fold measurements rest on this: if it fails after a PyBullet upgrade, re-measure."""
    from app.bench.cloth_contact_bench import drag_probe
    from app.engine import cloth_layers_patched
    grippy, slippery = drag_probe(1.0), drag_probe(0.02)
    for r in (grippy, slippery):
        assert r["upper_moved_mm"] > 40   # the pull drags the upper sheet (6 cm asked)
    if cloth_layers_patched():   # measured 1.2 / 52 mm (table friction 1.0 / 0.1)
        assert grippy["lower_moved_mm"] < 3.0 and slippery["lower_moved_mm"] > 40
    else:                        # measured 0.0 / 0.0 mm
        assert grippy["lower_moved_mm"] < 0.5 and slippery["lower_moved_mm"] < 0.5
