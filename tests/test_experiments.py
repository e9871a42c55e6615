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


def test_tracking_follows_slow_waves_in_every_group_and_reports_a_limit():
    result = tracking.run()
    assert tracking.intervals()[0] == 1.3 and tracking.intervals()[-1] < 0.2
    for group in ("1", "2", "3"):
        assert result["groups"][group]["waves"][0]["reached"]
    assert result["max_tracked_hz"] >= 1 / 1.3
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
