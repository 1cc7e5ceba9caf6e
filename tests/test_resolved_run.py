"""The run description (``alignment.resolved_run``): a scenario resolved once, for the builder and the runners."""

import dataclasses

import numpy as np
import pytest

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.resolved_run import ResolvedRun, as_run, load_alignment_scenario, load_run, resolve_run
from spft_drake.errors import SpftInputError
from spft_drake.stations import machine as machine_module


@pytest.fixture(scope="module")
def run():
    return load_run()


def test_loading_and_building_resolve_the_machine_once(monkeypatch):
    load_run()  # the station defaults' own file, parsed once per process
    calls = []
    resolve = machine_module._resolve
    monkeypatch.setattr(machine_module, "_resolve", lambda scenario: calls.append(1) or resolve(scenario))
    run = load_run()
    build_alignment_diagram(run)
    assert len(calls) == 1


def test_the_poses_and_points_are_the_scenarios(run):
    scenario, home = run.scenario, run.machine.home_pose
    np.testing.assert_array_equal(run.start_pose, home + np.asarray(scenario.start_pose_offset))
    np.testing.assert_array_equal(run.target_pose, home + np.asarray(scenario.target_pose_offset))
    expected_point = scenario.operator_point or scenario.operator.handle_point
    np.testing.assert_array_equal(run.operator_point, expected_point)
    np.testing.assert_array_equal(run.pivot, scenario.pivot or expected_point)
    assert list(run.pivots)[0] in ("handle", "component", "o1", "scenario")
    np.testing.assert_array_equal(run.pivots["o1"], np.zeros(3))


def test_the_description_is_frozen(run):
    with pytest.raises(dataclasses.FrozenInstanceError):
        run.start_pose = np.zeros(6)
    for array in (run.start_pose, run.target_pose, run.operator_point, run.pivot, run.calibration_poses):
        with pytest.raises(ValueError):
            array[0] = 1.0


def test_the_calibration_plan_and_the_times(run, tmp_path):
    scenario = run.scenario
    assert scenario.calibration.run
    assert run.calibration_poses.shape == (scenario.calibration.n_poses, 6)
    assert run.calibration_time > 0
    assert run.t_start == run.calibration_time + scenario.operator.start_delay
    assert run.t_end == run.t_start + scenario.max_alignment_time
    assert run.gravity_model.weight == pytest.approx(run.machine.weight)
    assert run.station_machine is run.machine

    loaded = resolve_run(design_calibrated(scenario, tmp_path))
    assert loaded.calibration_time == 0.0
    assert loaded.t_start == scenario.operator.start_delay
    # Without a calibration run the station starts where alignment does.
    np.testing.assert_allclose(loaded.station_machine.initial_pose, loaded.start_pose, atol=1e-15)
    np.testing.assert_allclose(loaded.station.initial_pose_offset, loaded.start_pose - loaded.home_pose, atol=1e-15)
    # The model in force is the file's, identified from the design data and the legs' weight.
    assert loaded.gravity_model.weight == pytest.approx(run.machine.weight, rel=1e-6)


def test_as_run_resolves_a_scenario_and_passes_a_run_through(run):
    assert as_run(run) is run
    again = as_run(run.scenario)
    assert isinstance(again, ResolvedRun) and again is not run
    np.testing.assert_array_equal(again.target_pose, run.target_pose)


def test_a_target_outside_the_workspace_is_refused_naming_the_field():
    scenario = load_alignment_scenario()
    far = dataclasses.replace(scenario, target_pose_offset=[0.9, 0, 0, 0, 0, 0])
    with pytest.raises(SpftInputError, match="outside the workspace") as e:
        resolve_run(far, path="mine.yaml")
    assert e.value.field == "target_pose_offset"


@pytest.mark.parametrize(
    "override, field",
    [
        ("estimator: {dynamic_compensation: {servo_model: true}}\n", "estimator.dynamic_compensation.servo_model"),
        (
            "estimator: {forward_kinematics: {sample_period: 0.005, offset: 0.002, force_samples: 3}}\n",
            "estimator.forward_kinematics.force_samples",
        ),
    ],
)
def test_what_a_single_platform_cannot_build_is_refused_naming_the_field(override, field):
    """The servo model is the cooperative run's; more samples than come before the first solve cannot be averaged."""
    from spft_drake.alignment.resolved_run import load_run

    with pytest.raises(SpftInputError) as raised:
        load_run(overrides=override)
    assert raised.value.field == field
