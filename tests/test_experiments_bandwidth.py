"""``spft experiment bandwidth``: the simulated station's response against the model, on other machines too.

The sweep's figures are checked against what does not come from the sweep: a gain of one where the
platform cannot ring (the model's closed form), the model's response (``core.platform_modes``,
numpy) at the compact hexapod's own resonance and at another pose and payload, and the inertial
wrench of the commanded motion in the moving case (the admittance's closed form).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.core.platform_modes import skew
from spft_drake.errors import SpftInputError
from spft_drake.experiments.bandwidth import alignment_run, load_bandwidth_experiment
from spft_drake.experiments.bandwidth_report import model_of, run_bandwidth

pytestmark = pytest.mark.sim

SCENARIO = Path(__file__).resolve().parents[1] / "diagrams" / "experiment_bandwidth.yaml"
COMPACT = "station: {platform: examples/compact_hexapod.yaml}"


def _scenario(alignment: str, frequencies, *, axes=("fx",), moving=False):
    text = (
        f"alignment: {json.dumps(alignment)}\naxes: {list(axes)}\n"
        f"sweep: {{frequencies: {list(frequencies)}, periods: 2, min_window: 0.5, settle: 0.2}}\n"
        f"moving: {{enabled: {'true' if moving else 'false'}, settle: 0.6,"
        " start_offset: [-0.01, 0.0, 0.0, 0.0, 0.0, 0.0]}"
    )
    return load_bandwidth_experiment(SCENARIO, overrides=text)


def _model_peak(scenario, axis: int) -> float:
    run = alignment_run(scenario)
    model = model_of(run)
    f = np.geomspace(5.0, 200.0, 300)
    h = run.station.plant_config.time_step
    return float(f[int(np.argmax([abs(model.response(x, run.operator_point, h)[axis, axis]) for x in f]))])


@pytest.fixture(scope="module")
def compact():
    probe = _scenario(COMPACT, [1.0])
    peak = round(_model_peak(probe, 0), 1)
    scenario = _scenario(COMPACT, [1.0, 0.6 * peak, peak, 1.8 * peak])
    return peak, run_bandwidth(scenario, engine="serial")


def test_the_compact_hexapod_reads_one_at_low_frequency(compact):
    _, summary = compact
    fx = summary["cases"]["held"]["fx"]
    # 1 Hz is 1/30 of its first mode: the model's gain there is 1 to 1e-3.
    assert fx["low_frequency"] == 1.0
    assert abs(fx["low_gain"] - 1.0) <= 3 * fx["low_gain_std"] + 2e-3
    # The phase is a delay of a few samples: within noise plus 3 ms at 1 Hz (1.1 deg).
    assert abs(fx["low_phase_deg"]) <= 3 * fx["low_phase_std_deg"] + 360 * 1.0 * 0.003
    assert all(r["intention_off"] == 0.0 for r in summary["points"])


def test_the_compact_hexapod_rings_at_its_own_model_frequency(compact):
    peak, summary = compact
    points = {round(r["frequency"], 1): r for r in summary["points"]}
    # The sweep's largest gain is at the model's peak, not at the other points, and it is a resonance.
    assert max(points, key=lambda f: points[f]["gain"]) == peak
    assert points[peak]["gain"] > 1.2
    # Each point's gain as the model (numpy, the plant's step) predicts it, within 5 %.
    for r in points.values():
        assert r["gain"] == pytest.approx(r["model_gain"], rel=0.05), r["frequency"]
    # Not the reference platform's frequencies: its own.
    assert summary["scenario"]["platform"] == "examples/compact_hexapod.yaml"
    assert summary["model"]["natural_frequencies_hz"][0] < peak * 1.4


def test_another_pose_and_payload_follow_the_model_and_the_compensation_acts_only_in_motion():
    alignment = "station: {payloads: [known_load_15kg]}\nstart_pose_offset: [0.02, -0.01, 0.005, 0.03, 0.0, 0.0]"
    probe = _scenario(alignment, [1.0])
    peak = round(_model_peak(probe, 0), 1)
    summary = run_bandwidth(_scenario(alignment, [2.0, peak], moving=True), engine="serial")
    held = {round(r["frequency"], 1): r for r in summary["points"] if r["case"] == "held"}
    assert held[peak]["gain"] == pytest.approx(held[peak]["model_gain"], rel=0.05)
    # Held, the set-point stands still: the compensation has nothing to remove.
    assert held[peak]["gain"] == held[peak]["static_gain"]
    moving = {round(r["frequency"], 1): r for r in summary["points"] if r["case"] == "moving"}[2.0]
    run = alignment_run(probe)
    # The admittance turns the sine into speed, g A / (1 + j w tau), through the intention's filter; its
    # inertial wrench -M a (the platform's and the legs' swing, o1 -> the operator point) is what the
    # gravity-only estimate carries beside the push.
    scenario = run.scenario
    g, tau = scenario.controller.admittance.translation_gain, scenario.estimator.intention.filter_time_constant
    w = 2 * math.pi * 2.0
    model = model_of(run)
    T = np.eye(6)
    T[3:, :3] = skew(run.operator_point)
    inertial = np.linalg.solve(T, (model.M - model.M_axial) @ T)[0, 0]
    expected = abs(1.0 - inertial * 1j * w * g / (1.0 + 1j * w * tau))
    assert moving["static_gain"] == pytest.approx(expected, abs=0.1)
    assert moving["gain"] == pytest.approx(1.0, abs=0.05)
    assert moving["intention_off"] == 0.0 and moving["speed"] > 0.002


@pytest.mark.slow
def test_quick_writes_every_output_and_a_report_section(tmp_path):
    out = tmp_path / "experiments" / "bandwidth"
    code = main(["experiment", "bandwidth", str(SCENARIO), "--quick", "--serial", "-o", str(out)])
    assert code == 0
    for name in ("bode.png", "response.csv", "summary.json", "summary.md"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == 2 * 2 * 3 and not summary["failed"]
    for a in summary["cases"]["held"].values():
        assert abs(a["low_gain"] - 1.0) <= 3 * a["low_gain_std"] + 5e-3
    assert main(["report", str(tmp_path / "experiments")]) == 0
    assert "frequency response of the estimated wrench" in (tmp_path / "experiments" / "report.md").read_text()


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ("held: {force: 50.0}", "held.force"),
        ("sweep: {max_frequency: 600.0}", "sweep.max_frequency"),
        ("sweep: {frequencies: [1.0, 700.0]}", "sweep.frequencies"),
        ("moving: {push: 65.0}", "moving.push"),
        ("moving: {start_offset: [0.04, 0.0, 0.0, 0.0, 0.0, 0.0]}", "moving.start_offset"),
        ("axes: [fx, fx]", "axes"),
        ("sweep: {periods: 0}", "sweep.periods"),
    ],
)
def test_bad_input_names_the_field(overrides, field):
    with pytest.raises(SpftInputError) as e:
        load_bandwidth_experiment(SCENARIO, overrides=overrides)
    assert e.value.field == field


def test_bad_input_is_one_line_and_exit_2_with_nothing_written(tmp_path, capsys):
    out = tmp_path / "bw"
    assert main(["experiment", "bandwidth", str(SCENARIO), "--set", "held: {torque: .nan}", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "held.torque" in err
    assert not out.exists()
