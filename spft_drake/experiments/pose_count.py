"""``spft experiment pose-count``: the paper's 2.3.2 study of the number of calibration poses.

A pool of uniformly random unloaded poses is simulated once (each averaged
over ``samples_per_pose`` samples, the paper's 200): ``calibration_pool``
poses to draw calibrations from and ``validation_poses`` (the paper's 50)
to check them on. For each n the study draws n poses from the calibration
pool ``draws`` times (Monte Carlo, as the paper), identifies the gravity
model from their means, compensates the validation poses and takes the
3-sigma fluctuation of each of the six components over them.

The fluctuation is about the expected value, zero (the paper: "the
fluctuations between the compensated F/T and [0, 0, 0, 0, 0, 0]"), so
sigma is the RMS of each component over the validation poses; the spread
about the mean is recorded too. A model identified from few poses errs by
a nearly constant offset (the weight, the barycenter's x and y) that the
spread about the mean would hide.
"""

import dataclasses
import math
import time

import numpy as np

from spft_drake.core.calibration_poses import tour_order
from spft_drake.core.gravity import identify_gravity
from spft_drake.experiments import markdown as md
from spft_drake.experiments import paper, plots
from spft_drake.experiments.measure import estimate_samples, measure_poses, pose_means
from spft_drake.experiments.outputs import OutputFolder, station_parameters
from spft_drake.experiments.scenario import PoseCountScenario
from spft_drake.experiments.statics import leg_weight_error
from spft_drake.stations.stewart_station import nominal_geometry

EXPERIMENT = "pose-count"
#: Quantiles of the draws drawn as the band.
BAND = (0.1, 0.9)


def needed_pose_count(ns, median, tolerance: float):
    """Smallest n from which the median fluctuation of every component stays within (1 + tolerance) of the last.

    None only when ``ns`` is empty (the last n is always within).
    """
    limit = (1.0 + tolerance) * median[-1]
    ok = np.all(median <= limit, axis=1)
    needed = None
    for i in range(len(ns) - 1, -1, -1):
        if not ok[i]:
            break
        needed = int(ns[i])
    return needed


def run_pose_count(scenario: PoseCountScenario, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run the study; write the output folder when ``output_dir`` is given.

    Returns:
        The summary (also written as ``summary.json``).
    """
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    geometry = nominal_geometry(scenario.station)
    P = scenario.calibration_pool
    pool, samples, means = _measure_pool(scenario, geometry, say)
    noise_floor, legs_floor = _floors(scenario, geometry, samples)
    ns, rms, spread, failures = _draws(scenario, geometry, means, say)
    q_lo, q_hi = BAND
    quant = {
        "median": np.nanmedian(rms, axis=1),
        "low": np.nanquantile(rms, q_lo, axis=1),
        "high": np.nanquantile(rms, q_hi, axis=1),
    }
    spread_median = np.nanmedian(spread, axis=1)
    needed = needed_pose_count(ns, quant["median"], scenario.plateau_tolerance)
    wall = time.perf_counter() - wall0
    per_n = [
        {
            "n": int(n),
            "median_3sigma": quant["median"][i],
            "low_3sigma": quant["low"][i],
            "high_3sigma": quant["high"][i],
            "median_3sigma_about_mean": spread_median[i],
            "failed_draws": int(failures[i]),
        }
        for i, n in enumerate(ns)
    ]
    summary = _summary(scenario, source, samples, per_n, noise_floor, legs_floor, ns, quant, needed, wall)
    say(
        f"  needed n = {needed} (paper 18); median 3 sigma at n = {ns[0]}:"
        f" {np.round(quant['median'][0], 2).tolist()}, at n = {ns[-1]}: {np.round(quant['median'][-1], 2).tolist()}"
    )
    if output_dir is not None:
        _write(output_dir, summary, pool, P, samples, means, ns, rms, quant, needed)
    return summary


def _measure_pool(scenario: PoseCountScenario, geometry, say):
    """The random pool, simulated once in tour order; its samples and means back in pool order."""
    station = scenario.station
    P, V, spp = scenario.calibration_pool, scenario.validation_poses, scenario.samples_per_pose
    pose_rng = np.random.default_rng([scenario.seed, 0])
    pool = geometry.sample_workspace(P + V, pose_rng, fraction=scenario.workspace_fraction)
    order = tour_order(geometry, pool, geometry.home_pose)
    say(
        f"spft experiment pose-count: {P} + {V} random unloaded poses x {spp} samples, then n ="
        f" {scenario.min_poses} ... {scenario.max_poses}, {scenario.draws} draws each"
    )
    samples = measure_poses(
        station, pool[order], spp, motion=scenario.motion, noise_seed=station.sensors.seed, progress=say, label="pool"
    )
    inverse = np.empty_like(order)
    inverse[order] = np.arange(order.size)
    samples = samples.subset(inverse)  # back in pool order: calibration poses first
    means = pose_means(geometry, samples)
    if not np.all(np.isfinite(means.wrenches)):
        raise RuntimeError("a pool pose has no FK solution for its mean lengths")
    return pool, samples, means


def _floors(scenario: PoseCountScenario, geometry, samples) -> tuple[np.ndarray, np.ndarray]:
    """3 sigma of what no n removes: the validation means' own noise, and the legs' weight (statics)."""
    P, V = scenario.calibration_pool, scenario.validation_poses
    # Noise floor: the scatter of each validation pose's mean over its samples (how well 200 samples average).
    mean_noise = []
    for j in range(P, P + V):
        _, raw = estimate_samples(geometry, samples.lengths[j], samples.forces[j])
        mean_noise.append(raw.std(axis=0, ddof=1) / math.sqrt(raw.shape[0]))
    noise_floor = 3.0 * np.sqrt(np.mean(np.square(mean_noise), axis=0))
    legs = leg_weight_error(scenario.station, samples.poses[:P], samples.poses[P:])
    return noise_floor, 3.0 * np.sqrt(np.mean(legs**2, axis=0))


def _draws(scenario: PoseCountScenario, geometry, means, say):
    """For each n, ``draws`` calibrations from n pool poses: 3 sigma about 0 and about the mean, failures."""
    P = scenario.calibration_pool
    draw_rng = np.random.default_rng([scenario.seed, 1])
    cal_q, cal_w = means.poses[:P], means.wrenches[:P]
    val_q, val_w = means.poses[P:], means.wrenches[P:]
    ns = np.arange(scenario.min_poses, scenario.max_poses + 1)
    rms = np.full((ns.size, scenario.draws, 6), np.nan)
    spread = np.full((ns.size, scenario.draws, 6), np.nan)
    failures = np.zeros(ns.size, dtype=int)
    t_draws = time.perf_counter()
    for i, n in enumerate(ns):
        for d in range(scenario.draws):
            pick = draw_rng.choice(P, size=int(n), replace=False)
            try:
                fit = identify_gravity(cal_q[pick], cal_w[pick], model="paper", geometry=geometry)
            except ValueError:
                failures[i] += 1
                continue
            residual = fit.model.compensate(val_q, val_w)
            rms[i, d] = 3.0 * np.sqrt(np.mean(residual**2, axis=0))
            spread[i, d] = 3.0 * residual.std(axis=0, ddof=1)
    say(f"  {ns.size * scenario.draws} identifications in {time.perf_counter() - t_draws:.1f} s")
    return ns, rms, spread, failures


def _summary(scenario: PoseCountScenario, source, samples, per_n, noise_floor, legs_floor, ns, quant, needed, wall):
    """The study's summary (``summary.json``)."""
    return {
        "experiment": EXPERIMENT,
        "title": "Number of calibration poses (paper section 2.3.2, Fig. 6)",
        "units": "SI (m, rad, N, N*m); paper units only in the Markdown",
        "scenario": {
            "source": source,
            "samples_per_pose": scenario.samples_per_pose,
            "calibration_pool": scenario.calibration_pool,
            "validation_poses": scenario.validation_poses,
            "min_poses": scenario.min_poses,
            "max_poses": scenario.max_poses,
            "draws": scenario.draws,
            "workspace_fraction": scenario.workspace_fraction,
            "plateau_tolerance": scenario.plateau_tolerance,
            "seed": scenario.seed,
            "noise_seed": samples.noise_seed,
            "motion": dataclasses.asdict(scenario.motion),
            "band_quantiles": list(BAND),
            "sigma": "RMS over the validation poses of each compensated component (about the expected 0)",
        },
        "station": station_parameters(scenario.station),
        "paper": paper.POSE_COUNT,
        "per_n": per_n,
        "floors": {
            "noise_3sigma": noise_floor,
            "legs_weight_3sigma": legs_floor,
            "combined_3sigma": np.sqrt(noise_floor**2 + legs_floor**2),
            "what": (
                "noise: 3 x RMS of each validation pose's mean over its samples; legs' weight: 3 x RMS of the"
                " error the legs' weight leaves after a noise-free fit to the whole calibration pool (statics)"
            ),
        },
        "headline": {
            "needed_n": needed,
            "paper_n": paper.POSE_COUNT["chosen_n"],
            "median_3sigma_at_min_n": quant["median"][0],
            "median_3sigma_at_max_n": quant["median"][-1],
            "median_3sigma_at_paper_n": (
                quant["median"][int(np.flatnonzero(ns == 18)[0])] if np.any(ns == 18) else None
            ),
        },
        "timing": {
            "wall_time_s": wall,
            "simulated_time_s": samples.simulated_time,
            "simulation_wall_time_s": samples.wall_time,
        },
    }


def _write(output_dir, summary, pool, P, samples, means, ns, rms, quant, needed) -> None:
    axes = ["x", "y", "z", "alpha", "beta", "gamma"]
    comps = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
    with OutputFolder(output_dir) as out:
        out.write_csv(
            "pool.csv",
            ["pose", "role"]
            + [f"cmd_{a}" for a in axes]
            + [f"l{i}" for i in range(1, 7)]
            + [f"f{i}" for i in range(1, 7)]
            + axes
            + comps,
            [
                [
                    j,
                    "calibration" if j < P else "validation",
                    *pool[j],
                    *means.lengths[j],
                    *means.forces[j],
                    *means.poses[j],
                    *means.wrenches[j],
                ]
                for j in range(pool.shape[0])
            ],
        )
        out.write_csv(
            "fluctuation.csv",
            ["n", "draw"] + [f"{c}_3sigma" for c in comps],
            [[int(n), d, *rms[i, d]] for i, n in enumerate(ns) for d in range(rms.shape[1])],
        )
        fig = plots.pose_count_figure(
            ns,
            quant,
            needed,
            paper.POSE_COUNT["chosen_n"],
            band_label=f"{int(BAND[0] * 100)}–{int(BAND[1] * 100)} % of draws",
        )
        out.save_figure("pose_count.png", fig)
        out.write_summary(summary, markdown)


# --------------------------------------------------------------------------- Markdown


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The study's section: fluctuation against n beside the paper's finding, the n needed, why."""
    s = summary
    sc = s["scenario"]
    scale = np.array([1, 1, 1, 1e3, 1e3, 1e3])
    header = ["n", "Fx (N)", "Fy (N)", "Fz (N)", "Mx (N·mm)", "My (N·mm)", "Mz (N·mm)"]
    show = {sc["min_poses"], sc["max_poses"], 4, 6, 9, 12, 18, 24}
    rows = []
    for r in s["per_n"]:
        if r["n"] in show:
            med = np.asarray(r["median_3sigma"]) * scale
            rows.append([r["n"]] + [md.fixed(v, 2) if k < 3 else md.fixed(v, 0) for k, v in enumerate(med)])
    floors = s["floors"]
    noise = np.asarray(floors["noise_3sigma"]) * scale
    legs = np.asarray(floors["legs_weight_3sigma"]) * scale
    rows.append(["noise floor"] + [md.fixed(v, 2) if k < 3 else md.fixed(v, 0) for k, v in enumerate(noise)])
    rows.append(["legs' weight"] + [md.fixed(v, 2) if k < 3 else md.fixed(v, 0) for k, v in enumerate(legs)])
    h = s["headline"]
    needed = "is not reached within the n studied" if h["needed_n"] is None else f"is n = {h['needed_n']}"
    first, last = np.asarray(h["median_3sigma_at_min_n"]), np.asarray(h["median_3sigma_at_max_n"])
    failed = sum(r["failed_draws"] for r in s["per_n"])
    box = (
        "the workspace box"
        if sc["workspace_fraction"] == 1
        else f"the centred {sc['workspace_fraction']:g} of the workspace box"
    )
    names = ["F_x", "F_y", "F_z", "M_x", "M_y", "M_z"]
    ratio = first / np.maximum(last, 1e-12)
    flat = [names[k] for k in range(6) if ratio[k] <= 1 + sc["plateau_tolerance"]]
    falling = [f"{names[k]} {ratio[k]:.2f}x" for k in range(6) if ratio[k] > 1 + sc["plateau_tolerance"]]
    legs_share = np.asarray(floors["legs_weight_3sigma"]) / np.maximum(np.asarray(floors["combined_3sigma"]), 1e-12)
    legs_dominated = [names[k] for k in range(6) if legs_share[k] > 0.9]
    text = [
        f"{sc['calibration_pool']} random unloaded poses (uniform over {box}) to draw calibrations from and"
        f" {sc['validation_poses']} more to validate on, each averaged over"
        f" {sc['samples_per_pose']} samples, simulated once. For each n = {sc['min_poses']} ... {sc['max_poses']},"
        f" {sc['draws']} draws of n poses: identify w and C, compensate the validation poses, take 3σ of each"
        " component over them (σ about the expected 0)."
        + (f" {failed} draws could not be identified and are left out." if failed else ""),
        "",
        f"**Median 3σ over the draws** (paper units; band of the figure: {int(BAND[0] * 100)}–{int(BAND[1] * 100)} %"
        " of the draws)",
        "",
        md.table(header, rows),
        "",
        f"**The n this platform needs** {needed} (the median fluctuation of every component within"
        f" {100 * sc['plateau_tolerance']:g} % of its value at n = {sc['max_poses']} from there on). The paper"
        f" chose n = {h['paper_n']}.",
        "",
        "**Against the paper.** The paper: " + s["paper"]["finding"] + "."
        f" Here, from n = {sc['min_poses']} to {sc['max_poses']}: "
        + (f"{', '.join(falling)} fall" if falling else "no component falls by more than the tolerance")
        + (f"; {', '.join(flat)} stay within {100 * sc['plateau_tolerance']:g} % at every n" if flat else "")
        + ".",
        "",
        "**Why.** With few poses the fitted barycenter and weight carry the noise of few averages, and that"
        " part of the error shrinks as n grows; what no n removes are two floors: the noise of each"
        " validation pose's own average (the \"noise floor\" row) and the legs' weight, which the paper's"
        ' model has no term for (the "legs\' weight" row: statics of the nominal machine after a noise-free'
        " fit to the whole pool)."
        + (
            f" The legs' weight sets {', '.join(legs_dominated)} at every n: random poses combine offsets in"
            " x, y, z and yaw, and the legs' weight error grows with each (see the precision map), so it"
            " exceeds the fit's own error by far."
            if legs_dominated
            else ""
        )
        + " The paper's steeper fall from n = 3 to 6 suggests its per-pose error was dominated by noise or"
        " calibration error rather than by a model error of this kind. The as-built machine is the nominal"
        " one here; joint-centre or load-cell errors (`as_built:` in the station scenario) would raise the"
        " second floor.",
        "",
        md.figure(
            md.join_path(figure_dir, "pose_count.png"), "Fig. 6 style: 3σ fluctuation of each component against n"
        ),
    ]
    return "\n".join(text)


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview (paper units)."""
    h = summary["headline"]
    first, last = np.asarray(h["median_3sigma_at_min_n"]), np.asarray(h["median_3sigma_at_max_n"])
    sc = summary["scenario"]
    return [
        [
            "calibration poses needed",
            f"n = {h['paper_n']} (chosen)",
            "not reached" if h["needed_n"] is None else f"n = {h['needed_n']}",
        ],
        [
            f"3σ M_x, M_y, n = {sc['min_poses']} → {sc['max_poses']} (N·mm)",
            "falls, sharply from n = 3 to 6",
            f"{first[3] * 1e3:.0f} → {last[3] * 1e3:.0f}, {first[4] * 1e3:.0f} → {last[4] * 1e3:.0f}",
        ],
        [
            f"3σ F_x, F_y, F_z, n = {sc['min_poses']} → {sc['max_poses']} (N)",
            "varies within a small range",
            ", ".join(f"{a:.1f} → {b:.1f}" for a, b in zip(first[:3], last[:3], strict=True)),
        ],
    ]
