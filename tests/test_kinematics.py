"""IK/FK round trips and FK failure detection (numeric core)."""

import numpy as np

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
