"""``spft report OUTDIR``: gathers what the experiments wrote, with the platform's parameters."""

import json
import re

import pytest

from spft_drake.cli import main
from spft_drake.experiments.report import REPORT_MD

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def outdir(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    small = "calibration: {n_poses: 4, samples_per_pose: 30}"
    assert (
        main(["experiment", "known-load", "--quick", "--set", f"{small}\nsamples: 100", "-o", str(root / "known-load")])
        == 0
    )
    assert (
        main(
            [
                "experiment",
                "precision-map",
                "--quick",
                "--set",
                f"{small}\naxes: [z]",
                "-o",
                str(root / "precision-map"),
            ]
        )
        == 0
    )
    # An experiment the report does not know: shown from its summary's Markdown.
    other = root / "zz-other"
    other.mkdir()
    (other / "fig.png").write_bytes(b"")
    (other / "summary.json").write_text(
        json.dumps({"experiment": "other", "title": "Another study", "markdown": "Result 42. ![a figure](fig.png)"})
    )
    (root / "not-an-experiment").mkdir()
    return root


def test_report_gathers_sections(outdir, capsys):
    assert main(["report", str(outdir)]) == 0
    assert "3 sections" in capsys.readouterr().out
    text = (outdir / REPORT_MD).read_text()
    titles = re.findall(r"^## (.+)$", text, flags=re.M)
    assert titles[:2] == ["Overview", "The simulated platform"]
    assert (
        titles[2].startswith("Known load") and titles[3].startswith("Precision across") and titles[4] == "Another study"
    )
    # Figures linked relative to OUTDIR, and they exist.
    for link in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (outdir / link).is_file(), link
    assert "zz-other/fig.png" in text and "Result 42." in text
    # The platform's parameters and the paper beside the simulation.
    for needle in (
        "legs: cylinder + rod",
        "load-cell noise std",
        "as-built joint-centre",
        "0.329",
        "60 N at x = -40 mm",
    ):
        assert needle in text, needle
    assert (
        "Not run (no output folder here): pose-count, precision-map-fixtures, gravity-models, kinematics, tolerance,"
        " docking, bandwidth." in text
    )


def test_report_bad_input(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert main(["report", str(tmp_path)]) == 2  # no experiment outputs
    broken = tmp_path / "known-load"
    broken.mkdir()
    (broken / "summary.json").write_text("{not json")
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "summary.json" in err[2]
    assert not (tmp_path / REPORT_MD).exists()
