"""What a docking run reports: seated or not, the depth, time to seat, jams, limits, and a plot.

From the logs ``simulate`` collects: the true pose (simulation truth: the
insertion depth and where the pins stand in their bores), the plant's contact
wrench, and the docking law's own status (what the machine would know).
"""

import math
from pathlib import Path

import numpy as np

from spft_drake.alignment.metrics import contact_metrics
from spft_drake.core.docking import (
    STATUS_CONTACT_FORCE,
    STATUS_JAMMED,
    STATUS_LIMIT,
)
from spft_drake.core.kinematics import rotation_matrix

#: A pin counts as in its bore when it is off the bore's axis (``pin_offsets``) by at most the play of
#: the bore as built (``bore_play``) plus this, m: the contact's own give (2 MN/m: 25 um at 50 N).
IN_BORE_GIVE = 5.0e-5


def bore_play(fixture) -> float:
    """How far a pin's axis can stand off the bore's (m).

    The bore is a polygon of ``segments`` flat faces at ``bore_radius`` from its axis. The pin's axis
    keeps ``pin_radius`` from every face, so it stays inside the polygon of the same faces moved in
    by the pin's radius; its farthest points are that polygon's corners, at
    ``(bore_radius - pin_radius) / cos(pi / segments)``.
    """
    return (fixture.bore_radius - fixture.pin_radius) / math.cos(math.pi / fixture.segments)


def insertion_depths(fixture, home, poses) -> np.ndarray:
    """The pins' depth past the bushing entries for each pose (m; negative before), as ``insertion_depth``."""
    return np.array([fixture.insertion_depth(q, home) for q in poses])


def pin_offsets(fixture, home, pose) -> np.ndarray:
    """Each pin's distance from its bore's axis (m), where the pin ends at full radius (its tip's
    hemisphere's centre, ``pin_radius`` behind the tip) at ``pose``.

    That section is the deepest the bore's faces hold to the bore's play; the tip itself, on the
    narrowing hemisphere, swings further off the axis by the pin's tilt times its radius.
    """
    q, seat = np.asarray(pose, dtype=float), fixture.seated_pose(home)
    R, R_seat = rotation_matrix(q[3:]), rotation_matrix(seat[3:])
    a = R_seat @ fixture.axis
    out = []
    for root, entry in zip(np.asarray(fixture.pins, dtype=float), fixture.entry_points(), strict=True):
        end = q[:3] + R @ (root + (fixture.pin_length - fixture.pin_radius) * fixture.axis)
        d = end - (seat[:3] + R_seat @ entry)
        out.append(float(np.linalg.norm(d - (d @ a) * a)))
    return np.array(out)


def _rises(flag: np.ndarray) -> int:
    return int(np.count_nonzero(flag & ~np.r_[False, flag[:-1]]))


def docking_metrics(run, logs: dict, *, t_start: float) -> dict:
    """The ``docking`` entry of ``summary.json``.

    Seated: the pins reached ``seat_depth`` (less the operator's ``seat_tolerance``, where the
    operator lets go), stayed within twice that of it to the end (the legs give back a little of the
    push once it is gone), and each pin stands in its bore at the end: off its axis (``pin_offsets``)
    by no more than the bore's play (``bore_play``) and the contact's give.
    """
    scenario, machine = run.scenario, run.machine
    fixture, home = machine.mating, machine.home_pose
    t, poses = logs["pose_true"]
    depth = insertion_depths(fixture, home, poses)
    tolerance = scenario.docking_operator.seat_tolerance
    reach = fixture.seat_depth - tolerance
    offsets = pin_offsets(fixture, home, poses[-1])
    in_bores = bool(np.all(offsets <= bore_play(fixture) + IN_BORE_GIVE))
    reached = np.flatnonzero((depth >= reach) & (t >= t_start))
    seated = bool(reached.size and depth[-1] >= fixture.seat_depth - 2.0 * tolerance and in_bores)
    ts, status = logs["docking_status"]
    jammed = status[:, STATUS_JAMMED] > 0.5
    contact = contact_metrics(logs)
    limit = scenario.docking.contact_force_limit
    if seated:
        outcome = "seated"
    elif jammed.size and jammed[-1]:
        outcome = "jammed"
    else:
        outcome = "not seated"
    return {
        "outcome": outcome,
        "seated": seated,
        "final_depth_mm": float(depth[-1] * 1e3),
        "seat_depth_mm": fixture.seat_depth * 1e3,
        "pin_offsets_mm": (offsets * 1e3).tolist(),
        "radial_clearance_mm": fixture.radial_clearance * 1e3,
        "bore_play_mm": bore_play(fixture) * 1e3,
        "time_to_seat_s": float(t[reached[0]] - t_start) if reached.size and seated else None,
        "jams": _rises(jammed),
        "jammed_at_end": bool(jammed.size and jammed[-1]),
        "contact_force_limit_N": limit,
        "contact_force_target_N": scenario.docking.contact_force_target,
        "peak_contact_force_true_N": contact["peak_force_true_N"],
        "rms_contact_force_true_N": contact["rms_force_true_N"],
        "peak_contact_force_seen_N": contact["peak_force_seen_N"],
        # The law saw the estimate past the limit (and backed off); the plant's force past it.
        "limit_hit_by_estimate": bool(np.any(status[:, STATUS_LIMIT] > 0.5)),
        "limit_hit_true": bool(contact["peak_force_true_N"] > limit),
        "misalignment": {
            "lateral_mm": scenario.docking_operator.lateral_misalignment * 1e3,
            "angular_deg": math.degrees(scenario.docking_operator.angular_misalignment),
            "roll_deg": math.degrees(scenario.docking_operator.roll_misalignment),
            "seed": scenario.docking_operator.seed,
        },
    }


def write_docking_plot(out: Path, run, logs: dict, *, t_start: float) -> Path:
    """``docking.png``: the insertion depth, and the contact force true, seen and as the law judged it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spft_drake.alignment.plots import _save

    scenario, machine = run.scenario, run.machine
    t, poses = logs["pose_true"]
    keep = t >= t_start - 0.5
    depth = insertion_depths(machine.mating, machine.home_pose, poses[keep]) * 1e3
    tc, contact = logs["contact_wrench_true"]
    _, estimated = logs["wrench_estimated"]
    _, push = logs["wrench_true"]
    ts, status = logs["docking_status"]
    n = min(tc.size, estimated.shape[0], push.shape[0])
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    ax[0].plot(t[keep], depth, color="C0")
    ax[0].axhline(machine.mating.seat_depth * 1e3, color="0.4", ls="--", lw=1, label="seat depth")
    ax[0].axhline(0.0, color="0.7", lw=0.8)
    ax[0].set_ylabel("insertion depth (mm)")
    ax[0].legend(loc="lower right")
    sel = tc[:n] >= t_start - 0.5
    ax[1].plot(tc[:n][sel], np.linalg.norm(contact[:n, :3], axis=1)[sel], color="C3", lw=1, label="true (plant)")
    seen = np.linalg.norm(estimated[:n, :3] - push[:n, :3], axis=1)
    ax[1].plot(tc[:n][sel], seen[sel], color="C0", lw=0.6, alpha=0.6, label="seen (estimate - true push)")
    keep_s = ts >= t_start - 0.5
    ax[1].plot(ts[keep_s], status[keep_s, STATUS_CONTACT_FORCE], color="C2", lw=0.8, label="docking law's |F_c|")
    ax[1].axhline(scenario.docking.contact_force_limit, color="C3", ls="--", lw=1, label="limit")
    ax[1].axhline(scenario.docking.contact_force_target, color="C2", ls=":", lw=1, label="target")
    jam = status[:, STATUS_JAMMED] > 0.5
    if np.any(jam):
        ax[1].fill_between(ts, 0, 1, where=jam, color="C1", alpha=0.2, transform=ax[1].get_xaxis_transform())
    ax[1].set_ylabel("contact force (N)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper right", fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].set_title("docking: pins into the bushings (shaded: jammed)")
    return _save(fig, out / "docking.png")
