"""``run_cooperative_on_hardware``: the cooperative diagram on the cell's machines (``spft cooperative --hardware``).

The diagram is ``build_cooperative_diagram`` of the run with ``hardware:
true``: one hardware station per platform on its own driver, no simulated
hand (a person pushes the component), no truth. It runs paced to the wall
clock, as a single platform's ``run_on_hardware`` does, and starts the same
way: the motion law and every monitor start in a protective stop (no status
yet), and the run re-enables once, when every machine has reported OK,
without a trip, for ``ENABLE_AFTER`` s. A protective stop on either platform
stops both (``pair_safety``; on a link or limb fault every machine holds the
command of the same tick, ``hardware.cooperative_station``) and is said as it
happens, with its platform and cause; the run ends ``FAULT_HOLD`` s later,
the machines holding where they stopped. (A single platform's run can be
re-enabled from the terminal, its controller taking its command back to the
one the machine holds; the cell's commands come from one law through every
platform's ramp, and are not taken back: start a new run.) The run ends once the
component's reference point has been within the tolerances for
``hold_after_aligned`` (judged on the estimated pose, and the motion law at
rest), or at ``max_alignment_time``.

``in_process=True`` puts the simulated cell as the machines
(``MakeCooperativeFakeHardware``, the simulated hand on its side) in the same
Diagram on one ``DrakeLcm("memq://")``: both sides step in lockstep, as fast
as they go, and the summary judges by the true pose and adds the truth's
internal force. That is how the tests check the swap.
"""

import math
import time
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.alignment.hardware_run import Reenable, pace_machines, say_pace, stops_after_enable
from spft_drake.alignment.runner import HeldFor, every, run_chunks
from spft_drake.alignment.status_log import BusRecorder, write_bus_log
from spft_drake.cooperative.builder import LOGGED, build_cooperative_diagram
from spft_drake.cooperative.fake_hardware import TRUTH_PORTS, MakeCooperativeFakeHardware
from spft_drake.cooperative.run import (
    FAULT_HOLD,
    collect_logs,
    largest_attachment_force,
    largest_finite,
    law_summary,
    reference_error,
    summarize,
    write_table,
)
from spft_drake.cooperative.scenario import ResolvedCooperativeRun
from spft_drake.core.fault_monitor import (
    FAULT_STATUS_CAUSE,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_LIMB,
    FAULT_STATUS_TIME,
    FAULT_STATUS_VALUE,
    describe_fault,
)
from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text, json_text
from spft_drake.stations.contract import (
    STATION_STATUS_NAMES,
    STATION_STATUS_TRIPS,
    describe_station_status,
)
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
)

#: Simulated seconds between progress lines, stop checks and re-enable checks.
_CHUNK = 0.1
#: Simulated seconds over which the run judges whether it keeps pace with the wall clock.
_PACE_AFTER = 0.3


def build_lockstep_diagram(run: ResolvedCooperativeRun, lcm) -> Diagram:
    """The cooperative diagram on machines and the simulated cell playing them, in one Diagram on one bus.

    Named ``cooperative_swap``, with subsystems ``cooperative_alignment`` and ``fake_hardware``, input
    ``reenable``, and the truth (``component_pose_true``, ``internal_wrench_true``, ``external_wrench_true``)
    logged as ``log_<name>`` on the fake hardware's side.
    """
    builder = DiagramBuilder()
    alignment = builder.AddSystem(build_cooperative_diagram(run, lcm=lcm))
    fake = builder.AddSystem(MakeCooperativeFakeHardware(run, lcm))
    builder.ExportInput(alignment.GetInputPort("reenable"), "reenable")
    for name in TRUTH_PORTS:
        LogVectorOutput(fake.GetOutputPort(name), builder, run.scenario.log_period).set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name("cooperative_swap")
    return diagram


def run_cooperative_on_hardware(
    run: ResolvedCooperativeRun,
    *,
    output_dir: Path | str | None = None,
    lcm=None,
    in_process: bool = False,
    realtime_rate: float | None = None,
    progress=print,
) -> dict:
    """Align the component on the cell's machines (or the simulated cell playing them) over LCM.

    Args:
        run: The run, with ``hardware: true`` and one driver per platform.
        output_dir: Where to write ``summary.json``, ``cooperative_log.csv``, ``diagram.dot``, one
            ``limb_log_<platform>.csv`` per platform (every status as received) and ``bus.lcm`` (every
            channel, lcm-logger format); None writes nothing.
        lcm: One bus for every machine instead of each driver's (with ``in_process``, default ``memq://``).
        in_process: Run the simulated cell as the machines in this process, in lockstep.
        realtime_rate: Pace to this multiple of the wall clock; default 1 (0 with ``in_process``).
        progress: Called with one line of text now and then (None: silent).

    Returns:
        The summary (see ``_summary``); with ``output_dir``, its ``outputs`` names the files written.

    Raises:
        SpftInputError: for a run that is not on machines (``hardware: false``).
    """
    scenario = run.scenario
    if not scenario.hardware:
        raise SpftInputError("the run on machines needs hardware: true and drivers (--hardware)", field="hardware")
    say = progress or (lambda _line: None)
    out = Path(output_dir) if output_dir is not None else None
    if realtime_rate is None:
        realtime_rate = 0.0 if in_process else 1.0
    buses = _buses(scenario.drivers, lcm if lcm is not None else DrakeLcm("memq://") if in_process else None)
    if in_process:
        diagram = build_lockstep_diagram(run, buses[0])
        alignment = diagram.GetSubsystemByName("cooperative_alignment")
    else:
        diagram = alignment = build_cooperative_diagram(run, lcm=buses)
    recorders = [
        BusRecorder(bus, driver.status_channel, driver.command_channel)
        for bus, driver in zip(buses, scenario.drivers, strict=True)
    ]
    simulator = Simulator(diagram)
    pacer = pace_machines(simulator, realtime_rate, alignment.GetSubsystemByName("cooperative_station"))
    context = simulator.get_mutable_context()
    diagram.GetInputPort("reenable").FixValue(context, [0.0])
    checks = _Checks(run, diagram, alignment, context, say, in_process, realtime_rate)
    links = ", ".join(
        f"{name} on {bus.get_lcm_url()} ({d.status_channel} / {d.command_channel})"
        for name, bus, d in zip(run.names, buses, scenario.drivers, strict=True)
    )
    say(
        f"spft cooperative --hardware: {'the simulated cell, in process' if in_process else 'the machines'}: {links};"
        f" the component from {np.round(run.start_pose, 4).tolist()} to {np.round(run.target_pose, 4).tolist()}"
        " (m, rad in W)"
    )
    wall0 = time.perf_counter()
    simulator.Initialize()
    try:
        t, reason = run_chunks(simulator, chunk=_CHUNK, t_end=scenario.max_alignment_time, after=checks.after_chunk())
    except KeyboardInterrupt:
        t, reason = context.get_time(), "interrupted"
        say("spft cooperative --hardware: interrupted")
    wall = time.perf_counter() - wall0
    say(f"  ran {t:.1f} s in {wall:.1f} s wall ({t / wall:.2f}x real time)")
    say_pace(say, pacer)
    logs = _logs(diagram, alignment, context, in_process)
    summary = _summary(run, logs, checks, reason or "timed out", t, in_process)
    summary.update(
        {
            "wall_time_s": wall,
            "real_time_factor": t / wall if wall > 0 else math.nan,
            # Paced: the share of the wall time the diagram worked (the rest it waited for the clock).
            "work_fraction": pacer.work_fraction() if pacer is not None else None,
            "lcm_urls": [bus.get_lcm_url() for bus in buses],
        }
    )
    if out is not None:
        _write(out, summary, logs, recorders, run, diagram, in_process)
    which = "true" if in_process else "estimated"
    say(
        f"{summary['reason'].upper()} ({which} pose): the reference point {summary['final_position_error_m'] * 1e3:.4f}"
        f" mm and {math.degrees(summary['final_orientation_error_rad']):.5f} deg from its target; protective stops"
        f" after enabling: {summary['protective_stops']}"
    )
    return summary


def _buses(drivers, lcm) -> list:
    """One bus per platform: ``lcm`` for all, else one ``DrakeLcm`` per distinct link (machines on one network
    share it)."""
    if lcm is not None:
        return [lcm] * len(drivers)
    made = {}

    def bus(params):
        key = (params.lcm_url, params.channel_suffix, params.defer_initialization)
        if key not in made:
            made[key] = DrakeLcm(params)
        return made[key]

    return [bus(driver.lcm) for driver in drivers]


class _Checks:
    """What the run looks at between chunks: the start-up enable, the stops, alignment, progress."""

    def __init__(self, run, diagram, alignment, context, say, in_process: bool, realtime_rate: float):
        self.run, self.context, self.say = run, context, say
        self.realtime_rate, self.wall0, self.lagging = realtime_rate, None, False

        def port(system, name):
            port = system.GetOutputPort(name)
            system_context = system.GetMyContextFromRoot(context)
            return lambda: port.Eval(system_context)

        station = alignment.GetSubsystemByName("cooperative_station")
        self.statuses = [port(station, f"{name}.station_status") for name in run.names]
        controller = alignment.GetSubsystemByName("alignment_controller")
        self.controller_status = port(controller, "controller_status")
        estimate = alignment.GetSubsystemByName("cooperative_wrench")
        self.pose_estimated = port(estimate, "component_pose")
        self.internal = port(estimate, "internal_wrench")
        safety = alignment.GetSubsystemByName("pair_safety") if alignment.HasSubsystemNamed("pair_safety") else None
        self.fault_status = port(safety, "fault_status") if safety else None
        self.faulted_platform = port(safety, "faulted_platform") if safety else None
        if in_process:
            fake = diagram.GetSubsystemByName("fake_hardware")
            self.pose = port(fake, "component_pose_true")
        else:
            self.pose = self.pose_estimated
        self.enable = Reenable(diagram.GetInputPort("reenable"), context, self.statuses, from_stdin=False)
        self.stopped_reported = None
        self.stopped_since = None
        scenario = run.scenario
        self.aligned_hold = HeldFor(self._aligned, scenario.hold_after_aligned, "aligned", on_start=self._say_aligned)

    def after_chunk(self) -> list:
        return [self._pace, self._stops, self._stopped_for_good, self.aligned_hold, every(2.0, self._progress)]

    def _stops(self, t: float) -> None:
        """Say each protective stop (which platform, why) and the enable; press re-enable at start-up."""
        stopped = self.controller_status()[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
        if stopped != self.stopped_reported:
            self.stopped_reported = stopped
            if stopped and self.enable.enabled_once:
                self.say(f"  t = {t:6.1f} s  PROTECTIVE STOP, every platform: {self._cause()}{self._lagging(t)}")
            elif not stopped:
                self.say(f"  t = {t:6.1f} s  enabled")
        if not (stopped and self.enable.enabled_once):
            self.stopped_since = None
        elif self.stopped_since is None:
            self.stopped_since = t
        self.enable(t, stopped)

    def _cause(self) -> str:
        """The latched fault (platform, time, cause), or the stations' state when none latched."""
        if self.fault_status is not None:
            status = self.fault_status()
            k = int(self.faulted_platform()[0])
            if status[FAULT_STATUS_FAULTED] > 0.5 and k > 0:
                cause = describe_fault(
                    status[FAULT_STATUS_CAUSE], status[FAULT_STATUS_LIMB], status[FAULT_STATUS_VALUE]
                )
                time_s = status[FAULT_STATUS_TIME]
                return f"the {self.run.names[k - 1]} platform's monitor, t = {time_s:.3f} s: {cause}"
        return "; ".join(
            f"{name} station {describe_station_status(status())}"
            for name, status in zip(self.run.names, self.statuses, strict=True)
        )

    def _stopped_for_good(self, t: float) -> str | None:
        """A stop ends the run once the pair has had FAULT_HOLD s to come to rest."""
        if self.stopped_since is None:
            return None
        return "fault" if t - self.stopped_since >= FAULT_HOLD - 1e-9 else None

    def _aligned(self, t: float) -> bool:
        distance, angle = reference_error(self.run, self.pose())
        scenario = self.run.scenario
        at_rest = not self.controller_status()[CONTROLLER_STATUS_MOVING] > 0.5
        return distance <= scenario.position_tolerance and angle <= scenario.orientation_tolerance and at_rest

    def _say_aligned(self, t: float) -> None:
        self.say(f"  t = {t:6.1f} s  aligned")

    def _pace(self, t: float) -> None:
        """Say once when the run falls behind the wall clock it is paced to (judged over at least
        ``_PACE_AFTER`` simulated s): the machines' statuses then come faster than the diagram reads them,
        and their links trip (a sequence gap, stale)."""
        if self.realtime_rate <= 0 or self.lagging:
            return
        if self.wall0 is None:
            self.wall0 = (time.perf_counter(), t)
            return
        wall, start = time.perf_counter() - self.wall0[0], self.wall0[1]
        if t - start < _PACE_AFTER - 1e-9 or wall <= 0:
            return
        rate = (t - start) / wall
        if rate < 0.95 * self.realtime_rate:
            self.lagging = True
            self.say(
                f"  t = {t:6.1f} s  the diagram runs at {rate:.2f}x the wall clock here, paced to"
                f" {self.realtime_rate:g}x: it cannot keep up with the machines, whose links will trip"
                " (benchmarks/bench_cooperative_hardware.py)"
            )

    def _lagging(self, t: float) -> str:
        """A note for a stop while the run lags (see ``_pace``)."""
        return " (the diagram lags the wall clock)" if self.lagging else ""

    def _progress(self, t: float) -> None:
        distance, angle = reference_error(self.run, self.pose_estimated())
        internal = largest_attachment_force(self.internal()[None, :], len(self.run.names))[0]
        said = f"internal force {internal:6.1f} N" if math.isfinite(internal) else "no estimate yet"
        self.say(f"  t = {t:6.1f} s  estimated error {distance * 1e3:8.3f} mm, {math.degrees(angle):7.4f} deg; {said}")


def _logs(diagram, alignment, context, in_process: bool) -> dict:
    """name -> (times, rows): the diagram's loggers (no truth on machines), and in process the cell's truth."""
    logs = collect_logs(alignment, context, LOGGED)
    if in_process:
        logs.update(collect_logs(diagram, context, TRUTH_PORTS))
    return logs


def _summary(run: ResolvedCooperativeRun, logs: dict, checks: _Checks, reason: str, t_end: float, in_process) -> dict:
    """The run's figures: in process a simulated run's (``run.summarize``: the true final error, internal
    force and push error), on machines the estimated final error and the motion law's limits; then the
    stops, the stations and the estimated internal force."""
    n = len(run.names)
    scenario = run.scenario
    pose_estimated = checks.pose_estimated().copy()
    distance_e, angle_e = reference_error(run, pose_estimated)
    if in_process:
        summary = summarize(run, logs, t_end, reason, checks.aligned_hold.first)
        summary["final_pose_true"] = logs["component_pose_true"][1][-1].tolist()
    else:
        summary = law_summary(run, logs, t_end, reason, checks.aligned_hold.first)
        summary.update({"final_position_error_m": distance_e, "final_orientation_error_rad": angle_e})
    summary.update(
        {
            "hardware": True,
            "in_process": in_process,
            "final_pose_estimated": pose_estimated.tolist(),
            "final_position_error_estimated_m": distance_e,
            "final_orientation_error_estimated_rad": angle_e,
            "protective_stops": stops_after_enable(logs["controller_status"][1]),
            "stations": {
                name: dict(zip(STATION_STATUS_NAMES, status().tolist(), strict=True))
                for name, status in zip(run.names, checks.statuses, strict=True)
            },
            "station_trips": float(sum(status()[STATION_STATUS_TRIPS] for status in checks.statuses)),
            # Before the machines' first statuses there is no estimate (NaN).
            "max_estimated_internal_force_N": largest_finite(largest_attachment_force(logs["internal_wrench"][1], n)),
        }
    )
    distance, angle = summary["final_position_error_m"], summary["final_orientation_error_rad"]
    summary["converged"] = bool(distance <= scenario.position_tolerance and angle <= scenario.orientation_tolerance)
    return summary


#: The columns of the run's ``cooperative_log.csv`` on machines, after ``t`` (in process, then the truth's).
HARDWARE_LOG_COLUMNS = (
    [f"component_{a}" for a in ("x", "y", "z", "alpha", "beta", "gamma")]
    + [f"push_{a}" for a in ("fx", "fy", "fz", "mx", "my", "mz")]
    + ["internal_force"]
)
TRUTH_LOG_COLUMNS = [f"component_true_{a}" for a in ("x", "y", "z", "alpha", "beta", "gamma")] + ["internal_force_true"]


def _write(out: Path, summary: dict, logs: dict, recorders, run, diagram, in_process: bool) -> None:
    """The run's files (see ``run_cooperative_on_hardware``), each written whole or not at all."""
    out.mkdir(parents=True, exist_ok=True)
    n = len(run.names)
    t, poses = logs["component_pose"]
    columns = [t, poses, logs["push"][1], largest_attachment_force(logs["internal_wrench"][1], n)]
    header = ["t", *HARDWARE_LOG_COLUMNS]
    if in_process:
        columns += [logs["component_pose_true"][1], largest_attachment_force(logs["internal_wrench_true"][1], n)]
        header += TRUTH_LOG_COLUMNS
    outputs = {
        "cooperative_log": write_table(out / "cooperative_log.csv", header, columns),
        "bus_log": write_bus_log(out / "bus.lcm", recorders),
        "diagram_dot": out / "diagram.dot",
        "summary": out / "summary.json",
    }
    for name, recorder in zip(run.names, recorders, strict=True):
        outputs[f"limb_log_{name}"] = recorder.write_limb_log(out / f"limb_log_{name}.csv")
    atomic_write_text(outputs["diagram_dot"], diagram.GetGraphvizString(max_depth=2 if in_process else 1))
    summary["outputs"] = {k: str(v) for k, v in outputs.items()}
    atomic_write_text(outputs["summary"], json_text(summary))
