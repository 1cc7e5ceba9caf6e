"""The machine a run is about, resolved once from its station scenario.

Data flows one way: scenario file -> ``Machine`` -> diagram. The machine
holds what every builder needs about the platform in use: the geometry the
estimator is told (the platform file), the geometry the simulated plant has
(as built), the multibody data (shapes, actuators, payloads) named by the
platform file, the sensor figures as built, and the moving rigid system's
mass, barycentre and inertia. The simulated plant is generated from these
(``sdf_texts``), never from a committed file, so a user's platform file
drives the plant, the estimator and every run alike.

``resolve_machine`` checks what depends on the platform (payload names, poses
in its workspace and stroke) and raises ``SpftInputError`` naming the file and
field. It resolves anew each time it is called (a run resolves once, in
``alignment.resolved_run``); only the files it reads are parsed once each
(``schema.load_cached``, by the files' times and sizes).

``load_scenario`` reads a station scenario file (and YAML overrides) and
``validate`` checks it, field ranges first and then ``resolve_machine``: a
scenario that loads has a machine.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import MODELS_DIR
from spft_drake.core.geometry import PlatformGeometry, load_platform
from spft_drake.core.kinematic_calibration import draw_as_built
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.datafiles import beside, find_data_file
from spft_drake.errors import SpftInputError
from spft_drake.multibody import sdf_model
from spft_drake.multibody.model_data import MultibodyData, PayloadData, load_multibody_data
from spft_drake.schema import load_cached, load_typed_file, one_line, raise_first_problem
from spft_drake.stations.limb_sensors import LimbSensorConfig
from spft_drake.stations.scenario import DEFAULT_SCENARIO, StationScenario


@dataclass(frozen=True)
class RigidPart:
    """One body of the moving rigid system: mass (kg), barycentre (m, in P), inertia about it (kg m^2, in P)."""

    name: str
    mass: float
    barycenter: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class Machine:
    """Everything about the platform in use, for one run.

    Attributes:
        nominal: The platform file's geometry at the scenario's gravity: what
            the estimator and the controller are told.
        as_built: The simulated plant's geometry: the drawing it was built
            to (``as_built.platform``, by default the platform file) plus the
            seeded joint-centre, encoder-offset and leg-mass draws of
            ``as_built``.
        multibody: Shapes, actuators and payloads (the platform file's
            ``multibody`` file).
        sensors: The sensor figures with the seeded as-built offset and gain draws.
        parts: Platform, fixtures (when mounted) and payloads, in that order.
        initial_pose: Where the station starts (home plus ``initial_pose_offset``).
        mating: The mating fixture mounted (``spft_drake.multibody.mating.MatingFixture``), or None.
    """

    nominal: PlatformGeometry
    as_built: PlatformGeometry
    multibody: MultibodyData
    sensors: LimbSensorConfig
    parts: tuple[RigidPart, ...]
    initial_pose: np.ndarray
    mating: object = None

    @property
    def mass(self) -> float:
        """Mass of the moving rigid system (platform + fixtures + payloads), kg."""
        return float(sum(p.mass for p in self.parts))

    @property
    def barycenter(self) -> np.ndarray:
        """Barycentre of the moving rigid system, m, in P."""
        return sum(p.mass * p.barycenter for p in self.parts) / self.mass

    @property
    def weight(self) -> float:
        """Weight of the moving rigid system at the model's gravity, N."""
        return self.mass * self.nominal.gravity

    @property
    def home_pose(self) -> np.ndarray:
        return self.nominal.home_pose

    @property
    def rotational_inertia(self) -> np.ndarray:
        """Inertia of the moving rigid system about its barycentre, in P (3x3, kg m^2), from the shapes."""
        c = self.barycenter
        total = np.zeros((3, 3))
        for p in self.parts:
            d = p.barycenter - c
            total += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
        return total

    @property
    def leg_own_inertia(self) -> float:
        """Cylinder + rod inertia about their own barycentres, perpendicular to the leg (solid cylinders), kg m^2."""
        leg, lm = self.multibody.leg, self.nominal.legs
        cylinder = lm.cylinder_mass * (3 * leg.cylinder_radius**2 + leg.cylinder_length**2) / 12.0
        rod = lm.rod_mass * (3 * leg.rod_radius**2 + leg.rod_length**2) / 12.0
        return float(cylinder + rod)

    def sdf_texts(self) -> tuple[str, tuple[str, ...]]:
        """SDFormat of the as-built platform and of each attachment (fixtures, payloads), made from the data."""
        attachments = []
        for part in self.parts[1:]:
            if part.name == "fixtures":
                attachments.append(sdf_model.fixtures_sdf(self.as_built, self.multibody))
            else:
                attachments.append(sdf_model.payload_sdf(part.name, self.multibody.payloads[part.name]))
        return sdf_model.platform_sdf(self.as_built, self.multibody), tuple(attachments)


def localize_station(scenario: StationScenario, folders, *, path=None, prefix: str = "station.") -> StationScenario:
    """The scenario with its relative file names looked up in ``folders`` first, then in ``models/``.

    ``folders`` are those of the scenario file(s) the names come from (the
    file named first): a name found there becomes that file's absolute path,
    one found only among the shipped models stays as written
    (``datafiles.beside``).

    Raises:
        SpftInputError: naming ``path``, the field and the folders looked in, when a file is nowhere.
    """

    def find(name: str, field: str, what: str) -> str:
        return beside(name, folders, MODELS_DIR, what=what, path=path, field=prefix + field)

    as_built = dataclasses.replace(
        scenario.as_built, platform=find(scenario.as_built.platform, "as_built.platform", "platform file")
    )
    return dataclasses.replace(
        scenario,
        platform=find(scenario.platform, "platform", "platform file"),
        mating=find(scenario.mating, "mating", "mating fixture file"),
        as_built=as_built,
    )


def platform_path(scenario: StationScenario) -> Path:
    """The scenario's platform file (relative to ``models/`` or absolute; see ``localize_station``)."""
    path = Path(scenario.platform)
    return path if path.is_absolute() else MODELS_DIR / path


def drawing_path(scenario: StationScenario) -> Path:
    """The file the simulated machine was built to: ``as_built.platform``, or the platform file."""
    if not scenario.as_built.platform:
        return platform_path(scenario)
    path = Path(scenario.as_built.platform)
    return path if path.is_absolute() else MODELS_DIR / path


def resolve_machine(scenario: StationScenario, *, path=None, field_prefix: str = "station.") -> Machine:
    """The machine of a station scenario (see the module docstring).

    Args:
        scenario: The station scenario (its ranges already checked by ``schema.check_tree``).
        path: The scenario file, for error messages.
        field_prefix: Prefix of the station's fields in messages (``station.`` in an
            alignment or experiment scenario, empty for ``station.yaml`` itself).

    Raises:
        SpftInputError: naming the file and field (the platform file's, or the scenario's).
    """
    for field in ("platform", "as_built.platform"):
        name = scenario.platform if field == "platform" else scenario.as_built.platform or scenario.platform
        find_data_file(name, (), MODELS_DIR, what="platform file", path=path, field=field_prefix + field)
    try:
        return _resolve(scenario)
    except SpftInputError as e:
        if e.path is not None:  # the platform or multibody file's own error names that file
            raise
        raise SpftInputError(e.detail, path=path, field=field_prefix + (e.field or "platform"))


def _read(kind: str, path: Path, load):
    """``load(path)``, parsed once per version of the file (a deep copy each time)."""
    return load_cached((kind, path), lambda: load(path))


def _resolve(scenario: StationScenario) -> Machine:
    nominal = _nominal_geometry(scenario)
    data = _multibody(nominal)
    parts = [_platform_part(nominal, data)]
    if scenario.fixtures:
        parts.append(_fixtures_part(nominal, data))
    for name in scenario.payloads:
        if name not in data.payloads:
            raise SpftInputError(
                f"unknown payload {name!r}; accepted (in {nominal.multibody}): {', '.join(sorted(data.payloads))}",
                field="payloads",
            )
        parts.append(_payload_part(name, data.payloads[name]))
    initial = nominal.home_pose + np.asarray(scenario.initial_pose_offset, dtype=float)
    check_pose(nominal, initial, field="initial_pose_offset", offset=scenario.initial_pose_offset)
    return Machine(
        nominal=nominal,
        as_built=_as_built_geometry(scenario, nominal),
        multibody=data,
        sensors=_as_built_sensors(scenario),
        parts=tuple(parts),
        initial_pose=initial,
        mating=_mating(scenario),
    )


def _mating(scenario: StationScenario):
    """The scenario's mating fixture (``MatingFixture``), or None."""
    if not scenario.mating:
        return None
    from spft_drake.multibody.mating import load_mating_fixture

    path = find_data_file(scenario.mating, (), MODELS_DIR, what="mating fixture file", field="mating")
    return _read("mating", path, load_mating_fixture)


def check_pose(geometry: PlatformGeometry, q, *, field: str, offset, path=None) -> None:
    """Raise SpftInputError unless pose q is inside the workspace box and every leg within the stroke."""
    q = np.asarray(q, dtype=float)
    if not bool(geometry.in_workspace(q)):
        half = geometry.workspace.half_widths
        raise SpftInputError(
            f"{list(offset)} is outside the workspace of {geometry.name}: each entry must be within"
            f" +-{np.round(half, 6).tolist()} (m, m, m, rad, rad, rad)",
            path=path,
            field=field,
        )
    lengths = inverse_kinematics(geometry, q)
    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    bad = np.flatnonzero((lengths < lo) | (lengths > hi))
    if bad.size:
        i = int(bad[0])
        raise SpftInputError(
            f"{list(offset)} needs leg {i + 1} at {lengths[i]:.4f} m, outside the stroke [{lo}, {hi}] m of"
            f" {geometry.name}",
            path=path,
            field=field,
        )


def _nominal_geometry(scenario: StationScenario) -> PlatformGeometry:
    geometry = _read("platform", platform_path(scenario), load_platform)
    if scenario.gravity is None:
        return geometry
    return dataclasses.replace(geometry, gravity=float(scenario.gravity))


def _multibody(geometry: PlatformGeometry) -> MultibodyData:
    try:
        return _read("multibody", Path(geometry.multibody), load_multibody_data)
    except SpftInputError:
        raise
    except (ValueError, RuntimeError, OSError) as e:
        raise SpftInputError(" ".join(str(e).split()), path=geometry.source, field="multibody")


def _as_built_geometry(scenario: StationScenario, nominal: PlatformGeometry) -> PlatformGeometry:
    """The drawing plus the seeded draws (``draw_as_built``), at the platform file's everything else."""
    ab = scenario.as_built
    drawing = nominal
    if ab.platform:
        built_to = _read("platform", drawing_path(scenario), load_platform)
        drawing = dataclasses.replace(nominal, A=built_to.A, B=built_to.B, encoder_offsets=built_to.encoder_offsets)
    built = draw_as_built(drawing, ab.joint_centre_std, ab.encoder_offset_std, ab.seed)
    if ab.leg_mass_std > 0:
        cylinder, rod = 1.0 + np.random.default_rng([ab.seed, 3]).normal(0.0, ab.leg_mass_std, 2)
        legs = built.legs
        legs = dataclasses.replace(
            legs, cylinder_mass=legs.cylinder_mass * max(cylinder, 0.1), rod_mass=legs.rod_mass * max(rod, 0.1)
        )
        built = dataclasses.replace(built, legs=legs)
    return built


def _as_built_sensors(scenario: StationScenario) -> LimbSensorConfig:
    ab = scenario.as_built
    rng = np.random.default_rng([ab.seed, 1])
    offset = np.asarray(scenario.sensors.load_cell_offset) + rng.normal(0.0, 1.0, 6) * ab.load_cell_offset_std
    gain = np.asarray(scenario.sensors.load_cell_gain_error) + rng.normal(0.0, 1.0, 6) * ab.load_cell_gain_std
    return dataclasses.replace(scenario.sensors, load_cell_offset=offset.tolist(), load_cell_gain_error=gain.tolist())


def _box_inertia(mass: float, size) -> np.ndarray:
    return np.diag(sdf_model.box_inertia(mass, size))


def _platform_part(geometry: PlatformGeometry, data: MultibodyData) -> RigidPart:
    p = geometry.platform
    inertia = np.diag(sdf_model.cylinder_inertia(p.mass, data.platform.radius, data.platform.thickness))
    return RigidPart("platform", p.mass, np.asarray(p.barycenter, dtype=float), inertia)


def _fixtures_part(geometry: PlatformGeometry, data: MultibodyData) -> RigidPart:
    f = geometry.fixtures
    return RigidPart(
        "fixtures", f.mass, np.asarray(f.barycenter, dtype=float), _box_inertia(f.mass, data.fixtures.size)
    )


def _payload_part(name: str, payload: PayloadData) -> RigidPart:
    return RigidPart(
        name, payload.mass, np.asarray(payload.barycenter, dtype=float), _box_inertia(payload.mass, payload.size)
    )


# --------------------------------------------------------------------------- loading a scenario


def load_scenario(filename: Path | str | None = DEFAULT_SCENARIO, *, overrides: str | None = None) -> StationScenario:
    """Load a scenario file, then apply YAML ``overrides`` on top of it, and check it (``validate``).

    Args:
        filename: A scenario YAML file; None starts from the dataclass defaults.
        overrides: YAML text whose keys replace those of the file (nested
            keys merge), e.g. ``"sensors: {load_cell_noise_std: 0.0}"``.

    Raises:
        SpftInputError: naming the file (or the overrides) and the field.
    """
    scenario = StationScenario()
    if filename is not None:
        scenario = load_typed_file(StationScenario, filename, scenario, "station scenario")
    if overrides:
        try:
            scenario = yaml_load_typed(schema=StationScenario, data=overrides, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid station scenario: {one_line(e)}", path="<overrides>")
    where = f"{filename} with overrides" if overrides else filename
    folders = [] if filename is None else [Path(filename).resolve().parent]
    scenario = localize_station(scenario, folders, path=where, prefix="")
    validate(scenario, path=where, prefix="")
    return scenario


def validate(scenario: StationScenario, *, path=None, prefix: str = "station.") -> Machine:
    """Every field against its range, then what depends on the platform (``resolve_machine``); the machine.

    Raises:
        SpftInputError: naming ``path``, the dotted field (``prefix`` + name), the value and the range.
    """
    raise_first_problem(scenario, path=path, prefix=prefix)
    for i, fault in enumerate(scenario.faults):
        problem = fault.problem()
        if problem is not None:
            raise SpftInputError(
                f"{problem[1]}, got {getattr(fault, problem[0])!r}",
                path=path,
                field=f"{prefix}faults[{i}].{problem[0]}",
            )
    return resolve_machine(scenario, path=path, field_prefix=prefix)
