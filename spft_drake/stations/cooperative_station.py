"""``MakeCooperativeStation``: two or more simulated Stewart platforms in one plant, carrying one component.

Each platform is a whole simulated station inside it (``stewart_station``'s
parts): its command input, its limb sensors and their faults, and the
station contract's ports, each name prefixed with the platform's
(``left.limb_length_command``, ``left.limb_lengths_measured``,
``left.limb_forces_measured``, ``left.station_status``), so that one
estimator and controller chain per platform reads its own ports only. The
component closes the loop between them (``multibody.component``).

Simulation-only ports: per platform ``<name>.platform_pose_true`` (P in its
B), ``<name>.limb_lengths_true``, ``<name>.limb_forces_true``,
``<name>.actuator_forces_true``; in ``external_wrench`` (9, the operator's
hand on the component: ``ComponentIO``); out ``component_pose_true``,
``attachment_wrenches_true``, ``internal_wrench_true``,
``external_wrench_true``, ``plant_state``, ``query_object``.

Before t = 0 the plant holds the start for ``settle_time``: the default
Context has the legs already loaded with the component's weight.
"""

import dataclasses

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder

from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.multibody.component import ComponentIO, ComponentModel, add_component
from spft_drake.multibody.plant import add_stewart_platform, set_default_configuration
from spft_drake.stations.cooperative_scenario import ResolvedCooperative
from spft_drake.stations.stewart_station import (
    PLATFORM_TRUTH_PORTS,
    add_command_input,
    add_sensors,
    check_plant_masses,
    export_outputs,
)

#: The truth ports each platform of a cooperative station exports (prefixed with its name): a single station's,
#: less the external wrench (the hand pushes the component, not a platform).
PLATFORM_TRUTH = tuple(p for p in PLATFORM_TRUTH_PORTS if p != "external_wrench_true")
#: The component's truth ports (``ComponentIO``).
COMPONENT_TRUTH = ("component_pose_true", "attachment_wrenches_true", "internal_wrench_true", "external_wrench_true")


def MakeCooperativeStation(run: ResolvedCooperative, *, meshcat: Meshcat | None = None) -> Diagram:
    """Build the cooperative station (see the module docstring for its ports), named ``cooperative_station``.

    Args:
        run: The resolved scenario (``load_cooperative_scenario``).
        meshcat: If given, the plant is drawn there.
    """
    builder = DiagramBuilder()
    plant, scene_graph, models, component = _add_plant(builder, run)
    for placed, machine, model in zip(run.scenario.platforms, run.machines, models, strict=True):
        prefix = f"{placed.name}."
        add_command_input(builder, plant, model, machine.as_built, prefix)
        io = add_sensors(builder, placed.station, machine, plant, model, prefix=prefix)
        export_outputs(builder, plant, io, prefix, truth=PLATFORM_TRUTH)
    component_io = builder.AddSystem(ComponentIO(plant, component))
    builder.Connect(plant.get_body_poses_output_port(), component_io.GetInputPort("body_poses"))
    builder.Connect(plant.get_reaction_forces_output_port(), component_io.GetInputPort("reaction_forces"))
    builder.Connect(component_io.GetOutputPort("applied_spatial_forces"), plant.get_applied_spatial_force_input_port())
    builder.ExportInput(component_io.GetInputPort("external_wrench"), "external_wrench")
    for name in COMPONENT_TRUTH:
        builder.ExportOutput(component_io.GetOutputPort(name), name)
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    if meshcat is not None:
        params = MeshcatVisualizerParams(
            role=Role.kIllustration, publish_period=run.scenario.visualization.publish_period
        )
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    diagram.set_name("cooperative_station")
    if run.scenario.settle_time > 0:
        _settle(diagram, plant, run)
    return diagram


def _add_plant(builder: DiagramBuilder, run: ResolvedCooperative):
    """(plant, scene graph, platform models, component model): every platform placed, the component held."""
    plant, scene_graph = AddMultibodyPlant(run.scenario.plant_config, builder)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -run.machines[0].as_built.gravity])
    models, nominal = [], []
    for placed, machine, X_WB, X_nominal in zip(
        run.scenario.platforms, run.machines, run.X_WB, run.X_WB_nominal, strict=True
    ):
        platform_sdf, attachments = machine.sdf_texts()
        model = add_stewart_platform(
            plant, machine.as_built, platform_sdf=platform_sdf, attachments=attachments, name=placed.name, X_WB=X_WB
        )
        models.append(model)
        # The component's attachments are laid out for the nominal bases and the drawing's home poses.
        nominal.append(dataclasses.replace(model, geometry=machine.nominal, X_WB=X_nominal))
    errors = [p.fixture_error if any(p.fixture_error) else None for p in run.scenario.platforms]
    component = add_component(plant, nominal, run.component, run.X_WC, misalignments=errors)
    plant.Finalize()
    for model, machine in zip(models, run.machines, strict=True):
        check_plant_masses(plant, model, machine)
        set_default_configuration(plant, model, machine.initial_pose)
    return plant, scene_graph, models, component


def _settle(diagram: Diagram, plant, run: ResolvedCooperative) -> None:
    """Hold the start (each platform commanded to its initial pose) for ``settle_time``; make that the default."""
    context = diagram.CreateDefaultContext()
    for placed, machine in zip(run.scenario.platforms, run.machines, strict=True):
        command = machine.nominal.readings_from_lengths(inverse_kinematics(machine.nominal, machine.initial_pose))
        diagram.GetInputPort(f"{placed.name}.limb_length_command").FixValue(context, command)
    Simulator(diagram, context).AdvanceTo(run.scenario.settle_time)
    plant.SetDefaultPositions(plant.GetPositions(plant.GetMyContextFromRoot(context)))


def component_model(station: Diagram) -> ComponentModel:
    """The station's component handles (simulation only)."""
    return station.GetSubsystemByName("component_io")._model
