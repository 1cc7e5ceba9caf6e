"""``spft platform new`` and ``spft platform check``: their argument parsers and commands.

``new`` writes a platform file (the format of ``models/reference_platform.yaml``)
from design parameters (``spft_drake.core.platform_design``), loads it back
to prove it is accepted and prints a one-line check; ``check`` reports
reach, conditioning, leg clearance and joint angles over a platform's
workspace (``spft_drake.core.platform_check``): exit 0 when it passes, 2 when
not (each failure one line on stderr naming the file and field). Bad input
raises ``SpftInputError``, which ``spft_drake.cli.main`` prints as one line
(exit 2). Drake is imported only to read the multibody data file.
"""

from __future__ import annotations

import sys
from pathlib import Path

from spft_drake.errors import SpftInputError

EXIT_OK = 0
EXIT_CHECK_FAILED = 2


def _leg_radius(geometry) -> float:
    """The legs' radius for the clearance check: the multibody data's ``leg.cylinder_radius``."""
    from spft_drake.multibody.model_data import load_multibody_data

    try:
        data = load_multibody_data(geometry.multibody)
    except SpftInputError:
        raise
    except (ValueError, RuntimeError, OSError) as e:
        raise SpftInputError(" ".join(str(e).split()), path=geometry.multibody)
    return float(data.leg.cylinder_radius)


def _design(args):
    from spft_drake.core.platform_design import PlatformDesign, option_for

    stroke = (None, None) if args.stroke is None else tuple(args.stroke)
    try:
        return PlatformDesign(
            name=args.name,
            base_radius=args.base_radius,
            platform_radius=args.platform_radius,
            base_half_spacing_deg=args.base_half_spacing,
            platform_half_spacing_deg=args.platform_half_spacing,
            home_height=args.home_height,
            workspace_translation=tuple(args.workspace_translation),
            workspace_rotation_deg=tuple(args.workspace_rotation),
            stroke_min=stroke[0],
            stroke_max=stroke[1],
            gravity=args.gravity,
            platform_mass=args.platform_mass,
            platform_barycenter=tuple(args.platform_barycenter),
            fixtures_mass=args.fixtures_mass,
            fixtures_barycenter=tuple(args.fixtures_barycenter),
            cylinder_mass=args.cylinder_mass,
            cylinder_barycenter_from_base=args.cylinder_barycenter,
            rod_mass=args.rod_mass,
            rod_barycenter_from_platform=args.rod_barycenter,
            multibody=args.multibody,
        )
    except SpftInputError as e:
        # Name the option the user typed (the design parameter in brackets).
        field = e.field if e.field is None else f"{option_for(e.field)} ({e.field})"
        raise SpftInputError(e.detail, field=field)


def _cmd_new(args) -> int:
    from spft_drake.core.geometry import load_platform
    from spft_drake.core.platform_check import check_platform
    from spft_drake.core.platform_design import platform_yaml
    from spft_drake.fileio import atomic_write_text

    design = _design(args)
    out = Path(args.output)
    if not out.parent.is_dir():
        raise SpftInputError(f"no such folder: {out.parent}", path=out)
    if design.multibody is not None:
        # Checked before anything is written: load_platform resolves it beside the file.
        target = Path(design.multibody)
        target = target if target.is_absolute() else out.resolve().parent / target
        if not target.is_file():
            raise SpftInputError(
                f"no such file: {target} (the name is relative to the output file's folder)",
                field="--multibody (multibody)",
            )
    text = platform_yaml(design)
    try:
        atomic_write_text(out, text)
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=out)
    geometry = load_platform(out)
    report = check_platform(geometry, leg_radius=_leg_radius(geometry))
    print(
        f"wrote {out}: {geometry.name}, stroke {geometry.stroke.min_length:g}-{geometry.stroke.max_length:g} m,"
        f" multibody data {geometry.multibody}"
    )
    print(report.summary_line() + ("" if report.passed else f"; see `spft platform check {out}`"))
    return EXIT_OK


def _cmd_check(args) -> int:
    from spft_drake.core.geometry import load_platform
    from spft_drake.core.platform_check import check_platform

    if args.samples < 0:
        raise SpftInputError(f"expected an integer >= 0, got {args.samples}", field="--samples")
    geometry = load_platform(args.file)
    report = check_platform(geometry, leg_radius=_leg_radius(geometry), n_interior=args.samples, seed=args.seed)
    if args.json:
        from spft_drake.fileio import json_text

        print(json_text(report.to_dict()), end="")
    else:
        print("\n".join(report.lines()))
    if report.passed:
        return EXIT_OK
    for failure in report.failures:
        print(" ".join(failure.line(args.file).split()), file=sys.stderr)
    fields = ", ".join(dict.fromkeys(f.field for f in report.failures))
    print(
        f"spft platform check: {args.file}: not a usable platform: {len(report.failures)} of the check's"
        f" criteria failed (fix {fields})",
        file=sys.stderr,
    )
    return EXIT_CHECK_FAILED


def _missing_platform_command(_args) -> int:
    raise SpftInputError("name a platform command: new or check", field="COMMAND")


def add_parsers(sub) -> None:
    """Add ``platform new`` and ``platform check`` to ``spft``'s subparsers (``sub``)."""
    p = sub.add_parser(
        "platform",
        help="design a platform file, or check one",
        description=(
            "Write a platform file (the format of models/reference_platform.yaml) from design parameters,"
            " or check one over its workspace."
        ),
    )
    p.set_defaults(func=_missing_platform_command)
    cmds = p.add_subparsers(dest="platform_command", metavar="COMMAND")
    _add_new(cmds)
    _add_check(cmds)


#: ``platform new``'s design options, in help order: (option, PlatformDesign field, metavar, help before the
#: default). A tuple metavar is a 3-vector. ``--stroke`` goes between the joint layout and the rest.
_LAYOUT_OPTIONS = (
    ("--base-radius", "base_radius", "M", "base joint circle"),
    ("--platform-radius", "platform_radius", "M", "platform joint circle"),
    ("--base-half-spacing", "base_half_spacing_deg", "DEG", "half the angle between a base pair's joints, in (0, 60)"),
    (
        "--platform-half-spacing",
        "platform_half_spacing_deg",
        "DEG",
        "half the angle between a platform pair's joints, in (0, 60)",
    ),
    ("--home-height", "home_height", "M", "z of P in B at the home pose"),
)
_BODY_OPTIONS = (
    ("--workspace-translation", "workspace_translation", ("X", "Y", "Z"), "workspace half-widths about home, m"),
    (
        "--workspace-rotation",
        "workspace_rotation_deg",
        ("A", "B", "C"),
        "workspace half-widths in alpha, beta, gamma, deg",
    ),
    ("--gravity", "gravity", "G", "m/s^2"),
    ("--platform-mass", "platform_mass", "KG", ""),
    ("--platform-barycenter", "platform_barycenter", ("X", "Y", "Z"), "in P, m"),
    ("--fixtures-mass", "fixtures_mass", "KG", "0: none"),
    ("--fixtures-barycenter", "fixtures_barycenter", ("X", "Y", "Z"), "in P, m"),
    ("--cylinder-mass", "cylinder_mass", "KG", "each leg's"),
    ("--cylinder-barycenter", "cylinder_barycenter_from_base", "M", "distance from the base joint along the leg"),
    ("--rod-mass", "rod_mass", "KG", "each leg's"),
    ("--rod-barycenter", "rod_barycenter_from_platform", "M", "distance from the platform joint along the leg"),
)


def _add_design_options(q, design, options) -> None:
    """Add float options from a table, each defaulting to ``design``'s field."""
    for option, field, metavar, text in options:
        default = getattr(design, field)
        vector = isinstance(metavar, tuple)
        q.add_argument(
            option,
            type=float,
            nargs=3 if vector else None,
            default=list(default) if vector else default,
            metavar=metavar,
            help=f"{text} (default: %(default)s)".lstrip(),
        )


def _add_new(cmds) -> None:
    """``spft platform new``."""
    from spft_drake.core.platform_design import STROKE_MARGIN_FRACTION, PlatformDesign

    d = PlatformDesign()
    q = cmds.add_parser(
        "new",
        help="write a platform file from design parameters",
        description=(
            "Write a commented platform file from the usual design parameters of a symmetric 6-6 Stewart"
            " platform: base joints in pairs centred at 0/120/240 deg, platform joints in pairs centred at"
            " 60/180/300 deg, each base pair splitting to the two neighbouring platform pairs. The defaults"
            " are the reference platform's (models/reference_platform.yaml). The file is written whole,"
            " loaded back, and checked (one line; the exit status is 0 whatever the check says: run"
            " 'spft platform check' for the report). Bad parameters: one line on stderr naming the option,"
            " exit 2, nothing written."
        ),
    )
    q.add_argument("-o", "--output", required=True, metavar="FILE", help="platform file to write")
    q.add_argument("--name", default=d.name, help="model name (default: %(default)s)")
    _add_design_options(q, d, _LAYOUT_OPTIONS)
    q.add_argument(
        "--stroke",
        type=float,
        nargs=2,
        default=None,
        metavar=("MIN", "MAX"),
        help="limb length limits (m); default: the workspace's limb length range widened by"
        f" {100 * STROKE_MARGIN_FRACTION:g} %% of it on each side, rounded outwards to 1 mm",
    )
    _add_design_options(q, d, _BODY_OPTIONS)
    q.add_argument(
        "--multibody",
        default=None,
        metavar="FILE",
        help="multibody data file (leg shapes, actuators, payloads), relative to the output file's folder;"
        " default: none named (models/multibody.yaml)",
    )
    q.set_defaults(func=_cmd_new)


def _add_check(cmds) -> None:
    """``spft platform check``."""
    from spft_drake.core.platform_check import COND_G_CEILING, SIGMA_MIN_FLOOR, U_JOINT_ANGLE_LIMIT_DEG

    q = cmds.add_parser(
        "check",
        help="check a platform file over its workspace",
        description=(
            "Evaluate the platform at the 64 corners of its workspace box, the home pose and seeded interior"
            " samples, and report: the limb lengths needed against the stroke; the smallest singular value of"
            f" dl/dq (floor {SIGMA_MIN_FLOOR:g}); the largest cond(G) (ceiling {COND_G_CEILING:g}); the"
            " smallest axis-to-axis distance between two legs against the legs' diameter (twice the multibody"
            " data's leg.cylinder_radius); the largest universal-joint angle from its home direction (limit"
            f" {U_JOINT_ANGLE_LIMIT_DEG:g} deg) and the ball joints' (reported). Exit 0 when every criterion"
            " holds; 2 when one fails (each failure one line on stderr: FILE: field 'X': what and the accepted"
            " range) or on bad input."
        ),
    )
    q.add_argument("file", metavar="FILE", help="platform file (the format of models/reference_platform.yaml)")
    q.add_argument("--json", action="store_true", help="print the report as JSON (SI units)")
    q.add_argument(
        "--samples",
        type=int,
        default=2000,
        metavar="N",
        help="interior samples of the workspace (default: %(default)s)",
    )
    q.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the samples (default: %(default)s)")
    q.set_defaults(func=_cmd_check)
