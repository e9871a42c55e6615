"""The paper's gripper experiments: what they measure must hold up physically."""
import json

import pytest

from app.experiments import grasp_force, joint_fit, payload, tracking
from conftest import run_cli


def test_joint_fit_recovers_the_torque_laws_linear_maps():
    result = joint_fit.run()
    for name, joint in result["joints"].items():
        assert joint["k"] == pytest.approx(joint["model_k"], rel=0.05), name  # gravity bends it a little
        assert joint["rmse_deg"] < 1.0
    assert set(result["paper"]["rmse_deg"]) == {"tip", "root_flexion", "root_lateral"}


def test_tracking_searches_past_the_papers_schedule_until_a_wave_is_missed():
    result = tracking.run()
    assert tracking.intervals()[0] == 1.3 and min(tracking.intervals()) < 0.012   # down to ~100 Hz
    for group in ("1", "2", "3"):
        assert result["groups"][group]["waves"][0]["reached"]
        assert len(result["groups"][group]["waves"]) >= tracking.PAPER_WAVES
    limit, missed = result["max_tracked_hz"], result["first_untracked_hz"]
    assert missed is not None and missed > limit >= 1 / 1.3   # the search found where it breaks
    k = [round(1 / i, 6) for i in tracking.intervals()].index(round(missed, 6))
    assert any(not g["waves"][k]["reached"] for g in result["groups"].values() if len(g["waves"]) > k)
    assert all(all(w["reached"] for w in g["waves"][:k]) for g in result["groups"].values())
    assert result["paper"]["max_tracked_hz"] == 5.0


def test_grasp_force_is_largest_near_the_palm():
    result = grasp_force.run()
    assert result["proximal_n"] > result["distal_n"] > 5.0
    # The proximal pad's share at the joint end follows the root torque's lever arm.
    assert result["by_link_n"]["joint"]["a_proximal_pad"] < result["proximal_n"]


def test_axial_pull_out_needs_many_times_the_grippers_weight():
    free = payload.pull_out(lateral_locked=False, angle_deg=0.0)
    assert free["escaped"] and free["escape_force_n"] > 10 * payload.SELF_WEIGHT_N


def test_experiment_cli_prints_json_with_the_papers_numbers_and_plots(tmp_path):
    figure = tmp_path / "fit.png"
    result = run_cli("experiment", "joint_fit", "--json", "--plot", str(figure))
    assert result.returncode == 0, result.stderr
    assert "paper" in json.loads(result.stdout)
    assert figure.stat().st_size > 10_000


def test_unknown_experiment_is_one_line_and_exit_2():
    result = run_cli("experiment", "nope")
    assert result.returncode == 2 and "unknown experiment 'nope'" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_approach_tolerance_runs_a_subset_and_reports_per_angle():
    result = run_cli("experiment", "approach_tolerance", "--angles", "45", "--errors", "0", "--seeds", "1",
                     "--compliance", "on", "--json", timeout=600)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    cell = report["angles"]["45"]
    assert set(cell) >= {"max_tolerated_mm", "success_by_error"} and "paper" in report
    assert cell["success_by_error"]["0"] == 1.0 and cell["max_tolerated_mm"] == 0.0


def test_approach_tolerance_refuses_bad_lists():
    result = run_cli("experiment", "approach_tolerance", "--angles", "forty")
    assert result.returncode == 2 and "comma-separated list" in result.stderr


def test_holding_is_stiffer_than_regulated_by_its_trapped_air_and_less_so_with_more_air():
    from app.experiments import holding_stiffness as hs
    from app.gripper.params import LARGE_BELLOW, JointParams
    result = hs.run()
    spring = JointParams().stiffness_nm_per_rad
    for joint, by_mode in result["joints"].items():
        assert by_mode["holding"] > 1.15 * by_mode["regulated"]              # the air spring adds to the bellow's
        for mode in ("regulated", "vented"):
            assert abs(by_mode[mode] - spring[joint]) < 0.1 * spring[joint]  # the bellow and hinge alone
    # Ten bellows' worth of extra trapped air (a long tube): K_air ~ 1/V, a much softer spring.
    roomy = hs.measure("holding", extra_volume_m3=10 * LARGE_BELLOW.area_m2 * LARGE_BELLOW.length_m)
    for joint in ("root_flexion", "tip"):
        air = result["joints"][joint]["holding"] - result["joints"][joint]["regulated"]
        assert roomy[joint] - result["joints"][joint]["regulated"] < 0.3 * air
