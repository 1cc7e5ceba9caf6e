"""The shipped data (models/, diagrams/, lcmtypes/ as package data) and where a scenario's names are looked up.

A scenario's relative names resolve beside the scenario file first, then among
the shipped files (``spft_drake.datafiles``); ``spft scenario list/show`` copies
a shipped one out. The wheel itself is tested by ``.ci/wheel_test.sh``
(``make wheel-test``).
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest
import yaml

import spft_drake
from spft_drake import DIAGRAMS_DIR, MODELS_DIR, REPO_ROOT, data_dir
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.scenario import base_chain
from spft_drake.cli import main
from spft_drake.core.geometry import load_platform
from spft_drake.core.gravity import GravityModel, save_calibration
from spft_drake.errors import SpftInputError

PYPROJECT = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())


def test_the_data_folders_are_the_checkouts():
    assert MODELS_DIR.resolve() == (REPO_ROOT / "models").resolve()
    assert DIAGRAMS_DIR.resolve() == (REPO_ROOT / "diagrams").resolve()
    assert (MODELS_DIR / "reference_platform.yaml").is_file()
    assert (DIAGRAMS_DIR / "alignment.yaml").is_file()
    assert sorted(p.name for p in data_dir("lcmtypes").glob("*.lcm")) == ["stewart_command.lcm", "stewart_status.lcm"]


def test_every_package_and_data_file_is_shipped():
    setup = PYPROJECT["tool"]["setuptools"]
    package = Path(spft_drake.__file__).parent
    found = {".".join(p.parent.relative_to(package.parent).parts) for p in package.rglob("__init__.py")}
    found -= {n for n in found if "__pycache__" in n}
    listed = set(setup["packages"])
    assert found <= listed, f"packages missing from [tool.setuptools] packages: {sorted(found - listed)}"
    mapped = setup["package-dir"]
    assert listed - found == set(mapped)
    for name, folder in mapped.items():
        assert (REPO_ROOT / folder / "__init__.py").is_file()
        globs = setup["package-data"][name]
        shipped = {p for g in globs for p in (REPO_ROOT / folder).glob(g)}
        kept = {p for p in (REPO_ROOT / folder).rglob("*") if p.is_file() and p.suffix not in (".py", ".pyc")}
        assert kept <= shipped, f"{folder}: not in package-data: {sorted(str(p) for p in kept - shipped)}"


def _scenario(folder: Path, text: str, name: str = "mine.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def test_a_base_not_beside_the_scenario_is_the_shipped_one(tmp_path):
    mine = _scenario(tmp_path, "base: alignment.yaml\nmax_alignment_time: 7\n")
    assert base_chain(mine) == [(DIAGRAMS_DIR / "alignment.yaml").resolve(), mine]
    docking = _scenario(tmp_path, "base: docking.yaml\n", "dock.yaml")
    assert base_chain(docking)[:2] == [(DIAGRAMS_DIR / n).resolve() for n in ("alignment.yaml", "docking.yaml")]


def test_a_base_beside_the_scenario_wins(tmp_path):
    _scenario(tmp_path, (DIAGRAMS_DIR / "alignment.yaml").read_text() + "max_alignment_time: 9\n", "alignment.yaml")
    mine = _scenario(tmp_path, "base: alignment.yaml\n")
    assert base_chain(mine) == [(tmp_path / "alignment.yaml").resolve(), mine]
    assert load_alignment_scenario(mine).max_alignment_time == 9


def test_a_missing_base_names_the_field_and_where_it_looked(tmp_path):
    mine = _scenario(tmp_path, "base: no_such_base.yaml\n")
    with pytest.raises(SpftInputError, match="no such base scenario") as e:
        base_chain(mine)
    assert e.value.path == str(mine) and e.value.field == "base"
    assert str(tmp_path) in str(e.value) and str(DIAGRAMS_DIR) in str(e.value)


def test_the_station_files_resolve_beside_the_scenario_then_shipped(tmp_path):
    mine = _scenario(tmp_path, "base: alignment.yaml\nstation: {platform: reference_platform.yaml}\n")
    assert load_alignment_scenario(mine).station.platform == "reference_platform.yaml"  # the shipped one, as written
    platform = yaml.safe_load((MODELS_DIR / "reference_platform.yaml").read_text())
    platform["name"] = "my_platform"
    (tmp_path / "reference_platform.yaml").write_text(yaml.safe_dump(platform))
    scenario = load_alignment_scenario(mine)
    assert scenario.station.platform == str((tmp_path / "reference_platform.yaml").resolve())
    assert load_platform(scenario.station.platform).name == "my_platform"
    with pytest.raises(SpftInputError, match="no such platform file") as e:
        load_alignment_scenario(mine, overrides="station: {platform: nope.yaml}")
    assert e.value.field == "station.platform"
    assert str(tmp_path) in str(e.value) and str(MODELS_DIR) in str(e.value)


def test_a_calibration_file_beside_the_scenario(tmp_path):
    mine = _scenario(tmp_path, "base: alignment.yaml\ncalibration: {run: false, file: cal.yaml}\n")
    with pytest.raises(SpftInputError, match="no such calibration file") as e:
        load_alignment_scenario(mine)
    assert e.value.field == "calibration.file"
    assert str(tmp_path) in str(e.value) and str(DIAGRAMS_DIR) in str(e.value)
    save_calibration(tmp_path / "cal.yaml", GravityModel(weight=1000.0, barycenter=np.array([0.0, 0.0, 0.3])))
    assert load_alignment_scenario(mine).calibration.file == str((tmp_path / "cal.yaml").resolve())


def test_a_copied_platform_file_finds_its_multibody_data_among_the_shipped(tmp_path):
    copy = tmp_path / "compact.yaml"
    copy.write_text((MODELS_DIR / "examples" / "compact_hexapod.yaml").read_text())
    assert Path(load_platform(copy).multibody) == MODELS_DIR / "examples" / "compact_hexapod_multibody.yaml"
    (tmp_path / "compact_hexapod_multibody.yaml").write_text(
        (MODELS_DIR / "examples" / "compact_hexapod_multibody.yaml").read_text()
    )
    assert Path(load_platform(copy).multibody) == (tmp_path / "compact_hexapod_multibody.yaml").resolve()


def test_scenario_list_names_every_shipped_file(capsys):
    assert main(["scenario", "list"]) == 0
    out = capsys.readouterr().out
    for name in ("alignment.yaml", "docking.yaml", "station.yaml", "models/reference_platform.yaml"):
        assert f"  {name} " in out
    assert "models/examples/compact_hexapod.yaml" in out


def test_scenario_show_prints_or_writes_a_shipped_file(tmp_path, capsys):
    assert main(["scenario", "show", "alignment.yaml"]) == 0
    assert capsys.readouterr().out == (DIAGRAMS_DIR / "alignment.yaml").read_text()
    out = tmp_path / "p.yaml"
    assert main(["scenario", "show", "reference_platform.yaml", "-o", str(out)]) == 0
    assert out.read_text() == (MODELS_DIR / "reference_platform.yaml").read_text()
    assert main(["scenario", "show", "models/multibody.yaml", "-o", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["scenario", "show", "models/multibody.yaml", "-o", str(out), "--force"]) == 0
    assert out.read_text() == (MODELS_DIR / "multibody.yaml").read_text()
    capsys.readouterr()
    assert main(["scenario", "show", "nope.yaml"]) == 2
    err = capsys.readouterr().err
    assert "nope.yaml" in err and "alignment.yaml" in err and err.count("\n") == 1


def test_a_copied_scenario_runs_from_its_own_folder(tmp_path):
    mine = tmp_path / "mine.yaml"
    assert main(["scenario", "show", "docking.yaml", "-o", str(mine)]) == 0
    scenario = load_alignment_scenario(mine)
    assert scenario.docking.enabled and scenario.station.mating == "mating_fixture.yaml"


def test_the_version_is_stated_once_and_copied_faithfully(capsys):
    project = PYPROJECT["project"]
    assert "version" not in project and project["dynamic"] == ["version"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "spft_drake.__version__"}
    assert project["license"] == "BSD-3-Clause" and (REPO_ROOT / "LICENSE").is_file()
    assert yaml.safe_load((REPO_ROOT / "CITATION.cff").read_text())["version"] == spft_drake.__version__
    assert f"## [{spft_drake.__version__}]" in (REPO_ROOT / "CHANGELOG.md").read_text()
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"spft {spft_drake.__version__}"
