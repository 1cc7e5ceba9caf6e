"""The Markdown of ``spft experiment gravity-models``: its summary.md and its section of ``spft report``.

Paper units (N, N·mm, mm, deg), as the rest of the report; the summary is SI.
"""

import math

import numpy as np

from spft_drake.experiments import markdown as md

#: The ``experiment`` key of the summary (``spft report`` registers this module's writers under it).
EXPERIMENT = "gravity-models"
MODEL_NAMES = {"paper": "paper's model", "extended": "extended model"}
RUN_NAMES = {"noisy": "default noise", "noise_free": "noise-free"}


def _met(ratio: float, target: float) -> str:
    return f"{ratio:.3g} ({'met' if ratio <= target else 'not met'}, ≤ {target:g})"


def _worst_rows(summary: dict) -> list[list[str]]:
    t = summary["targets"]
    rows = []
    for e in summary["cases"]:
        for run in ("noisy", "noise_free"):
            if run not in e["worst"]:
                continue
            w = e["worst"][run]
            p, x = w["paper"], w["extended"]
            rows.append(
                [
                    e["label"],
                    RUN_NAMES[run],
                    f"{md.fixed(p['force'], 2)} at {p['force_pose']}",
                    f"{md.fixed(x['force'], 3)} at {x['force_pose']}",
                    _met(w["force_ratio"], t["force_ratio"]),
                    f"{md.fixed(p['torque'] * 1e3, 0)} ({p['torque_component']}) at {p['torque_pose']}",
                    f"{md.fixed(x['torque'] * 1e3, 1)} ({x['torque_component']}) at {x['torque_pose']}",
                    _met(w["torque_ratio"], t["torque_ratio"]),
                ]
            )
    return rows


def _needed_factor(e: dict, what: str, target: float) -> float | None:
    """How many times the samples (calibration and sweeps alike) an exact model needs to reach the target.

    The noise-only worst scales as 1 / sqrt(samples); the bar is the paper
    model's noise-free worst (its systematic error) times the target.
    """
    if "noise_free" not in e["worst"]:
        return None
    bar = e["worst"]["noise_free"]["paper"][what] * target
    noisy = e["noise"]["noise_only"]["extended"][f"worst_{what}_median"]
    return (noisy / bar) ** 2 if bar > 0 else None


def _noise_rows(summary: dict) -> list[list[str]]:
    t = summary["targets"]
    rows = []
    for e in summary["cases"]:
        n = e["noise"]
        pp, pe = n["prediction_std"]["paper"], n["prediction_std"]["extended"]
        ne = n["noise_only"]["extended"]
        nf = e["worst"].get("noise_free")
        kf = _needed_factor(e, "force", t["force_ratio"])
        kt = _needed_factor(e, "torque", t["torque_ratio"])
        rows.append(
            [
                e["label"],
                f"{md.fixed(n['pose_mean_force_computed_median'], 2)}"
                f" (max {md.fixed(n['pose_mean_force_computed_max'], 2)})",
                md.fixed(n["pose_mean_force_measured_median"], 2),
                f"{md.fixed(pp[0], 2)} / {md.fixed(pe[0], 2)} N;"
                f" {md.fixed(pp[1] * 1e3, 0)} / {md.fixed(pe[1] * 1e3, 0)} N·mm",
                f"{md.fixed(ne['worst_force_median'], 2)} [{md.fixed(ne['worst_force_p90'], 2)}] N;"
                f" {md.fixed(ne['worst_torque_median'] * 1e3, 0)} [{md.fixed(ne['worst_torque_p90'] * 1e3, 0)}] N·mm",
                f"{md.fixed(e['worst']['noisy']['extended']['force'], 2)} N;"
                f" {md.fixed(e['worst']['noisy']['extended']['torque'] * 1e3, 0)} N·mm",
                "n/a"
                if nf is None
                else f"{md.fixed(nf['extended']['force'], 3)} N; {md.fixed(nf['extended']['torque'] * 1e3, 1)} N·mm",
                "n/a" if kf is None else f"{md.num(kf, 2)}× ; {md.num(kt, 2)}×",
            ]
        )
    return rows


def _held_out_rows(summary: dict) -> list[list[str]]:
    rows = []

    def add(label, where, seed, count, s, *, z=True):
        p, x = s["paper"], s["extended"]
        rows.append(
            [
                label,
                where,
                str(seed),
                str(count),
                md.fixed(p["worst_force"], 2),
                md.fixed(x["worst_force"], 2),
                md.fixed(x["max_z_force"], 1) if z and "max_z_force" in x else "—",
                md.fixed(p["worst_torque"] * 1e3, 0),
                md.fixed(x["worst_torque"] * 1e3, 0),
            ]
        )

    for e in summary["cases"]:
        if "held_out" not in e:
            continue
        seeds = e["noise_seeds"]
        cr = e["calibration_residuals"]
        n_cal = summary["scenario"]["calibration"]["n_poses"]
        rows.append(
            [
                e["label"],
                "calibration poses (in sample: fit residual)",
                str(seeds["calibration_and_sweeps"]),
                str(n_cal),
                md.fixed(cr["paper"]["worst_force"], 2),
                md.fixed(cr["extended"]["worst_force"], 2),
                "—",
                md.fixed(cr["paper"]["worst_torque"] * 1e3, 0),
                md.fixed(cr["extended"]["worst_torque"] * 1e3, 0),
            ]
        )
        sweep = {
            kind: {
                "worst_force": e["worst"]["noisy"][kind]["force"],
                "worst_torque": e["worst"]["noisy"][kind]["torque"],
            }
            for kind in ("paper", "extended")
        }
        add(e["label"], "sweep poses (same run)", seeds["calibration_and_sweeps"], len(e["per_pose"]), sweep, z=False)
        ho = e["held_out"]
        add(e["label"], "random poses, unloaded", seeds["held_out"], len(ho["poses"]), ho["summary"])
        for ld in ho["loads"]:
            add(e["label"], f"{ld['name']} ({ld['mass']:g} kg)", ld["noise_seed"], len(ld["poses"]), ld["summary"])
        nf = e.get("noise_free", {})
        n_load = summary["scenario"]["held_out"]["load_poses"]
        if "held_out" in nf:
            add(e["label"], "noise-free: random poses", "—", len(ho["poses"]), nf["held_out"], z=False)
            for ld in nf.get("loads", []):
                add(e["label"], f"noise-free: {ld['name']}", "—", n_load, ld["summary"], z=False)
    return rows


def _load_effect_z(summary: dict) -> float | None:
    zs = [
        float(np.max(np.abs(np.asarray(r["load_effect_z"], dtype=float))))
        for e in summary["cases"]
        if "held_out" in e
        for ld in e["held_out"]["loads"]
        for r in ld["poses"]
    ]
    return max(zs) if zs else None


def _figures(summary: dict, figure_dir: str) -> list[str]:
    outputs = summary.get("outputs", [])
    figs = []
    for e in summary["cases"]:
        name = f"per_pose_{e['key']}.png"
        if name in outputs:
            figs.append(md.figure(md.join_path(figure_dir, name), f"Per-pose errors of both models, {e['label']}"))
    for name, caption in (
        ("worst_pose.png", "Worst pose per case: paper's vs extended model, with the targets"),
        ("held_out.png", "Held out: random poses and known loads, another noise seed"),
    ):
        if name in outputs:
            figs.append(md.figure(md.join_path(figure_dir, name), caption))
    return figs


def _percent(p: float) -> str:
    return f"above {100 * p:.0f} % of the draws"


def _noise_free_parts(e: dict, t: dict) -> list[str]:
    """The model's systematic error alone, and what the encoders' quantisation leaves of it."""
    nf = e["worst"].get("noise_free")
    if nf is None:
        return []
    statics = max(np.linalg.norm(np.asarray(r["legs_weight_statics"]["paper"])[:3]) for r in e["per_pose"])
    pose = e.get("noise_free", {}).get("pose_error")
    parts = [
        f"*Noise-free* (the model's systematic error alone), the paper's model leaves"
        f" {md.fixed(nf['paper']['force'], 2)} N at {nf['paper']['force_pose']} (the legs' weight, statics:"
        f" {md.fixed(statics, 2)} N at worst) and the extended model {md.fixed(nf['extended']['force'], 3)} N:"
        f" force ratio {nf['force_ratio']:.3g}, torque ratio {nf['torque_ratio']:.3g}."
    ]
    if pose is not None:
        parts.append(
            "What the extended model leaves is of the size of the encoders' 0.05 mm quantisation, which the"
            f" noise-free run keeps: FK of the quantised lengths is off the true pose by up to"
            f" {md.fixed(pose['translation_max'] * 1e6, 0)} µm and {md.num(math.degrees(pose['tilt_max']), 2)}°"
            f" of tilt, and the weight times that tilt is {md.fixed(pose['weight_times_tilt_max'], 3)} N."
        )
    return parts


def _corners_parts(e: dict, t: dict) -> list[str]:
    """The legs' weight over the whole box the sweeps span (its corners' statics)."""
    corners = e.get("workspace_corners_statics")
    if corners is None:
        return []
    return [
        "Over the whole box the sweeps span (its 64 corners, closed-form statics of the nominal machine)"
        f" the legs' weight leaves the paper's model up to {md.fixed(corners['paper']['force'], 2)} N and"
        f" {md.fixed(corners['paper']['torque'] * 1e3, 0)} N·mm, more than on the one-axis sweeps (the"
        f" extended model, whose leg terms are these statics, {md.num(corners['extended']['force'], 2)} N)."
    ]


def _noisy_parts(e: dict, t: dict) -> list[str]:
    """The worst pose with the default noise against what an exact model would show, force then torque."""
    w = e["worst"]["noisy"]
    n = e["noise"]
    ne = n["noise_only"]["extended"]
    pe = n["prediction_std"]["extended"]
    rank = n.get("measured_worst_percentile", {}).get("extended", {})
    k_f = _needed_factor(e, "force", t["force_ratio"])
    consistent = rank.get("force") is not None and rank["force"] <= 0.99
    return [
        f"*With the default noise* the extended model's worst pose reads {md.fixed(w['extended']['force'], 2)} N"
        f" (ratio {w['force_ratio']:.3g}). An exact model would show {md.fixed(ne['worst_force_median'], 2)} N"
        f" (median of the worst pose over these {len(e['per_pose'])} poses; 90 %:"
        f" {md.fixed(ne['worst_force_p90'], 2)} N)"
        + (f"; the measured worst is {_percent(rank['force'])}" if "force" in rank else "")
        + f". Each pose mean carries ±{md.fixed(n['pose_mean_force_computed_median'], 2)} N (RMS |ΔF|, from"
        f" the sensor figures and G; measured ±{md.fixed(n['pose_mean_force_measured_median'], 2)} N) and the"
        f" calibration ±{md.fixed(pe[0], 2)} N (its prediction_std, worst over the workspace; one error common"
        " to every pose). "
        + (
            "So the ratio reached is the noise floor over the paper model's error, not a model error"
            if consistent
            else "The measured worst is above what noise alone gives: part of it is model error"
        )
        + (
            f"; reaching {t['force_ratio']:g} with this noise needs about {md.num(k_f, 2)}× the samples at every"
            " pose, calibration included."
            if k_f is not None and k_f > 1
            else "."
        ),
        f"Torque: worst {md.fixed(w['extended']['torque'] * 1e3, 0)} N·mm against"
        f" {md.fixed(ne['worst_torque_median'] * 1e3, 0)} N·mm for an exact model"
        + (f" ({_percent(rank['torque'])})" if "torque" in rank else "")
        + f", ratio {w['torque_ratio']:.3g} (target {t['torque_ratio']:g}).",
    ]


def _held_out_parts(e: dict, t: dict) -> list[str]:
    """The held-out random poses, with noise and without."""
    ho = e.get("held_out")
    if ho is None:
        return []
    nfh = e.get("noise_free", {}).get("held_out")
    hs = ho["summary"]
    return [
        f"*Held out* ({len(ho['poses'])} random poses moving all six parameters, another seed): paper's"
        f" model up to {md.fixed(hs['paper']['worst_force'], 2)} N, extended"
        f" {md.fixed(hs['extended']['worst_force'], 2)} N"
        + (
            f" (noise-free {md.fixed(nfh['paper']['worst_force'], 2)} N against"
            f" {md.fixed(nfh['extended']['worst_force'], 3)} N)"
            if nfh is not None
            else ""
        )
        + "."
    ]


def _offsets_parts(e: dict, t: dict) -> list[str]:
    """Seeded load-cell offsets: what the extended model finds, and how they change both models' errors."""
    if "offsets" not in e:
        return []
    o = e["offsets"]
    true, ident, se = (np.asarray(o[k], dtype=float) for k in ("true", "identified", "standard_error"))
    dev = true - true.mean() - (ident - ident.mean())
    nf_text = ""
    if o.get("identified_noise_free") is not None:
        nf_dev = float(np.max(np.abs(np.asarray(o["identified_noise_free"]) - true)))
        nf_text = f"; noise-free each offset to {md.num(nf_dev, 2)} N"
    parts = [
        f"*Seeded load-cell offsets* [{', '.join(md.fixed(v, 2) for v in true)}] N: the extended model finds"
        f" [{', '.join(md.fixed(v, 2) for v in ident)}] ± [{', '.join(md.fixed(v, 1) for v in se)}] N (their"
        f" mean is nearly collinear with the weight; their differences, what the poses separate, to"
        f" {md.num(float(np.abs(dev).max()), 2)} N{nf_text})."
    ]
    change = o.get("change_from_nominal")
    if change is not None:
        parts.append(
            "On the same poses with the same seeds as the nominal machine, the offsets change the extended"
            f" model's errors by at most {md.num(change['extended']['force'], 2)} N and"
            f" {md.num(change['extended']['torque'] * 1e3, 2)} N·mm, the paper's (which has no term for"
            f" their torques) by {md.fixed(change['paper']['force'], 2)} N and"
            f" {md.fixed(change['paper']['torque'] * 1e3, 0)} N·mm."
        )
    return parts


#: The sentences of each case's explanation, in order; each takes (case, targets).
_EXPLAINERS = (_noise_free_parts, _corners_parts, _noisy_parts, _held_out_parts, _offsets_parts)


def _explanation(summary: dict) -> list[str]:
    """One paragraph per case: what limits each model's worst pose."""
    t = summary["targets"]
    return [
        " ".join([f"- **{e['label'].capitalize()}.**"] + [part for explain in _EXPLAINERS for part in explain(e, t)])
        for e in summary["cases"]
    ]


#: Headers of the markdown's three tables.
_WORST_HEADER = [
    "case",
    "run",
    "paper's model, force (N)",
    "extended, force (N)",
    "ratio",
    "paper's model, torque (N·mm)",
    "extended, torque (N·mm)",
    "ratio",
]
_NOISE_HEADER = [
    "case",
    "pose mean, computed (N)",
    "measured (N)",
    "calibration prediction_std",
    "exact model, noise only",
    "extended, measured",
    "extended, noise-free",
    "samples for targets",
]
_HELD_OUT_HEADER = [
    "case",
    "where",
    "noise seed",
    "poses",
    "paper's worst |ΔF| (N)",
    "extended worst |ΔF| (N)",
    "extended max z",
    "paper's worst torque (N·mm)",
    "extended worst torque (N·mm)",
]


def _intro(s: dict) -> str:
    """What was compared on which measurements, and the targets."""
    sc = s["scenario"]
    t = s["targets"]
    ranges = "; ".join(
        f"{key.replace('_', ' ')}: x, y, z ±{r['translation_range'] * 1e3:g} mm in {r['translation_step'] * 1e3:g} mm"
        f" steps, angles ±{math.degrees(r['rotation_range']):g}° in {math.degrees(r['rotation_step']):g}° steps"
        for key, r in sc["ranges"].items()
        if key in sc["configurations"]
    )
    h = sc["held_out"]
    return (
        f"Both gravity models — the paper's (w, C) and the extended one (plus the legs' weight, 2 parameters,"
        f" and six load-cell offsets) — identified from the same n = {sc['calibration']['n_poses']} calibration"
        f" ({sc['calibration']['samples_per_pose']} samples per pose) and compensating the same measurements:"
        f" the precision map's sweeps ({ranges}; {sc['samples']} samples per pose, unloaded, so F_c = 0),"
        f" {h['poses']} random held-out poses ({h['samples']} samples, another noise seed) and the known loads"
        f" {', '.join(h['loads']) or 'none'} at {h['load_poses']} of them ({h['load_samples']} samples each)."
        f" The issue's targets: extended / paper at most {t['force_ratio']:g} on the worst pose's force error"
        f" and {t['torque_ratio']:g} on its torque error."
    )


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The experiment's section: worst poses and ratios, what limits them, held-out errors, figures."""
    s = summary
    lez = _load_effect_z(s)
    text = [
        _intro(s),
        "",
        "**Worst pose of the sweeps** (paper units; force error |F̄ − F_c| = A_FM unloaded; torque: largest"
        " component of M̄ − M_c)",
        "",
        md.table(_WORST_HEADER, _worst_rows(s)),
        "",
        "**What limits the ratio with the default noise** (pose mean: RMS |ΔF| of one pose's mean; calibration:"
        " its prediction_std over the workspace, paper / extended; exact model: worst pose over the sweeps an"
        " error-free model would show with this noise, median [90 %], Monte Carlo; last column: samples factor"
        " an exact model needs for the force / torque targets)",
        "",
        md.table(_NOISE_HEADER, _noise_rows(s)),
        "",
        *_explanation(s),
        "",
        "**Held out** (poses and loads not used for identification; z: |F̄ − F_c| in combined standard errors"
        " of the pose mean and the calibration's prediction_std)",
        "",
        md.table(_HELD_OUT_HEADER, _held_out_rows(s)),
        "",
        "The expected wrench of a load is its weight at its barycenter, [F; C_load × F] at o1 in P, at the"
        " estimated pose. Without any gravity model (loaded minus unloaded raw G f at the same pose, different"
        " seeds), every load pose's six components lie within"
        f" {'n/a' if lez is None else md.fixed(lez, 1)} standard errors of it: the station and the expected"
        " wrench agree, and what the table shows is the models.",
        "",
        *[f + "\n" for f in _figures(s, figure_dir)],
    ]
    return "\n".join(text).rstrip() + "\n"


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview (paper units)."""
    rows = []
    t = summary["targets"]
    for e in summary["cases"]:
        w = e["worst"]["noisy"]
        nf = e["worst"].get("noise_free")
        tail = "" if nf is None else f"; noise-free {nf['force_ratio']:.3g}"
        rows.append(
            [
                f"worst |F̄ − F_c| paper's / extended model ({e['label']})",
                f"target ratio ≤ {t['force_ratio']:g}",
                f"{md.fixed(w['paper']['force'], 2)} / {md.fixed(w['extended']['force'], 2)} N, ratio"
                f" {w['force_ratio']:.3g}{tail}",
            ]
        )
        tail = "" if nf is None else f"; noise-free {nf['torque_ratio']:.3g}"
        rows.append(
            [
                f"worst torque error paper's / extended model ({e['label']})",
                f"target ratio ≤ {t['torque_ratio']:g}",
                f"{md.fixed(w['paper']['torque'] * 1e3, 0)} / {md.fixed(w['extended']['torque'] * 1e3, 0)} N·mm,"
                f" ratio {w['torque_ratio']:.3g}{tail}",
            ]
        )
        if "held_out" in e:
            z = summary["headline"]["cases"][e["key"]].get("held_out_max_z_extended")
            rows.append(
                [
                    f"held-out poses and loads, extended model ({e['label']})",
                    "not in the paper",
                    f"max {md.fixed(z, 1)} standard errors from the expected wrench",
                ]
            )
    return rows
