"""The platform's geometry and masses, read from a model file in ``models/``.

Everything numeric about the machine comes from that file (one source of
truth); this module only validates it and turns it into typed dataclasses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from spft_drake import MODELS_DIR
from spft_drake.datafiles import find_data_file
from spft_drake.errors import SpftInputError

#: The reference platform shipped with the project.
REFERENCE_PLATFORM = MODELS_DIR / "reference_platform.yaml"


@dataclass(frozen=True)
class Workspace:
    """Box of allowed poses about the home pose.

    Attributes:
        translation: Half-widths in x, y, z (m).
        rotation: Half-widths in alpha, beta, gamma (rad).
    """

    translation: np.ndarray
    rotation: np.ndarray

    @property
    def half_widths(self) -> np.ndarray:
        """The six half-widths [m, m, m, rad, rad, rad]."""
        return np.concatenate([self.translation, self.rotation])


@dataclass(frozen=True)
class StrokeLimits:
    """Limb length limits, joint centre to joint centre (m)."""

    min_length: float
    max_length: float


@dataclass(frozen=True)
class RigidBodyMass:
    """Mass (kg) and barycenter (m, in P) of a body carried by the platform."""

    mass: float
    barycenter: np.ndarray


@dataclass(frozen=True)
class LegMasses:
    """Leg masses (kg) and where along the leg their barycenters sit (m)."""

    cylinder_mass: float
    cylinder_barycenter_from_base: float
    rod_mass: float
    rod_barycenter_from_platform: float


@dataclass(frozen=True)
class LimbRatings:
    """What each limb's hardware is rated for (the fault monitor's limits start here).

    Attributes:
        load_cell_range: A load cell reads at most +-this, N; beyond it the
            reading clips (saturates).
        limb_force: Rated axial force of a limb, N (tension or compression).
    """

    load_cell_range: float = 2.0e4
    limb_force: float = 5.0e3


@dataclass(frozen=True)
class PlatformGeometry:
    """A Stewart platform as data.

    Attributes:
        name: Model name.
        A: Platform joint centres A_i in P, shape (6, 3), m.
        B: Base joint centres B_i in B, shape (6, 3), m.
        nominal_height: z of P in B at the home pose, m.
        workspace: Allowed poses about the home pose.
        stroke: Limb length limits.
        gravity: Gravitational acceleration the masses are quoted at, m/s^2.
        platform: The moving platform alone.
        fixtures: Assembly fixtures, mounted on the platform.
        legs: Leg masses (the estimator is not told them).
        ratings: Load-cell range and limb force rating (the file's optional
            ``ratings`` section; ``LimbRatings`` defaults without it).
        encoder_offsets: Zero offset of each limb's encoder, m: its reading
            minus the joint-centre distance (the file's optional
            ``encoder_offsets``, zero without it; a kinematic calibration,
            ``spft calibrate-kinematics``, writes it).
        multibody: The multibody data file (shapes, actuators, payloads) of
            this machine, absolute; the file's optional ``multibody`` key,
            relative to the platform file, or ``models/multibody.yaml``.
        source: File the geometry came from.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    nominal_height: float
    workspace: Workspace
    stroke: StrokeLimits
    gravity: float
    platform: RigidBodyMass
    fixtures: RigidBodyMass
    legs: LegMasses
    ratings: LimbRatings = LimbRatings()
    encoder_offsets: np.ndarray = field(default_factory=lambda: np.zeros(6))
    multibody: str = str(MODELS_DIR / "multibody.yaml")
    source: str = field(default="", compare=False)

    @property
    def home_pose(self) -> np.ndarray:
        """The paper's pose {0, 0, 0, 0, 0, 0}: [0, 0, h, 0, 0, 0]."""
        return np.array([0.0, 0.0, self.nominal_height, 0.0, 0.0, 0.0])

    @property
    def has_encoder_offsets(self) -> bool:
        """Whether any encoder reads other than the joint-centre distance."""
        return bool(np.any(self.encoder_offsets != 0.0))

    def lengths_from_readings(self, readings) -> np.ndarray:
        """Joint-centre distances (m) from encoder readings: ``readings - encoder_offsets``."""
        readings = np.asarray(readings, dtype=float)
        return readings - self.encoder_offsets if self.has_encoder_offsets else readings

    def readings_from_lengths(self, lengths) -> np.ndarray:
        """What the encoders read (m) at these joint-centre distances: ``lengths + encoder_offsets``."""
        lengths = np.asarray(lengths, dtype=float)
        return lengths + self.encoder_offsets if self.has_encoder_offsets else lengths

    def pose_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the workspace box, as absolute poses."""
        half = self.workspace.half_widths
        return self.home_pose - half, self.home_pose + half

    def in_workspace(self, q, *, tolerance: float = 1e-12) -> np.ndarray:
        """Whether each pose (shape (6,) or (n, 6)) lies in the workspace box."""
        lo, hi = self.pose_bounds()
        q = np.asarray(q, dtype=float)
        return np.all((q >= lo - tolerance) & (q <= hi + tolerance), axis=-1)

    def sample_workspace(self, n: int, rng: np.random.Generator, *, fraction: float = 1.0) -> np.ndarray:
        """Uniform poses in the workspace box (or a centred fraction of it)."""
        half = fraction * self.workspace.half_widths
        return self.home_pose + rng.uniform(-half, half, size=(n, 6))

    def to_dict(self) -> dict:
        """A JSON-ready summary (SI units)."""
        lo, hi = self.pose_bounds()
        return {
            "name": self.name,
            "source": self.source,
            "platform_joints_A_P": self.A.tolist(),
            "base_joints_B_B": self.B.tolist(),
            "nominal_height": self.nominal_height,
            "home_pose": self.home_pose.tolist(),
            "pose_order": ["x", "y", "z", "alpha", "beta", "gamma"],
            "workspace": {
                "translation_half_width": self.workspace.translation.tolist(),
                "rotation_half_width": self.workspace.rotation.tolist(),
                "pose_min": lo.tolist(),
                "pose_max": hi.tolist(),
            },
            "stroke": {"min_length": self.stroke.min_length, "max_length": self.stroke.max_length},
            "gravity": self.gravity,
            "multibody": self.multibody,
            "masses": {
                "platform": {"mass": self.platform.mass, "barycenter": self.platform.barycenter.tolist()},
                "fixtures": {"mass": self.fixtures.mass, "barycenter": self.fixtures.barycenter.tolist()},
                "legs": {
                    "cylinder_mass": self.legs.cylinder_mass,
                    "cylinder_barycenter_from_base": self.legs.cylinder_barycenter_from_base,
                    "rod_mass": self.legs.rod_mass,
                    "rod_barycenter_from_platform": self.legs.rod_barycenter_from_platform,
                },
            },
            "encoder_offsets": self.encoder_offsets.tolist(),
            "ratings": {"load_cell_range": self.ratings.load_cell_range, "limb_force": self.ratings.limb_force},
            "units": "SI (m, rad, kg, m/s^2)",
        }


class _Reader:
    """Typed access to a parsed YAML mapping, with errors naming file and field."""

    def __init__(self, data, path):
        self.path = path
        if not isinstance(data, dict):
            raise SpftInputError("expected a mapping of fields at the top level", path=path)
        self.data = data

    def get(self, dotted: str):
        node = self.data
        for part in dotted.split("."):
            if not isinstance(node, dict) or part not in node:
                raise SpftInputError("missing", path=self.path, field=dotted)
            node = node[part]
        return node

    def number(self, dotted: str, *, lo: float = -math.inf, hi: float = math.inf, open_lo: bool = False) -> float:
        value = self.get(dotted)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SpftInputError(f"expected a finite number, got {value!r}", path=self.path, field=dotted)
        below = value <= lo if open_lo else value < lo
        if below or value > hi:
            bracket = "(" if open_lo else "["
            raise SpftInputError(
                f"{value!r} is outside the accepted range {bracket}{lo}, {hi}]", path=self.path, field=dotted
            )
        return float(value)

    def array(self, dotted: str, shape: tuple[int, ...]) -> np.ndarray:
        value = self.get(dotted)
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise SpftInputError(f"expected numbers in shape {shape}, got {value!r}", path=self.path, field=dotted)
        if arr.shape != shape:
            raise SpftInputError(f"expected shape {shape}, got shape {arr.shape}", path=self.path, field=dotted)
        if not np.all(np.isfinite(arr)):
            raise SpftInputError("contains a non-finite value", path=self.path, field=dotted)
        return arr


def read_yaml(path: Path):
    """Parse a YAML file, turning I/O and syntax errors into SpftInputError."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise SpftInputError(f"cannot read file: {e.strerror}", path=path)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise SpftInputError(f"not valid YAML{where}: {getattr(e, 'problem', e)}", path=path)


def load_platform(path: Path | str = REFERENCE_PLATFORM) -> PlatformGeometry:
    """Load and validate a platform model file.

    Args:
        path: A YAML file laid out like ``models/reference_platform.yaml``.

    Returns:
        The platform geometry.

    Raises:
        SpftInputError: naming the file and field when anything is missing,
            malformed or out of range.
    """
    path = Path(path)
    r = _Reader(read_yaml(path), path)
    name = r.get("name")
    if not isinstance(name, str) or not name:
        raise SpftInputError("expected a non-empty string", path=path, field="name")
    A = r.array("platform_joints", (6, 3))
    B = r.array("base_joints", (6, 3))
    h = r.number("nominal_height", lo=0.0, hi=10.0, open_lo=True)
    translation = r.array("workspace.translation", (3,))
    rotation_deg = r.array("workspace.rotation_deg", (3,))
    if np.any(translation < 0) or np.any(translation > 1.0):
        raise SpftInputError("half-widths must be in [0, 1] m", path=path, field="workspace.translation")
    if np.any(rotation_deg < 0) or np.any(rotation_deg > 45.0):
        raise SpftInputError("half-widths must be in [0, 45] deg", path=path, field="workspace.rotation_deg")
    lmin = r.number("stroke.min_length", lo=0.0, hi=100.0, open_lo=True)
    lmax = r.number("stroke.max_length", lo=lmin, hi=100.0, open_lo=True)
    legs = LegMasses(
        cylinder_mass=r.number("legs.cylinder_mass", lo=0.0, hi=1e4),
        cylinder_barycenter_from_base=r.number("legs.cylinder_barycenter_from_base", lo=0.0, hi=100.0),
        rod_mass=r.number("legs.rod_mass", lo=0.0, hi=1e4),
        rod_barycenter_from_platform=r.number("legs.rod_barycenter_from_platform", lo=0.0, hi=100.0),
    )
    geometry = PlatformGeometry(
        name=name,
        A=A,
        B=B,
        nominal_height=h,
        workspace=Workspace(translation=translation, rotation=np.radians(rotation_deg)),
        stroke=StrokeLimits(min_length=lmin, max_length=lmax),
        gravity=r.number("gravity", lo=0.0, hi=100.0, open_lo=True),
        platform=RigidBodyMass(
            r.number("platform.mass", lo=0.0, hi=1e6, open_lo=True), r.array("platform.barycenter", (3,))
        ),
        fixtures=RigidBodyMass(r.number("fixtures.mass", lo=0.0, hi=1e6), r.array("fixtures.barycenter", (3,))),
        legs=legs,
        ratings=_ratings(r),
        encoder_offsets=_encoder_offsets(r),
        multibody=_multibody_file(r, path),
        source=str(path),
    )
    _check_home_pose(geometry, path)
    return geometry


def _ratings(r: _Reader) -> LimbRatings:
    """The optional ``ratings`` section (``LimbRatings`` defaults for what it leaves out)."""
    section = r.data.get("ratings")
    if section is None:
        return LimbRatings()
    if not isinstance(section, dict):
        raise SpftInputError("expected a mapping (load_cell_range, limb_force)", path=r.path, field="ratings")
    values = {}
    for name in ("load_cell_range", "limb_force"):
        if name in section:
            values[name] = r.number(f"ratings.{name}", lo=0.0, hi=1e7, open_lo=True)
    return LimbRatings(**values)


#: Largest encoder zero offset a platform file may state, m.
MAX_ENCODER_OFFSET = 0.01


def _encoder_offsets(r: _Reader) -> np.ndarray:
    """The optional ``encoder_offsets`` (six, m; zero without it)."""
    if "encoder_offsets" not in r.data:
        return np.zeros(6)
    offsets = r.array("encoder_offsets", (6,))
    bad = np.flatnonzero(np.abs(offsets) > MAX_ENCODER_OFFSET)
    if bad.size:
        raise SpftInputError(
            f"{offsets[bad[0]]!r} (leg {bad[0] + 1}) is outside the accepted range"
            f" [-{MAX_ENCODER_OFFSET}, {MAX_ENCODER_OFFSET}] m",
            path=r.path,
            field="encoder_offsets",
        )
    return offsets


def _multibody_file(r: _Reader, path: Path) -> str:
    """The optional ``multibody`` key: a file beside the platform file, else a shipped one (default
    ``models/multibody.yaml``)."""
    if "multibody" not in r.data:
        return str(MODELS_DIR / "multibody.yaml")
    name = r.data["multibody"]
    if not isinstance(name, str) or not name:
        raise SpftInputError("expected a file name (relative to this file)", path=path, field="multibody")
    # The shipped ones: those of the reference platform and of the examples (a copied-out example finds its own).
    shipped = (MODELS_DIR, MODELS_DIR / "examples")
    return str(find_data_file(name, [path.resolve().parent], shipped, what="file", path=path, field="multibody"))


def _check_home_pose(geometry: PlatformGeometry, path: Path) -> None:
    """The home pose must be reachable, or nothing downstream makes sense."""
    L = geometry.A + geometry.home_pose[:3] - geometry.B
    lengths = np.linalg.norm(L, axis=1)
    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    bad = np.flatnonzero((lengths < lo) | (lengths > hi))
    if bad.size:
        i = int(bad[0])
        raise SpftInputError(
            f"leg {i + 1} is {lengths[i]:.4f} m long at the home pose, outside [{lo}, {hi}] m",
            path=path,
            field="stroke",
        )
