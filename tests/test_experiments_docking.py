"""``spft experiment docking --quick``: the grid, its table and figure, the capture range, bad input."""

import csv
import json
from pathlib import Path

import pytest

from spft_drake.cli import main
from spft_drake.experiments.docking import _summary, load_docking_experiment

pytestmark = pytest.mark.sim

SCENARIO = Path(__file__).resolve().parents[1] / "diagrams" / "experiment_docking.yaml"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("docking") / "docking"
    code = main(["experiment", "docking", str(SCENARIO), "--quick", "--serial", "-o", str(out)])
    return code, out


def test_quick_writes_the_table_figure_and_summary(quick):
    code, out = quick
    assert code == 0
    for name in ("cells.csv", "runs.csv", "docking.png", "summary.json", "summary.md", "calibration.yaml"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["experiment"] == "docking" and summary["completed"] == 2 and not summary["failed"]
    with (out / "runs.csv").open() as f:
        runs = {round(float(r["lateral_mm"])): r for r in csv.DictReader(f)}
    # Aligned it seats; 16 mm across lands the tips on the bushings' faces: a jam.
    assert runs[0]["outcome"] == "seated"
    assert runs[16]["outcome"] == "jammed"
    limit = summary["scenario"]["contact_force_limit_N"]
    for r in runs.values():
        assert float(r["peak_contact_true_N"]) < limit
        assert r["limit_hit_true"] == "False"
    h = summary["headline"]
    assert h["capture_range_lateral_mm"] == {"0.000": 0.0}
    assert h["success_rate_inside"] == 1.0 and h["outside_jammed"] == 1 and h["outside_limit_hit"] == 0
    assert 0.0 < h["real_time_factor_mean"]
    assert "Capture range" in (out / "summary.md").read_text()


def test_the_capture_range_stops_at_the_first_cell_not_captured():
    scenario = load_docking_experiment(SCENARIO, overrides="{lateral: [0.0, 0.002, 0.004], angular: [0.0]}")

    class Run:
        failed, engine, workers, dashboard, wall_time = [], "serial", 1, None, 0.0

    def row(lat, seated, peak=40.0):
        return {
            "lateral_mm": lat,
            "angular_deg": 0.0,
            "seed": 1,
            "outcome": "seated" if seated else "jammed",
            "seated": seated,
            "peak_contact_true_N": peak,
            "time_to_seat_s": 10.0 if seated else None,
            "limit_hit_true": peak > 150.0,
            "real_time_factor": 1.0,
            "wall_time": 1.0,
            "simulated_time": 1.0,
        }

    from spft_drake.experiments.docking import docking_scenario

    alignment = docking_scenario(scenario)
    summary = _summary(scenario, alignment, Run(), [row(0.0, True), row(2.0, False), row(4.0, True)], "", 0.0)
    assert summary["headline"]["capture_range_lateral_mm"] == {"0.000": 0.0}
    # A cell that seats but presses past the limit is not captured either.
    summary = _summary(scenario, alignment, Run(), [row(0.0, True), row(2.0, True, 160.0), row(4.0, True)], "", 0.0)
    assert summary["headline"]["capture_range_lateral_mm"] == {"0.000": 0.0}
    assert summary["headline"]["outside_limit_hit"] == 1


@pytest.mark.parametrize(
    "overrides, field",
    [
        ("{lateral: []}", "lateral"),
        ("{angular: [0.5]}", "angular"),
        ("{seeds: 0}", "seeds"),
        ("{calibration: guessed}", "calibration"),
        ("{scenario: alignment.yaml}", None),
    ],
)
def test_bad_settings_are_one_line_and_exit_2(overrides, field, capsys, tmp_path):
    code = main(["experiment", "docking", str(SCENARIO), "--set", overrides, "-o", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    if field:
        assert field in err
    else:
        assert "does not dock" in err
    assert not (tmp_path / "x").exists()
