"""``spft experiment cooperative`` (issue 36): placement errors' internal wrench, with and without the loop.

Checked against the legs' stiffness: a base off by d along the component
squeezes it with (kp G G^T)_xx d / 2 (each platform gives half), and the
loop must take nearly all of it away.
"""

import csv
import json

import pytest

from spft_drake.cli import main
from spft_drake.cooperative.scenario import load_cooperative_run
from spft_drake.core.wrench import screw_matrix

pytestmark = pytest.mark.sim


def test_the_study_gives_each_placement_errors_internal_wrench_with_and_without_the_loop(tmp_path, capsys):
    out = tmp_path / "study"
    overrides = "angle_errors: []\nhold_time: 1.0\n"
    assert main(["experiment", "cooperative", "--quick", "--set", overrides, "-o", str(out)]) == 0
    assert "cooperative: 3 cases" in capsys.readouterr().out
    rows = list(csv.DictReader((out / "cases.csv").read_text().splitlines()))
    assert [r["case"] for r in rows] == ["x 0.5 mm", "y 0.5 mm", "z 0.5 mm"]
    run = load_cooperative_run()
    geometry = run.geometries[0]
    kp = run.cell.machines[0].multibody.leg.kp
    G = screw_matrix(geometry, geometry.home_pose)
    squeeze = kp * (G @ G.T)[0, 0] * 0.5e-3 / 2
    x = rows[0]
    assert float(x["force_off_N"]) == pytest.approx(squeeze, rel=0.02)
    for r in rows:
        assert float(r["force_off_N"]) > 300.0
        assert float(r["force_on_N"]) < 0.02 * float(r["force_off_N"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["headline"]["worst_case"] == "base x 0.5 mm"
    assert "| base | x 0.5 mm |" in (out / "summary.md").read_text()


def test_a_bad_study_scenario_names_the_field(tmp_path, capsys):
    assert main(["experiment", "cooperative", "--set", "platform: 5", "-o", str(tmp_path / "o")]) == 2
    assert "platform" in capsys.readouterr().err
    assert main(["experiment", "cooperative", "--set", "kinds: [floor]", "-o", str(tmp_path / "o")]) == 2
    assert "kinds[0]" in capsys.readouterr().err
    assert main(["experiment", "cooperative", "--set", "kinds: []", "-o", str(tmp_path / "o")]) == 2
    assert "kinds" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
