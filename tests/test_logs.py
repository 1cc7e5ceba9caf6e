"""CSV log I/O and the log-level chain (spft_drake.logs)."""

import csv
import math

import numpy as np
import pytest

from spft_drake.core.chain import estimate_batch
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import FkStatus, inverse_kinematics
from spft_drake.core.wrench import limb_forces_for_wrench
from spft_drake.errors import SpftInputError
from spft_drake.logs import (
    ESTIMATE_COLUMNS,
    LOG_COLUMNS,
    calibrate_log,
    estimate_log,
    format_estimate_csv,
    format_log_csv,
    group_by_label,
    group_consecutive_poses,
    read_estimate_wrenches,
    read_log,
    read_table,
)


def _gravity(geometry):
    return GravityModel(weight=geometry.platform.mass * geometry.gravity, barycenter=geometry.platform.barycenter)


def _unloaded(geometry, q):
    """Exact lengths and limb forces of the unloaded platform at poses q."""
    return inverse_kinematics(geometry, q), limb_forces_for_wrench(geometry, q, _gravity(geometry).wrench(q))


def _write(path, text):
    path.write_text(text)
    return path


def test_float_round_trip_is_exact(tmp_path, rng):
    n = 200
    # Awkward doubles: wide exponents, subnormals, negative zero.
    t = rng.uniform(0, 1e4, n)
    lengths = rng.uniform(0.6, 1.0, (n, 6)) * 10.0 ** rng.integers(-300, 300, (n, 6))
    forces = rng.normal(0, 1, (n, 6)) / 3.0
    forces[0, 0], forces[1, 1] = 5e-324, -0.0
    path = _write(tmp_path / "log.csv", format_log_csv(t, lengths, forces))
    log = read_log(path)
    assert np.array_equal(log.t, t)
    assert np.array_equal(log.lengths, lengths)
    assert np.array_equal(log.forces, forces)
    assert math.copysign(1.0, log.forces[1, 1]) == -1.0


def test_columns_any_order_whitespace_bom_and_extras_kept(tmp_path):
    order = ["f3", " note ", "l1", "t", "l2 ", "f1", "l3", "f2", "l4", "l5", "  pose_id", "l6", "f4", "f5", "f6"]
    values = {c.strip(): str(k + 0.5) for k, c in enumerate(order)}
    values["note"] = 'a "quoted", comma'
    values["pose_id"] = "p1"
    out = [",".join(order)]
    row = [values[c.strip()] for c in order]
    out.append(",".join('"a ""quoted"", comma"' if v.startswith("a ") else f" {v} " for v in row))
    out.append("")  # trailing blank line
    path = _write(tmp_path / "log.csv", "\ufeff" + "\n".join(out) + "\n")
    log = read_log(path)
    assert log.lengths[0].tolist() == [float(values[f"l{i}"]) for i in range(1, 7)]
    assert log.forces[0].tolist() == [float(values[f"f{i}"]) for i in range(1, 7)]
    assert log.t[0] == float(values["t"])
    assert list(log.extra) == ["note", "pose_id"]
    assert log.extra["note"] == ['a "quoted", comma']
    assert log.extra["pose_id"] == [" p1 "]  # text is carried through as read
    assert log.rows.tolist() == [1]


def test_rows_are_numbered_from_one_and_count_blank_lines(tmp_path):
    good = ",".join(["1"] + ["0.8"] * 6 + ["-100"] * 6)
    bad = ",".join(["2"] + ["0.8"] * 5 + ["x"] + ["-100"] * 6)
    path = _write(tmp_path / "log.csv", ",".join(LOG_COLUMNS) + f"\n{good}\n\n{good}\n{bad}\n")
    with pytest.raises(SpftInputError) as e:
        read_log(path)
    assert (e.value.row, e.value.field) == (4, "l6")
    assert str(e.value) == f"{path}: row 4: field 'l6': 'x' is not a number"


def test_missing_column_hint_on_case(tmp_path):
    header = ",".join(c.upper() if c == "f2" else c for c in LOG_COLUMNS)
    path = _write(tmp_path / "log.csv", header + "\n" + ",".join(["1"] * 13) + "\n")
    with pytest.raises(SpftInputError, match="found 'F2': names are case-sensitive") as e:
        read_log(path)
    assert e.value.field == "f2"


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty file"),
        ("\n\n", "empty file"),
        (",".join(LOG_COLUMNS) + "\n", "no data rows"),
        (",".join(LOG_COLUMNS) + ",l1\n", "appears twice"),
        (",".join(LOG_COLUMNS) + ",,x\n", "column 14 of the header has no name"),
        (",".join(LOG_COLUMNS) + "\n" + ",".join(["1"] * 12) + "\n", "row 1: has 12 fields, the header has 13"),
        (",".join(LOG_COLUMNS) + "\n" + "," * 12 + "\n", "row 1: field 't': empty cell"),
    ],
)
def test_malformed_tables(tmp_path, text, message):
    path = _write(tmp_path / "log.csv", text)
    with pytest.raises(SpftInputError, match=message):
        read_log(path)


def test_nonfinite_cells_strict_and_lenient(tmp_path):
    rows = [["1"] + ["0.8"] * 6 + ["-100"] * 6 for _ in range(4)]
    rows[1][2] = "nan"
    rows[2][9] = " "
    rows[3][12] = "-inf"
    path = _write(tmp_path / "log.csv", ",".join(LOG_COLUMNS) + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    with pytest.raises(SpftInputError, match="row 2: field 'l2': 'nan' is not a finite number"):
        read_log(path)
    log = read_log(path, allow_nonfinite=True)
    assert log.nonfinite.tolist() == [False, True, True, True]
    assert np.isnan(log.lengths[1, 1]) and np.isnan(log.forces[2, 2]) and log.forces[3, 5] == -np.inf
    # t is a row's identity, never a missing reading.
    rows[0][0] = "nan"
    _write(path, ",".join(LOG_COLUMNS) + "\n" + "\n".join(",".join(r) for r in rows) + "\n")
    with pytest.raises(SpftInputError, match="row 1: field 't'"):
        read_log(path, allow_nonfinite=True)


def test_estimate_csv_round_trip_and_failed_rows(tmp_path, geometry, rng):
    n = 30
    q = geometry.sample_workspace(n, rng)
    lengths, forces = _unloaded(geometry, q)
    forces = forces + rng.normal(0, 50, forces.shape)
    lengths[3, 2] = geometry.stroke.max_length + 0.1  # no pose
    lengths[5, 0] = np.nan
    forces[7, 4] = np.nan
    note = [f"s{k}" for k in range(n)]
    path = _write(tmp_path / "log.csv", format_log_csv(np.arange(n) * 1e-3, lengths, forces, {"note": note}))
    log = read_log(path, allow_nonfinite=True)
    est = estimate_log(geometry, log, _gravity(geometry))
    status = [s.value for s in est.status]
    assert status[3] == "stroke" and status[5] == "nonfinite" and status[7] == "nonfinite"
    assert status.count("ok") == n - 3
    # A missing force leaves the pose valid; the wrench goes.
    np.testing.assert_allclose(est.poses[7], q[7], atol=1e-9)
    assert np.all(np.isnan(est.wrenches[[3, 5, 7]])) and np.all(np.isnan(est.poses[[3, 5]]))
    assert est.status_counts() == {"ok": n - 3, "stroke": 1, "nonfinite": 2}
    assert est.summary_line() == f"{n} rows: {n - 3} ok; not ok: stroke 1, nonfinite 2; gravity-compensated"

    out = _write(tmp_path / "est.csv", format_estimate_csv(est))
    with out.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(ESTIMATE_COLUMNS) + ["note"]
    assert [r["note"] for r in rows] == note
    assert rows[3]["x"] == "" and rows[3]["Fx"] == "" and rows[3]["status"] == "stroke"
    ok = np.flatnonzero([s is FkStatus.OK for s in est.status])
    back = np.array([[float(rows[k][c]) for c in ("x", "y", "z", "alpha", "beta", "gamma")] for k in ok])
    assert np.array_equal(back, est.poses[ok])

    read = read_estimate_wrenches(out)
    assert np.array_equal(read.wrenches, est.wrenches[ok])
    assert read.status_counts == est.status_counts()


def test_read_estimate_rejects_unknown_status_and_bad_ok_rows(tmp_path):
    header = "t,Fx,Fy,Fz,Mx,My,Mz,status\n"
    path = _write(tmp_path / "e.csv", header + "0,1,2,3,4,5,6,ok\n1,,,,,,,stroke\n2,1,2,3,4,5,6,OK\n")
    with pytest.raises(SpftInputError, match="row 3: field 'status': unknown status 'OK'"):
        read_estimate_wrenches(path)
    _write(path, header + "0,1,2,3,4,5,6,ok\n1,,,,,,,stroke\n2,1,2,,4,5,6,ok\n")
    with pytest.raises(SpftInputError, match="row 3: field 'Fz': empty cell"):
        read_estimate_wrenches(path)
    _write(path, "t,Fx,Fy,Fz,Mx,My,Mz\n0,1,2,3,4,5,6\n")
    with pytest.raises(SpftInputError, match="field 'status': missing column"):
        read_estimate_wrenches(path)


def test_read_table_unreadable(tmp_path):
    with pytest.raises(SpftInputError, match="cannot read file"):
        read_table(tmp_path / "absent.csv", ("t",))
    (tmp_path / "bin.csv").write_bytes(b"t\n\xff\xfe\x00\n")
    with pytest.raises(SpftInputError, match="not a UTF-8 text file"):
        read_table(tmp_path / "bin.csv", ("t",))


def test_group_by_label_first_seen_order():
    assert group_by_label(["b", "a ", "b", "c", " a"]).tolist() == [0, 1, 0, 2, 1]


def test_group_consecutive_poses_anchors_on_first_row():
    # A slow drift of 0.04 mm per row: anchored groups never span more than
    # the 0.1 mm tolerance, where comparing neighbours would chain all rows.
    q = np.zeros((10, 6))
    q[:, 0] = np.arange(10) * 0.04e-3
    labels = group_consecutive_poses(q, 1e-4, 1e-4)
    assert labels.tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2, 3]
    q[:, 0] = 0.0
    q[5:, 4] = 2e-4  # a tilt step
    assert group_consecutive_poses(q, 1e-4, 1e-4).tolist() == [0] * 5 + [1] * 5


def _calibration_log(geometry, rng, *, n_poses=18, per_pose=20, length_noise=2e-6, force_noise=2.0):
    q = geometry.sample_workspace(n_poses, rng)
    lengths, forces = _unloaded(geometry, q)
    lengths = np.repeat(lengths, per_pose, axis=0) + rng.normal(0, length_noise, (n_poses * per_pose, 6))
    forces = np.repeat(forces, per_pose, axis=0) + rng.normal(0, force_noise, (n_poses * per_pose, 6))
    return q, lengths, forces


def test_calibrate_log_consecutive_and_by_label_agree(tmp_path, geometry, rng):
    q, lengths, forces = _calibration_log(geometry, rng)
    n = lengths.shape[0]
    t = np.arange(n) * 0.01
    log = read_log(_write(tmp_path / "a.csv", format_log_csv(t, lengths, forces)))
    cal = calibrate_log(geometry, log)
    assert cal.rows_per_pose.tolist() == [20] * 18
    assert "consecutive rows within 0.1 mm and 0.01 deg" in cal.grouping
    np.testing.assert_allclose(cal.poses, q, atol=2e-5)
    truth = _gravity(geometry)
    ident = cal.identification
    assert abs(ident.model.weight - truth.weight) < 4 * ident.weight_std
    assert np.all(np.abs(ident.model.barycenter - truth.barycenter) < 4 * ident.barycenter_std)

    # The same rows shuffled, with a pose label: the same groups, the same model.
    perm = rng.permutation(n)
    labels = [f"p{k // 20}" for k in range(n)]
    extra = {"pose_id": [labels[k] for k in perm]}
    log2 = read_log(_write(tmp_path / "b.csv", format_log_csv(t[perm], lengths[perm], forces[perm], extra)))
    cal2 = calibrate_log(geometry, log2)
    assert cal2.grouping == "grouped by column 'pose_id'"
    assert cal2.identification.model.weight == pytest.approx(ident.model.weight, rel=1e-12)
    np.testing.assert_allclose(cal2.identification.model.barycenter, ident.model.barycenter, rtol=0, atol=1e-12)


def test_calibrate_log_one_row_per_pose_noiseless_is_exact(tmp_path, geometry, rng):
    q = geometry.sample_workspace(6, rng)
    lengths, forces = _unloaded(geometry, q)
    log = read_log(_write(tmp_path / "a.csv", format_log_csv(np.arange(6.0), lengths, forces)))
    model = calibrate_log(geometry, log).identification.model
    truth = _gravity(geometry)
    assert model.weight == pytest.approx(truth.weight, rel=1e-9)
    np.testing.assert_allclose(model.barycenter, truth.barycenter, rtol=0, atol=1e-9)


def test_calibrate_log_accepts_outside_workspace_and_drops_transit_rows(tmp_path, geometry, rng):
    q = geometry.sample_workspace(5, rng)
    q[0, 0] = geometry.home_pose[0] + 1.2 * geometry.workspace.translation[0]  # beyond the box, still reachable
    lengths, forces = _unloaded(geometry, q)
    lengths, forces = np.repeat(lengths, 4, axis=0), np.repeat(forces, 4, axis=0)
    # A transit row between poses 2 and 3.
    transit_q = 0.5 * (q[1] + q[2])
    tl, tf = _unloaded(geometry, transit_q[None])
    lengths, forces = np.insert(lengths, 8, tl, axis=0), np.insert(forces, 8, tf, axis=0)
    assert estimate_batch(geometry, lengths, forces).status[0] is FkStatus.OUTSIDE_WORKSPACE
    log = read_log(_write(tmp_path / "a.csv", format_log_csv(np.arange(21.0), lengths, forces)))
    assert calibrate_log(geometry, log).rows_per_pose.tolist() == [4, 4, 1, 4, 4, 4]
    cal = calibrate_log(geometry, log, min_rows_per_pose=2)
    assert cal.rows_per_pose.tolist() == [4] * 5 and cal.dropped_groups == 1
    assert cal.identification.model.weight == pytest.approx(_gravity(geometry).weight, rel=1e-9)


def test_calibrate_log_errors(tmp_path, geometry, rng):
    q = geometry.sample_workspace(5, rng)
    lengths, forces = _unloaded(geometry, q)
    bad = lengths.copy()
    bad[2, 3] = geometry.stroke.min_length - 0.01
    log = read_log(_write(tmp_path / "a.csv", format_log_csv(np.arange(5.0), bad, forces)))
    with pytest.raises(SpftInputError, match="row 3: field 'l4': .* outside the stroke"):
        calibrate_log(geometry, log)
    log = read_log(_write(tmp_path / "b.csv", format_log_csv(np.arange(2.0), lengths[:2], forces[:2])))
    with pytest.raises(SpftInputError, match="found 2 poses"):
        calibrate_log(geometry, log)
    # Three poses that differ only by translation: one gravity direction.
    q3 = np.repeat(q[:1], 3, axis=0)
    q3[:, 0] += [0.0, 0.01, 0.02]
    l3, f3 = _unloaded(geometry, q3)
    log = read_log(_write(tmp_path / "c.csv", format_log_csv(np.arange(3.0), l3, f3)))
    with pytest.raises(SpftInputError, match="cannot identify the gravity model"):
        calibrate_log(geometry, log)
