"""Real-time factor of the simulated station holding a pose (issue 3), against the bare plant.

    .venv/bin/python benchmarks/bench_station.py [--seconds 5] [--repeats 3]

Both hold the home pose of ``diagrams/station.yaml`` for the given simulated
time at the scenario's 1 ms step. "bare plant" is the MultibodyPlant (and
SceneGraph) with the PD desired state fixed: no readout, no sensors, no
external-wrench system. Prints the best of the repeats. Not a test.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.multibody.plant import add_stewart_platform, set_default_configuration
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.stewart_station import initial_pose, nominal_geometry


def _bare_plant(scenario):
    geometry = nominal_geometry(scenario)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(scenario.plant_config, builder)
    model = add_stewart_platform(plant, geometry)
    plant.Finalize()
    q = initial_pose(scenario)
    set_default_configuration(plant, model, q)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.get_desired_state_input_port(model.instance).FixValue(
        plant.GetMyMutableContextFromRoot(context), np.concatenate([inverse_kinematics(geometry, q), np.zeros(6)])
    )
    return diagram, context


def _station(scenario):
    station = MakeStewartStation(scenario)
    context = station.CreateDefaultContext()
    q = initial_pose(scenario)
    station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(nominal_geometry(scenario), q))
    return station, context


def real_time_factor(make, scenario, seconds: float, repeats: int) -> tuple[float, float]:
    """Best (real-time factor, wall seconds) over the repeats."""
    best = np.inf
    for _ in range(repeats):
        diagram, context = make(scenario)
        simulator = Simulator(diagram, context)
        simulator.Initialize()
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        best = min(best, time.perf_counter() - start)
    return seconds / best, best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds (default 5)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per case, best kept (default 3)")
    args = parser.parse_args(argv)
    scenario = load_scenario()
    h = scenario.plant_config.time_step
    steps = round(args.seconds / h)
    print(
        f"hold the home pose for {args.seconds:g} s simulated at {h * 1e3:g} ms ({steps} steps), best of {args.repeats}"
    )
    print(f"{'case':<32} {'wall s':>8} {'us/step':>8} {'real-time x':>12}")
    results = {}
    for name, make in (("bare plant (MultibodyPlant+SG)", _bare_plant), ("station (plant+readout+sensors)", _station)):
        rtf, wall = real_time_factor(make, scenario, args.seconds, args.repeats)
        results[name] = wall
        print(f"{name:<32} {wall:8.3f} {wall / steps * 1e6:8.1f} {rtf:12.2f}")
    bare, station = results.values()
    print(f"station overhead over the bare plant: {(station - bare) / steps * 1e6:.1f} us/step ({station / bare:.2f}x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
