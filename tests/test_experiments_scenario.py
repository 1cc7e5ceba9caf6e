"""Experiment scenarios: the files load, --quick and the fixtures variant apply, bad input names file and field."""

import pytest

from spft_drake.cli import main
from spft_drake.errors import SpftInputError
from spft_drake.experiments.outputs import OutputFolder
from spft_drake.experiments.scenario import (
    KNOWN_LOAD_SCENARIO,
    POSE_COUNT_SCENARIO,
    PRECISION_MAP_FIXTURES,
    PRECISION_MAP_SCENARIO,
    KnownLoadScenario,
    PoseCountScenario,
    PrecisionMapScenario,
    load_experiment_scenario,
)


def test_default_files_are_the_papers_settings():
    kl = load_experiment_scenario(KnownLoadScenario, KNOWN_LOAD_SCENARIO)
    assert kl.station.gravity == 10.0 and kl.calibration.n_poses == 18 and kl.samples == 1000
    assert kl.load == "known_load_15kg" and kl.station.sensors.load_cell_noise_std == pytest.approx(4.939)
    pc = load_experiment_scenario(PoseCountScenario, POSE_COUNT_SCENARIO)
    assert (pc.min_poses, pc.max_poses, pc.samples_per_pose, pc.validation_poses) == (3, 24, 200, 50)
    pm = load_experiment_scenario(PrecisionMapScenario, PRECISION_MAP_SCENARIO)
    assert (pm.translation_range, pm.rotation_range_deg, pm.samples, pm.load) == (0.04, 5.0, 500, "")
    assert pm.station.gravity is None and not pm.station.fixtures
    fx = load_experiment_scenario(PrecisionMapScenario, PRECISION_MAP_SCENARIO, extra_files=[PRECISION_MAP_FIXTURES])
    assert fx.station.fixtures and (fx.translation_range, fx.rotation_range_deg) == (0.03, 3.0)
    assert fx.translation_step == 0.01 and fx.samples == 500


def test_quick_and_overrides():
    kl = load_experiment_scenario(KnownLoadScenario, KNOWN_LOAD_SCENARIO, quick=True, overrides="samples: 77")
    assert kl.calibration.n_poses < 18 and kl.samples == 77 and kl.station.gravity == 10.0


@pytest.mark.parametrize(
    "overrides, field",
    [
        ("samples: 1", "samples"),
        ("station: {gravity: -1.0}", "station.gravity"),
        ("load: no_such_load", "load"),
        ("calibration: {n_poses: 2}", "calibration.n_poses"),
        ("motion: {max_speed: 0.0}", "motion.max_speed"),
        ("pose_offset: [0.2, 0, 0, 0, 0, 0]", "pose_offset"),
        ("station: {sensors: {load_cell_noise_std: -1.0}}", "station.sensors.load_cell_noise_std"),
    ],
)
def test_out_of_range_names_the_field(overrides, field):
    with pytest.raises(SpftInputError) as e:
        load_experiment_scenario(KnownLoadScenario, KNOWN_LOAD_SCENARIO, overrides=overrides)
    assert e.value.field == field and "experiment_known_load.yaml" in e.value.path


@pytest.mark.parametrize(
    "overrides, field",
    [
        ("translation_range: 0.08", "translation_range"),
        ("rotation_step_deg: 9.0", "rotation_step_deg"),
        ("axes: [x, q]", "axes"),
        ("gravity_model: fancy", "gravity_model"),
    ],
)
def test_precision_map_ranges(overrides, field):
    with pytest.raises(SpftInputError, match="accepted") as e:
        load_experiment_scenario(PrecisionMapScenario, PRECISION_MAP_SCENARIO, overrides=overrides)
    assert e.value.field == field


def test_pose_count_ranges():
    with pytest.raises(SpftInputError) as e:
        load_experiment_scenario(PoseCountScenario, POSE_COUNT_SCENARIO, overrides="max_poses: 80")
    assert e.value.field == "calibration_pool"  # the pool must hold max_poses
    with pytest.raises(SpftInputError) as e:
        load_experiment_scenario(PoseCountScenario, POSE_COUNT_SCENARIO, overrides="min_poses: 2")
    assert e.value.field == "min_poses"


def test_bad_files(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("samples: [1, 2\n")
    with pytest.raises(SpftInputError, match="not a valid KnownLoadScenario") as e:
        load_experiment_scenario(KnownLoadScenario, bad)
    assert e.value.path == str(bad)
    bad.write_text("no_such_key: 1\n")
    with pytest.raises(SpftInputError, match="no_such_key"):
        load_experiment_scenario(KnownLoadScenario, bad)
    with pytest.raises(SpftInputError, match="no such file"):
        load_experiment_scenario(KnownLoadScenario, tmp_path / "missing.yaml")


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    out = tmp_path / "kl"
    code = main(["experiment", "known-load", "--set", "samples: 1", "-o", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "field 'samples'" in err[0] and "accepted range" in err[0]
    assert not out.exists()
    assert main(["experiment"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_output_folder_is_written_whole(tmp_path):
    target = tmp_path / "out"
    with OutputFolder(target) as out:
        out.write_text("a.txt", "old")
    assert (target / "a.txt").read_text() == "old"
    # A failure part-way leaves the old folder as it was, and no temporary folder.
    with pytest.raises(RuntimeError):
        with OutputFolder(target) as out:
            out.write_text("a.txt", "new")
            raise RuntimeError("interrupted")
    assert (target / "a.txt").read_text() == "old"
    with OutputFolder(target) as out:
        out.write_text("b.txt", "new")
    assert not (target / "a.txt").exists() and (target / "b.txt").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    (tmp_path / "file").write_text("x")
    with pytest.raises(SpftInputError, match="not a folder"):
        OutputFolder(tmp_path / "file")
