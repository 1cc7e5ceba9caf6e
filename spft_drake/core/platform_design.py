"""A Stewart platform from a handful of design parameters, written as a platform file.

``PlatformDesign`` holds the usual design parameters of a symmetric 6-6
Stewart platform: joint circle radii, the angular half-spacing of each joint
pair, the home height, the workspace, the stroke and the masses.
``platform_yaml`` writes them as a commented file in the format of
``models/reference_platform.yaml`` (what ``load_platform`` reads).

Joint layout (docs/method.md, section Frames and pose; angles about z from x). Base joints
lie on a circle of ``base_radius`` in B, in three pairs centred at 0, 120 and
240 deg, each pair's joints at its centre -+ ``base_half_spacing_deg``;
platform joints lie on a circle of ``platform_radius`` in P, in pairs
centred at 60, 180 and 300 deg, -+ ``platform_half_spacing_deg``. Leg i joins
B_i to A_i, and each base pair splits to the two neighbouring platform pairs:
for pair k = 0, 1, 2, leg 2k+1 joins the base joint at 120k - s_B to the
platform joint at 120k - (60 - s_P), leg 2k+2 the base joint at 120k + s_B to
the platform joint at 120k + (60 - s_P). With (0.65 m, 0.45 m, 10 deg,
10 deg) that is the reference platform: leg 1 from -10 deg to -50 deg, leg 2
from +10 deg to +50 deg.

No Drake import: the numeric core stays usable alone.
"""

from __future__ import annotations

import json
import math
import re
import shlex
import textwrap
from dataclasses import dataclass, field, fields

import numpy as np
import yaml

from spft_drake import MODELS_DIR
from spft_drake.core.geometry import (
    LegMasses,
    LimbRatings,
    PlatformGeometry,
    RigidBodyMass,
    StrokeLimits,
    Workspace,
)
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.platform_check import workspace_poses
from spft_drake.errors import SpftInputError
from spft_drake.schema import number, raise_first_problem, vector

#: When the stroke is not given it is the workspace's limb length range
#: (over the check's poses: the 64 corners, the home pose and seeded interior
#: samples) widened by this fraction of that range on each side, then
#: rounded outwards to STROKE_ROUNDING. The reference platform's stroke
#: (0.65-0.99 m for a 0.674-0.965 m need) leaves about 8 % of the range.
STROKE_MARGIN_FRACTION = 0.10
#: Derived stroke limits are rounded outwards to this step (m).
STROKE_ROUNDING = 1e-3
#: Interior samples (and their seed) used to derive the stroke; the same as
#: ``spft platform check``'s defaults, so a derived stroke passes that check.
STROKE_SAMPLES = 2000
STROKE_SEED = 0

#: Accepted names: letters, digits, '_', '.', '-' (written bare into YAML).
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*\Z")


#: The reference platform's design parameters, the defaults below (data, not code).
REFERENCE_DESIGN = MODELS_DIR / "reference_design.yaml"
_DEFAULTS = yaml.safe_load(REFERENCE_DESIGN.read_text())


@dataclass(frozen=True)
class PlatformDesign:
    """Design parameters of a symmetric 6-6 Stewart platform (SI units; angles in deg where named ``_deg``).

    The defaults are the reference platform's (``models/reference_design.yaml``),
    except the stroke, which is derived from the workspace unless given.

    Attributes:
        name: Model name (letters, digits, '_', '.', '-').
        base_radius: Radius of the base joint circle in B, m.
        platform_radius: Radius of the platform joint circle in P, m.
        base_half_spacing_deg: Half the angle between the two joints of a base pair, deg.
        platform_half_spacing_deg: Half the angle between the two joints of a platform pair, deg.
        home_height: z of P in B at the home pose, m.
        workspace_translation: Half-widths in x, y, z about the home pose, m.
        workspace_rotation_deg: Half-widths in alpha, beta, gamma about the home pose, deg.
        stroke_min: Shortest limb length, m; None: derived (see STROKE_MARGIN_FRACTION).
        stroke_max: Longest limb length, m; None: derived. Give both or neither.
        gravity: g the masses are quoted at, m/s^2.
        platform_mass: Moving platform alone, kg.
        platform_barycenter: Its barycenter in P, m.
        fixtures_mass: Assembly fixtures, kg (0: none).
        fixtures_barycenter: Their barycenter in P, m.
        cylinder_mass: Each leg's lower cylinder, kg.
        cylinder_barycenter_from_base: Its barycenter's distance from the base joint along the leg, m.
        rod_mass: Each leg's piston rod, kg.
        rod_barycenter_from_platform: Its barycenter's distance from the platform joint along the leg, m.
        multibody: Multibody data file (shapes, actuators, payloads), relative
            to the platform file; None: the key is left out (``models/multibody.yaml``).
    """

    name: str = _DEFAULTS["name"]
    base_radius: float = number(_DEFAULTS["base_radius"], gt=0.0, le=10.0, unit="m")
    platform_radius: float = number(_DEFAULTS["platform_radius"], gt=0.0, le=10.0, unit="m")
    base_half_spacing_deg: float = number(_DEFAULTS["base_half_spacing_deg"], gt=0.0, lt=60.0, unit="deg")
    platform_half_spacing_deg: float = number(_DEFAULTS["platform_half_spacing_deg"], gt=0.0, lt=60.0, unit="deg")
    home_height: float = number(_DEFAULTS["home_height"], gt=0.0, le=10.0, unit="m")
    workspace_translation: tuple[float, float, float] = vector(
        _DEFAULTS["workspace_translation"], length=3, ge=0.0, le=1.0, unit="m", frozen=True
    )
    workspace_rotation_deg: tuple[float, float, float] = vector(
        _DEFAULTS["workspace_rotation_deg"], length=3, ge=0.0, le=45.0, unit="deg", frozen=True
    )
    stroke_min: float | None = number(None, gt=0.0, le=100.0, unit="m", optional=True)
    stroke_max: float | None = number(None, gt=0.0, le=100.0, unit="m", optional=True)
    gravity: float = number(_DEFAULTS["gravity"], gt=0.0, le=100.0, unit="m/s^2")
    platform_mass: float = number(_DEFAULTS["platform_mass"], gt=0.0, le=1e6, unit="kg")
    platform_barycenter: tuple[float, float, float] = vector(
        _DEFAULTS["platform_barycenter"], length=3, ge=-10.0, le=10.0, unit="m", frozen=True
    )
    fixtures_mass: float = number(_DEFAULTS["fixtures_mass"], ge=0.0, le=1e6, unit="kg")
    fixtures_barycenter: tuple[float, float, float] = vector(
        _DEFAULTS["fixtures_barycenter"], length=3, ge=-10.0, le=10.0, unit="m", frozen=True
    )
    cylinder_mass: float = number(_DEFAULTS["cylinder_mass"], gt=0.0, le=1e4, unit="kg")
    cylinder_barycenter_from_base: float = number(_DEFAULTS["cylinder_barycenter_from_base"], ge=0.0, le=10.0, unit="m")
    rod_mass: float = number(_DEFAULTS["rod_mass"], gt=0.0, le=1e4, unit="kg")
    rod_barycenter_from_platform: float = number(_DEFAULTS["rod_barycenter_from_platform"], ge=0.0, le=10.0, unit="m")
    multibody: str | None = field(default=None)

    def __post_init__(self):
        validate_design(self)


def validate_design(design: PlatformDesign) -> None:
    """Check every design parameter; raises SpftInputError naming the parameter and its accepted range."""
    if not isinstance(design.name, str) or not _NAME.match(design.name):
        raise SpftInputError(
            f"expected a name of letters, digits, '_', '.' or '-' (not starting with '.' or '-'), got {design.name!r}",
            field="name",
        )
    # Each parameter against the range its field declares (spft_drake.schema), then the rules between them.
    raise_first_problem(design)
    if design.workspace_translation[2] >= design.home_height:
        raise SpftInputError(
            f"the z half-width {design.workspace_translation[2]:g} m would bring P down to the base"
            f" (home height {design.home_height:g} m); accepted: below the home height",
            field="workspace_translation",
        )
    if (design.stroke_min is None) != (design.stroke_max is None):
        raise SpftInputError("give both stroke limits or neither (then they are derived)", field="stroke")
    if design.stroke_min is not None:
        if not design.stroke_max > design.stroke_min:
            raise SpftInputError(
                f"{design.stroke_max!r} m is not above stroke_min; accepted: above {design.stroke_min!r} m",
                field="stroke_max",
            )
        home = home_leg_lengths(design)
        if home.min() < design.stroke_min or home.max() > design.stroke_max:
            raise SpftInputError(
                f"the home pose needs limb lengths {home.min():.4f}-{home.max():.4f} m, outside the stroke"
                f" [{design.stroke_min:g}, {design.stroke_max:g}] m; accepted: a stroke containing them",
                field="stroke",
            )
    if design.multibody is not None and (not isinstance(design.multibody, str) or not design.multibody.strip()):
        raise SpftInputError(
            f"expected a file name (relative to the platform file), got {design.multibody!r}", field="multibody"
        )


def _ring(radius: float, angles_deg) -> np.ndarray:
    a = np.radians(np.asarray(angles_deg, dtype=float))
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(a.size)])


def joint_angles_deg(design: PlatformDesign) -> tuple[np.ndarray, np.ndarray]:
    """Angles (deg, about z from x) of the platform joints A_i and base joints B_i, leg order."""
    sb, sp = design.base_half_spacing_deg, design.platform_half_spacing_deg
    base, plat = [], []
    for k in range(3):
        c = 120.0 * k
        base += [c - sb, c + sb]
        plat += [c - (60.0 - sp), c + (60.0 - sp)]
    return np.array(plat), np.array(base)


def joint_centres(design: PlatformDesign) -> tuple[np.ndarray, np.ndarray]:
    """(A, B): platform joint centres in P and base joint centres in B, each (6, 3), m."""
    a_deg, b_deg = joint_angles_deg(design)
    return _ring(design.platform_radius, a_deg), _ring(design.base_radius, b_deg)


def home_leg_lengths(design: PlatformDesign) -> np.ndarray:
    """Limb lengths at the home pose (6,), m."""
    A, B = joint_centres(design)
    return np.linalg.norm(A + [0.0, 0.0, design.home_height] - B, axis=1)


def _geometry(design: PlatformDesign, stroke: StrokeLimits) -> PlatformGeometry:
    A, B = joint_centres(design)
    return PlatformGeometry(
        name=design.name,
        A=A,
        B=B,
        nominal_height=float(design.home_height),
        workspace=Workspace(
            translation=np.array(design.workspace_translation, dtype=float),
            rotation=np.radians(np.array(design.workspace_rotation_deg, dtype=float)),
        ),
        stroke=stroke,
        gravity=float(design.gravity),
        platform=RigidBodyMass(float(design.platform_mass), np.array(design.platform_barycenter, dtype=float)),
        fixtures=RigidBodyMass(float(design.fixtures_mass), np.array(design.fixtures_barycenter, dtype=float)),
        legs=LegMasses(
            cylinder_mass=float(design.cylinder_mass),
            cylinder_barycenter_from_base=float(design.cylinder_barycenter_from_base),
            rod_mass=float(design.rod_mass),
            rod_barycenter_from_platform=float(design.rod_barycenter_from_platform),
        ),
        # Relative to the platform file once written; load_platform resolves it.
        multibody=str(MODELS_DIR / "multibody.yaml") if design.multibody is None else design.multibody,
    )


def workspace_limb_range(design: PlatformDesign) -> tuple[float, float]:
    """Shortest and longest limb length (m) over the check's workspace poses."""
    g = _geometry(design, StrokeLimits(0.0, math.inf))
    lengths = inverse_kinematics(g, workspace_poses(g, STROKE_SAMPLES, STROKE_SEED))
    return float(lengths.min()), float(lengths.max())


def stroke_limits(design: PlatformDesign) -> tuple[StrokeLimits, str]:
    """The stroke (given, or derived from the workspace) and a sentence saying where it came from."""
    if design.stroke_min is not None:
        return StrokeLimits(float(design.stroke_min), float(design.stroke_max)), "given as a design parameter"
    lo, hi = workspace_limb_range(design)
    margin = STROKE_MARGIN_FRACTION * (hi - lo)
    step = STROKE_ROUNDING
    smin = math.floor(round((lo - margin) / step, 6)) * step
    smax = math.ceil(round((hi + margin) / step, 6)) * step
    smin, smax = round(smin, 9), round(smax, 9)
    if smin <= 0.0:
        raise SpftInputError(
            f"the workspace needs limb lengths down to {lo:.4f} m: no positive stroke minimum with a"
            f" {100 * STROKE_MARGIN_FRACTION:g} % margin; accepted: a smaller workspace or a greater home height",
            field="workspace_translation",
        )
    why = (
        f"derived: the workspace needs {lo:.4f}-{hi:.4f} m, widened by {100 * STROKE_MARGIN_FRACTION:g} % of"
        f" that range on each side, rounded outwards to {step * 1e3:g} mm"
    )
    return StrokeLimits(smin, smax), why


def design_geometry(design: PlatformDesign) -> PlatformGeometry:
    """The PlatformGeometry the design describes: what ``load_platform`` reads back from ``platform_yaml``,
    except ``multibody`` (kept as given, relative to where the file will be) and ``source`` (empty)."""
    return _geometry(design, stroke_limits(design)[0])


def _num(v) -> str:
    """A float as YAML reads it back as a float (PyYAML needs a '.' in the mantissa)."""
    s = repr(float(v))
    if s == "-0.0":
        s = "0.0"
    mantissa, e, exponent = s.partition("e")
    if e and "." not in mantissa:
        s = f"{mantissa}.0e{exponent}"
    return s


def _vec(v) -> str:
    return "[" + ", ".join(_num(x) for x in v) + "]"


def _joint(v) -> str:
    return "[" + ", ".join("0.0" if abs(x) < 5e-13 else f"{x:.12f}" for x in v) + "]"


def command_line(design: PlatformDesign) -> str:
    """The ``spft platform new`` options that reproduce this design (its non-default parameters)."""
    default = PlatformDesign()
    parts = []
    for f in fields(design):
        value, ref = getattr(design, f.name), getattr(default, f.name)
        if f.name in ("stroke_min", "stroke_max"):
            continue
        if value == ref or (isinstance(value, (tuple, list)) and tuple(map(float, value)) == tuple(map(float, ref))):
            continue
        option = _OPTIONS[f.name]
        if isinstance(value, (tuple, list)):
            parts.append(f"{option} " + " ".join(f"{float(x):g}" for x in value))
        elif isinstance(value, str):
            parts.append(f"{option} {shlex.quote(value)}")
        else:
            parts.append(f"{option} {float(value):g}")
    if design.stroke_min is not None:
        parts.append(f"--stroke {design.stroke_min:g} {design.stroke_max:g}")
    return " ".join(["spft platform new -o FILE", *parts])


#: Design parameter -> ``spft platform new`` option.
_OPTIONS = {
    "name": "--name",
    "base_radius": "--base-radius",
    "platform_radius": "--platform-radius",
    "base_half_spacing_deg": "--base-half-spacing",
    "platform_half_spacing_deg": "--platform-half-spacing",
    "home_height": "--home-height",
    "workspace_translation": "--workspace-translation",
    "workspace_rotation_deg": "--workspace-rotation",
    "stroke_min": "--stroke",
    "stroke_max": "--stroke",
    "stroke": "--stroke",
    "gravity": "--gravity",
    "platform_mass": "--platform-mass",
    "platform_barycenter": "--platform-barycenter",
    "fixtures_mass": "--fixtures-mass",
    "fixtures_barycenter": "--fixtures-barycenter",
    "cylinder_mass": "--cylinder-mass",
    "cylinder_barycenter_from_base": "--cylinder-barycenter",
    "rod_mass": "--rod-mass",
    "rod_barycenter_from_platform": "--rod-barycenter",
    "multibody": "--multibody",
}


def option_for(parameter: str) -> str:
    """The ``spft platform new`` option that sets a design parameter (the parameter itself when none)."""
    return _OPTIONS.get(parameter, parameter)


def platform_yaml(design: PlatformDesign) -> str:
    """The design as a commented platform file, in the format of ``models/reference_platform.yaml``."""
    validate_design(design)
    stroke, stroke_why = stroke_limits(design)
    lines = [
        *_header_lines(design, stroke_why),
        *_joint_lines(design),
        *_motion_lines(design, stroke, stroke_why),
        *_mass_lines(design),
    ]
    if design.multibody is not None:
        lines += [
            "",
            "# Multibody data (leg shapes and actuators, disc sizes, payloads), relative",
            "# to this file (spft_drake.multibody.model_data).",
            f"multibody: {_yaml_string(design.multibody)}",
        ]
    return "\n".join(lines) + "\n"


def _header_lines(d: PlatformDesign, stroke_why: str) -> list[str]:
    """The file's opening comment (how to regenerate it, the format, the frames, the design parameters) and name."""
    a_deg, b_deg = joint_angles_deg(d)
    sb, sp = d.base_half_spacing_deg, d.platform_half_spacing_deg
    design_text = (
        f"base_radius {d.base_radius:g} m and base_half_spacing_deg {sb:g}: base joints in pairs centred at"
        f" 0/120/240 deg, each joint at its pair's centre -+{sb:g} deg. platform_radius {d.platform_radius:g} m and"
        f" platform_half_spacing_deg {sp:g}: platform joints in pairs centred at 60/180/300 deg, -+{sp:g} deg."
        " Leg i joins base joint i to platform joint i; each base pair splits to the two neighbouring platform"
        f" pairs (leg 1 from the base joint at {b_deg[0]:g} deg to the platform joint at {a_deg[0]:g} deg, leg 2"
        f" from {b_deg[1]:g} deg to {a_deg[1]:g} deg). home_height {d.home_height:g} m; workspace"
        f" +-{_vec(d.workspace_translation)} m and +-{_vec(d.workspace_rotation_deg)} deg about the home pose;"
        f" stroke {stroke_why}."
    )
    return [
        f"# {d.name}: a Stewart platform generated by `spft platform new`",
        "# (spft_drake.core.platform_design) from the design parameters below. Edit",
        "# them and regenerate rather than editing the numbers by hand:",
        *_command_comment(d),
        "# The format is that of models/reference_platform.yaml (read by",
        "# spft_drake.core.geometry.load_platform). SI units unless a key says",
        "# otherwise (`_deg`). Check it with `spft platform check FILE`.",
        "#",
        "# Frames (docs/method.md, section Frames and pose): base frame B at the centre of the base's top",
        "# surface, z up; platform frame P at the centre of the moving platform's",
        "# bottom surface. The pose q = [x, y, z, alpha, beta, gamma] is that of P in",
        "# B, R = Rz(alpha) Ry(beta) Rx(gamma); home = [0, 0, nominal_height, 0, 0, 0].",
        "#",
        "# Design parameters:",
        *_comment(design_text, "#   "),
        f"name: {d.name}",
    ]


def _joint_lines(d: PlatformDesign) -> list[str]:
    """The platform and base joint centres, each with a comment giving their angles and circle."""
    A, B = joint_centres(d)
    a_deg, b_deg = joint_angles_deg(d)

    def angles(v):
        return ", ".join(f"{(x + 180.0) % 360.0 - 180.0:g}" for x in v)

    return [
        "",
        f"# A_i: centre of platform joint i, in P (m); at {angles(a_deg)} deg on",
        f"# a {d.platform_radius:g} m radius.",
        "platform_joints:",
        *(f"  - {_joint(row)}" for row in A),
        "",
        f"# B_i: centre of base joint i, in B (m); at {angles(b_deg)} deg on",
        f"# a {d.base_radius:g} m radius.",
        "base_joints:",
        *(f"  - {_joint(row)}" for row in B),
    ]


def _motion_lines(d: PlatformDesign, stroke: StrokeLimits, stroke_why: str) -> list[str]:
    """The home height, the workspace and the stroke."""
    return [
        "",
        "# Height of P above B at the home pose (m); home = [0, 0, nominal_height, 0, 0, 0].",
        f"# Limb lengths there: {_length_range(home_leg_lengths(d))}.",
        f"nominal_height: {_num(d.home_height)}",
        "",
        "# Workspace about the home pose: half-widths in x, y, z (m) and in alpha,",
        "# beta, gamma (deg).",
        "workspace:",
        f"  translation: {_vec(d.workspace_translation)}",
        f"  rotation_deg: {_vec(d.workspace_rotation_deg)}",
        "",
        *_comment(f"Limb length limits (m), joint centre to joint centre; the stroke is {stroke_why}.", "# "),
        "stroke:",
        f"  min_length: {_num(stroke.min_length)}",
        f"  max_length: {_num(stroke.max_length)}",
    ]


def _mass_lines(d: PlatformDesign) -> list[str]:
    """The masses and barycentres (platform, fixtures, legs) and the limbs' ratings."""
    return [
        "",
        "# Masses (kg) and barycentres (m, in P), quoted at this g (m/s^2).",
        f"gravity: {_num(d.gravity)}",
        "platform:",
        f"  mass: {_num(d.platform_mass)}",
        f"  barycenter: {_vec(d.platform_barycenter)}",
        "fixtures:",
        f"  mass: {_num(d.fixtures_mass)}",
        f"  barycenter: {_vec(d.fixtures_barycenter)}",
        "# Each leg: a lower cylinder on the base joint and a piston rod on the",
        "# platform joint, barycentres as distances along the leg (m); the estimator",
        "# is not told these masses.",
        "legs:",
        f"  cylinder_mass: {_num(d.cylinder_mass)}",
        f"  cylinder_barycenter_from_base: {_num(d.cylinder_barycenter_from_base)}",
        f"  rod_mass: {_num(d.rod_mass)}",
        f"  rod_barycenter_from_platform: {_num(d.rod_barycenter_from_platform)}",
        "",
        "# What each limb's hardware is rated for (N): the load cells read at most",
        "# +-load_cell_range, limb_force is a limb's rated axial force. The fault",
        "# monitor's limits start here: put your machine's figures in.",
        "ratings:",
        f"  load_cell_range: {_num(LimbRatings().load_cell_range)}",
        f"  limb_force: {_num(LimbRatings().limb_force)}",
    ]


def _yaml_string(text: str) -> str:
    """A string as a YAML scalar: bare when plain, else double-quoted (JSON escapes are valid YAML)."""
    if re.fullmatch(r"[A-Za-z0-9_./][A-Za-z0-9_./ -]*[A-Za-z0-9_./]|[A-Za-z0-9_./]", text) and not re.fullmatch(
        r"(?i)(y|n|yes|no|true|false|on|off|null|~|[-+0-9.][-+0-9.e_:]*)", text
    ):
        return text
    return json.dumps(text)


def _comment(text: str, prefix: str, width: int = 80) -> list[str]:
    """A paragraph as YAML comment lines."""
    return textwrap.wrap(text, width=width, initial_indent=prefix, subsequent_indent=prefix, break_on_hyphens=False)


def _command_comment(design: PlatformDesign, width: int = 80) -> list[str]:
    """The regenerating command line as comment lines, continued with backslashes."""
    words = command_line(design).split(" ")
    # Keep each option with its values.
    groups, current = [], []
    for w in words:
        if w.startswith("--") and current:
            groups.append(" ".join(current))
            current = []
        current.append(w)
    groups.append(" ".join(current))
    lines, line = [], "#   "
    for g in groups:
        if line.strip("# ") and len(line) + 1 + len(g) + 2 > width:
            lines.append(line + " \\")
            line = "#     "
        line += ("" if line.endswith("  ") else " ") + g
    lines.append(line)
    return lines


def _length_range(lengths) -> str:
    lo, hi = f"{min(lengths):.4f}", f"{max(lengths):.4f}"
    return f"{lo} m (all six legs)" if lo == hi else f"{lo}-{hi} m"
