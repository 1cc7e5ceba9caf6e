"""``spft cooperative``: two or more platforms align one component by a simulated hand (issue 36)."""

import argparse
import sys
from pathlib import Path

from spft_drake.errors import SpftInputError

#: Exit statuses: aligned, not aligned within the run's time, a protective stop (as ``spft simulate``'s).
EXIT_OK, EXIT_NOT_ALIGNED, EXIT_FAULT = 0, 1, 3


def _cmd_cooperative(args) -> int:
    from spft_drake.cooperative.run import HARDWARE_REFUSED, run_cooperative
    from spft_drake.cooperative.scenario import DEFAULT_DRIVER_FILE, load_cooperative_run

    for given, option in ((args.in_process, "--in-process"), (args.drivers is not None, "--drivers")):
        if given and not args.hardware:
            raise SpftInputError(f"{option} is an option of --hardware; give --hardware too", field=option)
    driver_file = (args.drivers or DEFAULT_DRIVER_FILE) if args.hardware else None
    run = load_cooperative_run(args.scenario, overrides=args.set, driver_file=driver_file)
    if run.scenario.hardware and not args.hardware:
        raise SpftInputError(HARDWARE_REFUSED, path=args.scenario, field="hardware")
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise SpftInputError("not a folder: the run writes several files there", path=out, field="--output")
    if args.hardware:
        return _on_hardware(run, args, out)
    meshcat = None
    if not args.no_replay:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(port=args.port) if args.port else MeshcatParams())
    result = run_cooperative(
        run, output_dir=out, internal_loop=False if args.no_internal_loop else None, meshcat=meshcat
    )
    s = result.summary
    print(
        f"spft cooperative: {s['reason']} at {s['t_end_s']:.2f} s; the reference point"
        f" {s['final_position_error_m'] * 1e3:.3f} mm and {s['final_orientation_error_rad'] * 57.29577951:.4f} deg"
        f" from its target; internal force at most {s['max_internal_force_while_pushing_N']:.1f} N while pushing"
        f" (push at most {s['max_push_N']:.1f} N); wrote {out}",
        file=sys.stderr,
    )
    if s["faults"]:
        f = s["faults"][0]
        print(
            f"spft cooperative: protective stop: {f['cause']} on the {f['platform']} platform"
            f" (limb {f['limb']}) at {f['time_s']:.3f} s; both platforms stopped",
            file=sys.stderr,
        )
        return EXIT_FAULT
    return EXIT_OK if s["reason"] == "aligned" else EXIT_NOT_ALIGNED


def _on_hardware(run, args, out: Path) -> int:
    """``spft cooperative --hardware``: the run on the cell's machines (or the simulated cell playing them)."""
    from spft_drake.cooperative.hardware_run import run_cooperative_on_hardware

    if args.no_internal_loop:
        raise SpftInputError("on the machines the internal-wrench loop stays on", field="--no-internal-loop")
    s = run_cooperative_on_hardware(
        run,
        output_dir=out,
        in_process=args.in_process,
        progress=lambda line: print(line, flush=True),
    )
    print(f"spft cooperative --hardware: wrote {len(s['outputs'])} files to {out}", file=sys.stderr)
    if s["faults"] or s["reason"] == "fault":
        return EXIT_FAULT
    return EXIT_OK if s["reason"] == "aligned" else EXIT_NOT_ALIGNED


def add_parsers(sub) -> None:
    """``spft cooperative``."""
    from spft_drake import DIAGRAMS_DIR

    p = sub.add_parser(
        "cooperative",
        help="two or more platforms align one component by a simulated hand",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Simulate a cooperative alignment: the platforms of the scenario's cell carry one component, each"
            " with its own sensors and estimator chain; one motion law moves the component the way a simulated"
            " hand pushes it, every platform follows, and the internal-wrench loop relieves what they squeeze"
            " into it; a fault on any platform's monitor stops them all. Writes summary.json, cooperative_log.csv"
            " and replay.html (Meshcat) to --output. With --hardware the same diagram runs on the cell's machines"
            " over LCM (one driver per platform, --drivers), paced to the wall clock, enabled once every machine"
            " has reported OK; it writes summary.json, cooperative_log.csv (the estimates), one limb log per"
            " platform and bus.lcm. Exit 0 when aligned, 1 when not aligned within max_alignment_time, 3 after"
            " a protective stop, 2 on bad input."
        ),
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=str(DIAGRAMS_DIR / "cooperative.yaml"),
        metavar="SCENARIO",
        help="default: %(default)s",
    )
    p.add_argument("-o", "--output", default="cooperative_out", metavar="DIR", help="default: %(default)s")
    p.add_argument("--set", metavar="YAML", help="YAML that overrides the scenario's keys, e.g. 'cell: {...}'")
    p.add_argument("--no-internal-loop", action="store_true", help="leave the internal-wrench loop off")
    p.add_argument(
        "--hardware",
        action="store_true",
        help="run the same diagram on the cell's machines over LCM (no Meshcat): the drivers file is laid over"
        " the scenario",
    )
    p.add_argument(
        "--drivers",
        metavar="FILE",
        help="with --hardware: the machines' links, one per platform (default: cooperative_hardware.yaml beside"
        " the default scenario)",
    )
    p.add_argument(
        "--in-process",
        action="store_true",
        help="with --hardware: the simulated cell plays the machines in this process, in lockstep over memq://",
    )
    p.add_argument("--no-replay", action="store_true", help="no Meshcat, no replay.html")
    p.add_argument("--port", type=int, default=None, help="Meshcat's port (default: the first free one)")
    p.set_defaults(func=_cmd_cooperative)
