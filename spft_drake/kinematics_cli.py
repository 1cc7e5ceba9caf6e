"""``spft calibrate-kinematics`` and ``spft kinematic-poses``: the tracker log in, a platform file out.

The tracker log is a CSV file with a header naming at least
``x, y, z, alpha, beta, gamma`` (the instrument's pose of P in B, m and rad,
``R = Rz(alpha) Ry(beta) Rx(gamma)``) and ``l1 .. l6`` (the encoder readings
at that pose, m), one row per measured pose; other columns are ignored.
``spft kinematic-poses`` writes the poses to measure at in the same layout
(the pose columns only).

The platform file written is the nominal one (every key it had: workspace,
strokes, masses, ratings, multibody data) with the identified
``platform_joints``, ``base_joints`` and ``encoder_offsets``, a new ``name``
and a ``kinematic_calibration`` record of the fit (standard errors,
residuals, what was fixed); every command reads it like any platform file.
The maths is ``spft_drake.core.kinematic_calibration``.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import yaml

from spft_drake.core.geometry import (
    MAX_ENCODER_OFFSET,
    REFERENCE_PLATFORM,
    PlatformGeometry,
    load_platform,
    read_yaml,
)
from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text

#: The tracker's pose columns (m, rad).
POSE_COLUMNS = ("x", "y", "z", "alpha", "beta", "gamma")
#: The encoder reading columns (m).
READING_COLUMNS = tuple(f"l{i}" for i in range(1, 7))
TRACKER_LOG_WHAT = "a tracker log with columns x, y, z, alpha, beta, gamma (m, rad) and l1..l6 (m)"
#: A pose may lie this fraction of the workspace's half-widths outside the box (measured at its edge).
WORKSPACE_SLACK = 0.1


def read_tracker_log(path, geometry: PlatformGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(poses (n, 6), readings (n, 6)) of a tracker log, checked against the platform.

    Raises:
        SpftInputError: naming the file, row and column of the first bad
            cell: not a finite number, a pose outside the workspace (with
            ``WORKSPACE_SLACK``), a reading outside the strokes (with the
            largest encoder offset a platform file may state); or too few rows.
    """
    from spft_drake.logio import read_table

    table = read_table(path, POSE_COLUMNS + READING_COLUMNS, what=TRACKER_LOG_WHAT)
    poses = np.column_stack([table.numbers(c) for c in POSE_COLUMNS])
    readings = np.column_stack([table.numbers(c) for c in READING_COLUMNS])
    lo, hi = geometry.pose_bounds()
    slack = WORKSPACE_SLACK * geometry.workspace.half_widths
    units = ("m",) * 3 + ("rad",) * 3
    for k, name in enumerate(POSE_COLUMNS):
        bad = np.flatnonzero((poses[:, k] < lo[k] - slack[k]) | (poses[:, k] > hi[k] + slack[k]))
        if bad.size:
            j = int(bad[0])
            raise SpftInputError(
                f"{poses[j, k]!r} is outside the workspace of {geometry.name}: accepted"
                f" [{lo[k] - slack[k]:.6g}, {hi[k] + slack[k]:.6g}] {units[k]}",
                path=path,
                row=table.rows[j],
                field=name,
            )
    r_lo = geometry.stroke.min_length - MAX_ENCODER_OFFSET
    r_hi = geometry.stroke.max_length + MAX_ENCODER_OFFSET
    for k, name in enumerate(READING_COLUMNS):
        bad = np.flatnonzero((readings[:, k] < r_lo) | (readings[:, k] > r_hi))
        if bad.size:
            j = int(bad[0])
            raise SpftInputError(
                f"{readings[j, k]!r} is outside the strokes of {geometry.name}: accepted [{r_lo:.6g}, {r_hi:.6g}] m",
                path=path,
                row=table.rows[j],
                field=name,
            )
    if poses.shape[0] < 7:
        raise SpftInputError(
            f"{poses.shape[0]} poses; the fit needs at least 7 (7 parameters per leg), and 100 or more to"
            " reach a few hundredths of a millimetre",
            path=path,
        )
    return poses, readings


def tracker_log_text(poses, readings=None) -> str:
    """CSV text of a tracker log (or, without readings, of the poses to measure at)."""
    from spft_drake.logio import csv_text

    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    columns = {name: poses[:, k] for k, name in enumerate(POSE_COLUMNS)}
    if readings is not None:
        readings = np.atleast_2d(np.asarray(readings, dtype=float))
        columns.update({name: readings[:, k] for k, name in enumerate(READING_COLUMNS)})
    return csv_text(columns)


def calibrated_platform_text(nominal_path, fit, *, name: str, output: Path, log: str = "") -> str:
    """The nominal platform file's content with the fit's joint centres, encoder offsets, name and record.

    A relative ``multibody`` key is rewritten relative to ``output``'s folder, so
    the new file names the same multibody data wherever it is written.
    """
    nominal_path = Path(nominal_path)
    data = read_yaml(nominal_path)
    geometry = fit.geometry
    data["name"] = name
    data["platform_joints"] = [[float(v) for v in row] for row in geometry.A]
    data["base_joints"] = [[float(v) for v in row] for row in geometry.B]
    data["encoder_offsets"] = [float(v) for v in geometry.encoder_offsets]
    if "multibody" in data:
        data["multibody"] = os.path.relpath(geometry.multibody, Path(output).resolve().parent)
    record = fit.record()
    record["nominal"] = str(nominal_path)
    if log:
        record["log"] = str(log)
    data["kinematic_calibration"] = record
    header = (
        f"# {name}: the kinematic calibration of {nominal_path.name} (spft calibrate-kinematics).\n"
        "# Joint centres (m) and encoder_offsets (m: reading minus joint-centre distance) are identified;\n"
        "# everything else is the nominal file's. kinematic_calibration records the fit (SI units).\n"
    )
    return header + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=120)


def _noise(args):
    from spft_drake.core.kinematic_calibration import MeasurementNoise

    values = {}
    for option, field in (
        ("reading_std", "reading"),
        ("tracker_position_std", "position"),
        ("tracker_rotation_std", "rotation"),
    ):
        value = getattr(args, option)
        if value is None:
            continue
        if not (math.isfinite(value) and 0.0 <= value <= 0.01):
            raise SpftInputError(
                f"{value!r} is outside the accepted range [0, 0.01] (m or rad)", field="--" + option.replace("_", "-")
            )
        values[field] = value
    try:
        return MeasurementNoise(**values)
    except ValueError as e:
        raise SpftInputError(str(e), field="--reading-std")


def _cmd_calibrate_kinematics(args) -> int:
    from spft_drake.core.kinematic_calibration import PARAMETER_NAMES, identify_kinematics

    nominal_path = Path(args.platform)
    output = Path(args.output)
    if output.exists() and nominal_path.exists() and output.resolve() == nominal_path.resolve():
        raise SpftInputError("would overwrite the nominal platform file; write the calibration elsewhere", path=output)
    nominal = load_platform(nominal_path)
    noise = _noise(args)
    poses, readings = read_tracker_log(args.log, nominal)
    fit = identify_kinematics(nominal, poses, readings, noise)
    name = args.name or f"{nominal.name}_calibrated"
    text = calibrated_platform_text(nominal_path, fit, name=name, output=output, log=args.log)
    try:
        atomic_write_text(output, text)
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=output)
    load_platform(output)  # what was written reads back
    change = fit.parameters - fit.nominal
    j = int(np.argmax(np.abs(change)))
    rms = float(np.sqrt(np.mean(fit.residuals**2)))
    print(
        f"calibrate-kinematics: {fit.n_poses} poses, rms residual {rms * 1e3:.4f} mm, reduced chi-square"
        f" {fit.reduced_chi_square:.2f}, condition {fit.condition_number:.0f}; largest change {PARAMETER_NAMES[j]}"
        f" {change[j] * 1e3:+.3f} mm (s.e. {fit.standard_errors[j] * 1e3:.3f}); wrote {output}"
    )
    for line in fit.unobservable:
        print(f"  not determined by this log (kept at nominal): {line}")
    if not 0.25 <= fit.reduced_chi_square <= 4.0:
        print(
            f"  note: the residuals are {math.sqrt(fit.reduced_chi_square):.1f}x the stated noise: the standard errors"
            " assume the stated noise (--reading-std, --tracker-position-std, --tracker-rotation-std)"
        )
    return 0


def _cmd_kinematic_poses(args) -> int:
    from spft_drake.core.kinematic_calibration import design_poses

    if not 7 <= args.count <= 5000:
        raise SpftInputError(f"expected an integer in [7, 5000], got {args.count}", field="COUNT")
    if not 0 <= args.seed < 2**32:
        raise SpftInputError(f"expected an integer in [0, 2^32), got {args.seed}", field="--seed")
    target = None
    if args.target is not None:
        mm, deg = args.target
        if not (math.isfinite(mm) and math.isfinite(deg) and 0 < mm <= 10 and 0 < deg <= 5):
            raise SpftInputError(
                f"expected two numbers in (0, 10] mm and (0, 5] deg, got {mm!r} {deg!r}", field="--target"
            )
        target = (mm * 1e-3, math.radians(deg))
    geometry = load_platform(args.platform)
    try:
        design = design_poses(geometry, args.count, noise=_noise(args), seed=args.seed, target=target, max_poses=5000)
    except ValueError as e:
        raise SpftInputError(f"{e} in the workspace of {geometry.name}", field="COUNT") from None
    from spft_drake.core.calibration_poses import tour_order

    poses = design.poses[tour_order(geometry, design.poses, geometry.home_pose)]
    try:
        atomic_write_text(Path(args.output), tracker_log_text(poses))
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=args.output)
    met = ""
    if target is not None:
        ok = design.predicted_translation <= target[0] and design.predicted_rotation <= target[1]
        met = " (meets the target)" if ok else f" (does NOT meet the target, even with all {poses.shape[0]} candidates)"
    print(
        f"kinematic-poses: {poses.shape[0]} poses, condition number {design.condition_number:.0f} (random poses:"
        f" {design.random_condition_number:.0f}), predicted FK error {design.predicted_translation * 1e3:.4f} mm"
        f" {math.degrees(design.predicted_rotation):.5f} deg{met}; wrote {args.output}"
    )
    return 0


def _add_noise_options(p) -> None:
    for option, unit, default in (
        ("--reading-std", "M", "encoder reading noise, m (default: 0.05 mm / sqrt 12, the quantum's)"),
        ("--tracker-position-std", "M", "tracker position noise per axis, m (default 0.01 mm)"),
        ("--tracker-rotation-std", "RAD", "tracker rotation noise per axis, rad (default 0.001 deg)"),
    ):
        p.add_argument(option, type=float, metavar=unit, help=default)
    p.add_argument(
        "--platform",
        default=str(REFERENCE_PLATFORM),
        metavar="PLATFORM.yaml",
        help="the nominal platform file (the drawing; default: %(default)s)",
    )


def add_parsers(sub) -> None:
    """Add ``calibrate-kinematics`` and ``kinematic-poses`` to ``spft``'s subparsers."""
    p = sub.add_parser(
        "calibrate-kinematics",
        help="identify the as-built joint centres and encoder offsets from a tracker log",
        description=(
            "Identify the as-built platform and base joint centres and the six encoder zero offsets from a"
            " tracker log (" + TRACKER_LOG_WHAT + "), by weighted least squares; write a platform file with"
            " them and a record of the fit. Bad input: one line on stderr naming the file, row and column,"
            " exit 2, nothing written."
        ),
    )
    p.add_argument("log", metavar="LOG.csv", help=TRACKER_LOG_WHAT)
    p.add_argument("-o", "--output", required=True, metavar="PLATFORM.yaml", help="the platform file to write")
    p.add_argument("--name", help="name of the calibrated platform (default: the nominal's + '_calibrated')")
    _add_noise_options(p)
    p.set_defaults(func=_cmd_calibrate_kinematics)

    q = sub.add_parser(
        "kinematic-poses",
        help="choose the poses to measure for a kinematic calibration",
        description=(
            "Pick COUNT poses in the workspace that make the kinematic fit well conditioned (greedy D-optimal"
            " design), or with --target as many as the FK error the design predicts needs, and write them,"
            " in a short tour order, as CSV (x, y, z, alpha, beta, gamma; m, rad). The prediction is 3x the"
            " largest RMS FK error over the workspace for the stated noise."
        ),
    )
    q.add_argument("count", type=int, metavar="COUNT", help="poses to measure (with --target: the least)")
    q.add_argument(
        "--target",
        nargs=2,
        type=float,
        metavar=("MM", "DEG"),
        help="add poses until the predicted FK error over the workspace is within MM and DEG (e.g. 0.02 0.002)",
    )
    q.add_argument("-o", "--output", required=True, metavar="POSES.csv")
    q.add_argument("--seed", type=int, default=0, help="seed of the random candidates (default 0)")
    _add_noise_options(q)
    q.set_defaults(func=_cmd_kinematic_poses)
