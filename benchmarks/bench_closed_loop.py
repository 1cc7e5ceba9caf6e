"""Real-time factor of the whole closed loop (issue 4) next to the station alone, in one run.

    .venv/bin/python benchmarks/bench_closed_loop.py [--rounds 15] [--chunk 0.2] [--seconds 3]

Cases, all at the scenario's 1 ms step with Meshcat off:

- "station alone": ``MakeStewartStation`` holding its pose, its two measured
  ports logged at 1 kHz (the sensors sample every step, as when an
  estimator reads them).
- "station + N idle Python": the same beside N Python systems that do
  nothing, N the number of the loop's (the floor their presence alone sets).
- "closed loop, idle": the alignment diagram as ``diagrams/alignment.yaml``
  sets its rates (FK at 1 kHz; G f, gravity compensation and intention
  at 200 Hz, as the intention samples them; the motion law at 200 Hz, with
  the C++ ``command_ramp`` giving the station a 1 kHz command) with no
  push: every system runs, nothing moves.
- "closed loop, moving": the same with a 110 N push through o1 along +x, so
  the controller's motion law and the plant's motion cost what they cost
  during alignment.
- "moving, monitor off": the same without the fault monitor (its cost is the
  difference: one Python check per 5 ms behind a C++ zero-order hold).
- "moving + demo loggers": the same with the loggers ``spft simulate`` adds
  for its summary and plots (truth signals every 5 ms): evaluation cost, not
  part of the loop a machine would run.
- "moving, FK at 1 kHz (before)" and "... + demo loggers": the loop as it was
  before issue 19, FK solving every sample, run side by side with the rest.
- "..., sampled plant (before)": the station alone, the moving loop and the
  loop with the demo's loggers on a plant with sampled output ports, as the
  station had it before issue 19 (it steps in an unrestricted update, after
  which Drake asks every Python system for its witness functions).

The calibration run is replaced by a calibration file, so the cases
simulate the same kind of seconds. They run interleaved: each case's
simulator advances a short chunk in turn, round after round, and the table
gives the median time per step and the median of the per-round ratio to the
station alone (a round's cases see the same load on a shared machine). Not a
test: it asserts nothing about time.

Then a profile of the moving closed loop (one more run, its callbacks
timed): for each Python system, the time of its callbacks that Drake calls
(updates, output calculations), less what Drake calls back inside them for
other systems, per 1 ms step (issue 19's profile table). Drake's own cost of
calling into Python (a few microseconds a call, and a few a step for every
Python system even when it does nothing) is not inside any callback: it is
in the rest, with the plant and the C++ systems.
"""

import argparse
import dataclasses
import functools
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from bench_plant import IdlePythonSystem, with_sampled_plant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, InputPort, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.core.fault_monitor import FAULT_STATUS_COUNT
from spft_drake.stations import MakeStewartStation
from spft_drake.systems.forward_kinematics import ForwardKinematicsConfig

SAMPLED_STATION = "station alone, sampled plant (before)"
SAMPLED_MOVING = "moving, sampled plant (before)"
SAMPLED_LOGGERS = "moving + loggers, sampled (before)"


def _station_alone(scenario, idle_python: int = 0):
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario.station))
    for i in range(idle_python):
        builder.AddSystem(IdlePythonSystem(f"idle_python_system_{i}"))
    period = 1.0 / scenario.station.sensors.sample_rate
    for name in ("limb_lengths_measured", "limb_forces_measured"):
        LogVectorOutput(station.GetOutputPort(name), builder, period)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    command = station.GetInputPort("limb_length_command")
    lengths = station.GetOutputPort("limb_lengths_true").Eval(station.GetMyContextFromRoot(context))
    command.FixValue(station.GetMyMutableContextFromRoot(context), lengths.copy())
    return diagram, context


def _closed_loop(scenario, push: float, loggers: bool = False):
    diagram = build_alignment_diagram(scenario, with_operator=False, with_loggers=loggers)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("external_wrench").FixValue(context, np.array([push, 0, 0, 0, 0, 0, 0, 0, 0.0]))
    return diagram, context


def loop_python_systems(scenario) -> int:
    """How many of the moving loop's systems are Python ones, the station's left out."""
    diagram = build_alignment_diagram(scenario, with_operator=False)
    return sum(type(s).__module__.startswith("spft_drake.") for s in diagram.GetSystems())


def interleaved(cases: dict, rounds: int, chunk: float) -> tuple[dict, dict]:
    """({case: median us per 1 ms step}, {case: median ratio of the first case's time to its, per round}).

    Every case's simulator is built and started once; then, round after
    round, each advances ``chunk`` simulated seconds in turn. A round's
    cases see the same load on a shared machine, so the per-round ratio to
    the first case is steadier than either time; medians drop the disturbed
    rounds.
    """
    simulators = {}
    for name, make in cases.items():
        diagram, context = make()
        simulator = Simulator(diagram, context)
        simulator.Initialize()
        simulator.AdvanceTo(0.05)  # past the start-up transient
        simulators[name] = simulator
    times = {name: [] for name in cases}
    for _ in range(rounds):
        for name, simulator in simulators.items():
            t = simulator.get_context().get_time()
            start = time.perf_counter()
            simulator.AdvanceTo(t + chunk)
            times[name].append(time.perf_counter() - start)
    for name, simulator in simulators.items():
        diagram, context = simulator.get_system(), simulator.get_context()
        if diagram.HasSubsystemNamed("fault_monitor"):
            # A latched fault would stop the loop and flatter its speed: say so.
            monitor = diagram.GetSubsystemByName("fault_monitor")
            faults = monitor.GetOutputPort("fault_status").Eval(monitor.GetMyContextFromRoot(context))
            if faults[FAULT_STATUS_COUNT] > 0:
                print(f"warning: the fault monitor latched {faults[FAULT_STATUS_COUNT]:g} fault(s) in {name!r}")
    first = np.array(times[next(iter(cases))])
    steps = chunk / 1e-3
    per_step = {name: float(np.median(v)) / steps * 1e6 for name, v in times.items()}
    ratio = {name: float(np.median(first / np.array(v))) for name, v in times.items()}
    return per_step, ratio


def _python_systems() -> list[type]:
    """The project's LeafSystem classes (their modules imported by the alignment diagram's builder)."""
    found, todo = [], [LeafSystem]
    while todo:
        for cls in todo.pop().__subclasses__():
            todo.append(cls)
            if cls.__module__.startswith("spft_drake."):
                found.append(cls)
    return found


def python_profile(make, seconds: float) -> tuple[dict, float]:
    """({system: (us per step, callbacks per step, us in Drake's Eval)}, wall us per step) of a timed run.

    Every callback method of the project's systems (``_Calc*``, ``_Update*``,
    ``_Sample``, ... : the methods handed to Drake's Declare* calls) is wrapped
    in a timer before the diagram is built; a callback's time less the time
    of the callbacks Drake ran inside it (an input it evaluated) is its
    system's. Of that, the time inside ``InputPort.Eval`` less those nested
    callbacks is Drake's work on the system's behalf (C++ outputs computed
    for it, such as the plant's accelerations, and the binding's conversion):
    the third figure. Drake's own cost of calling into Python is not inside
    any callback: it is in "the rest". The timers add about a microsecond
    per callback and half a microsecond per ``Eval``.
    """
    stats = defaultdict(lambda: [0.0, 0, 0.0])
    frames = []  # per running callback or Eval: [time of the callbacks nested in it, time in Evals]

    def timed(function):
        @functools.wraps(function)
        def wrapper(self, *args):
            start = time.perf_counter()
            frames.append([0.0, 0.0])
            try:
                return function(self, *args)
            finally:
                inner, drake = frames.pop()
                elapsed = time.perf_counter() - start
                entry = stats[self.get_name()]
                entry[0] += elapsed - inner
                entry[1] += 1
                entry[2] += drake
                if frames:
                    frames[-1][0] += elapsed

        return wrapper

    def timed_eval(self, *args):
        if not frames:
            return evaluate(self, *args)
        start = time.perf_counter()
        frames.append([0.0, 0.0])
        try:
            return evaluate(self, *args)
        finally:
            inner, _ = frames.pop()
            frames[-1][0] += inner
            frames[-1][1] += time.perf_counter() - start - inner

    patched = [(InputPort, "Eval", InputPort.Eval)]
    evaluate = InputPort.Eval
    for cls in _python_systems():
        for name, function in list(vars(cls).items()):
            if name[:1] == "_" and name[1:2].isupper() and callable(function):
                patched.append((cls, name, function))
    try:
        for cls, name, function in patched[1:]:
            setattr(cls, name, timed(function))
        InputPort.Eval = timed_eval
        diagram, context = make()
        simulator = Simulator(diagram, context)
        simulator.Initialize()
        stats.clear()
        start = time.perf_counter()
        simulator.AdvanceTo(seconds)
        wall = time.perf_counter() - start
    finally:
        for cls, name, function in patched:
            setattr(cls, name, function)
    steps = seconds / 1e-3
    table = {k: (1e6 * t / steps, n / steps, 1e6 * d / steps) for k, (t, n, d) in stats.items()}
    return dict(sorted(table.items(), key=lambda kv: -kv[1][0])), 1e6 * wall / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=15, help="interleaved rounds (default 15)")
    parser.add_argument("--chunk", type=float, default=0.2, help="simulated seconds per case and round (default 0.2)")
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds of the profiled run (default 3)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        # The model the scenario's calibration run would identify (the demo's: extended), from the design data.
        scenario = design_calibrated(load_alignment_scenario(), Path(folder))
        unmonitored = dataclasses.replace(
            scenario, fault_monitor=dataclasses.replace(scenario.fault_monitor, enabled=False)
        )
        fk_every_sample = ForwardKinematicsConfig(
            sample_period=1.0 / scenario.station.sensors.sample_rate,
            tolerance=scenario.estimator.forward_kinematics.tolerance,
            max_iterations=scenario.estimator.forward_kinematics.max_iterations,
        )
        before = dataclasses.replace(
            scenario, estimator=dataclasses.replace(scenario.estimator, forward_kinematics=fk_every_sample)
        )
        sampled = dataclasses.replace(scenario, station=with_sampled_plant(scenario.station))
        idle = loop_python_systems(scenario)
        floor = f"station + {idle} idle Python"
        cases = {
            "station alone": lambda: _station_alone(scenario),
            floor: lambda: _station_alone(scenario, idle),
            "closed loop, idle": lambda: _closed_loop(scenario, 0.0),
            "closed loop, moving": lambda: _closed_loop(scenario, 110.0),
            "moving, monitor off": lambda: _closed_loop(unmonitored, 110.0),
            "moving + demo loggers": lambda: _closed_loop(scenario, 110.0, loggers=True),
            "moving, FK 1 kHz (before)": lambda: _closed_loop(before, 110.0),
            "  + demo loggers (before)": lambda: _closed_loop(before, 110.0, loggers=True),
            SAMPLED_STATION: lambda: _station_alone(sampled),
            SAMPLED_MOVING: lambda: _closed_loop(sampled, 110.0),
            SAMPLED_LOGGERS: lambda: _closed_loop(sampled, 110.0, loggers=True),
        }
        per_step, ratio = interleaved(cases, args.rounds, args.chunk)
        table, wall = python_profile(lambda: _closed_loop(scenario, 110.0), args.seconds)
    print(
        f"real-time factor at 1 ms steps: {args.rounds} interleaved rounds of {args.chunk:g} s simulated per case,"
        " medians (higher is faster)"
    )
    print(f"{'case':<38}{'RTF':>8}{'us/step':>10}{'vs station':>12}")
    for name, us in per_step.items():
        print(f"{name:<38}{1e3 / us:>7.2f}x{us:>10.0f}{ratio[name]:>12.2f}")
    print("targets: closed loop >= 3x real time and >= 0.4 of the station alone (issue 4); moving with the fault")
    print("monitor on >= 0.5 (issue 13) and >= 0.7 of the station alone, with the demo's loggers >= 0.6 (issue 19)")
    print(
        f"{floor!r}: the station beside as many Python systems as the loop has, doing nothing: the loop's floor"
        " from their presence alone"
    )
    station, moving, loggers = (per_step[k] for k in ("station alone", "closed loop, moving", "moving + demo loggers"))
    b_station, b_moving, b_loggers = (per_step[k] for k in (SAMPLED_STATION, SAMPLED_MOVING, SAMPLED_LOGGERS))
    print(
        f"before and after (the station's plant sampled, then unsampled; issue 19): station alone {b_station:.0f} and"
        f" {station:.0f} us/step, moving {b_moving:.0f} and {moving:.0f} ({b_moving / moving:.2f}x faster),"
        f" with the demo's loggers {b_loggers:.0f} and {loggers:.0f} ({b_loggers / loggers:.2f}x); of their own"
        f" station, moving {b_station / b_moving:.2f} and {station / moving:.2f}, with the loggers"
        f" {b_station / b_loggers:.2f} and {station / loggers:.2f}"
    )
    python = sum(us for us, _, _ in table.values())
    drake = sum(d for _, _, d in table.values())
    print()
    print(f"Python systems of the moving closed loop, their callbacks timed ({wall:.0f} us per 1 ms step timed;")
    print("a callback's own time, less the callbacks it made Drake run, and of that the time in Drake's Eval;")
    print("Drake's calls into Python are in the rest):")
    print(f"{'system':<28}{'us/step':>9}{'calls/step':>12}{'share':>8}{'in Eval':>9}")
    for name, (us, calls, d) in table.items():
        print(f"{name:<28}{us:>9.1f}{calls:>12.2f}{us / wall:>8.0%}{d:>9.1f}")
    print(f"{'all Python systems':<28}{python:>9.1f}{'':>12}{python / wall:>8.0%}{drake:>9.1f}")
    print(f"{'  less their time in Eval':<28}{python - drake:>9.1f}{'':>12}{(python - drake) / wall:>8.0%}")
    print(f"{'the rest (C++, calls into Python)':<28}{wall - python:>9.1f}{'':>12}{(wall - python) / wall:>8.0%}")


if __name__ == "__main__":
    main()
