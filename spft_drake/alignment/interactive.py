"""``spft simulate --interactive``: a person pushes the simulated component from the browser.

The alignment diagram of ``spft simulate`` with the simulated operator
replaced by ``InteractiveOperator`` (Meshcat sliders, keys, gamepad and
buttons), run at real time (``interactive.realtime_rate``) while Meshcat
serves the live view: the true push (the station's arrow), the estimated
one (the estimator's arrow), and the target pose as a ghost. The terminal
prints the pace, the intention and the pose error once a
``report_period``; a ``pace`` slider shows the pace reached in the browser
too. "calibrate now" runs the calibration tour from where the platform
stands (once it is at rest) and hands back there; the protective stop and
re-enable go to the controller as a stop button would.

The session runs until ``duration`` (simulated seconds), ``on_chunk(t)``
returns True, or Ctrl-C, then writes what ``spft simulate`` writes for a run: the loop log,
the limb log, the session log (``run_logs.write_session_log``: the push, the
stop button, the controller's state and the true pose) and ``summary.json``
(pace, pushes, stops, faults, calibrations).
"""

import math
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.metrics import pose_errors
from spft_drake.alignment.resolved_run import ResolvedRun, as_run
from spft_drake.alignment.run_bag import RUN_BAG, write_run_bag
from spft_drake.alignment.run_logs import limb_log_columns, write_limb_log, write_loop_log, write_session_log
from spft_drake.alignment.runner import every, run_chunks
from spft_drake.alignment.safety_report import latched_fault, run_safety_summary
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.alignment.simulation import logged_signals
from spft_drake.fileio import atomic_write_json
from spft_drake.multibody.plant import platform_transform
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
)
from spft_drake.systems.intention_recognition import INTENTION_DIRECTION, INTENTION_MAGNITUDE, INTENTION_MOTION
from spft_drake.systems.interactive_operator import InteractiveOperator, controls_help
from spft_drake.visualization.meshcat_points import frame_camera_on

#: The browser's readout of the pace reached (a slider the session sets every report).
PACE_SLIDER = "pace (x real time, readout)"
#: Where the target ghost is drawn in Meshcat.
GHOST_PATH = "/target_ghost"
#: Simulated seconds between looks at the buttons and the clock.
_CHUNK = 0.05
_MOTIONS = {0: "idle", 1: "translate", 2: "rotate"}


@dataclass
class InteractiveResult:
    """What ``run_interactive`` produced: the summary (also ``summary.json``), the logs, the files written."""

    summary: dict
    logs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)


def draw_target_ghost(meshcat: Meshcat, run: ResolvedRun, path: str = GHOST_PATH) -> None:
    """Draw the platform disc and the payloads, translucent, at the run's target pose."""
    machine = run.machine
    meshcat.SetTransform(path, platform_transform(run.target_pose))
    ghost = Rgba(0.2, 0.8, 0.3, 0.3)
    disc = machine.multibody.platform
    meshcat.SetObject(f"{path}/platform_disc", Cylinder(disc.radius, disc.thickness), ghost)
    meshcat.SetTransform(f"{path}/platform_disc", RigidTransform([0.0, 0.0, disc.thickness / 2]))
    for part in machine.parts:
        payload = machine.multibody.payloads.get(part.name)
        if payload is None:
            continue
        meshcat.SetObject(f"{path}/{part.name}", Box(*payload.size), ghost)
        meshcat.SetTransform(f"{path}/{part.name}", RigidTransform(np.asarray(payload.barycenter, dtype=float)))


def build_interactive_diagram(run: ResolvedRun | AlignmentScenario, meshcat: Meshcat):
    """The alignment diagram with a person at the handle (``InteractiveOperator``), the target ghost and the camera."""
    run = as_run(run)
    scenario = run.scenario
    pivots = {name: point.copy() for name, point in run.pivots.items()}
    operator = InteractiveOperator(
        meshcat, scenario.interactive, handle_point=scenario.operator.handle_point, pivots=pivots
    )
    diagram = build_alignment_diagram(run, meshcat=meshcat, operator=operator, calibration_on_demand=True)
    draw_target_ghost(meshcat, run)
    frame_camera_on(meshcat, run.component_centre)
    return diagram


def run_interactive(
    run: ResolvedRun | AlignmentScenario,
    meshcat: Meshcat,
    *,
    output_dir: Path | str | None = None,
    duration: float | None = None,
    on_chunk=None,
    progress=print,
) -> InteractiveResult:
    """Serve the session until ``duration`` (simulated s), ``on_chunk`` or Ctrl-C; then write the run.

    Args:
        run: The alignment run (``ResolvedRun``, or a scenario; its ``interactive`` section: the
            controls and the pace).
        meshcat: The live Meshcat the person opens.
        output_dir: Where to write the loop log, limb log and summary; None writes nothing.
        duration: Simulated seconds to run; None: until stopped.
        on_chunk: Called with the simulated time between chunks (every 0.05 s), on this thread;
            True ends the session (a test's script of presses, a stop event).
        progress: Called with each line for the terminal (None: silent).

    Returns:
        The summary, the logs and the files written.
    """
    run = as_run(run)
    scenario = run.scenario
    say = progress or (lambda _line: None)
    config = scenario.interactive
    diagram = build_interactive_diagram(run, meshcat)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(config.realtime_rate)
    context = simulator.get_mutable_context()
    parts = _Parts(diagram, context)
    meshcat.AddSlider(PACE_SLIDER, 0.0, max(2.0, 2.0 * config.realtime_rate), 0.01, config.realtime_rate)
    say(f"spft simulate --interactive: {controls_help(config)}")
    say(f"  the session holds {config.realtime_rate:g}x real time; Ctrl-C ends it and writes the run")
    # Drake's page starts with its controls folded, and Meshcat has no call that unfolds them.
    say("  in the browser: 'Open Controls' (top right) shows the sliders and buttons; the keys work without")

    simulator.Initialize()
    wall0 = time.perf_counter()
    session = _Session(run, parts, meshcat, say, wall0)
    # Ctrl-C ends the session between two chunks, never inside a step (the logs stay whole).
    interrupted = threading.Event()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: interrupted.set())

    def stopped(t: float) -> str | None:
        return "stopped" if on_chunk is not None and on_chunk(t) else None

    def interrupt(t: float) -> str | None:
        if not interrupted.is_set():
            return None
        say("  stopped (Ctrl-C): writing the run")
        return "interrupted"

    try:
        _, reason = run_chunks(
            simulator, chunk=_CHUNK, t_end=duration, before=(stopped, interrupt), after=session.after_chunk()
        )
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    ended_by = reason or "duration"
    wall = time.perf_counter() - wall0
    sim_time = context.get_time()
    say(f"  simulated {sim_time:.1f} s in {wall:.1f} s wall ({sim_time / wall if wall > 0 else 0:.2f}x real time)")
    logs = logged_signals(diagram, context)
    summary = {
        "interactive": True,
        "ended_by": ended_by,
        "simulated_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "target_realtime_rate": config.realtime_rate,
        "final_pose_error": _pose_error_dict(parts.true_pose(), run.target_pose),
        "calibrations": session.calibrations,
    }
    if "operator_push" in logs:
        push = logs["operator_push"][1]
        summary["push_peak_force_N"] = float(np.max(np.linalg.norm(push[:, :3], axis=1), initial=0.0))
        summary["push_peak_torque_Nm"] = float(np.max(np.linalg.norm(push[:, 3:], axis=1), initial=0.0))
    summary.update(run_safety_summary(scenario, logs, parts.monitor))
    result = InteractiveResult(summary=summary, logs=logs)
    if output_dir is not None:
        out = Path(output_dir)
        out.mkdir(parents=True, exist_ok=True)
        limb_log = limb_log_columns(diagram, context)
        result.outputs["limb_log"] = write_limb_log(out / "limb_log.csv", limb_log)
        result.outputs["loop_log"] = write_loop_log(out / "loop_log.csv", logs)
        result.outputs["ros2_bag"] = write_run_bag(out / RUN_BAG, limb_log, logs, run.operator_point)
        result.outputs["session_log"] = write_session_log(out / "session_log.csv", logs)
        summary["outputs"] = {k: str(v) for k, v in result.outputs.items()}
        result.outputs["summary"] = out / "summary.json"
        atomic_write_json(result.outputs["summary"], summary)
    return result


class _Session:
    """What ``run_interactive`` looks at between chunks: faults, "calibrate now", the status line."""

    def __init__(self, run: ResolvedRun, parts: "_Parts", meshcat: Meshcat, say, wall0: float):
        self.run, self.parts, self.meshcat, self.say = run, parts, meshcat, say
        self.mark = (0.0, wall0)
        self.calibrating = parts.calibration_active()
        # The scenario's own calibration run comes first (hands off); "calibrate now" adds more.
        self.calibrations: list[dict] = [{"requested_s": 0.0, "scenario": True}] if self.calibrating else []
        if self.calibrating:
            say(f"  calibrating first ({parts.calibration.poses.shape[0]} poses): hands off until it is done")
        self.handled_requests, self.waiting = 0.0, False
        self.faults_reported = 0

    def after_chunk(self) -> list:
        period = self.run.scenario.interactive.report_period
        return [self._faults, self._calibrations, every(period, self._report, first=period, slack=1e-9)]

    def _faults(self, t: float) -> None:
        if self.parts.monitor is not None:
            count, text = latched_fault(self.parts.monitor, self.parts.context)
            if count > self.faults_reported:
                self.say(f"  t = {t:7.2f} s  PROTECTIVE STOP at {text}")
            self.faults_reported = count

    def _calibrations(self, t: float) -> None:
        parts = self.parts
        requests = parts.calibrate_requests()
        if requests > self.handled_requests:
            started, self.waiting = _calibrate_now(parts, self.calibrating, self.waiting, self.say, t)
            if started or self.calibrating:
                self.handled_requests = requests
            if started:
                self.calibrating = True
                self.calibrations.append({"requested_s": t})
        if self.calibrating and not parts.calibration_active():
            self.calibrating = False
            if self.calibrations:
                self.calibrations[-1].update(_calibration_report(parts, t, self.say))

    def _report(self, t: float) -> None:
        config = self.run.scenario.interactive
        now = time.perf_counter()
        pace = (t - self.mark[0]) / (now - self.mark[1]) if now > self.mark[1] else math.inf
        self.mark = (t, now)
        self.meshcat.SetSliderValue(PACE_SLIDER, min(pace, max(2.0, 2.0 * config.realtime_rate)))
        self.say("  " + _status_line(self.parts, self.run, t, pace, self.calibrating))


class _Parts:
    """The subsystems and contexts the session looks at between chunks."""

    def __init__(self, diagram, context):
        self.context = context

        def sub(name):
            system = diagram.GetSubsystemByName(name)
            return system, system.GetMyContextFromRoot(context)

        self.operator, self.operator_context = sub("interactive_operator")
        self.station, self.station_context = sub("stewart_station")
        self.controller, self.controller_context = sub("alignment_controller")
        self.intention, self.intention_context = sub("intention_recognition")
        self.ramp, self.ramp_context = sub("command_ramp")
        self.calibration, self.calibration_context = sub("calibration_run")
        monitored = diagram.HasSubsystemNamed("fault_monitor")
        self.monitor = diagram.GetSubsystemByName("fault_monitor") if monitored else None

    def calibrate_requests(self) -> float:
        return float(self.operator.GetOutputPort("calibrate_requests").Eval(self.operator_context)[0])

    def calibration_active(self) -> bool:
        return self.calibration.GetOutputPort("calibration_active").Eval(self.calibration_context)[0] > 0.5

    def controller_status(self) -> np.ndarray:
        return self.controller.GetOutputPort("controller_status").Eval(self.controller_context)

    def true_pose(self) -> np.ndarray:
        return self.station.GetOutputPort("platform_pose_true").Eval(self.station_context).copy()


def _calibrate_now(parts: _Parts, calibrating: bool, waiting: bool, say, t: float) -> tuple[bool, bool]:
    """Start the calibration tour if the platform is at rest; (started, waiting)."""
    if calibrating:
        say(f"  t = {t:7.2f} s  calibrate now: a calibration is already running")
        return False, False
    status = parts.controller_status()
    if status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5:
        if not waiting:
            say(f"  t = {t:7.2f} s  calibrate now: in a protective stop; re-enable first")
        return False, True
    if status[CONTROLLER_STATUS_MOVING] > 0.5:
        if not waiting:
            say(f"  t = {t:7.2f} s  calibrate now: waiting for the platform to come to rest (let go)")
        return False, True
    setpoint = parts.controller.GetOutputPort("pose_setpoint").Eval(parts.controller_context).copy()
    reference = parts.ramp.get_output_port().Eval(parts.ramp_context).copy()
    parts.calibration.restart(parts.calibration_context, final_pose=setpoint, command_reference=reference)
    n = parts.calibration.poses.shape[0]
    say(f"  t = {t:7.2f} s  calibrate now: hands off; {n} poses, then back here")
    return True, False


def _calibration_report(parts: _Parts, t: float, say) -> dict:
    failure = parts.calibration.failure_reason(parts.calibration_context)
    if failure is not None:
        say(f"  t = {t:7.2f} s  calibration FAILED ({failure}); the previous gravity model stays in force")
        return {"done_s": t, "failed": failure}
    identification = parts.calibration.get_identification(parts.calibration_context)
    model = identification.model
    say(
        f"  t = {t:7.2f} s  calibrated: w = {model.weight:.2f} N, C = {np.round(model.barycenter * 1e3, 2).tolist()} mm"
        " (in force now)"
    )
    return {"done_s": t, "weight_N": model.weight, "barycenter_m": np.asarray(model.barycenter).tolist()}


def _pose_error_dict(q, target) -> dict:
    position, rotation = pose_errors(np.asarray(q)[None, :], target)
    return {"position_mm": float(position[0] * 1e3), "orientation_deg": math.degrees(rotation[0])}


def _status_line(parts: _Parts, run: ResolvedRun, t: float, pace: float, calibrating: bool) -> str:
    intention = parts.intention.GetOutputPort("intention").Eval(parts.intention_context)
    motion = _MOTIONS.get(int(round(intention[INTENTION_MOTION])), "?")
    if motion != "idle":
        unit = "N" if motion == "translate" else "N m"
        d = np.round(intention[INTENTION_DIRECTION], 2).tolist()
        motion = f"{motion} {intention[INTENTION_MAGNITUDE]:.0f} {unit} along {d}"
    push = parts.operator.GetOutputPort("handle_wrench").Eval(parts.operator_context)
    error = _pose_error_dict(parts.true_pose(), run.target_pose)
    status = parts.controller_status()
    pivot = parts.operator.pivot_name(parts.controller.GetOutputPort("pivot").Eval(parts.controller_context))
    asked = parts.operator.pivot_name(parts.operator.GetOutputPort("pivot_request").Eval(parts.operator_context))
    pivot = pivot if asked == pivot else f"{pivot} (then {asked}, once at rest)"
    state = "CALIBRATING (hands off)" if calibrating else ""
    asked = run.scenario.interactive.realtime_rate
    behind = f" (behind the {asked:g}x asked: the machine cannot keep up)" if pace < 0.95 * asked else ""
    if status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5:
        state = "PROTECTIVE STOP (re-enable: R)"
    return (
        f"t = {t:7.2f} s  pace {pace:4.2f}x{behind}"
        f"  push {np.linalg.norm(push[:3]):5.1f} N {np.linalg.norm(push[3:]):5.1f} N m"
        f"  intention: {motion}  pivot: {pivot}"
        f"  error to target {error['position_mm']:8.3f} mm {error['orientation_deg']:7.4f} deg"
        f"{'  ' + state if state else ''}"
    )
