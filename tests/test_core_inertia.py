"""The inertial wrench of the moving rigid system and of the legs (spft_drake.core.inertia).

References: Drake's inverse dynamics of a free body (gravity off), with its
angular velocity and acceleration from Drake's own roll-pitch-yaw maps; a
finite difference of the body's momentum about a point fixed in B (numpy
only, no use of the module's kinematics); and, for the legs, a finite
difference of each leg's angular momentum about its base joint.
"""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces, RotationalInertia, SpatialInertia

from spft_drake.core.inertia import (
    body_motion,
    inertial_wrench,
    inertial_wrench_from_pose_motion,
    leg_inertial_wrench,
    leg_rotational_inertia,
    motion_wrench,
    setpoint_motion,
    setpoint_weights,
    twist_and_rate,
)
from spft_drake.core.kinematics import pose_rate_to_twist, rotation_matrix

MASS = 198.8
BARYCENTER = np.array([0.072, 0.048, 0.295])


def _inertia() -> np.ndarray:
    # A physical inertia with products of inertia: a box's, turned.
    rotated = RotationalInertia(19.0, 24.0, 18.0).ReExpress(RotationMatrix(RollPitchYaw(0.3, -0.7, 1.1)))
    return rotated.CopyToFullMatrix3()


def _motions(rng, geometry, n):
    """n random (q, q', q'') in and around the workspace, at and beyond alignment rates."""
    out = []
    for _ in range(n):
        q = geometry.home_pose + rng.uniform(-1, 1, 6) * np.r_[0.05, 0.05, 0.05, 0.09, 0.09, 0.09]
        qd = rng.normal(0, 1, 6) * np.r_[0.05, 0.05, 0.05, 0.1, 0.1, 0.1]
        qdd = rng.normal(0, 1, 6) * np.r_[0.2, 0.2, 0.2, 0.3, 0.3, 0.3]
        out.append((q, qd, qdd))
    return out


def _drake_free_body():
    plant = MultibodyPlant(0.0)
    inertia = _inertia()
    I = RotationalInertia(*np.diag(inertia), inertia[0, 1], inertia[0, 2], inertia[1, 2])
    body = plant.AddRigidBody("rigid_system", SpatialInertia.MakeFromCentralInertia(MASS, BARYCENTER, I))
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    return plant, body, inertia


def _drake_angular_motion(q, qd, qdd):
    """omega and alpha of P in B, expressed in B, from Drake's RollPitchYaw maps (rpy = [gamma, beta, alpha])."""
    rpy = RollPitchYaw(q[5], q[4], q[3])
    rpy_dt, rpy_ddt = qd[[5, 4, 3]], qdd[[5, 4, 3]]
    omega = rpy.CalcAngularVelocityInParentFromRpyDt(rpy_dt)
    # rpy'' is affine in alpha: solve it for alpha.
    offset = rpy.CalcRpyDDtFromRpyDtAndAngularAccelInParent(rpy_dt, np.zeros(3))
    K = np.column_stack([rpy.CalcRpyDDtFromRpyDtAndAngularAccelInParent(rpy_dt, e) - offset for e in np.eye(3)])
    return omega, np.linalg.solve(K, rpy_ddt - offset)


def test_rigid_wrench_is_minus_drake_inverse_dynamics(geometry, rng):
    plant, body, inertia = _drake_free_body()
    context = plant.CreateDefaultContext()
    for q, qd, qdd in _motions(rng, geometry, 20):
        R = RotationMatrix(RollPitchYaw(q[5], q[4], q[3]))
        np.testing.assert_allclose(R.matrix(), rotation_matrix(q[3:]), atol=1e-15)
        plant.SetPositions(context, np.r_[R.ToQuaternion().wxyz(), q[:3]])
        omega, alpha = _drake_angular_motion(q, qd, qdd)
        # A free body's generalized velocities are [w_WB_W; v_WBo_W], its forces [torque about Bo; force] in W.
        plant.SetVelocities(context, np.r_[omega, qd[:3]])
        tau = plant.CalcInverseDynamics(context, np.r_[alpha, qdd[:3]], MultibodyForces(plant))
        expected = -np.r_[R.matrix().T @ tau[3:], R.matrix().T @ tau[:3]]
        actual = inertial_wrench_from_pose_motion(MASS, BARYCENTER, inertia, q, qd, qdd)
        np.testing.assert_allclose(actual, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
        # The same through the twist and its rate.
        twist, twist_rate = twist_and_rate(q, qd, qdd)
        np.testing.assert_allclose(twist, pose_rate_to_twist(q) @ qd, atol=1e-15)
        np.testing.assert_allclose(
            inertial_wrench(MASS, BARYCENTER, inertia, twist, twist_rate), expected, atol=1e-10 * np.abs(expected).max()
        )


def test_rigid_wrench_is_minus_momentum_rate(geometry, rng):
    # Momentum about o0 (fixed in B) along q(t) = q + q' t + q'' t^2 / 2, by
    # finite differences only: p = m v_C, K = p_C x p + R I R^T omega, with
    # [omega]x = R' R^T. The d'Alembert wrench at o1 in P is
    # -R^T [p'; K' - M x p'].
    inertia = _inertia()
    h = 1e-4

    def pose(q, qd, qdd, t):
        return q + qd * t + 0.5 * qdd * t * t

    def omega(q, qd, qdd, t):
        Rd = (rotation_matrix(pose(q, qd, qdd, t + h)[3:]) - rotation_matrix(pose(q, qd, qdd, t - h)[3:])) / (2 * h)
        W = Rd @ rotation_matrix(pose(q, qd, qdd, t)[3:]).T
        return np.array([W[2, 1], W[0, 2], W[1, 0]])

    def momentum(q, qd, qdd, t):
        x = pose(q, qd, qdd, t)
        R = rotation_matrix(x[3:])
        w = omega(q, qd, qdd, t)
        p_C = x[:3] + R @ BARYCENTER
        v_C = (pose(q, qd, qdd, t + h)[:3] - pose(q, qd, qdd, t - h)[:3]) / (2 * h) + np.cross(w, R @ BARYCENTER)
        p = MASS * v_C
        return p, np.cross(p_C, p) + R @ inertia @ R.T @ w

    H = 1e-3
    for q, qd, qdd in _motions(rng, geometry, 10):
        (p1, K1), (p0, K0) = momentum(q, qd, qdd, H), momentum(q, qd, qdd, -H)
        force, torque_o0 = (p1 - p0) / (2 * H), (K1 - K0) / (2 * H)
        R = rotation_matrix(q[3:])
        expected = -np.r_[R.T @ force, R.T @ (torque_o0 - np.cross(q[:3], force))]
        actual = inertial_wrench_from_pose_motion(MASS, BARYCENTER, inertia, q, qd, qdd)
        np.testing.assert_allclose(actual, expected, atol=1e-5 * np.abs(expected).max())


def test_a_pure_translation_is_m_a_at_the_barycenter(geometry):
    q = geometry.home_pose.copy()
    accel = np.array([0.05, -0.02, 0.01])
    w = inertial_wrench_from_pose_motion(MASS, BARYCENTER, _inertia(), q, np.zeros(6), np.r_[accel, 0, 0, 0])
    np.testing.assert_allclose(w[:3], -MASS * accel, rtol=1e-14)
    np.testing.assert_allclose(w[3:], np.cross(BARYCENTER, -MASS * accel), rtol=1e-14)


def test_single_sample_and_batch_agree(geometry, rng):
    inertia = _inertia()
    motions = _motions(rng, geometry, 8)
    q, qd, qdd = (np.array(x) for x in zip(*motions, strict=True))
    batch_rigid = inertial_wrench_from_pose_motion(MASS, BARYCENTER, inertia, q, qd, qdd)
    batch_legs = leg_inertial_wrench(geometry, q, qd, qdd, 0.3)
    batch_both = motion_wrench(MASS, BARYCENTER, inertia, q, qd, qdd, geometry=geometry, leg_own_inertia=0.3)
    np.testing.assert_allclose(batch_both, batch_rigid + batch_legs, atol=1e-12)
    for k in range(len(motions)):
        rigid = inertial_wrench_from_pose_motion(MASS, BARYCENTER, inertia, q[k], qd[k], qdd[k])
        legs = leg_inertial_wrench(geometry, q[k], qd[k], qdd[k], 0.3)
        both = motion_wrench(MASS, BARYCENTER, inertia, q[k], qd[k], qdd[k], geometry=geometry, leg_own_inertia=0.3)
        np.testing.assert_allclose(rigid, batch_rigid[k], atol=1e-12)
        np.testing.assert_allclose(legs, batch_legs[k], atol=1e-12)
        np.testing.assert_allclose(both, rigid + legs, atol=1e-12)
        np.testing.assert_allclose(motion_wrench(MASS, BARYCENTER, inertia, q[k], qd[k], qdd[k]), rigid, atol=0)
    v, omega, a_o, alpha = body_motion(q, qd, qdd)
    assert v.shape == omega.shape == a_o.shape == alpha.shape == (8, 3)


def _leg_reference(geometry, q, qd, qdd, own):
    """sum over legs of (u x dH_i/dt) / l at A_i, H_i = J_i(l) u x u' about B_i, by finite differences."""
    h = 1e-4

    def legs(t):
        x = q + qd * t + 0.5 * qdd * t * t
        R = rotation_matrix(x[3:])
        L = geometry.A @ R.T + x[:3] - geometry.B  # base joint to platform joint, in B
        return L, np.linalg.norm(L, axis=1)

    def momentum(t):
        (L1, l1), (L0, l0), (L, l) = legs(t + h), legs(t - h), legs(t)
        u, u_dot = L / l[:, None], (L1 / l1[:, None] - L0 / l0[:, None]) / (2 * h)
        return leg_rotational_inertia(geometry, l, own)[:, None] * np.cross(u, u_dot)

    H = 1e-3
    M = (momentum(H) - momentum(-H)) / (2 * H)
    L, l = legs(0.0)
    F_B = np.cross(L / l[:, None], M) / l[:, None]  # the leg's reaction on the platform, in B
    R = rotation_matrix(q[3:])
    F_P = F_B @ R
    return np.r_[F_P.sum(axis=0), np.cross(geometry.A, F_P).sum(axis=0)]


def test_leg_wrench_is_the_legs_moment_balance_at_rest(geometry, rng):
    # From rest the velocity terms the model drops vanish: it must be exact.
    for q, _, qdd in _motions(rng, geometry, 6):
        expected = _leg_reference(geometry, q, np.zeros(6), qdd, 0.34)
        actual = leg_inertial_wrench(geometry, q, np.zeros(6), qdd, 0.34)
        np.testing.assert_allclose(actual, expected, atol=1e-6 * np.abs(expected).max())


def test_leg_wrench_velocity_terms_are_small_at_alignment_speeds(geometry, rng):
    # At the demo's limits (20 mm/s, 2 deg/s, 0.05 m/s^2, 0.0873 rad/s^2)
    # the dropped velocity terms stay within a few per cent of the legs' term.
    for _ in range(6):
        q = geometry.home_pose + rng.uniform(-1, 1, 6) * np.r_[0.05, 0.05, 0.05, 0.087, 0.087, 0.087]
        direction = rng.normal(size=(2, 3))
        direction /= np.linalg.norm(direction, axis=1)[:, None]
        qd = np.r_[0.02 * direction[0], 0.0349 * direction[1]]
        qdd = np.r_[0.05 * direction[1], 0.0873 * direction[0]]
        expected = _leg_reference(geometry, q, qd, qdd, 0.34)
        actual = leg_inertial_wrench(geometry, q, qd, qdd, 0.34)
        assert np.linalg.norm(actual[:3] - expected[:3]) <= 0.05 * np.linalg.norm(expected[:3])


def test_legs_add_a_few_per_cent_of_the_rigid_system(geometry):
    # The size the module docstring quotes, for the reference legs and the 200 kg demo load.
    qdd = np.r_[0.05, 0.0, 0.0, 0.0, 0.0, 0.0]
    legs = leg_inertial_wrench(geometry, geometry.home_pose, np.zeros(6), qdd)
    rigid = inertial_wrench_from_pose_motion(MASS, BARYCENTER, np.zeros((3, 3)), geometry.home_pose, np.zeros(6), qdd)
    ratio = legs[0] / rigid[0]
    assert 0.04 < ratio < 0.12, ratio


def test_setpoint_motion_of_a_quadratic_is_exact():
    # Second differences of a quadratic are exact, and its rate is linear, so
    # rate and acceleration come out exact anywhere in the span; the pose
    # is exact at the samples.
    period = 0.005
    c0, c1, c2 = np.arange(6.0), np.linspace(-0.02, 0.03, 6), np.linspace(0.05, -0.08, 6)

    def q(t):
        return c0 + c1 * t + c2 * t * t

    samples = np.array([q(-k * period) for k in range(6)])
    for lag in (0.005, 0.0071, 0.012, 0.0149, 0.02):  # inside the span of all three
        pose, rate, accel = setpoint_motion(samples, period, lag)
        np.testing.assert_allclose(rate, c1 - 2 * c2 * lag, atol=1e-12)
        np.testing.assert_allclose(accel, 2 * c2, atol=1e-9)
        if abs(lag / period - round(lag / period)) < 1e-12:
            np.testing.assert_allclose(pose, q(-lag), atol=1e-15)


def test_setpoint_motion_holds_outside_the_span_and_carries_the_pose_on():
    period = 0.005
    rng = np.random.default_rng(4)
    samples = rng.normal(size=(4, 6))
    rates = (samples[:-1] - samples[1:]) / period
    accels = (rates[:-1] - rates[1:]) / period
    pose, rate, accel = setpoint_motion(samples, period, -0.002)  # ahead of the newest sample
    np.testing.assert_allclose(pose, samples[0] + 0.002 * rates[0], atol=1e-12)
    np.testing.assert_allclose(rate, rates[0], atol=1e-9)
    np.testing.assert_allclose(accel, accels[0], atol=1e-6)
    pose, rate, accel = setpoint_motion(samples, period, 1.0)  # long before the oldest
    np.testing.assert_allclose(pose, samples[-1], atol=1e-15)
    np.testing.assert_allclose(rate, rates[-1], atol=1e-9)
    np.testing.assert_allclose(accel, accels[-1], atol=1e-6)
    # Between samples: the line.
    _, rate, accel = setpoint_motion(samples, period, 0.25 * period + 0.5 * period)
    np.testing.assert_allclose(rate, 0.75 * rates[0] + 0.25 * rates[1], atol=1e-9)
    np.testing.assert_allclose(accel, accels[0], atol=1e-6)


def test_setpoint_weights_are_consistent():
    for lag in (-0.003, 0.0, 0.004, 0.0125, 0.03):
        w = setpoint_weights(6, 0.005, lag)
        # A constant set-point has no rate or acceleration; the pose weights sum to one.
        np.testing.assert_allclose(w.sum(axis=1), [1.0, 0.0, 0.0], atol=1e-9)
        # A set-point moving at a constant rate r has rate r and no acceleration.
        ramp = -0.005 * np.arange(6)
        np.testing.assert_allclose(w[1:] @ ramp, [1.0, 0.0], atol=1e-9)


def test_setpoint_motion_rejects_bad_input():
    with pytest.raises(ValueError):
        setpoint_motion(np.zeros((2, 6)), 0.005, 0.0)
    with pytest.raises(ValueError):
        setpoint_motion(np.zeros((4, 5)), 0.005, 0.0)
    with pytest.raises(ValueError):
        setpoint_motion(np.zeros((4, 6)), 0.0, 0.0)
    with pytest.raises(ValueError):
        setpoint_motion(np.zeros((4, 6)), 0.005, float("nan"))
