"""``build_cooperative_diagram``: the cooperative station, one estimator chain per platform, one motion law.

Per platform (its ports prefixed with its name): forward kinematics (its
forces averaged over ``force_samples``), ``G f`` and its own gravity
compensation. Then ``cooperative_wrench`` (the push at the operator point and
the internal wrench), the push less the moving assembly's inertia (on the
servo model's motion, ``systems.servo_motion``), one intention recogniser and
one alignment controller on the first platform's frame (its box shrunk so
that every platform stays in its own), and ``cooperative_commander``, which
commands every platform, through a 1 kHz ramp each, on the same tick.
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    LinearSystem,
    LogVectorOutput,
    MatrixGain,
    Multiplexer,
)

from spft_drake.alignment.calibration_first import design_identification
from spft_drake.cooperative.scenario import ResolvedCooperativeRun, monitor_limits
from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import GravityModel
from spft_drake.core.platform_modes import skew
from spft_drake.hardware.cooperative_station import MakeCooperativeHardwareStation
from spft_drake.stations.cooperative_station import MakeCooperativeStation
from spft_drake.systems.alignment_controller import AlignmentController
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.cooperative_commander import CooperativeCommander
from spft_drake.systems.cooperative_wrench import CooperativeWrenchSystem
from spft_drake.systems.dynamic_compensation import DynamicCompensationSystem, history_length, setpoint_history
from spft_drake.systems.fault_monitor import FaultMonitor, add_sample_window
from spft_drake.systems.forward_kinematics import ForwardKinematicsSystem, add_force_average
from spft_drake.systems.gravity_compensation import GRAVITY_MODEL_SIZE, GravityCompensationSystem
from spft_drake.systems.intention_recognition import IntentionRecognitionSystem
from spft_drake.systems.pair_safety import FirstFault
from spft_drake.systems.servo_motion import servo_motion
from spft_drake.systems.simulated_operator import SimulatedOperator
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem
from spft_drake.visualization.meshcat_wrench import add_wrench_arrow

#: What a run logs: name -> (the system that gives it, its output port).
LOGGED = {
    "component_pose_true": ("station", "component_pose_true"),
    "internal_wrench_true": ("station", "internal_wrench_true"),
    "external_wrench_true": ("station", "external_wrench_true"),
    "component_pose": ("cooperative_wrench", "component_pose"),
    "push": ("cooperative_wrench", "push"),
    "push_std": ("cooperative_wrench", "push_std"),
    "internal_wrench": ("cooperative_wrench", "internal_wrench"),
    "internal_wrench_std": ("cooperative_wrench", "internal_wrench_std"),
    "corrections": ("cooperative_commander", "corrections"),
    "intention": ("intention", "intention"),
    "controller_status": ("controller", "controller_status"),
    "push_compensated": ("dynamics", "external_wrench"),
    "fault_status": ("safety", "fault_status"),
    "faulted_platform": ("safety", "faulted_platform"),
}


@dataclass
class CooperativeParts:
    """The subsystems ``build_cooperative_diagram`` adds, by role."""

    station: object = None
    fk: list = field(default_factory=list)
    gravity: list = field(default_factory=list)
    cooperative_wrench: object = None
    intention: object = None
    controller: object = None
    cooperative_commander: object = None
    operator: object = None
    ramps: list = field(default_factory=list)
    push: object = None  # the push the intention reads: at the first platform's o1, in its P
    dynamics: object = None
    monitors: list = field(default_factory=list)
    safety: object = None


def design_gravity_model(run: ResolvedCooperativeRun, k: int) -> GravityModel:
    """Platform k's own gravity model (platform and fixtures, no component), fitted to its design data:
    what a noise-free calibration of that platform (18 poses) before the component was mounted identifies."""
    machine = run.cell.machines[k]
    geometry = machine.nominal
    poses = np.asarray(calibration_poses(geometry, 18), dtype=float)
    kind = run.scenario.gravity_model
    return design_identification(geometry, machine.weight, machine.barycenter, poses, kind).model


def build_cooperative_diagram(
    run: ResolvedCooperativeRun,
    *,
    meshcat: Meshcat | None = None,
    with_operator: bool = True,
    internal_loop: bool | None = None,
    lcm=None,
) -> Diagram:
    """Wire the cooperative alignment diagram (see the module docstring), named ``cooperative_alignment``.

    With ``scenario.hardware`` the station is the machines' (``MakeCooperativeHardwareStation`` on
    ``scenario.drivers``): no simulated hand, no truth logged, the markers on the estimated component pose,
    the motion law watching the cell's station status (``hardware.cooperative_station.AllStations``: it starts
    in a protective stop, and any machine not OK stops it, as every machine holds), and a ``reenable`` input
    (the motion law's and every fault monitor's: at start once the machines report, a rising edge clears
    what is no longer there).

    Args:
        with_operator: The simulated operator pushes the component (False: the station's ``external_wrench`` is
            the diagram's input). Not on hardware.
        internal_loop: Run the internal-wrench loop; None: as the scenario says.
        lcm: On hardware, one bus for every machine (e.g. ``memq://`` with fake hardware in the process), or one
            per platform; None: each driver's own.
    """
    builder = DiagramBuilder()
    parts = CooperativeParts()
    hardware = run.scenario.hardware
    if hardware:
        stations = [placed.station for placed in run.cell.scenario.platforms]
        cell = MakeCooperativeHardwareStation(stations, list(run.names), list(run.scenario.drivers), lcm=lcm)
    else:
        cell = MakeCooperativeStation(run.cell, meshcat=meshcat)
    station = parts.station = builder.AddSystem(cell)
    _add_estimators(builder, run, parts)
    _add_motion(builder, run, parts, internal_loop)
    _add_safety(builder, run, parts)
    if hardware:
        # The cell's station status for the motion law: a machine not OK stops them all, the start waits for all.
        builder.Connect(station.GetOutputPort("station_status"), parts.controller.GetInputPort("station_status"))
        builder.ExportInput(parts.controller.GetInputPort("reenable"), "reenable")
        for monitor in parts.monitors:
            builder.ConnectInput("reenable", monitor.GetInputPort("reenable"))
    elif with_operator:
        _add_operator(builder, run, parts)
    else:
        builder.ExportInput(station.GetInputPort("external_wrench"), "external_wrench")
    if meshcat is not None:
        _add_markers(builder, run, parts, meshcat)
    for name, (owner, port) in LOGGED.items():
        if getattr(parts, owner) is None or (hardware and name.endswith("_true")):
            continue  # no fault monitor; no truth on machines
        logger = LogVectorOutput(getattr(parts, owner).GetOutputPort(port), builder, run.scenario.log_period)
        logger.set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name("cooperative_alignment")
    return diagram


def _add_estimators(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts) -> None:
    scenario, station = run.scenario, parts.station
    sensors = [m.sensors for m in run.cell.machines]
    # Each solve's forces average force_samples samples, each with its own noise.
    scale = 1.0 / np.sqrt(scenario.estimator.forward_kinematics.force_samples)
    noise = [(scale * s.load_cell_noise_std, scale * s.load_cell_common_noise_std) for s in sensors]
    cooperative = parts.cooperative_wrench = builder.AddSystem(
        CooperativeWrenchSystem(run.layout, list(run.names), list(run.geometries), run.operator_point, noise)
    )
    for k, (name, geometry) in enumerate(zip(run.names, run.geometries, strict=True)):
        fk = builder.AddNamedSystem(
            f"{name}.forward_kinematics", ForwardKinematicsSystem(geometry, scenario.estimator.forward_kinematics)
        )
        wrench = builder.AddNamedSystem(f"{name}.wrench_estimation", WrenchEstimationSystem(geometry))
        gravity = builder.AddNamedSystem(
            f"{name}.gravity_compensation",
            GravityCompensationSystem(
                design_gravity_model(run, k), scenario.estimator.gravity_compensation, geometry=geometry
            ),
        )
        builder.Connect(
            station.GetOutputPort(f"{name}.limb_lengths_measured"), fk.GetInputPort("limb_lengths_measured")
        )
        forces = station.GetOutputPort(f"{name}.limb_forces_measured")
        builder.Connect(forces, fk.GetInputPort("limb_forces_measured"))
        fk_config = scenario.estimator.forward_kinematics
        average = add_force_average(builder, forces, fk_config, 1.0 / sensors[k].sample_rate, f"{name}.force_average")
        if average is not None:
            builder.Connect(average, fk.GetInputPort("limb_forces_average"))
        builder.Connect(fk.GetOutputPort("X_BP"), wrench.GetInputPort("X_BP"))
        builder.Connect(fk.GetOutputPort("limb_forces_sampled"), wrench.GetInputPort("limb_forces_measured"))
        builder.Connect(wrench.GetOutputPort("raw_wrench"), gravity.GetInputPort("raw_wrench"))
        builder.Connect(fk.GetOutputPort("X_BP"), gravity.GetInputPort("X_BP"))
        builder.Connect(gravity.GetOutputPort("external_wrench"), cooperative.GetInputPort(f"{name}.external_wrench"))
        builder.Connect(fk.GetOutputPort("X_BP"), cooperative.GetInputPort(f"{name}.X_BP"))
        parts.fk.append(fk)
        parts.gravity.append(gravity)


def _add_motion(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts, internal_loop) -> None:
    scenario = run.scenario
    config = scenario.controller
    intention = parts.intention = builder.AddSystem(
        IntentionRecognitionSystem(scenario.estimator.intention, operator_point=run.in_leader(run.operator_point))
    )
    controller = parts.controller = builder.AddSystem(
        AlignmentController(run.leader_geometry, config, run.start_setpoints[0].copy(), pivot=run.in_leader(run.pivot))
    )
    builder.Connect(intention.GetOutputPort("intention"), controller.GetInputPort("intention"))
    builder.Connect(parts.fk[0].GetOutputPort("fk_status"), controller.GetInputPort("fk_status"))
    substeps = round(config.period / config.command_period)
    loop = scenario.internal_wrench
    if internal_loop is not None:
        loop = dataclasses.replace(loop, enabled=internal_loop)
    commander = parts.cooperative_commander = builder.AddSystem(
        CooperativeCommander(
            run.layout, list(run.names), list(run.geometries), run.start_setpoints[0], config.period, substeps, loop
        )
    )
    builder.Connect(controller.GetOutputPort("pose_setpoint"), commander.GetInputPort("pose_setpoint"))
    builder.Connect(
        parts.cooperative_wrench.GetOutputPort("internal_wrench"), commander.GetInputPort("internal_wrench")
    )
    builder.Connect(controller.GetOutputPort("controller_status"), commander.GetInputPort("controller_status"))
    context = commander.CreateDefaultContext()
    for name in run.names:
        start = commander.GetOutputPort(f"{name}.limb_length_command").Eval(context)
        ramp = builder.AddNamedSystem(f"{name}.command_ramp", command_ramp(start, config.command_period))
        builder.Connect(commander.GetOutputPort(f"{name}.limb_length_step"), ramp.get_input_port())
        builder.Connect(ramp.get_output_port(), parts.station.GetInputPort(f"{name}.limb_length_command"))
        parts.ramps.append(ramp)
    parts.push = _add_push_dynamics(builder, run, parts)
    builder.Connect(parts.push, intention.GetInputPort("external_wrench"))


def make_simulated_operator(run: ResolvedCooperativeRun) -> SimulatedOperator:
    """The simulated operator, pushing the component's handle towards its target (all in C and W)."""
    scenario = run.scenario
    return SimulatedOperator(
        scenario.operator.behaviour,
        run.target_pose.copy(),
        scenario.operator.handle_point,
        seed=scenario.operator.seed,
        start_time=scenario.operator.start_delay,
        operator_point_P=run.operator_point.copy(),
        pivot_P=run.pivot.copy(),
    )


def _add_operator(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts) -> None:
    operator = parts.operator = builder.AddSystem(make_simulated_operator(run))
    builder.Connect(parts.station.GetOutputPort("component_pose_true"), operator.GetInputPort("platform_pose_true"))
    builder.Connect(operator.GetOutputPort("external_wrench"), parts.station.GetInputPort("external_wrench"))


def _moved_to_origin(point, rows: int, block: int = 0) -> np.ndarray:
    """A (6 x rows) map: the 6-block ``block`` of a wrench vector, [f; m] at ``point`` (in C), as [f; m] at C's
    origin: m + point x f."""
    A = np.zeros((6, rows))
    A[:, 6 * block : 6 * block + 6] = np.eye(6)
    A[3:6, 6 * block : 6 * block + 3] = skew(point)
    return A


def _add_markers(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts, meshcat) -> None:
    """Meshcat: the estimated push at the operator point (green) and each attachment's internal force (orange,
    ten times longer per newton), drawn on the component's true pose; the plant is drawn by the station."""
    visualization = run.cell.scenario.visualization
    if run.scenario.hardware:
        pose = parts.cooperative_wrench.GetOutputPort("component_pose")
    else:
        pose = parts.station.GetOutputPort("component_pose_true")
    n = len(run.names)
    arrows = [("push", parts.cooperative_wrench.GetOutputPort("push"), _moved_to_origin(run.operator_point, 6))]
    internal = parts.cooperative_wrench.GetOutputPort("internal_wrench")
    for k, (name, c) in enumerate(zip(run.names, run.layout.attachments, strict=True)):
        arrows.append((f"internal_{name}", internal, _moved_to_origin(c, 6 * n, k)))
    for name, port, A in arrows:
        gain = builder.AddNamedSystem(f"{name}_at_component_origin", MatrixGain(A))
        builder.Connect(port, gain.get_input_port())
        push = name == "push"
        add_wrench_arrow(
            builder,
            meshcat,
            gain.get_output_port(),
            pose,
            name=name,
            rgba=(0.1, 0.7, 0.2, 1.0) if push else (0.95, 0.55, 0.1, 1.0),
            newtons_per_meter=visualization.newtons_per_meter * (1.0 if push else 0.1),
            publish_period=visualization.publish_period,
            min_force=5.0 if push else 1.0,
        )


def _add_safety(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts) -> None:
    """Each platform's fault monitor on its own sample window, and ``pair_safety`` to the motion law.

    The first platform's monitor also checks the push (the leader's wrench); the others check their limbs,
    FK and station only: their compensated wrench carries their share of the component, not a push.
    """
    scenario = run.scenario
    period = scenario.controller.period
    if not scenario.fault_monitor.enabled:
        return
    parts.safety = builder.AddSystem(FirstFault(list(run.names)))
    for k, (name, geometry) in enumerate(zip(run.names, run.geometries, strict=True)):
        sample_period = 1.0 / run.cell.machines[k].sensors.sample_rate
        samples = round(period / sample_period)
        monitor = builder.AddNamedSystem(
            f"{name}.fault_monitor", FaultMonitor(geometry, monitor_limits(run, k, period), period, samples)
        )
        station = parts.station
        window = add_sample_window(
            builder,
            station.GetOutputPort(f"{name}.limb_lengths_measured"),
            station.GetOutputPort(f"{name}.limb_forces_measured"),
            parts.ramps[k].get_output_port(),
            sample_period,
            samples,
            name=f"{name}.fault_monitor",
        )
        fk = parts.fk[k]
        inputs = {
            "limb_samples": window,
            "fk_status": fk.GetOutputPort("fk_status"),
            "X_BP": fk.GetOutputPort("X_BP"),
            "station_status": station.GetOutputPort(f"{name}.station_status"),
            "intention": parts.intention.GetOutputPort("intention"),
            "controller_status": parts.controller.GetOutputPort("controller_status"),
        }
        if k == 0:
            inputs["external_wrench"] = _filtered_push(builder, run, parts)
        for port_name, port in inputs.items():
            builder.Connect(port, monitor.GetInputPort(port_name))
        builder.Connect(monitor.GetOutputPort("fault_status"), parts.safety.GetInputPort(f"{name}.fault_status"))
        parts.monitors.append(monitor)
    builder.Connect(parts.safety.GetOutputPort("fault_status"), parts.controller.GetInputPort("fault_status"))


def _filtered_push(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts):
    """The leader's wrench through the intention's first-order filter (its time constant, at its period; C++).

    The push is the sum of several platforms' estimates, whose noise the component's length turns into
    tens of N m at the operator point: the monitor's overforce checks judge what the intention acts on.
    """
    intention = run.scenario.estimator.intention
    tau, h = intention.filter_time_constant, intention.sample_period
    a = 0.0 if tau == 0 else float(np.exp(-h / tau))
    eye = np.eye(6)
    gain = builder.AddNamedSystem("push_filter", LinearSystem(a * eye, (1.0 - a) * eye, eye, np.zeros((6, 6)), h))
    builder.Connect(parts.push, gain.get_input_port())
    return gain.get_output_port()


def _add_push_dynamics(builder: DiagramBuilder, run: ResolvedCooperativeRun, parts: CooperativeParts):
    """The leader's wrench less the inertial wrench of everything that moves with the component
    (``estimator.dynamic_compensation``): a single platform's dynamic compensation, with the assembly's mass,
    barycentre and inertia in the first platform's P (``assembly_in_leader``), on the motion of the servo model
    (``servo_model``: ``ResolvedCooperativeRun.servo_response`` driven by every platform's ramp, the legs'
    swing subtracted beside it) or else on the first platform's set-point. On machines the motion is taken
    the link's lag further back."""
    leader = parts.cooperative_wrench.GetOutputPort("leader_wrench")
    config = run.scenario.estimator.dynamic_compensation
    if not config.enabled:
        return leader
    mass, barycenter, inertia = run.assembly_in_leader()
    controller = run.scenario.controller
    # On machines the link adds its lag (fault_monitor.link_lag samples: the command out, the status back)
    # between the ramps' commands and the forces read.
    sample_period = 1.0 / run.cell.machines[0].sensors.sample_rate
    link = run.scenario.fault_monitor.link_lag * sample_period if run.scenario.hardware else 0.0
    config = dataclasses.replace(
        config,
        rotational_inertia=config.rotational_inertia or inertia.ravel().tolist(),
        legs=False,
        leg_own_inertia=0.0,
        delay=config.delay + link,
    )
    period = controller.period
    samples = history_length(config, period)
    dynamics = parts.dynamics = builder.AddNamedSystem(
        "push_dynamics", DynamicCompensationSystem(run.geometries[0], config, period, samples)
    )
    model = np.zeros(GRAVITY_MODEL_SIZE)
    model[:4] = [mass * run.geometries[0].gravity, *barycenter]
    source = builder.AddNamedSystem("assembly_mass", ConstantVectorSource(model))
    builder.Connect(source.get_output_port(), dynamics.GetInputPort("gravity_model"))
    builder.Connect(parts.fk[0].GetOutputPort("X_BP"), dynamics.GetInputPort("X_BP"))
    if not config.servo_model:
        history = builder.AddNamedSystem("setpoint_history", setpoint_history(run.start_setpoints[0], period, samples))
        builder.Connect(parts.controller.GetOutputPort("pose_setpoint"), history.get_input_port())
        builder.Connect(history.get_output_port(), dynamics.GetInputPort("setpoint_history"))
        builder.Connect(leader, dynamics.GetInputPort("external_wrench"))
        return dynamics.GetOutputPort("external_wrench")
    # The motion from the servo model on every platform's commands; the legs' swing subtracted too.
    n = len(run.names)
    commands = builder.AddNamedSystem("leg_commands", Multiplexer([6] * n))
    for k, ramp in enumerate(parts.ramps):
        builder.Connect(ramp.get_output_port(), commands.get_input_port(k))
    steps = round(config.delay / controller.command_period)
    motion = builder.AddSystem(
        servo_motion(run.servo_response(), run.start_setpoints[0], controller.command_period, steps)
    )
    builder.Connect(commands.get_output_port(), motion.get_input_port())
    split = builder.AddNamedSystem("servo_motion_parts", Demultiplexer([18, 6]))
    builder.Connect(motion.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), dynamics.GetInputPort("motion"))
    less_legs = builder.AddNamedSystem("push_less_legs", MatrixGain(np.hstack([np.eye(6), -np.eye(6)])))
    both = builder.AddNamedSystem("push_and_legs", Multiplexer([6, 6]))
    builder.Connect(leader, both.get_input_port(0))
    builder.Connect(split.get_output_port(1), both.get_input_port(1))
    builder.Connect(both.get_output_port(), less_legs.get_input_port())
    builder.Connect(less_legs.get_output_port(), dynamics.GetInputPort("external_wrench"))
    return dynamics.GetOutputPort("external_wrench")
