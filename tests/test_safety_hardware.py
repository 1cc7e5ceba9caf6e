"""The safety layer on the hardware path: the link's fault classes, played by the fake hardware over memq://.

Each class strikes at ``T_FAULT`` while the operator pushes; the diagram on
the hardware station (watchdog, fault monitor, controller) must stop within
2 control periods of the fault's observable onset (a running clock's: once
its skew passes ``max_clock_skew``), say why in its summary and exit status,
and the set-point must come to rest. A sensor class (a load-cell spike) is
played by the same fake hardware (its simulated station), so the monitor
sees it through the link as it would on a machine.
"""

import json

import pytest

from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.hardware_run import run_on_hardware
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.cli import EXIT_FAULT, main

pytestmark = pytest.mark.sim

T_FAULT = 1.0
SKEW_RATE = 0.1  # s per s: a clock running 10 % fast

CASES = {
    "status_drop": ("{kind: status_drop, start: %g, duration: 0.05}", "station_stale"),
    "sequence_jump": ("{kind: sequence_jump, start: %g, magnitude: 10}", "station_sequence_gap"),
    "sequence_back": ("{kind: sequence_back, start: %g, magnitude: 5}", "station_sequence_gap"),
    "sequence_repeat": ("{kind: sequence_repeat, start: %g, duration: 0.05}", "station_stale"),
    "timestamp_skew": ("{kind: timestamp_skew, start: %g, magnitude: " + str(SKEW_RATE) + "}", "station_clock"),
    "limb_flag": ("{kind: limb_flag, limb: 4, start: %g}", "station_limb_flag"),
    "saturation_flag": ("{kind: saturation_flag, limb: 2, start: %g}", "station_limb_flag"),
    "load_cell_spike": ("{kind: load_cell_spike, limb: 3, start: %g, magnitude: 4000.0}", "load_cell_step"),
}


@pytest.fixture(scope="module")
def overrides(tmp_path_factory):
    scenario = design_calibrated(load_alignment_scenario(), tmp_path_factory.mktemp("cal"))
    return f"""
calibration: {{run: false, file: {scenario.calibration.file}}}
target_pose_offset: [0.004, 0.0, 0.0, 0.0, 0.0, 0.0]
operator: {{start_delay: 0.2}}
max_alignment_time: 1.1
hold_after_aligned: 0.3
"""


def run(overrides, fault: str):
    scenario = load_alignment_scenario(overrides=overrides + f"station: {{faults: [{fault}]}}\n")
    return scenario, run_on_hardware(scenario, in_process=True, progress=None)


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_link_class_stops_the_loop_within_two_control_periods(overrides, case):
    fault, cause = CASES[case]
    scenario, result = run(overrides, fault % T_FAULT)
    summary = result.summary
    assert summary["faults"], summary
    first = summary["faults"][0]
    assert first["cause"] == cause, first
    onset = T_FAULT
    if case == "timestamp_skew":
        onset += scenario.driver.watchdog.max_clock_skew / SKEW_RATE  # observable once past the limit
    period = scenario.controller.period
    assert onset - 1e-9 <= first["time_s"] <= first["detected_s"] <= onset + 2 * period + 1e-9, first
    # The controller stopped (after the start-up stop, which the first enable ended) and came to rest.
    stops = [s for s in summary["stops"] if s["start_s"] > 0.5]
    # (seen at the check, braking from the next update of the motion law)
    assert stops and stops[0]["start_s"] <= first["detected_s"] + period + 1e-9
    assert stops[0]["rest_after_s"] is not None and stops[0]["rest_after_s"] <= 0.015 + 1e-9
    assert stops[0]["cause"] == first["description"]


def test_the_hardware_path_reports_the_fault_in_its_summary_log_and_exit_status(overrides, tmp_path, capsys):
    # A machine clock that jumps back (the eighth link class), through the CLI.
    fault = f"{{kind: timestamp_back, start: {T_FAULT:g}, magnitude: 0.5}}"
    code = main(
        [
            "simulate",
            "--hardware",
            "--in-process",
            "-o",
            str(tmp_path),
            "--set",
            overrides + f"station: {{faults: [{fault}]}}\n",
        ]
    )
    out = capsys.readouterr().out
    assert code == EXIT_FAULT
    summary = json.loads((tmp_path / "summary.json").read_text())
    first = summary["faults"][0]
    assert first["cause"] == "station_clock" and T_FAULT - 1e-9 <= first["time_s"] <= T_FAULT + 0.01
    stops = [s for s in summary["stops"] if s["start_s"] > 0.5]
    assert stops[0]["cause"] == first["description"] and stops[0]["rest_after_s"] <= 0.015 + 1e-9
    # The line names the cause as latched (not the status at the next progress check).
    assert "PROTECTIVE STOP: t = 1.000 s: station_clock" in out
    _check_bag(tmp_path, capsys)


def _check_bag(out, capsys):
    """The run's bag holds the statuses as received, the machine's clock going back included, which estimate refuses."""
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from spft_drake.logio import read_log
    from spft_drake.rosbag import stamp_ns

    limb = read_log(out / "limb_log.csv", allow_nonfinite=True)
    with open(out / "ros2_bag" / "ros2_bag.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [m for _, _, _, m in reader.iter_decoded_messages(topics=["/spft/limbs"])]
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs]
    assert stamps == stamp_ns(limb.t).tolist()
    np.testing.assert_array_equal([m.position for m in msgs], limb.lengths)
    back = int(np.flatnonzero(np.diff(stamps) < 0)[0]) + 2  # the first message stamped before the one before it
    assert main(["estimate", str(out / "ros2_bag"), "-o", str(out / "est.csv")]) == 2
    assert f"topic '/spft/limbs', message {back}: stamp" in capsys.readouterr().err
    assert not (out / "est.csv").exists()
