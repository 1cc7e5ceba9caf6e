"""A run's own logs through the offline CLI: the same wrench, the same calibration, in every format.

``spft simulate`` writes ``limb_log.csv`` (every sensor sample) and
``loop_log.csv`` (what the loop computed). Reprocessing the limb log with
``spft estimate`` and the run's calibration must give the loop's
gravity-compensated wrench, for the paper's and the extended model, and
``spft calibrate`` on its calibration phase the run's own identification.
"""

import csv
import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.simulate import simulate
from spft_drake.cli import main
from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import identify_gravity, load_calibration, save_calibration
from spft_drake.logio import read_log
from spft_drake.logs import POSE_COLUMNS, WRENCH_COLUMNS
from spft_drake.stations.stewart_station import nominal_geometry
from spft_drake.systems.calibration_run import PHASE_NAMES

pytestmark = pytest.mark.sim

SHORT_CALIBRATION = (
    "calibration: {n_poses: 6, timing: {settle_time: 0.05, average_time: 0.05, max_speed: 0.08,"
    " max_angular_speed: 0.2}}\n"
)
SHORT_ALIGNMENT = "target_pose_offset: [0.006, 0.002, 0, 0, 0, 0]\nmax_alignment_time: 1.5\n"


def _read_csv(path):
    rows = list(csv.DictReader(path.read_text().splitlines()))
    return {k: [r[k] for r in rows] for k in rows[0]}


def _floats(cells):
    return np.array([float(c) if c != "" else np.nan for c in cells])


def _fk_lag(scenario) -> float:
    return scenario.estimator.forward_kinematics.log_lag()


def _compare(loop_log, estimate, t_from: float, lag: float) -> float:
    """Largest |offline - loop| over the loop's rows from t_from; the loop's row at t is the limb row at t - lag."""
    loop = _read_csv(loop_log)
    offline = _read_csv(estimate)
    t_off = _floats(offline["t"])
    index = {round(t * 1e6): k for k, t in enumerate(t_off)}
    t_loop = _floats(loop["t"])
    rows = [(j, index[round((t - lag) * 1e6)]) for j, t in enumerate(t_loop) if t >= t_from]
    assert len(rows) > 100
    worst = 0.0
    for name in WRENCH_COLUMNS:
        a, b = _floats(loop[name]), _floats(offline[name])
        worst = max(worst, max(abs(a[j] - b[k]) for j, k in rows))
    for name in POSE_COLUMNS:
        a, b = _floats(loop[name]), _floats(offline[name])
        assert max(abs(a[j] - b[k]) for j, k in rows) < 1e-8  # the loop's FK stops at 1 nm
    return worst


@pytest.fixture(scope="module")
def calibrated_run(tmp_path_factory):
    """A short demo: the extended model identified in the loop, then the operator pushes."""
    out = tmp_path_factory.mktemp("run")
    scenario = load_alignment_scenario(overrides=SHORT_CALIBRATION + SHORT_ALIGNMENT)
    result = simulate(scenario, output_dir=out, record=False, progress=None)
    return scenario, out, result


def test_the_limb_log_is_every_sample_as_read(calibrated_run):
    scenario, out, result = calibrated_run
    log = read_log(out / "limb_log.csv")
    period = 1.0 / scenario.station.sensors.sample_rate
    assert np.allclose(np.diff(log.t), period)
    assert log.t[-1] == pytest.approx(result.summary["simulated_time_s"], abs=1.5 * period)
    phases = set(log.extra["phase"])
    assert phases <= set(PHASE_NAMES.values()) | {"align"} and {"average", "move", "align"} <= phases
    ids = [p for p in log.extra["pose_id"] if p]
    assert sorted(set(ids), key=int) == [str(k) for k in range(1, scenario.calibration.n_poses + 1)]
    # Exactly the samples the calibration run averaged: average_time of them per pose.
    per_pose = round(scenario.calibration.timing.average_time / scenario.calibration.timing.period)
    assert all(ids.count(str(k)) == per_pose for k in range(1, scenario.calibration.n_poses + 1))


def test_offline_estimate_reproduces_the_loop_with_the_extended_model(calibrated_run, tmp_path, capsys):
    scenario, out, result = calibrated_run
    assert load_calibration(out / "calibration.yaml", nominal_geometry(scenario.station)).model == "extended"
    est = tmp_path / "estimate.csv"
    args = ["estimate", str(out / "limb_log.csv"), "--calibration", str(out / "calibration.yaml"), "-o", str(est)]
    assert main(args) == 0
    # From the first loop sample after the identified model was latched.
    t_from = result.summary["calibration_end_s"] + scenario.estimator.gravity_compensation.model_update_period
    worst = _compare(out / "loop_log.csv", est, t_from, _fk_lag(scenario))
    print(f"offline vs loop: {worst:.3g} N")
    assert worst < 1e-6, worst
    # The same numbers through Parquet, both ways.
    pq_log, pq_est = tmp_path / "limb_log.parquet", tmp_path / "estimate.parquet"
    assert main(["estimate", str(out / "limb_log.csv"), "-o", str(tmp_path / "raw.csv")]) == 0
    from spft_drake.logio import write_log

    log = read_log(out / "limb_log.csv")
    write_log(pq_log, log.t, log.lengths, log.forces, log.extra)
    assert main(["estimate", str(pq_log), "--calibration", str(out / "calibration.yaml"), "-o", str(pq_est)]) == 0
    table = pq.read_table(pq_est)
    offline = _read_csv(est)
    for name in ("t", *POSE_COLUMNS, *WRENCH_COLUMNS):
        np.testing.assert_array_equal(table.column(name).to_numpy(zero_copy_only=False), _floats(offline[name]))
    assert table.column("pose_id").to_pylist() == offline["pose_id"]


def test_offline_calibrate_repeats_the_loops_identification(calibrated_run, tmp_path, capsys):
    scenario, out, result = calibrated_run
    cal = tmp_path / "offline.yaml"
    args = ["calibrate", str(out / "limb_log.csv"), "--gravity-model", "extended", "-o", str(cal)]
    assert main(args) == 0
    assert "grouped by column 'pose_id'" in capsys.readouterr().out
    geometry = nominal_geometry(scenario.station)
    offline, loop = load_calibration(cal, geometry), load_calibration(out / "calibration.yaml", geometry)
    ident = result.summary["calibration"]["identification"]
    std = np.array([ident["standard_errors"][k] for k in ("weight",)] + ident["standard_errors"]["leg_parameters"])
    assert abs(offline.weight - loop.weight) < 1e-3 * std[0]
    assert np.abs(offline.leg_parameters - loop.leg_parameters).max() < 1e-3 * std[1:].min()
    offsets_std = np.array(ident["standard_errors"]["load_cell_offsets"])
    assert np.all(np.abs(offline.load_cell_offsets - loop.load_cell_offsets) < 1e-3 * offsets_std)
    np.testing.assert_allclose(offline.barycenter, loop.barycenter, rtol=0, atol=1e-9)


def test_offline_estimate_reproduces_the_loop_with_the_papers_model(tmp_path):
    scenario = load_alignment_scenario()
    geometry = nominal_geometry(scenario.station)
    poses = calibration_poses(geometry, 18)
    # Any paper-model calibration will do: the loop and the CLI must agree on it.
    from spft_drake.alignment.resolved_run import resolve_run

    cal = tmp_path / "paper.yaml"
    save_calibration(cal, identify_gravity(poses, resolve_run(scenario).nominal_gravity_model.wrench(poses)))
    scenario = load_alignment_scenario(overrides=f"calibration: {{run: false, file: {cal}}}\n" + SHORT_ALIGNMENT)
    out = tmp_path / "run"
    simulate(scenario, output_dir=out, record=False, progress=None)
    summary = json.loads((out / "summary.json").read_text())
    assert {"limb_log", "loop_log"} <= set(summary["outputs"])
    est = tmp_path / "estimate.csv"
    assert main(["estimate", str(out / "limb_log.csv"), "--calibration", str(cal), "-o", str(est)]) == 0
    worst = _compare(out / "loop_log.csv", est, 0.01, _fk_lag(scenario))
    print(f"offline vs loop: {worst:.3g} N")
    assert worst < 1e-6, worst
