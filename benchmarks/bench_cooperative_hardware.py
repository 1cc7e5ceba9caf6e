"""Can the cooperative diagram keep up with the cell's machines? Its wall time per simulated second, on a bus.

    .venv/bin/python benchmarks/bench_cooperative_hardware.py [--seconds 2] [--rounds 3]

On machines the diagram (``build_cooperative_diagram`` with ``hardware: true``)
runs paced to the wall clock, its stations reading a status and sending a
command every millisecond per machine: it must run faster than real time.
``spft cooperative --hardware --in-process`` cannot tell, since the simulated
cell (the plant) steps in the same process. Here the machines are echoes that
cost little: per platform, the fake hardware's ``FakeMachine`` (the same
subscriber, command handling and status publisher as ``spft fake-hardware``)
over a station whose legs read back the command applied, through a 1 ms
zero-order hold, and whose load cells read the simulated cell's forces at the
start, held. Cases, on one ``memq://`` bus:

- "cell: echoes": the echoes publishing their statuses, no diagram;
- "cell: diagram + echoes": the cooperative diagram on them. Its law is not
  enabled (no re-enable): every system runs, nothing moves, as a cell stands
  between two pushes;
- the baseline, the same two for one platform: ``spft simulate --hardware``'s
  alignment diagram (from a calibration file) on one echo.

Each diagram's own cost is the difference. Each case runs ``--rounds`` times,
alternating; the table gives the median wall time per simulated second and the
diagram's real-time factor (simulated seconds per wall second: above 1 keeps up).

    .venv/bin/python benchmarks/bench_cooperative_hardware.py --paced URL [--seconds 10]

instead runs the cell's diagram paced to the wall clock against its machines in
another process on the LCM URL (e.g. ``udpm://239.255.76.67:7671?ttl=0``):
plain 1 kHz loops publishing each machine's status, as a machine's controller
runs. It is paced first as the runs on machines are (spinning,
``WallClockPacer``), then by Drake's sleeping pacing, and says for each the share
of the wall time the diagram worked and how often its links tripped.

Not a test: it asserts nothing about time.
"""

import argparse
import json
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from spft_drake.alignment.fake_hardware import add_fake_machine
from spft_drake.alignment.hardware_run import pace_machines
from spft_drake.cooperative.builder import build_cooperative_diagram
from spft_drake.cooperative.scenario import DEFAULT_DRIVER_FILE, load_cooperative_run
from spft_drake.hardware.hardware_station import station_period
from spft_drake.stations.cooperative_station import MakeCooperativeStation


def _echoes(lcm, machines):
    """``FakeMachine`` on its channels over an echo station, per ``(prefix, station scenario, machine, driver,
    forces)`` of ``machines`` (see the module docstring)."""
    builder = DiagramBuilder()
    echo = DiagramBuilder()
    for prefix, station_config, _, _, forces in machines:
        hold = echo.AddNamedSystem(f"{prefix}legs", ZeroOrderHold(station_period(station_config), 6))
        echo.ExportInput(hold.get_input_port(), f"{prefix}limb_length_command")
        echo.ExportOutput(hold.get_output_port(), f"{prefix}limb_lengths_measured")
        cells = echo.AddNamedSystem(f"{prefix}load_cells", ConstantVectorSource(forces))
        echo.ExportOutput(cells.get_output_port(), f"{prefix}limb_forces_measured")
    station = builder.AddNamedSystem("echo_station", echo.Build())
    interface = builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
    for prefix, station_config, machine, driver, _ in machines:
        add_fake_machine(builder, interface, station, station_config, machine, driver, prefix=prefix)
    return builder.Build()


def _cell_echoes(run, lcm):
    cell = MakeCooperativeStation(run.cell)
    context = cell.CreateDefaultContext()
    platforms = zip(run.names, run.cell.scenario.platforms, run.cell.machines, run.scenario.drivers, strict=True)
    return _echoes(
        lcm,
        [
            (
                f"{name}.",
                placed.station,
                machine,
                driver,
                cell.GetOutputPort(f"{name}.limb_forces_measured").Eval(context),
            )
            for name, placed, machine, driver in platforms
        ],
    )


def _single_echo(run, lcm):
    from spft_drake.stations.stewart_station import MakeStewartStation

    station = MakeStewartStation(run.station, machine=run.station_machine)
    forces = station.GetOutputPort("limb_forces_measured").Eval(station.CreateDefaultContext())
    return _echoes(lcm, [("", run.station, run.station_machine, run.scenario.driver, forces)])


def _case(run, with_diagram: bool, single=None):
    """The cell's echoes (and its diagram); with ``single``, that alignment run's machine and diagram."""
    lcm = DrakeLcm("memq://")
    builder = DiagramBuilder()
    builder.AddSystem(_single_echo(single, lcm) if single is not None else _cell_echoes(run, lcm))
    if with_diagram:
        if single is not None:
            from spft_drake.alignment.builder import build_alignment_diagram

            alignment = builder.AddSystem(build_alignment_diagram(single, lcm=lcm))
        else:
            alignment = builder.AddSystem(build_cooperative_diagram(run, lcm=lcm))
        builder.ExportInput(alignment.GetInputPort("reenable"), "reenable")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    if with_diagram:
        context = simulator.get_mutable_context()
        for i in range(diagram.num_input_ports()):
            # reenable and stop_request low: nothing re-enables, nothing asks to stop.
            diagram.get_input_port(i).FixValue(context, np.zeros(diagram.get_input_port(i).size()))
    simulator.Initialize()
    simulator.AdvanceTo(0.2)  # the links settle
    return simulator


def _echo_process(url: str, seconds: float, late_file: str | None = None) -> None:
    """The cell's machines for ``--paced``, in their own process on ``url``: plain loops, as a machine's
    controller runs, each period publishing each machine's status (the start's lengths and forces, in
    sequence, stamped when sent by its own clock, so that a late period shows), sleeping to the next
    period's deadline in between (a late one is caught up, not skipped). Commands are read and dropped.
    Its late periods (more than 3 periods after the one before: ``time.perf_counter`` of both) go to
    ``late_file`` as JSON (on Linux both processes read one monotonic clock)."""

    from spft_drake.hardware.messages import status_message

    run = load_cooperative_run(driver_file=DEFAULT_DRIVER_FILE)
    cell = MakeCooperativeStation(run.cell)
    context = cell.CreateDefaultContext()
    machines = [
        (
            driver.status_channel,
            cell.GetOutputPort(f"{name}.limb_lengths_measured").Eval(context).tolist(),
            cell.GetOutputPort(f"{name}.limb_forces_measured").Eval(context).tolist(),
        )
        for name, driver in zip(run.names, run.scenario.drivers, strict=True)
    ]
    period = station_period(run.cell.scenario.platforms[0].station)
    lcm = DrakeLcm(url)
    start = time.perf_counter()
    last, late = None, []
    for k in range(round(seconds / period)):
        wait = start + k * period - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        now = time.perf_counter()
        if last is not None and now - last > 3 * period:
            late.append((last, now))
        last = now
        for channel, lengths, forces in machines:  # stamped by its clock when sent (a late period shows)
            lcm.Publish(channel=channel, buffer=status_message(now - start, k, lengths, forces).encode())
        lcm.HandleSubscriptions(0)
    if late_file:
        Path(late_file).write_text(json.dumps(late))


def _paced(seconds: float, url: str) -> None:
    """The cell's diagram paced to the wall clock against its echoes in another process, over UDP: first by
    spinning (``WallClockPacer``, as ``spft cooperative --hardware`` paces), then by Drake's sleeping pacing."""
    import subprocess
    import sys

    from spft_drake.stations.contract import STATION_STATUS_FRESH, STATION_STATUS_TRIPS

    run = load_cooperative_run(driver_file=DEFAULT_DRIVER_FILE)
    diagram = build_cooperative_diagram(run, lcm=DrakeLcm(url))
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    for i in range(diagram.num_input_ports()):
        diagram.get_input_port(i).FixValue(context, np.zeros(diagram.get_input_port(i).size()))
    station = diagram.GetSubsystemByName("cooperative_station")
    status = station.GetOutputPort("station_status")
    late_file = Path(tempfile.mkdtemp(prefix="bench_paced_")) / "machines_late.json"
    echo = subprocess.Popen(
        [sys.executable, __file__, "--echo-process", url, "--seconds", str(2 * seconds + 8.0), "--late", str(late_file)]
    )
    # The spinning run's steps once settled: (wall time, how late against the clock, s), and when its links
    # tripped.
    steps, trip_times, recording = [], [], [False]
    print(
        f"the cell's diagram paced to the wall clock for {seconds:g} s against its echoes in another process ({url}):"
    )
    try:
        time.sleep(2.0)  # the echoes built and publishing
        for name in ("spinning (WallClockPacer, as the runs on machines pace)", "sleeping (Drake's own pacing)"):
            if name.startswith("spinning"):
                pacer = pace_machines(simulator, 1.0, station)  # as the runs on machines pace
                link = station.GetMyContextFromRoot(context)
                simulator.set_monitor(_recording(pacer, status, link, steps, trip_times, recording))
                simulator.Initialize()
            else:
                station.GetSubsystemByName("machine_link").follow(None)
                simulator.clear_monitor()
                simulator.set_target_realtime_rate(1.0)
                simulator.ResetStatistics()
            t0 = context.get_time()
            simulator.AdvanceTo(t0 + 0.5)  # the links settle
            trips = status.Eval(station.GetMyContextFromRoot(context))[STATION_STATUS_TRIPS]
            wall, cpu, waited = time.perf_counter(), time.thread_time(), pacer.waited
            recording[0] = True
            simulator.AdvanceTo(t0 + 0.5 + seconds)
            recording[0] = False
            wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
            final = status.Eval(station.GetMyContextFromRoot(context))
            work = (wall - (pacer.waited - waited)) / wall if name.startswith("spinning") else cpu / wall
            print(
                f"  {name}: worked {work:.0%} of the wall time; link"
                f" {'fresh' if final[STATION_STATUS_FRESH] > 0.5 else 'NOT fresh'} at the end,"
                f" {final[STATION_STATUS_TRIPS] - trips:.0f} trips"
            )
            simulator.clear_monitor()
    finally:
        echo.wait(timeout=60)
    _attribute(steps, trip_times, json.loads(late_file.read_text()) if late_file.exists() else [])


def _recording(pacer, status, station_context, steps, trip_times, recording):
    """The pacer as a monitor that also records, while ``recording[0]``, each step's lateness and the times
    at which the links trip (one or both machines: one event)."""
    from spft_drake.stations.contract import STATION_STATUS_TRIPS

    trips = [None]

    def monitor(context):
        now = time.perf_counter()
        due = pacer.simulated_time(now)
        verdict = pacer(context)
        count = status.Eval(station_context)[STATION_STATUS_TRIPS]
        if recording[0] and due is not None:
            steps.append((now, due - context.get_time()))
            if trips[0] is not None and count > trips[0]:
                trip_times.append(now)
        trips[0] = count
        return verdict

    return monitor


def _attribute(steps, trip_times, machines_late, window: float = 0.006) -> None:
    """Whose were the spinning run's trips: how late the diagram's steps were before each, and whether the
    machines' own process paused over 3 periods within ``window`` s of it."""
    if not steps:
        return
    steps = np.array(steps)
    late = steps[:, 1] * 1e3
    print(
        f"  spinning, the diagram's steps against the clock: median {np.median(late):.2f} ms late, 99th percentile"
        f" {np.percentile(late, 99):.2f} ms, 99.9th {np.percentile(late, 99.9):.2f} ms"
    )
    worst, theirs = [], 0
    for t in trip_times:
        before = steps[(steps[:, 0] > t - window) & (steps[:, 0] <= t), 1]
        worst.append(before.max() * 1e3 if before.size else math.nan)
        theirs += any(a - window <= t <= b + window for a, b in machines_late)
    if trip_times:
        print(
            f"  its {len(trip_times)} trip events: {theirs} within {window * 1e3:g} ms of a pause of the machines' own"
            f" process (of {len(machines_late)} it had over 3 periods); the diagram's steps in the"
            f" {window * 1e3:g} ms before a trip were at most {np.nanmax(worst):.1f} ms late"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per round")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--paced",
        metavar="URL",
        help="instead: the cell's diagram paced to the wall clock against its echoes in another process on this"
        " LCM URL (e.g. udpm://239.255.76.67:7671?ttl=0) for --seconds",
    )
    parser.add_argument("--echo-process", metavar="URL", help=argparse.SUPPRESS)
    parser.add_argument("--late", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo_process:
        return _echo_process(args.echo_process, args.seconds, args.late)
    if args.paced:
        return _paced(args.seconds, args.paced)
    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.hardware_run import hardware_run
    from spft_drake.alignment.resolved_run import load_alignment_scenario

    run = load_cooperative_run(driver_file=DEFAULT_DRIVER_FILE)
    # The baseline: one platform's alignment diagram on its machine (spft simulate --hardware), from a
    # calibration file of its design (no calibration run: the same kind of seconds).
    folder = tempfile.mkdtemp(prefix="bench_cooperative_hardware_")
    single = hardware_run(design_calibrated(load_alignment_scenario(), Path(folder)))
    cases = {
        "one platform: echo": (False, single),
        "one platform: diagram + echo": (True, single),
        "cell: echoes": (False, None),
        "cell: diagram + echoes": (True, None),
    }
    simulators = {name: _case(run, flag, one) for name, (flag, one) in cases.items()}
    times = {name: [] for name in cases}
    for _ in range(args.rounds):
        for name, simulator in simulators.items():
            t0 = simulator.get_context().get_time()
            start = time.perf_counter()
            simulator.AdvanceTo(t0 + args.seconds)
            times[name].append((time.perf_counter() - start) / args.seconds)
    median = {name: statistics.median(t) for name, t in times.items()}
    station = run.cell.scenario.platforms[0].station
    print(f"statuses and commands every {station_period(station) * 1e3:g} ms per machine; {args.rounds} rounds")
    print(f"{'case':32s} {'wall s per simulated s':>24s}")
    for name in cases:
        print(f"{name:32s} {median[name]:24.3f}")
    own_single = median["one platform: diagram + echo"] - median["one platform: echo"]
    own_cell = median["cell: diagram + echoes"] - median["cell: echoes"]
    print(f"{'one platform: the diagram':32s} {own_single:24.3f}   real-time factor {1.0 / own_single:.2f}")
    print(
        f"{f'cell of {len(run.names)}: the diagram':32s} {own_cell:24.3f}   real-time factor {1.0 / own_cell:.2f}"
        f"   ({own_cell / own_single:.2f} x one platform's)"
    )
    print("a real-time factor above 1 keeps up with the machines")


if __name__ == "__main__":
    main()
