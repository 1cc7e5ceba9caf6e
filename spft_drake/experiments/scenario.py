"""Scenarios of the paper's experiments, loaded from YAML in ``diagrams/``.

Each experiment's station part starts from ``diagrams/station.yaml`` (one
source of truth for the sensor figures); an experiment file names only what
it changes. Every file carries a ``quick`` entry: YAML overrides that
``--quick`` applies (what the tests run). Loading order: dataclass defaults,
``station.yaml``, the experiment file, extra files (e.g. the fixtures
variant), the ``quick`` overrides when asked, then ``--set`` overrides.

Config modules loaded with ``yaml_load_typed`` keep real annotations and
mutable dataclasses (no ``from __future__ import annotations``).
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import DIAGRAMS_DIR
from spft_drake.core.gravity import MODEL_KINDS
from spft_drake.errors import SpftInputError
from spft_drake.schema import choice, integer, load_cached, load_typed_file, number, one_line, vector
from spft_drake.stations.machine import load_scenario, localize_station
from spft_drake.stations.scenario import DEFAULT_SCENARIO as DEFAULT_STATION_SCENARIO
from spft_drake.stations.scenario import StationScenario

KNOWN_LOAD_SCENARIO = DIAGRAMS_DIR / "experiment_known_load.yaml"
POSE_COUNT_SCENARIO = DIAGRAMS_DIR / "experiment_pose_count.yaml"
PRECISION_MAP_SCENARIO = DIAGRAMS_DIR / "experiment_precision_map.yaml"
#: Applied on top of the precision-map scenario by ``--fixtures``.
PRECISION_MAP_FIXTURES = DIAGRAMS_DIR / "experiment_precision_map_fixtures.yaml"

#: Gravity models the precision map may be asked for (``--gravity-model``).
GRAVITY_MODEL_CHOICES = ("paper", "extended")
#: Names of the six pose parameters, in pose order.
POSE_AXES = ("x", "y", "z", "alpha", "beta", "gamma")


@dataclasses.dataclass
class MotionConfig:
    """How the measurement driver moves between poses and waits (``measure.measure_poses``).

    Attributes:
        max_speed: Bound on the speed of o1 during moves, m/s.
        max_angular_speed: Bound on the platform's angular speed, rad/s.
        min_move_time: Floor on each move's duration, s.
        settle_time: Hold at each pose before its samples are taken, s.
        command_period: Spacing of the command's breakpoints during moves, s
            (linear in between).
    """

    max_speed: float = number(0.03, gt=0.0, le=1.0, unit="m/s")
    max_angular_speed: float = number(0.06, gt=0.0, le=2.0, unit="rad/s")
    min_move_time: float = number(0.0, ge=0.0, le=60.0, unit="s")
    settle_time: float = number(0.3, ge=0.0, le=60.0, unit="s")
    command_period: float = number(0.005, gt=0.0, le=0.1, unit="s")


@dataclasses.dataclass
class CalibrationSettings:
    """The gravity calibration before an experiment (``core.calibration_poses``, eq. 15).

    Attributes:
        n_poses: Number of calibration poses (the paper's n = 18).
        samples_per_pose: Samples averaged at each pose (the paper: 200).
    """

    n_poses: int = integer(18, ge=3, le=200)
    samples_per_pose: int = integer(200, ge=1, le=100000)


@dataclasses.dataclass
class KnownLoadScenario:
    """The paper's 4.1 known-load experiment.

    Attributes:
        station: The simulated station (``gravity: 10`` as in the paper).
        calibration: The unloaded calibration before the load is hung.
        motion: Moves and settling.
        load: Payload of ``models/multibody.yaml`` hung after calibration.
        pose_offset: Where the load is measured, minus the home pose (m, rad).
        samples: Measurements in each of the two sets.
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    calibration: CalibrationSettings = dataclasses.field(default_factory=CalibrationSettings)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    load: str = "known_load_15kg"
    pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    samples: int = integer(1000, ge=2, le=1000000)
    quick: str = ""


@dataclasses.dataclass
class PoseCountScenario:
    """The paper's 2.3.2 study of the number of calibration poses.

    Attributes:
        station: The simulated station.
        motion: Moves and settling.
        samples_per_pose: Samples averaged at each pose (the paper: 200).
        calibration_pool: Random poses simulated once, from which each draw
            takes its n calibration poses.
        validation_poses: Further random poses compensated by each draw's
            model (the paper: 50).
        min_poses: Smallest n studied (the paper: 3).
        max_poses: Largest n studied (the paper: 24).
        draws: Monte Carlo draws of n poses from the pool, per n.
        workspace_fraction: Poses are uniform in this centred fraction of
            the workspace box, in (0, 1].
        plateau_tolerance: n is enough once the median fluctuation of every
            component stays within this fraction of its value at
            ``max_poses`` (for this and every larger n).
        seed: Seed of the poses and the draws.
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    samples_per_pose: int = integer(200, ge=1, le=100000)
    calibration_pool: int = integer(60, ge=3, le=10000)
    validation_poses: int = integer(50, ge=2, le=10000)
    min_poses: int = integer(3, ge=3, le=10000)
    max_poses: int = integer(24, ge=3, le=10000)
    draws: int = integer(400, ge=1, le=1000000)
    workspace_fraction: float = number(1.0, gt=0.0, le=1.0)
    plateau_tolerance: float = number(0.1, gt=0.0, le=10.0)
    seed: int = integer(5, ge=0, le=2**32 - 1)
    quick: str = ""


@dataclasses.dataclass
class PrecisionMapScenario:
    """The paper's 4.2 precision study: single-degree-of-freedom sweeps.

    Attributes:
        station: The simulated station (``fixtures: true`` for 4.2.2).
        calibration: The unloaded calibration before the sweeps.
        motion: Moves and settling.
        load: Payload hung for the sweeps ("" = unloaded: expected wrench 0).
        samples: Measurements at each pose (the paper: 500).
        axes: Which pose parameters to sweep (of x, y, z, alpha, beta, gamma).
        translation_range: Sweep of x, y, z from -range to +range, m.
        translation_step: Step of those sweeps, m.
        rotation_range_deg: Sweep of the angles from -range to +range, deg.
        rotation_step_deg: Step of those sweeps, deg.
        gravity_model: Gravity model identified and compensated with, one of
            ``paper``, ``extended`` (``--gravity-model`` overrides).
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    calibration: CalibrationSettings = dataclasses.field(default_factory=CalibrationSettings)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    load: str = ""
    samples: int = integer(500, ge=2, le=1000000)
    axes: list[str] = dataclasses.field(default_factory=lambda: list(POSE_AXES))
    translation_range: float = number(0.04, gt=0.0, le=1.0, unit="m")
    translation_step: float = number(0.01, gt=0.0, le=1.0, unit="m")
    rotation_range_deg: float = number(5.0, gt=0.0, le=45.0, unit="deg")
    rotation_step_deg: float = number(1.0, gt=0.0, le=45.0, unit="deg")
    gravity_model: str = choice("paper", GRAVITY_MODEL_CHOICES)
    quick: str = ""


# --------------------------------------------------------------------------- loading


def load_experiment_scenario(
    schema,
    filename: Path | str | None,
    *,
    extra_files=(),
    quick: bool = False,
    overrides: str | None = None,
):
    """Load an experiment scenario of type ``schema`` and check its ranges.

    Args:
        schema: ``KnownLoadScenario``, ``PoseCountScenario``, ``PrecisionMapScenario``, or a
            dataclass with a ``check_ranges(geometry, path)`` method (``gravity_models.GravityModelsScenario``).
        filename: The scenario file; None starts from the defaults.
        extra_files: Files applied on top, in order (e.g. the fixtures variant).
        quick: Apply the scenario's ``quick`` overrides.
        overrides: YAML text applied last (``--set``).

    Raises:
        SpftInputError: naming the file and field when a file cannot be read
            or parsed or a value is out of range.
    """
    files = ([filename] if filename is not None else []) + list(extra_files)
    scenario = load_cached((schema.__name__, DEFAULT_STATION_SCENARIO, *files), lambda: _load_files(schema, files))
    source = str(filename) if filename is not None else "<defaults>"
    if quick and scenario.quick.strip():
        try:
            scenario = yaml_load_typed(schema=schema, data=scenario.quick, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid {schema.__name__}: {one_line(e)}", path=source, field="quick")
    if overrides:
        try:
            scenario = yaml_load_typed(schema=schema, data=overrides, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid {schema.__name__}: {one_line(e)}", path="<--set>")
    where = source + (" with --quick" if quick else "") + (" with --set" if overrides else "")
    # The station's files beside the scenario files first (the last applied first), then the shipped models.
    folders = [Path(f).resolve().parent for f in reversed(files)]
    scenario = dataclasses.replace(scenario, station=localize_station(scenario.station, folders, path=where))
    validate(scenario, path=where)
    return scenario


def load_laid_over(schema, filename, what: str, *, quick: bool = False, overrides: str | None = None):
    """A scenario of ``schema`` with no station of its own: defaults, the file, ``quick`` when asked, ``--set``.

    Returns:
        (the scenario, not checked yet; where it came from, for messages).

    Raises:
        SpftInputError: "not a valid ``what``", naming the file (or ``<--set>``) and field.
    """
    scenario = schema()
    source = "<defaults>" if filename is None else str(filename)
    if filename is not None:
        scenario = load_typed_file(schema, filename, scenario, what)
    for text, where, field in ((scenario.quick if quick else "", source, "quick"), (overrides or "", "<--set>", "")):
        if text.strip():
            try:
                scenario = yaml_load_typed(schema=schema, data=text, defaults=scenario)
            except Exception as e:
                message = " ".join(str(e).split()) or type(e).__name__
                raise SpftInputError(f"not a valid {what}: {message}", path=where, field=field or None)
    return scenario, source + (" with --quick" if quick else "") + (" with --set" if overrides else "")


def _load_files(schema, files):
    scenario = schema(station=load_scenario(DEFAULT_STATION_SCENARIO))
    for path in files:
        scenario = load_typed_file(schema, path, scenario, schema.__name__)
    return scenario


# --------------------------------------------------------------------------- validation


def _require(ok: bool, message: str, path, field: str) -> None:
    if not ok:
        raise SpftInputError(message, path=path, field=field)


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _check_range(obj, name: str, lo: float, hi: float, path, prefix: str, *, open_lo: bool = False) -> None:
    value = getattr(obj, name)
    ok = _number(value) and (value > lo if open_lo else value >= lo) and value <= hi
    bracket = "(" if open_lo else "["
    _require(ok, f"{value!r} is outside the accepted range {bracket}{lo:g}, {hi:g}]", path, prefix + name)


def _check_int(obj, name: str, lo: int, hi: int, path, prefix: str = "") -> None:
    value = getattr(obj, name)
    ok = isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi
    _require(ok, f"{value!r} is outside the accepted range: an integer in [{lo}, {hi}]", path, prefix + name)


def _check_station(station: StationScenario, path) -> None:
    from spft_drake.stations.machine import validate as validate_station

    validate_station(station, path=path)


def _check_load(name: str, path, field: str = "load", *, allow_empty: bool, station: StationScenario) -> None:
    from spft_drake.stations.machine import resolve_machine

    payloads = resolve_machine(station).multibody.payloads
    if allow_empty and name == "":
        return
    accepted = sorted(payloads) + ([""] if allow_empty else [])
    _require(name in payloads, f"unknown payload {name!r}; accepted: {accepted}", path, field)


def validate(scenario, *, path=None) -> None:
    """Check a loaded scenario completely; raises SpftInputError naming the file and field.

    Every field against the range its dataclass declares (``spft_drake.schema``),
    the station and its machine, then what ties fields together.
    """
    from spft_drake.schema import raise_first_problem
    from spft_drake.stations.machine import resolve_machine

    raise_first_problem(scenario, path=path)
    _check_station(scenario.station, path)
    geometry = resolve_machine(scenario.station).nominal
    if isinstance(scenario, KnownLoadScenario):
        _check_load(scenario.load, path, allow_empty=False, station=scenario.station)
        offset = np.asarray(scenario.pose_offset, dtype=float)
        half = geometry.workspace.half_widths
        _require(
            offset.shape == (6,)
            and bool(np.all(np.isfinite(offset)))
            and bool(geometry.in_workspace(offset + geometry.home_pose)),
            f"expected six finite numbers [m, m, m, rad, rad, rad] within +-{half.tolist()}",
            path,
            "pose_offset",
        )
    elif isinstance(scenario, PoseCountScenario):
        _check_int(scenario, "max_poses", scenario.min_poses, 10000, path)
        _check_int(scenario, "calibration_pool", scenario.max_poses, 10000, path)
    elif isinstance(scenario, PrecisionMapScenario):
        _check_load(scenario.load, path, allow_empty=True, station=scenario.station)
        axes = list(scenario.axes)
        _require(
            len(axes) > 0 and all(a in POSE_AXES for a in axes) and len(set(axes)) == len(axes),
            f"{axes!r}: accepted: distinct names among {list(POSE_AXES)}",
            path,
            "axes",
        )
        half_t = float(np.min(geometry.workspace.translation))
        half_r = math.degrees(float(np.min(geometry.workspace.rotation)))
        _check_range(scenario, "translation_range", 0.0, half_t, path, "", open_lo=True)
        _check_range(scenario, "translation_step", 0.0, scenario.translation_range, path, "", open_lo=True)
        _check_range(scenario, "rotation_range_deg", 0.0, half_r, path, "", open_lo=True)
        _check_range(scenario, "rotation_step_deg", 0.0, scenario.rotation_range_deg, path, "", open_lo=True)
    elif callable(getattr(scenario, "check_ranges", None)):
        # A scenario defined beside its experiment (e.g. gravity_models) checks its own fields.
        scenario.check_ranges(geometry, path)
    else:
        raise TypeError(f"not an experiment scenario: {type(scenario).__name__}")


def check_gravity_model_available(kind: str, *, field: str = "--gravity-model") -> None:
    """Raise SpftInputError before any simulation when the core has no such gravity model."""
    if kind not in MODEL_KINDS:
        raise SpftInputError(
            f"gravity model {kind!r} is not available in this version of spft_drake.core.gravity;"
            f" accepted: {', '.join(MODEL_KINDS)}",
            field=field,
        )
