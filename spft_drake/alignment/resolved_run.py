"""The run description: an alignment scenario checked and resolved once, for everything that runs it.

``load_run`` (or ``resolve_run`` of a scenario already in memory) checks a
scenario completely and resolves what it implies: the machine (platform file,
multibody data, as-built draws), the start and target poses, the operator
point and pivot, the calibration plan and the gravity model in force at the
start. The builder (``build_alignment_diagram``), the runners (``run_simulation``,
``run_on_hardware``, ``run_interactive``) and the experiments take the
``ResolvedRun``; none of them resolves the scenario again.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import DIAGRAMS_DIR
from spft_drake.alignment.scenario import (
    DEFAULT_ALIGNMENT_SCENARIO,
    AlignmentScenario,
    base_chain,
    read_scenario_files,
)
from spft_drake.core.calibration_poses import calibration_poses, tour_duration
from spft_drake.core.fault_monitor import MonitorLimits, monitor_limits
from spft_drake.core.gravity import GravityModel, load_calibration
from spft_drake.datafiles import beside, find_data_file
from spft_drake.errors import SpftInputError
from spft_drake.multibody.plant import platform_transform
from spft_drake.schema import one_line, raise_first_problem
from spft_drake.stations.machine import Machine, check_pose, localize_station
from spft_drake.stations.machine import validate as validate_station
from spft_drake.stations.scenario import StationScenario
from spft_drake.systems.docking_operator import docking_start_pose
from spft_drake.systems.forward_kinematics import force_average_problem


@dataclasses.dataclass(frozen=True)
class ResolvedRun:
    """One alignment run, resolved: the scenario and everything it implies (arrays read-only).

    Attributes:
        scenario: The scenario as loaded (every field checked).
        machine: The scenario's machine (``stations.machine.Machine``).
        station: The station as built: with no calibration run it starts at the start pose.
        station_machine: The machine of ``station`` (``machine`` at the station's initial pose).
        start_pose: Where alignment starts (the calibration run ends there); docking: the entry, misaligned.
        target_pose: Where the operator wants the component; docking: the fixture's seated pose.
        operator_point: Where the push is judged, in P (m): ``scenario.operator_point`` or the handle.
        pivot: Where the component turns, in P (m): ``scenario.pivot`` or the operator point.
        pivots: The pivots a person may pick at rest, by name, the scenario's first (``named_pivots``).
        calibration_poses: The calibration tour's poses, (n, 6) (also for a calibration on demand).
        calibration_time: How long the calibration run takes (0 without one), s.
        gravity_model: The model in force at the start: the design data's (before a calibration
            run), or the calibration file's.
    """

    scenario: AlignmentScenario
    machine: Machine
    station: StationScenario
    station_machine: Machine
    start_pose: np.ndarray
    target_pose: np.ndarray
    operator_point: np.ndarray
    pivot: np.ndarray
    pivots: dict
    calibration_poses: np.ndarray
    calibration_time: float
    gravity_model: GravityModel

    @property
    def hardware(self) -> bool:
        return self.scenario.hardware

    @property
    def geometry(self):
        """The platform geometry the estimator and the controller are told."""
        return self.machine.nominal

    @property
    def home_pose(self) -> np.ndarray:
        return self.machine.home_pose

    @property
    def t_start(self) -> float:
        """When the operator starts pushing, s."""
        return self.calibration_time + self.scenario.operator.start_delay

    @property
    def t_end(self) -> float:
        """When the run gives up, s."""
        return self.t_start + self.scenario.max_alignment_time

    @property
    def nominal_gravity_model(self) -> GravityModel:
        """The rigid system's weight and barycenter from the design data: the model in force until calibrated."""
        return _design_model(self.machine)

    @property
    def component_centre(self) -> np.ndarray:
        """Where the component is at the start, in B (m): its barycenter (the moving system's without payloads)."""
        centre = self.pivots.get("component", np.asarray(self.machine.barycenter, dtype=float))
        return platform_transform(self.start_pose).multiply(centre)

    def monitor_limits(self, check_period: float, *, calibration_on_demand: bool = False) -> MonitorLimits:
        """The fault monitor's numbers: its config, the machine's ratings, the loop's speed caps.

        The torque limit is evaluated at the operator point; the controller's
        speed caps hold at a pivot, as far from o1 as the farthest one a person
        may pick (``pivots``).
        """
        scenario, sensors = self.scenario, self.scenario.station.sensors
        reach = max(float(np.linalg.norm(p)) for p in self.pivots.values())
        speeds = [(scenario.controller.admittance.max_speed, scenario.controller.admittance.max_angular_speed, reach)]
        if scenario.calibration.run or calibration_on_demand:
            speeds.append((scenario.calibration.timing.max_speed, scenario.calibration.timing.max_angular_speed))
        intention = scenario.estimator.intention
        return monitor_limits(
            scenario.fault_monitor,
            self.machine.nominal,
            sample_period=1.0 / sensors.sample_rate,
            check_period=check_period,
            resolution=sensors.encoder_resolution,
            encoder_noise=sensors.encoder_noise_std,
            speeds=speeds,
            force_threshold=intention.force_threshold,
            torque_threshold=intention.torque_threshold,
            leg_stiffness=self.machine.multibody.leg.kp or None,
            leg_damping=self.machine.multibody.leg.kd,
            hardware=scenario.hardware,
            load_cell_noise=sensors.load_cell_noise_std,
            torque_point=self.operator_point,
        )


def load_run(
    filename: Path | str | None = DEFAULT_ALIGNMENT_SCENARIO,
    *,
    overrides: str | None = None,
    driver_file: Path | str | None = None,
) -> ResolvedRun:
    """Load an alignment scenario (station defaults, the file, ``driver_file``, ``overrides``) and resolve it.

    ``driver_file`` is a partial scenario (e.g. ``diagrams/alignment_hardware.yaml``:
    ``hardware: true`` and a ``driver:`` section) laid over the file, so one
    alignment scenario serves the simulation and the machine.

    Raises:
        SpftInputError: naming the file when it cannot be read or parsed, or a
            value is out of range.
    """
    chain = [] if filename is None else base_chain(filename)
    scenario = read_scenario_files(chain, driver_file)
    if overrides:
        try:
            scenario = yaml_load_typed(schema=AlignmentScenario, data=overrides, defaults=scenario)
        except Exception as e:
            raise SpftInputError(f"not a valid alignment scenario: {one_line(e)}", path="<overrides>")
    where = f"{filename} with overrides" if overrides else filename
    return resolve_run(localize(scenario, chain, path=where), path=where)


def localize(scenario: AlignmentScenario, chain, *, path=None) -> AlignmentScenario:
    """The scenario's relative file names looked up beside the files of ``chain`` first, then the shipped ones.

    The folders are the named file's, then those of its bases (``base_chain``);
    the station's files (``stations.machine.localize_station``) fall back to
    ``models/``, the calibration file to ``diagrams/``.

    Raises:
        SpftInputError: naming ``path``, the field and where it looked, when a file is nowhere.
    """
    folders = [Path(p).resolve().parent for p in reversed(chain)]
    station = localize_station(scenario.station, folders, path=path)
    calibration = scenario.calibration
    file = beside(
        calibration.file,
        folders,
        DIAGRAMS_DIR,
        what="calibration file",
        path=path,
        field="calibration.file",
        required=not calibration.run,
    )
    return dataclasses.replace(scenario, station=station, calibration=dataclasses.replace(calibration, file=file))


def load_alignment_scenario(
    filename: Path | str | None = DEFAULT_ALIGNMENT_SCENARIO,
    *,
    overrides: str | None = None,
    driver_file: Path | str | None = None,
) -> AlignmentScenario:
    """The scenario of ``load_run`` (checked completely), to change before it is resolved for a run."""
    return load_run(filename, overrides=overrides, driver_file=driver_file).scenario


def load_driver_channels(driver_file) -> tuple[str, str]:
    """(status channel, command channel) of a driver file, loaded and checked as ``spft simulate --hardware`` does."""
    driver = load_alignment_scenario(DEFAULT_ALIGNMENT_SCENARIO, driver_file=driver_file).driver
    return driver.status_channel, driver.command_channel


def as_run(run: "ResolvedRun | AlignmentScenario") -> ResolvedRun:
    """``run`` itself, or a scenario resolved (``resolve_run``)."""
    return run if isinstance(run, ResolvedRun) else resolve_run(run)


def resolve_run(scenario: AlignmentScenario, *, path=None) -> ResolvedRun:
    """Check a scenario completely and resolve it, before anything is built.

    Every field against the range its dataclass declares (``spft_drake.schema``),
    then the machine (``resolve_machine``: platform file, payloads, initial pose),
    then what ties fields together: poses in the platform's workspace and
    stroke, the calibration file, the driver's periods, a physical inertia.

    Raises:
        SpftInputError: naming the file, the dotted field, the value and the accepted range.
    """
    raise_first_problem(scenario, path=path)
    machine = validate_station(scenario.station, path=path)
    start, target = _check_poses(scenario, machine, path)
    _check_links(scenario, path)
    if scenario.calibration.run:
        station, station_machine = scenario.station, machine
        model = _design_model(machine)
    else:
        offset = (start - machine.home_pose).tolist()
        station = dataclasses.replace(scenario.station, initial_pose_offset=offset)
        station_machine = dataclasses.replace(machine, initial_pose=_frozen(machine.home_pose + np.asarray(offset)))
        model = load_calibration(_calibration_file(scenario, path), machine.nominal)
    point = np.array(scenario.operator_point or scenario.operator.handle_point, dtype=float)
    pivot = np.array(scenario.pivot, dtype=float) if scenario.pivot else point.copy()
    poses = _calibration_poses(scenario, machine)
    return ResolvedRun(
        scenario=scenario,
        machine=machine,
        station=station,
        station_machine=station_machine,
        start_pose=_frozen(start),
        target_pose=_frozen(target),
        operator_point=_frozen(point),
        pivot=_frozen(pivot),
        pivots=_named_pivots(scenario, machine, pivot),
        calibration_poses=_frozen(poses),
        calibration_time=_calibration_time(scenario, machine, poses, start),
        gravity_model=model,
    )


def _design_model(machine: Machine) -> GravityModel:
    """The rigid system's weight and barycenter from the design data."""
    return GravityModel(weight=machine.weight, barycenter=np.asarray(machine.barycenter, dtype=float))


def _frozen(a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _check_poses(scenario: AlignmentScenario, machine: Machine, path) -> tuple[np.ndarray, np.ndarray]:
    """(start, target) poses, each checked against the workspace and the stroke."""
    geometry = machine.nominal
    if scenario.docking.enabled:
        if machine.mating is None:
            raise SpftInputError(
                "docking needs a mating fixture: give station.mating (e.g. mating_fixture.yaml)",
                path=path,
                field="docking.enabled",
            )
        try:
            scenario.docking.validate()
        except ValueError as e:
            raise SpftInputError(str(e), path=path, field="docking")
        start = docking_start_pose(machine.mating, machine.home_pose, scenario.docking_operator)
        poses = {"docking_operator": start, "station.mating": machine.mating.seated_pose(machine.home_pose)}
    else:
        poses = {
            name: geometry.home_pose + np.asarray(getattr(scenario, name), dtype=float)
            for name in ("start_pose_offset", "target_pose_offset")
        }
    for name, pose in poses.items():
        check_pose(geometry, pose, field=name, offset=(pose - geometry.home_pose).tolist(), path=path)
    return tuple(poses.values())


def _calibration_file(scenario: AlignmentScenario, path) -> Path:
    if not scenario.calibration.file:
        raise SpftInputError("give a calibration file when run is false", path=path, field="calibration.file")
    what = "calibration file"
    return find_data_file(scenario.calibration.file, (), DIAGRAMS_DIR, what=what, path=path, field="calibration.file")


def _check_links(scenario: AlignmentScenario, path) -> None:
    """What ties the periods and the settings of the parts together."""
    if not scenario.calibration.run:
        _calibration_file(scenario, path)
    check_chain_links(
        scenario.controller,
        scenario.estimator,
        scenario.operator.behaviour,
        path,
        [1.0 / scenario.station.sensors.sample_rate],
    )
    if scenario.estimator.dynamic_compensation.servo_model:
        raise SpftInputError(
            "the servo model is built by the cooperative run only (spft cooperative); a single platform's"
            " compensation follows its set-point: accepted value false",
            path=path,
            field="estimator.dynamic_compensation.servo_model",
        )
    if scenario.interactive.reenable_pulse < scenario.controller.period:
        raise SpftInputError(
            f"{scenario.interactive.reenable_pulse!r} s is shorter than the controller's period"
            f" ({scenario.controller.period!r} s), which might miss it: accepted range"
            f" [{scenario.controller.period!r}, 10] s",
            path=path,
            field="interactive.reenable_pulse",
        )
    for field, message in scenario.driver.validate(1.0 / scenario.station.sensors.sample_rate):
        raise SpftInputError(message, path=path, field=f"driver.{field}")


def check_chain_links(controller, estimator, behaviour, path, sensor_periods=()) -> None:
    """What ties the chain's periods and settings together (the controller, the estimator, the simulated
    operator's ``behaviour``, each platform's sensor period): SpftInputError naming the field. An alignment
    run's and a cooperative one's."""
    if controller.command_period > controller.period:
        raise SpftInputError(
            f"{controller.command_period!r} exceeds controller.period ({controller.period!r})",
            path=path,
            field="controller.command_period",
        )
    substeps = controller.period / controller.command_period
    if abs(substeps - round(substeps)) > 1e-9 * substeps:
        raise SpftInputError(
            f"{controller.command_period!r} s must divide controller.period ({controller.period!r} s)",
            path=path,
            field="controller.command_period",
        )
    fk = estimator.forward_kinematics
    if not fk.offset < fk.sample_period:
        raise SpftInputError(
            f"{fk.offset!r} s: the first solve must come within one sample_period"
            f" ({fk.sample_period!r} s): accepted range [0, {fk.sample_period!r})",
            path=path,
            field="estimator.forward_kinematics.offset",
        )
    for sensor_period in sensor_periods:
        problem = force_average_problem(fk, sensor_period)
        if problem is not None:
            raise SpftInputError(problem, path=path, field="estimator.forward_kinematics.force_samples")
    delay = behaviour.operator.reaction_delay / behaviour.period
    if abs(delay - round(delay)) > 1e-9 * max(1.0, delay):
        raise SpftInputError(
            f"{behaviour.operator.reaction_delay!r} s must be a whole number of operator.behaviour.period"
            f" ({behaviour.period!r} s)",
            path=path,
            field="operator.behaviour.operator.reaction_delay",
        )
    for field, check in (
        ("estimator.intention", estimator.intention.thresholds),
        ("estimator.dynamic_compensation", estimator.dynamic_compensation.validate),
        ("operator.behaviour.operator", behaviour.operator.validate),
    ):
        try:
            check()
        except ValueError as e:
            raise SpftInputError(str(e), path=path, field=field)


def _named_pivots(scenario: AlignmentScenario, machine: Machine, pivot: np.ndarray) -> dict:
    """ "handle", "component" (the payloads' common barycenter, with payloads), "o1", and the scenario's own
    pivot under "scenario" when it is none of these; the scenario's first."""
    points = {"handle": np.array(scenario.operator.handle_point, dtype=float)}
    payloads = [p for p in machine.parts if p.name in machine.multibody.payloads]
    if payloads:
        mass = sum(p.mass for p in payloads)
        points["component"] = sum(p.mass * np.asarray(p.barycenter, dtype=float) for p in payloads) / mass
    points["o1"] = np.zeros(3)
    first = next((name for name, point in points.items() if np.array_equal(point, pivot)), None)
    named = {"scenario": pivot.copy(), **points} if first is None else {first: points.pop(first), **points}
    return {name: _frozen(point) for name, point in named.items()}


def _calibration_poses(scenario: AlignmentScenario, machine: Machine) -> np.ndarray:
    return np.asarray(calibration_poses(machine.nominal, scenario.calibration.n_poses), dtype=float)


def _calibration_time(scenario: AlignmentScenario, machine: Machine, poses: np.ndarray, start) -> float:
    """How long the calibration run takes (0 without one), s."""
    if not scenario.calibration.run:
        return 0.0
    timing = scenario.calibration.timing
    moves = tour_duration(
        poses,
        machine.initial_pose,
        start,
        timing.max_speed,
        timing.max_angular_speed,
        min_duration=timing.min_move_time,
    )
    per_pose = timing.settle_samples * timing.period + timing.average_samples * timing.period
    # A few samples of slack: the run waits for its first solvable measurement.
    return moves + len(poses) * per_pose + 10 * timing.period
