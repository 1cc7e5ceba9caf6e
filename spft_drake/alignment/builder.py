"""``build_alignment_diagram``: station + estimator chain + calibration + controller (+ operator).

The estimator chain, the calibration run and the controller read only the
station port contract (``limb_lengths_measured``, ``limb_forces_measured``,
``station_status`` out; ``limb_length_command`` in). Only the simulated
operator, the loggers of truth signals and Meshcat read simulation-only ports.

``scenario.hardware`` picks the station: the simulated one, or the hardware
station over LCM (``spft_drake.hardware``) with exactly the contract ports.
Everything downstream is wired the same way on both.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, LogVectorOutput

from spft_drake import DIAGRAMS_DIR
from spft_drake.alignment.scenario import (
    AlignmentScenario,
    machine_of,
    named_pivots,
    operator_point,
    pivot_point,
    start_pose,
    target_pose,
)
from spft_drake.core.calibration_poses import calibration_poses, tour_duration
from spft_drake.core.fault_monitor import MonitorLimits, monitor_limits
from spft_drake.core.gravity import GravityModel, load_calibration
from spft_drake.errors import SpftInputError
from spft_drake.hardware.hardware_station import MakeHardwareStation
from spft_drake.multibody.plant import platform_transform
from spft_drake.stations.contract import require_station_port
from spft_drake.stations.machine import resolve_machine
from spft_drake.stations.stewart_station import (
    MakeStewartStation,
)
from spft_drake.systems.alignment_controller import AlignmentController
from spft_drake.systems.calibration_run import CalibrationRun
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.docking import DockingSystem
from spft_drake.systems.docking_operator import DockingOperator
from spft_drake.systems.dynamic_compensation import add_dynamic_compensation, with_model_inertia
from spft_drake.systems.fault_monitor import FaultMonitor, add_sample_window
from spft_drake.systems.forward_kinematics import ForwardKinematicsSystem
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

#: The operators a diagram may have (the logged signals of the others are left out).
OPERATOR_SYSTEMS = ("simulated_operator", "interactive_operator")


def component_centre(scenario: AlignmentScenario) -> np.ndarray:
    """Where the component is at the start, in B (m): its barycenter (the moving system's without payloads)."""
    pivots = named_pivots(scenario)
    centre = pivots["component"] if "component" in pivots else np.asarray(machine_of(scenario).barycenter, dtype=float)
    return platform_transform(start_pose(scenario)).multiply(centre)


def station_scenario(scenario: AlignmentScenario):
    """The station as built: with no calibration run it starts at the start pose."""
    if scenario.calibration.run:
        return scenario.station
    home = machine_of(scenario).home_pose
    return dataclasses.replace(scenario.station, initial_pose_offset=(start_pose(scenario) - home).tolist())


def planned_calibration_time(scenario: AlignmentScenario) -> float:
    """How long the calibration run takes (0 without one), s."""
    if not scenario.calibration.run:
        return 0.0
    geometry = machine_of(scenario).nominal
    timing = scenario.calibration.timing
    poses = calibration_poses(geometry, scenario.calibration.n_poses)
    moves = tour_duration(
        poses,
        machine_of(scenario).initial_pose,
        start_pose(scenario),
        timing.max_speed,
        timing.max_angular_speed,
        min_duration=timing.min_move_time,
    )
    per_pose = timing.settle_samples * timing.period + timing.average_samples * timing.period
    # A few samples of slack: the run waits for its first solvable measurement.
    return moves + len(poses) * per_pose + 10 * timing.period


def nominal_gravity_model(scenario: AlignmentScenario) -> GravityModel:
    """The rigid system's weight and barycenter from the design data: the model in force until calibrated."""
    machine = machine_of(scenario)
    return GravityModel(weight=machine.weight, barycenter=np.asarray(machine.barycenter, dtype=float))


def _calibration_file(scenario: AlignmentScenario) -> Path:
    path = Path(scenario.calibration.file)
    return path if path.is_absolute() else DIAGRAMS_DIR / path


def make_simulated_operator(scenario: AlignmentScenario):
    """The simulated operator of a scenario (simulation only: it reads ``platform_pose_true``).

    Docking (``docking.enabled``): the ``DockingOperator``, who leans on the handle along the
    insertion axis until the pins are seated.
    """
    if scenario.docking.enabled:
        machine = machine_of(scenario)
        return DockingOperator(
            scenario.docking_operator,
            machine.mating,
            machine.home_pose,
            scenario.operator.handle_point,
            start_time=planned_calibration_time(scenario) + scenario.operator.start_delay,
        )
    return SimulatedOperator(
        scenario.operator.behaviour,
        target_pose(scenario),
        scenario.operator.handle_point,
        seed=scenario.operator.seed,
        start_time=planned_calibration_time(scenario) + scenario.operator.start_delay,
        operator_point_P=operator_point(scenario),
        pivot_P=pivot_point(scenario),
    )


def fault_monitor_limits(
    scenario: AlignmentScenario, check_period: float, *, calibration_on_demand: bool = False
) -> MonitorLimits:
    """The fault monitor's numbers for a scenario: its config, the machine's ratings, the loop's speed caps.

    The torque limit is evaluated at the operator point; the controller's
    speed caps hold at a pivot, as far from o1 as the farthest one a person
    may pick (``named_pivots``).
    """
    machine = machine_of(scenario)
    sensors = scenario.station.sensors
    reach = max(float(np.linalg.norm(p)) for p in named_pivots(scenario).values())
    speeds = [(scenario.controller.admittance.max_speed, scenario.controller.admittance.max_angular_speed, reach)]
    if scenario.calibration.run or calibration_on_demand:
        speeds.append((scenario.calibration.timing.max_speed, scenario.calibration.timing.max_angular_speed))
    intention = scenario.estimator.intention
    return monitor_limits(
        scenario.fault_monitor,
        machine.nominal,
        sample_period=1.0 / sensors.sample_rate,
        check_period=check_period,
        resolution=sensors.encoder_resolution,
        encoder_noise=sensors.encoder_noise_std,
        speeds=speeds,
        force_threshold=intention.force_threshold,
        torque_threshold=intention.torque_threshold,
        leg_stiffness=machine.multibody.leg.kp or None,
        leg_damping=machine.multibody.leg.kd,
        hardware=scenario.hardware,
        load_cell_noise=sensors.load_cell_noise_std,
        torque_point=operator_point(scenario),
    )


def build_alignment_diagram(
    scenario: AlignmentScenario,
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
        scenario: What to build; ``scenario.hardware`` picks the station.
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
    hardware = scenario.hardware
    link = sorted({f.kind for f in scenario.station.faults if f.on_link})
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
    on_demand = calibration_on_demand and not scenario.calibration.run
    with_calibration = scenario.calibration.run or on_demand
    # The operator's own re-enable button (the interactive session's), or the diagram's input.
    operator_reenables = operator is not None and operator.HasOutputPort("reenable")
    # Resolved once (scenario -> machine -> diagram): the station, estimator, controller,
    # calibration run and operator all see the same platform.
    machine = machine_of(scenario)
    geometry = machine.nominal
    builder = DiagramBuilder()
    if operator is not None:
        builder.AddSystem(operator)
    station_part = station_scenario(scenario)
    if hardware:
        station = builder.AddSystem(MakeHardwareStation(station_part, scenario.driver, lcm=lcm))
    else:
        station = builder.AddSystem(
            MakeStewartStation(station_part, machine=resolve_machine(station_part), meshcat=meshcat)
        )

    fk_config = scenario.estimator.forward_kinematics
    if hardware:
        # On the machine the controller and the fault monitor check every command period: FK solves every
        # sample for them (the scenario's rate is the simulation's; the driver file leaves it alone).
        fk_config = dataclasses.replace(fk_config, sample_period=1.0 / station_part.sensors.sample_rate, offset=0.0)
    fk = builder.AddSystem(ForwardKinematicsSystem(geometry, fk_config))
    wrench = builder.AddSystem(WrenchEstimationSystem(geometry))
    if scenario.calibration.run:
        model = nominal_gravity_model(scenario)
    else:
        model = load_calibration(_calibration_file(scenario), geometry)
    gravity = builder.AddSystem(
        GravityCompensationSystem(model, scenario.estimator.gravity_compensation, geometry=geometry)
    )
    intention = builder.AddSystem(
        IntentionRecognitionSystem(scenario.estimator.intention, operator_point=operator_point(scenario))
    )
    # On hardware the protective stop is checked every command period (the motion law still runs every
    # controller period); the simulated station's status is constant, so checking it at the motion law's
    # rate costs no extra Python event per step.
    controller = builder.AddSystem(
        AlignmentController(
            geometry,
            scenario.controller,
            start_pose(scenario),
            status_period=scenario.controller.command_period if hardware else None,
            twist_acceleration=(
                (scenario.docking.max_acceleration, scenario.docking.max_angular_acceleration)
                if scenario.docking.enabled
                else None
            ),
            pivot=pivot_point(scenario),
        )
    )
    ramp_start = controller.GetOutputPort("limb_length_command").Eval(controller.CreateDefaultContext())
    ramp = builder.AddSystem(command_ramp(ramp_start, scenario.controller.command_period))
    builder.Connect(controller.GetOutputPort("limb_length_step"), ramp.get_input_port())

    lengths = station.GetOutputPort("limb_lengths_measured")
    forces = station.GetOutputPort("limb_forces_measured")
    builder.Connect(lengths, fk.GetInputPort("limb_lengths_measured"))
    builder.Connect(fk.GetOutputPort("X_BP"), wrench.GetInputPort("X_BP"))
    builder.Connect(forces, fk.GetInputPort("limb_forces_measured"))
    # The forces of the sample FK solved: each pose with the forces read with its lengths.
    builder.Connect(fk.GetOutputPort("limb_forces_sampled"), wrench.GetInputPort("limb_forces_measured"))
    builder.Connect(wrench.GetOutputPort("raw_wrench"), gravity.GetInputPort("raw_wrench"))
    builder.Connect(fk.GetOutputPort("X_BP"), gravity.GetInputPort("X_BP"))
    # What the intention (and the log and Meshcat) sees: gravity- and, when enabled, dynamically compensated.
    external = add_dynamic_compensation(
        builder, gravity, controller, fk, geometry, with_model_inertia(scenario.estimator.dynamic_compensation, machine)
    )
    builder.Connect(external, intention.GetInputPort("external_wrench"))
    docking = None
    if scenario.docking.enabled:
        from spft_drake.core.docking import DockingGeometry

        docking_window = round(scenario.controller.period * station_part.sensors.sample_rate)
        docking = builder.AddSystem(
            DockingSystem(
                scenario.docking,
                DockingGeometry.of(machine.mating, scenario.operator.handle_point),
                scenario.controller.period,
                platform=geometry,
                window=docking_window if docking_window > 1 else 0,
            )
        )
        builder.Connect(external, docking.GetInputPort("external_wrench"))
        builder.Connect(fk.GetOutputPort("X_BP"), docking.GetInputPort("X_BP"))
        builder.Connect(fk.GetOutputPort("fk_status"), docking.GetInputPort("fk_status"))
        builder.Connect(docking.GetOutputPort("twist_request"), controller.GetInputPort("twist_request"))
    builder.Connect(intention.GetOutputPort("intention"), controller.GetInputPort("intention"))
    builder.Connect(fk.GetOutputPort("fk_status"), controller.GetInputPort("fk_status"))
    builder.Connect(station.GetOutputPort("station_status"), controller.GetInputPort("station_status"))
    if operator_reenables:
        builder.Connect(operator.GetOutputPort("reenable"), controller.GetInputPort("reenable"))
    else:
        builder.ExportInput(controller.GetInputPort("reenable"), "reenable")
    if operator is not None and operator.HasOutputPort("stop_request"):
        builder.Connect(operator.GetOutputPort("stop_request"), controller.GetInputPort("stop_request"))
    else:
        builder.ExportInput(controller.GetInputPort("stop_request"), "stop_request")
    if operator is not None and operator.HasOutputPort("pivot_request"):
        builder.Connect(operator.GetOutputPort("pivot_request"), controller.GetInputPort("pivot_request"))

    command = station.GetInputPort("limb_length_command")
    command_source = ramp.get_output_port()
    if with_calibration:
        calibration = builder.AddSystem(
            CalibrationRun(
                geometry,
                scenario.calibration.timing,
                calibration_poses(geometry, scenario.calibration.n_poses),
                final_pose=start_pose(scenario),
                initial_pose=machine.initial_pose,
                gravity_model=scenario.calibration.gravity_model,
                command_reference=ramp_start,
                start_done=on_demand,
            )
        )
        builder.Connect(lengths, calibration.GetInputPort("limb_lengths_measured"))
        builder.Connect(forces, calibration.GetInputPort("limb_forces_measured"))
        builder.Connect(calibration.GetOutputPort("gravity_model_update"), gravity.GetInputPort("gravity_model_update"))
        builder.Connect(calibration.GetOutputPort("calibration_active"), controller.GetInputPort("hold"))
        if docking is not None:
            builder.Connect(calibration.GetOutputPort("calibration_active"), docking.GetInputPort("hold"))
        # The controller holds at ramp_start while the run is active; the run's offset from there is added to
        # the ramp (exactly zero once it is done): the station takes the run's command, then the controller's,
        # with no Python per step.
        handover = builder.AddNamedSystem("command_handover", Adder(2, 6))
        builder.Connect(ramp.get_output_port(), handover.get_input_port(0))
        builder.Connect(calibration.GetOutputPort("limb_length_command_offset"), handover.get_input_port(1))
        command_source = handover.get_output_port()
    builder.Connect(command_source, command)

    sample_period = 1.0 / station_part.sensors.sample_rate
    window, samples = None, 0
    if scenario.fault_monitor.enabled:
        check_period = scenario.controller.command_period if hardware else scenario.controller.period
        samples = round(check_period / sample_period)
        if samples < 1 or abs(samples * sample_period - check_period) > 1e-9 * check_period:
            raise ValueError(
                f"the fault monitor checks every {check_period!r} s, which must be a whole number of sensor"
                f" samples ({sample_period!r} s)"
            )
        monitor = builder.AddSystem(
            FaultMonitor(
                geometry,
                fault_monitor_limits(scenario, check_period, calibration_on_demand=on_demand),
                check_period,
                samples,
            )
        )
        window = add_sample_window(builder, lengths, forces, command_source, sample_period, samples)
        builder.Connect(window, monitor.GetInputPort("limb_samples"))
        builder.Connect(fk.GetOutputPort("fk_status"), monitor.GetInputPort("fk_status"))
        builder.Connect(fk.GetOutputPort("X_BP"), monitor.GetInputPort("X_BP"))
        builder.Connect(external, monitor.GetInputPort("external_wrench"))
        builder.Connect(station.GetOutputPort("station_status"), monitor.GetInputPort("station_status"))
        builder.Connect(intention.GetOutputPort("intention"), monitor.GetInputPort("intention"))
        builder.Connect(controller.GetOutputPort("controller_status"), monitor.GetInputPort("controller_status"))
        if operator_reenables:
            builder.Connect(operator.GetOutputPort("reenable"), monitor.GetInputPort("reenable"))
        else:
            builder.ConnectInput("reenable", monitor.GetInputPort("reenable"))
        builder.Connect(monitor.GetOutputPort("fault_status"), controller.GetInputPort("fault_status"))
    if docking is not None and docking.HasInputPort("limb_samples"):
        # The docking law reads the mean of its period's samples. The monitor's window serves when it
        # spans that period (the simulated station); on hardware it holds one sample (the monitor
        # checks each as it comes) and without a monitor there is none: the law gets its own.
        if samples != docking_window:
            window = add_sample_window(
                builder, lengths, forces, command_source, sample_period, docking_window, name="docking"
            )
        builder.Connect(window, docking.GetInputPort("limb_samples"))
        builder.Connect(fk.GetOutputPort("limb_forces_sampled"), docking.GetInputPort("limb_forces_sampled"))

    if with_operator:
        if operator is None:
            operator = builder.AddSystem(make_simulated_operator(scenario))
        who = f"the {operator.get_name().replace('_', ' ')}"
        builder.Connect(
            require_station_port(station, "platform_pose_true", needed_by=who),
            operator.GetInputPort("platform_pose_true"),
        )
        builder.Connect(
            operator.GetOutputPort("external_wrench"),
            require_station_port(station, "external_wrench", needed_by=who, output=False),
        )
    elif not hardware:
        builder.ExportInput(station.GetInputPort("external_wrench"), "external_wrench")

    for name, (system_name, port_name, truth) in LOGGED_SIGNALS.items() if with_loggers else ():
        if system_name in OPERATOR_SYSTEMS and not (with_operator and system_name == operator.get_name()):
            continue
        if truth and hardware:
            continue
        if system_name == "stewart_station" and not station.HasOutputPort(port_name):
            continue  # contact_wrench_true: only with a mating fixture
        if system_name == "fault_monitor" and not scenario.fault_monitor.enabled:
            continue
        if system_name == "docking" and docking is None:
            continue
        if name == "wrench_estimated":
            port = external  # dynamic_compensation's, or gravity_compensation's when that is disabled
        else:
            named = (
                station,
                fk,
                gravity,
                intention,
                controller,
                *([monitor] if scenario.fault_monitor.enabled else []),
                *([docking] if docking is not None else []),
            )
            system = {s.get_name(): s for s in named}.get(system_name)
            port = (operator if system is None else system).GetOutputPort(port_name)
        logger = LogVectorOutput(port, builder, scenario.log_period)
        logger.set_name(f"log_{name}")

    if with_loggers and not hardware:
        # The limb log: every sensor sample as the encoders and load cells read it (what a
        # machine's status stream carries; the hardware path records the statuses themselves).
        period = 1.0 / station_part.sensors.sample_rate
        LogVectorOutput(lengths, builder, period).set_name("limb_log_lengths")
        LogVectorOutput(forces, builder, period).set_name("limb_log_forces")
        if with_calibration:
            progress = calibration.GetOutputPort("calibration_progress")
            LogVectorOutput(progress, builder, period).set_name("limb_log_calibration")

    if meshcat is not None:
        from spft_drake.visualization.meshcat_points import add_operator_frame_markers
        from spft_drake.visualization.meshcat_wrench import add_wrench_arrow

        add_operator_frame_markers(
            builder,
            meshcat,
            fk.GetOutputPort("X_BP"),
            controller.GetOutputPort("pivot"),
            operator_point(scenario),
            publish_period=scenario.station.visualization.publish_period,
        )

        add_wrench_arrow(
            builder,
            meshcat,
            external,
            fk.GetOutputPort("X_BP"),
            name="external_wrench_estimated",
            rgba=(0.1, 0.4, 0.95, 1.0),
            newtons_per_meter=scenario.station.visualization.newtons_per_meter,
            publish_period=scenario.station.visualization.publish_period,
        )

    diagram = builder.Build()
    diagram.set_name("alignment")
    return diagram
