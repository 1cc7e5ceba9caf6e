"""The station's plant runs with unsampled output ports (issue 19); its sensors read as the sampled plant's did.

A sampled discrete plant steps in an unrestricted update, after which Drake
asks every Python system for its witness functions; an unsampled one steps
in a discrete update and is not asked. Its outputs then describe the step it
will take rather than the one it took, and ``LegReadout.post_step`` and
``add_truth_signals`` rebuild the sampled view. These tests hold the two
plants to each other sample by sample, for a fixed seed, in motion, under a
load and against an end stop.
"""

import copy
import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.calibration_first import design_calibrated
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.readout import LegReadout
from spft_drake.stations.stewart_station import nominal_geometry, station_plant

# Encoder noise and quantisation, load-cell noise (the station's), offsets and gains, and a pose
# fault (whose shift reads the true pose, rebuilt after the step too).
SENSORS = (
    "sensors: {encoder_noise_std: 2.0e-5, seed: 11, load_cell_offset: [1.0, -2.0, 0.5, 0.0, 3.0, -0.25],"
    " load_cell_gain_error: [0.01, 0, 0, 0.05, 0, -0.1]}\n"
    "faults: [{kind: pose_offset, start: 0.05, duration: 0.05, offset: [0.002, 0, 0, 0, 0.003, 0]}]\n"
)
MEASURED = ("limb_lengths_measured", "limb_forces_measured")
TRUTH = ("limb_lengths_true", "limb_forces_true", "actuator_forces_true", "platform_pose_true", "external_wrench_true")


def _run(sampled: bool, *, end_stop: bool, seconds: float = 0.2):
    scenario = load_scenario(
        overrides=SENSORS + f"plant_config: {{use_sampled_output_ports: {'true' if sampled else 'false'}}}\n"
    )
    geometry = nominal_geometry(scenario)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    logs = {n: LogVectorOutput(station.GetOutputPort(n), builder, 1e-3) for n in MEASURED + TRUTH}
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station_context = station.GetMyMutableContextFromRoot(context)
    q = geometry.home_pose + np.array([0.02, -0.01, 0.04, 0.03, -0.02, 0.05])
    command = inverse_kinematics(geometry, q)
    if end_stop:
        command[0] = geometry.stroke.max_length + 0.2  # leg 1 runs into its end stop
    station.GetInputPort("limb_length_command").FixValue(station_context, command)
    station.GetInputPort("external_wrench").FixValue(station_context, [30.0, -20.0, -50.0, 0, 0, 0, 0.2, 0.1, 0.05])
    Simulator(diagram, context).AdvanceTo(seconds)
    assert station_plant(station).has_sampled_output_ports() == sampled
    return geometry, {n: log.FindLog(context).data().T for n, log in logs.items()}


@pytest.fixture(scope="module")
def in_motion():
    return _run(True, end_stop=False)[1], _run(False, end_stop=False)[1]


@pytest.fixture(scope="module")
def at_the_stop():
    geometry, sampled = _run(True, end_stop=True)
    return geometry, sampled, _run(False, end_stop=True)[1]


def test_the_stations_default_plant_is_unsampled():
    assert not load_scenario().plant_config.use_sampled_output_ports
    assert not station_plant(MakeStewartStation(load_scenario())).has_sampled_output_ports()


def test_the_plant_moves_the_same_either_way(in_motion):
    sampled, unsampled = in_motion
    assert np.ptp(sampled["limb_lengths_true"], axis=0).max() > 0.01  # it moved
    for name in ("limb_lengths_true", "platform_pose_true", "external_wrench_true"):
        np.testing.assert_array_equal(unsampled[name], sampled[name], err_msg=name)


def test_the_sensors_read_the_same_sample_by_sample(in_motion):
    sampled, unsampled = in_motion
    # Encoders bit for bit (post_step rebuilds the plant's own update to round-off, far inside the
    # quantum); load cells to round-off of the rebuilt joint rates.
    np.testing.assert_array_equal(unsampled["limb_lengths_measured"], sampled["limb_lengths_measured"])
    np.testing.assert_allclose(unsampled["limb_forces_measured"], sampled["limb_forces_measured"], rtol=0, atol=1e-9)
    # The pose fault acted (its shift reads the rebuilt pose): the readings left the truth.
    fault = slice(60, 90)
    assert np.abs(sampled["limb_lengths_measured"][fault] - sampled["limb_lengths_true"][fault]).max() > 1e-3


def test_the_truth_forces_are_the_same_step_either_way(in_motion):
    sampled, unsampled = in_motion
    # The sampled plant's truth reads its reactions, the unsampled one's the held net actuation: the
    # same axial force to nanonewtons away from the stroke limits.
    for name in ("limb_forces_true", "actuator_forces_true"):
        np.testing.assert_allclose(unsampled[name], sampled[name], rtol=0, atol=1e-6, err_msg=name)


def test_against_an_end_stop_the_readings_are_the_same_and_the_truth_is_the_next_steps(at_the_stop):
    geometry, sampled, unsampled = at_the_stop
    lengths = sampled["limb_lengths_true"][:, 0]
    assert np.sum(lengths > geometry.stroke.max_length - 2e-3) > 20  # leg 1 sat at its stop
    # The sensors read the reactions of the step the sample describes, both ways.
    np.testing.assert_array_equal(unsampled["limb_lengths_measured"], sampled["limb_lengths_measured"])
    np.testing.assert_allclose(unsampled["limb_forces_measured"], sampled["limb_forces_measured"], rtol=0, atol=1e-9)
    # Near its limit a leg's truth reads the reactions, which an unsampled plant gives for the step it
    # will take: there its truth is the sampled plant's one step later; elsewhere the same step.
    truth, sampled_truth = unsampled["limb_forces_true"], sampled["limb_forces_true"]
    np.testing.assert_allclose(truth[:, 1:], sampled_truth[:, 1:], rtol=0, atol=1e-6)
    same = np.abs(truth[:-1, 0] - sampled_truth[:-1, 0]) < 1e-6
    later = np.abs(truth[:-1, 0] - sampled_truth[1:, 0]) < 1e-6
    assert np.all(same | later)
    assert np.sum(~same) > 20
    # The step ahead only where the readout's clearance (1 mm plus ten steps at the leg's speed) is short.
    speed = np.abs(np.gradient(lengths, 1e-3))[:-1]
    far = lengths[:-1] < geometry.stroke.max_length - (2e-3 + 20e-3 * speed)
    assert far.sum() >= 10 and np.all(same[far])


def test_post_step_is_the_identity_on_a_sampled_plant_and_rebuilds_an_unsampled_ones_update():
    for sampled in (True, False):
        scenario = load_scenario(overrides=f"plant_config: {{use_sampled_output_ports: {str(sampled).lower()}}}")
        station = MakeStewartStation(scenario)
        plant = station_plant(station)
        io = station.GetSubsystemByName("stewart_plant_io")
        legs: LegReadout = io.legs
        assert legs.predicts == (not sampled)
        context = station.CreateDefaultContext()
        geometry = nominal_geometry(scenario)
        q = geometry.home_pose + np.array([0.01, 0.02, 0.03, -0.04, 0.02, 0.06])
        station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(geometry, q))
        simulator = Simulator(station, context)
        simulator.AdvanceTo(0.02)  # in motion
        io_context = io.GetMyContextFromRoot(context)
        s = io.GetInputPort("plant_signals").Eval(io_context).tolist()
        after = legs.post_step(s)
        if sampled:
            assert after is s
            continue
        # One more step of the plant, and its state is what post_step said it would be.
        nx = plant.num_multibody_states()
        simulator.AdvanceTo(0.021)
        x_next = plant.get_state_output_port().Eval(plant.GetMyContextFromRoot(context))
        np.testing.assert_allclose(after[:nx], x_next, rtol=0, atol=1e-14)
        assert np.abs(np.asarray(after[:nx]) - np.asarray(s[:nx])).max() > 1e-6  # it moved in the step


def _closed_loop_logs(scenario, sampled: bool, seconds: float) -> dict:
    config = copy.deepcopy(scenario.station.plant_config)
    config.use_sampled_output_ports = sampled
    scenario = dataclasses.replace(scenario, station=dataclasses.replace(scenario.station, plant_config=config))
    diagram = build_alignment_diagram(scenario, with_operator=False)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("external_wrench").FixValue(context, [110.0, 0, 0, 0, 0, 0, 0, 0, 0])
    Simulator(diagram, context).AdvanceTo(seconds)
    return {
        name: diagram.GetSubsystemByName(f"log_{name}").FindLog(context).data()
        for name in ("pose_true", "limb_forces_measured", "pose_estimated", "wrench_estimated", "pose_setpoint")
    }


def test_the_closed_loop_runs_the_same_on_either_plant(tmp_path):
    # The estimator and the controller read only the sensors: with a push that does not look at the
    # plant (no simulated operator), the loop moves the platform the same way on both plants.
    scenario = design_calibrated(load_alignment_scenario(), tmp_path)
    sampled, unsampled = (_closed_loop_logs(scenario, s, 1.0) for s in (True, False))
    assert np.ptp(sampled["pose_true"][0]) > 1e-3  # it moved, over a millimetre
    for name in sampled:  # bit for bit
        np.testing.assert_array_equal(unsampled[name], sampled[name], err_msg=name)
