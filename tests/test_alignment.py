"""The closed-loop alignment diagram: scenario loading, a short integration run, the outputs."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.errors import SpftInputError
from spft_drake.stations.stewart_station import nominal_geometry

pytestmark = pytest.mark.sim


def test_default_scenario_loads():
    scenario = load_alignment_scenario()
    assert scenario.calibration.n_poses == 18
    assert scenario.estimator.intention.force_threshold == 60.0
    # Station figures come from diagrams/station.yaml unless the file names them.
    assert scenario.station.sensors.encoder_resolution == pytest.approx(5e-5)


@pytest.mark.parametrize(
    "overrides, field",
    [
        ("target_pose_offset: [0.2, 0, 0, 0, 0, 0]", "target_pose_offset"),
        ("start_pose_offset: [0, 0, 0, 0, 0]", "start_pose_offset"),
        ("operator: {handle_point: [0, 0, .nan]}", "operator.handle_point"),
        ("max_alignment_time: -1", "max_alignment_time"),
        ("calibration: {n_poses: 2}", "calibration.n_poses"),
        ("calibration: {run: false}", "calibration.file"),
        ("operator: {behaviour: {operator: {max_force: -1.0}}}", "operator.behaviour.operator.max_force"),
        ("controller: {admittance: {max_speed: 0.0}}", "controller.admittance.max_speed"),
        ("operator: {behaviour: {operator: {first_force: 500.0}}}", "operator.behaviour.operator"),
        ("operator_point: [0.1, 0.2]", "operator_point"),
        ("pivot: [0, 0, 9.0]", "pivot"),
    ],
)
def test_bad_scenario_values_name_the_field(overrides, field):
    with pytest.raises(SpftInputError) as e:
        load_alignment_scenario(overrides=overrides)
    assert e.value.field == field


def test_malformed_scenario_file_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: {admittance: {max_speed: fast}}\n")
    with pytest.raises(SpftInputError) as e:
        load_alignment_scenario(bad)
    assert str(bad) in str(e.value)
    with pytest.raises(SpftInputError, match="cannot read"):
        load_alignment_scenario(tmp_path / "missing.yaml")


def test_closed_loop_follows_the_push_and_stays_still_below_the_thresholds(paper_calibration):
    scenario = load_alignment_scenario(
        overrides=f"calibration: {{run: false, file: {paper_calibration}}}\nstation: {{sensors: {{seed: 5}}}}"
    )
    diagram = build_alignment_diagram(scenario, with_operator=False)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    push = diagram.GetInputPort("external_wrench")
    controller = diagram.GetSubsystemByName("alignment_controller")
    station = diagram.GetSubsystemByName("stewart_station")

    def setpoint():
        return controller.GetOutputPort("pose_setpoint").Eval(controller.GetMyContextFromRoot(context)).copy()

    def true_pose():
        return station.GetOutputPort("platform_pose_true").Eval(station.GetMyContextFromRoot(context)).copy()

    # Push at the handle, the operator point (no moment about it): [F_B, couple, point in P].
    def push_x(newtons):
        push.FixValue(context, np.array([newtons, 0, 0, 0, 0, 0, *scenario.operator.handle_point]))

    push_x(40.0)  # below the 60 N threshold
    simulator.AdvanceTo(1.0)
    q0 = setpoint()
    assert np.all(q0 == controller_initial(scenario))
    assert np.abs(true_pose()[:3] - q0[:3]).max() < 1e-4  # PD sag only

    push_x(110.0)  # above it: translate along +x
    simulator.AdvanceTo(2.5)
    q1 = setpoint()
    dx = q1[0] - q0[0]
    assert dx > 2e-3
    assert np.abs(q1[1:3] - q0[1:3]).max() < 0.1 * dx
    assert np.abs(q1[3:] - q0[3:]).max() < 1e-3

    push_x(0.0)  # let go: it stops smoothly and holds
    simulator.AdvanceTo(3.2)
    q2 = setpoint()
    simulator.AdvanceTo(3.7)
    np.testing.assert_array_equal(setpoint(), q2)
    assert q2[0] >= q1[0]


def controller_initial(scenario):
    return nominal_geometry(scenario.station).home_pose + np.asarray(scenario.start_pose_offset)


@pytest.mark.slow
def test_simulate_writes_its_outputs(tmp_path):
    from spft_drake.alignment.simulate import simulate

    scenario = load_alignment_scenario(
        overrides="""
calibration: {n_poses: 4, timing: {settle_time: 0.05, average_time: 0.05, max_speed: 0.08, max_angular_speed: 0.2}}
target_pose_offset: [0.004, 0, 0, 0, 0, 0]
max_alignment_time: 1.5
"""
    )
    lines = []
    result = simulate(scenario, output_dir=tmp_path, progress=lines.append)
    summary = json.loads((tmp_path / "summary.json").read_text())
    # The demo's loop with the fault monitor on: no fault, no protective stop.
    assert summary["faults"] == [] and summary["stops"] == [] and summary["monitor"] == "on"
    for key in (
        "converged",
        "final_position_error_mm",
        "time_to_align_s",
        "wrench_error",
        "max_limb_force_N",
        "limits_hit",
        "real_time_factor",
    ):
        assert key in summary
    for name in ("replay.html", "pose_error.png", "wrench.png", "intention.png", "diagram.dot"):
        assert (tmp_path / name).stat().st_size > 1000, name
    from spft_drake.core.gravity import load_calibration

    model = load_calibration(tmp_path / "calibration.yaml", nominal_geometry(scenario.station))
    assert model.model == "extended"  # the demo's default
    assert model.weight == pytest.approx(summary["calibration"]["weight"])
    assert "stewart_station" in (tmp_path / "diagram.dot").read_text()
    assert summary["calibration"]["identification"]["n_poses"] == 4
    assert any("calibrating" in line for line in lines)
    assert result.summary["max_limb_force_N"] > 0
