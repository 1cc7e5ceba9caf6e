"""``run_cooperative``: simulate a cooperative alignment, and what it reached.

The run ends when the component's reference point and angles have stayed
within the tolerances of the target for ``hold_after_aligned``, or at
``max_alignment_time``. Its summary gives the final error at the reference
point, the largest internal wrench the plant saw (truth) against the largest
push, and how well the push the intention read (the estimate less the moving assembly's inertia, when
``estimator.dynamic_compensation`` is on) followed the truth (``push_error``, as an alignment run's
``wrench_error``: per 5 ms log row, and low-passed with the intention's filter), and how well the
internal wrench estimate followed the plant's, from its constraint forces (``internal_error``); each beside
the error the load cells' noise alone leaves.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.metrics import MODEL_SETTLE, wrench_error_figures
from spft_drake.alignment.runner import HeldFor, run_chunks
from spft_drake.cooperative.builder import LOGGED, build_cooperative_diagram
from spft_drake.cooperative.scenario import ResolvedCooperativeRun
from spft_drake.core.cooperative import pose_matrix
from spft_drake.core.kinematics import cross
from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text, json_text
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_STROKE_LIMIT,
    CONTROLLER_STATUS_WORKSPACE_LIMIT,
)

#: Why a run on machines is refused here (it reads the simulated cell's truth).
HARDWARE_REFUSED = (
    "this run simulates the cell (its summary reads the plant's truth); on the machines, run"
    " 'spft cooperative --hardware' (run_cooperative_on_hardware): accepted value false"
)

#: How long a run goes on after a protective stop (the pair decelerates and holds), s.
FAULT_HOLD = 0.5


@dataclass(frozen=True)
class CooperativeResult:
    """What a run did: ``summary`` (numbers, SI units) and the logs (name -> (times, rows))."""

    summary: dict
    logs: dict


def reference_error(run: ResolvedCooperativeRun, pose) -> tuple[float, float]:
    """(distance, m; largest angle error, rad) of the component's reference point and angles from the target."""
    X, X_target = pose_matrix(pose), pose_matrix(run.target_pose)
    p = np.asarray(run.cell.component.reference_point, dtype=float)
    distance = float(np.linalg.norm(X[:3, :3] @ p + X[:3, 3] - (X_target[:3, :3] @ p + X_target[:3, 3])))
    return distance, float(np.max(np.abs(np.asarray(pose)[3:] - run.target_pose[3:])))


def run_cooperative(
    run: ResolvedCooperativeRun, *, output_dir: Path | None = None, internal_loop: bool | None = None, meshcat=None
) -> CooperativeResult:
    """Simulate the run (see the module docstring); write its files (``write_outputs``) to ``output_dir`` if given.

    Raises:
        SpftInputError: for a run on machines (``hardware: true``): this run reads the simulated cell's truth.
    """
    scenario = run.scenario
    if scenario.hardware:
        raise SpftInputError(HARDWARE_REFUSED, field="hardware")
    diagram = build_cooperative_diagram(run, meshcat=meshcat, internal_loop=internal_loop)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station = diagram.GetSubsystemByName("cooperative_station")
    station_context = station.GetMyContextFromRoot(context)
    pose_port = station.GetOutputPort("component_pose_true")

    def aligned(t: float) -> bool:
        distance, angle = reference_error(run, pose_port.Eval(station_context))
        return distance <= scenario.position_tolerance and angle <= scenario.orientation_tolerance

    hold = HeldFor(aligned, scenario.hold_after_aligned, "aligned")
    checks = [hold]
    if diagram.HasSubsystemNamed("pair_safety"):
        # A protective stop: the run ends once the pair has had FAULT_HOLD s to come to rest.
        from spft_drake.core.fault_monitor import FAULT_STATUS_FAULTED

        safety = diagram.GetSubsystemByName("pair_safety")
        status = safety.GetOutputPort("fault_status")
        safety_context = safety.GetMyContextFromRoot(context)
        checks.append(HeldFor(lambda t: status.Eval(safety_context)[FAULT_STATUS_FAULTED] > 0.5, FAULT_HOLD, "fault"))
    if meshcat is not None:
        meshcat.StartRecording(frames_per_second=32.0)
    simulator.Initialize()
    t, reason = run_chunks(simulator, chunk=0.05, t_end=scenario.max_alignment_time, after=checks)
    logs = collect_logs(diagram, context, LOGGED)
    summary = summarize(run, logs, t, reason or "timed out", hold.first)
    result = CooperativeResult(summary, logs)
    if output_dir is not None:
        write_outputs(result, Path(output_dir), meshcat)
    return result


def collect_logs(diagram, context, names) -> dict:
    """name -> (times, rows) of each ``log_<name>`` logger ``diagram`` has, as ``context`` holds them."""
    logs = {}
    for name in names:
        if diagram.HasSubsystemNamed(f"log_{name}"):
            log = diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
            logs[name] = (log.sample_times().copy(), log.data().T.copy())
    return logs


def largest_attachment_force(rows, n: int) -> np.ndarray:
    """Per row of ``n`` stacked attachment wrenches [f; m], the largest attachment's force ``|f|``, N."""
    return np.linalg.norm(rows.reshape(len(rows), n, 6)[:, :, :3], axis=2).max(axis=1)


def write_table(path: Path, header, columns) -> Path:
    """A CSV of the columns side by side (each row a float's ``repr``), written whole or not at all."""
    table = np.column_stack(columns)
    lines = [",".join(header)] + [",".join(repr(float(v)) for v in row) for row in table]
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


#: The columns of ``cooperative_log.csv``, after ``t``.
LOG_COLUMNS = (
    [f"component_{a}" for a in ("x", "y", "z", "alpha", "beta", "gamma")]
    + [f"push_true_{a}" for a in ("fx", "fy", "fz", "mx", "my", "mz")]
    + [f"push_{a}" for a in ("fx", "fy", "fz", "mx", "my", "mz")]
    + ["internal_force_true", "internal_force"]
)


def write_outputs(result: CooperativeResult, out: Path, meshcat=None) -> list[Path]:
    """``summary.json``, ``cooperative_log.csv`` (SI units; the push true in W at the reference point, the
    estimate in C at the operator point; the largest attachment's internal force) and, with a Meshcat that
    recorded the run, ``replay.html``. Each file is written whole or not at all."""
    from spft_drake.visualization.meshcat_wrench import write_recording_html

    out.mkdir(parents=True, exist_ok=True)
    logs = result.logs
    t, poses = logs["component_pose_true"]
    n = logs["internal_wrench_true"][1].shape[1] // 6
    columns = [t, poses, logs["external_wrench_true"][1], logs["push"][1]] + [
        largest_attachment_force(logs[name][1], n) for name in ("internal_wrench_true", "internal_wrench")
    ]
    paths = [out / "summary.json", write_table(out / "cooperative_log.csv", ["t", *LOG_COLUMNS], columns)]
    atomic_write_text(paths[0], json_text(result.summary))
    if meshcat is not None:
        paths.append(write_recording_html(meshcat, out / "replay.html"))
    return paths


def summarize(run: ResolvedCooperativeRun, logs: dict, t_end: float, reason: str, aligned_at) -> dict:
    """The run's figures (see the module docstring)."""
    _, poses = logs["component_pose_true"]
    distance, angle = reference_error(run, poses[-1])
    _, internal = logs["internal_wrench_true"]
    _, pushes = logs["external_wrench_true"]
    _, estimated_push = logs["push"]
    _, estimated_internal = logs["internal_wrench"]
    n = len(run.names)
    internal_force = largest_attachment_force(internal, n)
    push_force = np.linalg.norm(pushes[:, :3], axis=1)
    moving = push_force > 1.0
    true_push = _push_at_operator_point(run, poses, pushes)
    times = logs["push"][0]
    if "push_compensated" in logs:
        # What the intention read: the push less the moving assembly's inertia, at the first platform's o1.
        estimated_push = _leader_to_operator_point(run, logs["push_compensated"][1])
    status = logs["controller_status"][1]
    # Judged while the motion law is enabled (the low-pass runs through the rest): on machines the start waits
    # for the links, and in a stop the ramps run on against machines that hold.
    settled = (times >= MODEL_SETTLE) & np.isfinite(estimated_push).all(axis=1)  # on machines, NaN before a status
    enabled = ~(status[:, CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5)[settled]
    return {
        **law_summary(run, logs, t_end, reason, aligned_at),
        "final_position_error_m": distance,
        "final_orientation_error_rad": angle,
        "max_push_N": float(push_force.max()),
        "max_internal_force_N": float(internal_force.max()),
        "max_internal_force_while_pushing_N": float(internal_force[moving].max()) if moving.any() else 0.0,
        "internal_to_push_ratio": float(internal_force.max() / push_force.max()) if push_force.max() > 0 else None,
        # As an alignment run's ``wrench_error`` (from MODEL_SETTLE on: before the estimators' first solves the
        # push is not yet the platforms', and the low-pass starts from the first sample; and while the motion law
        # is not in a protective stop): per sample and low-passed with the intention's filter; and the error the
        # load cells' noise alone leaves (the estimate's own standard errors). None: no such sample (a run on
        # machines that ended before it was enabled).
        "push_error": (
            {
                **wrench_error_figures(
                    times[settled],
                    estimated_push[settled],
                    true_push[settled],
                    run.scenario.estimator.intention.filter_time_constant,
                    counted=enabled,
                ),
                "noise_floor": noise_floor(run, logs["push_std"][1][settled][enabled]),
            }
            if enabled.any()
            else None
        ),
        # NaN rows (on machines, before the links' first statuses) left out.
        "max_estimated_internal_force_N": largest_finite(largest_attachment_force(estimated_internal, n)),
        # The internal wrench estimated against the plant's (its constraint forces), over the same samples.
        "internal_error": (
            internal_error(poses, internal, estimated_internal, logs["internal_wrench_std"][1], settled, enabled)
            if enabled.any()
            else None
        ),
    }


def law_summary(run: ResolvedCooperativeRun, logs: dict, t_end: float, reason: str, aligned_at) -> dict:
    """What the run's own logs say, on machines as in simulation: why it ended, the fault the pair latched,
    whether the motion law met its limits (the box that keeps every platform in its own, the strokes)."""
    status = logs["controller_status"][1]
    return {
        "reason": reason,
        "faults": faults(run, logs),
        "workspace_limit_hit": bool((status[:, CONTROLLER_STATUS_WORKSPACE_LIMIT] > 0.5).any()),
        "stroke_limit_hit": bool((status[:, CONTROLLER_STATUS_STROKE_LIMIT] > 0.5).any()),
        "t_end_s": float(t_end),
        "aligned_at_s": None if aligned_at is None else float(aligned_at),
    }


def internal_error(poses, truth, estimated, std, settled, enabled) -> dict:
    """RMS over the samples of each attachment's internal force and moment error (the estimate in C against
    the plant's truth, in W, turned into C at the true pose), the largest of the attachments, beside its noise
    floor (the estimate's own standard errors)."""
    rows = np.flatnonzero(settled)[enabled]
    n = truth.shape[1] // 6
    error = np.empty((len(rows), n, 6))
    for i, row in enumerate(rows):
        R = pose_matrix(poses[row])[:3, :3]
        error[i] = estimated[row].reshape(n, 6) - (truth[row].reshape(2 * n, 3) @ R).reshape(n, 6)
    sigma = std[rows].reshape(len(rows), n, 6)

    def rms(values, part):
        return float(np.sqrt(np.mean(np.sum(values[:, :, part] ** 2, axis=2), axis=0)).max())

    force, moment = slice(0, 3), slice(3, 6)
    return {
        "force_rms_N": rms(error, force),
        "torque_rms_Nm": rms(error, moment),
        "noise_floor": {"force_rms_N": rms(sigma, force), "torque_rms_Nm": rms(sigma, moment)},
    }


def largest_finite(values) -> float | None:
    """The largest finite value; None when there is none."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(values.max()) if values.size else None


def noise_floor(run: ResolvedCooperativeRun, push_std) -> dict:
    """The RMS of ``|F|`` and ``|M|`` error the load cells' noise leaves in the push (from its standard errors
    ``push_std``, one row per sample), per sample and through the intention's first-order filter (white
    noise at the estimator's period: its variance times ``(1 - a) / (1 + a)``, ``a = exp(-period / tau)``)."""
    estimator = run.scenario.estimator
    tau, period = estimator.intention.filter_time_constant, estimator.forward_kinematics.sample_period
    a = float(np.exp(-period / tau)) if tau > 0 else 0.0
    factor = float(np.sqrt((1.0 - a) / (1.0 + a)))
    force = float(np.sqrt(np.mean(np.sum(push_std[:, :3] ** 2, axis=1))))
    torque = float(np.sqrt(np.mean(np.sum(push_std[:, 3:] ** 2, axis=1))))
    return {
        "force_rms_N": force,
        "torque_rms_Nm": torque,
        "low_passed": {"force_rms_N": factor * force, "torque_rms_Nm": factor * torque},
    }


def _push_at_operator_point(run: ResolvedCooperativeRun, poses, pushes) -> np.ndarray:
    """The true push ([F; M] in W at the reference point) as the estimate gives it: at the operator point, in C."""
    lever = np.asarray(run.cell.component.reference_point, dtype=float) - run.operator_point
    out = np.empty_like(pushes)
    for i, (q, w) in enumerate(zip(poses, pushes, strict=True)):
        R = pose_matrix(q)[:3, :3]
        F, M = R.T @ w[:3], R.T @ w[3:]
        out[i] = np.concatenate([F, M + cross(lever, F)])
    return out


def _leader_to_operator_point(run: ResolvedCooperativeRun, wrenches) -> np.ndarray:
    """Wrenches [F; M] at the first platform's o1, in its P, as [F; M] at the operator point, in C (nominal)."""
    R = run.X_P0C[:3, :3].T
    p = run.in_leader(run.operator_point)
    F = wrenches[:, :3]
    M = wrenches[:, 3:] - cross(p, F)
    return np.hstack([F @ R.T, M @ R.T])


def faults(run: ResolvedCooperativeRun, logs: dict) -> list[dict]:
    """The fault the pair's safety latched, if any: which platform, its cause, limb and time."""
    from spft_drake.core.fault_monitor import (
        FAULT_CAUSES,
        FAULT_STATUS_CAUSE,
        FAULT_STATUS_DETECTED,
        FAULT_STATUS_FAULTED,
        FAULT_STATUS_LIMB,
        FAULT_STATUS_TIME,
    )

    if "fault_status" not in logs:
        return []
    times, statuses = logs["fault_status"]
    _, platforms = logs["faulted_platform"]
    latched = np.nonzero(statuses[:, FAULT_STATUS_FAULTED] > 0.5)[0]
    if not len(latched):
        return []
    i = latched[0]
    status = statuses[i]
    return [
        {
            "platform": run.names[int(platforms[i, 0]) - 1],
            "cause": FAULT_CAUSES[int(status[FAULT_STATUS_CAUSE])][0],
            "limb": int(status[FAULT_STATUS_LIMB]),
            "time_s": float(status[FAULT_STATUS_TIME]),
            "detected_s": float(status[FAULT_STATUS_DETECTED]),
            "logged_s": float(times[i]),
        }
    ]
