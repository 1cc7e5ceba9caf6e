"""``spft experiment gravity-models``: the paper's gravity model and the extended one, side by side.

Per configuration (without fixtures, with fixtures = 1912 N), on the Drake
station, the same measurements for both models:

1. the n = 18 calibration, once; both models identified from the same
   per-pose means (``measure.identify``);
2. the precision map's sweeps (``precision_map.sweep_poses``), measured once
   in the same run and compensated with each model: per pose the force error
   vector and magnitude and the torque errors, the worst pose of each model,
   and the ratio extended / paper against the issue's targets (force at most
   1/10, torque at most 1/5);
3. held out: random multi-axis poses measured with another noise seed, and
   known loads (``models/multibody.yaml`` payloads) at several of those
   poses, each compensated and compared with its expected wrench
   (``known_load.expected_wrench`` at the estimated pose);
4. the same calibration, sweeps, held-out poses and loads with the sensors'
   noise off (``noise_free.station``, a station override): the systematic
   error of each model alone, where the 1/10 is a property of the model.
   With the default noise, what limits the ratio is reported beside it: the
   noise of each pose mean (from the sensor figures and G, and measured),
   the calibration's prediction_std, and the worst pose an exact model would
   show with this noise (``gravity_models_noise``).

Optionally an as-built case (``as_built_case``: seeded load-cell offsets)
shows the offsets term absorbing what the paper's model cannot. Figures and
the Markdown are in ``gravity_models_plots`` and ``gravity_models_report``.
"""

import dataclasses
import math
import time

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from spft_drake import DIAGRAMS_DIR
from spft_drake.core.calibration_poses import calibration_poses, check_poses
from spft_drake.core.gravity import save_calibration
from spft_drake.errors import SpftInputError
from spft_drake.experiments import gravity_models_noise as noise
from spft_drake.experiments import paper
from spft_drake.experiments.gravity_models_report import EXPERIMENT
from spft_drake.experiments.known_load import expected_wrench
from spft_drake.experiments.measure import estimate_samples, identify, measure_poses, pose_means
from spft_drake.experiments.outputs import (
    OutputFolder,
    identification_summary,
    station_parameters,
)
from spft_drake.experiments.precision_map import pose_name, sweep_poses
from spft_drake.experiments.scenario import (
    POSE_AXES,
    CalibrationSettings,
    MotionConfig,
    PrecisionMapScenario,
    check_gravity_model_available,
)
from spft_drake.experiments.statics import leg_weight_error
from spft_drake.multibody.model_data import load_multibody_data
from spft_drake.schema import choice, integer, number, one_line
from spft_drake.stations.scenario import StationScenario
from spft_drake.stations.stewart_station import as_built_sensor_config, nominal_geometry

SCENARIO_FILE = DIAGRAMS_DIR / "experiment_gravity_models.yaml"
#: The two models compared, the paper's first.
MODELS = ("paper", "extended")
#: Configurations of the moving rigid system (paper 4.2.1 and 4.2.2).
CONFIGURATIONS = ("without_fixtures", "with_fixtures")
COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


# --------------------------------------------------------------------------- scenario


@dataclasses.dataclass
class SweepRanges:
    """One configuration's sweeps (those of ``precision_map``), m and degrees.

    Attributes:
        translation_range: x, y, z from -range to +range, m.
        translation_step: Their step, m.
        rotation_range_deg: The angles from -range to +range, deg.
        rotation_step_deg: Their step, deg.
    """

    translation_range: float = number(0.04, gt=0.0, le=1.0, unit="m")
    translation_step: float = number(0.01, gt=0.0, le=1.0, unit="m")
    rotation_range_deg: float = number(5.0, gt=0.0, le=45.0, unit="deg")
    rotation_step_deg: float = number(1.0, gt=0.0, le=45.0, unit="deg")


@dataclasses.dataclass
class HeldOutSettings:
    """Poses and loads not used for identification.

    Attributes:
        poses: Random poses, uniform in the configuration's sweep ranges on all
            six axes at once (the sweeps move one at a time).
        samples: Samples averaged at each.
        pose_seed: Seed of the pose draw.
        noise_seed_offset: Their load-cell noise seed is ``sensors.seed`` plus
            this (the calibration's is ``sensors.seed``); each load adds 1 more.
        loads: Payloads of ``models/multibody.yaml`` hung after calibration.
        load_poses: Each load is measured at the first this many held-out poses.
        load_samples: Samples averaged at each load pose.
    """

    poses: int = integer(12, ge=1, le=10000)
    samples: int = integer(500, ge=2, le=1000000)
    pose_seed: int = integer(6, ge=0, le=2**32 - 1)
    noise_seed_offset: int = integer(100, ge=1, le=2**31)
    loads: list[str] = dataclasses.field(default_factory=lambda: ["known_load_15kg", "off_axis_component"])
    load_poses: int = integer(6, ge=1, le=10000)
    load_samples: int = integer(1000, ge=2, le=1000000)


@dataclasses.dataclass
class NoiseFreeSettings:
    """The same runs with the sensors' noise off: each model's systematic error alone.

    Attributes:
        enabled: Run them.
        samples: Samples averaged per pose (the readings barely change at rest).
        station: YAML overrides of the station (``StationScenario``) for these runs.
    """

    enabled: bool = True
    samples: int = integer(20, ge=1, le=100000)
    station: str = "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_noise_std: 0.0}"


@dataclasses.dataclass
class AsBuiltCaseSettings:
    """An extra case on an as-built machine (calibration and sweeps only, both runs).

    Attributes:
        enabled: Run it.
        configuration: Which configuration it starts from.
        station: YAML overrides of that station (e.g. seeded load-cell offsets).
    """

    enabled: bool = True
    configuration: str = choice("without_fixtures", CONFIGURATIONS)
    station: str = "as_built: {load_cell_offset_std: 3.0}"


@dataclasses.dataclass
class GravityModelsScenario:
    """The issue-6 static judgement: both gravity models on the same measurements.

    Attributes:
        station: The simulated station (``fixtures`` is set per configuration).
        calibration: The unloaded calibration (the paper's n = 18).
        motion: Moves and settling.
        samples: Measurements at each sweep pose (the paper: 500).
        axes: Pose parameters swept, one at a time.
        configurations: Which of ``without_fixtures``, ``with_fixtures`` to run.
        without_fixtures: Sweeps of the 773 N configuration (paper 4.2.1).
        with_fixtures: Sweeps of the 1912 N configuration (paper 4.2.2).
        held_out: Held-out poses and known loads.
        noise_free: The noise-free runs.
        as_built_case: The optional as-built case.
        force_ratio_target: The issue's bound on worst force error, extended / paper.
        torque_ratio_target: The same for the worst torque error.
        noise_draws: Monte Carlo draws of the noise-only worst pose.
        seed: Seed of those draws.
        quick: YAML overrides applied by ``--quick``.
    """

    station: StationScenario = dataclasses.field(default_factory=StationScenario)
    calibration: CalibrationSettings = dataclasses.field(default_factory=CalibrationSettings)
    motion: MotionConfig = dataclasses.field(default_factory=MotionConfig)
    samples: int = integer(500, ge=2, le=1000000)
    axes: list[str] = dataclasses.field(default_factory=lambda: list(POSE_AXES))
    configurations: list[str] = dataclasses.field(default_factory=lambda: list(CONFIGURATIONS))
    without_fixtures: SweepRanges = dataclasses.field(default_factory=SweepRanges)
    with_fixtures: SweepRanges = dataclasses.field(
        default_factory=lambda: SweepRanges(translation_range=0.03, rotation_range_deg=3.0)
    )
    held_out: HeldOutSettings = dataclasses.field(default_factory=HeldOutSettings)
    noise_free: NoiseFreeSettings = dataclasses.field(default_factory=NoiseFreeSettings)
    as_built_case: AsBuiltCaseSettings = dataclasses.field(default_factory=AsBuiltCaseSettings)
    force_ratio_target: float = number(0.1, gt=0.0, le=1.0)
    torque_ratio_target: float = number(0.2, gt=0.0, le=1.0)
    noise_draws: int = integer(2000, ge=10, le=1000000)
    seed: int = integer(6, ge=0, le=2**32 - 1)
    quick: str = ""

    def check_ranges(self, geometry, path) -> None:
        """Raise SpftInputError naming the field of a value out of range (``scenario.validate`` calls it)."""
        from spft_drake.experiments import scenario as sc

        axes = list(self.axes)
        sc._require(
            len(axes) > 0 and all(a in POSE_AXES for a in axes) and len(set(axes)) == len(axes),
            f"{axes!r}: accepted: distinct names among {list(POSE_AXES)}",
            path,
            "axes",
        )
        configs = list(self.configurations)
        sc._require(
            len(configs) > 0 and all(c in CONFIGURATIONS for c in configs) and len(set(configs)) == len(configs),
            f"{configs!r}: accepted: distinct names among {list(CONFIGURATIONS)}",
            path,
            "configurations",
        )
        half_t = float(np.min(geometry.workspace.translation))
        half_r = math.degrees(float(np.min(geometry.workspace.rotation)))
        for key in CONFIGURATIONS:
            r = getattr(self, key)
            sc._check_range(r, "translation_range", 0.0, half_t, path, f"{key}.", open_lo=True)
            sc._check_range(r, "translation_step", 0.0, r.translation_range, path, f"{key}.", open_lo=True)
            sc._check_range(r, "rotation_range_deg", 0.0, half_r, path, f"{key}.", open_lo=True)
            sc._check_range(r, "rotation_step_deg", 0.0, r.rotation_range_deg, path, f"{key}.", open_lo=True)
        h = self.held_out
        for name in h.loads:
            sc._check_load(name, path, "held_out.loads", allow_empty=False, station=self.station)
        sc._check_int(h, "load_poses", 1, h.poses, path, "held_out.")
        station_override(self.station, self.noise_free.station, path=path, field="noise_free.station")
        station_override(self.station, self.as_built_case.station, path=path, field="as_built_case.station")


def station_override(station: StationScenario, text: str, *, path=None, field: str = "station") -> StationScenario:
    """``station`` with YAML overrides applied (nested keys merge), checked like an experiment's station.

    Raises:
        SpftInputError: the text does not parse, names an unknown key, or gives a bad station.
    """
    from spft_drake.experiments import scenario as sc

    if not text or not str(text).strip():
        return dataclasses.replace(station)
    try:
        out = yaml_load_typed(schema=StationScenario, data=str(text), defaults=station)
    except Exception as e:  # yaml_load_typed raises RuntimeError, KeyError, ValueError, yaml errors ...
        raise SpftInputError(f"not valid station overrides: {one_line(e)}", path=path, field=field)
    try:
        sc._check_station(out, path)
        for name in ("joint_centre_std", "load_cell_offset_std", "load_cell_gain_std"):
            sc._check_range(out.as_built, name, 0.0, math.inf, path, "station.as_built.")
    except SpftInputError as e:
        raise SpftInputError(e.detail, path=path, field=f"{field}: {e.field}" if e.field else field) from None
    return out


def configuration_station(scenario: GravityModelsScenario, key: str) -> StationScenario:
    return dataclasses.replace(scenario.station, fixtures=key == "with_fixtures")


def sweeps_of(geometry, scenario: GravityModelsScenario, key: str):
    """The precision map's sweep poses of one configuration: (axis, value, pose) per pose."""
    r = getattr(scenario, key)
    pm = PrecisionMapScenario(
        axes=list(scenario.axes),
        translation_range=r.translation_range,
        translation_step=r.translation_step,
        rotation_range_deg=r.rotation_range_deg,
        rotation_step_deg=r.rotation_step_deg,
    )
    return sweep_poses(geometry, pm)


def _half_widths(scenario: GravityModelsScenario, key: str) -> np.ndarray:
    r = getattr(scenario, key)
    return np.array([r.translation_range] * 3 + [math.radians(r.rotation_range_deg)] * 3)


def box_corners(geometry, scenario: GravityModelsScenario, key: str) -> np.ndarray:
    """The 64 corners of the box the configuration's sweeps span, (64, 6)."""
    signs = np.array([[1.0 if (c >> j) & 1 else -1.0 for j in range(6)] for c in range(64)])
    return geometry.home_pose + signs * _half_widths(scenario, key)


def held_out_poses(geometry, scenario: GravityModelsScenario, key: str) -> np.ndarray:
    """Random poses, uniform in the configuration's sweep ranges on all six axes at once, (n, 6), in visiting order."""
    half = _half_widths(scenario, key)
    rng = np.random.default_rng([scenario.held_out.pose_seed, CONFIGURATIONS.index(key)])
    draw = geometry.home_pose + rng.uniform(-1.0, 1.0, (scenario.held_out.poses, 6)) * half
    check_poses(geometry, draw)
    # Visit them nearest first from home (in units of the ranges): shorter moves, the same poses.
    order, here, left = [], geometry.home_pose, list(range(draw.shape[0]))
    while left:
        k = min(left, key=lambda i: float(np.linalg.norm((draw[i] - here) / half)))
        order.append(k)
        left.remove(k)
        here = draw[k]
    return draw[order]


# --------------------------------------------------------------------------- evaluation


def _model_error(error: np.ndarray) -> dict:
    torque = np.abs(error[3:])
    return {
        "error": error,
        "force_error_norm": float(np.linalg.norm(error[:3])),
        "torque_error_max": float(torque.max()),
        "torque_component": COMPONENTS[3 + int(np.argmax(torque))],
    }


def _evaluate(geometry, run, identifications: dict, *, load=None) -> list[dict]:
    """Each pose of a run compensated by each model, against its expected wrench (0, or the load's)."""
    g = geometry.gravity
    rows = []
    for j in range(len(run)):
        poses, raw = estimate_samples(geometry, run.lengths[j], run.forces[j])
        q = poses.mean(axis=0)
        expected = np.zeros(6) if load is None else expected_wrench(load.mass, load.barycenter, q, g)
        row = {
            "pose_commanded": run.poses[j],
            "pose_estimated": q,
            "expected_wrench": expected,
            "raw_mean": raw.mean(axis=0),
            "samples": int(raw.shape[0]),
        }
        se = None
        for kind, ident in identifications.items():
            comp = ident.model.compensate(poses, raw)
            row[kind] = _model_error(comp.mean(axis=0) - expected)
            if se is None:
                n = comp.shape[0]
                se = comp.std(axis=0, ddof=1) / math.sqrt(n) if n > 1 else np.full(6, np.nan)
        row["standard_error"] = se
        rows.append(row)
    return rows


def _worst(rows: list[dict], targets: tuple[float, float]) -> dict:
    """Worst pose of each model and the ratios extended / paper against the targets."""
    out = {}
    for kind in MODELS:
        f = [r[kind]["force_error_norm"] for r in rows]
        t = [r[kind]["torque_error_max"] for r in rows]
        jf, jt = int(np.argmax(f)), int(np.argmax(t))
        out[kind] = {
            "force": float(f[jf]),
            "force_pose": rows[jf].get("name", f"pose {jf}"),
            "torque": float(t[jt]),
            "torque_pose": rows[jt].get("name", f"pose {jt}"),
            "torque_component": rows[jt][kind]["torque_component"],
            "median_force": float(np.median(f)),
        }
    fr = out["extended"]["force"] / max(out["paper"]["force"], 1e-300)
    tr = out["extended"]["torque"] / max(out["paper"]["torque"], 1e-300)
    out["force_ratio"], out["torque_ratio"] = float(fr), float(tr)
    out["force_target_met"] = bool(fr <= targets[0])
    out["torque_target_met"] = bool(tr <= targets[1])
    return out


def _z(row: dict, kind: str, prediction_std: tuple) -> float:
    """|F error| in combined standard errors (the pose mean's and the calibration's)."""
    se = np.asarray(row["standard_error"], dtype=float)
    se_f = float(np.sqrt(np.nansum(se[:3] ** 2)))
    return row[kind]["force_error_norm"] / max(math.hypot(se_f, float(prediction_std[0])), 1e-300)


def _held_out_summary(rows: list[dict], identifications: dict, *, noisy: bool = True) -> dict:
    out = {}
    for kind in MODELS:
        f = np.array([r[kind]["force_error_norm"] for r in rows])
        t = np.array([r[kind]["torque_error_max"] for r in rows])
        out[kind] = {
            "worst_force": float(f.max()),
            "rms_force": float(np.sqrt(np.mean(f**2))),
            "worst_torque": float(t.max()),
        }
        if noisy:  # without noise there is no standard error to count in
            out[kind]["max_z_force"] = float(max(_z(r, kind, identifications[kind].prediction_std) for r in rows))
    return out


def _identify_both(geometry, means) -> dict:
    return {kind: identify(geometry, means, model=kind) for kind in MODELS}


def _calibration_residuals(identifications: dict) -> dict:
    return {
        kind: {
            "worst_force": float(np.max(np.linalg.norm(ident.residuals[:, :3], axis=1))),
            "worst_torque": float(np.max(np.abs(ident.residuals[:, 3:]))),
            "rms_force": ident.residual_rms_force,
            "rms_torque": ident.residual_rms_torque,
        }
        for kind, ident in identifications.items()
    }


# --------------------------------------------------------------------------- one case


@dataclasses.dataclass
class _Case:
    key: str
    label: str
    configuration: str
    station: StationScenario
    held_out: bool


class _CaseRun:
    """What one case's runs share: its poses, loads and sensors, and the wall / simulated time of each run."""

    def __init__(self, scenario: GravityModelsScenario, case: _Case, say):
        self.scenario, self.case, self.say = scenario, case, say
        self.geometry = geometry = nominal_geometry(case.station)
        self.cal_q = calibration_poses(geometry, scenario.calibration.n_poses)
        self.sweeps = sweeps_of(geometry, scenario, case.configuration)
        self.sweep_q = np.array([q for _, _, q in self.sweeps])
        self.held_q = held_out_poses(geometry, scenario, case.configuration) if case.held_out else np.zeros((0, 6))
        self.payloads = load_multibody_data().payloads
        self.loads = list(scenario.held_out.loads) if case.held_out else []
        self.sensors = as_built_sensor_config(case.station)
        self.walls, self.simulated = {}, {}

    def measure(self, name: str, station, poses, samples, noise_seed: int, label: str):
        """``measure_poses`` of this case's motion, its wall and simulated time kept under ``name``."""
        t0 = time.perf_counter()
        value = measure_poses(
            station,
            poses,
            samples,
            motion=self.scenario.motion,
            noise_seed=noise_seed,
            progress=self.say,
            label=f"{self.case.label}: {label}",
        )
        self.walls[name] = time.perf_counter() - t0
        self.simulated[name] = value.simulated_time
        return value

    def measure_load(self, station, name: str, samples: int, noise_seed: int, idents: dict, *, timer: str, label: str):
        """The first ``load_poses`` held-out poses with payload ``name`` hung, each compensated by each model."""
        loaded = dataclasses.replace(station, payloads=list(station.payloads) + [name])
        poses = self.held_q[: self.scenario.held_out.load_poses]
        measured = self.measure(timer, loaded, poses, samples, noise_seed, label)
        return measured, _evaluate(self.geometry, measured, idents, load=self.payloads[name])


def _run_case(scenario: GravityModelsScenario, case: _Case, say) -> tuple[dict, dict]:
    """Both runs of one case; returns its summary entry and what the output files need."""
    run = _CaseRun(scenario, case, say)
    n_cal, spp, N = scenario.calibration.n_poses, scenario.calibration.samples_per_pose, scenario.samples
    say(
        f"  [{case.label}] calibration ({n_cal} poses x {spp} samples) + {len(run.sweeps)} sweep poses x {N} samples"
        + (f", {len(run.held_q)} held-out poses, loads {', '.join(run.loads)}" if case.held_out else "")
    )
    entry, files = _calibration_and_sweeps(run)
    idents = files["calibration"][2]
    if case.held_out:
        _held_out(run, idents, entry)
    if scenario.noise_free.enabled:
        files["noise_free_calibration"] = _noise_free(run, entry)
    # The as-built draw the extended model should find (its offsets term).
    true_offsets = np.asarray(run.sensors.load_cell_offset, dtype=float)
    if np.any(true_offsets != 0.0):
        ext = idents["extended"]
        entry["offsets"] = {
            "true": true_offsets,
            "identified": ext.model.load_cell_offsets,
            "standard_error": ext.parameter_std[6:],
            "identified_noise_free": files["noise_free_calibration"]["extended"].model.load_cell_offsets
            if "noise_free_calibration" in files
            else None,
        }
    entry["timing"] = {"wall_time_s": run.walls, "simulated_time_s": run.simulated}
    return entry, files


def _calibration_and_sweeps(run: _CaseRun) -> tuple[dict, dict]:
    """1-2. Calibration and sweeps in one run, the precision map's seed: both models from the same data."""
    scenario, case, geometry, station = run.scenario, run.case, run.geometry, run.case.station
    n_cal, spp, N, m = (
        scenario.calibration.n_poses,
        scenario.calibration.samples_per_pose,
        scenario.samples,
        len(run.sweeps),
    )
    main = run.measure(
        "calibration_and_sweeps",
        station,
        np.vstack([run.cal_q, run.sweep_q]),
        [spp] * n_cal + [N] * m,
        station.sensors.seed,
        "calibration + sweeps",
    )
    cal_means = pose_means(geometry, main.subset(range(n_cal)))
    idents = _identify_both(geometry, cal_means)
    sweep_rows = _evaluate(geometry, main.subset(range(n_cal, n_cal + m)), idents)
    statics = {kind: leg_weight_error(station, run.cal_q, run.sweep_q, model=kind) for kind in MODELS}
    # The whole box the sweeps span, in closed form: its 64 corners move all six parameters at once.
    corners = box_corners(geometry, scenario, case.configuration)
    corner_statics = {kind: leg_weight_error(station, run.cal_q, corners, model=kind) for kind in MODELS}
    for j, (axis, value, _q) in enumerate(run.sweeps):
        sweep_rows[j].update(axis=axis, value=value, name=pose_name(axis, value))
        sweep_rows[j]["legs_weight_statics"] = {kind: statics[kind][j] for kind in MODELS}
    noise_section, worst_noisy = _noise_section(run, sweep_rows, idents)
    entry = {
        "key": case.key,
        "label": case.label,
        "configuration": case.configuration,
        "station": station_parameters(station, hung=tuple(run.loads)),
        "noise_seeds": {"calibration_and_sweeps": main.noise_seed},
        "calibration": {kind: identification_summary(idents[kind], station) for kind in MODELS},
        "calibration_residuals": _calibration_residuals(idents),
        "per_pose": sweep_rows,
        "workspace_corners_statics": {
            kind: {
                "force": float(np.max(np.linalg.norm(corner_statics[kind][:, :3], axis=1))),
                "torque": float(np.max(np.abs(corner_statics[kind][:, 3:]))),
            }
            for kind in MODELS
        },
        "worst": {"noisy": worst_noisy},
        "noise": noise_section,
    }
    return entry, {"calibration": (run.cal_q, cal_means, idents), "main": main}


def _noise_section(run: _CaseRun, sweep_rows: list[dict], idents: dict) -> tuple[dict, dict]:
    """Noise of each pose mean (from the sensor figures and G, and measured), the worst pose, and where it falls."""
    scenario, geometry = run.scenario, run.geometry
    N = scenario.samples
    floor = noise.mean_noise(geometry, run.sensors, run.sweep_q, N)
    rng = np.random.default_rng(scenario.seed)
    spp = scenario.calibration.samples_per_pose
    expectation = {
        kind: noise.noise_only_worst(
            kind, geometry, run.sensors, run.cal_q, spp, run.sweep_q, N, draws=scenario.noise_draws, rng=rng
        )
        for kind in MODELS
    }
    for j, r in enumerate(sweep_rows):
        r["noise_floor_force"] = float(floor["force"][j])
        r["noise_floor_torque"] = floor["torque"][j]
        r["noise_only_force_rms"] = {kind: float(expectation[kind]["per_pose_force_rms"][j]) for kind in MODELS}
    measured_se = np.array([np.linalg.norm(np.asarray(r["standard_error"])[:3]) for r in sweep_rows])
    worst_noisy = _worst(sweep_rows, (scenario.force_ratio_target, scenario.torque_ratio_target))
    # Where each model's measured worst falls among the worsts an exact model of its kind draws.
    percentile = {
        kind: {
            what: float(
                np.searchsorted(expectation[kind][f"worst_{what}_draws"], worst_noisy[kind][what])
                / scenario.noise_draws
            )
            for what in ("force", "torque")
        }
        for kind in MODELS
    }
    section = {
        "pose_mean_samples": N,
        "pose_mean_force_computed_median": float(np.median(floor["force"])),
        "pose_mean_force_computed_max": float(np.max(floor["force"])),
        "pose_mean_force_measured_median": float(np.median(measured_se)),
        "pose_mean_torque_computed_max": float(np.max(floor["torque"])),
        "prediction_std": {kind: list(idents[kind].prediction_std) for kind in MODELS},
        "calibration_force_std_predicted_max": {
            kind: float(np.max(expectation[kind]["calibration_force_std"])) for kind in MODELS
        },
        "noise_only": {
            kind: {k: v for k, v in expectation[kind].items() if not isinstance(v, np.ndarray)} for kind in MODELS
        },
        "measured_worst_percentile": percentile,
    }
    return section, worst_noisy


def _add_z(rows: list[dict], idents: dict) -> None:
    """Each row's force error in combined standard errors, per model."""
    for r in rows:
        for kind in MODELS:
            r[kind]["z_force"] = _z(r, kind, idents[kind].prediction_std)


def _held_out(run: _CaseRun, idents: dict, entry: dict) -> None:
    """3. Held out: another noise seed, random multi-axis poses, known loads."""
    station, h = run.case.station, run.scenario.held_out
    seed = station.sensors.seed + h.noise_seed_offset
    run_h = run.measure("held_out", station, run.held_q, h.samples, seed, "held-out poses")
    held_rows = _evaluate(run.geometry, run_h, idents)
    entry["noise_seeds"]["held_out"] = run_h.noise_seed
    entry["held_out"] = {"poses": held_rows, "summary": _held_out_summary(held_rows, idents), "loads": []}
    for i, name in enumerate(run.loads):
        run_l, rows = run.measure_load(
            station, name, h.load_samples, seed + 1 + i, idents, timer=f"load_{name}", label=name
        )
        for r, u in zip(rows, held_rows, strict=False):
            # Model-free: loaded minus unloaded raw G f at the same pose (different seeds).
            effect = np.asarray(r["raw_mean"]) - np.asarray(u["raw_mean"])
            se = np.hypot(np.asarray(r["standard_error"]), np.asarray(u["standard_error"]))
            r["load_effect"] = effect
            r["load_effect_z"] = (effect - np.asarray(r["expected_wrench"])) / np.maximum(se, 1e-300)
        _add_z(rows, idents)
        payload = run.payloads[name]
        entry["held_out"]["loads"].append(
            {
                "name": name,
                "mass": payload.mass,
                "point": list(payload.barycenter),
                "noise_seed": run_l.noise_seed,
                "poses": rows,
                "summary": _held_out_summary(rows, idents),
            }
        )
    _add_z(held_rows, idents)


def _noise_free(run: _CaseRun, entry: dict) -> dict:
    """4. Noise-free: the same poses and loads, the sensors' noise off; returns both models' identifications."""
    scenario, geometry, case = run.scenario, run.geometry, run.case
    n_cal, m, n_held = scenario.calibration.n_poses, len(run.sweeps), len(run.held_q)
    nf_station = station_override(case.station, scenario.noise_free.station, field="noise_free.station")
    ns, seed = scenario.noise_free.samples, case.station.sensors.seed
    run_nf = run.measure(
        "noise_free", nf_station, np.vstack([run.cal_q, run.sweep_q, run.held_q]), ns, seed, "noise-free"
    )
    nf_idents = _identify_both(geometry, pose_means(geometry, run_nf.subset(range(n_cal))))
    nf_rows = _evaluate(geometry, run_nf.subset(range(n_cal, n_cal + m)), nf_idents)
    sweep_rows = entry["per_pose"]
    for r, s in zip(sweep_rows, nf_rows, strict=True):
        r["noise_free"] = {kind: s[kind] for kind in MODELS}
    named = [{**s, "name": r["name"]} for r, s in zip(sweep_rows, nf_rows, strict=True)]
    entry["worst"]["noise_free"] = _worst(named, (scenario.force_ratio_target, scenario.torque_ratio_target))
    # Without noise what remains of the pose is the encoders' quantisation: FK of the readings vs the
    # plant's true pose, and the weight times that tilt error, the size of force error it makes.
    d = np.array([r["pose_estimated"] for r in nf_rows]) - run_nf.true_poses[n_cal : n_cal + m]
    tilt_max = np.max(np.linalg.norm(d[:, 4:], axis=1))
    entry["noise_free"] = {
        "station_overrides": scenario.noise_free.station,
        "samples": ns,
        "calibration": {kind: identification_summary(nf_idents[kind], nf_station) for kind in MODELS},
        "calibration_residuals": _calibration_residuals(nf_idents),
        "pose_error": {
            "translation_max": float(np.max(np.linalg.norm(d[:, :3], axis=1))),
            "tilt_max": float(tilt_max),
            "yaw_max": float(np.max(np.abs(d[:, 3]))),
            "weight_times_tilt_max": float(entry["calibration"]["paper"]["true_weight"] * tilt_max),
        },
    }
    if case.held_out:
        held_nf = _evaluate(geometry, run_nf.subset(range(n_cal + m, n_cal + m + n_held)), nf_idents)
        entry["noise_free"]["held_out"] = _held_out_summary(held_nf, nf_idents, noisy=False)
        entry["noise_free"]["loads"] = []
        for name in run.loads:
            _, rows = run.measure_load(
                nf_station, name, ns, seed, nf_idents, timer=f"noise_free_load_{name}", label=f"noise-free {name}"
            )
            entry["noise_free"]["loads"].append(
                {"name": name, "summary": _held_out_summary(rows, nf_idents, noisy=False)}
            )
    return nf_idents


def cases_of(scenario: GravityModelsScenario) -> list[_Case]:
    out = []
    for key in scenario.configurations:
        label = key.replace("_", " ")
        out.append(_Case(key, label, key, configuration_station(scenario, key), held_out=True))
    ab = scenario.as_built_case
    if ab.enabled:
        base = configuration_station(scenario, ab.configuration)
        station = station_override(base, ab.station, field="as_built_case.station")
        label = f"as built, {ab.configuration.replace('_', ' ')}"
        out.append(_Case("as_built", label, ab.configuration, station, held_out=False))
    return out


# --------------------------------------------------------------------------- the experiment


def run_gravity_models(scenario: GravityModelsScenario, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run the comparison; write the output folder when ``output_dir`` is given.

    Returns:
        The summary (also written as ``summary.json``).

    Raises:
        SpftInputError: the core has no extended gravity model, or the data cannot identify a model.
    """
    for kind in MODELS:
        check_gravity_model_available(kind, field="gravity model")
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    cases = cases_of(scenario)
    say(
        f"spft experiment gravity-models: paper vs extended gravity model, {len(cases)} cases"
        f" ({', '.join(c.label for c in cases)})" + (", each also noise-free" if scenario.noise_free.enabled else "")
    )
    entries, files = [], []
    for case in cases:
        try:
            entry, case_files = _run_case(scenario, case, say)
        except ValueError as e:
            raise SpftInputError(" ".join(str(e).split()), field="calibration") from None
        entries.append(entry)
        files.append(case_files)
        nw = entry["worst"]["noisy"]
        line = (
            f"  [{case.label}] worst |F error| paper {nw['paper']['force']:.2f} N, extended"
            f" {nw['extended']['force']:.2f} N (ratio {nw['force_ratio']:.3f}); worst torque paper"
            f" {nw['paper']['torque']:.2f}, extended {nw['extended']['torque']:.2f} N·m"
            f" (ratio {nw['torque_ratio']:.3f})"
        )
        if "noise_free" in entry["worst"]:
            nf = entry["worst"]["noise_free"]
            line += f"; noise-free ratios {nf['force_ratio']:.4f} / {nf['torque_ratio']:.4f}"
        say(line)
    _compare_as_built(entries)
    summary = _summary(scenario, source, entries, wall0)
    if output_dir is not None:
        _write(output_dir, summary, files)
    return summary


def _compare_as_built(entries: list[dict]) -> None:
    """How much the as-built offsets change each model's sweep errors (same poses and seeds as its base case)."""
    by_key = {e["key"]: e for e in entries}
    ab = by_key.get("as_built")
    if ab is None or "offsets" not in ab or ab["configuration"] not in by_key:
        return
    base = by_key[ab["configuration"]]
    ab["offsets"]["change_from_nominal"] = {
        kind: {
            "force": float(
                max(
                    np.linalg.norm(np.asarray(a[kind]["error"][:3]) - np.asarray(b[kind]["error"][:3]))
                    for a, b in zip(ab["per_pose"], base["per_pose"], strict=True)
                )
            ),
            "torque": float(
                max(
                    np.max(np.abs(np.asarray(a[kind]["error"][3:]) - np.asarray(b[kind]["error"][3:])))
                    for a, b in zip(ab["per_pose"], base["per_pose"], strict=True)
                )
            ),
        }
        for kind in MODELS
    }


def _summary(scenario: GravityModelsScenario, source: str, entries: list[dict], wall0: float) -> dict:
    headline = {
        "force_ratio_target": scenario.force_ratio_target,
        "torque_ratio_target": scenario.torque_ratio_target,
        "cases": {},
    }
    for e in entries:
        row = {"label": e["label"]}
        for run in ("noisy", "noise_free"):
            if run in e["worst"]:
                w = e["worst"][run]
                row[run] = {
                    "paper_force": w["paper"]["force"],
                    "extended_force": w["extended"]["force"],
                    "force_ratio": w["force_ratio"],
                    "force_target_met": w["force_target_met"],
                    "paper_torque": w["paper"]["torque"],
                    "extended_torque": w["extended"]["torque"],
                    "torque_ratio": w["torque_ratio"],
                    "torque_target_met": w["torque_target_met"],
                }
        ext_noise = e["noise"]["noise_only"]["extended"]
        row["extended_noise_only_worst_force_median"] = ext_noise["worst_force_median"]
        row["extended_noise_only_worst_torque_median"] = ext_noise["worst_torque_median"]
        if "held_out" in e:
            row["held_out_max_z_extended"] = max(
                [e["held_out"]["summary"]["extended"]["max_z_force"]]
                + [ld["summary"]["extended"]["max_z_force"] for ld in e["held_out"]["loads"]]
            )
        headline["cases"][e["key"]] = row
    s = scenario
    return {
        "experiment": EXPERIMENT,
        "title": "Gravity models side by side: the paper's and the extended (static and held out)",
        "units": "SI (m, rad, N, N*m); paper units only in the Markdown",
        "models": list(MODELS),
        "scenario": {
            "source": source,
            "samples": s.samples,
            "axes": list(s.axes),
            "configurations": list(s.configurations),
            "ranges": {
                key: {
                    "translation_range": getattr(s, key).translation_range,
                    "translation_step": getattr(s, key).translation_step,
                    "rotation_range": math.radians(getattr(s, key).rotation_range_deg),
                    "rotation_step": math.radians(getattr(s, key).rotation_step_deg),
                }
                for key in CONFIGURATIONS
            },
            "calibration": dataclasses.asdict(s.calibration),
            "motion": dataclasses.asdict(s.motion),
            "held_out": dataclasses.asdict(s.held_out),
            "noise_free": dataclasses.asdict(s.noise_free),
            "as_built_case": dataclasses.asdict(s.as_built_case),
            "noise_draws": s.noise_draws,
            "seed": s.seed,
        },
        "targets": {"force_ratio": s.force_ratio_target, "torque_ratio": s.torque_ratio_target},
        # The first case's station, for the report's parameter table; each case records its own.
        "station": entries[0]["station"],
        "paper": paper.PRECISION_MAP,
        "cases": entries,
        "headline": headline,
        "timing": {
            "wall_time_s": time.perf_counter() - wall0,
            "simulated_time_s": float(sum(sum(e["timing"]["simulated_time_s"].values()) for e in entries)),
        },
    }


def _write(output_dir, summary: dict, files: list[dict]) -> None:
    from spft_drake.experiments import gravity_models_plots as plots
    from spft_drake.experiments import gravity_models_report as report

    with OutputFolder(output_dir) as out:
        for entry, f in zip(summary["cases"], files, strict=True):
            key = entry["key"]
            _, _, idents = f["calibration"]
            for kind in MODELS:
                name = f"calibration_{key}_{kind}.yaml"
                save_calibration(out.path(name), idents[kind])
                out.files[name] = out.final / name
            header = ["pose", "axis", "value", "noise_floor_force"] + [f"{c}_standard_error" for c in COMPONENTS]
            for kind in MODELS:
                header += [f"{kind}_{c}_error" for c in COMPONENTS] + [f"{kind}_force_error_norm"]
                if "noise_free" in entry["worst"]:
                    header += [f"{kind}_noise_free_{c}_error" for c in COMPONENTS]
            rows = []
            for j, r in enumerate(entry["per_pose"]):
                row = [j, r["axis"], r["value"], r["noise_floor_force"], *r["standard_error"]]
                for kind in MODELS:
                    row += [*r[kind]["error"], r[kind]["force_error_norm"]]
                    if "noise_free" in r:
                        row += list(r["noise_free"][kind]["error"])
                rows.append(row)
            out.write_csv(f"per_pose_{key}.csv", header, rows)
            if "held_out" in entry:
                header = ["set", "pose", "noise_seed"] + [f"q_{a}" for a in POSE_AXES]
                header += [f"expected_{c}" for c in COMPONENTS] + [f"{c}_standard_error" for c in COMPONENTS]
                for kind in MODELS:
                    header += [f"{kind}_{c}_error" for c in COMPONENTS] + [f"{kind}_force_error_norm"]
                sets = [("unloaded", entry["noise_seeds"]["held_out"], entry["held_out"]["poses"])]
                sets += [(ld["name"], ld["noise_seed"], ld["poses"]) for ld in entry["held_out"]["loads"]]
                rows = []
                for name, seed, poses in sets:
                    for j, r in enumerate(poses):
                        row = [name, j, seed, *r["pose_estimated"], *r["expected_wrench"], *r["standard_error"]]
                        for kind in MODELS:
                            row += [*r[kind]["error"], r[kind]["force_error_norm"]]
                        rows.append(row)
                out.write_csv(f"held_out_{key}.csv", header, rows)
            out.save_figure(f"per_pose_{key}.png", plots.per_pose_figure(entry, summary["targets"]))
        out.save_figure("worst_pose.png", plots.worst_pose_figure(summary))
        if any("held_out" in e for e in summary["cases"]):
            out.save_figure("held_out.png", plots.held_out_figure(summary))
        out.write_summary(summary, report.markdown)
