"""The ``spft`` command line: round trips against the truth, bad input, exit codes."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spft_drake.cli import main
from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.gravity import GravityModel, load_calibration, save_calibration
from spft_drake.core.gravity_extended import true_leg_parameters
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.precision import precision
from spft_drake.core.wrench import limb_forces_for_wrench
from spft_drake.demo import run_demo
from spft_drake.logs import LOG_COLUMNS, POSE_COLUMNS, WRENCH_COLUMNS, format_log_csv


def _gravity(geometry):
    return GravityModel(weight=geometry.platform.mass * geometry.gravity, barycenter=geometry.platform.barycenter)


def _loaded_log(geometry, q, wrench, gravity=None):
    """Exact lengths and limb forces at poses q under an external wrench (plus gravity)."""
    W = np.broadcast_to(np.asarray(wrench, dtype=float), q.shape)
    if gravity is not None:
        W = W + gravity.wrench(q)
    return inverse_kinematics(geometry, q), limb_forces_for_wrench(geometry, q, W)


def _read_csv(path):
    with Path(path).open(newline="") as f:
        return list(csv.DictReader(f))


def _numbers(rows, columns):
    return np.array([[float(r[c]) for c in columns] for r in rows])


def _one_error_line(capsys, *needles):
    """The command printed exactly one line on stderr, holding every needle, and no traceback."""
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


@pytest.fixture
def good_log(tmp_path, geometry, rng):
    """A small loaded log (exact data) and its truth."""
    q = geometry.sample_workspace(40, rng)
    W = rng.normal(0.0, 100.0, (40, 6))
    lengths, forces = _loaded_log(geometry, q, W, _gravity(geometry))
    path = tmp_path / "log.csv"
    path.write_text(format_log_csv(np.arange(40) * 1e-3, lengths, forces))
    return path, q, W


# --------------------------------------------------------------------------- round trips


def test_estimate_round_trip_against_truth(tmp_path, geometry, rng):
    n = 60
    q = geometry.sample_workspace(n, rng)
    W = rng.normal(0.0, 100.0, (n, 6))
    gravity = _gravity(geometry)
    lengths, forces = _loaded_log(geometry, q, W, gravity)
    note = [f'row {k}, "quoted"' for k in range(n)]
    log = tmp_path / "log.csv"
    log.write_text(format_log_csv(np.arange(n) * 1e-3, lengths, forces, {"note": note}))
    cal = tmp_path / "cal.yaml"
    save_calibration(cal, gravity)
    out = tmp_path / "est.csv"

    assert main(["estimate", str(log), "--calibration", str(cal), "-o", str(out)]) == 0
    rows = _read_csv(out)
    assert list(rows[0]) == ["t", *POSE_COLUMNS, *WRENCH_COLUMNS, "status", "note"]
    assert [r["status"] for r in rows] == ["ok"] * n
    assert [r["note"] for r in rows] == note
    np.testing.assert_allclose(_numbers(rows, POSE_COLUMNS), q, rtol=0, atol=1e-9)
    # FK promises 1e-9 m and rad: that is ~1e-7 N here.
    np.testing.assert_allclose(_numbers(rows, WRENCH_COLUMNS), W, rtol=0, atol=1e-6)

    # Without a calibration the output is the raw G f: load plus weight.
    assert main(["estimate", str(log), "-o", str(out)]) == 0
    np.testing.assert_allclose(_numbers(_read_csv(out), WRENCH_COLUMNS), W + gravity.wrench(q), rtol=0, atol=1e-6)


def test_estimate_to_stdout_with_summary(good_log, capsys):
    path, q, _ = good_log
    assert main(["estimate", str(path)]) == 0
    captured = capsys.readouterr()
    rows = list(csv.DictReader(captured.out.splitlines()))
    assert len(rows) == 40
    np.testing.assert_allclose(_numbers(rows, POSE_COLUMNS), q, atol=1e-9)
    assert captured.err == f"spft estimate: {path}: 40 rows: 40 ok; not ok: none; not compensated (raw G f)\n"


def test_estimate_keeps_failed_rows_with_their_status(tmp_path, geometry, rng, capsys):
    q = geometry.sample_workspace(8, rng)
    lengths, forces = _loaded_log(geometry, q, np.zeros(6), _gravity(geometry))
    text = format_log_csv(np.arange(8.0), lengths, forces).splitlines()
    cells = [line.split(",") for line in text]
    cells[2][3] = "nan"  # row 2, l3: a missing length reading
    cells[3][8] = ""  # row 3, f1: an empty cell is a missing reading too
    cells[4][12] = "inf"  # row 4, f6
    cells[5][1:7] = [repr(geometry.stroke.max_length + 0.05)] * 6  # row 5: no pose makes these
    # row 6: within the stroke but no assembly reaches it.
    cells[6][1:7] = [repr(geometry.stroke.min_length + 0.01)] * 3 + [repr(geometry.stroke.max_length - 0.01)] * 3
    log = tmp_path / "log.csv"
    log.write_text("\n".join(",".join(c) for c in cells) + "\n")
    out = tmp_path / "est.csv"
    assert main(["estimate", str(log), "-o", str(out)]) == 0
    rows = _read_csv(out)
    status = [r["status"] for r in rows]
    assert status[:5] == ["ok", "nonfinite", "nonfinite", "nonfinite", "stroke"]
    assert status[5] in ("no_convergence", "outside_workspace")
    assert status[6:] == ["ok", "ok"]
    for k in (1, 4):
        assert all(rows[k][c] == "" for c in POSE_COLUMNS + WRENCH_COLUMNS)
    # Only a force is missing: the pose is kept, the wrench is not.
    for k in (2, 3):
        np.testing.assert_allclose([float(rows[k][c]) for c in POSE_COLUMNS], q[k], atol=1e-9)
        assert all(rows[k][c] == "" for c in WRENCH_COLUMNS)
    err = capsys.readouterr().err
    assert "8 rows: " in err and "nonfinite 3" in err and "stroke 1" in err


def test_calibrate_then_estimate_unloaded_log(tmp_path, geometry, rng, capsys):
    n_poses, per_pose = 18, 25
    q = geometry.sample_workspace(n_poses, rng)
    lengths, forces = _loaded_log(geometry, q, np.zeros(6), _gravity(geometry))
    n = n_poses * per_pose
    lengths = np.repeat(lengths, per_pose, axis=0) + rng.normal(0.0, 2e-6, (n, 6))
    forces = np.repeat(forces, per_pose, axis=0) + rng.normal(0.0, 3.0, (n, 6))
    log = tmp_path / "unloaded.csv"
    log.write_text(format_log_csv(np.arange(n) * 0.01, lengths, forces))
    cal = tmp_path / "cal.yaml"
    assert main(["calibrate", str(log), "-o", str(cal)]) == 0
    out = capsys.readouterr().out
    assert f"{n} rows -> {n_poses} poses" in out and "+-" in out and f"wrote {cal}" in out

    data = __import__("yaml").safe_load(cal.read_text())
    se = data["identification"]["standard_errors"]
    model = load_calibration(cal)
    truth = _gravity(geometry)
    assert abs(model.weight - truth.weight) < 4 * se["weight"]
    assert np.all(np.abs(model.barycenter - truth.barycenter) < 4 * np.array(se["barycenter"]))
    # Not trivially exact either: the noise shows.
    assert model.weight != pytest.approx(truth.weight, rel=1e-9)

    # Compensating the same log with its own calibration leaves only noise.
    est = tmp_path / "est.csv"
    assert main(["estimate", str(log), "--calibration", str(cal), "-o", str(est)]) == 0
    W = _numbers(_read_csv(est), WRENCH_COLUMNS)
    assert np.abs(W.mean(axis=0)[:3]).max() < 1.0


def test_calibrate_extended_model_fits_the_legs_and_offsets_the_paper_model_leaves(tmp_path, geometry, rng, capsys):
    """A log from a platform with the legs' weight and load-cell offsets: paper vs extended, side by side."""
    n_poses, per_pose = 18, 20
    q = calibration_poses(geometry, n_poses)
    truth = GravityModel(
        weight=_gravity(geometry).weight,
        barycenter=_gravity(geometry).barycenter,
        model="extended",
        leg_parameters=true_leg_parameters(geometry),
        load_cell_offsets=rng.normal(0.0, 3.0, 6),
        geometry=geometry,
    )
    lengths, forces = _loaded_log(geometry, q, np.zeros(6), truth)
    n = n_poses * per_pose
    lengths = np.repeat(lengths, per_pose, axis=0)
    forces = np.repeat(forces, per_pose, axis=0) + rng.normal(0.0, 1.0, (n, 6))
    log = tmp_path / "unloaded.csv"
    log.write_text(format_log_csv(np.arange(n) * 0.01, lengths, forces))
    held_out = geometry.sample_workspace(200, rng)
    worst = {}
    for kind in ("paper", "extended"):
        cal = tmp_path / f"{kind}.yaml"
        assert main(["calibrate", str(log), "-o", str(cal), "--gravity-model", kind]) == 0
        assert f"gravity model ({kind})" in capsys.readouterr().out
        model = load_calibration(cal, geometry)
        assert model.model == kind
        worst[kind] = np.abs(model.wrench(held_out) - truth.wrench(held_out)).max()
        # The estimate command reads either file.
        assert main(["estimate", str(log), "--calibration", str(cal), "-o", str(tmp_path / "est.csv")]) == 0
    assert worst["paper"] > 5.0 and worst["extended"] < worst["paper"] / 10, worst
    assert main(["calibrate", str(log), "-o", str(tmp_path / "x.yaml"), "--gravity-model", "fancy"]) == 2


def test_precision_matches_core(tmp_path, geometry, rng, capsys):
    n = 300
    q = np.tile(geometry.home_pose, (n, 1))
    expected = np.array([0.0, 0.0, -150.0, 26.0, 45.0, 0.0])
    lengths, forces = _loaded_log(geometry, q, expected)
    lengths = lengths + rng.normal(0.0, 1e-5, lengths.shape)
    forces = forces + rng.normal(0.0, 4.0, forces.shape)
    lengths[7] = geometry.stroke.max_length + 0.1  # a failed row is left out
    log, out = tmp_path / "log.csv", tmp_path / "est.csv"
    log.write_text(format_log_csv(np.arange(n) * 1e-3, lengths, forces))
    assert main(["estimate", str(log), "-o", str(out)]) == 0
    rows = [r for r in _read_csv(out) if r["status"] == "ok"]
    assert len(rows) == n - 1
    direct = precision(_numbers(rows, WRENCH_COLUMNS), expected)
    capsys.readouterr()

    args = ["precision", str(out), "--expected", *map(str, expected)]
    assert main([*args, "--json"]) == 0
    captured = capsys.readouterr()
    report = json.loads(captured.out)
    for key, value in direct.to_dict().items():
        if key != "units":
            assert report[key] == (list(value) if isinstance(value, tuple) else value), key
    assert f"{n - 1} ok rows used; skipped: stroke 1" in captured.err

    assert main(args) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[1:] == direct.table_lines()
    assert main([*args, "--paper-units"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == direct.table_lines(paper_units=True)


def test_precision_json_has_no_nan(tmp_path, capsys):
    # A zero expected force has no direction: JSON gets null, not NaN.
    est = tmp_path / "est.csv"
    est.write_text("Fx,Fy,Fz,Mx,My,Mz,status\n1,0,0,0,0,0,ok\n1.1,0,0,0,0,0,ok\n")
    assert main(["precision", str(est), "--expected", "0", "0", "0", "0", "0", "0", "--json"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["A_FD"] is None and "NaN" not in out


def test_model_json_and_summary(capsys):
    assert main(["model", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(load_platform().to_dict()))
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("reference_platform (") and "stroke" in out


def test_demo_reproduces_the_known_load_case():
    result = run_demo(repeats=300)
    # The paper's expected wrench for 15 kg at [302.874, -175.192, 89.64] mm, g = 10.
    np.testing.assert_allclose(result["expected_wrench"], [0, 0, -150, 26.2788, 45.4311, 0], rtol=0, atol=1e-12)
    geometry = load_platform()
    assert result["true_gravity_model"]["weight"] == pytest.approx(geometry.platform.mass * 10.0)
    assert result["n_ok"] == 300
    error = np.array(result["mean_wrench"]) - result["expected_wrench"]
    # Noise of 5 N per cell over 300 repeats, plus the calibration's error.
    assert np.abs(error[:3]).max() < 3.0 and np.abs(error[3:]).max() < 1.5
    assert abs(result["precision"]["A_FM"]) < 3.0
    ident = result["identification"]
    assert ident["weight"] == pytest.approx(result["true_gravity_model"]["weight"], abs=5.0)
    # Seeded: the same seed gives the same numbers, another seed others.
    again = run_demo(repeats=300)
    assert again["mean_wrench"] == result["mean_wrench"]
    assert run_demo(repeats=300, seed=1)["mean_wrench"] != result["mean_wrench"]


def test_demo_command_prints_the_tables(capsys):
    assert main(["demo", "--repeats", "50"]) == 0
    out = capsys.readouterr().out
    for needle in ("expected", "estimated", "Fz N", "-150.0000", "A_FD", "R_MZ", "identified"):
        assert needle in out
    assert main(["demo", "--repeats", "50", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["repeats"] == 50


# --------------------------------------------------------------------------- bad input


def _log_text(rows, header=LOG_COLUMNS):
    return ",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows)


def _cells(good_log_path):
    lines = good_log_path.read_text().splitlines()
    return lines[0].split(","), [line.split(",") for line in lines[1:]]


@pytest.mark.parametrize("command", ["estimate", "calibrate"])
def test_missing_column(tmp_path, good_log, command, capsys):
    header, rows = _cells(good_log[0])
    k = header.index("f3")
    path = tmp_path / "bad.csv"
    path.write_text(_log_text([r[:k] + r[k + 1 :] for r in rows], header[:k] + header[k + 1 :]))
    extra = ["-o", str(tmp_path / "c.yaml")] if command == "calibrate" else []
    assert main([command, str(path), *extra]) == 2
    _one_error_line(capsys, f"spft {command}: error: {path}: field 'f3': missing column")


@pytest.mark.parametrize("command", ["estimate", "calibrate"])
def test_non_numeric_cell(tmp_path, good_log, command, capsys):
    header, rows = _cells(good_log[0])
    rows[4][header.index("l2")] = "0.8m"
    path = tmp_path / "bad.csv"
    path.write_text(_log_text(rows, header))
    extra = ["-o", str(tmp_path / "c.yaml")] if command == "calibrate" else []
    assert main([command, str(path), *extra]) == 2
    _one_error_line(capsys, f"{path}: row 5: field 'l2': '0.8m' is not a number")


@pytest.mark.parametrize("cell", ["nan", "", "inf"])
def test_calibrate_rejects_nonfinite_cells(tmp_path, good_log, cell, capsys):
    header, rows = _cells(good_log[0])
    rows[2][header.index("f5")] = cell
    path = tmp_path / "bad.csv"
    path.write_text(_log_text(rows, header))
    assert main(["calibrate", str(path), "-o", str(tmp_path / "c.yaml")]) == 2
    _one_error_line(capsys, f"{path}: row 3: field 'f5': ")
    assert not (tmp_path / "c.yaml").exists()


def test_estimate_rejects_nonnumeric_time(tmp_path, good_log, capsys):
    header, rows = _cells(good_log[0])
    rows[0][0] = "nan"
    path = tmp_path / "bad.csv"
    path.write_text(_log_text(rows, header))
    assert main(["estimate", str(path)]) == 2
    _one_error_line(capsys, f"{path}: row 1: field 't': 'nan' is not a finite number")


def test_calibrate_rejects_lengths_no_pose_produces(tmp_path, geometry, good_log, capsys):
    header, rows = _cells(good_log[0])
    rows[9][header.index("l4")] = "2.5"
    path = tmp_path / "bad.csv"
    path.write_text(_log_text(rows, header))
    assert main(["calibrate", str(path), "-o", str(tmp_path / "c.yaml")]) == 2
    _one_error_line(capsys, f"{path}: row 10: field 'l4': 2.5 m is outside the stroke", "no pose")
    # The same log is fine for estimate: that row gets its status.
    assert main(["estimate", str(path), "-o", str(tmp_path / "e.csv")]) == 0
    assert _read_csv(tmp_path / "e.csv")[9]["status"] == "stroke"


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty file"),
        (",".join(LOG_COLUMNS) + "\n", "no data rows after the header"),
        (",".join(LOG_COLUMNS) + "\n" + ",".join(["1"] * 14) + "\n", "row 1: has 14 fields, the header has 13"),
        (",".join(LOG_COLUMNS) + ",t\n", "field 't': column name appears twice"),
    ],
)
@pytest.mark.parametrize("command", ["estimate", "calibrate"])
def test_malformed_log(tmp_path, text, message, command, capsys):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    extra = ["-o", str(tmp_path / "c.yaml")] if command == "calibrate" else []
    assert main([command, str(path), *extra]) == 2
    _one_error_line(capsys, f"{path}: {message}")


@pytest.mark.parametrize("command", ["estimate", "calibrate", "precision"])
def test_nonexistent_file(tmp_path, command, capsys):
    path = tmp_path / "absent.csv"
    extra = {"calibrate": ["-o", str(tmp_path / "c.yaml")], "precision": ["--expected", *"000000"]}.get(command, [])
    assert main([command, str(path), *extra]) == 2
    _one_error_line(capsys, f"{path}: cannot read file: No such file or directory")


@pytest.mark.parametrize(
    "text, message",
    [
        ("weight: [1, 2\n", "not valid YAML"),
        ("model: paper\nbarycenter: [0, 0, 0.1]\n", "field 'weight': missing"),
        ("weight: 800\nbarycenter: [0, zero, 0.1]\n", "field 'barycenter'"),
        ("- 1\n- 2\n", "expected a mapping"),
    ],
)
def test_bad_calibration_file(tmp_path, good_log, text, message, capsys):
    cal = tmp_path / "cal.yaml"
    cal.write_text(text)
    assert main(["estimate", str(good_log[0]), "--calibration", str(cal)]) == 2
    _one_error_line(capsys, f"{cal}: ", message)
    assert main(["estimate", str(good_log[0]), "--calibration", str(tmp_path / "absent.yaml")]) == 2
    _one_error_line(capsys, "absent.yaml: cannot read file")


def test_bad_model_file(tmp_path, good_log, capsys):
    model = tmp_path / "model.yaml"
    model.write_text(REFERENCE_PLATFORM.read_text().replace("nominal_height: 0.70", "nominal_height: high"))
    for args in (["model"], ["estimate", str(good_log[0])], ["demo"]):
        assert main([*args, "--model", str(model)]) == 2
        _one_error_line(capsys, f"{model}: field 'nominal_height': expected a finite number")


def test_calibrate_too_few_or_ill_posed_poses(tmp_path, geometry, capsys):
    q = np.tile(geometry.home_pose, (3, 1))
    q[:, 0] += [0.0, 0.01, 0.02]  # three translations, one gravity direction
    lengths, forces = _loaded_log(geometry, q, np.zeros(6), _gravity(geometry))
    path, cal = tmp_path / "log.csv", tmp_path / "c.yaml"
    path.write_text(format_log_csv(np.arange(2.0), lengths[:2], forces[:2]))
    assert main(["calibrate", str(path), "-o", str(cal)]) == 2
    _one_error_line(capsys, f"{path}: found 2 poses", "at least 3 poses")
    path.write_text(format_log_csv(np.arange(3.0), lengths, forces))
    assert main(["calibrate", str(path), "-o", str(cal)]) == 2
    _one_error_line(capsys, f"{path}: cannot identify the gravity model", "different tilts")
    assert not cal.exists()


def test_precision_bad_inputs(tmp_path, capsys):
    est = tmp_path / "est.csv"
    est.write_text("Fx,Fy,Fz,Mx,My,Mz,status\n1,0,0,0,0,0,ok\n,,,,,,stroke\n")
    assert main(["precision", str(est), "--expected", *"000000"]) == 2
    _one_error_line(capsys, f"{est}: 1 rows with status ok", "at least 2")
    assert main(["precision", str(est), "--expected", "0", "0", "nan", "0", "0", "0"]) == 2
    _one_error_line(capsys, "field '--expected'")
    # argparse's own usage errors also exit 2, with no traceback.
    assert main(["precision", str(est), "--expected", "1", "2"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_bad_options(tmp_path, good_log, capsys):
    cal = tmp_path / "c.yaml"
    assert main(["calibrate", str(good_log[0]), "-o", str(cal), "--group-tolerance", "-1", "0.01"]) == 2
    _one_error_line(capsys, "field '--group-tolerance'")
    assert main(["calibrate", str(good_log[0]), "-o", str(cal), "--min-rows-per-pose", "0"]) == 2
    _one_error_line(capsys, "field '--min-rows-per-pose'")
    assert main([]) == 2
    assert main(["--help"]) == 0
    capsys.readouterr()


def test_extra_column_named_like_an_output(tmp_path, good_log, capsys):
    header, rows = _cells(good_log[0])
    path = tmp_path / "log.csv"
    path.write_text(_log_text([r + ["fine"] for r in rows], header + ["status"]))
    out = tmp_path / "est.csv"
    assert main(["estimate", str(path), "-o", str(out)]) == 0
    assert "column 'status' is an output column; written as 'log_status'" in capsys.readouterr().err
    written = list(csv.DictReader(out.read_text().splitlines()))
    assert [r["status"] for r in written] == ["ok"] * len(rows)  # the estimate's own
    assert [r["log_status"] for r in written] == ["fine"] * len(rows)  # the log's, carried through
    # Both names taken: that is for the user to sort out.
    path.write_text(_log_text([r + ["a", "b"] for r in rows], header + ["status", "log_status"]))
    assert main(["estimate", str(path)]) == 2
    _one_error_line(capsys, f"{path}: field 'status': this column name is one that 'spft estimate' writes")


# --------------------------------------------------------------------------- nothing half-written


def test_existing_output_untouched_on_error(tmp_path, good_log, capsys):
    header, rows = _cells(good_log[0])
    rows[-1][header.index("f6")] = "oops"  # the very last cell: everything before it was fine
    bad = tmp_path / "bad.csv"
    bad.write_text(_log_text(rows, header))
    out, cal = tmp_path / "est.csv", tmp_path / "cal.yaml"
    out.write_text("precious estimate\n")
    cal.write_text("precious: calibration\n")
    before = sorted(os.listdir(tmp_path))

    assert main(["estimate", str(bad), "-o", str(out)]) == 2
    assert main(["calibrate", str(bad), "-o", str(cal)]) == 2
    # An error found after the whole log was read (bad calibration) too.
    broken = tmp_path / "broken.yaml"
    broken.write_text("weight: -1\nbarycenter: [0, 0, 0]\n")
    assert main(["estimate", str(good_log[0]), "--calibration", str(broken), "-o", str(out)]) == 2
    capsys.readouterr()

    assert out.read_text() == "precious estimate\n"
    assert cal.read_text() == "precious: calibration\n"
    assert sorted(os.listdir(tmp_path)) == sorted(before + ["broken.yaml"])  # no temp files left behind

    # And a good run replaces the file whole.
    assert main(["estimate", str(good_log[0]), "-o", str(out)]) == 0
    assert len(_read_csv(out)) == 40


def test_unwritable_output_is_an_input_error(tmp_path, good_log, capsys):
    out = tmp_path / "no" / "such" / "dir" / "est.csv"
    assert main(["estimate", str(good_log[0]), "-o", str(out)]) == 2
    _one_error_line(capsys, f"{out}: cannot write file")


def test_console_script_exit_code_and_no_traceback(tmp_path, good_log):
    script = Path(sys.executable).with_name("spft")
    if not script.exists():
        pytest.skip(f"console script not installed beside {sys.executable}")
    bad = tmp_path / "bad.csv"
    bad.write_text(",".join(LOG_COLUMNS) + "\n")
    env = dict(os.environ, PYTHONWARNINGS="error")
    r = subprocess.run([str(script), "estimate", str(bad)], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 2
    assert r.stdout == ""
    assert r.stderr.startswith(f"spft estimate: error: {bad}: no data rows after the header; expected a limb log")
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    r = subprocess.run([str(script), "estimate", str(good_log[0])], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0 and r.stdout.startswith("t,x,y,z,alpha,beta,gamma,Fx,")
