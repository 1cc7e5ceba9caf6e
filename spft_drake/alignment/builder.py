"""``build_alignment_diagram``: station + estimator chain + calibration + controller (+ operator).

The estimator chain, the calibration run and the controller read only the
station port contract (``limb_lengths_measured``, ``limb_forces_measured``,
``station_status`` out; ``limb_length_command`` in). Only the simulated
operator, the loggers of truth signals and Meshcat read simulation-only ports.

``scenario.hardware`` picks the station: the simulated one, or the hardware
station over LCM (``spft_drake.hardware``) with exactly the contract ports.
Everything downstream is wired the same way on both.

The build is a list of parts, in the order they are added: ``add_station``,
``add_estimator``, ``add_controller``, ``add_compensation``, ``add_docking``,
``connect_controller``, ``add_calibration`` (then the station's command),
``add_fault_monitor``,
``add_docking_window``, ``add_operator``, ``add_loggers``, ``add_limb_logs``,
``add_markers``. Each takes the builder, the run (``ResolvedRun``) and the
``AlignmentParts`` added so far, adds one subsystem (or a few that make one),
wires it to those and records what it exposes in the parts.
"""

import dataclasses

from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import Adder, LogVectorOutput

from spft_drake.alignment.resolved_run import ResolvedRun, as_run
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.errors import SpftInputError
from spft_drake.hardware.hardware_station import MakeHardwareStation
from spft_drake.stations.contract import require_station_port
from spft_drake.stations.stewart_station import MakeStewartStation
from spft_drake.systems.alignment_controller import AlignmentController
from spft_drake.systems.calibration_run import CalibrationRun
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.docking import DockingSystem
from spft_drake.systems.docking_operator import DockingOperator
from spft_drake.systems.dynamic_compensation import add_dynamic_compensation, with_model_inertia
from spft_drake.systems.fault_monitor import FaultMonitor, add_sample_window
from spft_drake.systems.forward_kinematics import ForwardKinematicsSystem, add_force_average
from spft_drake.systems.gravity_compensation import GravityCompensationSystem
from spft_drake.systems.intention_recognition import IntentionRecognitionSystem
from spft_drake.systems.simulated_operator import SimulatedOperator
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem

#: Logged signals: logger name -> (subsystem, output port, is simulation truth).
LOGGED_SIGNALS = {
    "pose_true": ("stewart_station", "platform_pose_true", True),
    "wrench_true": ("stewart_station", "external_wrench_true", True),
    "limb_forces_measured": ("stewart_station", "limb_forces_measured", False),
    "limb_lengths_true": ("stewart_station", "limb_lengths_true", True),
    "pose_estimated": ("forward_kinematics", "X_BP", False),
    "fk_status": ("forward_kinematics", "fk_status", False),
    # What the intention sees: gravity- and (when enabled) dynamically compensated.
    "wrench_estimated": ("dynamic_compensation", "external_wrench", False),
    # The static (gravity) compensation alone: the error without the dynamic part.
    "wrench_gravity_compensated": ("gravity_compensation", "external_wrench", False),
    "intention": ("intention_recognition", "intention", False),
    "pose_setpoint": ("alignment_controller", "pose_setpoint", False),
    "controller_status": ("alignment_controller", "controller_status", False),
    "fault_status": ("fault_monitor", "fault_status", False),
    "operator_aligned": ("simulated_operator", "aligned", True),
    # The interactive session's push, as the person gives it: [F; couple about the handle], in P.
    "operator_push": ("interactive_operator", "handle_wrench", True),
    "stop_request": ("interactive_operator", "stop_request", False),
    # With a mating fixture (station: {mating: ...}): the pins' contact wrench, from the plant.
    "contact_wrench_true": ("stewart_station", "contact_wrench_true", True),
    # Docking (docking.enabled): the law's contact estimate, push, jam and limit flags.
    "docking_status": ("docking", "docking_status", False),
}


@dataclasses.dataclass
class AlignmentParts:
    """The systems and ports of an alignment diagram, as the ``add_*`` parts add them (None: not added)."""

    station: object = None
    fk: object = None
    wrench: object = None
    gravity: object = None
    intention: object = None
    controller: object = None
    ramp: object = None
    #: The controller's first command (the ramp's and the calibration run's reference).
    ramp_start: object = None
    #: What the intention sees: dynamic_compensation's ``external_wrench``, or gravity_compensation's.
    external: OutputPort | None = None
    docking: object = None
    docking_window: int = 0
    calibration: object = None
    #: What drives the station's ``limb_length_command``: the ramp, or the calibration hand-over.
    command_source: OutputPort | None = None
    monitor: object = None
    #: The fault monitor's sample window and its length (None, 0: no monitor).
    window: OutputPort | None = None
    samples: int = 0
    operator: object = None

    @property
    def lengths(self) -> OutputPort:
        return self.station.GetOutputPort("limb_lengths_measured")

    @property
    def forces(self) -> OutputPort:
        return self.station.GetOutputPort("limb_forces_measured")

    def named(self) -> dict:
        """The systems added, by their names."""
        systems = (self.station, self.fk, self.gravity, self.intention, self.controller, self.monitor, self.docking)
        return {s.get_name(): s for s in systems if s is not None}


def make_simulated_operator(run: ResolvedRun | AlignmentScenario):
    """The simulated operator of a run (simulation only: it reads ``platform_pose_true``).

    Docking (``docking.enabled``): the ``DockingOperator``, who leans on the handle along the
    insertion axis until the pins are seated.
    """
    run = as_run(run)
    scenario = run.scenario
    if scenario.docking.enabled:
        return DockingOperator(
            scenario.docking_operator,
            run.machine.mating,
            run.machine.home_pose,
            scenario.operator.handle_point,
            start_time=run.t_start,
        )
    return SimulatedOperator(
        scenario.operator.behaviour,
        run.target_pose.copy(),
        scenario.operator.handle_point,
        seed=scenario.operator.seed,
        start_time=run.t_start,
        operator_point_P=run.operator_point.copy(),
        pivot_P=run.pivot.copy(),
    )


def build_alignment_diagram(
    run: ResolvedRun | AlignmentScenario,
    *,
    meshcat: Meshcat | None = None,
    with_operator: bool | None = None,
    with_loggers: bool = True,
    lcm=None,
    operator=None,
    calibration_on_demand: bool = False,
) -> Diagram:
    """Wire the alignment diagram.

    Args:
        run: What to build (``load_run``; a scenario is resolved first);
            ``scenario.hardware`` picks the station.
        meshcat: Draw the platform, the true and the estimated external force
            (on hardware only the estimated one: there is no plant to draw).
        with_operator: Add the simulated operator pushing on the component's
            handle (False leaves the station's ``external_wrench`` input to the
            caller: it is exported as the diagram's ``external_wrench`` input).
            None (default): with the simulated station, not on hardware, where
            a person pushes; True on hardware is an error (the operator reads
            the simulation-only ``platform_pose_true``).
        with_loggers: Log ``LOGGED_SIGNALS`` every ``scenario.log_period``
            (what ``simulate`` evaluates). The truth signals among them cost
            Python time on each log; a diagram driving a machine has none: on
            hardware they are left out.
        lcm: The ``DrakeLcmInterface`` the hardware station uses instead of
            its own ``DrakeLcm(scenario.driver.lcm)`` (e.g. one ``memq://``
            shared with the fake hardware in the same process).
        operator: A system that takes the simulated operator's place
            (``platform_pose_true`` in, ``external_wrench`` out), e.g. the
            interactive session's ``InteractiveOperator``; its ``reenable``
            and ``stop_request`` outputs, when it has them, drive the
            controller's (and the monitor's) instead of the diagram's inputs.
            Simulation only.
        calibration_on_demand: With ``calibration.run`` false, build the
            calibration run anyway, as done (the loaded model in force), so
            that ``CalibrationRun.restart`` can run it later ("calibrate now").

    Returns:
        The Diagram, named ``alignment``. Subsystems are found by name
        (``forward_kinematics``, ``wrench_estimation``, ``gravity_compensation``,
        ``intention_recognition``, ``alignment_controller``, ``command_ramp``, ``calibration_run``,
        ``setpoint_history`` and ``dynamic_compensation`` (when enabled),
        ``simulated_operator``, ``stewart_station``); loggers are named
        ``log_<signal>`` for each key of ``LOGGED_SIGNALS``. Its ``reenable``
        input clears the controller's protective stop (rising through 0.5);
        its ``stop_request`` input (> 0.5) starts one (both absent when the
        operator drives them).

    Raises:
        ValueError: if a part asked for needs a simulation-only port on hardware.
        SpftInputError: for link faults in ``station.faults`` on the simulated station (only the fake
            hardware plays them).
    """
    run = as_run(run)
    with_operator = _check_request(run, operator, with_operator)
    on_demand = calibration_on_demand and not run.scenario.calibration.run
    builder = DiagramBuilder()
    parts = AlignmentParts()
    if operator is not None:
        parts.operator = builder.AddSystem(operator)
    add_station(builder, run, parts, meshcat=meshcat, lcm=lcm)
    add_estimator(builder, run, parts)
    add_controller(builder, run, parts)
    add_compensation(builder, run, parts)
    add_docking(builder, run, parts)
    connect_controller(builder, parts)
    add_calibration(builder, run, parts, on_demand=on_demand)
    builder.Connect(parts.command_source, parts.station.GetInputPort("limb_length_command"))
    add_fault_monitor(builder, run, parts, calibration_on_demand=on_demand)
    add_docking_window(builder, run, parts)
    add_operator(builder, run, parts, with_operator=with_operator)
    if with_loggers:
        add_loggers(builder, run, parts, with_operator=with_operator)
        add_limb_logs(builder, run, parts)
    if meshcat is not None:
        add_markers(builder, run, parts, meshcat)
    diagram = builder.Build()
    diagram.set_name("alignment")
    return diagram


def _check_request(run: ResolvedRun, operator, with_operator: bool | None) -> bool:
    """Whether the simulated (or given) operator pushes; the requests that cannot be built refused."""
    hardware = run.hardware
    link = sorted({f.kind for f in run.scenario.station.faults if f.on_link})
    if link and not hardware:
        raise SpftInputError(
            f"{', '.join(link)} are faults of the machine link: the fake hardware plays them;"
            " run with --hardware --in-process (or spft fake-hardware)",
            field="station.faults",
        )
    if with_operator is None:
        with_operator = not hardware or operator is not None
    if operator is not None and hardware:
        raise ValueError("an operator system pushes the simulated station; not with hardware")
    if operator is not None and not with_operator:
        raise ValueError("with_operator=False leaves the push to the caller; give no operator system then")
    return with_operator


def add_station(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, *, meshcat=None, lcm=None):
    """The station: the simulated one, or the hardware station over LCM (``lcm``: the bus to use)."""
    if run.hardware:
        station = MakeHardwareStation(run.station, run.scenario.driver, lcm=lcm)
    else:
        station = MakeStewartStation(run.station, machine=run.station_machine, meshcat=meshcat)
    parts.station = builder.AddSystem(station)
    return parts.station


def add_estimator(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts):
    """Forward kinematics, wrench estimation, gravity compensation and the intention; the first three wired."""
    scenario, geometry = run.scenario, run.geometry
    fk_config = scenario.estimator.forward_kinematics
    if run.hardware:
        # On the machine the controller and the fault monitor check every command period: FK solves every
        # sample for them (the scenario's rate is the simulation's; the driver file leaves it alone).
        # Each solve then has its own sample's forces.
        fk_config = dataclasses.replace(
            fk_config, sample_period=1.0 / run.station.sensors.sample_rate, offset=0.0, force_samples=1
        )
    fk = parts.fk = builder.AddSystem(ForwardKinematicsSystem(geometry, fk_config))
    wrench = parts.wrench = builder.AddSystem(WrenchEstimationSystem(geometry))
    gravity = parts.gravity = builder.AddSystem(
        GravityCompensationSystem(run.gravity_model, scenario.estimator.gravity_compensation, geometry=geometry)
    )
    parts.intention = builder.AddSystem(
        IntentionRecognitionSystem(scenario.estimator.intention, operator_point=run.operator_point.copy())
    )
    builder.Connect(parts.lengths, fk.GetInputPort("limb_lengths_measured"))
    builder.Connect(fk.GetOutputPort("X_BP"), wrench.GetInputPort("X_BP"))
    builder.Connect(parts.forces, fk.GetInputPort("limb_forces_measured"))
    average = add_force_average(
        builder, parts.forces, fk_config, 1.0 / run.station.sensors.sample_rate, "force_average"
    )
    if average is not None:
        builder.Connect(average, fk.GetInputPort("limb_forces_average"))
    # The forces of the sample FK solved: each pose with the forces read with its lengths.
    builder.Connect(fk.GetOutputPort("limb_forces_sampled"), wrench.GetInputPort("limb_forces_measured"))
    builder.Connect(wrench.GetOutputPort("raw_wrench"), gravity.GetInputPort("raw_wrench"))
    builder.Connect(fk.GetOutputPort("X_BP"), gravity.GetInputPort("X_BP"))
    return fk, wrench, gravity, parts.intention


def add_controller(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts):
    """The alignment controller and the C++ ramp that spreads its steps over the command periods."""
    scenario = run.scenario
    # On hardware the protective stop is checked every command period (the motion law still runs every
    # controller period); the simulated station's status is constant, so checking it at the motion law's
    # rate costs no extra Python event per step.
    controller = parts.controller = builder.AddSystem(
        AlignmentController(
            run.geometry,
            scenario.controller,
            run.start_pose.copy(),
            status_period=scenario.controller.command_period if run.hardware else None,
            twist_acceleration=(
                (scenario.docking.max_acceleration, scenario.docking.max_angular_acceleration)
                if scenario.docking.enabled
                else None
            ),
            pivot=run.pivot.copy(),
        )
    )
    parts.ramp_start = controller.GetOutputPort("limb_length_command").Eval(controller.CreateDefaultContext())
    parts.ramp = builder.AddSystem(command_ramp(parts.ramp_start, scenario.controller.command_period))
    builder.Connect(controller.GetOutputPort("limb_length_step"), parts.ramp.get_input_port())
    parts.command_source = parts.ramp.get_output_port()
    return controller


def add_compensation(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts) -> OutputPort:
    """The dynamic compensation (when enabled) after the gravity's; what it gives feeds the intention."""
    config = with_model_inertia(run.scenario.estimator.dynamic_compensation, run.machine)
    parts.external = add_dynamic_compensation(builder, parts.gravity, parts.controller, parts.fk, run.geometry, config)
    builder.Connect(parts.external, parts.intention.GetInputPort("external_wrench"))
    return parts.external


def add_docking(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts):
    """The docking law (``docking.enabled``), which then requests the controller's twist; None otherwise."""
    scenario = run.scenario
    if not scenario.docking.enabled:
        return None
    from spft_drake.core.docking import DockingGeometry

    window = round(scenario.controller.period * run.station.sensors.sample_rate)
    parts.docking_window = window
    docking = parts.docking = builder.AddSystem(
        DockingSystem(
            scenario.docking,
            DockingGeometry.of(run.machine.mating, scenario.operator.handle_point),
            scenario.controller.period,
            platform=run.geometry,
            window=window if window > 1 else 0,
        )
    )
    fk = parts.fk
    builder.Connect(parts.external, docking.GetInputPort("external_wrench"))
    builder.Connect(fk.GetOutputPort("X_BP"), docking.GetInputPort("X_BP"))
    builder.Connect(fk.GetOutputPort("fk_status"), docking.GetInputPort("fk_status"))
    builder.Connect(docking.GetOutputPort("twist_request"), parts.controller.GetInputPort("twist_request"))
    return docking


def connect_controller(builder: DiagramBuilder, parts: AlignmentParts) -> None:
    """The controller's inputs: the intention, FK's status, the station's, and the stop buttons.

    The operator's own re-enable, stop and pivot requests when it has them (the
    interactive session's); otherwise the diagram's ``reenable`` and ``stop_request`` inputs.
    """
    controller, operator = parts.controller, parts.operator
    builder.Connect(parts.intention.GetOutputPort("intention"), controller.GetInputPort("intention"))
    builder.Connect(parts.fk.GetOutputPort("fk_status"), controller.GetInputPort("fk_status"))
    builder.Connect(parts.station.GetOutputPort("station_status"), controller.GetInputPort("station_status"))
    for name, exported in (("reenable", True), ("stop_request", True), ("pivot_request", False)):
        if operator is not None and operator.HasOutputPort(name):
            builder.Connect(operator.GetOutputPort(name), controller.GetInputPort(name))
        elif exported:
            builder.ExportInput(controller.GetInputPort(name), name)


def add_calibration(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, *, on_demand: bool = False):
    """The calibration run and its hand-over to the controller (``on_demand``: built done); None without one."""
    if not (run.scenario.calibration.run or on_demand):
        return None
    calibration = parts.calibration = builder.AddSystem(
        CalibrationRun(
            run.geometry,
            run.scenario.calibration.timing,
            run.calibration_poses.copy(),
            final_pose=run.start_pose.copy(),
            initial_pose=run.machine.initial_pose,
            gravity_model=run.scenario.calibration.gravity_model,
            command_reference=parts.ramp_start,
            start_done=on_demand,
        )
    )
    builder.Connect(parts.lengths, calibration.GetInputPort("limb_lengths_measured"))
    builder.Connect(parts.forces, calibration.GetInputPort("limb_forces_measured"))
    builder.Connect(
        calibration.GetOutputPort("gravity_model_update"), parts.gravity.GetInputPort("gravity_model_update")
    )
    builder.Connect(calibration.GetOutputPort("calibration_active"), parts.controller.GetInputPort("hold"))
    if parts.docking is not None:
        builder.Connect(calibration.GetOutputPort("calibration_active"), parts.docking.GetInputPort("hold"))
    # The controller holds at ramp_start while the run is active; the run's offset from there is added to
    # the ramp (exactly zero once it is done): the station takes the run's command, then the controller's,
    # with no Python per step.
    handover = builder.AddNamedSystem("command_handover", Adder(2, 6))
    builder.Connect(parts.ramp.get_output_port(), handover.get_input_port(0))
    builder.Connect(calibration.GetOutputPort("limb_length_command_offset"), handover.get_input_port(1))
    parts.command_source = handover.get_output_port()
    return calibration


def add_fault_monitor(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, **limits):
    """The fault monitor on a window of the samples of its check period (``fault_monitor.enabled``).

    ``limits``: passed to ``ResolvedRun.monitor_limits`` (``calibration_on_demand``).
    """
    scenario = run.scenario
    if not scenario.fault_monitor.enabled:
        return None
    sample_period = 1.0 / run.station.sensors.sample_rate
    check_period = scenario.controller.command_period if run.hardware else scenario.controller.period
    samples = round(check_period / sample_period)
    if samples < 1 or abs(samples * sample_period - check_period) > 1e-9 * check_period:
        raise ValueError(
            f"the fault monitor checks every {check_period!r} s, which must be a whole number of sensor"
            f" samples ({sample_period!r} s)"
        )
    monitor = parts.monitor = builder.AddSystem(
        FaultMonitor(run.geometry, run.monitor_limits(check_period, **limits), check_period, samples)
    )
    parts.samples = samples
    parts.window = add_sample_window(builder, parts.lengths, parts.forces, parts.command_source, sample_period, samples)
    inputs = {
        "limb_samples": parts.window,
        "fk_status": parts.fk.GetOutputPort("fk_status"),
        "X_BP": parts.fk.GetOutputPort("X_BP"),
        "external_wrench": parts.external,
        "station_status": parts.station.GetOutputPort("station_status"),
        "intention": parts.intention.GetOutputPort("intention"),
        "controller_status": parts.controller.GetOutputPort("controller_status"),
    }
    for name, port in inputs.items():
        builder.Connect(port, monitor.GetInputPort(name))
    if parts.operator is not None and parts.operator.HasOutputPort("reenable"):
        builder.Connect(parts.operator.GetOutputPort("reenable"), monitor.GetInputPort("reenable"))
    else:
        builder.ConnectInput("reenable", monitor.GetInputPort("reenable"))
    builder.Connect(monitor.GetOutputPort("fault_status"), parts.controller.GetInputPort("fault_status"))
    return monitor


def add_docking_window(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts) -> None:
    """The docking law's samples: the mean of its period's.

    The monitor's window serves when it spans that period (the simulated
    station); on hardware it holds one sample (the monitor checks each as it
    comes) and without a monitor there is none: the law gets its own.
    """
    docking = parts.docking
    if docking is None or not docking.HasInputPort("limb_samples"):
        return
    window = parts.window
    if parts.samples != parts.docking_window:
        sample_period = 1.0 / run.station.sensors.sample_rate
        window = add_sample_window(
            builder,
            parts.lengths,
            parts.forces,
            parts.command_source,
            sample_period,
            parts.docking_window,
            name="docking",
        )
    builder.Connect(window, docking.GetInputPort("limb_samples"))
    builder.Connect(parts.fk.GetOutputPort("limb_forces_sampled"), docking.GetInputPort("limb_forces_sampled"))


def add_operator(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, *, with_operator: bool) -> None:
    """The operator at the handle (the simulated one unless given); without: the station's push exported."""
    station = parts.station
    if not with_operator:
        if not run.hardware:
            builder.ExportInput(station.GetInputPort("external_wrench"), "external_wrench")
        return
    if parts.operator is None:
        parts.operator = builder.AddSystem(make_simulated_operator(run))
    operator = parts.operator
    who = f"the {operator.get_name().replace('_', ' ')}"
    builder.Connect(
        require_station_port(station, "platform_pose_true", needed_by=who),
        operator.GetInputPort("platform_pose_true"),
    )
    builder.Connect(
        operator.GetOutputPort("external_wrench"),
        require_station_port(station, "external_wrench", needed_by=who, output=False),
    )


def add_loggers(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, *, with_operator: bool) -> None:
    """``log_<signal>`` for each of ``LOGGED_SIGNALS`` the diagram has, every ``log_period`` (no truth on hardware)."""
    named = parts.named()
    if with_operator:
        named[parts.operator.get_name()] = parts.operator
    for name, (system_name, port_name, truth) in LOGGED_SIGNALS.items():
        system = named.get(system_name)
        if truth and run.hardware:
            continue
        if name == "wrench_estimated":
            port = parts.external  # dynamic_compensation's, or gravity_compensation's when that is disabled
        elif system is None or (system is parts.station and not system.HasOutputPort(port_name)):
            continue  # not in this diagram (e.g. contact_wrench_true: only with a mating fixture)
        else:
            port = system.GetOutputPort(port_name)
        LogVectorOutput(port, builder, run.scenario.log_period).set_name(f"log_{name}")


def add_limb_logs(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts) -> None:
    """The limb log: every sensor sample as the encoders and load cells read it (simulated station only).

    What a machine's status stream carries; the hardware path records the statuses themselves.
    """
    if run.hardware:
        return
    period = 1.0 / run.station.sensors.sample_rate
    LogVectorOutput(parts.lengths, builder, period).set_name("limb_log_lengths")
    LogVectorOutput(parts.forces, builder, period).set_name("limb_log_forces")
    if parts.calibration is not None:
        progress = parts.calibration.GetOutputPort("calibration_progress")
        LogVectorOutput(progress, builder, period).set_name("limb_log_calibration")


def add_markers(builder: DiagramBuilder, run: ResolvedRun, parts: AlignmentParts, meshcat: Meshcat) -> None:
    """Meshcat: the operator point and pivot on the estimated pose, and the estimated external wrench."""
    from spft_drake.visualization.meshcat_points import add_operator_frame_markers
    from spft_drake.visualization.meshcat_wrench import add_wrench_arrow

    visualization = run.scenario.station.visualization
    X_BP = parts.fk.GetOutputPort("X_BP")
    add_operator_frame_markers(
        builder,
        meshcat,
        X_BP,
        parts.controller.GetOutputPort("pivot"),
        run.operator_point.copy(),
        publish_period=visualization.publish_period,
    )
    add_wrench_arrow(
        builder,
        meshcat,
        parts.external,
        X_BP,
        name="external_wrench_estimated",
        rgba=(0.1, 0.4, 0.95, 1.0),
        newtons_per_meter=visualization.newtons_per_meter,
        publish_period=visualization.publish_period,
    )
