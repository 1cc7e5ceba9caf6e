"""``spft experiment precision-map --quick``: outputs, the legs'-weight error it must show, fixtures, bad model."""

import csv
import json

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.core.gravity import MODEL_KINDS

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("pm") / "precision-map"
    code = main(["experiment", "precision-map", "--quick", "-o", str(out)])
    return code, out, json.loads((out / "summary.json").read_text())


def test_outputs_exist_and_parse(result):
    code, out, s = result
    assert code == 0
    for name in (
        "summary.json",
        "summary.md",
        "precision_map_translation.png",
        "precision_map_rotation.png",
        "force_accuracy.png",
        "per_pose.csv",
        "samples.csv",
        "calibration.csv",
        "calibration.yaml",
    ):
        assert (out / name).is_file(), name
    rows = s["per_pose"]
    assert [r["axis"] for r in rows] == ["x"] * 3 + ["alpha"] * 3
    with open(out / "per_pose.csv", newline="") as f:
        assert len(list(csv.DictReader(f))) == len(rows)
    with open(out / "samples.csv", newline="") as f:
        assert sum(1 for _ in csv.DictReader(f)) == len(rows) * s["scenario"]["samples"]
    for r in rows:
        assert len(r["force_error"]) == 3 and len(r["torque_error"]) == 3
    assert s["gravity_model"] == "paper" and s["headline"]["gravity_model"] == "paper"
    assert s["scenario"]["noise_seeds"]["sweeps"] == s["station"]["sensors"]["seed"]
    text = (out / "summary.md").read_text()
    assert s["headline"]["worst_A_FM_pose"] in text and "60 N at x = -40 mm" in text


def test_error_is_the_legs_weight(result):
    """Unloaded, the compensated force is the legs' weight error of the closed-form statics, within noise."""
    _, _, s = result
    w_std = s["calibration"]["identification"]["standard_errors"]["weight"]
    for r in s["per_pose"]:
        legs = np.asarray(r["legs_weight_statics_error"])
        se = np.asarray(r["standard_error"])
        bound = 4 * np.sqrt(se[:3] ** 2 + w_std**2) + 0.3
        np.testing.assert_array_less(np.abs(np.asarray(r["force_error"]) - legs[:3]), bound, err_msg=r["name"])
    # Off-centre by 40 mm the legs leave ~10 N, far above the noise: the simulation must show it.
    edge = [r for r in s["per_pose"] if r["axis"] == "x" and abs(r["value"]) > 0.03]
    assert edge and all(abs(r["force_error"][0]) > 5.0 for r in edge)
    # A_FM = |F̄| for the unloaded platform, and the worst named pose is the largest.
    for r in s["per_pose"]:
        assert r["A_FM"] == pytest.approx(np.linalg.norm(r["mean_wrench"][:3]), abs=1e-9)
    worst = max(s["per_pose"], key=lambda r: abs(r["A_FM"]))
    assert s["headline"]["worst_A_FM_pose"] == worst["name"]


@pytest.mark.slow
def test_fixtures(tmp_path):
    out = tmp_path / "precision-map-fixtures"
    code = main(["experiment", "precision-map", "--fixtures", "--quick", "--set", "axes: [y]", "-o", str(out)])
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["station"]["fixtures"] is True and s["configuration"] == "with fixtures"
    assert s["station"]["rigid_system"]["weight"] == pytest.approx(1912.09, abs=0.01)
    assert s["scenario"]["translation_range"] == pytest.approx(0.03)
    assert [r["axis"] for r in s["per_pose"]] == ["y"] * 3
    # The fit absorbs the share of the legs' weight the platform carries: w above the rigid system's weight.
    assert s["calibration"]["weight"] > s["calibration"]["true_weight"]


def test_unavailable_gravity_model_is_an_input_error(tmp_path, capsys, monkeypatch):
    """A model kind the core does not offer is refused before anything runs: one line, exit 2, no output."""
    monkeypatch.setattr("spft_drake.experiments.scenario.MODEL_KINDS", ("paper",))
    out = tmp_path / "pm"
    code = main(["experiment", "precision-map", "--quick", "--gravity-model", "extended", "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "extended" in err[0] and "--gravity-model" in err[0]
    assert not out.exists()


@pytest.mark.slow
@pytest.mark.skipif("extended" not in MODEL_KINDS, reason="no extended gravity model in the core yet")
def test_extended_model_is_recorded(tmp_path):
    out = tmp_path / "pm"
    code = main(
        ["experiment", "precision-map", "--quick", "--set", "axes: [x]", "--gravity-model", "extended", "-o", str(out)]
    )
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["gravity_model"] == "extended" and s["calibration"]["model"] == "extended"
