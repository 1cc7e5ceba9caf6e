"""Figures of the experiments, in the manner of the paper's Figs. 6, 8, 9 and 11.

Each function returns a matplotlib Figure (Agg backend); the caller saves it
(``OutputFolder.save_figure``). Torques are drawn in N·mm and poses in mm
and deg, the paper's units, since these figures sit beside the paper's.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import cm, colors  # noqa: E402

COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: Factor from SI to the paper's units per wrench component (N, N·mm).
PAPER_SCALE = np.array([1.0, 1.0, 1.0, 1e3, 1e3, 1e3])
PAPER_UNITS = ("N", "N", "N", "N·mm", "N·mm", "N·mm")


def known_load_figure(set1, set2, expected, mean1, std1):
    """Fig. 8: each component over the samples, with the expected value and the first set's ±3 sigma.

    Args:
        set1, set2: Compensated wrenches of the two sets, (N1, 6), (N2, 6), SI.
        expected: The expected wrench (6,), SI.
        mean1, std1: Mean and sample standard deviation of the first set (6,), SI.
    """
    fig, axes = plt.subplots(3, 2, figsize=(11, 8.5), sharex=True)
    n1, n2 = set1.shape[0], set2.shape[0]
    k1, k2 = np.arange(1, n1 + 1), np.arange(n1 + 1, n1 + n2 + 1)
    for c in range(6):
        ax = axes[c % 3, c // 3]
        s = PAPER_SCALE[c]
        ax.plot(k1, set1[:, c] * s, ".", ms=2, color="tab:blue", label="set 1 (precision figures)")
        ax.plot(k2, set2[:, c] * s, ".", ms=2, color="tab:orange", label="set 2 (checked against set 1)")
        ax.axhline(expected[c] * s, color="k", lw=1.5, label="expected")
        for sign in (-1, 1):
            ax.axhline((mean1[c] + sign * 3 * std1[c]) * s, color="0.4", lw=0.8, ls="--")
        ax.set_ylabel(f"{COMPONENTS[c]} ({PAPER_UNITS[c]})")
        ax.grid(True, alpha=0.3)
    axes[2, 0].set_xlabel("measurement")
    axes[2, 1].set_xlabel("measurement")
    axes[0, 0].legend(loc="upper right", fontsize=7, markerscale=4)
    fig.suptitle("Known load, compensated: measurements, expected value (black), set 1 mean ± 3σ (dashed)")
    fig.tight_layout()
    return fig


def pose_count_figure(ns, quantiles, needed_n, paper_n, *, band_label="10–90 % of draws"):
    """Fig. 6: the 3 sigma fluctuation of each compensated component against the number of poses n.

    Args:
        ns: The n studied, (k,).
        quantiles: dict with "median", "low", "high": (k, 6) each, SI.
        needed_n: The n this platform needs (None if never reached).
        paper_n: The paper's choice (18).
    """
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
    for c in range(6):
        ax = axes[c // 3, c % 3]
        s = PAPER_SCALE[c]
        ax.fill_between(ns, quantiles["low"][:, c] * s, quantiles["high"][:, c] * s, color="tab:blue", alpha=0.2)
        ax.plot(ns, quantiles["median"][:, c] * s, "o-", ms=3, color="tab:blue", label="median of draws")
        ax.axvline(paper_n, color="k", ls=":", lw=1, label=f"paper's n = {paper_n}")
        if needed_n is not None:
            ax.axvline(needed_n, color="tab:red", ls="--", lw=1, label=f"needed here: n = {needed_n}")
        ax.set_title(f"{COMPONENTS[c]}: 3σ over validation poses ({PAPER_UNITS[c]})", fontsize=9)
        ax.set_ylim(0, 1.15 * max(float(np.nanmax(quantiles["high"][:, c] * s)), 1e-12))
        ax.grid(True, alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("calibration poses n")
    axes[0, 0].legend(fontsize=7, loc="upper right", title=band_label, title_fontsize=7)
    fig.suptitle("Fluctuation of the compensated F/T on unloaded validation poses, against n")
    fig.tight_layout()
    return fig


def _axis_value_in_paper_units(axis: str, value: float) -> float:
    return value * 1e3 if axis in ("x", "y", "z") else math.degrees(value)


def precision_map_figure(rows, *, kind: str, title: str):
    """Fig. 9 / 11 for one kind of sweep: (a) force-error arrows at each pose coloured by magnitude,
    (b) torque accuracy against the pose parameter.

    Args:
        rows: Per-pose dicts with "axis", "value" (m or rad), "force_error" (3,), "torque_error" (3,), SI.
        kind: "translation" (x, y, z in mm) or "rotation" (alpha, beta, gamma in deg).
        title: Figure title.
    """
    axes_names = ("x", "y", "z") if kind == "translation" else ("alpha", "beta", "gamma")
    unit = "mm" if kind == "translation" else "deg"
    rows = [r for r in rows if r["axis"] in axes_names]
    fig = plt.figure(figsize=(13, 5.8))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    if rows:
        P = np.zeros((len(rows), 3))
        for j, r in enumerate(rows):
            P[j, axes_names.index(r["axis"])] = _axis_value_in_paper_units(r["axis"], r["value"])
        E = np.array([r["force_error"] for r in rows], dtype=float)
        mag = np.linalg.norm(E, axis=1)
        norm = colors.Normalize(vmin=0.0, vmax=max(float(mag.max()), 1e-9))
        cmap = matplotlib.colormaps["jet"]
        reach = 1.15 * (float(np.max(np.abs(P))) or 1.0)
        span = 2 * reach
        # Arrows of equal drawn length (the direction), coloured by the magnitude, as in the paper.
        unit_e = E / np.maximum(mag, 1e-12)[:, None]
        length = 0.12 * span
        ax3.scatter(P[:, 0], P[:, 1], P[:, 2], c=mag, cmap=cmap, norm=norm, s=40, depthshade=False)
        for p, u, m in zip(P, unit_e, mag, strict=True):
            ax3.quiver(*p, *(u * length), color=cmap(norm(m)), arrow_length_ratio=0.3, linewidth=1.2)
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax3, shrink=0.7, pad=0.1, label="|F error| (N)")
        for setter in (ax3.set_xlim, ax3.set_ylim, ax3.set_zlim):
            setter(-reach, reach)
    labels = [f"{a} ({unit})" for a in axes_names]
    ax3.set_xlabel(labels[0])
    ax3.set_ylabel(labels[1])
    ax3.set_zlabel(labels[2])
    ax3.set_title(
        "(a) force error at each pose:\ndirection in P (arrow, equal lengths), magnitude (colour)", fontsize=9
    )

    ax = fig.add_subplot(1, 2, 2)
    styles = {"x": "-", "y": "--", "z": ":", "alpha": "-", "beta": "--", "gamma": ":"}
    markers = ("o", "s", "^")
    comp_colors = ("tab:blue", "tab:orange", "tab:green")
    for a in axes_names:
        sweep = sorted((r for r in rows if r["axis"] == a), key=lambda r: r["value"])
        if not sweep:
            continue
        v = [_axis_value_in_paper_units(a, r["value"]) for r in sweep]
        T = np.array([r["torque_error"] for r in sweep], dtype=float) * 1e3
        for c in range(3):
            ax.plot(
                v,
                T[:, c],
                ls=styles[a],
                marker=markers[c],
                ms=4,
                color=comp_colors[c],
                label=f"A_M{'XYZ'[c]}, sweep of {a}",
            )
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel(f"pose parameter ({unit})")
    ax.set_ylabel("torque accuracy (N·mm)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="best")
    ax.set_title("(b) torque accuracy A_MX, A_MY, A_MZ against the pose parameter", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def force_accuracy_figure(rows, prediction, *, title: str, paper_worst=()):
    """|F error| per pose against the pose parameter, six panels, with the legs'-weight statics prediction.

    Args:
        rows: As ``precision_map_figure``; each also with "force_error_norm" (N).
        prediction: Per row, the statics prediction of |F error| (N), or None.
        title: Figure title.
        paper_worst: (axis, value, N) of the paper's worst poses, marked.
    """
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharey=True)
    for k, a in enumerate(("x", "y", "z", "alpha", "beta", "gamma")):
        ax = axes[k // 3, k % 3]
        idx = sorted((j for j, r in enumerate(rows) if r["axis"] == a), key=lambda j: rows[j]["value"])
        unit = "mm" if k < 3 else "deg"
        if idx:
            v = [_axis_value_in_paper_units(a, rows[j]["value"]) for j in idx]
            ax.plot(v, [rows[j]["force_error_norm"] for j in idx], "o-", ms=4, label="simulation")
            if prediction is not None:
                ax.plot(v, [prediction[j] for j in idx], "k--", lw=1, label="legs' weight (statics)")
        for axis, value, newtons in paper_worst:
            if axis == a:
                ax.plot([_axis_value_in_paper_units(a, value)], [newtons], "r*", ms=10, label="paper's worst")
        ax.set_xlabel(f"{a} ({unit})")
        ax.grid(True, alpha=0.3)
        if k % 3 == 0:
            ax.set_ylabel("|F̄ − F_c| (N)")
        if idx or any(w[0] == a for w in paper_worst):
            ax.legend(fontsize=7)
    values = [r["force_error_norm"] for r in rows] + [w[2] for w in paper_worst]
    if prediction is not None:
        values += list(prediction)
    axes[0, 0].set_ylim(0.0, 1.1 * max(max(values, default=1.0), 1e-9))  # shared by all panels
    fig.suptitle(title)
    fig.tight_layout()
    return fig
