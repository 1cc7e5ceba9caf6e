"""The controlled stop: a monitor fault brakes the set-point to rest at the stop deceleration, walls are approached so.

Checked on the controller and the motion law alone, against the numbers of
their config: per update the set-point velocity changes by at most the stop
deceleration times the period (never a step to zero), it is at rest within
15 ms of the stop from the speed cap, it holds until the cause has cleared
and an explicit re-enable, and a workspace or stroke wall is reached without
crossing it and without a velocity step.
"""

import dataclasses
import math

import numpy as np
import pytest

from spft_drake.core.admittance import AdmittanceConfig, AdmittanceStepper
from spft_drake.core.fault_monitor import FAULT_STATUS_FAULTED, FAULT_STATUS_SIZE
from spft_drake.core.geometry import StrokeLimits
from spft_drake.core.intention import Intention, Motion
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    AlignmentController,
    AlignmentControllerConfig,
)
from spft_drake.systems.intention_recognition import intention_to_vector

PERIOD = 0.005
FK_VALID = np.array([1.0, 0.0, 2.0, 1e-12, 0.0])


def make(geometry):
    config = AlignmentControllerConfig(period=PERIOD, command_period=0.001)
    system = AlignmentController(geometry, config)
    context = system.CreateDefaultContext()
    system.GetInputPort("fk_status").FixValue(context, FK_VALID)
    system.GetInputPort("reenable").FixValue(context, [0.0])
    set_fault(system, context, False)
    return system, config, context


def set_fault(system, context, faulted: bool):
    status = np.zeros(FAULT_STATUS_SIZE)
    status[FAULT_STATUS_FAULTED] = float(faulted)
    system.GetInputPort("fault_status").FixValue(context, status)


def update(system, context, intention):
    system.GetInputPort("intention").FixValue(context, intention_to_vector(intention))
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    q = system.GetOutputPort("pose_setpoint").Eval(context).copy()
    return q, system.GetOutputPort("controller_status").Eval(context).copy()


def push_x(excess):
    return Intention(Motion.TRANSLATE, np.array([1.0, 0.0, 0.0]), 60.0 + excess, excess)


def turn_z(excess):
    return Intention(Motion.ROTATE, np.array([0.0, 0.0, 1.0]), 25.0 + excess, excess)


@pytest.mark.parametrize("intention, linear", [(push_x(500.0), True), (turn_z(500.0), False)])
def test_a_fault_brakes_the_setpoint_to_rest_within_15_ms_without_a_velocity_step(geometry, intention, linear):
    system, config, context = make(geometry)
    q = [update(system, context, intention)[0] for _ in range(200)]  # at the speed cap by now
    cap = config.admittance.max_speed if linear else config.admittance.max_angular_speed
    decel = config.admittance.stop_deceleration if linear else config.admittance.stop_angular_deceleration

    def speed(a, b):
        return np.linalg.norm((b[:3] - a[:3]) if linear else (b[3:] - a[3:])) / PERIOD

    assert speed(q[-2], q[-1]) == pytest.approx(cap, rel=1e-6)
    set_fault(system, context, True)
    braking = [q[-1]]
    statuses = []
    for _ in range(10):
        qk, status = update(system, context, intention)  # the push goes on: ignored
        braking.append(qk)
        statuses.append(status)
    speeds = [speed(a, b) for a, b in zip(braking[:-1], braking[1:], strict=True)]
    assert all(s[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1.0 for s in statuses)
    # The first update after the fault already brakes; each changes the speed by at most decel x period.
    changes = np.abs(np.diff([cap, *speeds]))
    assert changes.max() <= decel * PERIOD * (1 + 1e-9) + 1e-12
    at_rest = next(k for k, s in enumerate(speeds) if s == 0.0)
    assert (at_rest + 1) * PERIOD <= 0.015 + 1e-12  # at rest within 15 ms of the stop
    assert math.ceil(cap / (decel * PERIOD)) == at_rest + 1  # no sooner than the deceleration allows: no step
    assert statuses[-1][CONTROLLER_STATUS_MOVING] == 0.0
    np.testing.assert_array_equal(braking[-1], braking[at_rest + 1])


def test_the_stop_holds_until_the_cause_clears_and_a_reenable(geometry):
    system, _, context = make(geometry)
    for _ in range(50):
        update(system, context, push_x(200.0))
    set_fault(system, context, True)
    for _ in range(10):
        q_stopped, _ = update(system, context, push_x(200.0))
    # A re-enable while the fault is latched does nothing.
    system.GetInputPort("reenable").FixValue(context, [1.0])
    q, status = update(system, context, push_x(200.0))
    np.testing.assert_array_equal(q, q_stopped)
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1.0
    system.GetInputPort("reenable").FixValue(context, [0.0])
    # Cleared, but not re-enabled: still stopped.
    set_fault(system, context, False)
    for _ in range(5):
        q, status = update(system, context, push_x(200.0))
    np.testing.assert_array_equal(q, q_stopped)
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1.0
    # Re-enabled: it follows the push again, from rest at the comfort acceleration.
    system.GetInputPort("reenable").FixValue(context, [1.0])
    q, status = update(system, context, push_x(200.0))
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 0.0
    assert 0.0 < q[0] - q_stopped[0] <= AdmittanceConfig().max_acceleration * PERIOD**2 * (1 + 1e-9)


def test_the_stop_button_brakes_like_a_fault_and_holds_until_released_and_reenabled(geometry):
    system, config, context = make(geometry)
    q = [update(system, context, push_x(500.0))[0] for _ in range(200)]
    # The same braking as a fault's, from the same state: compare with a twin stopped by the monitor.
    twin = context.Clone()
    set_fault(system, twin, True)
    system.GetInputPort("stop_request").FixValue(context, [1.0])
    button, monitor = [], []
    for _ in range(10):
        button.append(update(system, context, push_x(500.0)))
        monitor.append(update(system, twin, push_x(500.0)))
    for (qb, sb), (qm, sm) in zip(button, monitor, strict=True):
        np.testing.assert_array_equal(qb, qm)
        assert sb[CONTROLLER_STATUS_PROTECTIVE_STOP] == sm[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1.0
    q_stopped = button[-1][0]
    assert np.linalg.norm(q_stopped[:3] - q[-1][:3]) > 0  # it braked, not froze
    # A re-enable while the button is still pressed does nothing; released, it still holds until a re-enable.
    system.GetInputPort("reenable").FixValue(context, [1.0])
    np.testing.assert_array_equal(update(system, context, push_x(500.0))[0], q_stopped)
    system.GetInputPort("reenable").FixValue(context, [0.0])
    system.GetInputPort("stop_request").FixValue(context, [0.0])
    for _ in range(5):
        qk, status = update(system, context, push_x(500.0))
        np.testing.assert_array_equal(qk, q_stopped)
        assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 1.0
    system.GetInputPort("reenable").FixValue(context, [1.0])
    qk, status = update(system, context, push_x(500.0))
    assert status[CONTROLLER_STATUS_PROTECTIVE_STOP] == 0.0 and qk[0] > q_stopped[0]


def run_into(stepper, q, direction, steps=4000, motion=Motion.TRANSLATE):
    """Step at the speed cap along ``direction`` until at rest; the poses."""
    poses, v = [np.asarray(q, dtype=float)], [0.0] * 6
    for _ in range(steps):
        q_new, v_new, _flags, _ = stepper.step(poses[-1], v, int(motion), list(direction), 1e4)
        poses.append(q_new)
        v = v_new.tolist()
    return np.array(poses)


@pytest.mark.parametrize("off_grid", [0.0, 0.23, 0.61])
@pytest.mark.parametrize("axis", [0, 1, 2, 3, 4, 5])
def test_a_workspace_wall_is_approached_at_the_stop_deceleration(geometry, axis, off_grid):
    # From home, and from starts a fraction of a full-speed step off it: from home the wall lies a whole
    # number of steps and a half away, where a full-speed clip happens to change the rate by the allowed
    # amount; off that grid only braking does.
    config = AdmittanceConfig()
    stepper = AdmittanceStepper(geometry, PERIOD, config)
    direction = np.zeros(3)
    direction[axis % 3] = 1.0
    motion = Motion.TRANSLATE if axis < 3 else Motion.ROTATE
    # Which coordinate moves: x, y, z; or for a rotation about z, y, x of P at home: alpha, beta, gamma.
    k = axis if axis < 3 else {3: 5, 4: 4, 5: 3}[axis]
    start = geometry.home_pose.copy()
    start[k] += off_grid * (config.max_speed if axis < 3 else config.max_angular_speed) * PERIOD
    poses = run_into(stepper, start, direction, steps=2500 if axis < 3 else 1500, motion=motion)
    lo, hi = geometry.pose_bounds()
    assert np.all(poses <= hi + 1e-12) and np.all(poses >= lo - 1e-12)
    assert poses[-1, k] == pytest.approx(hi[k], abs=1e-9)  # at the wall
    rates = np.diff(poses[:, k]) / PERIOD
    decel = config.stop_deceleration if axis < 3 else config.stop_angular_deceleration
    comfort = config.max_acceleration if axis < 3 else config.max_angular_acceleration
    # Never a velocity step: each update changes the rate by at most the stop deceleration's worth
    # (the wall's), or the comfort acceleration's on the way up.
    assert np.abs(np.diff(rates)).max() <= max(decel, comfort) * PERIOD * (1 + 1e-6)
    cap = config.max_speed if axis < 3 else config.max_angular_speed
    assert rates.max() == pytest.approx(cap, rel=1e-3)  # it did run at the cap before braking
    # Braking took several updates (20 mm/s at 2 m/s^2: two; 2 deg/s at 4 rad/s^2: one to two).
    braking = np.flatnonzero((rates > 0) & (rates < cap * (1 - 1e-6)) & (np.arange(rates.size) > 10))
    assert braking.size >= 1


def test_a_stroke_wall_is_approached_at_the_stop_deceleration(geometry):
    # A stroke that ends 5 mm beyond the longest leg at home: pushing up (+z) lengthens every leg.
    home_lengths = inverse_kinematics(geometry, geometry.home_pose)
    config = AdmittanceConfig()
    short = dataclasses.replace(
        geometry,
        stroke=StrokeLimits(geometry.stroke.min_length, float(home_lengths.max()) + config.stroke_margin + 0.005),
    )
    stepper = AdmittanceStepper(short, PERIOD, config)
    poses = run_into(stepper, short.home_pose, [0.0, 0.0, 1.0], steps=1500)
    lengths = np.array([inverse_kinematics(short, q) for q in poses])
    limit = short.stroke.max_length - config.stroke_margin
    assert lengths.max() <= limit + 1e-9
    assert lengths[-1].max() == pytest.approx(limit, abs=2e-5)  # it got there
    rates = np.diff(poses[:, 2]) / PERIOD
    assert rates.max() == pytest.approx(config.max_speed, rel=1e-3)
    # The legs lengthen about as fast as z rises here, so the stop deceleration bounds z's too (a little
    # over it: the braking is on the fastest limb's rate).
    assert np.abs(np.diff(rates)).max() <= 1.05 * config.stop_deceleration * PERIOD


def test_the_stop_decelerations_are_far_above_the_comfort_ones():
    c = AdmittanceConfig()
    assert c.stop_deceleration >= 20 * c.max_acceleration
    assert c.stop_angular_deceleration >= 20 * c.max_angular_acceleration
    # From the speed caps to rest in 15 ms at most (three 5 ms updates).
    assert c.max_speed / c.stop_deceleration <= 0.015 and c.max_angular_speed / c.stop_angular_deceleration <= 0.015
