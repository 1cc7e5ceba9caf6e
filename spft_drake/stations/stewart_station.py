"""``MakeStewartStation``: the simulated Stewart platform with its limb sensors.

The station is the plant side of a diagram (docs/architecture.md). Its ports are the
station contract (``spft_drake.stations.contract``: the limb-length command
in; encoder readings, load-cell readings and ``station_status`` out), which
the hardware station (``spft_drake.hardware.hardware_station``) has too; here
``station_status`` is a constant (fresh, never stopped).

Simulation-only ports (absent on hardware; estimators and controllers must
not read them, only tests, evaluation and visualisation):

- in ``external_wrench`` (9): ``[F_B, M_B, p_PoQ_P]``, a force and couple
  (expressed in B) applied at point Q of the platform's rigid system (given
  in P): the operator's hand, a hanging load. Unconnected means none.
- out ``platform_pose_true`` (6): q = [x, y, z, alpha, beta, gamma] of P in B.
- out ``external_wrench_true`` (6): that load as [F; M] at o1 in P.
- out ``limb_lengths_true``, ``limb_forces_true`` (6 each): what ideal sensors
  would read (rod-tip axial force, tension positive).
- out ``actuator_forces_true`` (6): axial actuator force, tension positive.
- out ``plant_state``: the MultibodyPlant state [q; v].
- out ``query_object``: SceneGraph's query object.

Cost per step on top of the plant (``benchmarks/bench_station.py``): one
Python call per sensor sample (``readout.StewartPlantIO``); the measured
ports are discrete state, so reading them runs no Python. Each ``*_true``
port runs Python only when evaluated (log them at a coarse period), and the
external wrench is converted only when its input changes.

The plant's output ports are unsampled by default (``plant_config:
use_sampled_output_ports: false`` in ``diagrams/station.yaml``): it steps in
a discrete update, after which Drake asks no Python system for witness
functions (docs/drake.md, section Unsampled output ports); the sensors read the same either way. With it,
``contact_wrench_true`` (the plant's contact results, which no C++ hold
keeps) is the contact of the step the plant takes from the state it is read
at, one step after a sampled plant's.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, Multiplexer

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import FkStatus, forward_kinematics, inverse_kinematics
from spft_drake.errors import SpftInputError
from spft_drake.multibody.leg_statics import actuator_force_from_tip, gravity_wrench, static_tip_forces
from spft_drake.multibody.plant import (
    add_stewart_platform,
    find_stewart_model,
    platform_transform,
    set_configuration,
    set_default_configuration,
)
from spft_drake.stations.contract import (
    SIMULATED_STATION_STATUS,
)
from spft_drake.stations.limb_sensors import LimbSensorConfig
from spft_drake.stations.machine import Machine, resolve_machine
from spft_drake.stations.readout import StewartPlantIO, add_plant_signals, add_truth_signals
from spft_drake.stations.scenario import StationScenario


def nominal_geometry(scenario: StationScenario) -> PlatformGeometry:
    """The geometry the estimator is told (the machine's; see ``resolve_machine``)."""
    return resolve_machine(scenario).nominal


def as_built_geometry(scenario: StationScenario) -> PlatformGeometry:
    """The simulated machine's geometry: nominal plus the seeded joint-centre draw."""
    return resolve_machine(scenario).as_built


def as_built_sensor_config(scenario: StationScenario) -> LimbSensorConfig:
    """The sensor figures with the seeded as-built offset and gain draws added."""
    return resolve_machine(scenario).sensors


def initial_pose(scenario: StationScenario) -> np.ndarray:
    return resolve_machine(scenario).initial_pose


def settled_pose(machine: Machine) -> np.ndarray:
    """Where the platform rests when the legs are commanded to the initial pose.

    The in-plant PD holds each leg at ``l = l_cmd + f_act / kp`` (tension
    positive ``f_act``), so under its load the platform sits a few tens of
    micrometres below the commanded pose. Starting the simulation there, at
    rest, avoids a start-up transient of several hundred newtons in the load
    cells while the legs take up the weight.
    """
    geometry, kp = machine.as_built, machine.multibody.leg.kp
    q_cmd = machine.initial_pose
    load = gravity_wrench(machine.mass, machine.barycenter, q_cmd, geometry.gravity)
    f_actuator = actuator_force_from_tip(geometry, q_cmd, static_tip_forces(geometry, q_cmd, load))
    fk = forward_kinematics(geometry, inverse_kinematics(geometry, q_cmd) + f_actuator / kp, q_cmd)
    return fk.pose if fk.status in (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE) else q_cmd


def resting_truth(machine: Machine):
    """(limb lengths, rod-tip forces) of the platform resting at ``settled_pose``, from statics."""
    geometry = machine.as_built
    q = settled_pose(machine)
    load = gravity_wrench(machine.mass, machine.barycenter, q, geometry.gravity)
    return inverse_kinematics(geometry, q), static_tip_forces(geometry, q, load)


def MakeStewartStation(
    scenario: StationScenario,
    *,
    machine: Machine | None = None,
    meshcat: Meshcat | None = None,
) -> Diagram:
    """Build the simulated station (see the module docstring for its ports).

    Args:
        scenario: What to build (``load_scenario``).
        machine: The scenario's machine, when the caller resolved it already
            (``resolve_machine(scenario)``).
        meshcat: If given, the platform and the true external wrench are drawn
            there (``add_wrench_arrow`` draws more wrenches, e.g. an estimate).

    Returns:
        The Diagram, named ``stewart_station``. Its plant is the subsystem
        named ``plant``; its default Context has the platform assembled at the
        scenario's initial pose, at rest.
    """
    config = scenario.plant_config
    if not config.time_step > 0 or config.discrete_contact_approximation != "sap":
        raise ValueError("the station needs a discrete SAP plant (plant_config: time_step > 0, sap): see docs/drake.md")
    machine = machine or resolve_machine(scenario)
    builder = DiagramBuilder()
    plant, scene_graph, model = _add_plant(builder, config, machine)
    add_command_input(builder, plant, model, machine.as_built)
    io = add_sensors(builder, scenario, machine, plant, model, initial_truth=resting_truth(machine))
    builder.Connect(io.GetOutputPort("applied_spatial_forces"), plant.get_applied_spatial_force_input_port())
    builder.ExportInput(io.GetInputPort("external_wrench"), "external_wrench")
    export_outputs(builder, plant, io)
    if machine.mating is not None:
        from spft_drake.multibody.mating import add_contact_wrench_readout

        contact = add_contact_wrench_readout(builder, plant, model.platform, io.GetOutputPort("platform_pose_true"))
        builder.ExportOutput(contact, "contact_wrench_true")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    if meshcat is not None:
        _add_meshcat(builder, scenario, machine, plant, scene_graph, io, meshcat)
    diagram = builder.Build()
    diagram.set_name("stewart_station")
    return diagram


def _add_plant(builder: DiagramBuilder, config, machine: Machine):
    """The as-built plant (and the mating fixture), at rest at the settled pose: (plant, scene graph, model)."""
    geometry = machine.as_built
    # The plant is generated from the platform file and its multibody data, for every run.
    platform_sdf, attachments = machine.sdf_texts()
    plant, scene_graph = AddMultibodyPlant(config, builder)
    # The plant's gravity is the model's (the platform file's, or the scenario's override).
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -geometry.gravity])
    model = add_stewart_platform(plant, geometry, platform_sdf=platform_sdf, attachments=attachments)
    if machine.mating is not None:
        from spft_drake.multibody.mating import add_mating_fixture

        # The bushings stand where the nominal machine's pins are at the seated pose.
        seated = machine.mating.seated_pose(machine.nominal.home_pose)
        add_mating_fixture(plant, model.platform, machine.mating, platform_transform(seated))
    plant.Finalize()
    check_plant_masses(plant, model, machine)
    set_default_configuration(plant, model, settled_pose(machine))
    return plant, scene_graph, model


def add_command_input(builder: DiagramBuilder, plant, model, geometry: PlatformGeometry, prefix: str = "") -> None:
    """``limb_length_command`` -> the legs' PD desired state [l_cmd; 0] (actuators in leg order).

    ``prefix`` goes before the exported port's and the added systems' names (several platforms in one diagram).
    """
    actuators = [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices(model.instance)]
    assert actuators == [j.name() for j in model.prismatic_joints], actuators
    mux = builder.AddNamedSystem(f"{prefix}desired_state_mux", Multiplexer([6, 6]))
    zero_rate = builder.AddNamedSystem(f"{prefix}zero_rate_command", ConstantVectorSource(np.zeros(6)))
    builder.Connect(zero_rate.get_output_port(), mux.get_input_port(1))
    builder.Connect(mux.get_output_port(), plant.get_desired_state_input_port(model.instance))
    if geometry.has_encoder_offsets:
        # The machine's servo closes on its encoder, which reads the length plus its offset: it holds
        # the leg at the command minus that offset (two C++ primitives, no Python in the step).
        offset = builder.AddNamedSystem(f"{prefix}encoder_offset", ConstantVectorSource(-geometry.encoder_offsets))
        servo = builder.AddNamedSystem(f"{prefix}servo_target", Adder(2, 6))
        builder.Connect(offset.get_output_port(), servo.get_input_port(1))
        builder.Connect(servo.get_output_port(), mux.get_input_port(0))
        builder.ExportInput(servo.get_input_port(0), f"{prefix}limb_length_command")
    else:
        builder.ExportInput(mux.get_input_port(0), f"{prefix}limb_length_command")


def add_sensors(
    builder: DiagramBuilder,
    scenario: StationScenario,
    machine: Machine,
    plant,
    model,
    *,
    initial_truth=None,
    prefix: str = "",
) -> StewartPlantIO:
    """The limb sensors and the truth of one platform (``StewartPlantIO``), with the scenario's faults.

    Its ``external_wrench`` input and ``applied_spatial_forces`` output are
    left for the caller to connect. ``initial_truth``: (lengths, forces) the
    first sample reads (None: the plant's signals at initialization).
    """
    # One Python system for the sensors (sampled), the truth (on demand) and the external load: see
    # StewartPlantIO for why one. Its readings [lengths, forces, count] are split in C++.
    geometry = machine.as_built
    faults = None
    if scenario.faults:
        from spft_drake.stations.faults import SensorFaults

        faults = SensorFaults(
            scenario.faults,
            1.0 / machine.sensors.sample_rate,
            machine.sensors.encoder_resolution,
            lambda q: inverse_kinematics(geometry, q),
        )
    io = builder.AddSystem(
        StewartPlantIO(
            plant,
            model,
            machine.sensors,
            initial_truth=initial_truth,
            faults=faults,
            encoder_offset=geometry.encoder_offsets,
        )
    )
    if prefix:
        io.set_name(f"{prefix}{io.get_name()}")
    builder.Connect(add_plant_signals(builder, plant), io.GetInputPort("plant_signals"))
    builder.Connect(add_truth_signals(builder, plant), io.GetInputPort("truth_signals"))
    builder.Connect(plant.get_reaction_forces_output_port(), io.GetInputPort("reaction_forces"))
    return io


#: The truth ports of one platform a station exports (``StewartPlantIO``'s outputs of the same names).
PLATFORM_TRUTH_PORTS = (
    "platform_pose_true",
    "external_wrench_true",
    "limb_lengths_true",
    "limb_forces_true",
    "actuator_forces_true",
)


def export_outputs(builder: DiagramBuilder, plant, io, prefix: str = "", truth=PLATFORM_TRUTH_PORTS) -> None:
    """One platform's contract outputs (the readings split in C++, a constant status) and its ``truth`` ports."""
    split = builder.AddNamedSystem(f"{prefix}limb_readings_split", Demultiplexer([6, 6, 1]))
    builder.Connect(io.GetOutputPort("limb_readings_measured"), split.get_input_port())
    builder.ExportOutput(split.get_output_port(0), f"{prefix}limb_lengths_measured")
    builder.ExportOutput(split.get_output_port(1), f"{prefix}limb_forces_measured")
    # What the hardware station's watchdog reports, here a constant: a C++ source, no cost per step.
    status = builder.AddNamedSystem(f"{prefix}station_status", ConstantVectorSource(SIMULATED_STATION_STATUS))
    builder.ExportOutput(status.get_output_port(), f"{prefix}station_status")
    for name in truth:
        builder.ExportOutput(io.GetOutputPort(name), f"{prefix}{name}")


def _add_meshcat(builder: DiagramBuilder, scenario: StationScenario, machine: Machine, plant, scene_graph, io, meshcat):
    """Meshcat: the plant's illustration, the pins' contact forces (with a fixture), the true external wrench."""
    from spft_drake.visualization.meshcat_wrench import add_wrench_arrow

    visualization = scenario.visualization
    params = MeshcatVisualizerParams(role=Role.kIllustration, publish_period=visualization.publish_period)
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    if machine.mating is not None:
        from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

        # The pins' contact forces as arrows (Drake's contact visualizer), at the wrench arrows' scale.
        contact_params = ContactVisualizerParams(
            publish_period=visualization.publish_period,
            newtons_per_meter=visualization.newtons_per_meter,
        )
        ContactVisualizer.AddToBuilder(builder, plant, meshcat, contact_params)
    add_wrench_arrow(
        builder,
        meshcat,
        io.GetOutputPort("external_wrench_true"),
        io.GetOutputPort("platform_pose_true"),
        name="external_wrench_true",
        rgba=(0.9, 0.1, 0.1, 1.0),
        newtons_per_meter=visualization.newtons_per_meter,
        publish_period=visualization.publish_period,
    )


def station_plant(station: Diagram):
    """The station's MultibodyPlant (simulation only)."""
    return station.GetSubsystemByName("plant")


def set_station_pose(station: Diagram, context, scenario: StationScenario, q) -> None:
    """Assemble the simulated platform at pose q, at rest, in a station Context."""
    plant = station_plant(station)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetVelocities(plant_context, np.zeros(plant.num_velocities()))
    set_configuration(plant, plant_context, find_stewart_model(plant, resolve_machine(scenario).as_built), q)


def rigid_system_mass(scenario: StationScenario) -> tuple[float, np.ndarray]:
    """Mass (kg) and barycenter (m, in P) of platform + fixtures + payloads, from the data files."""
    machine = resolve_machine(scenario)
    return machine.mass, machine.barycenter


def check_plant_masses(plant, model, machine: Machine, *, tolerance: float = 1e-9) -> None:
    """The plant's moving rigid system must weigh what the platform and multibody files say.

    Raises:
        SpftInputError: naming both files when they disagree.
    """
    context = plant.CreateDefaultContext()
    bodies = [model.platform] + [plant.get_body(b) for m in model.attachments for b in plant.GetBodyIndices(m)]
    mass = sum(b.get_mass(context) for b in bodies)
    if abs(mass - machine.mass) > tolerance * max(1.0, machine.mass):
        g = machine.nominal.gravity
        raise SpftInputError(
            f"the simulated plant's moving rigid system weighs {mass * g:.2f} N but {machine.nominal.source} with"
            f" {machine.nominal.multibody} gives {machine.weight:.2f} N (g = {g:g}): make the two files agree",
            path=machine.nominal.source,
            field="platform.mass",
        )
