"""``spft experiment gravity-models --quick``: outputs, the 10x of the noise-free model, held-out loads, report."""

import csv
import json
import re

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.experiments.report import REPORT_MD

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    root = tmp_path_factory.mktemp("gm")
    out = root / "gravity-models"
    code = main(["experiment", "gravity-models", "--quick", "-o", str(out)])
    return code, root, out, json.loads((out / "summary.json").read_text())


def test_outputs_exist_and_parse(result):
    code, _, out, s = result
    assert code == 0
    assert s["experiment"] == "gravity-models" and s["models"] == ["paper", "extended"]
    keys = [e["key"] for e in s["cases"]]
    assert keys == ["without_fixtures", "with_fixtures", "as_built"]
    for name in ("summary.json", "summary.md", "worst_pose.png", "held_out.png"):
        assert (out / name).is_file(), name
    for e in s["cases"]:
        k = e["key"]
        for name in (f"per_pose_{k}.png", f"per_pose_{k}.csv", f"calibration_{k}_paper.yaml"):
            assert (out / name).is_file(), name
        assert (out / f"calibration_{k}_extended.yaml").read_text().count("load_cell_offsets") >= 1
        with open(out / f"per_pose_{k}.csv", newline="") as f:
            assert len(list(csv.DictReader(f))) == len(e["per_pose"])
        assert [r["axis"] for r in e["per_pose"]] == ["x"] * 3 + ["alpha"] * 3
        for r in e["per_pose"]:
            for kind in ("paper", "extended"):
                assert len(r[kind]["error"]) == 6 and len(r["noise_free"][kind]["error"]) == 6
        # Both models from the same calibration data, one fit each.
        assert e["calibration"]["paper"]["model"] == "paper" and e["calibration"]["extended"]["model"] == "extended"
    fixtures = {e["key"]: e["station"]["fixtures"] for e in s["cases"]}
    assert fixtures == {"without_fixtures": False, "with_fixtures": True, "as_built": False}
    assert s["cases"][1]["station"]["rigid_system"]["weight"] == pytest.approx(1912.09, abs=0.01)
    # Held out with another noise seed than the calibration's, each load with its own.
    for e in s["cases"][:2]:
        seeds = e["noise_seeds"]
        assert seeds["held_out"] != seeds["calibration_and_sweeps"]
        assert all(ld["noise_seed"] not in seeds.values() for ld in e["held_out"]["loads"])
        with open(out / f"held_out_{e['key']}.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(e["held_out"]["poses"]) + sum(len(ld["poses"]) for ld in e["held_out"]["loads"])
    text = (out / "summary.md").read_text()
    for needle in ("Worst pose of the sweeps", "What limits the ratio", "Held out", "noise-free", "worst_pose.png"):
        assert needle in text, needle


def test_noise_free_extended_model_is_ten_times_better(result):
    """Without noise the worst pose is each model's systematic error: the extended one at least 10x smaller."""
    _, _, _, s = result
    for e in s["cases"]:
        nf = e["worst"]["noise_free"]
        assert nf["paper"]["force"] > 5.0, e["key"]  # the legs' weight: several newtons at the sweeps' ends
        assert nf["extended"]["force"] * 10 <= nf["paper"]["force"], e["key"]
        assert nf["extended"]["torque"] * 10 <= nf["paper"]["torque"], e["key"]
        assert nf["force_target_met"] and nf["torque_target_met"]
        # On the nominal machine the paper model's noise-free error is the legs' weight of the closed-form statics.
        if any(e["station"]["as_built"][k] for k in ("joint_centre_std", "load_cell_offset_std", "load_cell_gain_std")):
            continue
        for r in e["per_pose"]:
            legs = np.asarray(r["legs_weight_statics"]["paper"][:3])
            assert np.linalg.norm(np.asarray(r["noise_free"]["paper"]["error"][:3]) - legs) < 0.3, r["name"]


def test_noise_floor_is_what_the_sensor_figures_predict(result):
    _, _, _, s = result
    for e in s["cases"]:
        n = e["noise"]
        assert n["pose_mean_force_measured_median"] == pytest.approx(n["pose_mean_force_computed_median"], rel=0.2)
        # An exact model's worst pose with this noise bounds what the extended model shows, within reason.
        assert e["worst"]["noisy"]["extended"]["force"] < 2.5 * n["noise_only"]["extended"]["worst_force_p90"]


def test_held_out_known_load_error_is_within_standard_errors(result):
    _, _, _, s = result
    for e in s["cases"][:2]:
        loads = e["held_out"]["loads"]
        assert loads and loads[0]["name"] == "known_load_15kg"
        for ld in loads:
            for r in ld["poses"]:
                assert r["extended"]["z_force"] < 4.0, (e["key"], r["pose_estimated"])
                # Model-free: loaded minus unloaded G f is the load's wrench, whatever the gravity model.
                assert np.max(np.abs(r["load_effect_z"])) < 5.0
                assert abs(r["expected_wrench"][2] + ld["mass"] * e["station"]["gravity"]) < 0.05 * ld["mass"]
        assert e["held_out"]["summary"]["extended"]["max_z_force"] < 4.0
        nf = e["noise_free"]
        for ld in nf["loads"]:
            assert ld["summary"]["extended"]["worst_force"] * 10 < ld["summary"]["paper"]["worst_force"]


def test_as_built_offsets_are_absorbed_by_the_extended_model(result):
    _, _, _, s = result
    ab = s["cases"][2]
    o = ab["offsets"]
    assert np.abs(o["true"]).max() > 1.0
    np.testing.assert_allclose(o["identified_noise_free"], o["true"], atol=1.0)
    change = o["change_from_nominal"]
    # Same poses and seeds as the nominal case: the offsets move the paper model's errors, not the extended's.
    assert change["paper"]["force"] > 2.0 and change["extended"]["force"] < 0.5


def test_report_includes_the_section(result, capsys):
    _, root, _, _ = result
    assert main(["report", str(root)]) == 0
    assert "gravity-models" in capsys.readouterr().out
    text = (root / REPORT_MD).read_text()
    titles = re.findall(r"^## (.+)$", text, flags=re.M)
    assert any(t.startswith("Gravity models side by side") for t in titles)
    section = text[text.index("## Gravity models side by side") :]
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", section)
    assert "gravity-models/worst_pose.png" in links and "gravity-models/held_out.png" in links
    for link in links:
        assert (root / link).is_file(), link
    assert "target ratio ≤ 0.1" in text  # the overview rows


@pytest.mark.parametrize(
    "override, field",
    [
        ("configurations: [sideways]", "configurations"),
        ('noise_free: {station: "sensors: {bogus: 1}"}', "noise_free.station"),
        ("held_out: {loads: [no_such_load]}", "held_out.loads"),
        ("held_out: {poses: 2, load_poses: 3}", "held_out.load_poses"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, override, field):
    out = tmp_path / "gm"
    code = main(["experiment", "gravity-models", "--quick", "--set", override, "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and field in err[0], err
    assert not out.exists()
