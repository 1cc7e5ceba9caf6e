"""The cooperative alignment run (issue 36): two platforms align one component by a simulated hand.

Checked against the plant's truth: the component's reference point against
its target, the internal wrench from the attachments' reactions against the
push the hand applied, and a misplaced base's squeeze with and without the
internal-wrench loop.
"""

import json

import numpy as np
import pytest

from spft_drake.cooperative.run import reference_error, run_cooperative
from spft_drake.cooperative.scenario import load_cooperative_run

pytestmark = pytest.mark.sim

SHORT = """target_pose_offset: [0.004, -0.003, 0.002, 0.0012, -0.0009, 0.006]
hold_after_aligned: 0.5
max_alignment_time: 25.0
"""


def test_two_platforms_align_the_component_by_hand_with_the_internal_wrench_held_down():
    run = load_cooperative_run(overrides=SHORT)
    summary = run_cooperative(run).summary
    assert summary["reason"] == "aligned" and not summary["faults"]
    assert not summary["workspace_limit_hit"] and not summary["stroke_limit_hit"]
    assert summary["final_position_error_m"] <= run.scenario.position_tolerance
    assert summary["final_orientation_error_rad"] <= run.scenario.orientation_tolerance
    # While the hand pushes, what the platforms squeeze into the component stays a small part of the push.
    assert summary["max_internal_force_while_pushing_N"] < 0.15 * summary["max_push_N"]
    assert summary["max_push_N"] > 60.0  # the hand did push past the intention's threshold
    # The push estimate follows the truth to the load cells' noise: per sample within a few per cent of the
    # error their noise alone leaves (the estimate's own standard errors), low-passed as the intention reads it
    # within 30 % for the force and 50 % for the moment (a 25 s run's low-passed RMS is itself uncertain by some
    # 10 %). The set-point's inertia instead of the servo model's leaves 2.1 and 1.5 times the floor per sample.
    error, floor = summary["push_error"], summary["push_error"]["noise_floor"]
    assert error["force_rms_N"] < 1.15 * floor["force_rms_N"]
    assert error["torque_rms_Nm"] < 1.15 * floor["torque_rms_Nm"]
    assert error["low_passed"]["force_rms_N"] < 1.3 * floor["low_passed"]["force_rms_N"]
    assert error["low_passed"]["torque_rms_Nm"] < 1.5 * floor["low_passed"]["torque_rms_Nm"]
    # The internal wrench estimate follows the plant's (its constraint forces) to its own noise floor too,
    # at every attachment, while the component moves.
    internal = summary["internal_error"]
    assert internal["force_rms_N"] < 1.15 * internal["noise_floor"]["force_rms_N"]
    assert internal["torque_rms_Nm"] < 1.15 * internal["noise_floor"]["torque_rms_Nm"]


def test_a_misplaced_base_strains_the_component_until_the_loop_relieves_it():
    error = np.random.default_rng(1).uniform(-1, 1, 3) * 4e-4
    text = ", ".join(f"{e:.6f}" for e in error)
    overrides = (
        "cell:\n  platforms:\n    - {name: left, base_pose: [-1.25, 0, 0, 0, 0, 0], station: {fixtures: true}}\n"
        f"    - {{name: right, base_pose: [1.25, 0, 0, 0, 0, 0], base_pose_error: [{text}, 0, 0, 0],"
        " station: {fixtures: true}}\n"
        "operator: {start_delay: 100.0}\nmax_alignment_time: 1.0\n"
    )
    run = load_cooperative_run(overrides=overrides)
    forces = {}
    for loop in (False, True):
        _, internal = run_cooperative(run, internal_loop=loop).logs["internal_wrench_true"]
        forces[loop] = np.linalg.norm(internal[-1].reshape(2, 6)[:, :3], axis=1).max()
    # Without the loop the base's fraction of a millimetre squeezes at about the legs' 8 N/um pair stiffness.
    assert forces[False] > 2e6 * np.abs(error).max()
    assert forces[True] < 0.05 * forces[False]


def test_spft_cooperative_writes_the_run_and_says_whether_it_aligned(tmp_path, capsys):
    from spft_drake.cli import main

    out = tmp_path / "run"
    assert main(["cooperative", "--no-replay", "-o", str(out), "--set", "max_alignment_time: 0.3"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reason"] == "timed out" and summary["t_end_s"] == pytest.approx(0.3)
    rows = (out / "cooperative_log.csv").read_text().splitlines()
    assert rows[0].split(",")[:2] == ["t", "component_x"] and len(rows) == 1 + 61
    assert "timed out" in capsys.readouterr().err
    # Bad input: a clear message naming the field, exit 2, no traceback, nothing written.
    bad = tmp_path / "bad"
    assert main(["cooperative", "--no-replay", "-o", str(bad), "--set", "cell: {settle_time: -1}"]) == 2
    err = capsys.readouterr().err
    assert "settle_time" in err and "Traceback" not in err and not bad.exists()


def _with_right_fault(fault: str) -> str:
    """SHORT with a fault on the right platform's sensors (both platforms as the shipped cell has them)."""
    station = "{platform: reference_platform.yaml, fixtures: true, sensors: {load_cell_noise_std: 4.939,"
    station += " load_cell_common_noise_std: 1.731, seed: %d}, as_built: {seed: %d}%s}"
    faults = f", faults: [{fault}]"
    return SHORT + (
        "cell:\n  platforms:\n"
        f"    - {{name: left, base_pose: [-1.25, 0, 0, 0, 0, 0], station: {station % (11, 12, '')}}}\n"
        f"    - {{name: right, base_pose: [1.25, 0, 0, 0, 0, 0], station: {station % (21, 22, faults)}}}\n"
    )


def test_a_fault_on_either_platform_stops_both_under_control():
    run = load_cooperative_run(
        overrides=_with_right_fault("{kind: load_cell_spike, limb: 3, start: 1.2, magnitude: 5000.0}")
    )
    result = run_cooperative(run)
    (fault,) = result.summary["faults"]
    assert fault["platform"] == "right" and fault["cause"] == "load_cell_step" and fault["limb"] == 3
    assert 1.2 <= fault["time_s"] <= 1.2015 and fault["detected_s"] <= 1.21
    t, poses = result.logs["component_pose_true"]
    speed = np.linalg.norm(np.diff(poses[:, :3], axis=0), axis=1) / np.diff(t)
    assert speed[(t[1:] > 1.0) & (t[1:] < 1.2)].max() > 2e-3  # it was moving when the fault came
    assert speed[t[1:] > 1.4].max() < 1e-4  # and both stopped, together
    _, internal = result.logs["internal_wrench_true"]
    late = internal[t > 1.2].reshape(-1, 2, 6)
    assert np.linalg.norm(late[:, :, :3], axis=2).max() < 50.0  # nothing squeezed on the way
    assert result.summary["reason"] != "aligned"


def test_three_turned_platforms_move_a_plate_from_a_scenario_that_gives_only_its_cell(tmp_path, plate_cell):
    """A cell no shipped file has (three platforms, each base turned, a 600 kg plate off-centre), in a scenario
    that states only the cell and the target: the chain is the shipped one's (``cooperative.yaml``), and the push
    the intention reads follows the plant's (noise-free sensors: what is left is the model's). A single
    platform's set-point compensation, the estimator's own default, left 40-50 N of the plate's inertia in it
    and the plate buzzed in place."""
    (tmp_path / "run.yaml").write_text(
        plate_cell + "operator: {handle_point: [1.5, 0.0, 0.3]}\n"
        "target_pose_offset: [0.003, -0.002, 0.001, 0.0, 0.0, 0.002]\nmax_alignment_time: 1.2\n"
    )
    run = load_cooperative_run(tmp_path / "run.yaml")
    assert run.scenario.estimator.dynamic_compensation.servo_model  # the shipped chain, not the bare defaults
    summary = run_cooperative(run).summary
    assert not summary["faults"] and summary["max_push_N"] > 60.0
    start = reference_error(run, run.start_pose)[0]
    assert summary["final_position_error_m"] < 0.8 * start
    assert summary["push_error"]["force_rms_N"] < 8.0
    assert summary["internal_error"]["force_rms_N"] < 2.0
