"""``run_on_hardware``: the alignment diagram against a machine over LCM (``spft simulate --hardware``).

The diagram is ``build_alignment_diagram`` of the same scenario with
``hardware: true``: the hardware station instead of the simulated one, no
simulated operator (a person pushes on the machine, or the fake hardware's
simulated operator does), no truth loggers. It runs paced to the wall clock.

Re-enable: the controller starts in a protective stop (no status yet) and
leaves it only on an explicit re-enable. Starting the run is that explicit
act the first time: once the station has reported OK, without a trip, for
``ENABLE_AFTER`` seconds, the run re-enables once. After a later trip it
says why and, on a terminal, re-enables when Enter is pressed (only once the
station is OK again); otherwise the platform stays stopped until the time
limit. A trip during the calibration run leaves the machine held for the
rest of the run (the calibration run does not stop; the hardware station
holds the last good command, see ``CommandSender``): the run says so.

``in_process=True`` puts the fake hardware (``MakeFakeHardware``) in the
same Diagram on one ``DrakeLcm("memq://")``: both sides step in lockstep,
as fast as they go, and the summary can compare with the true pose. That is
how the tests check the swap, and ``spft simulate --hardware --in-process``
shows it without a second terminal.
"""

import dataclasses
import math
import select
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.metrics import pose_errors
from spft_drake.alignment.resolved_run import as_run
from spft_drake.alignment.run_bag import RUN_BAG, write_run_bag
from spft_drake.alignment.runner import HeldFor, WallClockPacer, every, pace, run_chunks
from spft_drake.alignment.safety_report import latched_fault, run_safety_summary
from spft_drake.alignment.simulation import SimulationResult, logged_signals
from spft_drake.alignment.status_log import BusRecorder
from spft_drake.core.gravity import save_calibration
from spft_drake.fileio import atomic_write_json, atomic_write_text
from spft_drake.stations.contract import (
    STATION_STATUS_FRESH,
    STATION_STATUS_NAMES,
    STATION_STATUS_TRIPS,
    describe_station_status,
    station_ok,
)
from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_MOVING, CONTROLLER_STATUS_PROTECTIVE_STOP

#: Simulated seconds between progress lines, stop checks and re-enable checks.
_CHUNK = 0.1
#: The start-up enable waits until the station has been OK, without a trip, this long (s).
ENABLE_AFTER = 0.3


#: What ``run_on_hardware`` produces: the same as ``simulate`` (summary, logs, files written).
HardwareRunResult = SimulationResult


def hardware_run(run):
    """The same run (``ResolvedRun``, or a scenario, resolved) with ``hardware: true``."""
    run = as_run(run)
    return dataclasses.replace(run, scenario=dataclasses.replace(run.scenario, hardware=True))


def build_lockstep_diagram(run, lcm, *, with_loggers: bool = True):
    """The hardware alignment diagram and the fake hardware in one Diagram, on one bus.

    Args:
        run: The alignment run (``ResolvedRun``, or a scenario; ``hardware`` is set here).
        lcm: The shared bus, e.g. ``DrakeLcm("memq://")``.
        with_loggers: The alignment diagram's loggers, and a log of the true
            pose (``log_pose_true``, on the fake hardware's side).

    Returns:
        The Diagram, named ``hardware_swap``, with subsystems ``alignment``
        and ``fake_hardware`` and inputs ``reenable`` and ``limb_faults``.
    """
    from spft_drake.alignment.fake_hardware import MakeFakeHardware

    run = hardware_run(run)
    builder = DiagramBuilder()
    alignment = builder.AddSystem(build_alignment_diagram(run, lcm=lcm, with_loggers=with_loggers))
    fake = builder.AddSystem(MakeFakeHardware(run, lcm=lcm))
    builder.ExportInput(alignment.GetInputPort("reenable"), "reenable")
    builder.ExportInput(fake.GetInputPort("limb_faults"), "limb_faults")
    if with_loggers:
        log_period = run.scenario.log_period
        LogVectorOutput(fake.GetOutputPort("platform_pose_true"), builder, log_period).set_name("log_pose_true")
        LogVectorOutput(fake.GetOutputPort("aligned"), builder, log_period).set_name("log_operator_aligned")
    diagram = builder.Build()
    diagram.set_name("hardware_swap")
    return diagram


class Reenable:
    """The diagram's ``reenable`` input, set between chunks (see the module docstring).

    Once at start-up, when every station has reported OK, without a new trip, for ``ENABLE_AFTER`` s; after a
    later stop, on a line from a terminal (``from_stdin``), once every station is OK again. Each press is
    one chunk long (the rising edge is what counts).

    Args:
        port: The diagram's ``reenable`` input port; context: the root Context.
        statuses: One callable per station giving its ``station_status`` now.
        from_stdin: Re-enable after a stop when a line is read from a terminal on stdin.
    """

    def __init__(self, port, context, statuses, from_stdin: bool):
        self.port, self.context, self.statuses, self.from_stdin = port, context, list(statuses), from_stdin
        self.enabled_once = self.pressed = False
        self.ok_since = None
        self.trips_seen = [0.0] * len(self.statuses)

    def __call__(self, t: float, stopped: bool) -> None:
        """Release the last press; press now if the controller is ``stopped`` and it is time to."""
        if self.pressed:
            self.port.FixValue(self.context, [0.0])
            self.pressed = False
        statuses = [status() for status in self.statuses]
        ok = all(station_ok(status) for status in statuses)
        trips = [float(status[STATION_STATUS_TRIPS]) for status in statuses]
        steady = ok and trips == self.trips_seen
        self.trips_seen = trips
        self.ok_since = (t if self.ok_since is None else self.ok_since) if steady else None
        if stopped and ok:
            start_up = not self.enabled_once and self.ok_since is not None and t - self.ok_since >= ENABLE_AFTER - 1e-9
            if start_up or (self.enabled_once and self.from_stdin and _stdin_line_ready()):
                self.port.FixValue(self.context, [1.0])
                self.pressed = self.enabled_once = True


def stops_after_enable(controller_status) -> int:
    """Protective stops in a logged ``controller_status`` (rows) after the first enable: the first stop is the
    start-up one (no status yet)."""
    stop = np.asarray(controller_status)[:, CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
    enables = np.flatnonzero(stop[:-1] & ~stop[1:])
    later = stop[enables[0] + 1 :] if enables.size else stop[:0]
    return int(np.count_nonzero(later[1:] & ~later[:-1]))


def _stdin_line_ready() -> bool:
    try:
        ready, _, _ = select.select([sys.stdin], [], [], 0)
    except (OSError, ValueError):
        return False
    if ready:
        sys.stdin.readline()
    return bool(ready)


def run_on_hardware(
    run,
    *,
    output_dir: Path | str | None = None,
    lcm=None,
    in_process: bool = False,
    realtime_rate: float | None = None,
    reenable_from_stdin: bool = False,
    progress=print,
) -> HardwareRunResult:
    """Calibrate and align on the machine (or the fake hardware) over LCM.

    Args:
        run: The alignment run (``ResolvedRun``, or a scenario); ``hardware`` is set here.
        output_dir: Where to write ``summary.json``, ``diagram.dot``,
            ``calibration.yaml``, ``limb_log.csv`` (every status as received)
            and ``bus.lcm`` (both channels, lcm-logger format); None writes nothing.
        lcm: The bus instead of ``DrakeLcm(driver.lcm)`` (with
            ``in_process``, default ``memq://``).
        in_process: Run the fake hardware in this process, in lockstep.
        realtime_rate: Pace to this multiple of the wall clock; default 1
            (0 with ``in_process``: as fast as it goes).
        reenable_from_stdin: After a trip, re-enable when a line is read from
            a terminal on stdin.
        progress: Called with one line of text now and then (None: silent).

    Returns:
        The summary (``converged`` by the estimated pose, or by the true pose
        with ``in_process``), the logs and the files written.
    """
    say = progress or (lambda _line: None)
    out = Path(output_dir) if output_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    run = hardware_run(run)
    scenario, driver = run.scenario, run.scenario.driver
    if realtime_rate is None:
        realtime_rate = 0.0 if in_process else 1.0
    if lcm is None:
        lcm = DrakeLcm("memq://") if in_process else DrakeLcm(driver.lcm)
    if in_process:
        diagram = build_lockstep_diagram(run, lcm)
        alignment = diagram.GetSubsystemByName("alignment")
    else:
        diagram = alignment = build_alignment_diagram(run, lcm=lcm)
    # The machine's statuses (and the commands) as received: the run's limb log and bus log.
    recorder = BusRecorder(lcm, driver.status_channel, driver.command_channel)
    simulator = Simulator(diagram)
    pacer = pace_machines(simulator, realtime_rate, alignment.GetSubsystemByName("stewart_station"))
    context = simulator.get_mutable_context()
    diagram.GetInputPort("reenable").FixValue(context, [0.0])
    checks = _HardwareChecks(run, diagram, alignment, context, say, in_process, reenable_from_stdin)
    url = lcm.get_lcm_url()
    say(
        f"spft simulate --hardware: {'in-process fake hardware' if in_process else 'machine'} on {url}"
        f" (status {driver.status_channel}, commands {driver.command_channel});"
        f" calibration ~{run.calibration_time:.1f} s, then alignment from"
        f" {np.round(run.start_pose - run.home_pose, 4).tolist()} to"
        f" {np.round(run.target_pose - run.home_pose, 4).tolist()} (offsets from home, m and rad)"
    )
    wall0 = time.perf_counter()
    simulator.Initialize()
    try:
        run_chunks(simulator, chunk=_CHUNK, t_end=run.t_end, after=checks.after_chunk())
    except KeyboardInterrupt:
        say("spft simulate --hardware: interrupted")
    wall = time.perf_counter() - wall0
    sim_time = context.get_time()
    say(f"  ran {sim_time:.1f} s in {wall:.1f} s wall ({sim_time / wall:.2f}x real time)")
    say_pace(say, pacer)

    # On hardware the builder made no truth loggers: these are the contract's signals only.
    logs = logged_signals(alignment, context)
    if in_process:
        for name in ("pose_true", "operator_aligned"):
            log = diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            logs[name] = (log.sample_times().copy(), log.data().T.copy())

    summary = _summary(run, logs, checks, in_process)
    summary.update(run_safety_summary(scenario, logs, checks.monitor))
    summary.update(
        {
            "time_to_align_s": None if checks.aligned_hold.first is None else checks.aligned_hold.first - run.t_start,
            "simulated_time_s": sim_time,
            "wall_time_s": wall,
            "real_time_factor": sim_time / wall if wall > 0 else math.nan,
            # Paced: the share of the wall time the diagram worked (the rest it waited for the clock).
            "work_fraction": pacer.work_fraction() if pacer is not None else None,
            "lcm_url": url,
            "calibration_void": checks.calibration_void,
        }
    )
    identification = _calibration_summary(summary, checks)
    result = HardwareRunResult(summary=summary, logs=logs)
    if out is not None:
        _write(out, result, identification, recorder, diagram, in_process, run.operator_point)
    verdict = "ALIGNED" if summary["converged"] else "NOT ALIGNED"
    which = "true" if in_process else "estimated"
    say(
        f"{verdict} ({which} pose): final error {summary['final_position_error_mm']:.4f} mm,"
        f" {summary['final_orientation_error_deg']:.5f} deg; protective stops after enabling:"
        f" {summary['protective_stops']}; station trips: {summary['station_trips']:g}"
    )
    return result


def pace_machines(simulator, realtime_rate: float, station) -> WallClockPacer | None:
    """Pace a run on machines to the wall clock (``runner.pace``: spinning), its link dating the statuses
    by when it takes them from the bus (``MachineLink.follow``); None at ``realtime_rate`` 0 (not paced)."""
    pacer = pace(simulator, realtime_rate)
    if pacer is not None:
        station.GetSubsystemByName("machine_link").follow(pacer)
    return pacer


def say_pace(say, pacer: WallClockPacer | None) -> None:
    """Say how much of the wall time a paced run worked."""
    if pacer is not None and pacer.work_fraction() is not None:
        say(f"  the diagram worked {pacer.work_fraction():.0%} of the wall time, and waited for the clock the rest")


class _HardwareChecks:
    """What ``run_on_hardware`` looks at between chunks: the calibration, the stops, the link, alignment."""

    def __init__(self, run, diagram, alignment, context, say, in_process: bool, reenable_from_stdin: bool):
        self.run, self.diagram, self.context, self.say = run, diagram, context, say
        self.reenable_from_stdin = reenable_from_stdin

        def sub(name):
            system = alignment.GetSubsystemByName(name)
            return system, system.GetMyContextFromRoot(context)

        self.station, self.station_context = sub("stewart_station")
        self.controller, self.controller_context = sub("alignment_controller")
        self.fk, self.fk_context = sub("forward_kinematics")
        self.link = self.station.GetSubsystemByName("machine_link")
        self.link_context = self.link.GetMyContextFromRoot(context)
        self.calibration = alignment.GetSubsystemByName("calibration_run") if run.scenario.calibration.run else None
        monitored = alignment.HasSubsystemNamed("fault_monitor")
        self.monitor = alignment.GetSubsystemByName("fault_monitor") if monitored else None
        self.fake = diagram.GetSubsystemByName("fake_hardware") if in_process else None
        self.failure = None
        self.calibration_void = False
        self.faults_reported = 0
        self.stopped_reported = None
        status = self.station.GetOutputPort("station_status")
        self.enable = Reenable(
            diagram.GetInputPort("reenable"),
            context,
            [lambda: status.Eval(self.station_context)],
            reenable_from_stdin,
        )
        self.aligned_hold = HeldFor(
            self._aligned, run.scenario.hold_after_aligned, "aligned", on_start=self._say_aligned
        )

    def after_chunk(self) -> list:
        return [self._calibration_failed, self._stops_and_link, self.aligned_hold, every(2.0, self._progress)]

    def _calibration_failed(self, t: float) -> str | None:
        calibration = self.calibration
        self.failure = (
            calibration.failure_reason(calibration.GetMyContextFromRoot(self.context)) if calibration else None
        )
        if self.failure is None:
            return None
        self.say(f"  t = {t:6.1f} s  CALIBRATION FAILED, run stopped: {self.failure}")
        return "calibration failed"

    def _stops_and_link(self, t: float) -> None:
        """Say each protective stop and enable; re-enable at start-up (and from the terminal); the link."""
        status = self.station.GetOutputPort("station_status").Eval(self.station_context)
        controller_status = self.controller.GetOutputPort("controller_status").Eval(self.controller_context)
        stopped = controller_status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
        latest = latched_fault(self.monitor, self.context) if self.monitor is not None else (0, "")
        if stopped != self.stopped_reported:
            self.stopped_reported = stopped
            if stopped and self.enable.enabled_once:
                hint = " press Enter to re-enable once it is OK" if self.reenable_from_stdin else ""
                # The cause as latched when it happened (the status now may be OK again already).
                cause = latest[1] if latest[0] > self.faults_reported else f"station {describe_station_status(status)}"
                self.faults_reported = latest[0]
                self.say(f"  t = {t:6.1f} s  PROTECTIVE STOP: {cause};{hint}")
            elif not stopped:
                self.say(f"  t = {t:6.1f} s  enabled")
        self.enable(t, stopped)
        # The link is back but the station still holds: the source moved on (the calibration run).
        held_for_good = self.link.is_holding(self.link_context) and status[STATION_STATUS_FRESH] > 0.5
        if (
            self.calibration is not None
            and held_for_good
            and t < self.run.calibration_time
            and not self.calibration_void
        ):
            self.calibration_void = True
            self.say(
                f"  t = {t:6.1f} s  the link failed during the calibration run: the machine is held for the"
                " rest of this run and the calibration is void; restart"
            )

    def _aligned(self, t: float) -> bool:
        if self.fake is not None:
            aligned = self.fake.GetOutputPort("aligned").Eval(self.fake.GetMyContextFromRoot(self.context))
            return aligned[0] > 0.5 and t > self.run.t_start
        return t > self.run.t_start and self._estimated_aligned()

    def _estimated_aligned(self) -> bool:
        scenario = self.run.scenario
        q = self.fk.GetOutputPort("X_BP").Eval(self.fk_context)
        ep, er = pose_errors(q[None, :], self.run.target_pose)
        moving = self.controller.GetOutputPort("controller_status").Eval(self.controller_context)[
            CONTROLLER_STATUS_MOVING
        ]
        return ep[0] <= scenario.position_tolerance and er[0] <= scenario.orientation_tolerance and not moving > 0.5

    def _say_aligned(self, t: float) -> None:
        self.say(f"  t = {t:6.1f} s  aligned")

    def _progress(self, t: float) -> None:
        self.say("  " + _progress_line(self, t))


def _calibration_summary(summary: dict, checks: _HardwareChecks):
    """The summary's ``calibration`` entry (and ``converged`` when it failed); the identification, or None."""
    if checks.failure is not None:
        summary["converged"] = False
        summary["reason"] = f"calibration failed: {checks.failure}"
        summary["calibration"] = {"ran": True, "failed": True, "failure": checks.failure}
        return None
    if checks.calibration is None:
        return None
    calibration = checks.calibration
    identification = calibration.get_identification(calibration.GetMyContextFromRoot(checks.context))
    summary["calibration"] = {"ran": True}
    if identification is not None:
        summary["calibration"].update(identification.to_dict())
    return identification


def _write(out: Path, result, identification, recorder, diagram, in_process: bool, operator_point) -> None:
    """``calibration.yaml``, the limb and bus logs, the ROS 2 bag, ``diagram.dot`` and ``summary.json``."""
    summary = result.summary
    if identification is not None:
        result.outputs["calibration"] = out / "calibration.yaml"
        save_calibration(result.outputs["calibration"], identification)
    result.outputs["limb_log"] = recorder.write_limb_log(out / "limb_log.csv")
    result.outputs["bus_log"] = recorder.write_lcm_log(out / "bus.lcm")
    result.outputs["ros2_bag"] = write_run_bag(out / RUN_BAG, recorder.limb_log(), result.logs, operator_point)
    dot = out / "diagram.dot"
    atomic_write_text(dot, diagram.GetGraphvizString(max_depth=2 if in_process else 1))
    result.outputs["diagram_dot"] = dot
    result.outputs["summary"] = out / "summary.json"
    summary["outputs"] = {k: str(v) for k, v in result.outputs.items()}
    atomic_write_json(result.outputs["summary"], summary)


def _summary(run, logs, checks: _HardwareChecks, in_process) -> dict:
    scenario, target = run.scenario, run.target_pose
    q_est = checks.fk.GetOutputPort("X_BP").Eval(checks.fk_context).copy()
    ep, er = pose_errors(q_est[None, :], target)
    status = checks.station.GetOutputPort("station_status").Eval(checks.station_context).copy()
    stops = stops_after_enable(logs["controller_status"][1])
    summary = {
        "hardware": True,
        "in_process": in_process,
        "final_pose_estimated": q_est.tolist(),
        "final_position_error_estimated_mm": float(ep[0] * 1e3),
        "final_orientation_error_estimated_deg": float(math.degrees(er[0])),
        "protective_stops": stops,
        "station_trips": float(status[STATION_STATUS_TRIPS]),
        "station_status_final": dict(zip(STATION_STATUS_NAMES, status.tolist(), strict=True)),
    }
    if in_process:
        _, q_true = logs["pose_true"]
        ep_t, er_t = pose_errors(q_true[-1:], target)
        summary["final_pose_true"] = q_true[-1].tolist()
        summary["final_position_error_mm"] = float(ep_t[0] * 1e3)
        summary["final_orientation_error_deg"] = float(math.degrees(er_t[0]))
    else:
        summary["final_position_error_mm"] = summary["final_position_error_estimated_mm"]
        summary["final_orientation_error_deg"] = summary["final_orientation_error_estimated_deg"]
    summary["converged"] = bool(
        summary["final_position_error_mm"] * 1e-3 <= scenario.position_tolerance
        and math.radians(summary["final_orientation_error_deg"]) <= scenario.orientation_tolerance
    )
    return summary


def _progress_line(checks: _HardwareChecks, t: float) -> str:
    run, calibration, context = checks.run, checks.calibration, checks.context
    if calibration is not None and t < run.t_start:
        p = calibration.GetOutputPort("calibration_progress").Eval(calibration.GetMyContextFromRoot(context))
        n = run.scenario.calibration.n_poses
        return f"t = {t:6.1f} s  calibrating: pose {int(p[0]) + 1 if p[0] < n else 'done'}/{n}"
    q = checks.fk.GetOutputPort("X_BP").Eval(checks.fk_context)
    ep, er = pose_errors(q[None, :], run.target_pose)
    return f"t = {t:6.1f} s  aligning: estimated error {ep[0] * 1e3:8.3f} mm, {math.degrees(er[0]):7.4f} deg"
