"""``spft experiment precision-map``: the paper's 4.2 precision study on the simulated station.

After the n = 18 calibration of the unloaded station, each pose parameter
is swept alone (x, y, z over ±40 mm in 10 mm steps, the angles over ±5° in
1° steps; with fixtures ±30 mm and ±3°), ``samples`` measurements at each
pose, compensated with the identified gravity model (``--gravity-model``:
the paper's, or another kind ``core.gravity`` offers). Per pose: the force
error F̄ - F_c (F_c = 0 unloaded, the load's weight with a load), A_FM,
torque accuracy A_M and the repeatability figures; the worst pose named.

The per-pose error vectors, the seeds and the gravity model kind go into
``summary.json``, so two output folders (say, paper vs extended model, same
seeds) can be compared pose by pose.
"""

import dataclasses
import functools
import math
import time

import numpy as np

from spft_drake.core.calibration_poses import calibration_poses
from spft_drake.core.gravity import save_calibration, weight_wrench
from spft_drake.core.precision import precision
from spft_drake.errors import SpftInputError
from spft_drake.experiments import markdown as md
from spft_drake.experiments import paper, plots
from spft_drake.experiments.measure import PoseSamples, estimate_samples, identify, measure_poses, pose_means
from spft_drake.experiments.outputs import (
    OutputFolder,
    identification_summary,
    station_parameters,
)
from spft_drake.experiments.scenario import POSE_AXES, PrecisionMapScenario
from spft_drake.experiments.statics import leg_weight_error
from spft_drake.multibody.model_data import load_multibody_data
from spft_drake.stations.stewart_station import nominal_geometry

EXPERIMENT = "precision-map"


def sweep_poses(geometry, scenario: PrecisionMapScenario) -> list[tuple[str, float, np.ndarray]]:
    """(axis, value, absolute pose) of every pose of the sweeps, in the order they are visited."""
    out = []
    for axis in scenario.axes:
        k_axis = POSE_AXES.index(axis)
        if k_axis < 3:
            r, step = scenario.translation_range, scenario.translation_step
        else:
            r, step = math.radians(scenario.rotation_range_deg), math.radians(scenario.rotation_step_deg)
        k = int(math.floor(r / step + 1e-9))
        for value in step * np.arange(-k, k + 1):
            q = geometry.home_pose.copy()
            q[k_axis] += value
            out.append((axis, float(value), q))
    return out


def pose_name(axis: str, value: float) -> str:
    """``x = -40 mm`` or ``alpha = -5 deg``."""
    if axis in ("x", "y", "z"):
        return f"{axis} = {value * 1e3:+.0f} mm"
    return f"{axis} = {math.degrees(value):+.0f} deg"


def configuration(scenario: PrecisionMapScenario) -> str:
    return "with fixtures" if scenario.station.fixtures else "without fixtures"


def run_precision_map(scenario: PrecisionMapScenario, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run the study; write the output folder when ``output_dir`` is given.

    Returns:
        The summary (also written as ``summary.json``).

    Raises:
        SpftInputError: the core has no gravity model of the scenario's kind.
    """
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    station = scenario.station
    geometry = nominal_geometry(station)
    kind = scenario.gravity_model
    n_cal, spp, N = scenario.calibration.n_poses, scenario.calibration.samples_per_pose, scenario.samples
    cal_poses = calibration_poses(geometry, n_cal)
    sweeps = sweep_poses(geometry, scenario)
    sweep_q = np.array([q for _, _, q in sweeps])
    payload = load_multibody_data().payloads[scenario.load] if scenario.load else None
    say(
        f"spft experiment precision-map ({configuration(scenario)}, {kind} gravity model): calibration"
        f" ({n_cal} poses x {spp} samples), then {len(sweeps)} sweep poses x {N} samples"
        + (f" with {scenario.load}" if payload else ", unloaded")
    )
    runs = _measure(scenario, cal_poses, sweep_q, loaded=payload is not None, say=say)
    cal_means = pose_means(geometry, runs.calibration)
    try:
        identification = identify(geometry, cal_means, model=kind)
    except ValueError as e:
        raise SpftInputError(" ".join(str(e).split()), field="gravity_model")
    model = identification.model
    say(f"  identified ({kind}) w = {model.weight:.2f} N, C = {np.round(model.barycenter * 1e3, 3).tolist()} mm")
    legs, legs_change = _legs_weight_errors(station, cal_poses, sweep_q, kind)
    rows, samples_rows = _pose_rows(geometry, sweeps, runs.sweeps, model, payload, legs)
    summary = _summary(
        scenario, source, rows, identification, runs.seeds, legs, wall0, runs.simulated_time, runs.wall_time
    )
    summary["headline"]["legs_weight_statics_change_from_fixtures"] = legs_change
    h = summary["headline"]
    say(
        f"  worst A_FM {h['worst_A_FM']:.2f} N at {h['worst_A_FM_pose']}; worst torque accuracy"
        f" {h['worst_torque_accuracy'] * 1e3:.0f} N·mm at {h['worst_torque_pose']}"
    )
    if output_dir is not None:
        _write(output_dir, summary, cal_poses, cal_means, identification, runs.sweeps, samples_rows, legs)
    return summary


@dataclasses.dataclass
class _Runs:
    """The calibration's and the sweeps' samples, their noise seeds and the simulation's times."""

    calibration: PoseSamples
    sweeps: PoseSamples
    seeds: dict
    simulated_time: float
    wall_time: float


def _measure(scenario: PrecisionMapScenario, cal_poses, sweep_q, *, loaded: bool, say) -> _Runs:
    """Unloaded: calibration and sweeps in one run; loaded: the sweeps in a second run with the load hung."""
    station, spp, N = scenario.station, scenario.calibration.samples_per_pose, scenario.samples
    n_cal, m = cal_poses.shape[0], sweep_q.shape[0]
    seed = station.sensors.seed
    measure = functools.partial(measure_poses, motion=scenario.motion, progress=say)
    if not loaded:
        both = np.vstack([cal_poses, sweep_q])
        run = measure(station, both, [spp] * n_cal + [N] * m, noise_seed=seed, label="calibration + sweeps")
        cal_run, sweep_run = run.subset(range(n_cal)), run.subset(range(n_cal, n_cal + m))
        return _Runs(cal_run, sweep_run, {"calibration": seed, "sweeps": seed}, run.simulated_time, run.wall_time)
    cal_run = measure(station, cal_poses, spp, noise_seed=seed, label="calibration")
    sweep_station = dataclasses.replace(station, payloads=list(station.payloads) + [scenario.load])
    sweep_run = measure(sweep_station, sweep_q, N, noise_seed=seed + 1, label="sweeps")
    return _Runs(
        cal_run,
        sweep_run,
        {"calibration": seed, "sweeps": seed + 1},
        cal_run.simulated_time + sweep_run.simulated_time,
        cal_run.wall_time + sweep_run.wall_time,
    )


def _legs_weight_errors(station, cal_poses, sweep_q, kind: str):
    """The statics' legs'-weight error per sweep pose (or None) and, with fixtures, the most they change its force."""
    try:
        legs = leg_weight_error(station, cal_poses, sweep_q, model=kind)
    except ValueError:
        return None, None
    if not station.fixtures:
        return legs, None
    bare = leg_weight_error(dataclasses.replace(station, fixtures=False), cal_poses, sweep_q, model=kind)
    return legs, float(np.max(np.linalg.norm(legs[:, :3] - bare[:, :3], axis=1)))


def _pose_rows(geometry, sweeps, sweep_run: PoseSamples, model, payload, legs) -> tuple[list[dict], list[tuple]]:
    """Each sweep pose's figures, and its per-sample poses and compensated wrenches."""
    rows, samples_rows = [], []
    for j, (axis, value, q) in enumerate(sweeps):
        poses, raw = estimate_samples(geometry, sweep_run.lengths[j], sweep_run.forces[j])
        comp = model.compensate(poses, raw)
        expected = (
            np.zeros(6) if payload is None else weight_wrench(payload.mass * geometry.gravity, payload.barycenter, q)
        )
        rep = precision(comp, expected)
        mean = comp.mean(axis=0)
        force_error = mean[:3] - expected[:3]
        rows.append(
            {
                "axis": axis,
                "value": value,
                "name": pose_name(axis, value),
                "pose_commanded": q,
                "pose_estimated": poses.mean(axis=0),
                "pose_true": sweep_run.true_poses[j],
                "expected_wrench": expected,
                "mean_wrench": mean,
                "force_error": force_error,
                "force_error_norm": float(np.linalg.norm(force_error)),
                "torque_error": mean[3:] - expected[3:],
                "A_FM": rep.A_FM,
                "A_FD": rep.A_FD,
                "S_FM": rep.S_FM,
                "S_M": [rep.S_MX, rep.S_MY, rep.S_MZ],
                "standard_error": comp.std(axis=0, ddof=1) / math.sqrt(comp.shape[0]),
                "legs_weight_statics_error": None if legs is None else legs[j],
            }
        )
        samples_rows.append((poses, comp))
    return rows, samples_rows


def _summary(scenario, source, rows, identification, seeds, legs, wall0, simulated, sim_wall) -> dict:
    kind = scenario.gravity_model
    key = "with_fixtures" if scenario.station.fixtures else "without_fixtures"
    ref = paper.PRECISION_MAP[key]
    a_fm = np.array([abs(r["A_FM"]) for r in rows])
    err = np.array([r["force_error_norm"] for r in rows])
    torque = np.array([np.max(np.abs(r["torque_error"])) for r in rows])
    worst = int(np.argmax(a_fm))
    worst_err = int(np.argmax(err))
    worst_t = int(np.argmax(torque))
    worst_t_comp = "XYZ"[int(np.argmax(np.abs(rows[worst_t]["torque_error"])))]
    E = np.array([r["force_error"] for r in rows])
    toward = int(np.sum((E[:, 0] < 0) & (E[:, 1] < 0)))
    # Translation sweeps: does the force error point along the displacement (away from home)?
    moved = [(POSE_AXES.index(r["axis"]), r["value"], r["force_error"]) for r in rows if r["axis"] in ("x", "y", "z")]
    moved = [(k, v, e) for k, v, e in moved if v != 0.0]
    outward = int(sum(1 for k, v, e in moved if e[k] * v > 0))
    paper_worst = ", ".join(f"{w[2]:g} N at {pose_name(w[0], w[1])}" for w in ref["worst"])
    return {
        "experiment": EXPERIMENT,
        "title": f"Precision across the workspace, {configuration(scenario)} (paper section 4.2,"
        f" Fig. {11 if scenario.station.fixtures else 9})",
        "units": "SI (m, rad, N, N*m); paper units only in the Markdown",
        "configuration": configuration(scenario),
        "gravity_model": kind,
        "scenario": {
            "source": source,
            "load": scenario.load,
            "samples": scenario.samples,
            "axes": list(scenario.axes),
            "translation_range": scenario.translation_range,
            "translation_step": scenario.translation_step,
            "rotation_range": math.radians(scenario.rotation_range_deg),
            "rotation_step": math.radians(scenario.rotation_step_deg),
            "calibration": dataclasses.asdict(scenario.calibration),
            "motion": dataclasses.asdict(scenario.motion),
            "noise_seeds": seeds,
        },
        "station": station_parameters(scenario.station, hung=(scenario.load,) if scenario.load else ()),
        "calibration": identification_summary(identification, scenario.station),
        "paper": ref,
        "per_pose": rows,
        "headline": {
            "configuration": configuration(scenario),
            "gravity_model": kind,
            "worst_A_FM": float(rows[worst]["A_FM"]),
            "worst_A_FM_pose": rows[worst]["name"],
            "worst_force_error": float(err[worst_err]),
            "worst_force_error_pose": rows[worst_err]["name"],
            "median_force_error": float(np.median(err)),
            "worst_torque_accuracy": float(torque[worst_t]),
            "worst_torque_pose": rows[worst_t]["name"],
            "worst_torque_component": f"M{worst_t_comp.lower()}",
            "paper_worst": paper_worst,
            "paper_typical_A_FM": list(ref["typical_A_FM"]),
            "poses_with_error_towards_minus_x_minus_y": toward,
            "poses": len(rows),
            "translated_poses": len(moved),
            "translated_poses_with_error_along_displacement": outward,
            "legs_weight_statics_worst": None if legs is None else float(np.max(np.linalg.norm(legs[:, :3], axis=1))),
        },
        "timing": {
            "wall_time_s": time.perf_counter() - wall0,
            "simulated_time_s": simulated,
            "simulation_wall_time_s": sim_wall,
        },
    }


#: The raw readings' columns: limb lengths, then limb forces.
_READINGS = [f"l{i}" for i in range(1, 7)] + [f"f{i}" for i in range(1, 7)]


def _write(output_dir, summary, cal_poses, cal_means, identification, sweep_run, samples_rows, legs) -> None:
    """The output folder: the calibration, the per-pose and per-sample tables, the figures, the summary."""
    comps = list(plots.COMPONENTS)
    rows = summary["per_pose"]
    with OutputFolder(output_dir) as out:
        save_calibration(out.path("calibration.yaml"), identification)
        out.files["calibration.yaml"] = out.final / "calibration.yaml"
        out.write_csv(
            "calibration.csv",
            ["pose", *(f"cmd_{a}" for a in POSE_AXES), *_READINGS, *POSE_AXES, *comps],
            [
                [
                    j,
                    *cal_poses[j],
                    *cal_means.lengths[j],
                    *cal_means.forces[j],
                    *cal_means.poses[j],
                    *cal_means.wrenches[j],
                ]
                for j in range(cal_poses.shape[0])
            ],
        )
        out.write_csv(
            "per_pose.csv",
            ["pose", "axis", "value", "A_FM", "force_error_norm", *(f"{c}_error" for c in comps)]
            + ["S_FM", "S_MX", "S_MY", "S_MZ", *(f"{c}_legs_weight_statics" for c in comps)],
            [_per_pose_csv_row(j, r) for j, r in enumerate(rows)],
        )
        out.write_csv(
            "samples.csv",
            ["pose", "axis", "value", "k", "t", *_READINGS, *POSE_AXES, *comps],
            [
                [
                    j,
                    r["axis"],
                    r["value"],
                    k + 1,
                    sweep_run.times[j][k],
                    *sweep_run.lengths[j][k],
                    *sweep_run.forces[j][k],
                    *samples_rows[j][0][k],
                    *samples_rows[j][1][k],
                ]
                for j, r in enumerate(rows)
                for k in range(sweep_run.lengths[j].shape[0])
            ],
        )
        _save_figures(out, summary, legs)
        out.write_summary(summary, markdown)


def _per_pose_csv_row(j: int, r: dict) -> list:
    """Row of ``per_pose.csv``: the pose's accuracy, errors, repeatability and the statics' prediction."""
    legs = r["legs_weight_statics_error"]
    return [
        j,
        r["axis"],
        r["value"],
        r["A_FM"],
        r["force_error_norm"],
        *r["force_error"],
        *r["torque_error"],
        r["S_FM"],
        *r["S_M"],
        *(legs if legs is not None else [""] * 6),
    ]


def _save_figures(out: OutputFolder, summary: dict, legs) -> None:
    """The Fig. 9/11 style maps (translations, rotations, where swept) and the force error per pose."""
    rows = summary["per_pose"]
    label = f"{summary['configuration']}, {summary['gravity_model']} gravity model"
    for kind, swept in (("translation", ("x", "y", "z")), ("rotation", ("alpha", "beta", "gamma"))):
        if any(r["axis"] in swept for r in rows):
            fig = plots.precision_map_figure(rows, kind=kind, title=f"Fig. 9/11 style, {kind}s ({label})")
            out.save_figure(f"precision_map_{kind}.png", fig)
    prediction = None if legs is None else np.linalg.norm(legs[:, :3], axis=1)
    fig = plots.force_accuracy_figure(
        rows, prediction, title=f"Force error per pose ({label})", paper_worst=summary["paper"]["worst"]
    )
    out.save_figure("force_accuracy.png", fig)


# --------------------------------------------------------------------------- Markdown


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The study's section: per-pose table, worst pose beside the paper's, figures, why they differ."""
    s = summary
    h, sc, ref = s["headline"], s["scenario"], s["paper"]
    ranges = (
        f"x, y, z over ±{sc['translation_range'] * 1e3:g} mm in {sc['translation_step'] * 1e3:g} mm steps and the"
        f" angles over ±{math.degrees(sc['rotation_range']):g}° in {math.degrees(sc['rotation_step']):g}° steps"
    )
    load = f"with {sc['load']} hung" if sc["load"] else "unloaded (expected wrench 0)"
    paper_typical = "–".join(f"{v:g}" for v in ref["typical_A_FM"])
    text = [
        f"{s['configuration'].capitalize()}: moving rigid system {s['station']['rigid_system']['weight']:.2f} N"
        f" (the paper: {ref['weight']} N). After the n = {sc['calibration']['n_poses']} calibration, {ranges}, one"
        f" parameter at a time, {sc['samples']} measurements per pose, {load}, compensated with the"
        f" **{s['gravity_model']}** gravity model (identified w = {s['calibration']['weight']:.2f} N).",
        "",
        _paper_table(h, ref, paper_typical),
        "",
        "**Per pose** (paper units; A_FM = |F̄| − |F_c|)",
        "",
        _per_pose_table(s["per_pose"]),
        "",
        "**Why the numbers differ from the paper's.**",
        "",
        _legs_weight_note(s, paper_typical),
        f"- Direction: {h['poses_with_error_towards_minus_x_minus_y']} of {h['poses']} force errors point towards"
        f" −x and −y (the paper: all). Off-centre in x, y or z, {h['translated_poses_with_error_along_displacement']}"
        f" of {h['translated_poses']} point along the displacement, away from the home pose: the legs' weight"
        " acts symmetrically in this layout. A one-sided bias like the paper's needs a one-sided error, such"
        " as the as-built joint-centre or load-cell errors below.",
        *_fixtures_note(s),
        _as_built_note(s["station"]["as_built"]),
        _torque_note(s),
        f"- Noise: {sc['samples']} measurements per pose leave about ±"
        f"{md.fixed(float(np.median([r['standard_error'][2] for r in s['per_pose']])), 2)} N on F_z of each mean"
        " (one standard error); the sensor noise was fitted to the paper's known-load scatter.",
        "",
        *[f + "\n" for f in _figures(s, figure_dir)],
    ]
    return "\n".join(text).rstrip() + "\n"


def _paper_table(h: dict, ref: dict, paper_typical: str) -> str:
    """Worst and typical accuracy, worst torque accuracy and the errors' direction, the paper's beside ours."""
    return md.table(
        ["", "paper", "simulation"],
        [
            ["worst A_FM", h["paper_worst"], f"{h['worst_A_FM']:.2f} N at {h['worst_A_FM_pose']}"],
            ["typical A_FM", f"{paper_typical} N", f"median |F̄ − F_c| {h['median_force_error']:.2f} N"],
            [
                "worst torque accuracy",
                ref["torque"],
                f"{h['worst_torque_accuracy'] * 1e3:.0f} N·mm ({h['worst_torque_component']}) at"
                f" {h['worst_torque_pose']}",
            ],
            [
                "direction of the force errors",
                ref["direction"],
                f"{h['poses_with_error_towards_minus_x_minus_y']} of {h['poses']} poses towards −x and −y",
            ],
        ],
    )


def _per_pose_table(per_pose: list[dict]) -> str:
    """Accuracy, force error, torque errors and the statics' prediction of each pose (paper units)."""
    header = [
        "pose",
        "A_FM (N)",
        "F̄ − F_c (N)",
        "A_MX (N·mm)",
        "A_MY (N·mm)",
        "A_MZ (N·mm)",
        "legs' weight, statics |ΔF| (N)",
    ]
    rows = []
    for r in per_pose:
        te = np.asarray(r["torque_error"]) * 1e3
        legs = r["legs_weight_statics_error"]
        rows.append(
            [
                r["name"],
                md.fixed(r["A_FM"], 2),
                "[" + ", ".join(md.fixed(v, 1) for v in r["force_error"]) + "]",
                md.fixed(te[0], 0),
                md.fixed(te[1], 0),
                md.fixed(te[2], 0),
                "n/a" if legs is None else md.fixed(float(np.linalg.norm(legs[:3])), 2),
            ]
        )
    return md.table(header, rows)


def _legs_weight_note(s: dict, paper_typical: str) -> str:
    """The legs' weight as the only systematic error, its statics against the simulated error and the noise."""
    h, ref, cal, station = s["headline"], s["paper"], s["calibration"], s["station"]
    legs_worst = h["legs_weight_statics_worst"]
    if s["gravity_model"] == "paper":
        legs_term = "which the paper's model has no term for"
    else:
        legs_term = (
            f"which the {s['gravity_model']} model has terms for: the statics give what a noise-free fit of it leaves"
        )
    as_built = station["as_built"]
    any_as_built = any(as_built[k] for k in ("joint_centre_std", "load_cell_offset_std", "load_cell_gain_std"))
    se_f = float(np.median([np.linalg.norm(r["standard_error"][:3]) for r in s["per_pose"]]))
    w_std = float(cal["identification"]["standard_errors"]["weight"])
    if legs_worst is None:
        agreement = "n/a"
    else:
        d = [np.asarray(r["force_error"]) - np.asarray(r["legs_weight_statics_error"])[:3] for r in s["per_pose"]]
        agreement = f"{float(np.sqrt(np.mean(np.sum(np.square(d), axis=1)))):.2f} N"
    return (
        f"- {'With the as-built errors off, the' if not any_as_built else 'Besides the as-built errors below, the'}"
        " simulated machine's only systematic error source is the legs' weight"
        f" ({station['legs']['total_mass']:g} kg of legs, {legs_term}): the"
        f" statics of the nominal machine predict at most"
        f" {'n/a' if legs_worst is None else f'{legs_worst:.1f}'} N of force error over these poses (last"
        f" column); the simulated error differs from that prediction by {agreement} (RMS over the poses),"
        f" against ±{se_f:.2f} N of noise on each mean and ±{w_std:.2f} N of calibration uncertainty on the"
        " weight. The paper's"
        f" {paper_typical} N, up to {max(w[2] for w in ref['worst']):g} N, are several times larger: the real"
        " machine has error sources this model does not (for example joint-centre and load-cell errors, joint"
        " friction, compliance of the structure)."
    )


def _fixtures_note(s: dict) -> list[str]:
    """With fixtures: why they leave the legs' weight error as it was (no line without)."""
    change = s["headline"].get("legs_weight_statics_change_from_fixtures")
    if not s["station"]["fixtures"] or change is None:
        return []
    return [
        "- Fixtures: the paper found its accuracy worse with them (up to 80 N) and puts it down to their"
        " weight. Here the legs' weight error at a pose is the same with or without fixtures (statics: they"
        f" change it by at most {change:.2f} N over these poses): the"
        " fit absorbs the fixtures' weight exactly, and nothing else in the model scales with it."
    ]


def _as_built_note(as_built: dict) -> str:
    """The as-built errors simulated, and how load-cell gain errors grow with the load."""
    return (
        f"- As-built errors: joint centres ±{as_built['joint_centre_std'] * 1e3:g} mm, load-cell offsets"
        f" ±{as_built['load_cell_offset_std']:g} N, gains ±{as_built['load_cell_gain_std']:g} (standard deviations;"
        " `station: {as_built: ...}` sets them). Load-cell gain errors grow with the load, which is one way"
        " the paper's accuracy with fixtures can be worse; the legs' weight does not grow with the load."
    )


def _torque_note(s: dict) -> str:
    """The largest torque error beside the legs' weight's prediction at that pose."""
    h = s["headline"]
    worst_row = next(r for r in s["per_pose"] if r["name"] == h["worst_torque_pose"])
    worst_legs_torque = None
    if worst_row["legs_weight_statics_error"] is not None:
        worst_legs_torque = float(np.max(np.abs(np.asarray(worst_row["legs_weight_statics_error"])[3:])))
    return (
        f"- Torque accuracy: the largest torque error is {h['worst_torque_accuracy'] * 1e3:.0f} N·mm"
        f" ({h['worst_torque_component']}) at {h['worst_torque_pose']}; the legs' weight predicts"
        f" {'n/a' if worst_legs_torque is None else f'{worst_legs_torque * 1e3:.0f}'} N·mm there (their lateral"
        f" forces act at the platform joints, {s['station']['platform_joint_radius']:.2f} m from o1)."
    )


def _figures(s: dict, figure_dir: str) -> list[str]:
    """The figures the folder holds: the maps swept, then the force error per pose."""
    figs = []
    for kind in ("translation", "rotation"):
        name = f"precision_map_{kind}.png"
        if name in s.get("outputs", []):
            figs.append(md.figure(md.join_path(figure_dir, name), f"Fig. 9/11 style, {kind}s"))
    figs.append(
        md.figure(md.join_path(figure_dir, "force_accuracy.png"), "Force error per pose with the statics prediction")
    )
    return figs


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview (paper units)."""
    h = summary["headline"]
    tag = f"{h['configuration']}, {h['gravity_model']} model"
    typical = "–".join(f"{v:g}" for v in h["paper_typical_A_FM"])
    return [
        [f"worst A_FM ({tag})", h["paper_worst"], f"{h['worst_A_FM']:.2f} N at {h['worst_A_FM_pose']}"],
        [f"typical A_FM ({tag})", f"{typical} N", f"median {h['median_force_error']:.2f} N"],
        [
            f"worst torque accuracy ({tag})",
            "not quoted",
            f"{h['worst_torque_accuracy'] * 1e3:.0f} N·mm ({h['worst_torque_component']}) at {h['worst_torque_pose']}",
        ],
    ]
