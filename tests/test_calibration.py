"""Calibration from lab data: a fit recovers known maps from noisy rows, bad CSVs get
one line, and --params makes the model follow the calibrated maps."""
import json

import numpy as np
import pytest

from conftest import run_cli

KNOWN = {"tip": (0.60, 2.0), "root_flexion": (0.40, -5.0), "root_lateral": (0.30, 1.0)}   # (k deg/kPa, b deg)


def _write_lab_csv(path, noise_deg=0.5, seed=0):
    rng = np.random.default_rng(seed)
    lines = ["joint,pressure_kpa,angle_deg"]
    for joint, (k, b) in KNOWN.items():
        low = -100.0 if joint == "root_lateral" else 0.0
        for p in np.linspace(low, 100.0, 21):
            lines.append(f"{joint},{p:.2f},{k * p + b + rng.normal(0, noise_deg):.3f}")
    path.write_text("\n".join(lines) + "\n")


def test_fit_recovers_known_maps_and_the_model_follows_them(tmp_path):
    csv_path, params = tmp_path / "lab.csv", tmp_path / "params.json"
    _write_lab_csv(csv_path)
    result = run_cli("calibrate", "joint_fit", "--csv", str(csv_path), "--out", str(params), "--json")
    assert result.returncode == 0, result.stderr
    fitted = json.loads(result.stdout)["joints"]
    for joint, (k, b) in KNOWN.items():
        assert fitted[joint]["k"] == pytest.approx(k, rel=0.02) and fitted[joint]["b"] == pytest.approx(b, abs=0.5)
        assert 0.3 < fitted[joint]["rmse_deg"] < 0.7   # the noise put in
    # With the file, the model's own pressure sweep follows the calibrated maps, not the defaults.
    model = run_cli("--params", str(params), "experiment", "joint_fit", "--json")
    assert model.returncode == 0, model.stderr
    for joint, (k, b) in KNOWN.items():
        assert json.loads(model.stdout)["joints"][joint]["k"] == pytest.approx(k, rel=0.05), joint


@pytest.mark.parametrize("text, message", [
    ("joint,pressure\ntip,1\n", "missing column"),
    ("joint,pressure_kpa,angle_deg\ntip,abc,3\ntip,2,4\n", "must be numbers"),
    ("joint,pressure_kpa,angle_deg\ntip,10,3\n", "at least two rows"),
    ("joint,pressure_kpa,angle_deg\nthumb,10,3\nthumb,20,5\n", "unknown joint"),
])
def test_bad_csvs_get_one_line_and_exit_2(tmp_path, text, message):
    csv_path = tmp_path / "bad.csv"
    csv_path.write_text(text)
    result = run_cli("calibrate", "joint_fit", "--csv", str(csv_path), "--out", str(tmp_path / "p.json"))
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and message in result.stderr
    assert not (tmp_path / "p.json").exists()


def test_a_file_that_is_not_a_parameter_file_is_refused(tmp_path):
    bogus = tmp_path / "bogus.json"
    bogus.write_text('{"hello": 1}')
    result = run_cli("--params", str(bogus), "reach")
    assert result.returncode == 2 and "not a parameter file" in result.stderr
