"""``spft experiment cooperative``: how much internal wrench placement errors leave, with and without the loop.

Each case moves one platform's base off its nominal pose, or mounts the
fixture that holds the component off its nominal frame, by one error along
one axis (or a seeded random error of all six): the component, rigid, is
then squeezed or twisted between the platforms. The case holds the
component still for ``hold_time`` with the internal-wrench loop off, then
on, and reads what the plant carries through the attachments (the truth):
the largest internal force and moment over the attachments at the end.
Then the scenario's alignment by hand, loop off and on (unless --quick):
the largest internal force while the hand pushes, against the push.
"""

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spft_drake.cooperative.run import run_cooperative
from spft_drake.cooperative.scenario import CooperativeRunScenario, load_cooperative_run, resolve_cooperative_run
from spft_drake.errors import SpftInputError
from spft_drake.experiments.outputs import OutputFolder
from spft_drake.experiments.scenario import load_laid_over
from spft_drake.schema import integer, number, raise_first_problem, vector

AXES = ("x", "y", "z", "alpha", "beta", "gamma")
KINDS = ("base", "fixture")


@dataclass
class CooperativeStudyScenario:
    """``diagrams/experiment_cooperative.yaml``.

    Attributes:
        scenario: The cooperative scenario (``diagrams/cooperative.yaml``), looked up beside this file, then
            among the shipped ``diagrams/``.
        platform: Which platform's base or fixture is off (its index in the cell).
        translation_errors: Errors along x, y, z (m), each a case.
        angle_errors: Errors about them (rad), each a case.
        kinds: "base", "fixture" or both.
        random_cases: Cases with all six errors drawn at once (uniform within the largest of each kind).
        seed: Their seed.
        hold_time: How long each case is held before the internal wrench is read (s).
        alignment: Also run the scenario's alignment by hand, loop off and on.
        quick: YAML overrides applied by ``--quick``.
    """

    scenario: str = "cooperative.yaml"
    platform: int = integer(1, ge=0, le=15)
    translation_errors: list[float] = vector([2.5e-4, 5e-4], min_length=0, gt=0.0, le=0.01, unit="m")
    angle_errors: list[float] = vector([1.75e-4, 3.5e-4], min_length=0, gt=0.0, le=0.01, unit="rad")
    kinds: list[str] = dataclasses.field(default_factory=lambda: list(KINDS))
    random_cases: int = integer(4, ge=0, le=1000)
    seed: int = integer(7, ge=0, le=2**32 - 1)
    hold_time: float = number(1.5, gt=0.0, le=60.0, unit="s")
    alignment: bool = True
    quick: str = ""


def load_cooperative_study(filename, *, quick: bool = False, overrides: str | None = None):
    """The study scenario and its cooperative run scenario (loaded, checked), or SpftInputError naming the field."""
    from spft_drake import DIAGRAMS_DIR
    from spft_drake.datafiles import find_data_file

    study, where = load_laid_over(
        CooperativeStudyScenario, filename, "cooperative study", quick=quick, overrides=overrides
    )
    raise_first_problem(study, path=where)
    if not study.kinds:
        raise SpftInputError(f"at least one of {', '.join(KINDS)}", path=where, field="kinds")
    for i, kind in enumerate(study.kinds):
        if kind not in KINDS:
            raise SpftInputError(f"a kind is one of {', '.join(KINDS)}, got {kind!r}", path=where, field=f"kinds[{i}]")
    folders = [] if filename is None else [Path(filename).resolve().parent]
    path = find_data_file(
        study.scenario, folders, DIAGRAMS_DIR, what="cooperative scenario", path=where, field="scenario"
    )
    run = load_cooperative_run(path)
    if study.platform >= len(run.names):
        raise SpftInputError(
            f"the cell has {len(run.names)} platforms (0 to {len(run.names) - 1}), got {study.platform}",
            path=where,
            field="platform",
        )
    return study, run


def cases(study: CooperativeStudyScenario) -> list[tuple[str, str, np.ndarray]]:
    """(kind, label, the 6-vector error) of every case."""
    out = []
    for kind in study.kinds:
        for axis, sizes in ((a, study.translation_errors) for a in range(3)):
            out += [(kind, f"{AXES[axis]} {e * 1e3:g} mm", _unit(axis) * e) for e in sizes]
        for axis, sizes in ((a, study.angle_errors) for a in range(3, 6)):
            out += [(kind, f"{AXES[axis]} {math.degrees(e):.3g} deg", _unit(axis) * e) for e in sizes]
    rng = np.random.default_rng(study.seed)
    scale = np.array([max(study.translation_errors, default=0.0)] * 3 + [max(study.angle_errors, default=0.0)] * 3)
    for k in range(study.random_cases):
        kind = study.kinds[k % len(study.kinds)]
        out.append((kind, f"random {k + 1}", rng.uniform(-1, 1, 6) * scale))
    return out


def _unit(axis: int) -> np.ndarray:
    u = np.zeros(6)
    u[axis] = 1.0
    return u


def _with_error(run, platform: int, kind: str, error) -> CooperativeRunScenario:
    """The run's scenario (its cell's files resolved) with one platform's base or fixture off by ``error``."""
    scenario = dataclasses.replace(run.scenario, cell=run.cell.scenario)
    placed = scenario.cell.platforms[platform]
    field = "base_pose_error" if kind == "base" else "fixture_error"
    platforms = list(scenario.cell.platforms)
    platforms[platform] = dataclasses.replace(placed, **{field: [float(v) for v in error]})
    return dataclasses.replace(scenario, cell=dataclasses.replace(scenario.cell, platforms=platforms))


def _held_case(run, study, kind, error) -> dict:
    """The internal wrench at the end of ``hold_time`` with the component held still, loop off and on."""
    scenario = _with_error(run, study.platform, kind, error)
    scenario = dataclasses.replace(
        scenario,
        operator=dataclasses.replace(scenario.operator, start_delay=1e4),
        max_alignment_time=study.hold_time,
    )
    case_run = resolve_cooperative_run(scenario)
    row = {}
    for loop, tag in ((False, "off"), (True, "on")):
        _, internal = run_cooperative(case_run, internal_loop=loop).logs["internal_wrench_true"]
        last = internal[-1].reshape(-1, 6)
        row[f"force_{tag}_N"] = float(np.linalg.norm(last[:, :3], axis=1).max())
        row[f"moment_{tag}_Nm"] = float(np.linalg.norm(last[:, 3:], axis=1).max())
    return row


def run_cooperative_study(study, run, *, output_dir=None, source: str = "", progress=None) -> dict:
    """Run every case (and the alignment); write the output folder. Returns the summary."""
    say = progress or (lambda _line: None)
    wall0 = time.perf_counter()
    rows = []
    all_cases = cases(study)
    say(f"spft experiment cooperative: {len(all_cases)} placement cases, each held {study.hold_time:g} s, loop off/on")
    for kind, label, error in all_cases:
        row = {"kind": kind, "case": label, **{f"error_{a}": float(e) for a, e in zip(AXES, error, strict=True)}}
        row.update(_held_case(run, study, kind, error))
        row["force_left_fraction"] = row["force_on_N"] / row["force_off_N"] if row["force_off_N"] > 0 else math.nan
        say(
            f"  {kind} {label}: {row['force_off_N']:.1f} N, {row['moment_off_Nm']:.1f} N m without the loop;"
            f" {row['force_on_N']:.2f} N, {row['moment_on_Nm']:.2f} N m with it"
        )
        rows.append(row)
    alignment = {}
    if study.alignment:
        for loop, tag in ((False, "off"), (True, "on")):
            s = run_cooperative(run, internal_loop=loop).summary
            alignment[tag] = {
                k: s[k]
                for k in (
                    "reason",
                    "t_end_s",
                    "final_position_error_m",
                    "final_orientation_error_rad",
                    "max_push_N",
                    "max_internal_force_while_pushing_N",
                )
            }
            say(
                f"  alignment, loop {tag}: {s['reason']}, internal force at most"
                f" {s['max_internal_force_while_pushing_N']:.1f} N while pushing {s['max_push_N']:.1f} N"
            )
    summary = _summary(study, rows, alignment, source, time.perf_counter() - wall0)
    if output_dir is not None:
        with OutputFolder(output_dir) as out:
            header = list(rows[0]) if rows else ["kind", "case"]
            out.write_csv("cases.csv", header, [[r[h] for h in header] for r in rows])
            out.write_summary(summary, markdown)
    return summary


def _summary(study, rows, alignment, source, wall) -> dict:
    worst_off = max(rows, key=lambda r: r["force_off_N"], default=None)
    return {
        "experiment": "cooperative",
        "title": "Two platforms, one component: the internal wrench of placement errors",
        "scenario": source,
        "cases": rows,
        "alignment": alignment,
        "headline": {
            "cases": len(rows),
            "worst_case": None if worst_off is None else f"{worst_off['kind']} {worst_off['case']}",
            "worst_force_off_N": None if worst_off is None else worst_off["force_off_N"],
            "worst_force_on_N": None if worst_off is None else worst_off["force_on_N"],
            "largest_force_on_N": max((r["force_on_N"] for r in rows), default=None),
            "largest_fraction_left": max((r["force_left_fraction"] for r in rows), default=None),
        },
        "timing": {"wall_time_s": wall},
        "settings": {"hold_time_s": study.hold_time, "platform": study.platform},
    }


def markdown(summary: dict) -> str:
    """The study's section: one line per case, then the alignment."""
    lines = [
        f"Each case held {summary['settings']['hold_time_s']:g} s; the largest internal force and moment over"
        " the attachments at the end (the plant's truth), without and with the internal-wrench loop.",
        "",
        "| kind | case | force off (N) | moment off (N m) | force on (N) | moment on (N m) | left |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in summary["cases"]:
        lines.append(
            f"| {r['kind']} | {r['case']} | {r['force_off_N']:.1f} | {r['moment_off_Nm']:.1f} |"
            f" {r['force_on_N']:.2f} | {r['moment_on_Nm']:.2f} | {100 * r['force_left_fraction']:.2f} % |"
        )
    for tag, a in summary["alignment"].items():
        lines.append("")
        lines.append(
            f"Alignment by hand, loop {tag}: {a['reason']} at {a['t_end_s']:.2f} s,"
            f" {a['final_position_error_m'] * 1e3:.3f} mm and {math.degrees(a['final_orientation_error_rad']):.4f} deg"
            f" from the target; internal force at most {a['max_internal_force_while_pushing_N']:.1f} N while the"
            f" hand pushed at most {a['max_push_N']:.1f} N."
        )
    return "\n".join(lines) + "\n"
