"""``spft experiment known-load``: the paper's 4.1 experiment on the simulated station.

Calibrate the unloaded station (n = 18 poses), measure the unloaded
platform at the load pose too (the model's own error there), hang the
15 kg load (the ``known_load_15kg`` payload at the through-hole, a second
station with it welded to P: the same as-built machine, new noise), take
two sets of measurements, compensate them, and compare with the expected
wrench: the first set gives Tables 2 and 3, the second is checked against
the first set's bounds, as in the paper.
"""

import dataclasses
import math
import time

import numpy as np

from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import save_calibration, weight_wrench
from spft_drake.core.precision import precision
from spft_drake.experiments import markdown as md
from spft_drake.experiments import paper, plots
from spft_drake.experiments.measure import estimate_samples, identify, measure_poses, pose_means
from spft_drake.experiments.outputs import (
    OutputFolder,
    identification_summary,
    station_parameters,
)
from spft_drake.experiments.scenario import KnownLoadScenario
from spft_drake.experiments.statics import leg_weight_error
from spft_drake.multibody.model_data import load_multibody_data
from spft_drake.stations.stewart_station import nominal_geometry

EXPERIMENT = "known-load"
#: Share of Gaussian scatter outside mean + 3 sigma of a Rayleigh-distributed angle (isotropic lateral
#: noise): exp(-t^2 / 2) at t = sqrt(pi / 2) + 3 sqrt((4 - pi) / 2).
GAUSSIAN_OUTSIDE_DIRECTION = math.exp(-0.5 * (math.sqrt(math.pi / 2) + 3 * math.sqrt((4 - math.pi) / 2)) ** 2)
#: Share inside all five scopes (force magnitude, direction, three torques), taken as independent.
GAUSSIAN_INSIDE_ALL = (math.erf(3 / math.sqrt(2)) ** 4) * (1 - GAUSSIAN_OUTSIDE_DIRECTION)
_TABLE2 = ("A_FD", "A_FM", "A_MX", "A_MY", "A_MZ")
_TABLE3 = ("R_FD_mean", "S_FD", "S_FM", "S_MX", "S_MY", "S_MZ")


def expected_wrench(mass: float, point, q, gravity: float) -> np.ndarray:
    """The wrench at o1 in P of a mass hung at ``point`` (in P) at pose q: [F; point x F]."""
    return weight_wrench(mass * gravity, np.asarray(point, dtype=float), q)


def _angles(F, direction) -> np.ndarray:
    """Angle (rad) between each row of F and one direction."""
    cross = np.linalg.norm(np.cross(F, direction), axis=1)
    return np.arctan2(cross, F @ direction)


def within_bounds(reference, measurements) -> dict:
    """Which ``measurements`` fall inside the scopes of the ``reference`` set's Tables 2 and 3.

    Scopes: |F_j| within |F̄| ± 3 S_FM; the angle of F_j from the reference
    mean direction within R_FD = mean(theta) + 3 S_FD; each torque within
    M̄ ± 3 S_M.
    """
    ref = precision(reference, np.zeros(6))
    F_bar = np.asarray(ref.mean_wrench[:3])
    M_bar = np.asarray(ref.mean_wrench[3:])
    F, M = measurements[:, :3], measurements[:, 3:]
    mag = np.abs(np.linalg.norm(F, axis=1) - np.linalg.norm(F_bar)) <= 3 * ref.S_FM
    direction = _angles(F, F_bar) <= ref.R_FD
    S_M = np.array([ref.S_MX, ref.S_MY, ref.S_MZ])
    torques = np.abs(M - M_bar) <= 3 * S_M
    every = mag & direction & np.all(torques, axis=1)
    n = measurements.shape[0]
    return {
        "n": n,
        "force_magnitude": int(mag.sum()),
        "force_direction": int(direction.sum()),
        "torque_x": int(torques[:, 0].sum()),
        "torque_y": int(torques[:, 1].sum()),
        "torque_z": int(torques[:, 2].sum()),
        "all_scopes": int(every.sum()),
        "fraction_all_scopes": float(every.sum() / n),
    }


def run_known_load(scenario: KnownLoadScenario, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run the experiment; write the output folder when ``output_dir`` is given.

    Args:
        scenario: What to run (``load_experiment_scenario(KnownLoadScenario, ...)``).
        output_dir: Folder to write (replaced whole at the end); None writes nothing.
        source: Where the scenario came from (recorded in the summary).
        progress: Called with lines of text (None: silent).

    Returns:
        The summary (also written as ``summary.json``).
    """
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    station = scenario.station
    geometry = nominal_geometry(station)
    g = geometry.gravity
    q = geometry.home_pose + np.asarray(scenario.pose_offset, dtype=float)
    n_cal, spp, N = scenario.calibration.n_poses, scenario.calibration.samples_per_pose, scenario.samples
    payload = load_multibody_data().payloads[scenario.load]
    cal_poses = calibration_poses(geometry, n_cal)

    say(
        f"spft experiment known-load: calibration ({n_cal} poses x {spp} samples, unloaded, g = {g:g}),"
        f" then {scenario.load} ({payload.mass:g} kg) at the pose, 2 x {N} measurements"
    )
    unloaded, cal_means, identification = _calibrate(scenario, geometry, cal_poses, q, say)
    loaded = measure_poses(
        _with_payload(station, scenario.load),
        q[None, :],
        2 * N,
        motion=scenario.motion,
        noise_seed=station.sensors.seed + 1,
        progress=say,
        label="known load",
    )
    poses, raw = estimate_samples(geometry, loaded.lengths[0], loaded.forces[0])
    compensated = identification.model.compensate(poses, raw)
    expected = expected_wrench(payload.mass, payload.barycenter, q, g)
    raw_u, model_error = _unloaded_at_pose(scenario, geometry, identification.model, unloaded, cal_poses, q)
    sets = _sets(compensated[:N], compensated[N:], expected)
    wall = time.perf_counter() - wall0

    summary = {
        "experiment": EXPERIMENT,
        "title": "Known load (paper section 4.1, Tables 2 and 3, Fig. 8)",
        "units": "SI (m, rad, N, N*m); paper units only in the Markdown",
        "scenario": _scenario_section(scenario, source, unloaded, loaded),
        "station": station_parameters(station, hung=(scenario.load,)),
        "calibration": identification_summary(identification, station),
        "load": {
            "name": scenario.load,
            "mass": payload.mass,
            "point": list(payload.barycenter),
            "weight": payload.mass * g,
        },
        "pose": q,
        "expected_wrench": expected,
        **sets,
        "load_effect": _load_effect(raw, raw_u, expected),
        "model_error_at_pose": model_error,
        "headline": _headline(sets),
        "timing": {
            "wall_time_s": wall,
            "simulated_time_s": unloaded.simulated_time + loaded.simulated_time,
            "simulation_wall_time_s": unloaded.wall_time + loaded.wall_time,
        },
    }
    h, checks = summary["headline"], sets["second_set_within_first_set_scopes"]
    say(
        f"  A_FM = {h['A_FM']:.3f} N (paper {h['A_FM_paper']} N), S_FM = {h['S_FM']:.3f} N"
        f" (paper {h['S_FM_paper']} N); set 2 within set 1's scopes: {checks['all_scopes']}/{checks['n']}"
    )
    if output_dir is not None:
        cal_times = unloaded.subset(range(n_cal)).times
        _write(output_dir, summary, cal_poses, cal_means, cal_times, identification, loaded, poses, compensated, N)
    return summary


def _calibrate(scenario: KnownLoadScenario, geometry, cal_poses, q, say):
    """Measure the unloaded station at the calibration poses and the load pose; identify from the former."""
    station, n_cal = scenario.station, scenario.calibration.n_poses
    unloaded = measure_poses(
        station,
        np.vstack([cal_poses, q]),
        [scenario.calibration.samples_per_pose] * n_cal + [scenario.samples],
        motion=scenario.motion,
        noise_seed=station.sensors.seed,
        progress=say,
        label="calibration",
    )
    cal_means = pose_means(geometry, unloaded.subset(range(n_cal)))
    identification = identify(geometry, cal_means)
    model = identification.model
    say(f"  identified w = {model.weight:.2f} N, C = {np.round(model.barycenter * 1e3, 3).tolist()} mm")
    return unloaded, cal_means, identification


def _unloaded_at_pose(scenario: KnownLoadScenario, geometry, model, unloaded, cal_poses, q) -> tuple[np.ndarray, dict]:
    """The unloaded platform at the load pose: its raw G f samples and the model's error there."""
    n_cal = scenario.calibration.n_poses
    poses_u, raw_u = estimate_samples(geometry, unloaded.lengths[n_cal], unloaded.forces[n_cal])
    residual = model.compensate(poses_u, raw_u)
    return raw_u, {
        "measured_unloaded": residual.mean(axis=0),
        "measured_unloaded_standard_error": residual.std(axis=0, ddof=1) / math.sqrt(scenario.samples),
        "legs_weight_statics": leg_weight_error(scenario.station, cal_poses, q[None, :])[0],
    }


def _load_effect(raw, raw_u, expected) -> dict:
    """Mean raw G f loaded minus unloaded at the same pose, against the expected wrench: needs no gravity model."""
    effect = raw.mean(axis=0) - raw_u.mean(axis=0)
    effect_se = np.sqrt(raw.var(axis=0, ddof=1) / raw.shape[0] + raw_u.var(axis=0, ddof=1) / raw_u.shape[0])
    return {
        "what": "mean raw G f loaded minus unloaded at the same pose: needs no gravity model",
        "measured": effect,
        "standard_error": effect_se,
        "z": (effect - expected) / effect_se,
    }


def _sets(set1, set2, expected) -> dict:
    """The first set's mean, Tables 2 and 3 and precision, the second's precision and how much of it is in scope."""
    rep1, rep2 = precision(set1, expected), precision(set2, expected)
    mean1 = set1.mean(axis=0)
    return {
        "mean_wrench_set1": mean1,
        "standard_error_set1": set1.std(axis=0, ddof=1) / math.sqrt(set1.shape[0]),
        "mean_error_set1": mean1 - expected,
        "table2": {"paper": paper.KNOWN_LOAD["table2"], "simulation": {k: getattr(rep1, k) for k in _TABLE2}},
        "table3": {"paper": paper.KNOWN_LOAD["table3"], "simulation": {k: getattr(rep1, k) for k in _TABLE3}},
        "precision_set1": rep1.to_dict(),
        "precision_set2": rep2.to_dict(),
        "second_set_within_first_set_scopes": within_bounds(set1, set2),
    }


def _headline(sets: dict) -> dict:
    """A_FM and S_FM beside the paper's, and the share of the second set within the first set's scopes."""
    return {
        "A_FM": sets["table2"]["simulation"]["A_FM"],
        "A_FM_paper": paper.KNOWN_LOAD["table2"]["A_FM"],
        "S_FM": sets["table3"]["simulation"]["S_FM"],
        "S_FM_paper": paper.KNOWN_LOAD["table3"]["S_FM"],
        "second_set_fraction_within_scopes": sets["second_set_within_first_set_scopes"]["fraction_all_scopes"],
    }


def _scenario_section(scenario: KnownLoadScenario, source: str, unloaded, loaded) -> dict:
    """The summary's record of what ran."""
    cal = scenario.calibration
    return {
        "source": source,
        "load": scenario.load,
        "pose_offset": list(scenario.pose_offset),
        "samples_per_set": scenario.samples,
        "calibration": {"n_poses": cal.n_poses, "samples_per_pose": cal.samples_per_pose},
        "motion": dataclasses.asdict(scenario.motion),
        "noise_seeds": {"calibration": unloaded.noise_seed, "loaded": loaded.noise_seed},
    }


def _with_payload(station, name: str):
    return dataclasses.replace(station, payloads=list(station.payloads) + [name])


def _write(
    output_dir, summary, cal_poses, cal_means, cal_means_times, identification, loaded, poses, compensated, N
) -> None:
    with OutputFolder(output_dir) as out:
        save_calibration(out.path("calibration.yaml"), identification)
        out.files["calibration.yaml"] = out.final / "calibration.yaml"
        # Both files are limb logs for the offline CLI (t, l1..l6, f1..f6): ``spft calibrate calibration.csv``
        # groups by its ``pose`` column (one row of means per pose) and repeats the identification;
        # ``spft estimate samples.csv`` the compensation. What the experiment computed itself is in the
        # ``experiment_*`` columns, named apart from the columns ``spft estimate`` writes.
        pose_names = ["x", "y", "z", "alpha", "beta", "gamma"]
        wrench_names = ["Fx", "Fy", "Fz", "Mx", "My", "Mz"]
        ours = [f"experiment_{a}" for a in pose_names + wrench_names]
        times = [float(np.mean(ts)) for ts in cal_means_times]
        out.write_csv(
            "calibration.csv",
            ["pose", "t"]
            + [f"cmd_{a}" for a in pose_names]
            + [f"l{i}" for i in range(1, 7)]
            + [f"f{i}" for i in range(1, 7)]
            + ours,
            [
                [
                    j,
                    times[j],
                    *cal_poses[j],
                    *cal_means.lengths[j],
                    *cal_means.forces[j],
                    *cal_means.poses[j],
                    *cal_means.wrenches[j],
                ]
                for j in range(cal_poses.shape[0])
            ],
        )
        lengths, forces, t = loaded.lengths[0], loaded.forces[0], loaded.times[0]
        out.write_csv(
            "samples.csv",
            ["set", "k", "t"] + [f"l{i}" for i in range(1, 7)] + [f"f{i}" for i in range(1, 7)] + ours,
            [
                [1 if k < N else 2, k % N + 1, t[k], *lengths[k], *forces[k], *poses[k], *compensated[k]]
                for k in range(lengths.shape[0])
            ],
        )
        fig = plots.known_load_figure(
            compensated[:N],
            compensated[N:],
            np.asarray(summary["expected_wrench"]),
            np.asarray(summary["mean_wrench_set1"]),
            compensated[:N].std(axis=0, ddof=1),
        )
        out.save_figure("known_load.png", fig)
        out.write_summary(summary, markdown)


# --------------------------------------------------------------------------- Markdown


def _r_fd(t3: dict) -> str:
    """Table 3's force-direction scope, mean + 3 sigma (rad)."""
    return f"{md.fixed(t3['R_FD_mean'], 3)} + 3 × {md.fixed(t3['S_FD'], 3)}"


def _pm3(std: float, digits: int) -> str:
    """A ±3 sigma scope."""
    return f"± 3 × {md.fixed(std, digits)}"


def _table_rows(t2p: dict, t2s: dict, t3p: dict, t3s: dict) -> tuple[list, list]:
    """Rows [item, paper, simulation] of Tables 2 and 3 (paper units)."""
    mm = 1e3
    rows2 = [
        ["A_FD (rad)", md.num(t2p["A_FD"], 3), md.num(t2s["A_FD"], 3)],
        ["A_FM (N)", md.fixed(t2p["A_FM"], 3), md.fixed(t2s["A_FM"], 3)],
    ] + [[f"{k} (N·mm)", md.fixed(t2p[k] * mm, 3), md.fixed(t2s[k] * mm, 1)] for k in ("A_MX", "A_MY", "A_MZ")]
    rows3 = [
        ["R_FD (rad)", _r_fd(t3p), _r_fd(t3s)],
        ["R_FM (N)", _pm3(t3p["S_FM"], 3), _pm3(t3s["S_FM"], 3)],
    ] + [[f"R_{k[2:]} (N·mm)", _pm3(t3p[k] * mm, 1), _pm3(t3s[k] * mm, 1)] for k in ("S_MX", "S_MY", "S_MZ")]
    return rows2, rows3


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The experiment's section: Tables 2 and 3 beside the paper's, the checks, the figure, why they differ."""
    s = summary
    rows2, rows3 = _table_rows(
        s["table2"]["paper"], s["table2"]["simulation"], s["table3"]["paper"], s["table3"]["simulation"]
    )
    N = s["scenario"]["samples_per_set"]
    exp = np.asarray(s["expected_wrench"])
    chk = s["second_set_within_first_set_scopes"]
    effect = s["load_effect"]
    z = np.abs(np.asarray(effect["z"]))
    text = [
        f"{s['load']['mass']:g} kg hung at [{', '.join(f'{v * 1e3:g}' for v in s['load']['point'])}] mm in P"
        f" at pose zero, g = {s['station']['gravity']:g} m/s² (as in the paper), after the"
        f" n = {s['scenario']['calibration']['n_poses']} calibration"
        f" ({s['scenario']['calibration']['samples_per_pose']} samples per pose) of the unloaded"
        f" station. Expected wrench [{', '.join(md.fixed(v, 1) for v in exp[:3])} N,"
        f" {', '.join(md.fixed(v * 1e3, 1) for v in exp[3:])} N·mm] (the paper: [0, 0, -150 N, 26278.8,"
        f" 45431.1, 0 N·mm]). {N} measurements give the tables; {N} more are checked against them.",
        "",
        "**Table 2, accuracy** (paper units)",
        "",
        md.table(["item", "paper", "simulation"], rows2),
        "",
        "**Table 3, repeatability** (paper units)",
        "",
        md.table(["item", "paper", "simulation"], rows3),
        "",
        f"**Second set within the first set's scopes:** {chk['all_scopes']} of {chk['n']} inside all of them"
        f" (force magnitude {chk['force_magnitude']}, direction {chk['force_direction']}, torques"
        f" {chk['torque_x']}/{chk['torque_y']}/{chk['torque_z']}). The paper: all 1000. Gaussian noise alone"
        f" leaves about {100 * (1 - GAUSSIAN_INSIDE_ALL):.1f} % outside at least one of the five scopes"
        f" (0.27 % each for ±3σ, {100 * GAUSSIAN_OUTSIDE_DIRECTION:.2f} % for the direction's mean + 3σ,"
        f" taken as independent): about {round(chk['n'] * GAUSSIAN_INSIDE_ALL)} of {chk['n']} inside.",
        "",
        f"**Load effect without any gravity model** (loaded minus unloaded mean G f at the same pose):"
        f" F_z {md.fixed(effect['measured'][2], 2)} N for {md.fixed(exp[2], 2)} N expected; every component"
        f" within {md.fixed(float(z.max()), 1)} standard errors of the expected wrench.",
        "",
        "**Why the numbers are what they are.**",
        "",
        *_why(s),
        "",
        md.figure(md.join_path(figure_dir, "known_load.png"), "Fig. 8 style: the six compensated components"),
    ]
    return "\n".join(text)


def _why(s: dict) -> list[str]:
    """The bullets explaining each table's numbers: noise, direction, accuracy, model error, as-built errors."""
    t2p = s["table2"]["paper"]
    t3p, t3s = s["table3"]["paper"], s["table3"]["simulation"]
    mm = 1e3
    N = s["scenario"]["samples_per_set"]
    cal = s["calibration"]
    exp = np.asarray(s["expected_wrench"])
    se = np.asarray(s["standard_error_set1"])
    err = np.asarray(s["mean_error_set1"])
    legs = np.asarray(s["model_error_at_pose"]["legs_weight_statics"])
    resid = np.asarray(s["model_error_at_pose"]["measured_unloaded"])
    sensors = s["station"]["sensors"]
    # The lateral force scatter the paper's R_FD implies: for a 2D Gaussian of std s about |F|, the
    # angle's mean is sqrt(pi/2) s / |F|.
    F_mag = float(np.linalg.norm(exp[:3]))
    lateral_paper = t3p["R_FD_mean"] * F_mag / math.sqrt(math.pi / 2)
    lateral_sim = t3s["R_FD_mean"] * F_mag / math.sqrt(math.pi / 2)
    weight = s["load"]["weight"]
    as_built = s["station"]["as_built"]
    return [
        f"- *Repeatability (Table 3) matches the paper by construction:* the load-cell noise"
        f" ({md.fixed(sensors['load_cell_noise_std'], 3)} N per cell plus"
        f" {md.fixed(sensors['load_cell_common_noise_std'], 3)} N common-mode,"
        " `spft_drake/stations/noise_budget.py`) was derived from this experiment's S_FM and S_M of the paper."
        f" With one independent and one common level M_z cannot match too:"
        f" {md.fixed(t3s['S_MZ'] * mm, 0)} N·mm against the paper's {md.fixed(t3p['S_MZ'] * mm, 0)}.",
        f"- *Force direction (R_FD) does not match:* the paper's mean angle {md.fixed(t3p['R_FD_mean'], 3)} rad"
        f" on a {F_mag:g} N force implies a lateral force scatter of about {md.fixed(lateral_paper, 1)} N per"
        f" axis; the simulated load cells give {md.fixed(lateral_sim, 1)} N (the noise was fitted to the"
        " magnitude and torques only). The real machine's lateral noise is larger than its torque noise"
        " allows in this noise model: another noise source (e.g. encoder or pose jitter, or correlated"
        " cell noise) that this simulation does not have.",
        f"- *Accuracy (Table 2) is at the noise floor, in the paper and here:* with {N} samples the mean is"
        f" known to ±{md.fixed(se[2], 2)} N (F_z) and ±{md.fixed(se[3] * mm, 0)} N·mm (M_x) (one standard"
        f" error), and the calibration adds ±{md.fixed(cal['identification']['standard_errors']['weight'], 2)}"
        f" N on the weight. The paper's A_FM {t2p['A_FM']} N and A_M of about -94 N·mm are of that size too."
        f" Here the mean force error is [{', '.join(md.fixed(v, 2) for v in err[:3])}] N.",
        f"- *Model error at this pose:* the unloaded platform, compensated, reads"
        f" [{', '.join(md.fixed(v, 2) for v in resid[:3])}] N and"
        f" [{', '.join(md.fixed(v * mm, 0) for v in resid[3:])}] N·mm here. The legs' weight, which the"
        f" paper's model lacks, accounts for [{', '.join(md.fixed(v, 2) for v in legs[:3])}] N and"
        f" [{', '.join(md.fixed(v * mm, 0) for v in legs[3:])}] N·mm of it (statics, noise-free); the rest"
        " is calibration noise. The identified weight"
        f" {md.fixed(cal['weight'], 2)} N exceeds the platform's {md.fixed(cal['true_weight'], 2)} N by the"
        " share of the legs' weight the platform carries.",
        f"- As-built errors (standard deviations): joint centres {as_built['joint_centre_std'] * 1e3:g} mm,"
        f" load-cell offsets {as_built['load_cell_offset_std']:g} N, gains {as_built['load_cell_gain_std']:g}"
        + (
            f"; with none, nothing else biases the {weight:g} N load."
            if not any(as_built[k] for k in ("joint_centre_std", "load_cell_offset_std", "load_cell_gain_std"))
            else f"; they bias the {weight:g} N load too."
        ),
    ]


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview (paper units)."""
    t2p, t2s = summary["table2"]["paper"], summary["table2"]["simulation"]
    t3p, t3s = summary["table3"]["paper"], summary["table3"]["simulation"]
    chk = summary["second_set_within_first_set_scopes"]
    return [
        ["A_FM (N)", md.fixed(t2p["A_FM"], 3), md.fixed(t2s["A_FM"], 3)],
        [
            "A_MX / A_MY / A_MZ (N·mm)",
            " / ".join(md.fixed(t2p[k] * 1e3, 3) for k in ("A_MX", "A_MY", "A_MZ")),
            " / ".join(md.fixed(t2s[k] * 1e3, 1) for k in ("A_MX", "A_MY", "A_MZ")),
        ],
        ["R_FM (N)", _pm3(t3p["S_FM"], 3), _pm3(t3s["S_FM"], 3)],
        ["R_FD (rad)", _r_fd(t3p), _r_fd(t3s)],
        ["second set within the first's scopes", "all 1000", f"{chk['all_scopes']} of {chk['n']}"],
    ]
