"""``spft experiment ...`` and ``spft report``: their argument parsers and commands.

Each experiment loads its scenario (``diagrams/experiment_*.yaml``), runs
the simulated station, prints progress on stderr and a one-line result on
stdout, and writes its output folder whole (exit 0); bad input is one line
on stderr and exit 2 (``SpftInputError``, caught by ``spft_drake.cli``).
Drake is imported only when a command runs.
"""

import dataclasses
import sys
from collections.abc import Callable
from pathlib import Path

#: Default root of the experiments' output folders (``spft report`` reads it).
DEFAULT_OUTPUT_ROOT = Path("out") / "experiments"


def _progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _add_common(p, default_scenario: Path, folder: str | None, *, output_help: str = "") -> None:
    p.add_argument(
        "scenario",
        nargs="?",
        default=str(default_scenario),
        metavar="SCENARIO.yaml",
        help="experiment scenario (default: %(default)s)",
    )
    p.add_argument(
        "-o",
        "--output",
        default=None if folder is None else str(DEFAULT_OUTPUT_ROOT / folder),
        metavar="DIR",
        help="output folder, replaced whole when the run ends (default: " + (output_help or "%(default)s") + ")",
    )
    p.add_argument("--quick", action="store_true", help="the scenario's small 'quick' settings (what the tests run)")
    p.add_argument("--set", metavar="YAML", help="YAML overrides on top of the scenario, e.g. 'samples: 500'")


def _check_workers(args) -> None:
    """Raise SpftInputError unless ``--workers`` is absent or in [1, 256]."""
    if args.workers is not None and not 1 <= args.workers <= 256:
        from spft_drake.errors import SpftInputError

        raise SpftInputError(f"expected an integer in [1, 256], got {args.workers}", field="--workers")


def _cmd_known_load(args) -> int:
    from spft_drake.experiments.known_load import run_known_load
    from spft_drake.experiments.scenario import KnownLoadScenario, load_experiment_scenario

    scenario = load_experiment_scenario(KnownLoadScenario, args.scenario, quick=args.quick, overrides=args.set)
    summary = run_known_load(scenario, output_dir=args.output, source=args.scenario, progress=_progress)
    h = summary["headline"]
    print(
        f"known-load: A_FM {h['A_FM']:.3f} N (paper {h['A_FM_paper']}), S_FM {h['S_FM']:.3f} N"
        f" (paper {h['S_FM_paper']}), second set within scopes {100 * h['second_set_fraction_within_scopes']:.1f} %;"
        f" wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return 0


def _cmd_pose_count(args) -> int:
    from spft_drake.experiments.pose_count import run_pose_count
    from spft_drake.experiments.scenario import PoseCountScenario, load_experiment_scenario

    scenario = load_experiment_scenario(PoseCountScenario, args.scenario, quick=args.quick, overrides=args.set)
    summary = run_pose_count(scenario, output_dir=args.output, source=args.scenario, progress=_progress)
    h = summary["headline"]
    needed = "not reached" if h["needed_n"] is None else f"n = {h['needed_n']}"
    print(
        f"pose-count: this platform needs {needed} (paper chose n = {h['paper_n']});"
        f" wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return 0


def _cmd_precision_map(args) -> int:
    from spft_drake.experiments.precision_map import run_precision_map
    from spft_drake.experiments.scenario import (
        PRECISION_MAP_FIXTURES,
        PrecisionMapScenario,
        check_gravity_model_available,
        load_experiment_scenario,
    )

    extra = [PRECISION_MAP_FIXTURES] if args.fixtures else []
    scenario = load_experiment_scenario(
        PrecisionMapScenario, args.scenario, extra_files=extra, quick=args.quick, overrides=args.set
    )
    if args.gravity_model is not None:
        scenario.gravity_model = args.gravity_model
    check_gravity_model_available(scenario.gravity_model)
    output = args.output
    if output is None:
        output = str(DEFAULT_OUTPUT_ROOT / ("precision-map-fixtures" if args.fixtures else "precision-map"))
    summary = run_precision_map(scenario, output_dir=output, source=args.scenario, progress=_progress)
    h = summary["headline"]
    print(
        f"precision-map ({h['configuration']}, {h['gravity_model']} model): worst A_FM {h['worst_A_FM']:.2f} N at"
        f" {h['worst_A_FM_pose']} (paper: {h['paper_worst']}); worst torque accuracy"
        f" {h['worst_torque_accuracy'] * 1e3:.0f} N·mm at {h['worst_torque_pose']};"
        f" wrote {output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return 0


def _cmd_gravity_models(args) -> int:
    from spft_drake.experiments.gravity_models import GravityModelsScenario, run_gravity_models
    from spft_drake.experiments.scenario import check_gravity_model_available, load_experiment_scenario

    for kind in ("paper", "extended"):
        check_gravity_model_available(kind, field="gravity model")
    scenario = load_experiment_scenario(GravityModelsScenario, args.scenario, quick=args.quick, overrides=args.set)
    summary = run_gravity_models(scenario, output_dir=args.output, source=args.scenario, progress=_progress)
    parts = []
    for case in summary["headline"]["cases"].values():
        w = case["noisy"]
        text = (
            f"{case['label']}: worst |F error| paper {w['paper_force']:.2f} N, extended {w['extended_force']:.2f} N"
            f" (ratio {w['force_ratio']:.3f}), torque ratio {w['torque_ratio']:.3f}"
        )
        if "noise_free" in case:
            nf = case["noise_free"]
            text += f", noise-free ratios {nf['force_ratio']:.4f} / {nf['torque_ratio']:.4f}"
        parts.append(text)
    h = summary["headline"]
    print(
        f"gravity-models (targets {h['force_ratio_target']:g} force, {h['torque_ratio_target']:g} torque): "
        + "; ".join(parts)
        + f"; wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return 0


def _cmd_kinematics(args) -> int:
    from spft_drake.experiments.kinematics import KinematicsScenario, run_kinematics
    from spft_drake.experiments.scenario import load_experiment_scenario

    scenario = load_experiment_scenario(KinematicsScenario, args.scenario, quick=args.quick, overrides=args.set)
    summary = run_kinematics(scenario, output_dir=args.output, source=args.scenario, progress=_progress)
    h = summary["headline"]
    print(
        f"kinematics: FK error over the workspace {h['fk_translation_max_before'] * 1e3:.3f} mm"
        f" {h['fk_rotation_max_before'] * 57.29578:.4f} deg with the drawing, {h['fk_translation_max_after'] * 1e3:.4f}"
        f" mm {h['fk_rotation_max_after'] * 57.29578:.5f} deg calibrated"
        f" ({'meets' if h['meets_target'] else 'misses'} 0.02 mm, 0.002 deg);"
        f" wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return 0


def _run_campaign(args, scenario, run) -> dict:
    """``run(scenario, ...)`` on the engine ``--serial`` / ``--scheduler`` / ``--workers`` pick; its summary."""
    from spft_drake.experiments.campaign import engine_of

    return run(
        scenario,
        output_dir=args.output,
        source=args.scenario,
        engine=engine_of(args.serial, args.scheduler),
        workers=args.workers,
        progress=_progress,
    )


def _campaign_exit(name: str, summary: dict, what: str) -> int:
    """1 (and a line naming how many) when some of the campaign's tasks failed, else 0."""
    if summary["failed"]:
        print(f"{name}: {len(summary['failed'])} {what} FAILED (listed in summary.json)", file=sys.stderr)
        return 1
    return 0


def _cmd_tolerance(args) -> int:
    from spft_drake.experiments.scenario import load_experiment_scenario
    from spft_drake.experiments.tolerance import ToleranceScenario, run_tolerance

    _check_workers(args)
    scenario = load_experiment_scenario(ToleranceScenario, args.scenario, quick=args.quick, overrides=args.set)
    summary = _run_campaign(args, scenario, run_tolerance)
    h = summary["headline"]
    print(
        f"tolerance: {summary['completed']}/{scenario.machines} machines; within {h['force_target']:g} N everywhere:"
        f" paper model {100 * h['paper_within_force_target']:.0f} %,"
        f" extended {100 * h['extended_within_force_target']:.0f} %;"
        f" wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return _campaign_exit("tolerance", summary, "machines")


def _cmd_docking(args) -> int:
    from spft_drake.experiments.docking import load_docking_experiment, run_docking

    _check_workers(args)
    summary = _run_campaign(
        args, load_docking_experiment(args.scenario, quick=args.quick, overrides=args.set), run_docking
    )
    h = summary["headline"]
    capture = ", ".join(
        f"{float(k):.2f} deg: {'none' if v is None else format(v, 'g') + ' mm'}"
        for k, v in h["capture_range_lateral_mm"].items()
    )
    print(
        f"docking: {summary['completed']} runs; capture range (lateral, per tilt) {capture}; inside it"
        f" {100 * h['success_rate_inside']:.0f} % seated, peak contact {h['peak_contact_inside_N']:.1f} N;"
        f" outside {h['outside_jammed']}/{h['outside_runs']} jammed; real time x{h['real_time_factor_mean']:.2f};"
        f" wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return _campaign_exit("docking", summary, "runs")


def _cmd_bandwidth(args) -> int:
    from spft_drake.experiments.bandwidth import load_bandwidth_experiment
    from spft_drake.experiments.bandwidth_report import run_bandwidth

    _check_workers(args)
    summary = _run_campaign(
        args, load_bandwidth_experiment(args.scenario, quick=args.quick, overrides=args.set), run_bandwidth
    )
    h = summary["headline"]

    def hz(v):
        return "beyond the sweep" if v is None else f"{v:.3g} Hz"

    print(
        f"bandwidth: {summary['completed']} runs; held: low-frequency gain within {h['held_low_gain_error_max']:.4f}"
        f" of 1 (noise {h['held_low_gain_std_max']:.4f}), 10 % error from {hz(h['held_error_10pct_hz_min'])},"
        f" -3 dB from {hz(h['held_minus_3db_hz_min'])}; first natural frequency"
        f" {h['first_natural_frequency_hz']:.3g} Hz; wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s"
    )
    return _campaign_exit("bandwidth", summary, "runs")


def _cmd_report(args) -> int:
    from spft_drake.experiments.report import write_report

    path, sections = write_report(Path(args.outdir))
    print(f"report: {len(sections)} sections ({', '.join(sections)}); wrote {path}")
    return 0


def _precision_map_options(q) -> None:
    """``precision-map``'s own options: the fixtures and the gravity model."""
    q.add_argument(
        "--fixtures",
        action="store_true",
        help="with the assembly fixtures (applies diagrams/experiment_precision_map_fixtures.yaml on top)",
    )
    q.add_argument(
        "--gravity-model",
        choices=["paper", "extended"],
        default=None,
        help="gravity model to identify and compensate with (default: the scenario's, paper)",
    )


def _campaign_options(serial_help: str):
    """The Dask campaigns' options (--serial or --scheduler, --workers), ``--serial`` described as given."""

    def add(q) -> None:
        engine = q.add_mutually_exclusive_group()
        engine.add_argument("--serial", action="store_true", help=serial_help)
        engine.add_argument(
            "--scheduler", metavar="tcp://HOST:PORT", help="a running Dask scheduler (default: $DASK_SCHEDULER_ADDRESS)"
        )
        q.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")

    return add


@dataclasses.dataclass(frozen=True)
class _Experiment:
    """One ``spft experiment`` command: its name, what it runs, its help texts and its own options.

    Its scenario defaults to ``diagrams/experiment_<name>.yaml`` and its output folder to
    ``DEFAULT_OUTPUT_ROOT / <name>``, unless ``output_help`` describes another choice.
    """

    name: str
    command: Callable
    help: str
    description: str
    output_help: str = ""  # where the output goes when -o has no default: the command picks it
    options: Callable | None = None  # adds the command's own arguments

    @property
    def scenario_file(self) -> str:
        return "experiment_" + self.name.replace("-", "_") + ".yaml"


def _cmd_cooperative(args) -> int:
    from spft_drake.experiments.cooperative import load_cooperative_study, run_cooperative_study

    study, run = load_cooperative_study(args.scenario, quick=args.quick, overrides=args.set)
    summary = run_cooperative_study(study, run, output_dir=args.output, source=args.scenario, progress=_progress)
    h = summary["headline"]
    worst = (
        "no case"
        if h["worst_case"] is None
        else (
            f"worst {h['worst_case']}: {h['worst_force_off_N']:.0f} N without the loop, {h['worst_force_on_N']:.2f} N"
            " with it"
        )
    )
    print(f"cooperative: {h['cases']} cases, {worst}; wrote {args.output} in {summary['timing']['wall_time_s']:.0f} s")
    return 0


_EXPERIMENTS = (
    _Experiment(
        "known-load",
        _cmd_known_load,
        "15 kg at a known point after the n = 18 calibration (paper 4.1, Tables 2-3, Fig. 8)",
        "Calibrate the unloaded station (n = 18), hang 15 kg at the through-hole at pose zero (g = 10),"
        " take two sets of measurements: the first gives the paper's Tables 2 and 3, the second is"
        " checked against the first set's bounds.",
    ),
    _Experiment(
        "pose-count",
        _cmd_pose_count,
        "how many calibration poses the gravity model needs (paper 2.3.2, Fig. 6)",
        "Simulate a pool of random unloaded poses once; for n = 3 ... 24 draw n of them many times,"
        " identify the gravity model, compensate further validation poses, and report the 3-sigma"
        " fluctuation of each component against n and the n this platform needs.",
    ),
    _Experiment(
        "precision-map",
        _cmd_precision_map,
        "accuracy over single-degree-of-freedom sweeps of the pose (paper 4.2, Figs. 9 and 11)",
        "After the n = 18 calibration, sweep x, y, z (±40 mm, 10 mm steps) and the three angles"
        " (±5°, 1° steps), 500 measurements per pose, compensated: force errors and torque accuracy"
        " per pose, and the worst pose. --fixtures: the 1912 N configuration, ±30 mm and ±3°.",
        output_help=f"{DEFAULT_OUTPUT_ROOT / 'precision-map'}, or {DEFAULT_OUTPUT_ROOT / 'precision-map-fixtures'}"
        " with --fixtures",
        options=_precision_map_options,
    ),
    _Experiment(
        "gravity-models",
        _cmd_gravity_models,
        "the paper's gravity model vs the extended one on the same measurements",
        "Without and with fixtures: the n = 18 calibration identifies both gravity models from the same"
        " data; the precision map's sweeps, held-out poses (another noise seed) and known loads are"
        " compensated with each; worst pose and ratio extended / paper against the targets (1/10 force,"
        " 1/5 torque), the same noise-free, what the noise limits, and an as-built case with load-cell"
        " offsets.",
    ),
    _Experiment(
        "kinematics",
        _cmd_kinematics,
        "calibrate an as-built machine's kinematics on the simulated station",
        "Measure an as-built station at designed poses with a simulated laser tracker, identify its joint"
        " centres and encoder offsets, write the tracker log and the calibrated platform file, and check"
        " the FK error over the workspace, the gravity-compensated wrench on the station (each with the"
        " drawing and with the calibrated file) and, over further machines, that the reported standard"
        " errors are honest.",
    ),
    _Experiment(
        "tolerance",
        _cmd_tolerance,
        "tolerance analysis across as-built machines, on Dask",
        "Draw as-built machines from the scenario's tolerances; calibrate each with the paper's and the"
        " extended gravity model and check it on held-out poses, unloaded and with a known load; write the"
        " distribution of each machine's worst pose per model. The machines run as Dask tasks: an embedded"
        " local cluster (one worker process per core) by default, a running scheduler with --scheduler"
        " (or DASK_SCHEDULER_ADDRESS), or in this process with --serial; the results are the same. Exit 1"
        " when a machine failed (the others are written).",
        options=_campaign_options("run the machines one after the other in this process"),
    ),
    _Experiment(
        "docking",
        _cmd_docking,
        "docking with contact over a grid of misalignments and seeds",
        "Dock the component's pins in the mating fixture from each cell of a grid of lateral misalignments"
        " and tilts, several seeded runs a cell, through the estimator, the docking law and the plant's"
        " contact; write the success rate, the runs that jammed, the peak contact force and the time to"
        " seat per cell (cells.csv, runs.csv, docking.png, summary.md), and the capture range. The runs are"
        " Dask tasks as the tolerance campaign's (--serial, --scheduler, --workers). Exit 1 when a run failed.",
        options=_campaign_options("run one after the other in this process"),
    ),
    _Experiment(
        "bandwidth",
        _cmd_bandwidth,
        "the frequency response of the estimated wrench: gain, phase, bandwidth, resonances",
        "A sinusoidal wrench at the operator point, one axis at a time, over a logarithmic sweep, the"
        " platform held by its servos and moving at a steady speed under a push: gain and phase of the"
        " estimated wrench (with and without the inertial compensation) against the true one, the frequency"
        " where the error first exceeds 10 % and the -3 dB frequency per axis, and the natural frequencies"
        " of a model of the platform on its legs' servo stiffness beside the resonances the sweep shows"
        " (bode.png, response.csv, summary.json, summary.md). The runs are Dask tasks as the tolerance"
        " campaign's (--serial, --scheduler, --workers). Exit 1 when a run failed.",
        options=_campaign_options("run one after the other in this process"),
    ),
    _Experiment(
        "cooperative",
        _cmd_cooperative,
        "two platforms, one component: the internal wrench placement errors leave, with and without the loop",
        "Move one platform's base, or the fixture that holds the component on it, off its nominal pose by one"
        " error along one axis (and seeded random errors of all six), hold the component still with the"
        " internal-wrench loop off and then on, and read the internal force and moment the plant carries"
        " through the attachments; then the scenario's alignment by hand, loop off and on (cases.csv,"
        " summary.json, summary.md).",
    ),
)


def add_parsers(sub) -> None:
    """Add this package's commands to ``spft``'s subparsers (``sub``)."""
    from spft_drake import DIAGRAMS_DIR

    p = sub.add_parser(
        "experiment",
        help="the paper's experiments on the simulated station",
        description=(
            "The paper's experiments (sections 2.3.2, 4.1, 4.2) and the gravity-model comparison on"
            " the simulated Drake station. Each writes"
            " PNG figures, the raw data (CSV), summary.json and summary.md into its output folder, and"
            " prints progress on stderr."
        ),
    )
    p.set_defaults(func=lambda _args: _missing_experiment(p))
    exp = p.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    for e in _EXPERIMENTS:
        q = exp.add_parser(e.name, help=e.help, description=e.description)
        folder = None if e.output_help else e.name
        _add_common(q, DIAGRAMS_DIR / e.scenario_file, folder, output_help=e.output_help)
        if e.options is not None:
            e.options(q)
        q.set_defaults(func=e.command)
    _add_report_parser(sub)


def _add_report_parser(sub) -> None:
    """``spft report``: one Markdown page from the experiments' output folders."""
    p = sub.add_parser(
        "report",
        help="one Markdown page from the experiments' output folders",
        description=(
            "Gather the summaries of the experiments found in OUTDIR's subfolders (known-load, pose-count,"
            " precision-map, precision-map-fixtures, ...) into OUTDIR/report.md, with their figures, the"
            " simulated platform's parameters and the comparison with the paper."
        ),
    )
    p.add_argument(
        "outdir",
        nargs="?",
        default=str(DEFAULT_OUTPUT_ROOT),
        metavar="OUTDIR",
        help="folder holding the experiments' output folders (default: %(default)s)",
    )
    p.set_defaults(func=_cmd_report)


def _missing_experiment(parser) -> int:
    from spft_drake.errors import SpftInputError

    raise SpftInputError(
        "name an experiment: known-load, pose-count, precision-map or gravity-models", field="EXPERIMENT"
    )
