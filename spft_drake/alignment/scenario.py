"""The alignment scenario: what to build and run, loaded from YAML in ``diagrams/``.

The station part starts from ``diagrams/station.yaml`` (one source of truth
for the sensor figures); an alignment file changes only the keys it names.
"""

import dataclasses
import math
from pathlib import Path

from spft_drake import DIAGRAMS_DIR
from spft_drake.core.docking import DockingConfig
from spft_drake.core.fault_monitor import FaultMonitorConfig
from spft_drake.core.gravity import MODEL_KINDS
from spft_drake.datafiles import find_data_file
from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.schema import (
    choice,
    integer,
    load_cached,
    load_typed_file,
    number,
    one_line,
    vector,
)
from spft_drake.stations.machine import load_scenario
from spft_drake.stations.scenario import DEFAULT_SCENARIO as DEFAULT_STATION_SCENARIO
from spft_drake.stations.scenario import StationScenario
from spft_drake.systems.alignment_controller import AlignmentControllerConfig
from spft_drake.systems.calibration_run import CalibrationRunConfig
from spft_drake.systems.docking_operator import DockingOperatorConfig
from spft_drake.systems.dynamic_compensation import DynamicCompensationConfig
from spft_drake.systems.forward_kinematics import ForwardKinematicsConfig
from spft_drake.systems.gravity_compensation import GravityCompensationConfig
from spft_drake.systems.intention_recognition import IntentionRecognitionConfig
from spft_drake.systems.interactive_operator import InteractiveConfig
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
        file: Calibration YAML to use when ``run`` is False: absolute, or
            looked up beside the scenario file, then in the shipped
            ``diagrams/``.
        gravity_model: Which model the run identifies: "paper" (w, C; eq.
            13-16) or "extended" (also the legs' weight and the load-cell
            offsets, ``core.gravity_extended``).
    """

    run: bool = True
    n_poses: int = integer(18, ge=3, le=1000)
    timing: CalibrationRunConfig = dataclasses.field(default_factory=CalibrationRunConfig)
    file: str = ""
    gravity_model: str = choice("paper", MODEL_KINDS)


@dataclasses.dataclass
class OperatorScenario:
    """The simulated operator (simulation only).

    Attributes:
        behaviour: How they push, their reaction delay and tremor.
        handle_point: Where on the component they push (its handle), m, in
            P; also, on hardware too, the default operator point.
        seed: Seed of the tremor.
        start_delay: Seconds between the end of calibration and the first push.
    """

    behaviour: SimulatedOperatorConfig = dataclasses.field(default_factory=SimulatedOperatorConfig)
    handle_point: list[float] = vector([0.4, 0.0, 0.35], length=3, ge=-5.0, le=5.0, unit="m")
    seed: int = integer(3, ge=0, le=2**32 - 1)
    start_delay: float = number(0.5, ge=0.0, le=3600.0, unit="s")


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
        fault_monitor: The safety layer's limits (``core.fault_monitor``):
            what counts as a faulty encoder, load cell or load.
        interactive: How ``spft simulate --interactive`` lets a person push
            (slider ranges, key pushes, gamepad, the pace it holds).
        docking: The docking law (``core.docking``): with ``enabled`` the
            controller follows it instead of the intention, to seat the
            component's pins in the mating fixture (``station.mating``). The
            target is then the fixture's seated pose, and the start the
            docking operator's (``target_pose_offset`` and
            ``start_pose_offset`` are not used).
        docking_operator: How the simulated operator docks, and the
            misalignment they bring the component to the entry with.
        operator_point: Where the intention judges the push, m, in P: the
            moment there is ``M - p x F``, so a push through it reads as a
            translation. Empty: the handle (``operator.handle_point``);
            ``[0, 0, 0]``: o1, as the paper does.
        pivot: The point the component turns about, m, in P; a translation
            moves it along the push, and the speed limits hold there. Empty:
            the operator point; ``[0, 0, 0]``: o1, as the paper does.
        base: Another scenario file that this file is laid over: its keys
            first, then this file's (e.g. ``diagrams/docking.yaml`` names
            only what docking changes in ``alignment.yaml``). A relative name
            is looked up beside this file, then among the shipped scenarios
            (``spft scenario list``), so a scenario of one's own can start
            from a shipped one.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    estimator: EstimatorConfig = dataclasses.field(default_factory=EstimatorConfig)
    calibration: CalibrationConfig = dataclasses.field(default_factory=CalibrationConfig)
    controller: AlignmentControllerConfig = dataclasses.field(default_factory=AlignmentControllerConfig)
    operator: OperatorScenario = dataclasses.field(default_factory=OperatorScenario)
    start_pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    target_pose_offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    max_alignment_time: float = number(60.0, gt=0.0, le=1e5, unit="s")
    hold_after_aligned: float = number(1.0, ge=0.0, le=1e4, unit="s")
    log_period: float = number(0.005, gt=0.0, le=10.0, unit="s")
    position_tolerance: float = number(0.1e-3, gt=0.0, le=0.1, unit="m")
    orientation_tolerance: float = number(math.radians(0.01), gt=0.0, le=0.5, unit="rad")
    hardware: bool = False
    driver: StewartDriverConfig = dataclasses.field(default_factory=StewartDriverConfig)
    fault_monitor: FaultMonitorConfig = dataclasses.field(default_factory=FaultMonitorConfig)
    interactive: InteractiveConfig = dataclasses.field(default_factory=InteractiveConfig)
    docking: DockingConfig = dataclasses.field(default_factory=DockingConfig)
    docking_operator: DockingOperatorConfig = dataclasses.field(default_factory=DockingOperatorConfig)
    operator_point: list[float] = vector([], length=(0, 3), ge=-5.0, le=5.0, unit="m")
    pivot: list[float] = vector([], length=(0, 3), ge=-5.0, le=5.0, unit="m")
    base: str = ""


def base_chain(filename: Path | str) -> list[Path]:
    """The scenario files to lay one over the other: the ``base:`` files first, ``filename`` last.

    Each ``base`` is looked up beside the file that names it, then among the
    shipped scenarios (``datafiles.find_data_file``).

    Raises:
        SpftInputError: naming the file, when a base cannot be read or the chain loops.
    """
    chain = [Path(filename)]
    while True:
        path = chain[0]
        if not path.is_file():
            break  # load_typed_file says so
        base = load_cached(("base of", path), lambda path=path: _base_of(path))
        if not base:
            break
        if not isinstance(base, str):
            raise SpftInputError(
                "base is a scenario file name (beside this file, else a shipped one)", path=path, field="base"
            )
        parent = find_data_file(base, [path.parent], DIAGRAMS_DIR, what="base scenario", path=path, field="base")
        parent = parent.resolve()
        if parent in [p.resolve() for p in chain]:
            raise SpftInputError(f"{parent} is already in the chain of bases", path=path, field="base")
        chain.insert(0, parent)
    return chain


def _base_of(path: Path):
    """The ``base:`` a scenario file names (None when it names none), parsed once per version of the file."""
    import yaml

    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise SpftInputError(f"not a valid alignment scenario: {one_line(e)}", path=path)
    return data.get("base") if isinstance(data, dict) else None


def read_scenario_files(chain, driver_file=None) -> AlignmentScenario:
    """The station defaults, then each file of ``chain`` (``base_chain``), then ``driver_file``; not checked yet.

    Raises:
        SpftInputError: naming the file that cannot be read or parsed.
    """
    return load_cached((DEFAULT_STATION_SCENARIO, *chain, driver_file), lambda: _load_files(chain, driver_file))


def _load_files(chain, driver_file) -> AlignmentScenario:
    scenario = AlignmentScenario(station=load_scenario(DEFAULT_STATION_SCENARIO))
    for filename in chain:
        scenario = load_typed_file(AlignmentScenario, filename, scenario, "alignment scenario")
    if driver_file is not None:
        scenario = load_typed_file(AlignmentScenario, driver_file, scenario, "driver file")
    return scenario
