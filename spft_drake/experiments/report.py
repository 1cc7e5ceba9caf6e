"""``spft report OUTDIR``: the experiments' summaries on one Markdown page.

Each subfolder of OUTDIR holding a ``summary.json`` with an ``experiment``
key is one section. ``SECTIONS`` maps that key to the module functions that
write its section and its rows of the overview table; an experiment added
later registers there (``register``), or, unregistered, is shown from the
``markdown`` entry of its summary. The page also states the simulated
platform's parameters (masses, as-built errors, sensor figures) so that a
reader can see why the numbers are what they are.
"""

import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from spft_drake.errors import SpftInputError
from spft_drake.experiments import (
    bandwidth_markdown,
    docking,
    gravity_models_report,
    kinematics,
    known_load,
    pose_count,
    precision_map,
    tolerance,
)
from spft_drake.experiments import markdown as md
from spft_drake.experiments.outputs import SUMMARY_JSON
from spft_drake.fileio import atomic_write_text

#: Name of the page written into OUTDIR.
REPORT_MD = "report.md"


@dataclass(frozen=True)
class Section:
    """How the report shows one kind of experiment.

    Attributes:
        markdown: ``(summary, figure_dir) -> str``: the section's body.
        headline_rows: ``summary -> [[quantity, paper, simulation], ...]`` for the overview.
        order: Sections are sorted by this, then by folder name.
    """

    markdown: Callable[[dict, str], str]
    headline_rows: Callable[[dict], list]
    order: int


SECTIONS: dict[str, Section] = {}


def register(experiment: str, section: Section) -> None:
    """Show summaries whose ``experiment`` is this key with these writers."""
    SECTIONS[experiment] = section


register(known_load.EXPERIMENT, Section(known_load.markdown, known_load.headline_rows, 10))
register(pose_count.EXPERIMENT, Section(pose_count.markdown, pose_count.headline_rows, 20))
register(precision_map.EXPERIMENT, Section(precision_map.markdown, precision_map.headline_rows, 30))
register(
    gravity_models_report.EXPERIMENT, Section(gravity_models_report.markdown, gravity_models_report.headline_rows, 40)
)

register(kinematics.EXPERIMENT, Section(kinematics.markdown, kinematics.headline_rows, 50))
register(tolerance.EXPERIMENT, Section(tolerance.markdown, tolerance.headline_rows, 60))
register(docking.EXPERIMENT, Section(docking.markdown, docking.headline_rows, 70))
register(bandwidth_markdown.EXPERIMENT, Section(bandwidth_markdown.markdown, bandwidth_markdown.headline_rows, 80))

#: The folders ``spft experiment ...`` writes by default, for the "not run" note.
EXPECTED_FOLDERS = (
    "known-load",
    "pose-count",
    "precision-map",
    "precision-map-fixtures",
    "gravity-models",
    "kinematics",
    "tolerance",
    "docking",
    "bandwidth",
)


def find_summaries(outdir: Path) -> list[tuple[str, dict]]:
    """(folder name, summary) of each experiment output in OUTDIR's subfolders, in report order.

    Raises:
        SpftInputError: OUTDIR missing, a summary that does not parse, or none found.
    """
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise SpftInputError("no such folder", path=outdir)
    found = []
    for sub in sorted(p for p in outdir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        path = sub / SUMMARY_JSON
        if not path.is_file():
            continue
        try:
            summary = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise SpftInputError(f"not a readable summary: {' '.join(str(e).split())}", path=path)
        if not isinstance(summary, dict) or not isinstance(summary.get("experiment"), str):
            raise SpftInputError("not an experiment summary (no 'experiment' key)", path=path, field="experiment")
        found.append((sub.name, summary))
    if not found:
        raise SpftInputError(
            f"no experiment outputs: no subfolder holds a {SUMMARY_JSON} (run 'spft experiment ...' with -o"
            f" {outdir}/<name> first)",
            path=outdir,
        )
    big = 1 << 30
    found.sort(
        key=lambda item: (SECTIONS[item[1]["experiment"]].order if item[1]["experiment"] in SECTIONS else big, item[0])
    )
    return found


def _prefix_links(text: str, folder: str) -> str:
    """Make the relative links of a folder's own Markdown relative to OUTDIR."""
    return re.sub(r"\]\((?![a-z]+://|/|#)", f"]({folder}/", text)


def _parameters_table(items: list[tuple[str, dict]]) -> str:
    mm = 1e3

    def row(label, get):
        values = []
        for _, s in items:
            try:
                values.append(get(s["station"]))
            except (KeyError, TypeError):
                values.append("n/a")
        return [label, *values]

    def vec(v, scale=1.0, digits=3):
        return "[" + ", ".join(md.num(x * scale, digits) for x in v) + "]"

    rows = [
        row("gravity (m/s²)", lambda st: md.num(st["gravity"], 4)),
        row("fixtures", lambda st: "yes" if st["fixtures"] else "no"),
        row(
            "payloads on P",
            lambda st: ", ".join(f"{k} ({v['mass']:g} kg)" for k, v in st["payloads"].items()) or "none",
        ),
        row(
            "load hung after calibration",
            lambda st: ", ".join(f"{k} ({v['mass']:g} kg)" for k, v in st.get("hung_payloads", {}).items()) or "none",
        ),
        row(
            "calibrated rigid system: weight (N), barycenter (mm in P)",
            lambda st: f"{st['rigid_system']['weight']:.2f}, {vec(st['rigid_system']['barycenter'], mm, 4)}",
        ),
        row("platform mass (kg)", lambda st: md.num(st["platform"]["mass"], 6)),
        row("fixtures mass (kg)", lambda st: md.num(st["fixtures_body"]["mass"], 6) if st["fixtures"] else "—"),
        row(
            "legs: cylinder + rod (kg), six legs (kg)",
            lambda st: f"{st['legs']['cylinder_mass']:g} + {st['legs']['rod_mass']:g}, {st['legs']['total_mass']:g}",
        ),
        row("as-built joint-centre error std (mm)", lambda st: md.num(st["as_built"]["joint_centre_std"] * mm)),
        row(
            "as-built encoder offset std (mm), legs' mass std",
            lambda st: (
                f"{st['as_built'].get('encoder_offset_std', 0.0) * mm:g}, {st['as_built'].get('leg_mass_std', 0.0):g}"
            ),
        ),
        row(
            "as-built load-cell offset std (N), gain std",
            lambda st: f"{st['as_built']['load_cell_offset_std']:g}, {st['as_built']['load_cell_gain_std']:g}",
        ),
        row(
            "encoder resolution (mm), noise std (mm)",
            lambda st: f"{st['sensors']['encoder_resolution'] * mm:g}, {st['sensors']['encoder_noise_std'] * mm:g}",
        ),
        row(
            "load-cell noise std: per cell, common-mode (N)",
            lambda st: f"{st['sensors']['load_cell_noise_std']:g}, {st['sensors']['load_cell_common_noise_std']:g}",
        ),
        row("load-cell offsets (N)", lambda st: vec(st["sensors"]["load_cell_offset"])),
        row("load-cell gain errors", lambda st: vec(st["sensors"]["load_cell_gain_error"])),
        row(
            "sample rate (Hz), plant step (ms)",
            lambda st: f"{st['sensors']['sample_rate']:g}, {st['plant_time_step'] * mm:g}",
        ),
        row("leg PD gains kp (N/m), kd (N·s/m)", lambda st: f"{st['pd_gains']['kp']:g}, {st['pd_gains']['kd']:g}"),
    ]
    return md.table(["parameter", *[name for name, _ in items]], rows)


def build_report(outdir: Path) -> tuple[str, list[str]]:
    """The page's text and the folder names it shows."""
    items = find_summaries(outdir)
    overview, sections = [], []
    for folder, summary in items:
        kind = summary["experiment"]
        title = summary.get("title", kind)
        section = SECTIONS.get(kind)
        if section is not None:
            body = section.markdown(summary, folder)
            overview += [[f"{folder}", *r] for r in section.headline_rows(summary)]
        else:
            body = _prefix_links(summary.get("markdown", "(no Markdown in this summary)"), folder)
        wall = summary.get("timing", {}).get("wall_time_s")
        run = f"Folder `{folder}/`" + (f", run in {wall:.0f} s wall." if isinstance(wall, (int, float)) else ".")
        sections.append(f"## {title}\n\n{run}\n\n{body}")
    missing = [name for name in EXPECTED_FOLDERS if name not in {f for f, _ in items}]
    lines = [
        "# The paper's experiments on the simulated Stewart platform",
        "",
        'Wen et al., "Algorithm and experiments of six-dimensional force/torque dynamic measurements based on'
        ' a Stewart platform", Chinese Journal of Aeronautics, 2016, reproduced on the Drake station'
        " (`spft experiment ...`). The paper's numbers are its hardware's; the simulation's come from the"
        " platform described below. Paper units (N, N·mm, mm, deg) on this page; the summaries are in SI.",
        "The simulation was not tuned to match the paper, except the load-cell noise, which was derived"
        " from the paper's known-load scatter (`spft_drake/stations/noise_budget.py`).",
        "",
        "## Overview",
        "",
        md.table(["folder", "quantity", "paper", "simulation"], overview)
        if overview
        else "(no registered experiments)",
        "",
    ]
    if missing:
        lines += [f"Not run (no output folder here): {', '.join(missing)}.", ""]
    lines += [
        "## The simulated platform",
        "",
        "What each experiment ran on (from its summary). The paper's gravity model knows only the weight and"
        " barycenter of the moving rigid system; the legs' mass, the as-built errors and the sensor noise are"
        " what make the simulated numbers differ from an ideal sensor's, and the sections below say how much"
        " each explains.",
        "",
        _parameters_table(items),
        "",
        *[s.rstrip() + "\n" for s in sections],
    ]
    return "\n".join(lines).rstrip() + "\n", [f for f, _ in items]


def write_report(outdir: Path) -> tuple[Path, list[str]]:
    """Write OUTDIR/report.md (atomically); returns its path and the folders shown."""
    text, folders = build_report(Path(outdir))
    path = Path(outdir) / REPORT_MD
    try:
        atomic_write_text(path, text)
    except OSError as e:
        raise SpftInputError(f"cannot write file: {e.strerror}", path=path)
    return path, folders
