"""The simulated operator's push laws (core, no Drake)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.operator_model import (
    OperatorConfig,
    Phase,
    PushState,
    operator_wrench,
    pose_error,
    push_step,
    seen_velocity,
    update_push,
    wanted_speed,
)

CONFIG = OperatorConfig()
PERIOD = 5e-3
REGRIP = 2.0


def step(state, q, velocity=np.zeros(6), target=None, config=CONFIG):
    return push_step(state, q, velocity, target, config, PERIOD, REGRIP)


# --- The proportional law (operator_wrench) ------------------------------------------------------


def test_proportional_pushes_towards_the_target_within_bounds(geometry, rng):
    for _ in range(50):
        q = geometry.sample_workspace(1, rng)[0]
        target = geometry.sample_workspace(1, rng)[0]
        W, aligned = operator_wrench(q, target, CONFIG)
        assert not aligned
        F = W[:3]
        assert CONFIG.min_force - 1e-9 <= np.linalg.norm(F) <= CONFIG.max_force + 1e-9
        # Along the position error, and no torque while translating.
        np.testing.assert_allclose(
            F / np.linalg.norm(F), pose_error(q, target)[0] / np.linalg.norm(pose_error(q, target)[0])
        )
        assert np.all(W[3:] == 0)


def test_proportional_twists_about_the_remaining_rotation_then_lets_go(geometry):
    target = geometry.home_pose
    q = target.copy()
    q[3:] = [np.radians(2.0), np.radians(-1.0), np.radians(0.5)]
    W, aligned = operator_wrench(q, target, CONFIG)
    assert not aligned and np.all(W[:3] == 0)
    assert CONFIG.min_torque <= np.linalg.norm(W[3:]) <= CONFIG.max_torque
    # A small rotation about the torque axis (in B) reduces the error.
    axis = W[3:] / np.linalg.norm(W[3:])
    R_new = Rotation.from_rotvec(1e-3 * axis).as_matrix() @ rotation_matrix(q[3:])
    q_new = q.copy()
    q_new[3:] = Rotation.from_matrix(R_new).as_euler("ZYX")
    assert np.linalg.norm(pose_error(q_new, target)[1]) < np.linalg.norm(pose_error(q, target)[1]) - 0.9e-3
    W, aligned = operator_wrench(target + [1e-5, 0, 0, 0, 0, 0], target, CONFIG)
    assert aligned and np.all(W == 0)


def test_pose_error_of_a_pure_yaw():
    q = np.array([0, 0, 0.7, 0.0, 0, 0])
    target = np.array([0.01, 0, 0.7, 0.1, 0, 0])
    dp, dr = pose_error(q, target)
    np.testing.assert_allclose(dp, [0.01, 0, 0])
    np.testing.assert_allclose(dr, [0, 0, 0.1], atol=1e-15)
    assert np.linalg.norm(dr) == pytest.approx(0.1)


# --- The pieces of velocity tracking -------------------------------------------------------------


def test_seen_velocity_is_the_difference_of_two_poses_in_B(geometry):
    q0 = geometry.home_pose + [0.001, 0.002, -0.001, 0.01, -0.02, 0.03]
    w = np.array([0.02, -0.01, 0.03])  # rad/s, in B
    v = np.array([0.004, -0.002, 0.001])
    R1 = Rotation.from_rotvec(w * PERIOD).as_matrix() @ rotation_matrix(q0[3:])
    q1 = np.r_[q0[:3] + v * PERIOD, Rotation.from_matrix(R1).as_euler("ZYX")]
    np.testing.assert_allclose(seen_velocity(q1, q0, PERIOD), np.r_[v, w], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(seen_velocity(q0, q0, PERIOD), np.zeros(6))


def test_wanted_speed_is_the_error_over_the_approach_time_within_bounds():
    assert wanted_speed(0.006, 1.5, 4e-4, 0.01) == pytest.approx(0.004)
    assert wanted_speed(0.3, 1.5, 4e-4, 0.01) == 0.01
    assert wanted_speed(1e-5, 1.5, 4e-4, 0.01) == 4e-4


def test_update_push_integrates_the_speed_shortfall_within_bounds():
    kw = dict(gain=12000.0, max_push=150.0, period=PERIOD)
    # Not moving: the push rises by period * gain * wanted.
    assert update_push(60.0, 0.005, 0.0, **kw) == pytest.approx(60.0 + PERIOD * 12000.0 * 0.005)
    # Faster than wanted (or moving away): it falls, or rises faster.
    assert update_push(60.0, 0.005, 0.008, **kw) == pytest.approx(60.0 - PERIOD * 12000.0 * 0.003)
    assert update_push(60.0, 0.005, -0.005, **kw) == pytest.approx(60.0 + PERIOD * 12000.0 * 0.010)
    assert update_push(60.0, 0.005, 0.005, **kw) == 60.0
    # Bounded: never below 0 nor above max_push.
    assert update_push(149.9, 0.01, 0.0, **kw) == 150.0
    assert update_push(0.1, 0.001, 0.05, **kw) == 0.0


def test_bad_configs_are_rejected():
    OperatorConfig().validate()
    for field, value, match in [
        ("push_law", "shove", "push_law"),
        ("approach_time", 0.0, "approach_time"),
        ("force_gain", -1.0, "force_gain"),
        ("anticipation", math.nan, "anticipation"),
        ("min_approach_speed", 0.02, "min_approach_speed"),
        ("first_force", 200.0, "first_force"),
        ("tremor_force", -1.0, "tremor_force"),
    ]:
        with pytest.raises(ValueError, match=match):
            dataclasses.replace(OperatorConfig(), **{field: value}).validate()


# --- push_step: one sample -------------------------------------------------------------------------


@pytest.fixture
def target(geometry):
    return geometry.home_pose + [0.02, -0.01, 0.005, math.radians(1.0), math.radians(-0.5), 0.0]


def test_takes_hold_with_the_first_push_towards_the_target(geometry, target):
    q = geometry.home_pose
    state, W = step(PushState(), q, target=target)
    dp = pose_error(q, target)[0]
    ep = np.linalg.norm(dp)
    assert state.phase is Phase.TRANSLATE
    v_d = min(ep / CONFIG.approach_time, CONFIG.max_approach_speed)
    assert state.force == pytest.approx(CONFIG.first_force + PERIOD * CONFIG.force_gain * v_d)
    np.testing.assert_allclose(W[:3], state.force * dp / ep)
    assert np.all(W[3:] == 0)


def test_the_push_rises_while_nothing_moves_and_stays_within_max(geometry, target):
    state, q = PushState(), geometry.home_pose
    forces = []
    for _ in range(400):
        state, W = step(state, q, target=target)
        forces.append(np.linalg.norm(W[:3]))
    forces = np.array(forces)
    assert np.all(np.diff(forces) >= 0) and forces[0] < forces[50] < forces[100]
    assert forces[-1] == CONFIG.max_force and np.all(forces <= CONFIG.max_force)


def test_the_push_eases_off_when_the_platform_is_faster_than_wanted(geometry, target):
    q = geometry.home_pose
    dp = pose_error(q, target)[0]
    u = dp / np.linalg.norm(dp)
    state = PushState(Phase.TRANSLATE, force=100.0)
    wanted = min(np.linalg.norm(dp) / CONFIG.approach_time, CONFIG.max_approach_speed)
    fast = np.r_[2 * wanted * u, 0, 0, 0]
    forces = []
    for _ in range(200):
        state, W = step(state, q, fast, target)
        forces.append(np.linalg.norm(W[:3]))
    assert np.all(np.diff(forces) <= 0) and forces[0] < 100.0
    assert forces[-1] == 0.0 and min(forces) >= 0.0
    # At the wanted speed it holds the push.
    held, _ = step(PushState(Phase.TRANSLATE, force=80.0), q, np.r_[wanted * u, 0, 0, 0], target)
    assert held.force == pytest.approx(80.0)


def test_the_twist_tracks_the_angular_speed_the_same_way(geometry, target):
    q = target.copy()
    q[3:] += [0.01, -0.02, 0.015]  # on target in position, off in orientation
    dr = pose_error(q, target)[1]
    u = dr / np.linalg.norm(dr)
    wanted = wanted_speed(
        np.linalg.norm(dr),
        CONFIG.approach_time,
        CONFIG.min_approach_angular_speed,
        CONFIG.max_approach_angular_speed,
    )
    twisting = PushState(Phase.ROTATE, torque=30.0)
    expected = {
        0.0: 30.0 + PERIOD * CONFIG.torque_gain * wanted,
        1.0: 30.0,
        3.0: 30.0 - PERIOD * CONFIG.torque_gain * 2 * wanted,
    }
    for factor, torque in expected.items():
        state, W = step(twisting, q, np.r_[0, 0, 0, factor * wanted * u], target)
        assert state.phase is Phase.ROTATE and state.torque == pytest.approx(torque)
        np.testing.assert_allclose(W, np.r_[0, 0, 0, torque * u])
    # Bounded by max_torque.
    state, _ = step(PushState(Phase.ROTATE, torque=CONFIG.max_torque), q, target=target)
    assert state.torque == CONFIG.max_torque


def test_lets_go_within_the_tolerance_then_twists_then_lets_go_for_good(geometry, target):
    tol_p, tol_r = CONFIG.position_tolerance, CONFIG.orientation_tolerance
    # Position within its tolerance, orientation not: a pure twist about the rotation error.
    q = target.copy()
    q[0] -= 0.5 * tol_p
    q[5] -= 0.01
    state, W = step(PushState(Phase.TRANSLATE, force=70.0), q, target=target)
    assert state.phase is Phase.ROTATE and np.all(W[:3] == 0)
    dr = pose_error(q, target)[1]
    np.testing.assert_allclose(W[3:] / np.linalg.norm(W[3:]), dr / np.linalg.norm(dr))
    assert np.linalg.norm(W[3:]) == pytest.approx(state.torque) and state.torque >= CONFIG.first_torque
    # Both within: hands off.
    q[5] = target[5] - 0.5 * tol_r
    state, W = step(state, q, target=target)
    assert state.phase is Phase.ALIGNED and np.all(W == 0)


def test_lets_go_before_the_mark_when_about_to_reach_it(geometry, target):
    a = CONFIG.anticipation
    # 0.2 mm short of the target along x, coming at 2 mm/s: there in 0.1 s < anticipation.
    q = target - [0.2e-3, 0, 0, 0, 0, 0]
    state, _ = step(PushState(Phase.TRANSLATE, force=62.0), q, np.r_[2e-3, 0, 0, 0, 0, 0], target)
    assert state.phase is Phase.ALIGNED
    # At 1 mm/s it is 0.2 s away: keeps pushing.
    assert 0.2e-3 / 1e-3 > a
    state, W = step(PushState(Phase.TRANSLATE, force=62.0), q, np.r_[1e-3, 0, 0, 0, 0, 0], target)
    assert state.phase is Phase.TRANSLATE and W[0] > 0
    # The same for the twist: 0.01 deg short at 0.1 deg/s.
    q = target.copy()
    q[3] -= math.radians(0.01)
    state, W = step(PushState(Phase.ROTATE, torque=26.0), q, np.r_[0, 0, 0, 0, 0, math.radians(0.1)], target)
    assert state.phase is Phase.ALIGNED and not W.any()


def test_takes_hold_again_only_beyond_the_regrip_band_and_not_while_gliding_in(geometry, target):
    tol = CONFIG.position_tolerance
    aligned = PushState(Phase.ALIGNED)
    drift = target - [1.5 * tol, 0, 0, 0, 0, 0]  # beyond the tolerance, within 2x
    away = target - [2.5 * tol, 0, 0, 0, 0, 0]
    state, W = step(aligned, drift, target=target)
    assert state.phase is Phase.ALIGNED and not W.any()
    state, W = step(aligned, away, target=target)
    assert state.phase is Phase.TRANSLATE and W[0] == pytest.approx(state.force) and state.force > CONFIG.first_force
    # Beyond the band but gliding in (inside it within the anticipation): hands off.
    gliding = np.r_[2.0 * tol / CONFIG.anticipation, 0, 0, 0, 0, 0]
    state, W = step(aligned, away, gliding, target)
    assert state.phase is Phase.ALIGNED and not W.any()
    # Orientation the same way; while twisting, position drift inside the band is left alone.
    twist_off = target - [0, 0, 0, 0, 0, 2.5 * CONFIG.orientation_tolerance]
    assert step(aligned, twist_off, target=target)[0].phase is Phase.ROTATE
    dr = pose_error(twist_off, target)[1]
    assert np.linalg.norm(dr) == pytest.approx(2.5 * CONFIG.orientation_tolerance)
    turning_in = np.r_[0, 0, 0, dr / np.linalg.norm(dr) * 2.0 * CONFIG.orientation_tolerance / CONFIG.anticipation]
    assert step(aligned, twist_off, turning_in, target)[0].phase is Phase.ALIGNED
    twisting = PushState(Phase.ROTATE, torque=26.0)
    q = twist_off - [1.5 * tol, 0, 0, 0, 0, 0]
    assert step(twisting, q, target=target)[0].phase is Phase.ROTATE
    q = twist_off - [2.5 * tol, 0, 0, 0, 0, 0]
    state, _ = step(twisting, q, target=target)
    assert state.phase is Phase.TRANSLATE and state.force > CONFIG.first_force


# --- Closed loop against a toy machine -------------------------------------------------------------


def toy_alignment(config, bias, distance=0.01, duration=30.0):
    """1-D translation: the machine moves at gain (|P + bias| - 60) once that exceeds 60 N, stops below
    48 N (hysteresis), with the operator's reaction delay; returns (final error, samples with the
    hands on, peak overshoot past the target), m."""
    delay = round(config.reaction_delay / PERIOD)
    gain, threshold, release = 2.5e-4, 60.0, 48.0
    target = np.zeros(6)
    x, moving = -distance, False
    seen = [np.nan] * delay
    state, velocity, previous = PushState(), np.zeros(6), None
    pushing, overshoot = 0, 0.0
    for _ in range(int(duration / PERIOD)):
        seen.append(x)
        x_seen = seen.pop(0)
        if np.isnan(x_seen):
            continue
        q_seen = np.r_[x_seen, 0, 0, 0, 0, 0]
        if previous is not None:
            velocity += (1 - math.exp(-PERIOD / config.speed_time_constant)) * (
                seen_velocity(q_seen, previous, PERIOD) - velocity
            )
        previous = q_seen
        if config.push_law == "velocity_tracking":
            state, W = push_step(state, q_seen, velocity, target, config, PERIOD, REGRIP)
        else:
            W, _ = operator_wrench(q_seen, target, config)
        pushing += bool(W.any())
        reading = W[0] + bias
        magnitude = abs(reading)
        moving = magnitude > threshold or (moving and magnitude >= release)
        x += PERIOD * gain * max(0.0, magnitude - threshold) * math.copysign(1.0, reading) if moving else 0.0
        overshoot = max(overshoot, x)
    return abs(x), pushing, overshoot


@pytest.mark.parametrize("bias", [-30.0, -8.0, 0.0, 8.0, 25.0])
def test_finds_the_push_that_moves_the_machine_whatever_the_reading_adds(bias):
    error, pushing, overshoot = toy_alignment(CONFIG, bias)
    assert error <= REGRIP * CONFIG.position_tolerance
    assert overshoot <= REGRIP * CONFIG.position_tolerance
    assert 0 < pushing < int(20.0 / PERIOD)  # lets go, and within 20 s


def test_a_fixed_floor_push_that_reads_below_the_threshold_stalls():
    # What the velocity law fixes: 61 N that reads as 53 N never moves the machine.
    proportional = dataclasses.replace(CONFIG, push_law="proportional", min_force=61.0, force_per_metre=0.0)
    error, _, _ = toy_alignment(proportional, -8.0)
    assert error == pytest.approx(0.01)
