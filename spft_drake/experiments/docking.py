"""``spft experiment docking``: docking over a grid of misalignments and seeds.

Each cell of the grid is a lateral misalignment (across the insertion axis)
and a tilt (about an axis across it) the operator brings the component to
the entry with; each cell runs ``seeds`` docking runs, seed ``seed + k``
drawing the directions of both (``DockingOperatorConfig``). A run is the
docking scenario (``diagrams/docking.yaml``) through ``simulate``, the
estimator, the docking law and the contact in the plant. Per cell the table
gives the success rate (seated), the runs that jammed, the peak true contact
force and the median time to seat.

The gravity model is identified once (the docking scenario's calibration
run; ``calibration: design`` takes the design data's model instead, what
``--quick`` does) and every run starts at the entry with it. The runs are
Dask tasks (``campaign.run_campaign``), as the tolerance campaign's.

The capture range reported is, per tilt, the largest lateral misalignment up
to which every cell seats in at least ``success_target`` of its runs with no
run's true contact force past the docking limit.
"""

import dataclasses
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spft_drake import DIAGRAMS_DIR
from spft_drake.datafiles import beside
from spft_drake.errors import SpftInputError
from spft_drake.experiments import markdown as md
from spft_drake.experiments.campaign import check_engine, run_campaign
from spft_drake.experiments.outputs import OutputFolder
from spft_drake.schema import choice, integer, number, raise_first_problem

EXPERIMENT = "docking"

#: Columns of ``runs.csv``.
RUN_COLUMNS = [
    "lateral_mm",
    "angular_deg",
    "seed",
    "outcome",
    "seated",
    "final_depth_mm",
    "time_to_seat_s",
    "peak_contact_true_N",
    "rms_contact_true_N",
    "peak_contact_seen_N",
    "jams",
    "limit_hit_true",
    "faults",
    "real_time_factor",
]
#: Columns of ``cells.csv``.
CELL_COLUMNS = [
    "lateral_mm",
    "angular_deg",
    "runs",
    "seated",
    "jammed",
    "success_rate",
    "peak_contact_true_N",
    "median_time_to_seat_s",
    "captured",
]


@dataclass
class DockingExperimentScenario:
    """``spft experiment docking``: see the module docstring.

    Attributes:
        scenario: The docking scenario (an alignment scenario file: absolute, or looked up beside this
            file, then among the shipped ``diagrams/``).
        lateral: The grid's lateral misalignments, m.
        angular: The grid's tilts, rad.
        seeds: Runs per cell.
        seed: Run k of a cell uses seed ``seed + k``.
        calibration: ``identified``: one calibration run of the docking scenario, then every run
            starts from its model; ``design``: the design data's model (no calibration run).
        success_target: A cell is captured when at least this fraction of its runs seat (and none
            passes the contact force limit).
        quick: YAML overrides applied by ``--quick``.
    """

    scenario: str = "docking.yaml"
    lateral: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.002, 0.004, 0.006])
    angular: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0044])
    seeds: int = integer(3, ge=1, le=10000)
    seed: int = integer(100, ge=0, le=2**31 - 1)
    calibration: str = choice("identified", ("identified", "design"))
    success_target: float = number(0.95, gt=0.0, le=1.0)
    quick: str = ""


def load_docking_experiment(filename, *, quick: bool = False, overrides: str | None = None):
    """The experiment's scenario: defaults, the file, ``quick`` when asked, then ``--set``.

    Raises:
        SpftInputError: naming the file and field.
    """
    from spft_drake.experiments.scenario import load_laid_over

    scenario, where = load_laid_over(
        DockingExperimentScenario, filename, "docking experiment", quick=quick, overrides=overrides
    )
    folders = [] if filename is None else [Path(filename).resolve().parent]
    name = beside(scenario.scenario, folders, DIAGRAMS_DIR, what="docking scenario", path=where, field="scenario")
    scenario = dataclasses.replace(scenario, scenario=name)
    raise_first_problem(scenario, path=where)
    for name, values, hi in (("lateral", scenario.lateral, 0.05), ("angular", scenario.angular, 0.2)):
        if not values or not all(isinstance(v, (int, float)) and 0.0 <= v <= hi for v in values):
            raise SpftInputError(f"{values!r}: give one or more values in [0, {hi:g}]", path=where, field=name)
    docking_scenario(scenario)  # the docking scenario loads and validates
    return scenario


def _scenario_path(scenario: DockingExperimentScenario) -> Path:
    path = Path(scenario.scenario)
    return path if path.is_absolute() else DIAGRAMS_DIR / path


def docking_scenario(scenario: DockingExperimentScenario):
    """The docking (alignment) scenario the runs start from; SpftInputError unless it docks."""
    from spft_drake.alignment.resolved_run import load_alignment_scenario

    alignment = load_alignment_scenario(_scenario_path(scenario))
    if not alignment.docking.enabled:
        raise SpftInputError("the scenario does not dock (docking.enabled is false)", path=_scenario_path(scenario))
    return alignment


def run_case(argument) -> dict:
    """One run (a Dask task): ``(scenario YAML text, calibration YAML text, lateral m, angular rad, seed)``.

    The scenario crosses the wire as text, as the tolerance campaign's (its plant configuration is a
    pydrake object, which does not pickle); so does the gravity model (a worker may run elsewhere).

    Returns:
        The run's row of figures (``RUN_COLUMNS`` and its timing).
    """
    from pydrake.common.yaml import yaml_load_typed

    from spft_drake.alignment.scenario import AlignmentScenario
    from spft_drake.alignment.simulate import simulate

    text, calibration_text, lateral, angular, seed = argument
    alignment = yaml_load_typed(schema=AlignmentScenario, data=text)
    operator = dataclasses.replace(
        alignment.docking_operator, lateral_misalignment=lateral, angular_misalignment=angular, seed=seed
    )
    with tempfile.TemporaryDirectory() as folder:
        # The model travels as text: a worker may run on another machine.
        path = Path(folder) / "calibration.yaml"
        path.write_text(calibration_text)
        run = dataclasses.replace(
            alignment,
            docking_operator=operator,
            calibration=dataclasses.replace(alignment.calibration, run=False, file=str(path)),
        )
        result = simulate(run, output_dir=None, record=False, progress=None)
    d, s = result.summary["docking"], result.summary
    return {
        "lateral_mm": lateral * 1e3,
        "angular_deg": math.degrees(angular),
        "seed": seed,
        "outcome": d["outcome"],
        "seated": d["seated"],
        "final_depth_mm": d["final_depth_mm"],
        "time_to_seat_s": d["time_to_seat_s"],
        "peak_contact_true_N": d["peak_contact_force_true_N"],
        "rms_contact_true_N": d["rms_contact_force_true_N"],
        "peak_contact_seen_N": d["peak_contact_force_seen_N"],
        "jams": d["jams"],
        "limit_hit_true": d["limit_hit_true"],
        "faults": len(s.get("faults") or []),
        "real_time_factor": s["real_time_factor"],
        "simulated_time": s["simulated_time_s"],
        "wall_time": s["wall_time_s"],
    }


def run_docking(
    scenario: DockingExperimentScenario,
    *,
    output_dir=None,
    source: str = "",
    engine: str = "local",
    workers: int | None = None,
    progress=None,
    progress_bar: bool = True,
) -> dict:
    """Run the grid; write the output folder (also when some runs failed). Returns the summary."""
    from spft_drake.alignment.calibration_first import calibrated, design_calibrated

    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    check_engine(engine)
    alignment = docking_scenario(scenario)
    with tempfile.TemporaryDirectory() as folder:
        if scenario.calibration == "design":
            alignment = design_calibrated(alignment, Path(folder))
        else:
            alignment = calibrated(alignment, Path(folder), say)
        calibration_text = Path(alignment.calibration.file).read_text()
    from pydrake.common.yaml import yaml_dump_typed

    text = yaml_dump_typed(alignment)
    cells = [(lat, ang) for ang in scenario.angular for lat in scenario.lateral]
    arguments, labels = [], []
    for lat, ang in cells:
        for k in range(scenario.seeds):
            arguments.append((text, calibration_text, float(lat), float(ang), scenario.seed + k))
            labels.append(f"lateral {lat * 1e3:g} mm tilt {math.degrees(ang):.2f} deg seed {scenario.seed + k}")
    say(f"spft experiment docking: {len(cells)} cells x {scenario.seeds} seeds = {len(arguments)} runs, on {engine}")
    run = run_campaign(run_case, arguments, labels, engine=engine, workers=workers, say=say, progress_bar=progress_bar)
    rows = [o.result for o in run.outcomes if o.ok]
    summary = _summary(scenario, alignment, run, rows, source, time.perf_counter() - wall0)
    for o in run.failed:
        say(f"  FAILED {o.label}: {o.error}")
    if output_dir is not None:
        with OutputFolder(output_dir) as out:
            out.write_text("calibration.yaml", calibration_text)
            out.write_csv("runs.csv", RUN_COLUMNS, [[r[c] for c in RUN_COLUMNS] for r in rows])
            out.write_csv("cells.csv", CELL_COLUMNS, [[c[k] for k in CELL_COLUMNS] for c in summary["cells"]])
            if rows:
                out.save_figure("docking.png", _figure(summary))
            out.write_summary(summary, markdown)
    return summary


def _cell(scenario, limit: float, lat: float, ang: float, rows: list) -> dict:
    mine = [
        r
        for r in rows
        if math.isclose(r["lateral_mm"], lat * 1e3) and math.isclose(r["angular_deg"], math.degrees(ang))
    ]
    seated = [r for r in mine if r["seated"]]
    rate = len(seated) / len(mine) if mine else math.nan
    peak = max((r["peak_contact_true_N"] for r in mine), default=math.nan)
    times = [r["time_to_seat_s"] for r in seated if r["time_to_seat_s"] is not None]
    return {
        "lateral_mm": lat * 1e3,
        "angular_deg": math.degrees(ang),
        "runs": len(mine),
        "seated": len(seated),
        "jammed": sum(r["outcome"] == "jammed" for r in mine),
        "success_rate": rate,
        "peak_contact_true_N": peak,
        "median_time_to_seat_s": float(np.median(times)) if times else math.nan,
        "captured": bool(mine and rate >= scenario.success_target and peak <= limit),
    }


def _summary(scenario, alignment, run, rows: list, source: str, wall: float) -> dict:
    limit = alignment.docking.contact_force_limit
    cells = [_cell(scenario, limit, lat, ang, rows) for ang in scenario.angular for lat in scenario.lateral]
    capture = {}
    for ang in scenario.angular:
        reach = None
        for lat in sorted(scenario.lateral):
            cell = next(
                c
                for c in cells
                if math.isclose(c["lateral_mm"], lat * 1e3) and math.isclose(c["angular_deg"], math.degrees(ang))
            )
            if not cell["captured"]:
                break
            reach = lat * 1e3
        capture[f"{math.degrees(ang):.3f}"] = reach
    inside = [c for c in cells if c["captured"]]
    inside_runs = [
        r
        for r in rows
        if any(
            math.isclose(r["lateral_mm"], c["lateral_mm"]) and math.isclose(r["angular_deg"], c["angular_deg"])
            for c in inside
        )
    ]
    outside_runs = [r for r in rows if r not in inside_runs]
    rt = [r["real_time_factor"] for r in rows]
    return {
        "experiment": EXPERIMENT,
        "title": "Docking with contact over a grid of misalignments",
        "source": source,
        "scenario": {
            "docking_scenario": scenario.scenario,
            "lateral_mm": [v * 1e3 for v in scenario.lateral],
            "angular_deg": [math.degrees(v) for v in scenario.angular],
            "seeds": scenario.seeds,
            "seed": scenario.seed,
            "calibration": scenario.calibration,
            "success_target": scenario.success_target,
            "contact_force_limit_N": limit,
            "contact_force_target_N": alignment.docking.contact_force_target,
            "push_N": alignment.docking_operator.push_force,
        },
        "cells": cells,
        "failed": [{"label": o.label, "error": o.error, "details": o.details} for o in run.failed],
        "completed": len(rows),
        "headline": {
            # Per tilt (deg, as text): the largest lateral misalignment (mm) every cell up to which is captured.
            "capture_range_lateral_mm": capture,
            "success_rate_inside": (float(np.mean([r["seated"] for r in inside_runs])) if inside_runs else math.nan),
            "peak_contact_inside_N": max((r["peak_contact_true_N"] for r in inside_runs), default=math.nan),
            "limit_hit_inside": any(r["limit_hit_true"] for r in inside_runs),
            "outside_runs": len(outside_runs),
            "outside_jammed": sum(r["outcome"] == "jammed" for r in outside_runs),
            "outside_limit_hit": sum(bool(r["limit_hit_true"]) for r in outside_runs),
            "real_time_factor_mean": float(np.mean(rt)) if rt else math.nan,
            "real_time_factor_min": float(np.min(rt)) if rt else math.nan,
        },
        "engine": {"engine": run.engine, "workers": run.workers, "dashboard": run.dashboard},
        "timing": {
            "wall_time_s": wall,
            "campaign_wall_time_s": run.wall_time,
            "task_wall_time_s": float(sum(r["wall_time"] for r in rows)),
            "simulated_time_s": float(sum(r["simulated_time"] for r in rows)),
        },
    }


def _figure(summary: dict):
    import matplotlib.pyplot as plt

    lat = summary["scenario"]["lateral_mm"]
    ang = summary["scenario"]["angular_deg"]
    rate = np.full((len(ang), len(lat)), np.nan)
    peak = np.full_like(rate, np.nan)
    for c in summary["cells"]:
        i = min(range(len(ang)), key=lambda k: abs(ang[k] - c["angular_deg"]))
        j = min(range(len(lat)), key=lambda k: abs(lat[k] - c["lateral_mm"]))
        rate[i, j], peak[i, j] = c["success_rate"], c["peak_contact_true_N"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 1.6 + 0.6 * len(ang) + 1.5))
    limit = summary["scenario"]["contact_force_limit_N"]
    for ax, values, title, vmax, fmt in (
        (axes[0], rate * 100, "seated (% of runs)", 100.0, "{:.0f}"),
        (
            axes[1],
            peak,
            f"peak true contact force (N; limit {limit:g})",
            max(limit, np.nanmax(peak) if np.any(np.isfinite(peak)) else limit),
            "{:.0f}",
        ),
    ):
        im = ax.imshow(values, origin="lower", aspect="auto", vmin=0.0, vmax=vmax, cmap="viridis")
        ax.set_xticks(range(len(lat)), [f"{v:g}" for v in lat])
        ax.set_yticks(range(len(ang)), [f"{v:.2f}" for v in ang])
        ax.set_xlabel("lateral misalignment (mm)")
        ax.set_title(title)
        for i in range(len(ang)):
            for j in range(len(lat)):
                if np.isfinite(values[i, j]):
                    ax.text(j, i, fmt.format(values[i, j]), ha="center", va="center", color="w", fontsize=9)
        fig.colorbar(im, ax=ax)
    axes[0].set_ylabel("tilt (deg)")
    fig.suptitle(f"docking: {summary['scenario']['seeds']} seeded runs per cell")
    fig.tight_layout()
    return fig


def markdown(summary: dict, figure_dir: str = "") -> str:
    """The experiment's section: the table per cell, the capture range, the figures that matter."""
    s, h = summary, summary["headline"]
    rows = [
        [
            md.fixed(c["lateral_mm"], 1),
            md.fixed(c["angular_deg"], 2),
            f"{c['seated']}/{c['runs']}",
            str(c["jammed"]),
            md.fixed(c["peak_contact_true_N"], 1),
            md.fixed(c["median_time_to_seat_s"], 1),
            "yes" if c["captured"] else "no",
        ]
        for c in s["cells"]
    ]
    capture = ", ".join(
        f"{float(k):.2f} deg: {'none' if v is None else format(v, 'g') + ' mm'}"
        for k, v in h["capture_range_lateral_mm"].items()
    )
    text = [
        f"Docking from `{s['scenario']['docking_scenario']}`: the operator brings the component to the entry with a"
        " lateral misalignment and a tilt (directions seeded) and pushes"
        f" {s['scenario']['push_N']:g} N along the insertion axis; the docking law keeps the contact force near"
        f" {s['scenario']['contact_force_target_N']:g} N and below {s['scenario']['contact_force_limit_N']:g} N."
        f" {s['scenario']['seeds']} runs per cell; gravity model: {s['scenario']['calibration']}.",
        "",
        md.table(
            [
                "lateral (mm)",
                "tilt (deg)",
                "seated",
                "jammed",
                "peak true contact (N)",
                "median time to seat (s)",
                "captured",
            ],
            rows,
        ),
        "",
        f"Capture range (largest lateral misalignment seated in {100 * s['scenario']['success_target']:g} % of runs"
        f" with no limit hit, per tilt): {capture}. Inside it {100 * h['success_rate_inside']:.0f} % of the runs"
        f" seated, peak true contact force {h['peak_contact_inside_N']:.1f} N. Outside it {h['outside_jammed']} of"
        f" {h['outside_runs']} runs stopped jammed, {h['outside_limit_hit']} passed the limit.",
        "",
        f"Real-time factor of a docking run: {h['real_time_factor_mean']:.2f} on average (slowest"
        f" {h['real_time_factor_min']:.2f}); ran on {s['engine']['engine']} ({s['engine']['workers']} workers) in"
        f" {s['timing']['campaign_wall_time_s']:.0f} s.",
    ]
    if s["failed"]:
        text += ["", f"**{len(s['failed'])} runs failed** and are left out:"] + [
            f"- {f['label']}: {f['error']}" for f in s["failed"]
        ]
    text += ["", md.figure(md.join_path(figure_dir, "docking.png"), "Success rate and peak contact force per cell")]
    return "\n".join(text)


def headline_rows(summary: dict) -> list[list[str]]:
    """Rows [quantity, paper, simulation] of the report's overview."""
    h = summary["headline"]
    return [
        [
            "docking: seated inside the capture range, peak contact force",
            "not in the paper",
            f"{100 * h['success_rate_inside']:.0f} %, {h['peak_contact_inside_N']:.0f} N",
        ]
    ]
