"""Plots of an alignment run (PNG): pose error, true vs estimated wrench, intention."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from spft_drake.core.operator_model import pose_error  # noqa: E402
from spft_drake.core.wrench import wrench_about_point  # noqa: E402
from spft_drake.systems.intention_recognition import INTENTION_MAGNITUDE, INTENTION_MOTION  # noqa: E402


def _save(fig, path: Path) -> Path:
    # Write beside and rename, so a crash never leaves half a PNG.
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path


def write_plots(out: Path, run, logs: dict, *, t_alignment: float = 0.0) -> dict:
    """Write pose_error.png, wrench.png and intention.png into ``out``.

    The wrench and intention plots start at ``t_alignment`` (after the
    calibration run, whose moves and provisional gravity model would set
    their scale); the pose-error plot shows the whole run.
    """
    files = {}
    scenario, target = run.scenario, run.target_pose
    t, q = logs["pose_true"]
    errs = [pose_error(x, target) for x in q]
    dp = np.array([e[0] for e in errs]) * 1e3
    dr = np.degrees(np.array([e[1] for e in errs]))
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for k, c in enumerate("xyz"):
        ax[0].plot(t, dp[:, k], label=f"{c}")
        ax[1].plot(t, dr[:, k], label=f"about {c}")
    ax[0].set_ylabel("position error (mm)")
    ax[1].set_ylabel("orientation error (deg)")
    ax[1].set_xlabel("time (s)")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right")
    for a in ax:
        a.axvspan(0.0, t_alignment, color="0.9", zorder=0)
    ax[0].set_title("target minus true pose (error to go), in B; shaded: calibration run")
    files["plot_pose_error"] = _save(fig, out / "pose_error.png")

    tw, w_true = logs["wrench_true"]
    te, w_est = logs["wrench_estimated"]
    keep_w, keep_e = tw >= t_alignment, te >= t_alignment
    tw, w_true, te, w_est = tw[keep_w], w_true[keep_w], te[keep_e], w_est[keep_e]
    # Where the intention judges it: the moment about the operator point.
    p = run.operator_point
    w_true, w_est = wrench_about_point(w_true, p), wrench_about_point(w_est, p)
    names = ["Fx (N)", "Fy (N)", "Fz (N)", "Mx (N·m)", "My (N·m)", "Mz (N·m)"]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for k in range(6):
        a = ax[k % 3, k // 3]
        a.plot(te, w_est[:, k], lw=0.6, color="tab:blue", label="estimated (compensated)")
        a.plot(tw, w_true[:, k], lw=1.0, color="tab:red", label="true")
        a.set_ylabel(names[k])
        a.grid(True, alpha=0.3)
    ax[0, 0].legend(loc="upper right", fontsize=8)
    for a in ax[-1]:
        a.set_xlabel("time (s)")
    fig.suptitle(f"external wrench at the operator point {np.round(p, 3).tolist()} m, in P (as the intention sees it)")
    files["plot_wrench"] = _save(fig, out / "wrench.png")

    ti, intention = logs["intention"]
    keep_i = ti >= t_alignment
    ti, intention = ti[keep_i], intention[keep_i]
    th = scenario.estimator.intention
    fig, ax = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    ax[0].step(ti, intention[:, INTENTION_MOTION], where="post")
    ax[0].set_yticks([0, 1, 2], ["idle", "translate", "rotate"])
    ax[0].set_title("recognised intention")
    ax[1].plot(tw, np.linalg.norm(w_true[:, :3], axis=1), lw=0.8, label="|F| true (N)")
    ax[1].plot(tw, np.linalg.norm(w_true[:, 3:], axis=1), lw=0.8, label="|M| true (N·m)")
    ax[1].plot(ti, intention[:, INTENTION_MAGNITUDE], lw=0.6, label="magnitude recognised")
    ax[1].axhline(th.force_threshold, ls="--", color="k", lw=0.7, label=f"{th.force_threshold:g} N")
    ax[1].axhline(th.torque_threshold, ls=":", color="k", lw=0.7, label=f"{th.torque_threshold:g} N·m")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper right", fontsize=8)
    for a in ax:
        a.grid(True, alpha=0.3)
    files["plot_intention"] = _save(fig, out / "intention.png")
    return files
