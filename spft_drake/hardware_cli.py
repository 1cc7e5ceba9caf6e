"""``spft fake-hardware``: its argument parser and command."""

import math

from spft_drake import DIAGRAMS_DIR as _DIAGRAMS

#: Written here to keep Drake out of ``spft``'s start-up (``alignment.scenario`` has the same paths).
_DEFAULT_SCENARIO = _DIAGRAMS / "alignment.yaml"
_DEFAULT_DRIVER = _DIAGRAMS / "alignment_hardware.yaml"


def _cmd_fake_hardware(args) -> int:
    # Drake is imported only here: the offline commands stay quick to start.
    from spft_drake.alignment.fake_hardware import run_fake_hardware
    from spft_drake.alignment.resolved_run import load_run
    from spft_drake.errors import SpftInputError

    for name, value in (("--duration", args.duration), ("--wait", args.wait)):
        if value is not None and not (value >= 0 and not math.isnan(value)):
            raise SpftInputError(f"expected a number of seconds >= 0, got {value!r}", field=name)
    if args.duration is not None and not math.isfinite(args.duration):
        raise SpftInputError(f"expected a finite number of seconds, got {args.duration!r}", field="--duration")
    played = run_fake_hardware(
        load_run(args.scenario, overrides=args.set, driver_file=args.driver),
        duration=args.duration,
        wait=math.inf if args.wait is None else args.wait,
        with_operator=not args.no_operator,
        output_dir=args.output,
    )
    return 0 if played.commands_seen else 1


def add_parsers(sub) -> None:
    """Add this package's commands to ``spft``'s subparsers (``sub``)."""
    p = sub.add_parser(
        "fake-hardware",
        help="play the machine: the simulated station over LCM, at real time",
        description=(
            "Run the simulated station as if it were the machine: subscribe to spft_lcm.stewart_command, apply"
            " fresh enabled commands to the legs (hold position when they go stale or say enable: false), publish"
            " spft_lcm.stewart_status every sensor period, paced to the wall clock, on the scenario's LCM URL"
            " and channels (--driver). The scenario's simulated operator pushes on the component. Start it first,"
            " then 'spft simulate SCENARIO --hardware' in another terminal: it waits for the first command, so"
            " that both clocks start together. Exit status 0, 1 if no command ever came, 2 on bad input."
        ),
    )
    p.add_argument(
        "scenario",
        nargs="?",
        default=str(_DEFAULT_SCENARIO),
        metavar="SCENARIO.yaml",
        help="alignment scenario (default: %(default)s)",
    )
    p.add_argument(
        "--driver",
        default=str(_DEFAULT_DRIVER),
        metavar="DRIVER.yaml",
        help="the machine link (LCM URL, channels, fake-hardware timeout) laid over the scenario"
        " (default: %(default)s)",
    )
    p.add_argument("--set", metavar="YAML", help="YAML overrides on top of the scenario and driver")
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="seconds to run after the first command (default: calibration + start delay + max alignment"
        " time + hold, as the scenario plans them)",
    )
    p.add_argument(
        "--wait",
        type=float,
        metavar="S",
        help="seconds to wait for the first command before starting anyway (default: for ever; 0: don't wait)",
    )
    p.add_argument("--no-operator", action="store_true", help="no simulated operator: nobody pushes")
    p.add_argument(
        "-o",
        "--output",
        default="out/fake-hardware",
        metavar="DIR",
        help="where to write limb_log.csv (the statuses published) and bus.lcm (both channels, lcm-logger"
        " format), for 'spft estimate' and 'spft calibrate' (default: %(default)s)",
    )
    p.set_defaults(func=_cmd_fake_hardware)
