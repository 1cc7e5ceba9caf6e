"""``run_simulation``: run the alignment diagram on the simulated station, then write what happened.

The run behind ``simulate`` (``spft simulate``, ``make demo``): it builds the
alignment diagram, runs it with progress lines and its stop conditions, and
writes into an output folder the Meshcat replay (HTML), plots (PNG), the
calibration file, a GraphViz picture of the diagram and a JSON summary.
"""

import math
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import LOGGED_SIGNALS, build_alignment_diagram
from spft_drake.alignment.docking_report import docking_metrics, write_docking_plot
from spft_drake.alignment.metrics import MODEL_SETTLE, alignment_metrics, contact_metrics
from spft_drake.alignment.plots import write_plots
from spft_drake.alignment.resolved_run import ResolvedRun, as_run
from spft_drake.alignment.run_bag import RUN_BAG, write_run_bag
from spft_drake.alignment.run_logs import limb_log_columns, write_limb_log, write_loop_log
from spft_drake.alignment.runner import HeldFor, every, run_chunks
from spft_drake.alignment.safety_report import latched_fault, run_safety_summary
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.core.docking import STATUS_CONTACT_FORCE, STATUS_JAMMED
from spft_drake.core.gravity import save_calibration
from spft_drake.core.operator_model import pose_error
from spft_drake.fileio import atomic_write_json, atomic_write_text

#: Simulated seconds between progress lines and stop checks.
_CHUNK = 0.1


@dataclass
class SimulationResult:
    """What ``simulate`` produced.

    Attributes:
        summary: The JSON summary (also written to ``summary.json``).
        logs: Logged signals: name -> (times (k,), values (k, size)).
        outputs: Files written: role -> path.
        limb_log: Every sensor sample (``run_logs.limb_log_columns``).
        identification: The calibration run's ``GravityIdentification`` (None without one, or when it failed).
    """

    summary: dict
    logs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    limb_log: dict = field(default_factory=dict)
    identification: object = None


def logged_signals(diagram, context) -> dict:
    """The ``log_<signal>`` loggers of an alignment diagram: name -> (times (k,), values (k, size))."""
    out = {}
    for name in LOGGED_SIGNALS:
        if not diagram.HasSubsystemNamed(f"log_{name}"):
            continue
        sink = diagram.GetSubsystemByName(f"log_{name}")
        log = sink.FindLog(context)
        out[name] = (log.sample_times().copy(), log.data().T.copy())
    return out


def run_simulation(
    run: ResolvedRun | AlignmentScenario,
    *,
    output_dir: Path | str | None = None,
    meshcat=None,
    record: bool = True,
    realtime_rate: float = 0.0,
    progress=print,
    identified_before=None,
) -> SimulationResult:
    """Run calibration (when the scenario has one) and alignment on the simulated station, as it is.

    ``simulate`` is this with a docking scenario's calibration run made first, away from
    the mating fixture (``calibration_first.identified_first``).

    Args:
        run: The run (``load_run``; a scenario is resolved first).
        output_dir, meshcat, record, realtime_rate, progress: as ``simulate``.
        identified_before: The identification a calibration run made before this one
            (reported in the summary), or None.

    Returns:
        The summary, the logs and the files written.
    """
    run = as_run(run)
    scenario = run.scenario
    say = progress or (lambda _line: None)
    out = Path(output_dir) if output_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    recording = meshcat is None and record and out is not None
    if recording:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
    if meshcat is not None and recording:
        meshcat.StartRecording(frames_per_second=1.0 / scenario.station.visualization.publish_period)

    diagram = build_alignment_diagram(run, meshcat=meshcat)
    if meshcat is not None:
        from spft_drake.visualization.meshcat_points import frame_camera_on

        frame_camera_on(meshcat, run.component_centre)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    context = simulator.get_mutable_context()
    calibration = diagram.GetSubsystemByName("calibration_run") if scenario.calibration.run else None
    poses = f"({scenario.calibration.n_poses} poses) " if calibration is not None else ""
    say(
        f"spft simulate: calibration {poses}~{run.calibration_time:.1f} s, then alignment from"
        f" {np.round(run.start_pose - run.home_pose, 4).tolist()} to"
        f" {np.round(run.target_pose - run.home_pose, 4).tolist()} (offsets from home, m and rad)"
    )
    wall0 = time.perf_counter()
    simulator.Initialize()
    checks = _Checks(run, diagram, context, say)
    _, reason = run_chunks(simulator, chunk=_CHUNK, t_end=run.t_end, after=checks.after_chunk())
    wall = time.perf_counter() - wall0
    sim_time = context.get_time()
    say(f"  simulated {sim_time:.1f} s in {wall:.1f} s wall ({sim_time / wall:.2f}x real time)")

    logs = logged_signals(diagram, context)
    limb_log = limb_log_columns(diagram, context)
    if checks.failure is not None:
        return _failed(run, checks, logs, limb_log, sim_time, wall, out, say)
    identification = (
        calibration.get_identification(calibration.GetMyContextFromRoot(context))
        if calibration is not None
        else identified_before
    )
    summary = _summary(run, logs, checks.docking, checks.monitor, identification, identified_before)
    summary["real_time_factor"] = sim_time / wall
    summary["simulated_time_s"] = sim_time
    summary["wall_time_s"] = wall
    result = SimulationResult(summary=summary, logs=logs, limb_log=limb_log, identification=identification)
    if out is not None:
        result.outputs["limb_log"] = write_limb_log(out / "limb_log.csv", limb_log)
        result.outputs["loop_log"] = write_loop_log(out / "loop_log.csv", logs)
        result.outputs["ros2_bag"] = write_run_bag(out / RUN_BAG, limb_log, logs, run.operator_point)
        result.outputs.update(
            _write_outputs(out, run, diagram, logs, summary, identification, meshcat, recording, result.outputs)
        )
    say(_summary_line(summary))
    return result


class _Checks:
    """What ``run_simulation`` looks at between chunks: faults, the calibration run, docking, the operator."""

    def __init__(self, run: ResolvedRun, diagram, context, say):
        self.run, self.diagram, self.context, self.say = run, diagram, context, say
        scenario = run.scenario

        def sub(name):
            return diagram.GetSubsystemByName(name) if diagram.HasSubsystemNamed(name) else None

        self.calibration = sub("calibration_run") if scenario.calibration.run else None
        self.monitor, self.docking = sub("fault_monitor"), sub("docking")
        self.operator = diagram.GetSubsystemByName("simulated_operator")
        self.faults_reported = 0
        self.failure = None
        hold = scenario.hold_after_aligned
        self.fault_hold = HeldFor(lambda t: self.faults_reported > 0, hold, "fault", slack=1e-9)
        self.jam_hold = HeldFor(self._jammed, hold, "jammed", on_start=self._say_jammed, slack=1e-9)
        self.aligned_hold = HeldFor(self._aligned, hold, "aligned", on_start=self._say_aligned)

    def after_chunk(self) -> list:
        checks = [self._faults_and_calibration, self._after_fault]
        if self.docking is not None:
            checks.append(self._jam)
        checks += [self.aligned_hold, every(2.0, self._progress)]
        return checks

    def _faults_and_calibration(self, t: float) -> str | None:
        if self.monitor is not None:
            self.faults_reported = _report_faults(self.monitor, self.context, self.faults_reported, self.say)
        calibration = self.calibration
        if calibration is None:
            return None
        calibration_context = calibration.GetMyContextFromRoot(self.context)
        failure = calibration.failure_reason(calibration_context)
        if failure is None and self.faults_reported and not calibration.is_done(calibration_context):
            # The calibration run drives the legs itself: a fault during it ends it (and the run).
            failure = f"stopped by a fault during the calibration run ({latched_fault(self.monitor, self.context)[1]})"
        if failure is not None:
            # Nothing after a failed calibration can be trusted: stop the run here.
            self.failure = failure
            self.say(f"  t = {t:6.1f} s  CALIBRATION FAILED, run stopped: {failure}")
            return "calibration failed"
        return None

    def _after_fault(self, t: float) -> str | None:
        # The platform is stopped and holds; the operator cannot align it now.
        reason = self.fault_hold(t)
        if reason:
            self.say(f"  t = {t:6.1f} s  run stopped after the fault")
        return reason

    def _jammed(self, t: float) -> bool:
        status = self.docking.GetOutputPort("docking_status").Eval(self.docking.GetMyContextFromRoot(self.context))
        return status[STATUS_JAMMED] > 0.5

    def _say_jammed(self, t: float) -> None:
        self.say(f"  t = {t:6.1f} s  docking: JAMMED, the pins stop (pull back to clear)")

    def _jam(self, t: float) -> str | None:
        reason = self.jam_hold(t)
        if reason:
            self.say(f"  t = {t:6.1f} s  run stopped: jammed")
        return reason

    def _aligned(self, t: float) -> bool:
        aligned = self.operator.GetOutputPort("aligned").Eval(self.operator.GetMyContextFromRoot(self.context))
        return aligned[0] > 0.5 and t > self.run.t_start

    def _say_aligned(self, t: float) -> None:
        self.say(f"  t = {t:6.1f} s  operator: {'seated' if self.docking else 'aligned'}, lets go")

    def _progress(self, t: float) -> None:
        self.say("  " + _progress_line(self.run, self.diagram, self.context, self.calibration, t))


def _failed(run: ResolvedRun, checks: _Checks, logs, limb_log, sim_time, wall, out, say) -> SimulationResult:
    """The result of a run stopped by a calibration that failed: the summary and the limb log."""
    summary = calibration_failure_summary(run.machine, checks.failure, sim_time, wall)
    summary.update(run_safety_summary(run.scenario, logs, checks.monitor))
    result = SimulationResult(summary=summary, logs=logs, limb_log=limb_log)
    if out is not None:
        # What the sensors read is what a user needs to see why the calibration failed.
        result.outputs["limb_log"] = write_limb_log(out / "limb_log.csv", limb_log)
        summary["outputs"] = {k: str(v) for k, v in result.outputs.items()}
        result.outputs["summary"] = out / "summary.json"
        atomic_write_json(result.outputs["summary"], summary)
    say(f"NOT CONVERGED: {summary['reason']}")
    return result


def _summary(run: ResolvedRun, logs, docking, monitor, identification, identified_before) -> dict:
    """``summary.json`` of a run that ran to its end: alignment, contact, docking, safety, calibration."""
    scenario, machine = run.scenario, run.machine
    summary = alignment_metrics(run, logs, t_start=run.t_start, t_calibration=run.calibration_time)
    if "contact_wrench_true" in logs:
        summary["contact"] = contact_metrics(logs)
    if docking is not None:
        summary["docking"] = docking_metrics(run, logs, t_start=run.t_start)
        # Docking is done when the pins are seated (the pose error at o1 is then the bores' play).
        summary["converged"] = summary["docking"]["seated"]
    summary.update(run_safety_summary(scenario, logs, monitor))
    calibrated = scenario.calibration.run
    summary["calibration"] = {
        "ran": calibrated or identified_before is not None,
        "true_weight_N": machine.weight,
        "true_barycenter_m": np.asarray(machine.barycenter).tolist(),
    }
    if identification is not None:
        summary["calibration"].update(identification.to_dict())
        if identified_before is not None:
            summary["calibration"]["note"] = "identified before docking, away from the mating fixture"
    elif not calibrated:
        summary["calibration"]["note"] = f"loaded from {scenario.calibration.file}"
        summary["calibration"]["nominal_weight_N"] = run.nominal_gravity_model.weight
    return summary


def _report_faults(monitor, context, reported: int, say) -> int:
    """Say the fault the monitor latched since the last look (its own time and cause); the new count."""
    count, text = latched_fault(monitor, context)
    if count > reported:
        say(f"  t = {context.get_time():6.1f} s  PROTECTIVE STOP at {text}")
    return count


def calibration_failure_summary(machine, failure: str, sim_time: float, wall: float) -> dict:
    """``summary.json`` of a run stopped by a calibration that could not identify."""
    return {
        "converged": False,
        "reason": f"calibration failed: {failure}",
        "simulated_time_s": sim_time,
        "wall_time_s": wall,
        "real_time_factor": sim_time / wall if wall > 0 else None,
        "calibration": {
            "ran": True,
            "failed": True,
            "failure": failure,
            "platform": machine.nominal.source,
            "true_weight_N": machine.weight,
            "true_barycenter_m": np.asarray(machine.barycenter).tolist(),
        },
    }


def _progress_line(run: ResolvedRun, diagram, context, calibration, t) -> str:
    if calibration is not None and t < run.t_start:
        cal_ctx = calibration.GetMyContextFromRoot(context)
        p = calibration.GetOutputPort("calibration_progress").Eval(cal_ctx)
        n = run.scenario.calibration.n_poses
        return f"t = {t:6.1f} s  calibrating: pose {int(p[0]) + 1 if p[0] < n else 'done'}/{n}"
    station = diagram.GetSubsystemByName("stewart_station")
    q = station.GetOutputPort("platform_pose_true").Eval(station.GetMyContextFromRoot(context))
    if diagram.HasSubsystemNamed("docking"):
        docking = diagram.GetSubsystemByName("docking")
        status = docking.GetOutputPort("docking_status").Eval(docking.GetMyContextFromRoot(context))
        depth = run.machine.mating.insertion_depth(q, run.home_pose) * 1e3
        jam = "  JAMMED" if status[STATUS_JAMMED] > 0.5 else ""
        return f"t = {t:6.1f} s  docking: depth {depth:7.2f} mm, contact {status[STATUS_CONTACT_FORCE]:6.1f} N{jam}"
    dp, dr = pose_error(q, run.target_pose)
    ep, er = np.linalg.norm(dp) * 1e3, math.degrees(np.linalg.norm(dr))
    return f"t = {t:6.1f} s  aligning: error {ep:8.3f} mm, {er:7.4f} deg"


def _summary_line(summary: dict) -> str:
    if "docking" in summary:
        return _docking_line(summary)
    verdict = "ALIGNED" if summary["converged"] else "NOT ALIGNED"
    if summary.get("faults"):
        verdict = f"FAULT ({summary['fault']}), {verdict}"
    return (
        f"{verdict}: final error {summary['final_position_error_mm']:.4f} mm, "
        f"{summary['final_orientation_error_deg']:.5f} deg; time to align "
        f"{'-' if summary['time_to_align_s'] is None else format(summary['time_to_align_s'], '.1f') + ' s'}; "
        f"external-force estimate error peak {summary['wrench_error']['force_peak_N']:.1f} N "
        f"(rms {summary['wrench_error']['force_rms_N']:.1f} N; low-passed as the intention sees it: peak "
        f"{summary['wrench_error']['low_passed']['force_peak_N']:.1f} N); limits hit: {summary['limits_hit'] or 'none'}"
    )


def _write_outputs(out, run, diagram, logs, summary, identification, meshcat, recording, outputs_so_far) -> dict:
    files = {}
    if identification is not None:
        files["calibration"] = out / "calibration.yaml"
        save_calibration(files["calibration"], identification)
    files.update(write_plots(out, run, logs, t_alignment=summary["calibration_end_s"] + MODEL_SETTLE))
    if "docking" in summary:
        files["plot_docking"] = write_docking_plot(out, run, logs, t_start=summary["operator_start_s"])
    dot = out / "diagram.dot"
    atomic_write_text(dot, diagram.GetGraphvizString(max_depth=1))
    files["diagram_dot"] = dot
    if shutil.which("dot"):
        svg = out / "diagram.svg"
        subprocess.run(["dot", "-Tsvg", str(dot), "-o", str(svg)], check=False, capture_output=True)
        if svg.exists():
            files["diagram_svg"] = svg
    if recording and meshcat is not None:
        from spft_drake.visualization.meshcat_wrench import write_recording_html

        files["replay"] = write_recording_html(meshcat, out / "replay.html")
    summary["outputs"] = {k: str(v) for k, v in {**outputs_so_far, **files}.items()}
    files["summary"] = out / "summary.json"
    atomic_write_json(files["summary"], summary)
    return files


def _docking_line(summary: dict) -> str:
    d = summary["docking"]
    verdict = d["outcome"].upper()
    if summary.get("faults"):
        verdict = f"FAULT ({summary['fault']}), {verdict}"
    seat = "-" if d["time_to_seat_s"] is None else f"{d['time_to_seat_s']:.1f} s"
    return (
        f"{verdict}: depth {d['final_depth_mm']:.2f} of {d['seat_depth_mm']:.1f} mm, pins"
        f" {max(d['pin_offsets_mm']):.3f} mm off their bores' axes; time to seat {seat}; contact force peak"
        f" {d['peak_contact_force_true_N']:.1f} N true, {d['peak_contact_force_seen_N']:.1f} N seen"
        f" (limit {d['contact_force_limit_N']:.0f} N); jams {d['jams']}; limits hit: {summary['limits_hit'] or 'none'}"
    )
