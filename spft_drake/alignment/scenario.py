"""The alignment scenario: what to build and run, loaded from YAML in ``diagrams/``.

The station part starts from ``diagrams/station.yaml`` (one source of truth
for the sensor figures); an alignment file changes only the keys it names.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import DIAGRAMS_DIR
from spft_drake.core.gravity import MODEL_KINDS
from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.stations.scenario import DEFAULT_SCENARIO as DEFAULT_STATION_SCENARIO
from spft_drake.stations.scenario import StationScenario, load_scenario
from spft_drake.systems.alignment_controller import AlignmentControllerConfig
from spft_drake.systems.calibration_run import CalibrationRunConfig
from spft_drake.systems.dynamic_compensation import DynamicCompensationConfig
from spft_drake.systems.forward_kinematics import ForwardKinematicsConfig
from spft_drake.systems.gravity_compensation import GravityCompensationConfig
from spft_drake.systems.intention_recognition import IntentionRecognitionConfig
from spft_drake.systems.simulated_operator import SimulatedOperatorConfig

#: The default (demo) scenario.
DEFAULT_ALIGNMENT_SCENARIO = DIAGRAMS_DIR / "alignment.yaml"
#: The machine link applied by ``--hardware`` (``hardware: true`` and the ``driver:`` section).
DEFAULT_DRIVER_FILE = DIAGRAMS_DIR / "alignment_hardware.yaml"


@dataclasses.dataclass
class EstimatorConfig:
    """The estimator chain (reads only the station port contract)."""

    forward_kinematics: ForwardKinematicsConfig = dataclasses.field(default_factory=ForwardKinematicsConfig)
    gravity_compensation: GravityCompensationConfig = dataclasses.field(default_factory=GravityCompensationConfig)
    dynamic_compensation: DynamicCompensationConfig = dataclasses.field(default_factory=DynamicCompensationConfig)
    intention: IntentionRecognitionConfig = dataclasses.field(default_factory=IntentionRecognitionConfig)


@dataclasses.dataclass
class CalibrationConfig:
    """The gravity calibration before alignment.

    Attributes:
        run: Drive through ``n_poses`` poses and identify w and C (True), or
            load ``file`` instead (False).
        n_poses: Number of calibration poses (``core.calibration_poses``).
        timing: Settle and averaging times, move speed bounds.
        file: Calibration YAML to use when ``run`` is False (relative to
            ``diagrams/`` or absolute).
        gravity_model: Which model the run identifies: "paper" (w, C; eq.
            13-16) or "extended" (also the legs' weight and the load-cell
            offsets, ``core.gravity_extended``).
    """

    run: bool = True
    n_poses: int = 18
    timing: CalibrationRunConfig = dataclasses.field(default_factory=CalibrationRunConfig)
    file: str = ""
    gravity_model: str = "paper"


@dataclasses.dataclass
class OperatorScenario:
    """The simulated operator (simulation only).

    Attributes:
        behaviour: How they push, their reaction delay and tremor.
        handle_point: Where on the component they push, m, in P.
        seed: Seed of the tremor.
        start_delay: Seconds between the end of calibration and the first push.
    """

    behaviour: SimulatedOperatorConfig = dataclasses.field(default_factory=SimulatedOperatorConfig)
    handle_point: list[float] = dataclasses.field(default_factory=lambda: [0.4, 0.0, 0.35])
    seed: int = 3
    start_delay: float = 0.5


@dataclasses.dataclass
class AlignmentScenario:
    """Everything ``build_alignment_diagram`` and ``simulate`` need.

    Attributes:
        station: The simulated station (defaults: ``diagrams/station.yaml``).
        estimator: FK, gravity compensation and intention settings.
        calibration: The calibration run before alignment.
        controller: The admittance law and its limits.
        operator: The simulated operator.
        start_pose_offset: Where alignment starts, minus the home pose (m, rad);
            the calibration run ends there.
        target_pose_offset: Where the operator wants the component, minus the
            home pose (m, rad).
        max_alignment_time: Give up this long after the operator starts, s.
        hold_after_aligned: Keep simulating this long after the operator
            lets go (shows that the platform holds), s.
        log_period: Sampling period of the logged signals, s.
        position_tolerance: Acceptance: final position error, m.
        orientation_tolerance: Acceptance: final orientation error, rad.
        hardware: Run against the machine over LCM (the hardware station,
            ``driver``) instead of the simulated station; nothing else in the
            diagram changes. The simulated operator is then absent (a person
            pushes), and so are the truth loggers.
        driver: The machine link: LCM URL, channels, watchdog, and how the
            fake hardware (``spft fake-hardware``) behaves.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    estimator: EstimatorConfig = dataclasses.field(default_factory=EstimatorConfig)
    calibration: CalibrationConfig = dataclasses.field(default_factory=CalibrationConfig)
    controller: AlignmentControllerConfig = dataclasses.field(default_factory=AlignmentControllerConfig)
    operator: OperatorScenario = dataclasses.field(default_factory=OperatorScenario)
    start_pose_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 6)
    target_pose_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0] * 6)
    max_alignment_time: float = 60.0
    hold_after_aligned: float = 1.0
    log_period: float = 0.005
    position_tolerance: float = 0.1e-3
    orientation_tolerance: float = math.radians(0.01)
    hardware: bool = False
    driver: StewartDriverConfig = dataclasses.field(default_factory=StewartDriverConfig)


def load_alignment_scenario(
    filename: Path | str | None = DEFAULT_ALIGNMENT_SCENARIO,
    *,
    overrides: str | None = None,
    driver_file: Path | str | None = None,
) -> AlignmentScenario:
    """Load an alignment scenario: station defaults, then the file, then ``driver_file``, then ``overrides``.

    ``driver_file`` is a partial scenario (e.g. ``diagrams/alignment_hardware.yaml``:
    ``hardware: true`` and a ``driver:`` section) laid over the file, so one
    alignment scenario serves the simulation and the machine.

    Raises:
        SpftInputError: naming the file when it cannot be read or parsed, or a
            value is out of range.
    """
    defaults = AlignmentScenario(station=load_scenario(DEFAULT_STATION_SCENARIO))
    scenario = defaults
    if filename is not None:
        path = Path(filename)
        if not path.is_file():
            raise SpftInputError("cannot read file: no such file", path=path)
        try:
            scenario = yaml_load_typed(schema=AlignmentScenario, filename=str(path), defaults=defaults)
        except Exception as e:  # yaml_load_typed raises RuntimeError, KeyError, ValueError ...
            raise SpftInputError(f"not a valid alignment scenario: {_one_line(e)}", path=path)
    if driver_file is not None:
        driver_path = Path(driver_file)
        if not driver_path.is_file():
            raise SpftInputError("cannot read file: no such file", path=driver_path)
        try:
            scenario = yaml_load_typed(schema=AlignmentScenario, filename=str(driver_path), defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid driver file: {_one_line(e)}", path=driver_path)
    if overrides:
        try:
            scenario = yaml_load_typed(schema=AlignmentScenario, data=overrides, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid alignment scenario: {_one_line(e)}", path="<overrides>")
    validate(scenario, path=f"{filename} with overrides" if overrides else filename)
    return scenario


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split()) or type(e).__name__


def validate(scenario: AlignmentScenario, *, path=None) -> None:
    """Check ranges the dataclasses cannot; raises SpftInputError naming the field."""
    from spft_drake.stations.stewart_station import nominal_geometry

    geometry = nominal_geometry(scenario.station)
    lo, hi = geometry.pose_bounds()
    for name in ("start_pose_offset", "target_pose_offset"):
        offset = np.asarray(getattr(scenario, name), dtype=float)
        if offset.shape != (6,) or not np.all(np.isfinite(offset)):
            raise SpftInputError("expected six finite numbers [m, m, m, rad, rad, rad]", path=path, field=name)
        q = geometry.home_pose + offset
        if not geometry.in_workspace(q):
            half = geometry.workspace.half_widths
            raise SpftInputError(
                f"{offset.tolist()} is outside the workspace: each entry must be within +-{half.tolist()}",
                path=path,
                field=name,
            )
    point = np.asarray(scenario.operator.handle_point, dtype=float)
    if point.shape != (3,) or not np.all(np.isfinite(point)) or np.any(np.abs(point) > 5.0):
        raise SpftInputError(
            "expected three finite numbers within +-5 m (in P)", path=path, field="operator.handle_point"
        )
    for name in ("max_alignment_time", "log_period", "position_tolerance", "orientation_tolerance"):
        value = getattr(scenario, name)
        if not (math.isfinite(value) and value > 0):
            raise SpftInputError(f"{value!r} must be a positive finite number", path=path, field=name)
    if not (math.isfinite(scenario.hold_after_aligned) and scenario.hold_after_aligned >= 0):
        raise SpftInputError("must be >= 0", path=path, field="hold_after_aligned")
    if scenario.calibration.run and scenario.calibration.n_poses < 3:
        raise SpftInputError("at least 3 poses are needed", path=path, field="calibration.n_poses")
    if scenario.calibration.gravity_model not in MODEL_KINDS:
        raise SpftInputError(
            f"unknown model {scenario.calibration.gravity_model!r}; accepted: {', '.join(MODEL_KINDS)}",
            path=path,
            field="calibration.gravity_model",
        )
    if not scenario.calibration.run and not scenario.calibration.file:
        raise SpftInputError("give a calibration file when run is false", path=path, field="calibration.file")
    for field, message in scenario.driver.validate(1.0 / scenario.station.sensors.sample_rate):
        raise SpftInputError(message, path=path, field=f"driver.{field}")
    for field, check in (
        ("controller.admittance", scenario.controller.admittance.validate),
        ("estimator.intention", scenario.estimator.intention.thresholds),
        ("estimator.dynamic_compensation", scenario.estimator.dynamic_compensation.validate),
        ("operator.behaviour.operator", scenario.operator.behaviour.operator.validate),
    ):
        try:
            check()
        except ValueError as e:
            raise SpftInputError(str(e), path=path, field=field)
