"""Real-time factor of the simulated station holding a pose (issue 3), against the bare plant.

    .venv/bin/python benchmarks/bench_station.py [--seconds 5] [--repeats 5]

All cases hold the home pose of ``diagrams/station.yaml`` for the given
simulated time at the scenario's 1 ms step:

- "bare plant": the MultibodyPlant (and SceneGraph) with the PD desired state
  fixed: no readout, no sensors, no external-wrench system.
- "station": ``MakeStewartStation`` with the command fixed and nothing reading
  its outputs (the sensors still sample every 1 ms).
- "station, outputs logged": the same with the two measured ports logged at
  1 kHz (what an estimator reading them every step adds in the framework).
- "station, sample models no sensor": the station whose 1 kHz Python sample
  only reads the plant's signals and counts the sample (no readings): the
  least any sensor model run in Python costs the step.
- "bare plant + one idle Python system": a LeafSystem with no port and no
  event beside the plant: what a Python system's presence costs.
- "bare plant + an empty 1 kHz Python update", and the same reading the
  plant's state port: what Drake's call into Python every step costs, and
  one read through the bindings in it.
- "... sampled plant (before)": the same cases with the plant's output ports
  sampled, as the station had them before issue 19: such a plant steps in
  an unrestricted update, after which Drake asks every Python system for
  its witness functions (the floor an idle Python system shows there).
- "prototype: 200 Hz Python sensors": issue 19's proposed design for the
  sensors, measured before it is built (``batched_sensors_prototype.py``):
  read as the alignment diagram would (the window every 5 ms, the newest
  sample 1 ms before), read only once per 5 ms (its best case), and not
  read at all (what its C++ window and an idle Python system cost).

The cases run interleaved, round after round, and each keeps its best round:
on a shared machine the best of several runs is the least disturbed one, and
interleaving lets the bare plant and the station see the same load. Not a test.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numba
import numpy as np
from batched_sensors_prototype import batched_sensor_station
from bench_plant import IdlePythonSystem, add_ticking, bare_plant, with_sampled_plant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.readout import StewartPlantIO
from spft_drake.stations.stewart_station import initial_pose, nominal_geometry


def _bare_plant(scenario, *, idle_python: bool = False):
    return bare_plant(scenario, (lambda builder, *_: builder.AddSystem(IdlePythonSystem())) if idle_python else None)


def _station(scenario, *, logged: bool = False, command_offset=None):
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    if logged:
        period = 1.0 / scenario.sensors.sample_rate
        for name in ("limb_lengths_measured", "limb_forces_measured"):
            LogVectorOutput(station.GetOutputPort(name), builder, period)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    q = initial_pose(scenario) + (0.0 if command_offset is None else np.asarray(command_offset))
    station.GetInputPort("limb_length_command").FixValue(
        station.GetMyMutableContextFromRoot(context), inverse_kinematics(nominal_geometry(scenario), q)
    )
    return diagram, context


def _rarely_sampled(scenario):
    sensors = dataclasses.replace(scenario.sensors, sample_rate=1.0)
    return _station(dataclasses.replace(scenario, sensors=sensors))


def _floor_sample(self, context, discrete_state):
    """A 1 kHz sample that reads the plant's signals and counts, and models no sensor: the floor of any Python one."""
    self._signals_in.Eval(context)
    readings = discrete_state.get_mutable_value(self._readings)
    readings[12] = readings[12] + 1.0


@numba.njit
def _noop_kernel(s, table, block, row, out) -> bool:
    return True


_NOOP_TABLE, _NOOP_BLOCK = np.zeros((7, 18)), np.zeros((1024, 13))


def _floor_sample_with_call(self, context, discrete_state):
    """``_floor_sample`` plus a call of a compiled kernel that does nothing, with the sensor kernel's arguments."""
    signals = self._signals_in.Eval(context)
    readings = discrete_state.get_mutable_value(self._readings)
    _noop_kernel(signals, _NOOP_TABLE, _NOOP_BLOCK, 0, readings)
    readings[12] = readings[12] + 1.0


def _sample_floor(scenario, sample=_floor_sample):
    """The station with ``sample`` for its 1 kHz sample (bound when the station is built)."""
    own = StewartPlantIO._Sample
    StewartPlantIO._Sample = sample
    try:
        return _station(scenario)
    finally:
        StewartPlantIO._Sample = own


def _mated(scenario, *, pressed: bool = False):
    """The mating fixture mounted (issue 15), the pins seated in their bushings; pressed: one bore wall loaded."""
    from spft_drake.multibody.mating import load_mating_fixture

    fixture = load_mating_fixture()
    mated = dataclasses.replace(
        scenario, mating="mating_fixture.yaml", initial_pose_offset=list(fixture.seated_pose_offset)
    )
    press = [0.0, fixture.radial_clearance + 5e-5, 0.0, 0.0, 0.0, 0.0] if pressed else None
    return _station(mated, command_offset=press)


BARE = "bare plant (MultibodyPlant+SG)"
IDLE = "bare plant + one idle Python system"
SAMPLED_BARE = "bare plant, sampled plant (before)"
SAMPLED_IDLE = "  + one idle Python, sampled (before)"
SAMPLED_STATION = "station, sampled plant (before)"
PROTOTYPE = "prototype: 200 Hz Python sensors"
PROTOTYPE_ONE_READ = "  the same, one read per 5 ms"
PROTOTYPE_UNREAD = "  the same, nothing read"
FLOOR = "station, sample models no sensor"
FLOOR_CALL = "  the same + a no-op compiled call"
TICK = "bare plant + an empty 1 kHz Python update"
TICK_READ = "  the same, reading the plant's state"

CASES = {
    BARE: _bare_plant,
    IDLE: lambda scenario: _bare_plant(scenario, idle_python=True),
    TICK: lambda scenario: bare_plant(scenario, add_ticking(scenario.plant_config.time_step, read_state=False)),
    TICK_READ: lambda scenario: bare_plant(scenario, add_ticking(scenario.plant_config.time_step, read_state=True)),
    SAMPLED_BARE: lambda scenario: _bare_plant(with_sampled_plant(scenario)),
    SAMPLED_IDLE: lambda scenario: _bare_plant(with_sampled_plant(scenario), idle_python=True),
    SAMPLED_STATION: lambda scenario: _station(with_sampled_plant(scenario)),
    PROTOTYPE: batched_sensor_station,
    PROTOTYPE_ONE_READ: lambda scenario: batched_sensor_station(scenario, reads="window"),
    PROTOTYPE_UNREAD: lambda scenario: batched_sensor_station(scenario, reads="none"),
    "station": _station,
    "station, outputs logged 1 kHz": lambda scenario: _station(scenario, logged=True),
    "station, sensors at 1 Hz": _rarely_sampled,
    FLOOR: _sample_floor,
    FLOOR_CALL: lambda scenario: _sample_floor(scenario, _floor_sample_with_call),
    "station, mating fixture seated": _mated,
    "station, mating fixture pressed": lambda scenario: _mated(scenario, pressed=True),
}


def wall_time(make, scenario, seconds: float) -> float:
    """Wall seconds of one run of ``seconds`` simulated (building and initialising not counted)."""
    diagram, context = make(scenario)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(seconds)
    return time.perf_counter() - start


def best_wall_times(scenario, seconds: float, repeats: int, cases=CASES) -> dict[str, float]:
    """Best wall time of each case over ``repeats`` interleaved rounds."""
    best = dict.fromkeys(cases, np.inf)
    for _ in range(repeats):
        for name, make in cases.items():
            best[name] = min(best[name], wall_time(make, scenario, seconds))
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated seconds (default 5)")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds, best kept (default 5)")
    args = parser.parse_args(argv)
    scenario = load_scenario()
    h = scenario.plant_config.time_step
    steps = round(args.seconds / h)
    print(
        f"hold the home pose for {args.seconds:g} s simulated at {h * 1e3:g} ms ({steps} steps), "
        f"best of {args.repeats} interleaved rounds"
    )
    print(f"{'case':<34} {'wall s':>8} {'us/step':>8} {'real-time x':>12}")
    best = best_wall_times(scenario, args.seconds, args.repeats)
    for name, wall in best.items():
        print(f"{name:<34} {wall:8.3f} {wall / steps * 1e6:8.1f} {args.seconds / wall:12.2f}")
    bare, station = best[BARE], best["station"]
    print(f"station overhead over the bare plant: {(station - bare) / steps * 1e6:.1f} us/step ({station / bare:.2f}x)")
    for case in ("station, mating fixture seated", "station, mating fixture pressed"):
        print(f"{case}: +{(best[case] - station) / steps * 1e6:.1f} us/step over the station (point contact, issue 15)")
    sample = station - best["station, sensors at 1 Hz"]
    print(f"of which the 1 kHz sensor sample: {sample / steps * 1e6:.1f} us/step; the station at {bare / station:.2f}")
    print("of the bare plant's speed (docs/performance.md)")
    floor = best[FLOOR]
    print(
        f"a 1 kHz Python sample that only reads the signals and counts: {bare / floor:.2f} of the bare plant;"
        f" the sensor model costs {(station - floor) / steps * 1e6:.1f} us/step on top; calling a compiled no-op"
        f" there, {bare / best[FLOOR_CALL]:.3f}"
    )
    print(
        f"an empty Python update every step: +{(best[TICK] - bare) / steps * 1e6:.1f} us/step;"
        f" one that reads the plant's state: +{(best[TICK_READ] - bare) / steps * 1e6:.1f}"
    )
    idle, sampled_bare, sampled_idle = best[IDLE], best[SAMPLED_BARE], best[SAMPLED_IDLE]
    print(
        f"an idle Python system beside the plant: {bare / idle:.2f} of the bare plant"
        f" ({(idle - bare) / steps * 1e6:+.1f} us/step); beside the sampled plant (before),"
        f" {sampled_bare / sampled_idle:.2f} of it ({(sampled_idle - sampled_bare) / steps * 1e6:+.1f}"
        " us/step: Drake asks it for witness functions after every unrestricted update)"
    )
    before = best[SAMPLED_STATION]
    print(
        f"before and after (the sampled plant, then the unsampled one): the station {before / steps * 1e6:.1f} and"
        f" {station / steps * 1e6:.1f} us/step ({before / station:.2f}x faster), the bare plant"
        f" {best[SAMPLED_BARE] / steps * 1e6:.1f} and {bare / steps * 1e6:.1f}; the station at"
        f" {best[SAMPLED_BARE] / before:.2f} and {bare / station:.2f} of its bare plant"
    )
    prototype = best[PROTOTYPE]
    print(
        f"issue 19's design, prototyped (a C++ window of the plant's signals, the sensor model in Python on five"
        f" samples at 200 Hz;\nbenchmarks/batched_sensors_prototype.py): {bare / prototype:.2f} of the bare plant,"
        f" +{(prototype - bare) / steps * 1e6:.1f} us/step; read once per 5 ms,"
        f" {bare / best[PROTOTYPE_ONE_READ]:.2f}; its C++ window alone, {bare / best[PROTOTYPE_UNREAD]:.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
