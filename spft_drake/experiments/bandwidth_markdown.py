"""``spft experiment bandwidth``'s figure (``bode.png``) and its section of the report, from the summary alone."""

import numpy as np

from spft_drake.experiments import markdown as md

EXPERIMENT = "bandwidth"
_AXES = ("fx", "fy", "fz", "mx", "my", "mz")


def bode_figure(summary: dict):
    """Gain and phase per axis: each case, with and without the inertial compensation, the model, its modes."""
    import matplotlib.pyplot as plt

    axes_names = summary["scenario"]["axes"]
    fig, grid = plt.subplots(2, len(axes_names), figsize=(3.2 * len(axes_names), 6.4), sharex=True, squeeze=False)
    f_n = summary["model"]["natural_frequencies_hz"]
    styles = {"held": ("C0", "held by the servos"), "moving": ("C3", "moving (closed loop)")}
    for j, axis in enumerate(axes_names):
        top, bottom = grid[0, j], grid[1, j]
        for case, (colour, label) in styles.items():
            rows = [r for r in summary["points"] if r["case"] == case and r["axis"] == axis]
            if not rows:
                continue
            f = [r["frequency"] for r in rows]
            top.semilogx(f, [r["gain"] for r in rows], "o-", color=colour, ms=3, label=f"{label}, compensated")
            top.semilogx(
                f, [r["static_gain"] for r in rows], "x--", color=colour, ms=4, lw=0.8, label=f"{label}, gravity only"
            )
            for key, style in (("phase_deg", "o-"), ("static_phase_deg", "x--")):
                phase = np.degrees(np.unwrap(np.radians([r[key] for r in rows])))
                bottom.semilogx(
                    f, phase, style, color=colour, ms=3 if style == "o-" else 4, lw=1.5 if style == "o-" else 0.8
                )
        curves = summary.get("model_curves", {})
        if axis in curves:
            top.semilogx(curves["frequency"], curves[axis]["gain"], "k-", lw=1.0, label="model, as the plant steps")
            top.semilogx(curves["frequency"], curves[axis]["gain_continuous"], "k:", lw=1.0, label="model, continuous")
        for fn in f_n:
            top.axvline(fn, color="0.6", lw=0.6)
            bottom.axvline(fn, color="0.6", lw=0.6)
        top.axhspan(0.9, 1.1, color="0.9", zorder=0)
        top.axhline(10 ** (-3 / 20), color="0.5", ls="--", lw=0.6)
        top.set_title(axis)
        top.set_ylim(0.0, max(2.0, 1.05 * max((r["gain"] for r in summary["points"]), default=1.0)))
        bottom.set_xlabel("frequency (Hz)")
        for ax in (top, bottom):
            ax.grid(True, which="both", alpha=0.3)
    grid[0, 0].set_ylabel("gain: estimated / true")
    grid[1, 0].set_ylabel("phase (deg)")
    grid[0, 0].legend(fontsize=6, loc="lower left")
    fig.suptitle("Estimated / true wrench at the operator point; grey: the model's natural frequencies", fontsize=10)
    fig.tight_layout()
    return fig


def _hz(value, unit: str = "") -> str:
    return "beyond the sweep" if value is None else md.num(value, 3) + unit


def _table_rows(cases: dict) -> list[list[str]]:
    """One row per case and axis: the low-frequency figures, the crossings, the peaks."""
    rows = []
    for case, axes in cases.items():
        for axis in _AXES:
            if axis not in axes:
                continue
            a = axes[axis]
            rows.append(
                [
                    case,
                    axis,
                    f"{a['low_gain']:.4f} ± {a['low_gain_std']:.4f}",
                    f"{a['low_phase_deg']:.2f} ± {a['low_phase_std_deg']:.2f}",
                    md.num(a["delay_s"] * 1e3, 3),
                    _hz(a["error_10pct_hz"]),
                    _hz(a["static_error_10pct_hz"]),
                    _hz(a["minus_3db_hz"]),
                    f"{md.num(a['peak_hz'], 3)} ({a['peak_gain']:.2f})",
                    f"{md.num(a['model_peak_hz_at_sweep'], 3)} ({a['model_peak_gain_at_sweep']:.2f})",
                    f"{md.num(a['model_peak_hz'], 3)} ({a['model_peak_gain']:.2f})",
                    f"{100 * a['model_gain_ratio_max_deviation']:.1f} %",
                ]
            )
    return rows


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The experiment's section: the table per case and axis, the model beside it, the figures that matter."""
    s, h, model = summary, summary["headline"], summary["model"]
    sc = s["scenario"]
    rows = _table_rows(s["cases"])
    f_n = ", ".join(md.num(x, 3) for x in model["natural_frequencies_hz"])
    zeta = ", ".join(f"{x:.2f}" for x in model["damping_ratios"])
    text = [
        f"A sine at the operator point {np.round(sc['operator_point'], 3).tolist()} m, one axis at a time, over"
        f" {len(sc['frequencies_hz'])} frequencies from {sc['frequencies_hz'][0]:g} to {sc['frequencies_hz'][-1]:g} Hz;"
        f" the window holds at least {sc['sweep']['periods']} whole periods and {sc['sweep']['min_window']:g} s"
        f" (noise on, seeded). Held: {sc['held']['force']:g} N or {sc['held']['torque']:g} N·m, the intention"
        f" idle. Moving: a steady {sc['moving']['push']:g} N push"
        + (f" ({1e3 * sc['moving_speed_m_per_s']:.2f} mm/s)" if "moving_speed_m_per_s" in sc else "")
        + f" plus {sc['moving']['force']:g} N or {sc['moving']['torque']:g} N·m. Gain and phase: estimated over true,"
        " compensated (inertial compensation on) and gravity only, from the same run. ± is one standard deviation"
        " from the noise left in the window; a crossing counts once the gain passes the level by more than"
        " 2 of them.",
        "",
        md.table(
            [
                "case",
                "axis",
                f"gain at {sc['frequencies_hz'][0]:g} Hz",
                "phase (deg)",
                "delay (ms)",
                "10 % error (Hz)",
                "gravity only (Hz)",
                "-3 dB (Hz)",
                "peak (Hz, gain)",
                "model, same points",
                "model peak (Hz, gain)",
                "largest |sweep / model - 1|",
            ],
            rows,
        ),
        "",
        f"The model (the moving system, {model['moving_mass_kg']:.1f} kg, and the legs on six axial servo springs of"
        f" {model['leg_stiffness_N_per_m']:.3g} N/m): natural frequencies {f_n} Hz, damping ratios {zeta} (the legs'"
        f" kd); the rigid system alone {', '.join(md.num(x, 3) for x in model['rigid_only_natural_frequencies_hz'])}"
        " Hz."
        f" 100 N at the operator point moves it {model['static_deflection_um_per_100N']:.2f} µm. The model's peak is"
        " the response as the plant steps (backward Euler at"
        f" {1e3 * model['plant_time_step_s']:g} ms, which damps the modes); the continuous one peaks higher.",
        "",
        f"Held: low-frequency gain within {h['held_low_gain_error_max']:.4f} of 1"
        f" (noise ±{h['held_low_gain_std_max']:.4f}), phase within {h['held_low_phase_max_deg']:.2f} deg; the error"
        f" first passes 10 % at {_hz(h['held_error_10pct_hz_min'], ' Hz')} (worst axis), -3 dB at"
        f" {_hz(h['held_minus_3db_hz_min'], ' Hz')}.",
    ]
    if h.get("moving_static_max_error_below_10hz") is not None:
        text.append(
            f"Moving: with the inertial compensation 10 % at {_hz(h['moving_error_10pct_hz_min'], ' Hz')}; without"
            f" it {_hz(h['moving_static_error_10pct_hz_min'], ' Hz')}. Up to 10 Hz the worst error is"
            f" {100 * h['moving_max_error_below_10hz']:.0f} % with it,"
            f" {100 * h['moving_static_max_error_below_10hz']:.0f} % without."
        )
    if s.get("failed"):
        text += ["", f"**{len(s['failed'])} runs failed** and are left out:"] + [
            f"- {f['label']}: {f['error']}" for f in s["failed"]
        ]
    text += ["", md.figure(md.join_path(figure_dir, "bode.png"), "Gain and phase per axis, both cases")]
    return "\n".join(text)


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview."""
    h = summary["headline"]
    return [
        [
            "bandwidth (held): 10 % error, -3 dB, first natural frequency",
            "not in the paper",
            f"{_hz(h['held_error_10pct_hz_min'], ' Hz')}, {_hz(h['held_minus_3db_hz_min'], ' Hz')},"
            f" {md.num(h['first_natural_frequency_hz'], 3)} Hz",
        ]
    ]
