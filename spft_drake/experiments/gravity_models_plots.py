"""Figures of ``spft experiment gravity-models``: per-pose errors, worst-pose bars, held-out errors.

Each function takes the summary (or one case of it, SI) and returns a
matplotlib Figure; the caller saves it. Forces in N and torques in N·mm, on
log scales where the noise-free extended model sits orders of magnitude
below the paper's.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from spft_drake.experiments.scenario import POSE_AXES  # noqa: E402

COLORS = {"paper": "tab:blue", "extended": "tab:orange"}
LABELS = {"paper": "paper's model", "extended": "extended model"}
#: Floor of the log scales (N, N·mm): values below it are drawn at it.
LOG_FLOOR = 1e-3


def _paper_units(axis: str, value: float) -> float:
    return value * 1e3 if axis in ("x", "y", "z") else math.degrees(value)


def _floor(values) -> np.ndarray:
    return np.maximum(np.asarray(values, dtype=float), LOG_FLOOR)


def per_pose_figure(entry: dict, targets: dict):
    """Force error |F̄ − F_c| (top) and largest torque error (bottom) per sweep pose, both models.

    Solid: with the default noise; dashed: noise-free; grey: the RMS error an
    exact extended model would show with this noise (pose mean plus calibration);
    dotted red: the targets (the paper model's worst times the ratio).
    """
    rows = entry["per_pose"]
    axes_names = [a for a in POSE_AXES if any(r["axis"] == a for r in rows)]
    fig, axes = plt.subplots(2, len(axes_names), figsize=(2.6 * len(axes_names) + 1.5, 6.4), squeeze=False)
    noisy = entry["worst"]["noisy"]
    target_f = noisy["paper"]["force"] * targets["force_ratio"]
    target_t = noisy["paper"]["torque"] * targets["torque_ratio"] * 1e3
    for k, a in enumerate(axes_names):
        sweep = sorted((r for r in rows if r["axis"] == a), key=lambda r: r["value"])
        v = [_paper_units(a, r["value"]) for r in sweep]
        for row, (what, scale) in enumerate((("force_error_norm", 1.0), ("torque_error_max", 1e3))):
            ax = axes[row, k]
            for kind in ("paper", "extended"):
                ax.plot(
                    v,
                    _floor([r[kind][what] * scale for r in sweep]),
                    "o-",
                    ms=3,
                    color=COLORS[kind],
                    label=f"{LABELS[kind]}",
                )
                if all("noise_free" in r for r in sweep):
                    ax.plot(
                        v,
                        _floor([r["noise_free"][kind][what] * scale for r in sweep]),
                        "--",
                        lw=1.2,
                        color=COLORS[kind],
                        label=f"{LABELS[kind]}, noise-free",
                    )
            if row == 0:
                ax.plot(
                    v,
                    [r["noise_only_force_rms"]["extended"] for r in sweep],
                    ":",
                    color="0.4",
                    lw=1.5,
                    label="noise only (RMS), exact model",
                )
                ax.axhline(
                    target_f,
                    color="tab:red",
                    ls=(0, (1, 2)),
                    lw=1.2,
                    label=f"target: paper's worst × {targets['force_ratio']:g}",
                )
            else:
                ax.axhline(
                    target_t,
                    color="tab:red",
                    ls=(0, (1, 2)),
                    lw=1.2,
                    label=f"target: paper's worst × {targets['torque_ratio']:g}",
                )
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.set_xlabel(f"{a} ({'mm' if a in ('x', 'y', 'z') else 'deg'})")
        if k == 0:
            axes[0, 0].set_ylabel("|F̄ − F_c| (N)")
            axes[1, 0].set_ylabel("largest |M̄ − M_c| (N·mm)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    extra = [(h, lab) for h, lab in zip(*axes[1, 0].get_legend_handles_labels(), strict=True) if lab not in labels]
    handles += [h for h, _ in extra]
    labels += [lab for _, lab in extra]
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7)
    for row in range(2):
        lo = min(ax.get_ylim()[0] for ax in axes[row])
        hi = max(ax.get_ylim()[1] for ax in axes[row])
        for ax in axes[row]:
            ax.set_ylim(lo, hi)
    fig.suptitle(
        f"Per-pose error of both gravity models, {entry['label']}\n(precision-map sweeps, Fig. 9/11 style)", fontsize=10
    )
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig


def worst_pose_figure(summary: dict):
    """Worst-pose force and torque error of each model, per case and run, with the targets."""
    groups = []
    for e in summary["cases"]:
        for run, name in (("noisy", "default noise"), ("noise_free", "noise-free")):
            if run in e["worst"]:
                groups.append((f"{e['label'].replace(', ', chr(10))}\n{name}", e, run))
    fig, axes = plt.subplots(1, 2, figsize=(max(9.0, 2.2 * len(groups) + 2), 5.8))
    t = summary["targets"]
    x = np.arange(len(groups))
    width = 0.38
    for ax, (what, scale, ratio, unit) in zip(
        axes,
        (("force", 1.0, t["force_ratio"], "N"), ("torque", 1e3, t["torque_ratio"], "N·mm")),
        strict=True,
    ):
        for i, kind in enumerate(("paper", "extended")):
            values = [g[1]["worst"][g[2]][kind][what] * scale for g in groups]
            ax.bar(x + (i - 0.5) * width, _floor(values), width, color=COLORS[kind], label=LABELS[kind])
        for j, (_, e, run) in enumerate(groups):
            target = e["worst"][run]["paper"][what] * scale * ratio
            ax.plot(
                [j + 0.02, j + width + 0.02],
                [target, target],
                color="tab:red",
                lw=2,
                label=f"target (paper's × {ratio:g})" if j == 0 else None,
            )
            if run == "noisy":
                expect = e["noise"]["noise_only"]["extended"][f"worst_{what}_median"] * scale
                ax.plot(
                    [j + width / 2],
                    [expect],
                    "kD",
                    ms=5,
                    label="noise only, exact model (median worst)" if j == 0 else None,
                )
            w = e["worst"][run]
            ax.annotate(
                f"{w[f'{what}_ratio']:.3g}",
                (j + width / 2, max(w["extended"][what] * scale, LOG_FLOOR)),
                textcoords="offset points",
                xytext=(0, 3),
                ha="center",
                fontsize=7,
            )
        ax.set_yscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels([g[0] for g in groups], fontsize=7)
        ax.set_ylabel(f"worst pose {'|F̄ − F_c|' if what == 'force' else 'largest torque error'} ({unit})")
        ax.grid(True, axis="y", which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
        ax.set_title(f"worst {what} error (number: ratio extended / paper)", fontsize=9)
    fig.suptitle("Worst pose of the sweeps: paper's vs extended gravity model")
    fig.tight_layout()
    return fig


def held_out_figure(summary: dict):
    """Force and torque error on held-out poses (another seed) and known loads, both models.

    Grey bars: twice the combined standard error (the pose mean's and the
    calibration's prediction_std), the size of error an exact model shows
    with this noise.
    """
    cases = [e for e in summary["cases"] if "held_out" in e]
    fig, axes = plt.subplots(2, len(cases), figsize=(6.5 * len(cases), 6.4), squeeze=False)
    for c, e in enumerate(cases):
        ho = e["held_out"]
        sets = [("unloaded", ho["poses"])] + [(ld["name"], ld["poses"]) for ld in ho["loads"]]
        pred = e["noise"]["prediction_std"]["extended"]
        labels, starts = [], []
        items = []
        for _name, rows in sets:
            starts.append(len(items))
            for j, r in enumerate(rows):
                items.append(r)
                labels.append(f"{j + 1}")
        x = np.arange(len(items))
        for row, (what, scale, unit) in enumerate((("force_error_norm", 1.0, "N"), ("torque_error_max", 1e3, "N·mm"))):
            ax = axes[row, c]
            for kind in ("paper", "extended"):
                y = np.array([r[kind][what] * scale for r in items])
                offset = -0.15 if kind == "paper" else 0.15
                ax.plot(x + offset, y, "o" if kind == "paper" else "s", ms=4, color=COLORS[kind], label=LABELS[kind])
            se = np.array([np.asarray(r["standard_error"], dtype=float) for r in items])
            if row == 0:
                bound = 2 * np.hypot(np.sqrt(np.sum(se[:, :3] ** 2, axis=1)), pred[0])
            else:
                bound = 2 * np.hypot(np.max(se[:, 3:], axis=1), pred[1]) * scale
            ax.bar(x, bound, 0.7, color="0.85", zorder=0, label="2 combined s.e. (exact model, noise only)")
            for s_idx, (name, _) in zip(starts, sets, strict=True):
                ax.axvline(s_idx - 0.5, color="0.6", lw=0.8)
                ax.text(s_idx - 0.4, 1.0, name, transform=ax.get_xaxis_transform(), fontsize=7, va="bottom")
            ax.set_xticks(x)
            ax.set_xticklabels(labels, fontsize=6)
            ax.set_ylim(bottom=0.0)
            ax.grid(True, axis="y", alpha=0.3)
            ax.set_ylabel(("|F̄ − F_c|" if row == 0 else "largest torque error") + f" ({unit})")
            if row == 1:
                ax.set_xlabel("held-out pose (unloaded, then each known load)")
        axes[0, c].set_title(f"{e['label']}", fontsize=10, pad=14)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle("Held out: poses and loads not used for identification (another noise seed)")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig
