"""IK/FK round trips and FK failure detection (numeric core)."""

import numpy as np
import pytest

from spft_drake.core.kinematics import (
    FkStatus,
    forward_kinematics,
    forward_kinematics_batch,
    inverse_kinematics,
    length_jacobian,
    rotation_matrix,
)


def test_rotation_matches_scipy_zyx(rng):
    from scipy.spatial.transform import Rotation

    angles = rng.uniform(-1, 1, size=(50, 3))
    expected = Rotation.from_euler("ZYX", angles).as_matrix()
    np.testing.assert_allclose(rotation_matrix(angles), expected, atol=1e-15)
    np.testing.assert_allclose(rotation_matrix(angles[7]), expected[7], atol=1e-15)


def test_ik_single_matches_batch_and_definition(geometry, rng):
    q = geometry.sample_workspace(20, rng)
    batch = inverse_kinematics(geometry, q)
    for k in range(20):
        R = rotation_matrix(q[k, 3:])
        direct = [np.linalg.norm(R @ geometry.A[i] + q[k, :3] - geometry.B[i]) for i in range(6)]
        np.testing.assert_allclose(inverse_kinematics(geometry, q[k]), direct, rtol=0, atol=1e-15)
        np.testing.assert_allclose(batch[k], direct, rtol=0, atol=1e-15)


def test_fk_round_trip_batch_10000(geometry, rng):
    q = geometry.sample_workspace(10_000, rng)
    # Include the workspace corners, where FK is hardest.
    lo, hi = geometry.pose_bounds()
    corners = np.array([[lo[j] if (k >> j) & 1 else hi[j] for j in range(6)] for k in range(64)])
    q = np.vstack([q, corners])
    result = forward_kinematics_batch(geometry, inverse_kinematics(geometry, q))
    assert np.all(result.ok)
    err = np.abs(result.poses - q)
    assert err[:, :3].max() < 1e-9
    assert err[:, 3:].max() < 1e-9


def test_fk_round_trip_single_10000_warm_and_cold(geometry, rng):
    q = geometry.sample_workspace(10_000, rng)
    lengths = inverse_kinematics(geometry, q)
    worst = 0.0
    previous = None
    for k in range(q.shape[0]):
        # Alternate cold starts and warm starts from the previous sample.
        r = forward_kinematics(geometry, lengths[k], None if k % 2 == 0 else previous)
        assert r.status is FkStatus.OK, (k, r)
        worst = max(worst, np.abs(r.pose - q[k]).max())
        previous = r.pose
    assert worst < 1e-9


def test_length_jacobian_matches_finite_differences(geometry, rng):
    for q in geometry.sample_workspace(5, rng):
        J = length_jacobian(geometry, q)
        h = 1e-6
        fd = np.column_stack(
            [
                (inverse_kinematics(geometry, q + h * e) - inverse_kinematics(geometry, q - h * e)) / (2 * h)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_fk_reports_lengths_outside_stroke(geometry):
    lengths = inverse_kinematics(geometry, geometry.home_pose)
    lengths[2] = geometry.stroke.max_length + 0.01
    r = forward_kinematics(geometry, lengths)
    assert r.status is FkStatus.STROKE and not r.ok
    assert np.all(np.isnan(r.pose))
    b = forward_kinematics_batch(geometry, lengths[None])
    assert b.status[0] is FkStatus.STROKE


def test_fk_reports_nonfinite(geometry):
    lengths = inverse_kinematics(geometry, geometry.home_pose)
    lengths[0] = np.nan
    assert forward_kinematics(geometry, lengths).status is FkStatus.NONFINITE
    assert forward_kinematics_batch(geometry, lengths[None]).status[0] is FkStatus.NONFINITE


def test_fk_reports_inconsistent_lengths(geometry):
    # Within the stroke, but no pose in (or near) the workspace produces them:
    # alternate short and long legs by a quarter of the stroke.
    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    lengths = np.array([lo, hi, lo, hi, lo, hi]) + np.array([1, -1, 1, -1, 1, -1]) * 0.005
    r = forward_kinematics(geometry, lengths)
    assert not r.ok
    assert r.status in (FkStatus.NO_CONVERGENCE, FkStatus.OUTSIDE_WORKSPACE)
    if r.status is FkStatus.NO_CONVERGENCE:
        assert np.all(np.isnan(r.pose))
    b = forward_kinematics_batch(geometry, np.vstack([lengths, inverse_kinematics(geometry, geometry.home_pose)]))
    assert not b.ok[0] and b.ok[1]
    np.testing.assert_allclose(b.poses[1], geometry.home_pose, atol=1e-10)


def test_fk_never_returns_a_stale_pose(geometry):
    # A warm start from a valid pose plus unreachable lengths must not return
    # the warm start.
    q0 = geometry.home_pose
    lengths = inverse_kinematics(geometry, q0) * np.array([1.2, 0.85, 1.2, 0.85, 1.2, 0.85])
    lengths = np.clip(lengths, geometry.stroke.min_length, geometry.stroke.max_length)
    r = forward_kinematics(geometry, lengths, q0, max_iterations=3)
    assert not r.ok
    assert not np.allclose(r.pose, q0, equal_nan=False)


def test_angle_rates_invert_the_angular_velocity_map(rng):
    from spft_drake.core.kinematics import angle_rates_from_angular_velocity, angular_velocity_map

    for _ in range(50):
        angles = rng.uniform(-0.5, 0.5, 3)
        rates = rng.normal(size=3)
        omega = angular_velocity_map(angles) @ rates
        np.testing.assert_allclose(angle_rates_from_angular_velocity(angles, omega), rates, atol=1e-12)


def _skew_vector(S):
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def test_angular_velocity_map_matches_the_rotation_rate(rng):
    # omega_B^ = R' R^T: differentiate R numerically along each angle rate.
    from spft_drake.core.kinematics import angular_velocity_map

    h = 1e-6
    angles = rng.uniform(-0.6, 0.6, size=(8, 3))
    E_batch = angular_velocity_map(angles)
    assert E_batch.shape == (8, 3, 3)
    for k, a in enumerate(angles):
        rates = rng.normal(size=3)
        R_dot = (rotation_matrix(a + h * rates) - rotation_matrix(a - h * rates)) / (2 * h)
        omega = _skew_vector(R_dot @ rotation_matrix(a).T)
        np.testing.assert_allclose(angular_velocity_map(a) @ rates, omega, atol=1e-8)
        np.testing.assert_allclose(E_batch[k], angular_velocity_map(a), atol=0)


def test_pose_rate_to_twist_gives_the_platform_twist_in_p(rng):
    # v_P = R^T M', omega_P = R^T omega_B, each from finite differences of the pose.
    from spft_drake.core.kinematics import pose_rate_to_twist

    h = 1e-6
    qs = np.column_stack([rng.uniform(-0.05, 0.05, (6, 3)), rng.uniform(-0.3, 0.3, (6, 3))])
    T_batch = pose_rate_to_twist(qs)
    assert T_batch.shape == (6, 6, 6)
    for k, q in enumerate(qs):
        q_dot = rng.normal(size=6)
        R = rotation_matrix(q[3:])
        R_dot = (rotation_matrix(q[3:] + h * q_dot[3:]) - rotation_matrix(q[3:] - h * q_dot[3:])) / (2 * h)
        twist = np.concatenate([R.T @ q_dot[:3], R.T @ _skew_vector(R_dot @ R.T)])
        np.testing.assert_allclose(pose_rate_to_twist(q) @ q_dot, twist, atol=1e-8)
        np.testing.assert_allclose(T_batch[k], pose_rate_to_twist(q), atol=0)


def test_leg_vectors_run_from_the_base_joint_to_the_platform_joint(geometry, rng):
    from spft_drake.core.kinematics import leg_vectors

    q = geometry.sample_workspace(3, rng)
    L, RA, R = leg_vectors(geometry, q)
    for k in range(3):
        np.testing.assert_allclose(R[k], rotation_matrix(q[k, 3:]), atol=0)
        for i in range(6):
            platform_joint = R[k] @ geometry.A[i] + q[k, :3]
            np.testing.assert_allclose(RA[k, i], R[k] @ geometry.A[i], atol=1e-15)
            np.testing.assert_allclose(L[k, i], platform_joint - geometry.B[i], atol=1e-15)


def test_length_jacobian_batch_matches_one_pose_at_a_time(geometry, rng):
    q = geometry.sample_workspace(4, rng)
    J = length_jacobian(geometry, q)
    assert J.shape == (4, 6, 6)
    for k in range(4):
        np.testing.assert_allclose(J[k], length_jacobian(geometry, q[k]), atol=1e-15)


def test_linearised_guess_is_first_order_about_home(geometry, rng):
    from spft_drake.core.kinematics import linearised_guess

    home = geometry.home_pose
    direction = rng.normal(size=6) * np.array([1, 1, 1, 0.1, 0.1, 0.1])
    errors = []
    for s in (1e-3, 2e-3):
        q = home + s * direction
        guess = linearised_guess(geometry, inverse_kinematics(geometry, q))
        errors.append(np.abs(guess - q).max())
    # The error of a first-order guess is second order: doubling the step quadruples it.
    assert 0 < errors[0] < 1e-4 * np.abs(direction).max()
    np.testing.assert_allclose(errors[1] / errors[0], 4.0, rtol=0.05)
    np.testing.assert_allclose(linearised_guess(geometry, inverse_kinematics(geometry, home)), home, atol=1e-14)
    batch = np.vstack([inverse_kinematics(geometry, home + 1e-3 * direction), inverse_kinematics(geometry, home)])
    guesses = linearised_guess(geometry, batch)
    np.testing.assert_allclose(guesses[0], linearised_guess(geometry, batch[0]), atol=1e-15)
    np.testing.assert_allclose(guesses[1], home, atol=1e-14)


def test_newton_steps_are_clipped_to_the_step_limits_keeping_direction():
    from spft_drake.core.fk_result import MAX_STEP_ROTATION, MAX_STEP_TRANSLATION, _clip_step

    small = np.array([0.01, -0.02, 0.03, 0.01, 0.02, -0.03])
    np.testing.assert_array_equal(_clip_step(small), small)
    long_translation = np.array([0.0, -0.4, 0.1, 0.0, 0.05, 0.0])
    clipped = _clip_step(long_translation)
    np.testing.assert_allclose(clipped, long_translation * MAX_STEP_TRANSLATION / 0.4, rtol=1e-15)
    long_rotation = np.array([0.01, 0.0, 0.0, 0.0, 0.0, -0.8])
    np.testing.assert_allclose(_clip_step(long_rotation), long_rotation * MAX_STEP_ROTATION / 0.8, rtol=1e-15)
    # Each limit applies to its own three coordinates: alpha counts as a rotation.
    turn = np.array([0.01, 0.0, 0.0, 0.15, 0.0, 0.0])
    np.testing.assert_array_equal(_clip_step(turn), turn)
    far_turn = np.array([0.01, 0.0, 0.0, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(_clip_step(far_turn), far_turn * MAX_STEP_ROTATION / 0.5, rtol=1e-15)
    batch = _clip_step(np.vstack([small, long_translation, long_rotation]))
    np.testing.assert_allclose(batch, [small, clipped, _clip_step(long_rotation)], rtol=1e-15)


def test_stroke_limits_themselves_are_inside(geometry):
    from spft_drake.core.kinematics import _precheck

    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    lengths = np.array(
        [
            [lo, hi, lo, hi, lo, hi],
            [lo - 1e-9, hi, lo, hi, lo, hi],
            [lo, hi + 1e-9, lo, hi, lo, hi],
            [lo] * 5 + [np.inf],
        ]
    )
    finite, inside = _precheck(geometry, lengths)
    np.testing.assert_array_equal(finite, [True, True, True, False])
    np.testing.assert_array_equal(inside[:3], [True, False, False])


def test_batch_result_items_are_the_single_results(geometry, rng):
    q = geometry.sample_workspace(3, rng)
    lengths = inverse_kinematics(geometry, q)
    lengths[1, 0] = np.nan
    batch = forward_kinematics_batch(geometry, lengths)
    assert len(batch) == 3
    np.testing.assert_array_equal(batch.ok, [True, False, True])
    for k in range(3):
        item = batch[k]
        assert item.status is batch.status[k] and item.ok == batch.ok[k]
        assert isinstance(item.iterations, int) and item.iterations == batch.iterations[k]
        assert isinstance(item.residual, float)
        np.testing.assert_array_equal(item.residual, batch.residual[k])  # NaN where not evaluated
        np.testing.assert_array_equal(item.pose, batch.poses[k])
        item.pose[:] = 0.0  # a copy: the batch keeps its poses
    np.testing.assert_allclose(batch.poses[0], q[0], atol=1e-9)
    assert batch.iterations[0] >= 1 and batch.residual[0] <= 1e-12


def test_least_squares_reference_solves_and_reports_like_newton(geometry, rng):
    from spft_drake.core.kinematics import forward_kinematics_least_squares

    for q in geometry.sample_workspace(3, rng):
        lengths = inverse_kinematics(geometry, q)
        for start in (None, q + 0.002, np.full(6, np.nan)):
            r = forward_kinematics_least_squares(geometry, lengths, start)
            assert r.status is FkStatus.OK and r.ok
            np.testing.assert_allclose(r.pose, q, atol=1e-10)
            assert 0 <= r.residual <= 1e-12 and r.iterations >= 1
    home_lengths = inverse_kinematics(geometry, geometry.home_pose)
    bad = home_lengths.copy()
    bad[3] = np.nan
    r = forward_kinematics_least_squares(geometry, bad)
    assert r.status is FkStatus.NONFINITE and np.all(np.isnan(r.pose)) and r.iterations == 0
    assert r.pose.shape == (6,) and np.isnan(r.residual)
    bad[3] = geometry.stroke.min_length - 1e-3
    r = forward_kinematics_least_squares(geometry, bad)
    assert r.status is FkStatus.STROKE and r.pose.shape == (6,)
    # A warm start at the answer takes fewer evaluations than the linearised guess.
    cold = forward_kinematics_least_squares(geometry, lengths)
    assert forward_kinematics_least_squares(geometry, lengths, q).iterations < cold.iterations
    # The tolerance is the largest residual accepted: exactly the residual reached is accepted.
    assert forward_kinematics_least_squares(geometry, lengths, tolerance=cold.residual).ok
    # A reachable pose outside the workspace box: solved, flagged.
    lo, hi = geometry.pose_bounds()
    outside = geometry.home_pose.copy()
    outside[0] = hi[0] + 0.01
    r = forward_kinematics_least_squares(geometry, inverse_kinematics(geometry, outside), outside)
    assert r.status is FkStatus.OUTSIDE_WORKSPACE and not r.ok
    np.testing.assert_allclose(r.pose, outside, atol=1e-10)
    # A tolerance below rounding is never met: no convergence, a NaN pose and the residual it stopped at.
    r = forward_kinematics_least_squares(geometry, lengths, tolerance=1e-30)
    assert r.status is FkStatus.NO_CONVERGENCE and np.all(np.isnan(r.pose)) and 1e-30 < r.residual < 1e-12
    assert r.pose.shape == (6,) and isinstance(r.iterations, int) and r.iterations >= 1
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        forward_kinematics_least_squares(geometry, home_lengths[:5])


def test_fk_solver_is_cached_and_reachable_from_kinematics(geometry):
    from spft_drake.core import fk_solver as fk_module
    from spft_drake.core import kinematics

    assert kinematics.fk_solver(geometry) is kinematics.fk_solver(geometry)
    assert kinematics.fk_solver(geometry) is fk_module.fk_solver(geometry)
    assert kinematics.FkSolver is fk_module.FkSolver and kinematics.FkTrack is fk_module.FkTrack
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        kinematics.nothing_here  # noqa: B018


def test_fk_passes_its_start_tolerance_and_iteration_limit_on(geometry, rng):
    q = geometry.sample_workspace(2, rng)
    lengths = inverse_kinematics(geometry, q)
    cold = forward_kinematics(geometry, lengths[0])
    warm = forward_kinematics(geometry, lengths[0], q[0])
    assert warm.ok and warm.iterations < cold.iterations
    loose = forward_kinematics(geometry, lengths[0], tolerance=1e-3)
    assert loose.ok and loose.iterations < cold.iterations and loose.residual > 1e-12
    far = geometry.home_pose + geometry.workspace.half_widths  # a far start: one iteration is not enough
    assert forward_kinematics(geometry, lengths[0], far, max_iterations=1).status is FkStatus.NO_CONVERGENCE
    batch_cold = forward_kinematics_batch(geometry, lengths)
    batch_warm = forward_kinematics_batch(geometry, lengths, q)
    assert np.all(batch_warm.iterations < batch_cold.iterations)
    batch_loose = forward_kinematics_batch(geometry, lengths, tolerance=1e-3)
    assert np.all(batch_loose.ok) and np.all(batch_loose.iterations < batch_cold.iterations)
    stopped = forward_kinematics_batch(geometry, lengths, np.vstack([far, far]), max_iterations=1)
    assert all(s is FkStatus.NO_CONVERGENCE for s in stopped.status)
