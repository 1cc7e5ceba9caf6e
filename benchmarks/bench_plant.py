"""What the benchmarks build the same way: the bare plant, a Python system that does nothing, the sampled plant."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.multibody.plant import add_stewart_platform, set_default_configuration
from spft_drake.stations.machine import resolve_machine
from spft_drake.stations.stewart_station import initial_pose


def bare_plant(scenario, add=None):
    """The plant (and SceneGraph) holding the scenario's initial pose, the PD's desired state fixed.

    Args:
        add: ``add(builder, plant, model, machine)``, called before the diagram is built (more systems).

    Returns:
        (diagram, context).
    """
    machine = resolve_machine(scenario)
    geometry = machine.as_built
    platform_sdf, attachments = machine.sdf_texts()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(scenario.plant_config, builder)
    model = add_stewart_platform(plant, geometry, platform_sdf=platform_sdf, attachments=attachments)
    plant.Finalize()
    q = initial_pose(scenario)
    set_default_configuration(plant, model, q)
    if add is not None:
        add(builder, plant, model, machine)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.get_desired_state_input_port(model.instance).FixValue(
        plant.GetMyMutableContextFromRoot(context), np.concatenate([inverse_kinematics(geometry, q), np.zeros(6)])
    )
    return diagram, context


class IdlePythonSystem(LeafSystem):
    """A Python system that does nothing: what its presence alone costs a step."""

    def __init__(self, name: str = "idle_python_system"):
        super().__init__()
        self.set_name(name)


def with_sampled_plant(station_scenario):
    """The station scenario with the plant's output ports sampled: the station before issue 19 made them unsampled."""
    config = copy.deepcopy(station_scenario.plant_config)
    config.use_sampled_output_ports = True
    return dataclasses.replace(station_scenario, plant_config=config)


class TickingPythonSystem(LeafSystem):
    """A Python system with a periodic update that does nothing, or reads one vector input (``size``)."""

    def __init__(self, period: float, size: int = 0):
        super().__init__()
        self._input = self.DeclareVectorInputPort("u", size) if size else None
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Tick)
        self.set_name("ticking_python_system")

    def _Tick(self, context, discrete_state):
        if self._input is not None:
            self._input.Eval(context)


def add_ticking(period: float, read_state: bool):
    """A ``bare_plant`` ``add``: a ``TickingPythonSystem`` at ``period``, reading the plant's state if asked."""

    def add(builder, plant, *_):
        system = builder.AddSystem(TickingPythonSystem(period, plant.num_multibody_states() if read_state else 0))
        if read_state:
            builder.Connect(plant.get_state_output_port(), system.get_input_port())

    return add
