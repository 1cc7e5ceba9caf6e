"""``spft experiment known-load --quick``: it runs, its outputs parse, and the wrench is the hung load's."""

import csv
import json
import math

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.core.gravity import load_calibration
from spft_drake.experiments.known_load import within_bounds
from spft_drake.stations import load_scenario
from spft_drake.stations.noise_budget import LoadCellNoise, wrench_std
from spft_drake.stations.stewart_station import nominal_geometry

pytestmark = pytest.mark.sim

# The paper's known load (4.1): 15 kg at this point in P, g = 10.
MASS, POINT, G = 15.0, np.array([0.302874, -0.175192, 0.08964]), 10.0


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("kl") / "known-load"
    code = main(["experiment", "known-load", "--quick", "-o", str(out)])
    return code, out, json.loads((out / "summary.json").read_text())


def test_outputs_exist_and_parse(result):
    code, out, s = result
    assert code == 0
    for name in ("summary.json", "summary.md", "known_load.png", "samples.csv", "calibration.csv", "calibration.yaml"):
        assert (out / name).is_file(), name
    assert (out / "known_load.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    N = s["scenario"]["samples_per_set"]
    with open(out / "samples.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * N and {r["set"] for r in rows} == {"1", "2"}
    names = ("experiment_Fx", "experiment_Fy", "experiment_Fz", "experiment_Mx", "experiment_My", "experiment_Mz")
    assert all(math.isfinite(float(rows[0][c])) for c in (*names, "t", "l1", "f6"))
    assert load_calibration(out / "calibration.yaml").weight == pytest.approx(s["calibration"]["weight"])
    text = (out / "summary.md").read_text()
    assert "Table 2" in text and "Table 3" in text and "0.329" in text and "13.668" in text
    assert s["experiment"] == "known-load" and set(s["table2"]["simulation"]) == set(s["table2"]["paper"])
    assert not list(out.parent.glob(".*tmp"))  # no temporary folder left


def test_expected_wrench_is_the_hung_load(result):
    _, _, s = result
    F = np.array([0.0, 0.0, -MASS * G])
    np.testing.assert_allclose(s["expected_wrench"], np.concatenate([F, np.cross(POINT, F)]), atol=1e-9)
    # The paper's own numbers, N and N·mm.
    np.testing.assert_allclose(
        np.asarray(s["expected_wrench"]) * [1, 1, 1, 1e3, 1e3, 1e3], [0, 0, -150, 26278.8, 45431.1, 0], atol=0.05
    )
    assert s["station"]["gravity"] == G


def test_load_effect_within_standard_errors(result):
    """Loaded minus unloaded G f at the same pose needs no gravity model: it must be the load's wrench."""
    _, _, s = result
    assert np.all(np.abs(s["load_effect"]["z"]) < 4.0), s["load_effect"]["z"]


def test_compensated_mean_within_its_uncertainty(result):
    """Mean compensated wrench minus expected: within the noise of the mean and of the calibration, plus the
    legs'-weight error the statics predict."""
    _, _, s = result
    err = np.asarray(s["mean_error_set1"])
    se = np.asarray(s["standard_error_set1"])
    cal = s["calibration"]
    sw = cal["identification"]["standard_errors"]["weight"]
    sC = np.asarray(cal["identification"]["standard_errors"]["barycenter"])
    # At pose zero S_G = -z: the model's F = [0, 0, -w], M = w [-C_y, C_x, 0].
    sigma_cal = np.array([0.0, 0.0, sw, cal["weight"] * sC[1], cal["weight"] * sC[0], 0.0])
    legs = np.abs(s["model_error_at_pose"]["legs_weight_statics"])
    bound = 4 * np.sqrt(se**2 + sigma_cal**2) + legs
    np.testing.assert_array_less(np.abs(err), bound)


def test_repeatability_is_the_sensor_noise(result):
    """S_FM and S_M are what the load-cell figures give through G (closed form, noise_budget)."""
    _, _, s = result
    sensors = s["station"]["sensors"]
    geometry = nominal_geometry(load_scenario())
    std = wrench_std(geometry, LoadCellNoise(sensors["load_cell_noise_std"], sensors["load_cell_common_noise_std"]))
    t3 = s["table3"]["simulation"]
    # |F| of a -150 N vertical load scatters with F_z; N = 300 samples: ~4 % error on a deviation.
    assert t3["S_FM"] == pytest.approx(std[2], rel=0.15)
    assert [t3["S_MX"], t3["S_MY"], t3["S_MZ"]] == pytest.approx(std[3:], rel=0.15)
    assert s["second_set_within_first_set_scopes"]["fraction_all_scopes"] > 0.9


def test_within_bounds_closed_form():
    rng = np.random.default_rng(1)
    ref = rng.normal([0, 0, -150, 26, 45, 0], [4, 4, 13, 3, 3, 3], size=(4000, 6))
    inside = within_bounds(ref, ref)
    # Gaussian: 0.27 % outside +-3 sigma per component.
    for key in ("force_magnitude", "torque_x", "torque_y", "torque_z"):
        assert inside[key] / inside["n"] == pytest.approx(0.9973, abs=0.003)
    far = ref + [0, 0, 0, 100, 0, 0]
    assert within_bounds(ref, far)["torque_x"] == 0


def test_its_files_go_through_the_offline_cli_to_the_experiments_numbers(result, tmp_path, capsys):
    """calibration.csv -> spft calibrate, samples.csv -> spft estimate -> spft precision: the same table."""
    _, out, s = result
    model = load_calibration(out / "calibration.yaml").model
    cal = tmp_path / "cal.yaml"
    assert main(["calibrate", str(out / "calibration.csv"), "--gravity-model", model, "-o", str(cal)]) == 0
    ours, theirs = load_calibration(cal), load_calibration(out / "calibration.yaml")
    assert ours.weight == pytest.approx(theirs.weight, rel=1e-12)
    np.testing.assert_allclose(ours.barycenter, theirs.barycenter, rtol=0, atol=1e-12)
    est = tmp_path / "est.csv"
    assert main(["estimate", str(out / "samples.csv"), "--calibration", str(cal), "-o", str(est)]) == 0
    capsys.readouterr()
    expected = [str(v) for v in s["expected_wrench"]]
    assert main(["precision", str(est), "--where", "set=1", "--json", "--expected", *expected]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("A_FD", "A_FM", "A_MX", "A_MY", "A_MZ", "S_FD", "S_FM", "S_MX", "S_MY", "S_MZ"):
        assert report[key] == pytest.approx(s["precision_set1"][key], rel=1e-9, abs=1e-9), key
