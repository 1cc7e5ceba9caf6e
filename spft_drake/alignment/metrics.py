"""The alignment run's figures of merit, from its logs (evaluation: reads simulation truth)."""

import math

import numpy as np

from spft_drake.core.operator_model import pose_error
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_STROKE_LIMIT,
    CONTROLLER_STATUS_WORKSPACE_LIMIT,
)

#: After the push falls below the release thresholds, the platform may take
#: this long to decelerate (debounce + deceleration at the acceleration limit).
QUIET_WINDOW = 0.5
#: After calibration, the identified model takes effect within this long.
MODEL_SETTLE = 0.3
#: The true pose may sit this far outside the workspace box (PD sag at a wall).
WORKSPACE_SLACK = 1e-4


def low_pass(t, x, time_constant: float) -> np.ndarray:
    """First-order low-pass of samples x (n, k) at times t, exactly discretised step by step, from x[0]."""
    y = np.array(x, dtype=float)
    if time_constant <= 0 or len(y) < 2:
        return y
    gains = -np.expm1(-np.diff(t) / time_constant)
    for k, gain in enumerate(gains, start=1):
        y[k] = y[k - 1] + gain * (y[k] - y[k - 1])
    return y


def wrench_error_figures(t, estimated, true, time_constant: float, counted=None) -> dict:
    """Peak and RMS of the force and torque error, per sample and low-passed (as the intention filters it).

    The per-sample figures are dominated by load-cell noise (~14 N on |F|
    per sample with the paper-sized noise); low-passed with the intention's
    time constant, both estimate and truth, they show the bias the
    controller acts on (model error, motion) with the noise averaged down.
    ``counted`` (booleans, one per sample; None: all) picks the samples the
    figures count; the low-pass runs through every sample.
    """

    def peak_rms(err):
        f, m = np.linalg.norm(err[:, :3], axis=1), np.linalg.norm(err[:, 3:], axis=1)
        if not f.size:
            return dict.fromkeys(("force_peak_N", "force_rms_N", "torque_peak_Nm", "torque_rms_Nm"), math.nan)
        return {
            "force_peak_N": float(f.max()),
            "force_rms_N": float(np.sqrt(np.mean(f**2))),
            "torque_peak_Nm": float(m.max()),
            "torque_rms_Nm": float(np.sqrt(np.mean(m**2))),
        }

    counted = slice(None) if counted is None else np.asarray(counted, dtype=bool)
    figures = peak_rms((estimated - true)[counted])
    low_passed = low_pass(t, estimated, time_constant) - low_pass(t, true, time_constant)
    figures["low_passed"] = peak_rms(low_passed[counted])
    figures["low_pass_time_constant_s"] = time_constant
    return figures


def pose_errors(poses, target) -> tuple[np.ndarray, np.ndarray]:
    """Position error norms (m) and rotation angles (rad) of each pose to the target."""
    errs = [pose_error(q, target) for q in poses]
    return np.array([np.linalg.norm(dp) for dp, _ in errs]), np.array([np.linalg.norm(dr) for _, dr in errs])


def alignment_metrics(run, logs: dict, *, t_start: float, t_calibration: float) -> dict:
    """Summary of an alignment run.

    Args:
        run: The run (``ResolvedRun``).
        logs: name -> (times, values) as ``simulate`` collects them.
        t_start: When the operator started pushing, s.
        t_calibration: When the calibration run ended, s.
    """
    scenario, geometry, target = run.scenario, run.geometry, run.target_pose
    t, q_true = logs["pose_true"]
    ep, er = pose_errors(q_true[-1:], target)
    final_p, final_r = float(ep[0]), float(er[0])

    t_al, aligned = logs["operator_aligned"]
    # The last time the operator said aligned (after any regrip), not the first.
    flag = (t_al >= t_start) & (aligned[:, 0] > 0.5)
    rises = np.flatnonzero(flag & ~np.r_[False, flag[:-1]])
    time_to_align = float(t_al[rises[-1]] - t_start) if rises.size and flag[-1] else None
    operator_aligned_at_end = bool(aligned[-1, 0] > 0.5)

    tw, w_true = logs["wrench_true"]
    sel = tw >= t_calibration + MODEL_SETTLE
    tau = scenario.estimator.intention.filter_time_constant
    wrench_error = wrench_error_figures(tw[sel], logs["wrench_estimated"][1][sel], w_true[sel], tau)
    if "wrench_gravity_compensated" in logs:
        # The same with the static (gravity) compensation alone: what the dynamic compensation removes.
        wrench_error["gravity_compensation_only"] = wrench_error_figures(
            tw[sel], logs["wrench_gravity_compensated"][1][sel], w_true[sel], tau
        )

    limits = []
    tc, status = logs["controller_status"]
    during = tc >= t_calibration
    if np.any(status[during, CONTROLLER_STATUS_WORKSPACE_LIMIT] > 0.5):
        limits.append("workspace (set-point clamped)")
    if np.any(status[during, CONTROLLER_STATUS_STROKE_LIMIT] > 0.5):
        limits.append("stroke (set-point held)")
    if not np.all(geometry.in_workspace(q_true, tolerance=WORKSPACE_SLACK)):
        limits.append("true pose left the workspace")
    _, lengths = logs["limb_lengths_true"]
    if np.any(lengths < geometry.stroke.min_length) or np.any(lengths > geometry.stroke.max_length):
        limits.append("limb stroke exceeded")

    # No motion below the thresholds: wherever the true push has stayed below
    # the release thresholds for QUIET_WINDOW, the set-point must stand still.
    thresholds = scenario.estimator.intention.thresholds()
    ratio = np.maximum(
        np.linalg.norm(w_true[:, :3], axis=1) / thresholds.force,
        np.linalg.norm(w_true[:, 3:], axis=1) / thresholds.torque,
    )
    quiet = ratio < thresholds.release_fraction
    window = max(1, int(round(QUIET_WINDOW / scenario.log_period)))
    run = np.zeros(quiet.size, dtype=int)
    for k in range(quiet.size):
        run[k] = run[k - 1] + 1 if (quiet[k] and k > 0) else int(quiet[k])
    ts, setpoint = logs["pose_setpoint"]
    step = np.r_[0.0, np.linalg.norm(np.diff(setpoint[:, :3], axis=0), axis=1)]
    n = min(step.size, run.size)
    still = (run[:n] >= window) & (ts[:n] >= t_calibration)
    creep = float(step[:n][still].max() / scenario.log_period) if np.any(still) else 0.0

    _, load_cells = logs["limb_forces_measured"]
    return {
        "converged": bool(
            operator_aligned_at_end
            and final_p <= scenario.position_tolerance
            and final_r <= scenario.orientation_tolerance
        ),
        "final_position_error_mm": final_p * 1e3,
        "final_orientation_error_deg": math.degrees(final_r),
        "tolerance": {
            "position_mm": scenario.position_tolerance * 1e3,
            "orientation_deg": math.degrees(scenario.orientation_tolerance),
        },
        "time_to_align_s": time_to_align,
        "operator_start_s": t_start,
        "calibration_end_s": t_calibration,
        "wrench_error": wrench_error,
        # The largest load-cell reading (what the machine's own cells would show).
        "max_limb_force_N": float(np.max(np.abs(load_cells))),
        "limits_hit": limits,
        "motion_below_threshold": {
            "max_setpoint_speed_m_per_s": creep,
            "moved": bool(creep > 1e-9),
        },
    }


#: A contact force below this counts as no contact (N).
CONTACT_THRESHOLD = 1.0


def contact_metrics(logs: dict) -> dict:
    """The ``contact`` entry of ``summary.json``: the pins' contact force, true and as the estimator saw it.

    True: the station's ``contact_wrench_true`` (the plant's contact results). As the estimator saw
    it: the compensated wrench the intention read minus the operator's true push (``wrench_true``),
    both at o1 in P: what of the estimate the contact explains. Every log row counts.
    """
    t, contact = logs["contact_wrench_true"]
    _, estimated = logs["wrench_estimated"]
    _, push = logs["wrench_true"]
    n = min(t.size, estimated.shape[0], push.shape[0])
    true = np.linalg.norm(contact[:n, :3], axis=1)
    seen = np.linalg.norm(estimated[:n, :3] - push[:n, :3], axis=1)
    touching = np.flatnonzero(true > CONTACT_THRESHOLD)
    return {
        "peak_force_true_N": float(true.max(initial=0.0)),
        "rms_force_true_N": float(np.sqrt(np.mean(true**2))) if n else 0.0,
        "peak_force_seen_N": float(seen.max(initial=0.0)),
        "rms_force_seen_N": float(np.sqrt(np.mean(seen**2))) if n else 0.0,
        "first_contact_s": float(t[touching[0]]) if touching.size else None,
        "time_in_contact_s": float(touching.size * (t[1] - t[0])) if touching.size and n > 1 else 0.0,
    }
