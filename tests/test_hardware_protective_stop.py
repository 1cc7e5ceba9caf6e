"""AlignmentController's protective stop alone: what starts it, what clears it, what it holds."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.core.intention import Intention, Motion
from spft_drake.stations.contract import (
    SIMULATED_STATION_STATUS,
    STATION_STATUS_FAULT,
    STATION_STATUS_FRESH,
    STATION_STATUS_PROTECTIVE_STOP,
    STATION_STATUS_SEQUENCE_GAP,
    STATION_STATUS_STALE,
    STATION_STATUS_TRIPS,
)
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_SIZE,
    AlignmentController,
    AlignmentControllerConfig,
)
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.intention_recognition import intention_to_vector

FK_VALID = np.array([1.0, 0.0, 2.0, 1e-12, 0.0])
OK = SIMULATED_STATION_STATUS
PUSH = intention_to_vector(Intention(Motion.TRANSLATE, np.array([1.0, 0.0, 0.0]), 100.0, 40.0))


def bad(index):
    s = OK.copy()
    if index == STATION_STATUS_STALE or index == STATION_STATUS_SEQUENCE_GAP:
        s[STATION_STATUS_FRESH] = 0.0
    s[index] = 1.0
    return s


def make(geometry, **kwargs):
    system = AlignmentController(geometry, AlignmentControllerConfig(), **kwargs)
    context = system.CreateDefaultContext()
    system.GetInputPort("fk_status").FixValue(context, FK_VALID)
    system.GetInputPort("intention").FixValue(context, PUSH)
    return system, context


def step(system, context, station=None, reenable=None):
    if station is not None:
        system.GetInputPort("station_status").FixValue(context, station)
    if reenable is not None:
        system.GetInputPort("reenable").FixValue(context, [reenable])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    pose = system.GetOutputPort("pose_setpoint").Eval(context).copy()
    status = system.GetOutputPort("controller_status").Eval(context).copy()
    return pose, status


def test_status_layout_keeps_the_old_indices():
    assert CONTROLLER_STATUS_PROTECTIVE_STOP == 6 and CONTROLLER_STATUS_SIZE == 7


def test_unconnected_means_normal(geometry):
    system, context = make(geometry)
    for _ in range(20):
        pose, status = step(system, context)
    assert status[CONTROLLER_STATUS_MOVING] == 1 and status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 0


@pytest.mark.parametrize(
    "index", [STATION_STATUS_STALE, STATION_STATUS_SEQUENCE_GAP, STATION_STATUS_FAULT, STATION_STATUS_PROTECTIVE_STOP]
)
def test_any_bad_status_freezes_until_ok_and_reenabled(geometry, index):
    system, context = make(geometry)
    for _ in range(30):
        moving, status = step(system, context, OK, 0.0)
    assert status[CONTROLLER_STATUS_MOVING] == 1
    frozen, status = step(system, context, bad(index), 0.0)
    # The set-point froze at once (it did not take this sample's step), velocity zero, intention ignored.
    np.testing.assert_array_equal(frozen, moving)
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1 and status[CONTROLLER_STATUS_MOVING] == 0
    for station, reenable in [(bad(index), 1.0), (bad(index), 0.0), (OK, 0.0), (OK, 0.0)]:
        # A re-enable while still bad does not count; good data alone does not clear it.
        pose, status = step(system, context, station, reenable)
        np.testing.assert_array_equal(pose, frozen)
        assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1
    # The explicit re-enable, then the button held (one re-enable): it moves again, from rest, as a
    # controller started at the frozen pose would.
    fresh, fresh_context = make(geometry, initial_pose=frozen)
    for _ in range(2):
        pose, status = step(system, context, OK, 1.0)
        assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 0 and status[CONTROLLER_STATUS_MOVING] == 1
        np.testing.assert_array_equal(pose, step(fresh, fresh_context)[0])
    assert pose[0] > frozen[0]


def test_a_trip_between_two_samples_is_not_missed(geometry):
    system, context = make(geometry)
    step(system, context, OK, 0.0)
    step(system, context, OK, 0.0)
    tripped = OK.copy()
    tripped[STATION_STATUS_TRIPS] = 1.0  # OK now, but the station was not OK in between
    _, status = step(system, context, tripped, 0.0)
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1
    _, status = step(system, context, tripped, 1.0)
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 0


def test_status_period_must_fit(geometry):
    config = AlignmentControllerConfig(period=5e-3, command_period=1e-3)
    AlignmentController(geometry, config, status_period=1e-3)
    AlignmentController(geometry, config, status_period=5e-3)
    for bad_period in (2e-3, 1.5e-3, 0.0, -1e-3, float("nan"), 1e-2):
        with pytest.raises(ValueError, match="status_period"):
            AlignmentController(geometry, config, status_period=bad_period)


@pytest.mark.parametrize("stop_tick", [1, 2, 3, 4, 5])
def test_a_stop_between_two_updates_stops_the_ramp_where_it_is(geometry, stop_tick):
    """Motion law at 200 Hz, checks and the C++ ramp at 1 kHz: the command held is the ramp's, no jump."""
    config = AlignmentControllerConfig(period=5e-3, command_period=1e-3)
    builder = DiagramBuilder()
    controller = builder.AddSystem(AlignmentController(geometry, config, status_period=1e-3))
    ramp = builder.AddSystem(
        command_ramp(
            controller.GetOutputPort("limb_length_command").Eval(controller.CreateDefaultContext()),
            config.command_period,
        )
    )
    builder.Connect(controller.GetOutputPort("limb_length_step"), ramp.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    c = controller.GetMyMutableContextFromRoot(context)
    controller.GetInputPort("fk_status").FixValue(c, FK_VALID)
    controller.GetInputPort("intention").FixValue(c, PUSH)
    controller.GetInputPort("station_status").FixValue(c, OK)
    controller.GetInputPort("reenable").FixValue(c, [0.0])
    ms = 300 + stop_tick  # the stop's tick, in ms (times as whole ms: k * 1e-3, as Drake's ticks are)
    simulator.AdvanceTo(
        0.299
    )  # moving at speed (not (ms - 1) ms: a second AdvanceTo to the same time runs its updates)
    ramp_out = ramp.get_output_port()
    r = ramp.GetMyContextFromRoot(context)
    simulator.AdvanceTo((ms - 1) * 1e-3)
    before_stop = ramp_out.Eval(r).copy()
    simulator.AdvanceTo((ms - 0.5) * 1e-3)
    controller.GetInputPort("station_status").FixValue(c, bad(STATION_STATUS_STALE))
    commands = []
    for k in range(12):
        simulator.AdvanceTo((ms + k) * 1e-3)
        commands.append(ramp_out.Eval(r).copy())
    commands = np.array(commands)
    # (AdvanceTo(t) leaves the updates at t to the next call: commands[0] is the ramp after the tick
    # before the stop's, which the hardware station publishes, disabled, at the stop's tick;
    # before_stop is the ramp of two ticks back, the last command sent enabled.)
    # At the stop's tick the ramp takes one more step (it reads the controller's state from before the
    # instant); the controller takes the last two back at the next tick, so the ramp ends on the last
    # command sent enabled, and the controller's command is that.
    assert 0 < np.abs(commands[1] - commands[0]).max() <= config.admittance.max_speed * config.command_period
    np.testing.assert_allclose(commands[2:], np.broadcast_to(before_stop, commands[2:].shape), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(commands[2:], np.broadcast_to(commands[2], commands[2:].shape))
    held = controller.GetOutputPort("limb_length_command").Eval(c)
    np.testing.assert_allclose(held, before_stop, rtol=0, atol=1e-12)
    # Re-enabled with the push on: it moves on from there, smoothly.
    controller.GetInputPort("station_status").FixValue(c, OK)
    simulator.AdvanceTo((ms + 12) * 1e-3)
    controller.GetInputPort("reenable").FixValue(c, [1.0])
    after = []
    for k in range(13, 60):
        simulator.AdvanceTo((ms + k) * 1e-3)
        after.append(ramp_out.Eval(r).copy())
    path = np.vstack([commands[-1:], np.array(after)])
    assert np.abs(path[-1] - path[0]).max() > 1e-5
    assert np.abs(np.diff(path, axis=0)).max() <= config.admittance.max_speed * config.command_period
