"""``spft cooperative``: two or more platforms align one component by a simulated hand (issue 36)."""

import argparse
import sys
from pathlib import Path

from spft_drake.errors import SpftInputError

#: Exit statuses: aligned, not aligned within the run's time, a protective stop (as ``spft simulate``'s).
EXIT_OK, EXIT_NOT_ALIGNED, EXIT_FAULT = 0, 1, 3


def _cmd_cooperative(args) -> int:
    from spft_drake.cooperative.run import HARDWARE_REFUSED, run_cooperative
    from spft_drake.cooperative.scenario import load_cooperative_run

    run = load_cooperative_run(args.scenario, overrides=args.set)
    if run.scenario.hardware:
        raise SpftInputError(HARDWARE_REFUSED, path=args.scenario, field="hardware")
    meshcat = None
    if not args.no_replay:
        from pydrake.geometry import Meshcat, MeshcatParams

        meshcat = Meshcat(MeshcatParams(port=args.port) if args.port else MeshcatParams())
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise SpftInputError("not a folder: the run writes several files there", path=out, field="--output")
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
            " and replay.html (Meshcat) to --output. Exit 0 when aligned, 1 when not aligned"
            " within max_alignment_time, 3 after a protective stop, 2 on bad input."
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
    p.add_argument("--no-replay", action="store_true", help="no Meshcat, no replay.html")
    p.add_argument("--port", type=int, default=None, help="Meshcat's port (default: the first free one)")
    p.set_defaults(func=_cmd_cooperative)
