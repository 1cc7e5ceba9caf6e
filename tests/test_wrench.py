"""Screw matrix G and the leg wrench G f, checked against independent physics."""

import numpy as np

from spft_drake.core.kinematics import forward_kinematics, inverse_kinematics, pose_rate_to_twist, rotation_matrix
from spft_drake.core.wrench import (
    leg_directions,
    leg_wrench,
    limb_forces_for_wrench,
    screw_matrix,
    wrench_of_force_at_point,
)

# The paper's known load (section 4.1): 15 kg hung at the through-hole, g = 10.
HOLE_P = np.array([302.874, -175.192, 89.64]) * 1e-3
KNOWN_LOAD_WRENCH = np.array([0.0, 0.0, -150.0, 26.2788, 45.4311, 0.0])


def _fd_length_jacobian(geometry, q, h=1e-6):
    return np.column_stack(
        [
            (inverse_kinematics(geometry, q + h * e) - inverse_kinematics(geometry, q - h * e)) / (2 * h)
            for e in np.eye(6)
        ]
    )


def test_G_is_dual_to_the_ik_velocity_jacobian(geometry, rng):
    # Virtual work: a wrench W in P does work W . twist_P; limbs with tension f
    # absorb f . l'. With l' = (dl/dq) q' and twist_P = T(q) q', equilibrium
    # W = G f for every f requires dl/dq = G^T T. dl/dq here is finite-differenced.
    for q in geometry.sample_workspace(20, rng):
        J_fd = _fd_length_jacobian(geometry, q)
        G = screw_matrix(geometry, q)
        np.testing.assert_allclose(G.T @ pose_rate_to_twist(q), J_fd, atol=1e-8)


def test_G_columns_are_unit_line_coordinates(geometry, rng):
    q = geometry.sample_workspace(100, rng)
    G = screw_matrix(geometry, q)
    S, S0 = G[:, :3, :], G[:, 3:, :]
    np.testing.assert_allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-14)
    # Plücker condition: the moment part is orthogonal to the direction.
    np.testing.assert_allclose(np.einsum("nki,nki->ni", S, S0), 0.0, atol=1e-14)


def test_leg_direction_points_from_base_to_platform(geometry):
    q = geometry.home_pose
    S = leg_directions(geometry, q)
    # At the home pose R = I, so S_i is (A_i + M - B_i) normalised.
    d = geometry.A + q[:3] - geometry.B
    np.testing.assert_allclose(S, d / np.linalg.norm(d, axis=1)[:, None], atol=1e-15)
    assert np.all(S[:, 2] > 0)


def test_known_load_round_trip_through_fk_and_G(geometry):
    # The paper's case: the wrench of 15 kg at the hole, the limb forces that
    # react it, then back through FK (from lengths) and G.
    q = geometry.home_pose
    expected = wrench_of_force_at_point([0.0, 0.0, -150.0], HOLE_P)
    np.testing.assert_allclose(expected, KNOWN_LOAD_WRENCH, atol=1e-9)
    f = limb_forces_for_wrench(geometry, q, expected)
    fk = forward_kinematics(geometry, inverse_kinematics(geometry, q))
    assert fk.ok
    np.testing.assert_allclose(leg_wrench(geometry, fk.pose, f), KNOWN_LOAD_WRENCH, atol=1e-9)


def test_unloaded_platform_puts_every_leg_in_compression(geometry, rng):
    w = geometry.platform.mass * geometry.gravity
    for q in geometry.sample_workspace(50, rng):
        F = rotation_matrix(q[3:]).T @ np.array([0.0, 0.0, -w])
        W = wrench_of_force_at_point(F, geometry.platform.barycenter)
        assert np.all(limb_forces_for_wrench(geometry, q, W) < 0)


def test_leg_wrench_balances_forces_on_the_platform(geometry, rng):
    # Independent statics: sum the leg forces on the platform as 3D vectors at
    # the joints; the applied wrench they react is minus their resultant.
    q = geometry.sample_workspace(1, rng)[0]
    f = rng.normal(0, 100, 6)

    R = rotation_matrix(q[3:])
    total_F = np.zeros(3)
    total_M = np.zeros(3)
    for i in range(6):
        # Tension f pulls the platform joint towards the base joint.
        u_B = (geometry.B[i] - (R @ geometry.A[i] + q[:3])) / inverse_kinematics(geometry, q)[i]
        force_on_platform_P = R.T @ (f[i] * u_B)
        total_F += force_on_platform_P
        total_M += np.cross(geometry.A[i], force_on_platform_P)
    np.testing.assert_allclose(leg_wrench(geometry, q, f), -np.concatenate([total_F, total_M]), atol=1e-10)


def test_cond_G_over_the_workspace_is_as_designed(geometry, rng):
    q = geometry.sample_workspace(2000, rng)
    cond = np.linalg.cond(screw_matrix(geometry, q))
    assert 3.3 < cond.min() and cond.max() < 4.3


def test_batch_matches_single(geometry, rng):
    q = geometry.sample_workspace(10, rng)
    f = rng.normal(0, 200, (10, 6))
    W = leg_wrench(geometry, q, f)
    for k in range(10):
        np.testing.assert_allclose(W[k], screw_matrix(geometry, q[k]) @ f[k], atol=1e-12)


def _off_plane(geometry, rng):
    """The platform with every joint centre moved by a few centimetres in all three axes (none in a plane)."""
    import dataclasses

    return dataclasses.replace(
        geometry,
        A=np.asarray(geometry.A) + rng.uniform(-0.03, 0.03, (6, 3)),
        B=np.asarray(geometry.B) + rng.uniform(-0.03, 0.03, (6, 3)),
    )


def test_the_per_sample_formulas_hold_for_joints_off_the_platform_plane(geometry, rng):
    # The reference platform's joint centres lie in two planes (z = 0 in P and in B), where a wrong sign on
    # a z term cannot show: the loop's per-sample G f and leg directions on a machine whose joints do not.
    from spft_drake.core.wrench import leg_directions_one

    skewed = _off_plane(geometry, rng)
    for q in skewed.sample_workspace(8, rng):
        f = rng.normal(0, 300, 6)
        np.testing.assert_allclose(leg_wrench(skewed, q, f), screw_matrix(skewed, q) @ f, atol=1e-9)
        one = np.array(leg_directions_one(skewed, q))
        np.testing.assert_allclose(one[:, :3], leg_directions(skewed, q), atol=1e-12)
        np.testing.assert_allclose(one[:, 3], inverse_kinematics(skewed, q), atol=1e-12)


def test_one_pose_with_many_force_samples_and_many_poses_with_one_force(geometry, rng):
    q = geometry.sample_workspace(5, rng)
    f = rng.normal(0, 200, (5, 6))
    many_forces = leg_wrench(geometry, q[0], f)
    many_poses = leg_wrench(geometry, q, f[0])
    for k in range(5):
        np.testing.assert_allclose(many_forces[k], screw_matrix(geometry, q[0]) @ f[k], atol=1e-9)
        np.testing.assert_allclose(many_poses[k], screw_matrix(geometry, q[k]) @ f[0], atol=1e-9)


def test_forces_at_points_in_batches(rng):
    from spft_drake.core.wrench import wrench_about_point

    F, p = rng.normal(size=(7, 3)), rng.normal(size=3)
    W = wrench_of_force_at_point(F, p)
    assert W.shape == (7, 6)
    np.testing.assert_allclose(W[:, 3:], np.cross(p, F), atol=1e-12)
    np.testing.assert_allclose(wrench_about_point(W, p)[:, 3:], 0.0, atol=1e-12)
