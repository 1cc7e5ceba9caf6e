"""``spft experiment bandwidth``: the sweep run, its summary, ``bode.png``, ``response.csv`` and the report's section.

``experiments.bandwidth`` holds the scenario and one run (``measure_point``);
this module runs the sweep on Dask, reads the figures off it per case and
axis (``core.frequency_response``) and sets the model's beside them
(``core.platform_modes``).
"""

import math
import time
from pathlib import Path

import numpy as np

from spft_drake.core.frequency_response import first_crossing, fitted_delay, log_peak
from spft_drake.core.platform_modes import PlatformModes, platform_modes
from spft_drake.experiments.bandwidth import (
    AXES,
    EXPERIMENT,
    BandwidthScenario,
    alignment_run,
    measure_point,
    moving_speed,
    task_arguments,
)
from spft_drake.experiments.bandwidth_markdown import bode_figure, markdown
from spft_drake.experiments.campaign import check_engine, run_campaign
from spft_drake.experiments.outputs import OutputFolder, station_parameters

#: Columns of ``response.csv``.
COLUMNS = [
    "case",
    "axis",
    "frequency",
    "periods",
    "samples",
    "gain",
    "phase_deg",
    "gain_std",
    "phase_std_deg",
    "static_gain",
    "static_phase_deg",
    "model_gain",
    "model_gain_continuous",
    "intention_off",
    "speed",
    "seed",
]
#: The error band whose first crossing is reported (10 %), and -3 dB.
ERROR_BAND = 0.1
MINUS_3DB = 10 ** (-3 / 20)
#: A crossing counts once the gain passes the level by more than this many sigma of its noise.
NOISE_SIGMAS = 2.0
#: The band (Hz, at most) of the moving case's headline errors: the operator's.
LOW_BAND_HZ = 10.0
#: Low-frequency points (Hz, at most) the pure delay is fitted over.
DELAY_FIT_MAX_FREQUENCY = 2.0


def model_of(run) -> PlatformModes:
    """The model (``core.platform_modes``) of the run's machine at its start pose."""
    m = run.machine
    return platform_modes(
        m.nominal,
        run.start_pose,
        m.mass,
        m.barycenter,
        m.rotational_inertia,
        m.multibody.leg.kp,
        m.multibody.leg.kd,
        own_inertia=m.leg_own_inertia,
    )


def run_bandwidth(
    scenario: BandwidthScenario,
    *,
    output_dir=None,
    source: str = "",
    engine: str = "local",
    workers: int | None = None,
    progress=None,
    progress_bar: bool = True,
) -> dict:
    """Run the sweep; write the output folder (also when some runs failed). Returns the summary."""
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    check_engine(engine)
    arguments, labels = task_arguments(scenario)
    say(
        f"spft experiment bandwidth: {len(scenario.cases())} cases x {len(scenario.axes)} axes x"
        f" {len(scenario.frequencies())} frequencies = {len(arguments)} runs, on {engine}"
    )
    run = run_campaign(
        measure_point, arguments, labels, engine=engine, workers=workers, say=say, progress_bar=progress_bar
    )
    rows = [o.result for o in run.outcomes if o.ok]
    for o in run.failed:
        say(f"  FAILED {o.label}: {o.error}")
    summary = summarise(scenario, rows, source)
    summary["failed"] = [{"label": o.label, "error": o.error, "details": o.details} for o in run.failed]
    summary["engine"] = {"engine": run.engine, "workers": run.workers, "dashboard": run.dashboard}
    summary["timing"] = {
        "wall_time_s": time.perf_counter() - wall0,
        "campaign_wall_time_s": run.wall_time,
        "task_wall_time_s": float(sum(r["wall_time"] for r in rows)),
        "simulated_time_s": float(sum(r["simulated_time"] for r in rows)),
    }
    if output_dir is not None:
        write_outputs(Path(output_dir), summary)
    return summary


def write_outputs(output_dir: Path, summary: dict) -> None:
    """``response.csv``, ``bode.png`` (when a run completed), ``summary.json`` and ``summary.md``, whole."""
    with OutputFolder(output_dir) as out:
        out.write_csv("response.csv", COLUMNS, [[r[c] for c in COLUMNS] for r in summary["points"]])
        if summary["points"]:
            out.save_figure("bode.png", bode_figure(summary))
        out.write_summary(summary, markdown)


def summarise(scenario: BandwidthScenario, rows: list, source: str = "") -> dict:
    """The summary of a sweep's runs: the points with the model's gains, per case and axis, the model."""
    run = alignment_run(scenario)
    model = model_of(run)
    h = run.station.plant_config.time_step
    point = run.operator_point
    points = sorted(rows, key=lambda r: (r["case"], AXES.index(r["axis"]), r["frequency"]))
    for r in points:
        k = AXES.index(r["axis"])
        r["model_gain"] = float(abs(model.response(r["frequency"], point, h)[k, k]))
        r["model_gain_continuous"] = float(abs(model.response(r["frequency"], point)[k, k]))
    f_n, _ = model.natural_frequencies()
    swept = scenario.frequencies()
    fine = np.geomspace(swept[0], swept[-1], 400) if swept.size > 1 else swept
    per_case = {
        case: {
            axis: _axis_figures(model, point, h, fine, [r for r in points if r["case"] == case and r["axis"] == axis])
            for axis in scenario.axes
        }
        for case in scenario.cases()
    }
    per_case = {c: {a: v for a, v in axes.items() if v is not None} for c, axes in per_case.items()}
    return {
        "experiment": EXPERIMENT,
        "title": "Dynamic accuracy: the frequency response of the estimated wrench",
        "source": source,
        "scenario": _scenario_record(scenario, run),
        "station": station_parameters(run.station),
        "model": {
            "natural_frequencies_hz": f_n,
            "damping_ratios": model.damping_ratios(),
            "rigid_only_natural_frequencies_hz": _rigid_only(run),
            "leg_stiffness_N_per_m": run.machine.multibody.leg.kp,
            "leg_damping_Ns_per_m": run.machine.multibody.leg.kd,
            "moving_mass_kg": run.machine.mass,
            "plant_time_step_s": h,
            "static_deflection_um_per_100N": _deflection(model, point),
        },
        "model_curves": _model_curves(model, point, h, fine[::4], scenario.axes),
        "points": points,
        "cases": per_case,
        "completed": len(rows),
        "headline": _headline(per_case, f_n),
    }


def _model_curves(model: PlatformModes, point, h: float, frequencies, axes) -> dict:
    """Per axis, the model's gain over ``frequencies``: as the plant steps it, and in continuous time."""
    curves = {"frequency": np.asarray(frequencies)}
    for axis in axes:
        k = AXES.index(axis)
        curves[axis] = {
            "gain": np.array([abs(model.response(f, point, h)[k, k]) for f in frequencies]),
            "gain_continuous": np.array([abs(model.response(f, point)[k, k]) for f in frequencies]),
        }
    return curves


def _rigid_only(run) -> np.ndarray:
    m = run.machine
    legs_off = platform_modes(
        m.nominal, run.start_pose, m.mass, m.barycenter, m.rotational_inertia, m.multibody.leg.kp, legs=False
    )
    return legs_off.natural_frequencies()[0]


def _deflection(model: PlatformModes, point) -> float:
    """The platform's largest displacement at the operator point under 100 N there, µm (``K^-1``)."""
    worst = 0.0
    for k in range(3):
        w = np.zeros(6)
        w[k] = 100.0
        w[3:] = np.cross(point, w[:3])
        x = np.linalg.solve(model.K, w)
        worst = max(worst, float(np.linalg.norm(x[:3] + np.cross(x[3:], point))))
    return worst * 1e6


def _axis_figures(model: PlatformModes, point, h: float, fine, rows: list) -> dict | None:
    """One case and axis: the low-frequency figures, the crossings, the peak, the delay, the model's agreement."""
    if not rows:
        return None
    k = AXES.index(rows[0]["axis"])
    f = np.array([r["frequency"] for r in rows])
    gain = np.array([r["gain"] for r in rows])
    static = np.array([r["static_gain"] for r in rows])
    # A crossing counts once the gain passes the level by more than the noise's 2 sigma.
    margin = NOISE_SIGMAS * np.array([r["gain_std"] for r in rows])
    static_margin = NOISE_SIGMAS * np.array([r["static_gain_std"] for r in rows])
    below_10 = f <= LOW_BAND_HZ
    low = rows[0]
    delay_rows = [r for r in rows if r["frequency"] <= DELAY_FIT_MAX_FREQUENCY] or rows[:1]
    delay = fitted_delay(
        [r["frequency"] for r in delay_rows],
        [math.radians(r["phase_deg"]) for r in delay_rows],
        [1.0 / max(math.radians(r["phase_std_deg"]), 1e-9) ** 2 for r in delay_rows],
    )
    model_fine = np.array([abs(model.response(x, point, h)[k, k]) for x in fine])
    model_fine_continuous = np.array([abs(model.response(x, point)[k, k]) for x in fine])
    peak_f, peak_g = log_peak(f, gain)
    model_peak_f, model_peak_g = log_peak(f, [r["model_gain"] for r in rows])
    ratio = gain / np.array([r["model_gain"] for r in rows])
    return {
        "low_frequency": low["frequency"],
        "low_gain": low["gain"],
        "low_phase_deg": low["phase_deg"],
        "low_gain_std": low["gain_std"],
        "low_phase_std_deg": low["phase_std_deg"],
        "low_within_noise": bool(
            abs(low["gain"] - 1.0) <= 3 * low["gain_std"] and abs(low["phase_deg"]) <= 3 * low["phase_std_deg"]
        ),
        "delay_s": delay,
        "error_10pct_hz": first_crossing(f, gain, band=ERROR_BAND, margin=margin),
        "minus_3db_hz": first_crossing(f, gain, below=MINUS_3DB, margin=margin),
        "static_error_10pct_hz": first_crossing(f, static, band=ERROR_BAND, margin=static_margin),
        "static_minus_3db_hz": first_crossing(f, static, below=MINUS_3DB, margin=static_margin),
        "max_error_below_10hz": float(np.max(np.abs(gain[below_10] - 1.0), initial=0.0)),
        "static_max_error_below_10hz": float(np.max(np.abs(static[below_10] - 1.0), initial=0.0)),
        "peak_hz": peak_f,
        "peak_gain": peak_g,
        "model_peak_hz_at_sweep": model_peak_f,
        "model_peak_gain_at_sweep": model_peak_g,
        "model_peak_hz": float(fine[int(np.argmax(model_fine))]),
        "model_peak_gain": float(np.max(model_fine)),
        "model_peak_hz_continuous": float(fine[int(np.argmax(model_fine_continuous))]),
        "model_peak_gain_continuous": float(np.max(model_fine_continuous)),
        "model_gain_ratio_max_deviation": float(np.max(np.abs(ratio - 1.0))),
    }


def _scenario_record(scenario: BandwidthScenario, run) -> dict:
    import dataclasses

    record = {
        "alignment_scenario": scenario.scenario,
        "alignment_overrides": scenario.alignment,
        "platform": run.station.platform,
        "payloads": list(run.station.payloads),
        "start_pose_offset": (np.asarray(run.start_pose) - run.home_pose).tolist(),
        "operator_point": run.operator_point.tolist(),
        "axes": list(scenario.axes),
        "frequencies_hz": scenario.frequencies().tolist(),
        "sweep": dataclasses.asdict(scenario.sweep),
        "held": dataclasses.asdict(scenario.held),
        "moving": dataclasses.asdict(scenario.moving),
        "seed": scenario.seed,
        "sample_rate_hz": run.station.sensors.sample_rate,
        "dynamic_compensation": run.scenario.estimator.dynamic_compensation.enabled,
    }
    if scenario.moving.enabled:
        record["moving_speed_m_per_s"] = moving_speed(scenario, run)
    return record


def _worst(per_case: dict, case: str, key: str, pick=min):
    values = [v[key] for v in per_case.get(case, {}).values() if v.get(key) is not None]
    return pick(values) if values else None


def _headline(per_case: dict, f_n) -> dict:
    held = per_case.get("held", {})
    low = [abs(v["low_gain"] - 1.0) for v in held.values()]
    return {
        "held_low_gain_error_max": max(low) if low else math.nan,
        "held_low_gain_std_max": max((v["low_gain_std"] for v in held.values()), default=math.nan),
        "held_low_phase_max_deg": max((abs(v["low_phase_deg"]) for v in held.values()), default=math.nan),
        "held_low_within_noise": all(v["low_within_noise"] for v in held.values()),
        "held_error_10pct_hz_min": _worst(per_case, "held", "error_10pct_hz"),
        "held_minus_3db_hz_min": _worst(per_case, "held", "minus_3db_hz"),
        "moving_error_10pct_hz_min": _worst(per_case, "moving", "error_10pct_hz"),
        "moving_static_error_10pct_hz_min": _worst(per_case, "moving", "static_error_10pct_hz"),
        "moving_max_error_below_10hz": _worst(per_case, "moving", "max_error_below_10hz", max),
        "moving_static_max_error_below_10hz": _worst(per_case, "moving", "static_max_error_below_10hz", max),
        "model_gain_deviation_max": _worst(per_case, "held", "model_gain_ratio_max_deviation", max),
        "first_natural_frequency_hz": float(f_n[0]),
    }
