"""``run_on_hardware``: the alignment diagram against a machine over LCM (``spft simulate --hardware``).

The diagram is ``build_alignment_diagram`` of the same scenario with
``hardware: true``: the hardware station instead of the simulated one, no
simulated operator (a person pushes on the machine, or the fake hardware's
simulated operator does), no truth loggers. It runs paced to the wall clock.

Re-enable: the controller starts in a protective stop (no status yet) and
leaves it only on an explicit re-enable. Starting the run is that explicit
act the first time: once the station has reported OK, without a trip, for
``_ENABLE_AFTER`` seconds, the run re-enables once. After a later trip it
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

from spft_drake.alignment.builder import build_alignment_diagram, planned_calibration_time
from spft_drake.alignment.metrics import pose_errors
from spft_drake.alignment.safety_report import latched_fault, run_safety_summary
from spft_drake.alignment.scenario import start_pose, target_pose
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
from spft_drake.stations.stewart_station import nominal_geometry
from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_MOVING, CONTROLLER_STATUS_PROTECTIVE_STOP

#: Simulated seconds between progress lines, stop checks and re-enable checks.
_CHUNK = 0.1
#: The start-up enable waits until the station has been OK, without a trip, this long (s).
_ENABLE_AFTER = 0.3


#: What ``run_on_hardware`` produces: the same as ``simulate`` (summary, logs, files written).
HardwareRunResult = SimulationResult


def hardware_scenario(scenario):
    """The same scenario with ``hardware: true``."""
    return dataclasses.replace(scenario, hardware=True)


def build_lockstep_diagram(scenario, lcm, *, with_loggers: bool = True):
    """The hardware alignment diagram and the fake hardware in one Diagram, on one bus.

    Args:
        scenario: The alignment scenario (``hardware`` is set here).
        lcm: The shared bus, e.g. ``DrakeLcm("memq://")``.
        with_loggers: The alignment diagram's loggers, and a log of the true
            pose (``log_pose_true``, on the fake hardware's side).

    Returns:
        The Diagram, named ``hardware_swap``, with subsystems ``alignment``
        and ``fake_hardware`` and inputs ``reenable`` and ``limb_faults``.
    """
    from spft_drake.alignment.fake_hardware import MakeFakeHardware

    builder = DiagramBuilder()
    alignment = builder.AddSystem(
        build_alignment_diagram(hardware_scenario(scenario), lcm=lcm, with_loggers=with_loggers)
    )
    fake = builder.AddSystem(MakeFakeHardware(scenario, lcm=lcm))
    builder.ExportInput(alignment.GetInputPort("reenable"), "reenable")
    builder.ExportInput(fake.GetInputPort("limb_faults"), "limb_faults")
    if with_loggers:
        LogVectorOutput(fake.GetOutputPort("platform_pose_true"), builder, scenario.log_period).set_name(
            "log_pose_true"
        )
        LogVectorOutput(fake.GetOutputPort("aligned"), builder, scenario.log_period).set_name("log_operator_aligned")
    diagram = builder.Build()
    diagram.set_name("hardware_swap")
    return diagram


def _stdin_line_ready() -> bool:
    try:
        ready, _, _ = select.select([sys.stdin], [], [], 0)
    except (OSError, ValueError):
        return False
    if ready:
        sys.stdin.readline()
    return bool(ready)


def run_on_hardware(
    scenario,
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
        scenario: The alignment scenario; ``hardware`` is set here.
        output_dir: Where to write ``summary.json``, ``diagram.dot``,
            ``calibration.yaml``, ``limb_log.csv`` (every status as received)
            and ``bus.lcm`` (both channels, lcm-logger format); None writes nothing.
        lcm: The bus instead of ``DrakeLcm(scenario.driver.lcm)`` (with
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
    scenario = hardware_scenario(scenario)
    if realtime_rate is None:
        realtime_rate = 0.0 if in_process else 1.0
    if lcm is None:
        lcm = DrakeLcm("memq://") if in_process else DrakeLcm(scenario.driver.lcm)
    if in_process:
        diagram = build_lockstep_diagram(scenario, lcm)
        alignment = diagram.GetSubsystemByName("alignment")
    else:
        diagram = alignment = build_alignment_diagram(scenario, lcm=lcm)
    # The machine's statuses (and the commands) as received: the run's limb log and bus log.
    recorder = BusRecorder(lcm, scenario.driver.status_channel, scenario.driver.command_channel)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    station = alignment.GetSubsystemByName("stewart_station")
    controller = alignment.GetSubsystemByName("alignment_controller")
    fk = alignment.GetSubsystemByName("forward_kinematics")
    calibration = alignment.GetSubsystemByName("calibration_run") if scenario.calibration.run else None
    station_context = station.GetMyContextFromRoot(context)
    controller_context = controller.GetMyContextFromRoot(context)
    fk_context = fk.GetMyContextFromRoot(context)
    sender = station.GetSubsystemByName("command_sender")
    sender_context = sender.GetMyContextFromRoot(context)
    reenable = diagram.GetInputPort("reenable")
    reenable.FixValue(context, [0.0])
    aligned_port = diagram.GetSubsystemByName("fake_hardware").GetOutputPort("aligned") if in_process else None

    geometry = nominal_geometry(scenario.station)
    target = target_pose(scenario)
    t_calibration = planned_calibration_time(scenario)
    t_start = t_calibration + scenario.operator.start_delay
    t_end = t_start + scenario.max_alignment_time
    url = lcm.get_lcm_url()
    say(
        f"spft simulate --hardware: {'in-process fake hardware' if in_process else 'machine'} on {url}"
        f" (status {scenario.driver.status_channel}, commands {scenario.driver.command_channel});"
        f" calibration ~{t_calibration:.1f} s, then alignment from"
        f" {np.round(start_pose(scenario) - geometry.home_pose, 4).tolist()} to"
        f" {np.round(target - geometry.home_pose, 4).tolist()} (offsets from home, m and rad)"
    )

    def estimated_aligned() -> bool:
        q = fk.GetOutputPort("X_BP").Eval(fk_context)
        ep, er = pose_errors(q[None, :], target)
        moving = controller.GetOutputPort("controller_status").Eval(controller_context)[CONTROLLER_STATUS_MOVING]
        return ep[0] <= scenario.position_tolerance and er[0] <= scenario.orientation_tolerance and not moving > 0.5

    monitor = alignment.GetSubsystemByName("fault_monitor") if alignment.HasSubsystemNamed("fault_monitor") else None
    faults_reported = 0
    wall0 = time.perf_counter()
    simulator.Initialize()
    enabled_once = False
    pressed = False
    ok_since = None
    trips_seen = 0.0
    calibration_void = False
    stopped_reported = None
    aligned_since = None
    first_aligned = None
    next_report = 0.0
    failure = None
    t = 0.0
    try:
        while t < t_end - 1e-9:
            t = min(t + _CHUNK, t_end)
            simulator.AdvanceTo(t)
            failure = calibration.failure_reason(calibration.GetMyContextFromRoot(context)) if calibration else None
            if failure is not None:
                say(f"  t = {t:6.1f} s  CALIBRATION FAILED, run stopped: {failure}")
                break
            status = station.GetOutputPort("station_status").Eval(station_context)
            stopped = (
                controller.GetOutputPort("controller_status").Eval(controller_context)[
                    CONTROLLER_STATUS_PROTECTIVE_STOP
                ]
                > 0.5
            )
            if pressed:
                reenable.FixValue(context, [0.0])
                pressed = False
            latest = latched_fault(monitor, context) if monitor is not None else (0, "")
            if stopped != stopped_reported:
                stopped_reported = stopped
                if stopped and enabled_once:
                    hint = " press Enter to re-enable once it is OK" if reenable_from_stdin else ""
                    # The cause as latched when it happened (the status now may be OK again already).
                    cause = latest[1] if latest[0] > faults_reported else f"station {describe_station_status(status)}"
                    faults_reported = latest[0]
                    say(f"  t = {t:6.1f} s  PROTECTIVE STOP: {cause};{hint}")
                elif not stopped:
                    say(f"  t = {t:6.1f} s  enabled")
            steady = station_ok(status) and status[STATION_STATUS_TRIPS] == trips_seen
            trips_seen = status[STATION_STATUS_TRIPS]
            ok_since = (t if ok_since is None else ok_since) if steady else None
            if stopped and station_ok(status):
                start_up = not enabled_once and ok_since is not None and t - ok_since >= _ENABLE_AFTER - 1e-9
                if start_up or (enabled_once and reenable_from_stdin and _stdin_line_ready()):
                    reenable.FixValue(context, [1.0])
                    pressed = enabled_once = True
            # The link is back but the station still holds: the source moved on (the calibration run).
            held_for_good = sender.is_holding(sender_context) and status[STATION_STATUS_FRESH] > 0.5
            if calibration is not None and held_for_good and t < t_calibration and not calibration_void:
                calibration_void = True
                say(
                    f"  t = {t:6.1f} s  the link failed during the calibration run: the machine is held for the"
                    " rest of this run and the calibration is void; restart"
                )
            if aligned_port is not None:
                aligned = (
                    aligned_port.Eval(diagram.GetSubsystemByName("fake_hardware").GetMyContextFromRoot(context))[0]
                    > 0.5
                    and t > t_start
                )
            else:
                aligned = t > t_start and estimated_aligned()
            if aligned and aligned_since is None:
                aligned_since = t
                first_aligned = first_aligned if first_aligned is not None else t
                say(f"  t = {t:6.1f} s  aligned")
            elif not aligned:
                aligned_since = None
            if aligned_since is not None and t - aligned_since >= scenario.hold_after_aligned:
                break
            if t >= next_report:
                next_report += 2.0
                say("  " + _progress_line(fk, fk_context, calibration, context, t, t_start, target, scenario))
    except KeyboardInterrupt:
        say("spft simulate --hardware: interrupted")
    wall = time.perf_counter() - wall0
    sim_time = context.get_time()
    say(f"  ran {sim_time:.1f} s in {wall:.1f} s wall ({sim_time / wall:.2f}x real time)")

    # On hardware the builder made no truth loggers: these are the contract's signals only.
    logs = logged_signals(alignment, context)
    if in_process:
        for name in ("pose_true", "operator_aligned"):
            log = diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            logs[name] = (log.sample_times().copy(), log.data().T.copy())

    summary = _summary(scenario, logs, fk, fk_context, station, station_context, target, t_start, in_process)
    summary.update(run_safety_summary(scenario, logs, monitor))
    summary.update(
        {
            "time_to_align_s": None if first_aligned is None else first_aligned - t_start,
            "simulated_time_s": sim_time,
            "wall_time_s": wall,
            "real_time_factor": sim_time / wall if wall > 0 else math.nan,
            "lcm_url": url,
            "calibration_void": calibration_void,
        }
    )
    identification = None
    if failure is not None:
        summary["converged"] = False
        summary["reason"] = f"calibration failed: {failure}"
        summary["calibration"] = {"ran": True, "failed": True, "failure": failure}
    elif calibration is not None:
        identification = calibration.get_identification(calibration.GetMyContextFromRoot(context))
        summary["calibration"] = {"ran": True}
        if identification is not None:
            summary["calibration"].update(identification.to_dict())
    result = HardwareRunResult(summary=summary, logs=logs)
    if out is not None:
        if identification is not None:
            result.outputs["calibration"] = out / "calibration.yaml"
            save_calibration(result.outputs["calibration"], identification)
        result.outputs["limb_log"] = recorder.write_limb_log(out / "limb_log.csv")
        result.outputs["bus_log"] = recorder.write_lcm_log(out / "bus.lcm")
        dot = out / "diagram.dot"
        atomic_write_text(dot, diagram.GetGraphvizString(max_depth=2 if in_process else 1))
        result.outputs["diagram_dot"] = dot
        result.outputs["summary"] = out / "summary.json"
        summary["outputs"] = {k: str(v) for k, v in result.outputs.items()}
        atomic_write_json(result.outputs["summary"], summary)
    verdict = "ALIGNED" if summary["converged"] else "NOT ALIGNED"
    which = "true" if in_process else "estimated"
    say(
        f"{verdict} ({which} pose): final error {summary['final_position_error_mm']:.4f} mm,"
        f" {summary['final_orientation_error_deg']:.5f} deg; protective stops after enabling:"
        f" {summary['protective_stops']}; station trips: {summary['station_trips']:g}"
    )
    return result


def _summary(scenario, logs, fk, fk_context, station, station_context, target, t_start, in_process) -> dict:
    q_est = fk.GetOutputPort("X_BP").Eval(fk_context).copy()
    ep, er = pose_errors(q_est[None, :], target)
    status = station.GetOutputPort("station_status").Eval(station_context).copy()
    _, controller_status = logs["controller_status"]
    stop = controller_status[:, CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
    # The first stop is the start-up one (no status yet); count the stops after the first enable.
    enables = np.flatnonzero(stop[:-1] & ~stop[1:])
    later = stop[enables[0] + 1 :] if enables.size else stop[:0]
    stops = int(np.count_nonzero(later[1:] & ~later[:-1]))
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


def _progress_line(fk, fk_context, calibration, context, t, t_start, target, scenario) -> str:
    if calibration is not None and t < t_start:
        p = calibration.GetOutputPort("calibration_progress").Eval(calibration.GetMyContextFromRoot(context))
        n = scenario.calibration.n_poses
        return f"t = {t:6.1f} s  calibrating: pose {int(p[0]) + 1 if p[0] < n else 'done'}/{n}"
    q = fk.GetOutputPort("X_BP").Eval(fk_context)
    ep, er = pose_errors(q[None, :], target)
    return f"t = {t:6.1f} s  aligning: estimated error {ep[0] * 1e3:8.3f} mm, {math.degrees(er[0]):7.4f} deg"
