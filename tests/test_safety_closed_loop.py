"""The safety layer in the closed loop, on the simulated station: every fault class caught, nothing else.

The fault matrix (``spft faults --quick``) injects each class while the
simulated operator moves the platform (a drift: while it holds still) and
compares with a fault-free baseline of the same seeds, sample for sample,
for the fault's observable onset. Each class must be caught by the check
meant for it within 2 control periods of that onset, the set-point must be
at rest within 15 ms after the stop, and no workspace, stroke or limb-force
limit may be violated. The no-fault runs (the demo's loop, the fixtures on an
as-built machine, ten operator and noise seeds) must raise nothing.
"""

import json

import pytest

from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.fault_campaign import default_cases, run_fault_matrix
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.simulate import simulate
from spft_drake.cli import EXIT_FAULT, main

pytestmark = pytest.mark.sim

#: The check each class must be caught by.
EXPECTED = {
    "nan_encoder": "encoder_nonfinite",
    "nan_load_cell": "load_cell_nonfinite",
    "stuck_encoder": "encoder_stuck",
    "encoder_jump": "encoder_rate",
    "pose_offset": "encoder_rate",
    "load_cell_spike": "load_cell_step",
    "load_cell_clip": "load_cell_flat",
    "load_cell_drift": "load_cell_drift",
    "shove": "wrench_overforce",
}


@pytest.fixture(scope="module")
def matrix(tmp_path_factory):
    folder = tmp_path_factory.mktemp("faults")
    scenario = design_calibrated(load_alignment_scenario(), folder)
    # The simulated station's classes (the link's run on the hardware path: tests/test_safety_hardware.py).
    cases = [case for case in default_cases(scenario) if not case.on_link]
    return run_fault_matrix(scenario, cases=cases, folder=folder, progress=None)


def test_the_fault_free_baselines_raise_nothing(matrix):
    assert matrix["baseline"]["false_alarms"] == 0
    assert matrix["baseline"]["faults"] == []


@pytest.mark.parametrize("case", sorted(EXPECTED))
def test_each_fault_class_is_caught_by_its_check_within_two_control_periods(matrix, case):
    row = next(r for r in matrix["cases"] if r["case"] == case)
    assert row["detected"], row
    assert row["detected_by"] == EXPECTED[case], row
    fault = row["faults"][0]
    if fault["kind"] not in ("pose_offset", "shove"):
        assert row["limb"] == fault["limb"], row
    assert row["observable_onset_s"] is not None
    if case != "load_cell_drift":  # a slow fault: judged by its size when caught (below)
        assert 0.0 <= row["latency_s"] <= 2 * matrix["control_period_s"] + 1e-9, row
    # At rest within 15 ms after the stop, at the stop deceleration: never a velocity step.
    assert row["stop_s"] is not None and row["setpoint_at_rest_after_stop_s"] <= 0.015 + 1e-9, row
    assert row["limit_violations"] == [], row


def test_a_drift_is_stopped_before_the_platform_moves_on_its_own(matrix):
    row = next(r for r in matrix["cases"] if r["case"] == "load_cell_drift")
    # The operator never pushed: the platform did not move, neither did the set-point.
    assert row["setpoint_excursion_m"] == 0.0 and row["setpoint_excursion_rad"] == 0.0
    assert row["true_excursion_m"] < 2e-5
    drift = row["faults"][0]
    error_at_detection = drift["magnitude"] * (row["detected_s"] - drift["start"])
    # Caught within 5 N of the drift limit (25 N) past where its low-passed error crossed it (the
    # compensated wrench at rest carries the gravity model's own error too), well short of the 60 N a
    # push needs to move the platform.
    assert row["latency_s"] >= 0.0
    assert 25.0 < error_at_detection < 25.0 + drift["magnitude"] * 0.1 + 5.0


def test_the_platform_barely_moves_after_a_caught_fault(matrix):
    # From the onset: at most what the set-point did in the periods before it was stopped, and what
    # the legs take to follow (0.5 mm at the speed cap); a shove also deflects the legs.
    for row in matrix["cases"]:
        assert row["setpoint_excursion_m"] < 5e-4, row
        assert row["true_excursion_m"] < (1.5e-3 if row["case"] == "shove" else 5e-4), row


SHORT = """
target_pose_offset: [0.004, 0.0, 0.0, 0.0, 0.0, 0.0]
operator: {start_delay: 0.2, seed: %d}
station: {sensors: {seed: %d}%s}
max_alignment_time: %g
hold_after_aligned: 0.3
"""


@pytest.fixture(scope="module")
def calibration_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cal")
    return design_calibrated(load_alignment_scenario(), folder).calibration.file


@pytest.mark.parametrize("seed", range(10))
def test_ten_operator_and_noise_seeds_raise_no_fault(calibration_file, seed):
    # The grip, the push and the approach at speed: the first 2 s of each alignment.
    overrides = f"calibration: {{run: false, file: {calibration_file}}}" + SHORT % (seed, 100 + seed, "", 2.0)
    result = simulate(load_alignment_scenario(overrides=overrides), output_dir=None, record=False, progress=None)
    assert result.summary["faults"] == [], result.summary["faults"]
    assert result.summary["stops"] == []
    _, q = result.logs["pose_setpoint"]
    assert q[-1, 0] - q[0, 0] > 1e-3  # it moved


@pytest.mark.slow
def test_the_fixtures_on_an_as_built_machine_raise_no_fault():
    # The fixtures mounted (1912 N moving) on an as-built machine (joint centres 0.2 mm off, load cells
    # with offsets and gain errors), calibrated in the loop by the extended model, then pushed.
    station = ", fixtures: true, as_built: {joint_centre_std: 2.0e-4, load_cell_offset_std: 15.0,"
    station += " load_cell_gain_std: 0.01, seed: 7}"
    # Quick moves between the poses (and so quick limbs: no false alarm from the rate checks either).
    timing = "{settle_time: 0.1, average_time: 0.05, max_speed: 0.08, max_angular_speed: 0.3}"
    overrides = f"calibration: {{n_poses: 8, timing: {timing}}}" + SHORT % (1, 11, station, 2.0)
    result = simulate(load_alignment_scenario(overrides=overrides), output_dir=None, record=False, progress=None)
    assert result.identification is not None, result.summary.get("reason")
    assert result.summary["faults"] == [], result.summary["faults"]
    _, q = result.logs["pose_setpoint"]
    assert q[-1, 0] - q[0, 0] > 1e-3  # the operator moved it after the calibration run


def test_simulate_reports_a_fault_in_its_summary_log_and_exit_status(calibration_file, tmp_path, capsys):
    overrides = f"calibration: {{run: false, file: {calibration_file}}}" + SHORT % (
        3,
        1,
        ", faults: [{kind: load_cell_spike, limb: 2, start: 1.2034, magnitude: 3000.0}]",
        4.0,
    )
    code = main(["simulate", "--no-replay", "-o", str(tmp_path), "--set", overrides])
    out = capsys.readouterr().out
    assert code == EXIT_FAULT
    summary = json.loads((tmp_path / "summary.json").read_text())
    (fault,) = summary["faults"]
    assert fault["cause"] == "load_cell_step" and fault["limb"] == 2
    # The first sample at or after the start: 1.204 s.
    assert fault["time_s"] == pytest.approx(1.204, abs=1e-9)
    assert fault["detected_s"] == pytest.approx(1.205, abs=1e-9)  # the next check: the controller stops there
    assert fault["latency_s"] == pytest.approx(1.205 - 1.2034, abs=1e-9)
    assert summary["stops"][0]["cause"] == fault["description"]
    assert summary["injected_faults"][0]["kind"] == "load_cell_spike"
    assert summary["monitor_limits"]["load_cell_step_limit"] == 1000.0
    # The line at the stop names the cause, when it happened; the run ends soon after.
    assert "PROTECTIVE STOP at t = 1.204 s: load_cell_step on limb 2" in out
    assert "FAULT (load_cell_step on limb 2" in out
    assert summary["simulated_time_s"] < 2.0


def test_link_faults_need_the_fake_hardware(calibration_file, tmp_path, capsys):
    overrides = f"calibration: {{run: false, file: {calibration_file}}}" + SHORT % (
        3,
        1,
        ", faults: [{kind: timestamp_back, start: 1.0, magnitude: 0.5}]",
        2.0,
    )
    assert main(["simulate", "--no-replay", "-o", str(tmp_path), "--set", overrides]) == 2
    err = capsys.readouterr().err
    assert "timestamp_back" in err and "--hardware --in-process" in err and "station.faults" in err
    assert not (tmp_path / "summary.json").exists()


def test_a_fault_kind_with_a_wrong_magnitude_is_refused(capsys):
    code = main(
        ["simulate", "--no-replay", "--set", "station: {faults: [{kind: load_cell_clip, limb: 2, start: 1.0}]}"]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "station.faults[0].magnitude" in err and "clip level" in err
    code = main(["simulate", "--no-replay", "--set", "station: {faults: [{kind: smoke, start: 1.0}]}"])
    assert code == 2
    assert "smoke" in capsys.readouterr().err


def test_a_fault_during_the_calibration_run_ends_it_with_the_cause(tmp_path, capsys):
    overrides = (
        "calibration: {n_poses: 4, timing: {settle_time: 0.05, average_time: 0.05, max_speed: 0.08}}\n"
        "station: {faults: [{kind: stuck_encoder, limb: 6, start: 0.3}]}\n"
        "hold_after_aligned: 0.0"
    )
    code = main(["simulate", "--no-replay", "-o", str(tmp_path), "--set", overrides])
    out = capsys.readouterr().out
    assert code == EXIT_FAULT
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["converged"] is False and summary["calibration"]["failed"]
    assert "stopped by a fault during the calibration run" in summary["reason"]
    assert summary["faults"][0]["cause"] == "encoder_stuck" and summary["faults"][0]["limb"] == 6
    assert "CALIBRATION FAILED" in out and "encoder_stuck on limb 6" in out
    assert (tmp_path / "limb_log.csv").stat().st_size > 1000
    assert summary["simulated_time_s"] < 1.0
