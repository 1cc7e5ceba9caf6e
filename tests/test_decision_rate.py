"""Python at the decision rate (issue 19): FK every 5 ms gives the loop what FK every sample gave it.

The alignment diagram's FK solves every 5 ms, 1 ms before the intention's
ticks (``forward_kinematics.offset``), so that at those ticks the pose is the
one a 1 kHz solve would show there. Checked against the same diagram with a
1 kHz FK: the same wrench, intention, set-points and platform motion.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.errors import SpftInputError
from spft_drake.systems.forward_kinematics import ForwardKinematicsConfig, ForwardKinematicsSystem

pytestmark = pytest.mark.sim

PUSH = np.array([110.0, 30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _run(scenario, seconds=0.6):
    diagram = build_alignment_diagram(scenario, with_operator=False)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("external_wrench").FixValue(context, PUSH)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(seconds)
    logs = {}
    for name in ("wrench_estimated", "intention", "pose_setpoint", "pose_true", "fk_status"):
        log = diagram.GetSubsystemByName(f"log_{name}").FindLog(context)
        logs[name] = (log.sample_times().copy(), log.data().T.copy())
    fk = diagram.GetSubsystemByName("forward_kinematics")
    return logs, fk


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    from spft_drake.alignment.calibration_first import design_calibrated

    scenario = design_calibrated(load_alignment_scenario(), tmp_path_factory.mktemp("cal"))
    every_sample = ForwardKinematicsConfig(sample_period=1e-3)
    before = dataclasses.replace(
        scenario, estimator=dataclasses.replace(scenario.estimator, forward_kinematics=every_sample)
    )
    return scenario, _run(scenario), _run(before)


def test_the_scenario_solves_fk_at_the_decision_rate(both):
    scenario, _, _ = both
    fk = scenario.estimator.forward_kinematics
    assert fk.sample_period == pytest.approx(scenario.estimator.intention.sample_period)
    assert fk.offset == pytest.approx(fk.sample_period - 1.0 / scenario.station.sensors.sample_rate)
    assert fk.log_lag() == pytest.approx(1e-3)
    assert ForwardKinematicsConfig(sample_period=1e-3).log_lag() == pytest.approx(1e-3)


def test_the_loop_sees_what_a_1khz_fk_gave_it(both):
    _, (now, _), (before, _) = both
    t, wrench = now["wrench_estimated"]
    t_before, wrench_before = before["wrench_estimated"]
    np.testing.assert_array_equal(t, t_before)
    # The platform moves (the push is above the threshold), so a sample's difference would show.
    assert np.ptp(now["pose_true"][1][:, 0]) > 1e-3
    # FK stops within 1e-10 m of the exact pose, from a different warm start: the wrench to ~1e-6 N.
    np.testing.assert_allclose(wrench, wrench_before, rtol=0, atol=1e-5)
    np.testing.assert_array_equal(now["intention"][1][:, 0], before["intention"][1][:, 0])
    np.testing.assert_allclose(now["intention"][1], before["intention"][1], rtol=0, atol=1e-6)
    np.testing.assert_allclose(now["pose_setpoint"][1], before["pose_setpoint"][1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(now["pose_true"][1], before["pose_true"][1], rtol=0, atol=1e-8)


def test_fewer_solves_same_validity(both):
    _, (now, fk), (before, fk_before) = both
    # Every logged status valid in both; the 5 ms FK solved a fifth as often.
    assert np.all(now["fk_status"][1][1:, 0] == 1.0) and np.all(before["fk_status"][1][1:, 0] == 1.0)
    assert fk.config.sample_period == pytest.approx(5 * fk_before.config.sample_period)


def test_an_offset_outside_the_period_is_refused_by_name():
    with pytest.raises(SpftInputError, match=r"estimator\.forward_kinematics\.offset.*\[0, 0\.005\)"):
        load_alignment_scenario(overrides="estimator: {forward_kinematics: {sample_period: 0.005, offset: 0.005}}")
    with pytest.raises(ValueError, match="offset"):
        ForwardKinematicsSystem(_geometry(), ForwardKinematicsConfig(sample_period=1e-3, offset=2e-3))


def _geometry():
    from spft_drake.alignment.resolved_run import resolve_run

    return resolve_run(load_alignment_scenario()).machine.nominal


SHORT_CALIBRATION = (
    "calibration: {n_poses: 3, timing: {settle_time: 0.02, average_time: 0.02, max_speed: 0.08,"
    " max_angular_speed: 0.2}}\nmax_alignment_time: 0.2\n"
)


def test_the_calibration_run_hands_the_station_over_in_cpp():
    # The station's command is the ramp plus the run's offset: the run's command while it is active
    # (to round-off), exactly the controller's ramp once it is done, and no Python system in between.
    scenario = load_alignment_scenario(overrides=SHORT_CALIBRATION)
    diagram = build_alignment_diagram(scenario, with_loggers=False)
    assert not diagram.HasSubsystemNamed("command_selector")
    calibration = diagram.GetSubsystemByName("calibration_run")
    ports = {
        "command": diagram.GetSubsystemByName("command_handover").get_output_port(),
        "calibration": calibration.GetOutputPort("limb_length_command"),
        "offset": calibration.GetOutputPort("limb_length_command_offset"),
        "active": calibration.GetOutputPort("calibration_active"),
        "ramp": diagram.GetSubsystemByName("command_ramp").get_output_port(),
    }
    simulator = Simulator(diagram)
    simulator.Initialize()
    context = simulator.get_context()
    data = {name: [] for name in ports}
    done_for = 0
    while done_for < 100 and context.get_time() < 20.0:
        simulator.AdvanceTo(context.get_time() + 1e-3)
        for name, port in ports.items():
            data[name].append(port.Eval(port.get_system().GetMyContextFromRoot(context)).copy())
        done_for += calibration.is_done(calibration.GetMyContextFromRoot(context))
    data = {k: np.array(v) for k, v in data.items()}
    active = data["active"][:, 0] > 0.5
    assert active.any() and (~active).sum() >= 100
    np.testing.assert_allclose(data["command"][active], data["calibration"][active], rtol=0, atol=1e-15)
    assert np.ptp(data["calibration"][active], axis=0).max() > 1e-3  # it moved the legs
    assert np.all(data["offset"][~active] == 0.0)
    np.testing.assert_array_equal(data["command"][~active], data["ramp"][~active])


def test_on_hardware_fk_solves_every_sample():
    # The machine's controller and monitor check every command period; the driver file leaves the
    # scenario alone, the builder gives FK the sample rate there.
    from pydrake.lcm import DrakeLcm

    from spft_drake.alignment.scenario import DEFAULT_DRIVER_FILE

    scenario = load_alignment_scenario(driver_file=DEFAULT_DRIVER_FILE)
    assert scenario.estimator.forward_kinematics.sample_period == pytest.approx(5e-3)
    diagram = build_alignment_diagram(scenario, lcm=DrakeLcm("memq://"), with_loggers=False)
    config = diagram.GetSubsystemByName("forward_kinematics").config
    assert config.sample_period == pytest.approx(1.0 / scenario.station.sensors.sample_rate)
    assert config.offset == 0.0
