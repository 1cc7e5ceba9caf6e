"""``spft faults``: rehearse every fault class on the simulated station and tabulate what the safety layer did.

The matrix is one baseline run (no fault) and one run per fault case, from
the same scenario and seeds, so up to a fault's onset each run is the
baseline sample for sample. That gives each case its *observable onset*:
the first sample whose readings differ from the baseline's (for a drift,
the first check at which its error, low-passed as the monitor low-passes
the wrench, passes the ``drift_limit``, the size from which a drift
matters; a shove's onset is its start). A stuck encoder, for
instance, reads right until the true length leaves its quantum, and nothing
can see it before. Per case the row says whether it was detected, by which
check, the latency from the injected start and from the observable onset
(s and control periods), how long the set-point took to come to rest after
the stop, how far the set-point and the true platform moved after the
onset, and whether a workspace, stroke or limb-force limit was violated.

The gravity model is identified once (the scenario's calibration run, or
its file) and every run starts from it, so a case costs only the alignment
up to its fault and ``AFTER_ONSET`` seconds after.
"""

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from spft_drake.alignment.calibration_first import calibrated, without_faults
from spft_drake.alignment.resolved_run import resolve_run
from spft_drake.alignment.scenario import AlignmentScenario
from spft_drake.stations.faults import FaultSpec

#: Seconds simulated after the latest onset of a case.
AFTER_ONSET = 0.6
#: When the cases strike, after the operator's first push (s): the platform is moving by then.
STRIKE_AFTER_START = 1.0
#: How fast the skewed machine clock of the default case runs, s per s.
SKEW_RATE = 0.1


@dataclass
class FaultCase:
    """One row of the matrix: a name, the faults, the operator's start delay it needs (None: the scenario's).

    A case with a link fault runs on the hardware path (``spft simulate --hardware --in-process``).
    """

    name: str
    faults: list[FaultSpec] = field(default_factory=list)
    operator_start_delay: float | None = None

    @property
    def on_link(self) -> bool:
        """A fault of the machine link: run on the hardware station against the fake hardware."""
        return any(f.on_link for f in self.faults)


def default_cases(scenario: AlignmentScenario) -> list[FaultCase]:
    """One case per fault class of the simulated station, striking while the operator moves the platform.

    ``scenario`` must run from a calibration file (``calibrated``): its alignment starts at
    ``operator.start_delay``.
    """
    from spft_drake.stations.machine import resolve_machine
    from spft_drake.stations.stewart_station import resting_truth

    t = scenario.operator.start_delay + STRIKE_AFTER_START
    machine = resolve_machine(scenario.station)
    _, rest_forces = resting_truth(machine)
    clip = float(0.9 * abs(rest_forces[1]))  # limb 2 clips below the force it carries at rest
    handle = list(scenario.operator.handle_point)
    return [
        FaultCase("nan_encoder", [FaultSpec(kind="nan_reading", limb=3, start=t, sensor="encoder")]),
        FaultCase("nan_load_cell", [FaultSpec(kind="nan_reading", limb=5, start=t, sensor="load_cell")]),
        FaultCase("stuck_encoder", [FaultSpec(kind="stuck_encoder", limb=3, start=t)]),
        FaultCase("encoder_jump", [FaultSpec(kind="encoder_jump", limb=2, start=t, magnitude=0.002)]),
        FaultCase("pose_offset", [FaultSpec(kind="pose_offset", start=t, offset=[0.03, 0.0, 0.0, 0.0, 0.0, 0.0])]),
        FaultCase("load_cell_spike", [FaultSpec(kind="load_cell_spike", limb=4, start=t + 0.0023, magnitude=4000.0)]),
        FaultCase("load_cell_clip", [FaultSpec(kind="load_cell_clip", limb=2, start=t, magnitude=clip)]),
        # A drift while the platform holds still, before anyone pushes.
        FaultCase(
            "load_cell_drift",
            [FaultSpec(kind="load_cell_drift", limb=6, start=0.3, magnitude=20.0)],
            operator_start_delay=5.0,
        ),
        FaultCase(
            "shove",
            [FaultSpec(kind="shove", start=t, duration=0.3, magnitude=3000.0, direction=[1, 0, 0], point=handle)],
        ),
        # The machine link, played by the fake hardware.
        FaultCase("status_drop", [FaultSpec(kind="status_drop", start=t, duration=0.05)]),
        FaultCase("sequence_jump", [FaultSpec(kind="sequence_jump", start=t, magnitude=10)]),
        FaultCase("sequence_back", [FaultSpec(kind="sequence_back", start=t, magnitude=5)]),
        FaultCase("sequence_repeat", [FaultSpec(kind="sequence_repeat", start=t, duration=0.05)]),
        FaultCase("timestamp_back", [FaultSpec(kind="timestamp_back", start=t, magnitude=0.5)]),
        FaultCase("timestamp_skew", [FaultSpec(kind="timestamp_skew", start=t, magnitude=SKEW_RATE)]),
        FaultCase("limb_flag", [FaultSpec(kind="limb_flag", limb=4, start=t)]),
        FaultCase("saturation_flag", [FaultSpec(kind="saturation_flag", limb=2, start=t)]),
    ]


def _observable_onset(
    case: FaultCase, base, faulty, limits, check_period: float, max_clock_skew: float
) -> float | None:
    """The first sample time whose readings differ from the baseline's (a drift: by more than drift_limit)."""
    start = min(f.start for f in case.faults)
    sample_period, drift_limit, drift_alpha = limits.sample_period, limits.drift_limit, limits.drift_alpha
    if any(f.kind == "shove" for f in case.faults):
        return start
    if case.on_link:
        # Wrong at once, but a skewed clock: once its skew passes the watchdog's limit.
        skews = [f for f in case.faults if f.kind == "timestamp_skew"]
        return start + (max_clock_skew / skews[0].magnitude if skews else 0.0)
    tb, tf = base["t"], faulty["t"]
    n = min(len(tb), len(tf))
    a = np.hstack([base["lengths"][:n], base["forces"][:n]])
    b = np.hstack([faulty["lengths"][:n], faulty["forces"][:n]])
    diff = np.abs(b - a)
    diff[np.isnan(b) != np.isnan(a)] = np.inf
    diff = np.nan_to_num(diff, nan=0.0)
    # A limb log row at t shows the sample the sensors took one sample period before.
    taken = tb[:n] - sample_period
    error = diff.max(axis=1)
    if all(f.kind == "load_cell_drift" for f in case.faults):
        # A drift is wrong enough to matter once it passes the drift limit as the monitor sees it:
        # low-passed at its check ticks.
        error = _low_passed_at_checks(taken, error, drift_limit, check_period, drift_alpha)
        threshold = drift_limit
    else:
        threshold = 0.0
    wrong = np.flatnonzero((error > threshold) & (taken >= start - 1e-9))
    return round(float(taken[wrong[0]]), 9) if wrong.size else None


def _low_passed_at_checks(t, error, limit, period, alpha):
    """The monitor's low-pass of ``error`` (one step per check tick, zero-order hold between them)."""
    out = np.zeros_like(error)
    value = 0.0
    for k, (tk, e) in enumerate(zip(t, error, strict=True)):
        if abs(tk / period - round(tk / period)) < 1e-6:
            value += alpha * (e - value)
        out[k] = value
    return out


def _excursion(times, values, t0) -> tuple[float, float]:
    """Largest translation (m) and rotation (rad, of the angle vector) away from the value at t0."""
    k = np.flatnonzero(times >= t0 - 1e-9)
    if not k.size:
        return 0.0, 0.0
    v = values[k]
    return float(np.max(np.linalg.norm(v[:, :3] - v[0, :3], axis=1))), float(
        np.max(np.linalg.norm(v[:, 3:] - v[0, 3:], axis=1))
    )


def _limit_violations(run, result, after: float) -> list[str]:
    """Workspace, stroke and limb-force limits the true platform broke after ``after`` (``run``: a ``ResolvedRun``)."""
    from spft_drake.core.kinematics import inverse_kinematics

    scenario, machine = run.scenario, run.machine
    geometry = machine.nominal
    out = []
    t, q = result.logs["pose_true"]
    lo, hi = geometry.pose_bounds()
    k = t >= after
    if np.any(q[k] < lo - 1e-6) or np.any(q[k] > hi + 1e-6):
        out.append("workspace")
    lengths = inverse_kinematics(machine.as_built, q[k])
    if np.any(lengths < geometry.stroke.min_length) or np.any(lengths > geometry.stroke.max_length):
        out.append("stroke")
    if result.limb_log:
        # Healthy cells only: a faulty one reads what the fault makes it read.
        faulty = {
            f.limb - 1 for f in scenario.station.faults if f.kind.startswith("load_cell") or f.sensor == "load_cell"
        }
        forces = result.limb_log["forces"][result.limb_log["t"] >= after]
        healthy = [i for i in range(6) if i not in faulty]
        if forces.size and np.nanmax(np.abs(forces[:, healthy])) > geometry.ratings.limb_force:
            out.append("limb force")
    return out


def run_case(scenario, case: FaultCase, *, duration: float):
    """One run of the matrix: the scenario with the case's faults for ``duration`` s of alignment.

    Returns:
        (the run, resolved: a ``ResolvedRun``; its result).
    """
    from spft_drake.alignment.simulate import simulate

    operator = scenario.operator
    if case.operator_start_delay is not None:
        operator = dataclasses.replace(operator, start_delay=case.operator_start_delay)
    run = resolve_run(
        dataclasses.replace(
            scenario,
            station=dataclasses.replace(scenario.station, faults=list(case.faults)),
            operator=operator,
            max_alignment_time=duration,
            hold_after_aligned=AFTER_ONSET,
        )
    )
    if case.on_link:
        from spft_drake.alignment.hardware_run import run_on_hardware

        return run, run_on_hardware(run, in_process=True, progress=None)
    return run, simulate(run, output_dir=None, record=False, progress=None)


def fault_row(scenario, case: FaultCase, run, result, baseline) -> dict:
    """The matrix row of one case (see the module docstring)."""
    period = scenario.controller.period
    limits = run.monitor_limits(period)
    start = min(f.start for f in case.faults)
    onset = _observable_onset(
        case, baseline.limb_log, result.limb_log, limits, period, run.scenario.driver.watchdog.max_clock_skew
    )
    faults = result.summary.get("faults", [])
    first = faults[0] if faults else None
    row = {
        "case": case.name,
        "faults": [dataclasses.asdict(f) for f in case.faults],
        "start_s": start,
        "observable_onset_s": onset,
        "detected": first is not None,
        "detected_by": first["cause"] if first else None,
        "limb": first["limb"] if first else None,
        "shown_by_sample_s": round(first["time_s"], 9) if first else None,
        "detected_s": round(first["detected_s"], 9) if first else None,
    }
    if first is not None:
        # To the check that latched it: the controller's protective stop starts at that tick.
        row["latency_from_start_s"] = row["detected_s"] - start
        ref = onset if onset is not None else start
        row["latency_s"] = row["detected_s"] - ref
        row["latency_control_periods"] = row["latency_s"] / period
    # The stop this fault caused (on the hardware path the start-up's comes first).
    stops = [x for x in result.summary.get("stops", []) if x["start_s"] >= start - 1e-9]
    stop = stops[0] if stops else None
    row["stop_s"] = stop["start_s"] if stop else None
    row["setpoint_at_rest_after_stop_s"] = stop["rest_after_s"] if stop else None
    row["speed_at_stop_m_per_s"] = stop["speed_at_start_m_per_s"] if stop else None
    ref = onset if onset is not None else start
    tp, sp = result.logs["pose_setpoint"]
    row["setpoint_excursion_m"], row["setpoint_excursion_rad"] = _excursion(tp, sp, ref)
    tq, q = result.logs["pose_true"]
    row["true_excursion_m"], row["true_excursion_rad"] = _excursion(tq, q, ref)
    row["limit_violations"] = _limit_violations(run, result, ref)
    row["all_faults"] = [f["description"] for f in faults]
    return row


def run_fault_matrix(scenario, *, cases=None, folder: Path, progress=print) -> dict:
    """The baseline and every case (default: ``default_cases``; a scenario with ``station.faults``: those alone).

    Returns:
        ``{"baseline": {...}, "cases": [row, ...], "control_period_s": ...}``.
    """
    say = progress or (lambda _line: None)
    given = list(scenario.station.faults)
    scenario = dataclasses.replace(scenario, station=without_faults(scenario.station))
    scenario = calibrated(scenario, folder, say)
    if cases is None:
        cases = [FaultCase("scenario", given)] if given else default_cases(scenario)
    latest = max(max(f.start for f in c.faults) for c in cases if c.faults)
    duration = latest + AFTER_ONSET  # of alignment, which starts at the operator's delay: ample
    say(f"spft faults: baseline (no fault), {duration:.1f} s")
    # One baseline per operator start (a case that needs the platform at rest starts the operator later).
    baselines = {None: run_case(scenario, FaultCase("baseline"), duration=duration)[1]}
    out = {
        "control_period_s": scenario.controller.period,
        "baseline": {
            "faults": baselines[None].summary.get("faults", []),
            "stops": baselines[None].summary.get("stops", []),
            "false_alarms": len(baselines[None].summary.get("faults", [])),
        },
        "cases": [],
    }
    for case in cases:
        say(f"spft faults: {case.name}")
        delay = "hardware" if case.on_link else case.operator_start_delay
        if delay == "hardware" and delay not in baselines:
            baselines[delay] = run_case(scenario, _hardware_baseline(), duration=duration)[1]
            out["baseline"]["false_alarms"] += len(baselines[delay].summary.get("faults", []))
        if delay not in baselines:
            baselines[delay] = run_case(scenario, FaultCase("baseline", operator_start_delay=delay), duration=duration)[
                1
            ]
            out["baseline"]["false_alarms"] += len(baselines[delay].summary.get("faults", []))
        run, result = run_case(scenario, case, duration=duration)
        row = fault_row(scenario, case, run, result, baselines[delay])
        out["cases"].append(row)
        say("  " + _row_line(row))
    return out


def _hardware_baseline() -> FaultCase:
    """The fault-free run on the hardware path: a link fault that never strikes."""
    return FaultCase("baseline (hardware)", [FaultSpec(kind="limb_flag", start=1e6)])


def _row_line(row: dict) -> str:
    if not row["detected"]:
        return f"{row['case']}: NOT DETECTED"
    rest = row["setpoint_at_rest_after_stop_s"]
    return (
        f"{row['case']}: {row['detected_by']} (limb {row['limb'] or '-'}) after"
        f" {row['latency_control_periods']:.1f} control periods from its onset; set-point at rest"
        f" {'-' if rest is None else f'{rest * 1e3:.0f} ms'} after the stop; true excursion"
        f" {row['true_excursion_m'] * 1e3:.3f} mm; limits violated: {', '.join(row['limit_violations']) or 'none'}"
    )


def _cell(value, scale=1.0, fmt=".1f") -> str:
    if value is None:
        return "-"
    return format(value * scale, fmt)


def fault_report_markdown(report: dict) -> str:
    """The matrix as a Markdown table (ms and mm, for reading)."""
    period = report["control_period_s"]
    lines = [
        "# Fault matrix",
        "",
        f"Control period {period * 1e3:g} ms. Latency: from the observable onset (the first sample that differs"
        " from the fault-free baseline; a drift's: once its low-passed error passes the monitor's drift limit;"
        " a skewed clock's: once its skew passes the watchdog's limit) to the check that latched the fault,"
        " at which the controller's protective stop begins. Excursions after that onset. Link faults run on"
        " the hardware path against the fake hardware.",
        f"Baseline (no fault): {report['baseline']['false_alarms']} false alarms.",
        "",
        "| case | detected by | limb | latency (control periods) | latency from start (ms) | set-point at rest"
        " after stop (ms) | set-point excursion (mm) | true excursion (mm) | limits violated |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in report["cases"]:
        lines.append(
            "| "
            + " | ".join(
                [
                    row["case"],
                    row["detected_by"] or "**not detected**",
                    str(row["limb"] or "-"),
                    _cell(row.get("latency_control_periods"), 1.0, ".2f"),
                    _cell(row.get("latency_from_start_s"), 1e3, ".0f"),
                    _cell(row["setpoint_at_rest_after_stop_s"], 1e3, ".0f"),
                    _cell(row["setpoint_excursion_m"], 1e3, ".3f"),
                    _cell(row["true_excursion_m"], 1e3, ".3f"),
                    ", ".join(row["limit_violations"]) or "none",
                ]
            )
            + " |"
        )
    return "\n".join(lines) + "\n"


def write_fault_report(report: dict, folder: Path) -> dict:
    """``faults.json`` and ``faults.md`` in ``folder`` (each written whole)."""
    from spft_drake.fileio import atomic_write_json, atomic_write_text

    folder.mkdir(parents=True, exist_ok=True)
    paths = {"json": folder / "faults.json", "markdown": folder / "faults.md"}
    atomic_write_json(paths["json"], report)
    atomic_write_text(paths["markdown"], fault_report_markdown(report))
    return paths
