"""The offline command-line interface ``spft``: model, estimate, calibrate, precision, demo.

Every command takes files and writes files; nothing here talks to Drake or a
machine. The work is done by ``spft_drake.logs`` and the numeric core; this
module only parses arguments, prints and picks the exit code: 0 on success,
2 on bad input (one line on stderr naming file, row and field; an existing
output file is left untouched, since outputs are written whole by a rename).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import sys
import textwrap
from pathlib import Path

import numpy as np

from spft_drake import DIAGRAMS_DIR, __version__
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.gravity import MODEL_KINDS, load_calibration, save_calibration
from spft_drake.core.precision import precision
from spft_drake.core.wrench import screw_matrix
from spft_drake.demo import DEMO_SEED, print_demo, run_demo
from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text, json_text
from spft_drake.logio import LOG_FORMATS, iter_log, log_format
from spft_drake.logs import (
    DEFAULT_GROUP_TOLERANCE,
    calibrate_log,
    estimate_file,
    log_ok_wrenches,
    read_estimate_wrenches,
)
from spft_drake.rosbag import ESTIMATE_WRENCH_TOPIC, LIMB_TOPIC, has_topic, is_bag

EXIT_OK = 0
EXIT_INPUT_ERROR = 2

_LOG_FORMAT = (
    "A log is a CSV file with a header naming t (s), l1..l6 (limb lengths, m) and f1..f6 (axial limb forces,"
    " N, tension positive), in any order, other columns carried through as text; or a Parquet file (.parquet,"
    " .pq) with those columns; or an lcm-logger file (.lcm, .lcmlog, lcmlog-*) of the machine link, whose"
    " spft_lcm.stewart_status events on the status channel of --driver are the rows (t is the machine's"
    " utime; an event that does not decode is a row with no readings); or a ROS 2 bag (a rosbag2 folder, MCAP"
    " or sqlite3 storage, or one .mcap file) whose sensor_msgs/msg/JointState messages on --topic are the rows"
    " (t: the header stamp; l: position, f: effort of the six joints, leg_1..leg_6 by name, else in message"
    " order). --format overrides the guess from the name. Logs are streamed: memory does not grow with their"
    " length."
)


def _write_output(path: str | None, text: str) -> None:
    """Write to a file atomically (temp file + rename), or to stdout when path is None."""
    if path is None:
        sys.stdout.write(text)
        return
    try:
        atomic_write_text(Path(path), text)
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=path)


def _paragraphs(*texts: str) -> str:
    """Help text: each paragraph wrapped, blank lines between (for RawDescriptionHelpFormatter)."""
    return "\n\n".join(textwrap.fill(t, width=88) for t in texts)


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def _print_json(data) -> None:
    print(json_text(data), end="")


# --------------------------------------------------------------------------- commands


def _cmd_model(args) -> int:
    g = load_platform(args.model)
    if args.json:
        _print_json(g.to_dict())
        return EXIT_OK
    cond = np.linalg.cond(screw_matrix(g, g.home_pose))
    t_mm = ", ".join(f"{v * 1e3:g}" for v in g.workspace.translation)
    r_deg = ", ".join(f"{math.degrees(v):g}" for v in g.workspace.rotation)
    lines = [
        f"{g.name} ({g.source})",
        f"  home pose        z = {g.nominal_height:g} m (x, y and angles 0); cond(G) there {cond:.3g}",
        f"  workspace        +-[{t_mm}] mm, +-[{r_deg}] deg about home",
        f"  stroke           {g.stroke.min_length:g} .. {g.stroke.max_length:g} m",
        f"  platform         {g.platform.mass:g} kg ({g.platform.mass * g.gravity:.2f} N at g = {g.gravity:g}),"
        f" barycenter {_vec(g.platform.barycenter)} m in P",
        f"  fixtures         {g.fixtures.mass:g} kg, barycenter {_vec(g.fixtures.barycenter)} m in P",
        f"  legs             cylinder {g.legs.cylinder_mass:g} kg, rod {g.legs.rod_mass:g} kg",
        f"  multibody data   {g.multibody}",
        f"  encoder offsets  [{', '.join(f'{v * 1e3:+.4f}' for v in g.encoder_offsets)}] mm (reading minus length)",
        "  joint centres (m)   A_i in P                          B_i in B",
    ]
    for i in range(6):
        a = "  ".join(f"{v:+.6f}" for v in g.A[i])
        b = "  ".join(f"{v:+.6f}" for v in g.B[i])
        lines.append(f"    leg {i + 1}   {a}   {b}")
    print("\n".join(lines))
    return EXIT_OK


def _log_channel(args) -> str | None:
    """The status channel of an LCM log: the driver config's (``--driver``), for LCM logs only."""
    if log_format(args.log, args.format) != "lcm":
        return None
    from spft_drake.alignment.resolved_run import load_driver_channels

    return load_driver_channels(args.driver)[0]


def _cmd_estimate(args) -> int:
    geometry = load_platform(args.model)
    gravity = load_calibration(Path(args.calibration), geometry) if args.calibration else None
    run = estimate_file(
        geometry,
        args.log,
        args.output,
        gravity,
        fmt=args.format,
        channel=_log_channel(args),
        topic=args.topic,
        progress=True,
    )
    for name, renamed in run.renamed.items():
        print(
            f"spft estimate: {args.log}: column {name!r} is an output column; written as {renamed!r}", file=sys.stderr
        )
    comp = f" with {args.calibration}" if args.calibration else ""
    print(f"spft estimate: {args.log}: {run.summary_line()}{comp}", file=sys.stderr)
    return EXIT_OK


def _cmd_calibrate(args) -> int:
    geometry = load_platform(args.model)
    mm, deg = args.group_tolerance
    if not (math.isfinite(mm) and math.isfinite(deg) and mm > 0 and deg > 0):
        raise SpftInputError(f"expected two positive numbers (mm, deg), got {mm!r} {deg!r}", field="--group-tolerance")
    if args.min_rows_per_pose < 1:
        raise SpftInputError(f"expected an integer >= 1, got {args.min_rows_per_pose}", field="--min-rows-per-pose")
    cal = calibrate_log(
        geometry,
        iter_log(args.log, fmt=args.format, channel=_log_channel(args), topic=args.topic),
        group_tolerance=(mm * 1e-3, math.radians(deg)),
        min_rows_per_pose=args.min_rows_per_pose,
        gravity_model=args.gravity_model,
    )
    try:
        save_calibration(Path(args.output), cal.identification)
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=args.output)
    print("\n".join(cal.summary_lines()))
    print(f"wrote {args.output}")
    return EXIT_OK


def _cmd_precision(args) -> int:
    expected = np.array(args.expected, dtype=float)
    if not np.all(np.isfinite(expected)):
        raise SpftInputError(f"expected six finite numbers, got {args.expected}", field="--expected")
    where = None
    if args.where is not None:
        column, sep, value = args.where.partition("=")
        if not sep or not column.strip():
            raise SpftInputError(f"expected COLUMN=VALUE, got {args.where!r}", field="--where")
        where = (column.strip(), value)
    data = _precision_data(args, where)
    n = data.wrenches.shape[0]
    if n < 2:
        raise SpftInputError(f"{n} rows with status ok; the precision figures need at least 2", path=data.path)
    report = precision(data.wrenches, expected)
    skipped = {k: v for k, v in data.status_counts.items() if k != "ok"}
    note = ", ".join(f"{k} {v}" for k, v in skipped.items()) or "none"
    print(f"spft precision: {data.path}: {n} ok rows used; skipped: {note}", file=sys.stderr)
    if args.json:
        _print_json(report.to_dict())
    else:
        unit = "paper units, torques in N·mm" if args.paper_units else "SI units"
        print(f"precision of {n} measurements ({unit})")
        print("\n".join(report.table_lines(paper_units=args.paper_units)))
    return EXIT_OK


def _precision_data(args, where):
    """The ok wrenches: of an estimate (CSV, Parquet, or an estimate bag), or estimated here from a limb bag."""
    if args.topic is None and not (is_bag(args.estimate) and not has_topic(args.estimate, ESTIMATE_WRENCH_TOPIC)):
        return read_estimate_wrenches(args.estimate, where)
    if where is not None:
        raise SpftInputError("--where selects rows of an estimate table; not with a bag's limbs", field="--where")
    geometry = load_platform(args.model)
    gravity = load_calibration(Path(args.calibration), geometry) if args.calibration else None
    return log_ok_wrenches(geometry, iter_log(args.estimate, fmt="rosbag", topic=args.topic), gravity)


def _cmd_demo(args) -> int:
    if args.repeats < 2:
        raise SpftInputError(f"expected an integer >= 2, got {args.repeats}", field="--repeats")
    result = run_demo(model=args.model, seed=args.seed, repeats=args.repeats)
    if args.json:
        _print_json(result)
    else:
        print_demo(result)
    return EXIT_OK


def _cmd_simulate(args) -> int:
    # Drake is imported only here: the offline commands stay quick to start.
    from spft_drake.alignment.resolved_run import load_run
    from spft_drake.alignment.simulate import simulate

    if args.in_process and not args.hardware:
        raise SpftInputError(
            "--in-process runs the fake hardware for --hardware; give --hardware too", field="--in-process"
        )
    driver = args.driver if args.hardware else None
    run = load_run(args.scenario, overrides=args.set, driver_file=driver)
    if args.interactive:
        return _simulate_interactive(run, args)
    if args.duration is not None or args.no_calibration or args.port is not None:
        given = "--duration" if args.duration is not None else "--no-calibration" if args.no_calibration else "--port"
        raise SpftInputError(f"{given} is an option of --interactive; give --interactive too", field=given)
    if run.hardware:
        if args.meshcat:
            raise SpftInputError("--meshcat draws the simulated station; not with hardware", field="--meshcat")
        from spft_drake.alignment.hardware_run import run_on_hardware

        hw = run_on_hardware(
            run, output_dir=args.output, in_process=args.in_process, reenable_from_stdin=sys.stdin.isatty()
        )
        if hw.outputs:
            print(f"spft simulate: wrote {len(hw.outputs)} files to {args.output}", file=sys.stderr)
        return _simulate_exit(hw.summary)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
        print(f"spft simulate: Meshcat at {meshcat.web_url()} (runs at real time)", file=sys.stderr)
    result = simulate(
        run,
        output_dir=args.output,
        meshcat=meshcat,
        record=not args.no_replay,
        realtime_rate=1.0 if args.meshcat else 0.0,
    )
    if result.outputs:
        print(f"spft simulate: wrote {len(result.outputs)} files to {args.output}", file=sys.stderr)
    return _simulate_exit(result.summary)


def _simulate_interactive(run, args) -> int:
    """``spft simulate --interactive``: serve the session, print the address, write the run at the end."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from spft_drake.alignment.interactive import run_interactive

    if run.hardware:
        raise SpftInputError(
            "--interactive pushes the simulated station; at the machine a person pushes it", field="--interactive"
        )
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise SpftInputError(
            f"--duration must be positive (simulated seconds), got {args.duration}", field="--duration"
        )
    if args.port is not None and not 1 <= args.port <= 65535:
        raise SpftInputError(f"--port must be in 1..65535, got {args.port}", field="--port")
    out = Path(args.output)
    if args.no_calibration:
        from spft_drake.alignment.calibration_first import design_calibrated

        run = design_calibrated(run.scenario, out)
    meshcat = Meshcat(MeshcatParams(host=args.host, port=args.port))
    print(f"spft simulate --interactive: open {meshcat.web_url()} in a browser", flush=True)
    result = run_interactive(
        run, meshcat, output_dir=out, duration=args.duration, progress=lambda line: print(line, flush=True)
    )
    print(f"spft simulate: wrote {len(result.outputs)} files to {out}", file=sys.stderr)
    return EXIT_FAULT if result.summary.get("faults") else EXIT_OK


def _cmd_faults(args) -> int:
    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.fault_campaign import run_fault_matrix, write_fault_report
    from spft_drake.alignment.resolved_run import load_alignment_scenario

    scenario = load_alignment_scenario(args.scenario, overrides=args.set)
    if scenario.hardware:
        raise SpftInputError("the fault matrix runs on the simulated station; not with hardware", field="hardware")
    out = Path(args.output)
    if args.quick:
        scenario = design_calibrated(scenario, out)
    report = run_fault_matrix(scenario, folder=out)
    paths = write_fault_report(report, out)
    print(f"spft faults: wrote {paths['markdown']} and {paths['json']}", file=sys.stderr)
    clean = report["baseline"]["false_alarms"] == 0 and all(
        row["detected"] and not row["limit_violations"] for row in report["cases"]
    )
    return EXIT_OK if clean else EXIT_NOT_CONVERGED


def _simulate_exit(summary: dict) -> int:
    """EXIT_FAULT after a fault (whatever else happened), else 0 when aligned, EXIT_NOT_CONVERGED when not."""
    if summary.get("faults"):
        return EXIT_FAULT
    return EXIT_OK if summary["converged"] else EXIT_NOT_CONVERGED


# --------------------------------------------------------------------------- parser


@functools.cache
def build_parser() -> argparse.ArgumentParser:
    """The ``spft`` argument parser, built once per process (parsing a command line does not change it)."""
    parser = argparse.ArgumentParser(
        prog="spft",
        description="Offline tools of spft_drake: a Stewart platform as a six-axis force/torque sensor.",
        epilog="Exit status: 0 on success, 2 on bad input (one line on stderr naming the file, row and field).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in (_add_model, _add_estimate, _add_calibrate, _add_precision, _add_demo, _add_simulate, _add_faults):
        add(sub)

    # Commands of other packages, each registering its own parsers.
    from spft_drake.cooperative_cli import add_parsers as add_cooperative_parsers
    from spft_drake.experiments.cli import add_parsers as add_experiment_parsers
    from spft_drake.hardware_cli import add_parsers as add_hardware_parsers
    from spft_drake.kinematics_cli import add_parsers as add_kinematics_parsers
    from spft_drake.platform_cli import add_parsers as add_platform_parsers
    from spft_drake.scenario_cli import add_parsers as add_scenario_parsers

    add_experiment_parsers(sub)
    add_hardware_parsers(sub)
    add_platform_parsers(sub)
    add_kinematics_parsers(sub)
    add_scenario_parsers(sub)
    add_cooperative_parsers(sub)
    return parser


def _add_model_option(p) -> None:
    """``--model``: the platform model file."""
    p.add_argument(
        "--model",
        default=str(REFERENCE_PLATFORM),
        metavar="PATH",
        help="platform model YAML (default: %(default)s)",
    )


def _add_json_option(p, what: str) -> None:
    """``--json``: print ``what`` as JSON instead of text."""
    p.add_argument("--json", action="store_true", help=f"print {what} as JSON (SI units)")


def _add_driver_option(p, purpose: str) -> None:
    """``--driver``: the machine link's config file, for ``purpose``."""
    p.add_argument(
        "--driver",
        default=str(DEFAULT_DRIVER_FILE),
        metavar="DRIVER.yaml",
        help=f"{purpose} (default: %(default)s)",
    )


def _add_log_source(p) -> None:
    """``--format`` and ``--driver``: how to read a log."""
    p.add_argument("--format", choices=LOG_FORMATS, help="the log's format (default: from its name; else csv)")
    _add_driver_option(p, "for LCM logs: the machine link whose status channel to read")
    _add_topic_option(p)


def _add_topic_option(p) -> None:
    """``--topic``: the JointState topic of a ROS 2 bag."""
    p.add_argument(
        "--topic", metavar="TOPIC", help=f"for ROS 2 bags: the sensor_msgs/msg/JointState topic (default: {LIMB_TOPIC})"
    )


def _add_scenario_options(p, output: str, set_help: str) -> None:
    """The alignment scenario positional, ``-o`` (an output folder, default ``output``) and ``--set``."""
    p.add_argument(
        "scenario",
        nargs="?",
        default=str(DEFAULT_ALIGNMENT_SCENARIO),
        metavar="SCENARIO.yaml",
        help="alignment scenario (default: %(default)s)",
    )
    p.add_argument("-o", "--output", default=output, metavar="DIR", help="output folder (default: %(default)s)")
    p.add_argument("--set", metavar="YAML", help=set_help)


def _add_model(sub) -> None:
    """``spft model``."""
    p = sub.add_parser("model", help="print the platform model", description="Print the loaded platform model.")
    _add_model_option(p)
    _add_json_option(p, "the model")
    p.set_defaults(func=_cmd_model)


def _add_estimate(sub) -> None:
    """``spft estimate``."""
    p = sub.add_parser(
        "estimate",
        help="pose and wrench for every row of a log",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_paragraphs(
            "Forward kinematics + G f (+ gravity compensation with --calibration) for every row of a log.",
            _LOG_FORMAT,
            "Output columns: t, x, y, z, alpha, beta, gamma (m, rad), Fx, Fy, Fz, Mx, My, Mz (N, N*m, at o1 in"
            " P), status, then the log's other columns. Every input row is written. status is ok,"
            " outside_workspace (pose solved but outside the workspace box; pose and wrench are given),"
            " no_convergence or stroke (no pose for these lengths; pose and wrench empty) or nonfinite.",
            "Missing readings: a length or force cell that is NaN, inf or empty is a missing reading, not an"
            " error: the row gets status nonfinite and an empty wrench (its pose is still given when only a"
            " force is missing), and the rest of the log is estimated. Text that is not a number, a bad t,"
            " a missing column or a malformed file is an error (exit 2, nothing written).",
        ),
    )
    p.add_argument("log", metavar="LOG", help="the log (CSV, Parquet, LCM log or ROS 2 bag)")
    p.add_argument("--calibration", metavar="CAL.yaml", help="gravity calibration from 'spft calibrate'")
    p.add_argument(
        "-o",
        "--output",
        metavar="OUT.csv",
        help="output file, Parquet if it ends in .parquet, a ROS 2 bag (one MCAP file: WrenchStamped on"
        f" {ESTIMATE_WRENCH_TOPIC}, PoseStamped, FK status) if it ends in .mcap (default: CSV on stdout)",
    )
    _add_log_source(p)
    _add_model_option(p)
    p.set_defaults(func=_cmd_estimate)


def _add_calibrate(sub) -> None:
    """``spft calibrate``."""
    p = sub.add_parser(
        "calibrate",
        help="identify the gravity model from an unloaded log",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_paragraphs(
            "Identify the weight w and barycenter C of the moving rigid system (the paper's eq. 15) from a log"
            " taken with no external load at several static poses.",
            _LOG_FORMAT,
            "Rows are grouped into poses by a 'pose_id' (else 'pose') column when there is one (same text,"
            " same pose, anywhere in the log); otherwise consecutive rows whose poses agree with the group's"
            " first row within --group-tolerance form one pose. Each pose's mean lengths and mean forces are"
            " taken, then FK + G f of the means (one row per pose works too). Every cell must be a finite"
            " number and every row's lengths must have a pose (exit 2 otherwise); at least 3 poses with"
            " different tilts are needed.",
        ),
    )
    p.add_argument("log", metavar="LOG", help="the unloaded log (CSV, Parquet, LCM log or ROS 2 bag)")
    _add_log_source(p)
    p.add_argument("-o", "--output", metavar="CAL.yaml", required=True, help="calibration file to write")
    p.add_argument(
        "--group-tolerance",
        nargs=2,
        type=float,
        metavar=("MM", "DEG"),
        default=[DEFAULT_GROUP_TOLERANCE[0] * 1e3, math.degrees(DEFAULT_GROUP_TOLERANCE[1])],
        help="largest translation (mm) and angle (deg) difference within a pose (default: %(default)s)",
    )
    p.add_argument(
        "--min-rows-per-pose",
        type=int,
        default=1,
        metavar="N",
        help="drop poses with fewer rows, e.g. transit rows between static poses (default: %(default)s)",
    )
    p.add_argument(
        "--gravity-model",
        choices=MODEL_KINDS,
        default="paper",
        help="paper: w and C (eq. 13-16); extended: also the legs' weight and the load-cell offsets"
        " (default: %(default)s)",
    )
    _add_model_option(p)
    p.set_defaults(func=_cmd_calibrate)


def _add_precision(sub) -> None:
    """``spft precision``."""
    p = sub.add_parser(
        "precision",
        help="accuracy and repeatability of an estimate (paper section 3)",
        description=(
            "Accuracy and repeatability (the paper's section 3) of the rows of an 'spft estimate' output whose"
            " status is ok, as repeated measurements of one expected wrench. The estimate is a CSV or Parquet"
            " file or an .mcap bag written by 'spft estimate'; or a ROS 2 bag of limb readings (a JointState"
            " topic, --topic), estimated here with --model and --calibration."
        ),
    )
    p.add_argument("estimate", metavar="OUT.csv", help="output of 'spft estimate', or a ROS 2 bag of limb readings")
    p.add_argument(
        "--expected",
        nargs=6,
        type=float,
        required=True,
        metavar=("FX", "FY", "FZ", "MX", "MY", "MZ"),
        help="the expected wrench at o1 in P (N, N*m)",
    )
    p.add_argument(
        "--where",
        metavar="COLUMN=VALUE",
        help="only the rows whose COLUMN reads VALUE, e.g. set=1 (a known-load experiment's first set)",
    )
    _add_topic_option(p)
    p.add_argument("--calibration", metavar="CAL.yaml", help="with a bag of limb readings: the gravity calibration")
    _add_model_option(p)
    _add_json_option(p, "the report")
    p.add_argument("--paper-units", action="store_true", help="torques in N*mm, as in the paper's tables")
    p.set_defaults(func=_cmd_precision)


def _add_demo(sub) -> None:
    """``spft demo``."""
    p = sub.add_parser(
        "demo",
        help="the paper's known-load experiment, simulated",
        description=(
            "The paper's known-load case (15 kg at a known point, home pose, g = 10) on the model platform,"
            " with demo-only seeded noise: gravity identification from 18 unloaded poses, then FK + G f +"
            " compensation on noisy repeats, compared with the expected wrench."
        ),
    )
    _add_model_option(p)
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="noise seed (default: %(default)s)")
    p.add_argument("--repeats", type=int, default=1000, help="noisy repeats of the load (default: %(default)s)")
    _add_json_option(p, "the numbers")
    p.set_defaults(func=_cmd_demo)


def _add_simulate(sub) -> None:
    """``spft simulate``."""
    p = sub.add_parser(
        "simulate",
        help="closed-loop F/T-driven alignment on the simulated station",
        description=(
            "Calibrate the gravity model on the simulated station, then let a simulated operator push the"
            " component to its target while the estimator and controller follow. Writes the Meshcat replay"
            " (replay.html), plots (PNG), calibration.yaml, diagram.dot and summary.json to the output folder."
            " Exit status 0 when aligned within the scenario's tolerances, 1 when not, 2 on bad input, 3 when"
            " the fault monitor latched a fault (summary.json lists it, with every protective stop)."
        ),
    )
    _add_scenario_options(p, "out/simulate", "YAML overrides on top of the scenario, e.g. 'max_alignment_time: 30'")
    p.add_argument("--meshcat", action="store_true", help="serve Meshcat live (at real time) instead of a replay")
    p.add_argument("--no-replay", action="store_true", help="do not record replay.html")
    _add_interactive_options(p)
    _add_hardware_options(p)
    p.set_defaults(func=_cmd_simulate)


def _add_interactive_options(p) -> None:
    """``spft simulate --interactive`` and the options that go with it."""
    p.add_argument(
        "--interactive",
        action="store_true",
        help="push the component yourself: Meshcat serves sliders, keys, a gamepad and stop / re-enable /"
        " calibrate-now buttons at real time (the scenario's interactive: section); Ctrl-C ends it and writes"
        " limb_log.csv, loop_log.csv and summary.json",
    )
    p.add_argument(
        "--duration", type=float, metavar="S", help="with --interactive: end after S simulated s (default: Ctrl-C)"
    )
    p.add_argument(
        "--no-calibration",
        action="store_true",
        help="with --interactive: start at once with the design data's gravity model (no calibration tour first;"
        " 'calibrate now' runs one)",
    )
    p.add_argument("--port", type=int, help="with --interactive: Meshcat's port (default: the first free from 7000)")
    p.add_argument(
        "--host", default="localhost", help="with --interactive: where Meshcat listens ('*': every interface)"
    )


def _add_hardware_options(p) -> None:
    """``spft simulate --hardware`` and the options that go with it."""
    p.add_argument(
        "--hardware",
        action="store_true",
        help="run the same diagram against the machine over LCM (the hardware station; see 'spft fake-hardware'):"
        " applies --driver, writes summary.json, diagram.dot, calibration.yaml",
    )
    _add_driver_option(p, "with --hardware: the machine link (LCM URL, channels, watchdog) laid over the scenario")
    p.add_argument(
        "--in-process",
        action="store_true",
        help="with --hardware: run the fake hardware in this process, in lockstep over memq:// (a check of the swap)",
    )


def _add_faults(sub) -> None:
    """``spft faults``."""
    p = sub.add_parser(
        "faults",
        help="rehearse every fault class on the simulated station: what the safety layer caught, how fast",
        description=(
            "Run a fault-free baseline and one run per fault class (NaN readings, a stuck, jumping or offset"
            " encoder, a consistent pose offset, a load-cell spike, clip or drift, a shove), each striking while"
            " the operator moves the platform (the drift: while it holds still), or the scenario's own"
            " station.faults; write faults.md and faults.json: detected, by which check, latency in control"
            " periods from the fault's observable onset, when the set-point was at rest, the set-point's and the"
            " true platform's excursion, limits violated. Exit status 0 when every fault was detected, the"
            " baseline raised nothing and no limit was violated, 1 otherwise, 2 on bad input."
        ),
    )
    _add_scenario_options(p, "out/faults", "YAML overrides on top of the scenario")
    p.add_argument(
        "--quick",
        action="store_true",
        help="take the gravity model from the design data instead of identifying it in a calibration run",
    )
    p.set_defaults(func=_cmd_faults)


#: Exit status of ``spft simulate`` when the run ended without alignment.
EXIT_NOT_CONVERGED = 1
#: Exit status of ``spft simulate`` when the fault monitor latched a fault (the summary names it).
EXIT_FAULT = 3
#: Written here to keep Drake out of the offline commands' import time.
DEFAULT_ALIGNMENT_SCENARIO = DIAGRAMS_DIR / "alignment.yaml"
#: The machine link ``--hardware`` applies (``spft_drake.alignment.scenario.DEFAULT_DRIVER_FILE``).
DEFAULT_DRIVER_FILE = DIAGRAMS_DIR / "alignment_hardware.yaml"


def main(argv=None) -> int:
    """Run ``spft``; returns the exit status (what tests call)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        # argparse exits on --help (0) and on usage errors (2, message printed).
        return e.code if isinstance(e.code, int) else EXIT_INPUT_ERROR
    if args.command is None:
        parser.print_usage(sys.stderr)
        print("spft: error: a command is required", file=sys.stderr)
        return EXIT_INPUT_ERROR
    try:
        return args.func(args)
    except SpftInputError as e:
        # One line, whatever the message held.
        message = " ".join(str(e).split())
        print(f"spft {args.command}: error: {message}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except BrokenPipeError:
        # `spft estimate log.csv | head`: the reader left; stop quietly.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
