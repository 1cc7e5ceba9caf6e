"""``spft experiment kinematics``: calibrate an as-built machine's kinematics on the simulated station.

What it does, as a factory calibration would:

1. design the measurement poses (``core.kinematic_calibration.design_poses``);
2. drive the simulated as-built station through them (``measure.measure_poses``)
   and stand a laser tracker beside it: the plant's true pose at the end of
   each pose's window plus the tracker's noise (``tracker``), with the mean
   encoder readings of the window; written as ``tracker_log.csv``;
3. identify the joint centres and encoder offsets and write
   ``platform_calibrated.yaml`` (what ``spft calibrate-kinematics`` writes
   from the same log);
4. check it on poses it was not identified from:
   - the model's FK error over the workspace, from exact readings of the
     as-built machine (its 64 corners and ``evaluation_poses`` uniform ones),
     with the nominal file and with the calibrated one;
   - on the station, with the fixtures and (by default) without load-cell
     noise, so that what differs is the geometry: a gravity calibration
     (``wrench.calibration_poses``) and ``wrench.held_out_poses`` unloaded
     poses, each averaged over ``wrench.samples_per_pose`` samples,
     estimated from the same raw samples once with each file (each
     identifies its own gravity model): the FK error against the true pose
     (now with the encoders' quantum) and the compensated wrench, whose
     truth is zero;
5. show that the standard errors are honest: a Monte Carlo over
   ``monte_carlo.machines`` further as-built machines (seeded draws of the
   same tolerances), each measured at the same poses with synthetic noise
   (no simulator: the station's readings match the model to 0.02 µm, see
   ``tests/test_kinematic_calibration_station.py``), comparing each
   parameter's error with its reported standard error.

The scenario's ``station`` must describe an as-built machine (``as_built``
joint-centre and encoder-offset errors); the estimator's file is
``station.platform`` (the drawing).
"""

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from spft_drake.core import kinematic_calibration as kc
from spft_drake.core.calibration_poses import calibration_poses, tour_order
from spft_drake.errors import SpftInputError
from spft_drake.experiments import markdown as md
from spft_drake.experiments.measure import PoseSamples, identify, measure_poses, pose_means
from spft_drake.experiments.outputs import OutputFolder, station_parameters
from spft_drake.experiments.scenario import MotionConfig
from spft_drake.schema import choice, integer, number
from spft_drake.stations.scenario import StationScenario

EXPERIMENT = "kinematics"
#: The issue's targets for the FK error after calibration, over the workspace.
TARGET_TRANSLATION = 0.02e-3
TARGET_ROTATION = math.radians(0.002)


def _fast_motion() -> MotionConfig:
    return MotionConfig(max_speed=0.15, max_angular_speed=0.5, settle_time=0.3)


@dataclasses.dataclass
class TrackerConfig:
    """The external instrument standing in for a laser tracker.

    Attributes:
        position_std: Position noise per axis, m.
        rotation_std: Orientation noise per axis (a small rotation about B's axes), rad.
        seed: Seed of its noise.
    """

    position_std: float = number(1.0e-5, ge=0.0, le=1e-3, unit="m")
    rotation_std: float = number(math.radians(0.001), ge=0.0, le=0.01, unit="rad")
    seed: int = integer(11, ge=0, le=2**32 - 1)


@dataclasses.dataclass
class DesignConfig:
    """The measurement poses (``design_poses``).

    Attributes:
        poses: How many, or with a target the least.
        target_translation: With ``target_rotation``, add poses until the
            predicted FK error (``predicted_fk_error``) is within these, m;
            0 for exactly ``poses``.
        target_rotation: rad (see ``target_translation``).
        max_poses: The most poses a target may take.
        candidates: Uniform random candidates besides the box's corners and edges.
        seed: Seed of the candidates.
    """

    poses: int = integer(100, ge=7, le=5000)
    target_translation: float = number(TARGET_TRANSLATION, ge=0.0, le=0.01, unit="m")
    target_rotation: float = number(TARGET_ROTATION, ge=0.0, le=0.1, unit="rad")
    max_poses: int = integer(1500, ge=7, le=5000)
    candidates: int = integer(3000, ge=100, le=100000)
    seed: int = integer(0, ge=0, le=2**32 - 1)

    @property
    def target(self):
        """(translation, rotation) or None."""
        if self.target_translation > 0 and self.target_rotation > 0:
            return (self.target_translation, self.target_rotation)
        return None


@dataclasses.dataclass
class WrenchCheck:
    """The check on the station: gravity calibration and held-out poses, with each file.

    Attributes:
        calibration_poses: The gravity calibration's poses (the paper's 18).
        held_out_poses: Unloaded poses, uniform over the workspace, to compensate.
        samples_per_pose: Samples averaged at each.
        gravity_model: The model each file's calibration identifies.
        load_cell_noise: Keep the station's load-cell noise (False, the
            default: off, so that the comparison sees the geometry; the
            noise's own share is the known-load experiment's).
        seed: Seed of the held-out poses.
    """

    calibration_poses: int = integer(18, ge=3, le=200)
    held_out_poses: int = integer(30, ge=1, le=10000)
    samples_per_pose: int = integer(20, ge=1, le=100000)
    gravity_model: str = choice("extended", ("paper", "extended"))
    load_cell_noise: bool = False
    seed: int = integer(3, ge=0, le=2**32 - 1)


@dataclasses.dataclass
class MonteCarloConfig:
    """Further as-built machines, measured synthetically, to test the standard errors.

    Attributes:
        machines: How many.
        seed: First machine's as-built seed (machine i: seed + i).
    """

    machines: int = integer(20, ge=1, le=10000)
    seed: int = integer(100, ge=0, le=2**32 - 1)


@dataclasses.dataclass
class KinematicsScenario:
    """``spft experiment kinematics``: see the module docstring.

    Attributes:
        station: The simulated as-built station.
        motion: Moves between the measurement poses and settling.
        samples_per_pose: Encoder samples averaged at each measurement pose.
        design: The measurement poses.
        tracker: The instrument.
        evaluation_poses: Uniform held-out poses (besides the 64 corners) of the FK model error.
        wrench: The check on the station.
        monte_carlo: The check of the standard errors.
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    motion: MotionConfig = dataclasses.field(default_factory=_fast_motion)
    samples_per_pose: int = integer(20, ge=1, le=100000)
    design: DesignConfig = dataclasses.field(default_factory=DesignConfig)
    tracker: TrackerConfig = dataclasses.field(default_factory=TrackerConfig)
    evaluation_poses: int = integer(2000, ge=1, le=1000000)
    wrench: WrenchCheck = dataclasses.field(default_factory=WrenchCheck)
    monte_carlo: MonteCarloConfig = dataclasses.field(default_factory=MonteCarloConfig)
    quick: str = ""

    def check_ranges(self, geometry, path) -> None:
        """The design needs at least as many candidates as poses (and as its target may take)."""
        from spft_drake.experiments import scenario as sc

        d = self.design
        most = max(d.poses, d.max_poses) if d.target is not None else d.poses
        sc._require(
            d.candidates >= most,
            f"{d.candidates} candidates for up to {most} poses: accepted: at least as many candidates as poses",
            path,
            "design.candidates",
        )


def measurement_noise(scenario: KinematicsScenario) -> kc.MeasurementNoise:
    """What the fit weighs by: the encoders' quantum and noise (averaged), the tracker's figures."""
    sensors = scenario.station.sensors
    reading = math.sqrt(sensors.encoder_resolution**2 / 12.0 + sensors.encoder_noise_std**2 / scenario.samples_per_pose)
    return kc.MeasurementNoise(
        reading=reading, position=scenario.tracker.position_std, rotation=scenario.tracker.rotation_std
    )


def run_kinematics(scenario: KinematicsScenario, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run the study; write the output folder when ``output_dir`` is given. Returns the summary."""
    from spft_drake.stations.machine import resolve_machine

    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    machine = resolve_machine(scenario.station)
    nominal, truth = machine.nominal, machine.as_built
    noise = measurement_noise(scenario)
    design, poses = _design(scenario, nominal, noise, say)
    run = _tracker_run(scenario, nominal, truth, poses, noise, say)
    held = kc.evaluation_poses(nominal, scenario.evaluation_poses, scenario.design.seed)
    fk_raw = {
        label: kc.fk_model_error(truth, g, held)
        for label, g in (("nominal", nominal), ("calibrated", run.fit.geometry))
    }
    fk = {label: _fk_errors(*errors) for label, errors in fk_raw.items()}
    say(
        f"  FK model error over the workspace, max: {fk['nominal']['translation_max'] * 1e3:.4f} mm"
        f" {math.degrees(fk['nominal']['rotation_max']):.5f}° before, {fk['calibrated']['translation_max'] * 1e3:.4f}"
        f" mm {math.degrees(fk['calibrated']['rotation_max']):.5f}° after"
    )
    wrench = _station_check(scenario, nominal, run.fit.geometry, say)
    mc, mc_errors = _monte_carlo(scenario, nominal, poses, noise, say)
    wall = time.perf_counter() - wall0
    summary = _summary(scenario, source, design, poses, held, noise, run, fk, wrench, mc, wall)
    if output_dir is not None:
        _write(Path(output_dir), summary, scenario.station, nominal, run, fk_raw, mc_errors)
    return summary


def _design(scenario: KinematicsScenario, nominal, noise, say) -> tuple:
    """The designed measurement poses, in tour order, and the design they came from."""
    d = scenario.design
    wanted = f"{d.poses}" if d.target is None else f"at least {d.poses}, as many as the target needs,"
    say(f"spft experiment kinematics: designing {wanted} measurement poses")
    try:
        design = kc.design_poses(
            nominal, d.poses, noise=noise, candidates=d.candidates, seed=d.seed, target=d.target, max_poses=d.max_poses
        )
    except ValueError as e:
        raise SpftInputError(f"{e}: raise design.candidates or lower design.poses", field="design.candidates") from None
    poses = design.poses[tour_order(nominal, design.poses, nominal.home_pose)]
    say(
        f"  {poses.shape[0]} poses, condition number {design.condition_number:.0f} (random poses"
        f" {design.random_condition_number:.0f}), predicted FK error {design.predicted_translation * 1e3:.4f} mm"
        f" {math.degrees(design.predicted_rotation):.5f}°"
    )
    return design, poses


@dataclasses.dataclass
class _TrackerRun:
    """The tracker run and the fit: samples, mean readings, tracked poses, the fit, the truth, error / s.e."""

    samples: PoseSamples
    readings: np.ndarray
    tracker: np.ndarray
    fit: kc.KinematicFit
    truth_theta: np.ndarray
    z: np.ndarray


def _tracker_run(scenario: KinematicsScenario, nominal, truth, poses, noise, say) -> _TrackerRun:
    """Measure the poses on the station beside the tracker and identify the kinematics from the log."""
    samples = measure_poses(
        scenario.station, poses, scenario.samples_per_pose, motion=scenario.motion, progress=say, label="tracker run"
    )
    readings = np.array([x.mean(axis=0) for x in samples.lengths])
    tracker = kc.perturb_poses(samples.true_poses, noise, np.random.default_rng([scenario.tracker.seed, 0]))
    fit = kc.identify_kinematics(nominal, tracker, readings, noise)
    truth_theta = kc.parameters_of(truth)
    z = (fit.parameters - truth_theta) / fit.standard_errors
    say(
        f"  fit: rms residual {np.sqrt(np.mean(fit.residuals**2)) * 1e6:.2f} µm, reduced chi-square"
        f" {fit.reduced_chi_square:.2f}, parameters within 2 s.e. of the truth: {np.mean(np.abs(z) <= 2):.0%}"
    )
    return _TrackerRun(samples, readings, tracker, fit, truth_theta, z)


def _summary(scenario: KinematicsScenario, source, design, poses, held, noise, run, fk, wrench, mc, wall) -> dict:
    """The study's summary (``summary.json``)."""
    fit, truth_theta, z = run.fit, run.truth_theta, run.z
    return {
        "experiment": EXPERIMENT,
        "title": "Kinematic calibration of an as-built machine",
        "source": source,
        "scenario": {
            "poses": int(poses.shape[0]),
            "samples_per_pose": scenario.samples_per_pose,
            "design": dataclasses.asdict(scenario.design),
            "tracker": dataclasses.asdict(scenario.tracker),
            "motion": dataclasses.asdict(scenario.motion),
            "evaluation_poses": int(held.shape[0]),
            "wrench": dataclasses.asdict(scenario.wrench),
            "monte_carlo": dataclasses.asdict(scenario.monte_carlo),
            "noise": dataclasses.asdict(noise),
        },
        "station": station_parameters(scenario.station),
        "design": {
            "poses": int(poses.shape[0]),
            "predicted_translation": design.predicted_translation,
            "predicted_rotation": design.predicted_rotation,
            "condition_number": design.condition_number,
            "random_condition_number": design.random_condition_number,
            "candidates": design.candidates,
        },
        "fit": fit.record(),
        "truth": {
            "parameters": dict(zip(kc.PARAMETER_NAMES, truth_theta.tolist(), strict=True)),
            "error": dict(zip(kc.PARAMETER_NAMES, (fit.parameters - truth_theta).tolist(), strict=True)),
            "normalised_error_rms": float(np.sqrt(np.mean(z**2))),
            "within_1_se": float(np.mean(np.abs(z) <= 1)),
            "within_2_se": float(np.mean(np.abs(z) <= 2)),
        },
        "fk_model_error": fk,
        "station_check": wrench,
        "monte_carlo": mc,
        "targets": {"translation": TARGET_TRANSLATION, "rotation": TARGET_ROTATION},
        "headline": {
            "fk_translation_max_before": fk["nominal"]["translation_max"],
            "fk_rotation_max_before": fk["nominal"]["rotation_max"],
            "fk_translation_max_after": fk["calibrated"]["translation_max"],
            "fk_rotation_max_after": fk["calibrated"]["rotation_max"],
            "meets_target": bool(
                fk["calibrated"]["translation_max"] <= TARGET_TRANSLATION
                and fk["calibrated"]["rotation_max"] <= TARGET_ROTATION
            ),
            "monte_carlo_meeting_target": mc["fraction_meeting_target"],
            "monte_carlo_normalised_error_std": mc["normalised_error_std"],
        },
        "timing": {
            "wall_time_s": wall,
            "simulated_time_s": run.samples.simulated_time + wrench["simulated_time_s"],
            "simulation_wall_time_s": run.samples.wall_time + wrench["simulation_wall_time_s"],
        },
    }


def _write(out_dir: Path, summary, station, nominal, run: _TrackerRun, fk_raw, mc_errors) -> None:
    """The output folder: the tracker log, the calibrated platform file, the parameters, the figure, the summary."""
    from spft_drake.kinematics_cli import calibrated_platform_text, tracker_log_text
    from spft_drake.stations.machine import platform_path

    fit = run.fit
    columns = (kc.PARAMETER_NAMES, fit.nominal, fit.parameters, fit.standard_errors, run.truth_theta, run.z)
    with OutputFolder(out_dir) as out:
        out.write_text("tracker_log.csv", tracker_log_text(run.tracker, run.readings))
        out.write_text(
            "platform_calibrated.yaml",
            calibrated_platform_text(
                platform_path(station),
                fit,
                name=f"{nominal.name}_calibrated",
                output=out_dir / "platform_calibrated.yaml",
                log=str(out_dir / "tracker_log.csv"),
            ),
        )
        out.write_csv(
            "parameters.csv",
            ["parameter", "nominal", "identified", "standard_error", "truth", "error_over_se"],
            [list(row) for row in zip(*columns, strict=True)],
        )
        out.save_figure("kinematics.png", _figure(fk_raw, mc_errors))
        out.write_summary(summary, markdown)


def _fk_errors(translation: np.ndarray, rotation: np.ndarray) -> dict:
    return {
        "translation_max": float(np.nanmax(translation)),
        "translation_p95": float(np.nanpercentile(translation, 95)),
        "translation_rms": float(np.sqrt(np.nanmean(translation**2))),
        "rotation_max": float(np.nanmax(rotation)),
        "rotation_p95": float(np.nanpercentile(rotation, 95)),
        "rotation_rms": float(np.sqrt(np.nanmean(rotation**2))),
        "failed": int(np.count_nonzero(np.isnan(translation))),
    }


def _station_check(scenario: KinematicsScenario, nominal, calibrated, say) -> dict:
    """The gravity calibration and held-out poses on the station, estimated with each file from the same samples."""
    w = scenario.wrench
    station = dataclasses.replace(scenario.station, fixtures=True)
    if not w.load_cell_noise:
        quiet = dataclasses.replace(station.sensors, load_cell_noise_std=0.0, load_cell_common_noise_std=0.0)
        station = dataclasses.replace(station, sensors=quiet)
    cal = calibration_poses(nominal, w.calibration_poses)
    held = nominal.sample_workspace(w.held_out_poses, np.random.default_rng([w.seed, 1]))
    poses = np.vstack([cal, held])
    say(f"  station check: {cal.shape[0]} calibration + {held.shape[0]} held-out poses x {w.samples_per_pose} samples")
    samples = measure_poses(
        station, poses, w.samples_per_pose, motion=scenario.motion, progress=say, label="station check"
    )
    n_cal = cal.shape[0]
    out = {"simulated_time_s": samples.simulated_time, "simulation_wall_time_s": samples.wall_time}
    for label, geometry in (("nominal", nominal), ("calibrated", calibrated)):
        means = pose_means(geometry, samples)
        model = identify(geometry, means.rows(slice(0, n_cal)), model=w.gravity_model).model
        rest = slice(n_cal, None)
        compensated = model.compensate(means.poses[rest], means.wrenches[rest])
        distance, angle = kc.pose_error_norms(means.poses[rest], samples.true_poses[rest])
        force = np.linalg.norm(compensated[:, :3], axis=1)
        moment = np.linalg.norm(compensated[:, 3:], axis=1)
        out[label] = {
            "fk_translation_max": float(np.max(distance)),
            "fk_rotation_max": float(np.max(angle)),
            "force_max": float(np.max(force)),
            "force_rms": float(np.sqrt(np.mean(force**2))),
            "moment_max": float(np.max(moment)),
            "moment_rms": float(np.sqrt(np.mean(moment**2))),
        }
    say(
        f"  station check, held-out max |F| {out['nominal']['force_max']:.2f} -> {out['calibrated']['force_max']:.2f}"
        f" N, |M| {out['nominal']['moment_max']:.3f} -> {out['calibrated']['moment_max']:.3f} N·m"
    )
    return out


def _monte_carlo(scenario: KinematicsScenario, nominal, poses, noise, say) -> dict:
    """Further machines, synthetic logs at the same poses: are the standard errors honest, is the target met?"""
    ab = scenario.station.as_built
    mc = scenario.monte_carlo
    held = kc.evaluation_poses(nominal, min(scenario.evaluation_poses, 500), scenario.design.seed + 1)
    z, t_max, r_max = [], [], []
    for i in range(mc.machines):
        truth = kc.draw_as_built(nominal, ab.joint_centre_std, ab.encoder_offset_std, mc.seed + i)
        rng = np.random.default_rng([mc.seed + i, 5])
        q, r = kc.synthetic_log(truth, poses, noise, scenario.station.sensors.encoder_resolution, rng)
        fit = kc.identify_kinematics(nominal, q, r, noise)
        z.append((fit.parameters - kc.parameters_of(truth)) / fit.standard_errors)
        t, a = kc.fk_model_error(truth, fit.geometry, held)
        t_max.append(float(np.nanmax(t)))
        r_max.append(float(np.nanmax(a)))
    z = np.array(z)
    t_max, r_max = np.array(t_max), np.array(r_max)
    meets = (t_max <= TARGET_TRANSLATION) & (r_max <= TARGET_ROTATION)
    say(
        f"  Monte Carlo over {mc.machines} machines: error / s.e. has std {z.std():.2f} (1 if honest);"
        f" {meets.mean():.0%} meet the FK target"
    )
    return {
        "machines": mc.machines,
        "normalised_error_std": float(z.std()),
        "within_1_se": float(np.mean(np.abs(z) <= 1)),
        "within_2_se": float(np.mean(np.abs(z) <= 2)),
        "translation_max": t_max,
        "rotation_max": r_max,
        "fraction_meeting_target": float(meets.mean()),
    }, z.ravel()


def _figure(fk_raw: dict, normalised_errors: np.ndarray):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for label, style in (("nominal", "C3"), ("calibrated", "C0")):
        for ax, errors, scale, name in (
            (axes[0], fk_raw[label][0], 1e3, "FK translation error (mm)"),
            (axes[1], fk_raw[label][1], 180 / math.pi, "FK rotation error (°)"),
        ):
            x = np.sort(errors[np.isfinite(errors)]) * scale
            ax.plot(x, np.linspace(0, 1, x.size), style, label=f"{label} file")
            ax.set_xscale("log")
            ax.set_xlabel(name)
    axes[0].axvline(TARGET_TRANSLATION * 1e3, color="k", ls="--", lw=0.8, label="target")
    axes[1].axvline(math.degrees(TARGET_ROTATION), color="k", ls="--", lw=0.8, label="target")
    axes[0].set_ylabel("fraction of held-out poses")
    for ax in axes[:2]:
        ax.legend()
        ax.grid(True, alpha=0.3)
    axes[2].hist(normalised_errors, bins=40, density=True, alpha=0.6, label="Monte Carlo machines x 42 parameters")
    u = np.linspace(-4, 4, 200)
    axes[2].plot(u, np.exp(-u * u / 2) / math.sqrt(2 * math.pi), "k", label="standard normal")
    axes[2].set_xlabel("(identified - true) / reported standard error")
    axes[2].legend()
    fig.suptitle("Kinematic calibration: FK error over the workspace, and the honesty of the standard errors")
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------- Markdown


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The study's section: FK and wrench before and after, and whether the standard errors are honest."""
    s = summary
    sc, fk, st, mc = s["scenario"], s["fk_model_error"], s["station_check"], s["monte_carlo"]
    verdict = "meets" if s["headline"]["meets_target"] else "does not meet"
    text = [
        _intro(s),
        "",
        f"**FK model error over the workspace** ({sc['evaluation_poses']} held-out poses, corners included;"
        " exact readings of the as-built machine):",
        "",
        md.table(
            ["platform file", "max (mm)", "95 % (mm)", "max (°)", "95 % (°)"],
            [_fk_row(fk["nominal"], "nominal (the drawing)"), _fk_row(fk["calibrated"], "calibrated")],
        ),
        "",
        f"After calibration the FK {verdict} the target (0.02 mm and 0.002° everywhere).",
        "",
        f"**On the station** ({sc['wrench']['calibration_poses']} gravity-calibration and"
        f" {sc['wrench']['held_out_poses']} held-out unloaded poses with the fixtures, the encoders' quantum"
        " included, load-cell noise "
        + ("on" if sc["wrench"]["load_cell_noise"] else "off (what differs is the geometry)")
        + f", the {sc['wrench']['gravity_model']} gravity model identified with each file from the"
        " same samples; the true external wrench is zero):",
        "",
        md.table(
            ["platform file", "FK max (mm)", "FK max (°)", "max |F| (N)", "max |M| (N·m)"],
            [_station_row(st["nominal"], "nominal"), _station_row(st["calibrated"], "calibrated")],
        ),
        "",
        f"**Are the standard errors honest?** Over {mc['machines']} further machines measured at the same poses,"
        f" (identified − true) / standard error has standard deviation {mc['normalised_error_std']:.2f} (1 if"
        f" honest); {mc['within_1_se']:.0%} lie within 1 s.e. (68 % expected) and {mc['within_2_se']:.0%}"
        f" within 2 (95 %). {mc['fraction_meeting_target']:.0%} of these machines meet the FK target (their"
        f" worst held-out pose: {max(mc['translation_max']) * 1e3:.4f} mm,"
        f" {math.degrees(max(mc['rotation_max'])):.5f}°).",
        "",
        "What limits it: the encoders' 0.05 mm quantum (its 14 µm standard deviation is larger than the"
        " tracker's noise), averaged over the poses; an encoder offset trades off against its leg's joint"
        " centres along the leg, which only large rotations tell apart, hence the designed poses at the"
        " workspace's corners.",
        "",
        md.figure(md.join_path(figure_dir, "kinematics.png"), "FK error before and after; normalised parameter errors"),
    ]
    return "\n".join(text)


def _intro(s: dict) -> str:
    """The machine, the design, the tracker and the fit, in one paragraph."""
    sc, fit, design, ab = s["scenario"], s["fit"], s["design"], s["station"]["as_built"]
    return (
        f"An as-built machine (joint centres ±{ab['joint_centre_std'] * 1e3:g} mm per axis, encoder offsets"
        f" ±{ab['encoder_offset_std'] * 1e3:g} mm, seed {ab['seed']}) measured at {sc['poses']} designed poses"
        f" (condition number {design['condition_number']:.0f}; random poses"
        f" {design['random_condition_number']:.0f}; predicted FK error"
        f" {design['predicted_translation'] * 1e3:.4f} mm, {math.degrees(design['predicted_rotation']):.5f}°"
        + (
            ", as many poses as that prediction needed to meet the target"
            if sc["design"]["target_translation"] > 0 and sc["design"]["target_rotation"] > 0
            else ""
        )
        + ") by a tracker with"
        f" {sc['tracker']['position_std'] * 1e3:g} mm and {math.degrees(sc['tracker']['rotation_std']):g}°"
        f" noise, encoders averaged over {sc['samples_per_pose']} samples. The fit: rms residual"
        f" {fit['rms_residual'] * 1e6:.2f} µm, reduced chi-square {fit['reduced_chi_square']:.2f},"
        f" {s['truth']['within_2_se']:.0%} of the 42 parameters within 2 standard errors of the truth."
    )


def _fk_row(e: dict, name: str) -> list:
    """Row of the FK model error table: max and 95 % of translation (mm) and rotation (°)."""
    return [
        name,
        md.fixed(e["translation_max"] * 1e3, 4),
        md.fixed(e["translation_p95"] * 1e3, 4),
        md.fixed(math.degrees(e["rotation_max"]), 5),
        md.fixed(math.degrees(e["rotation_p95"]), 5),
    ]


def _station_row(e: dict, name: str) -> list:
    """Row of the station check's table: FK max (mm, °), max |F| and max |M|."""
    return [
        name,
        md.fixed(e["fk_translation_max"] * 1e3, 4),
        md.fixed(math.degrees(e["fk_rotation_max"]), 5),
        md.fixed(e["force_max"], 2),
        md.fixed(e["moment_max"], 3),
    ]


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview."""
    h = summary["headline"]
    return [
        [
            "FK error over the workspace, nominal → calibrated file (mm, °)",
            "not in the paper",
            f"{h['fk_translation_max_before'] * 1e3:.3f} → {h['fk_translation_max_after'] * 1e3:.4f},"
            f" {math.degrees(h['fk_rotation_max_before']):.4f} → {math.degrees(h['fk_rotation_max_after']):.5f}",
        ]
    ]
