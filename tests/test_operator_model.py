"""The simulated operator's push (core, no Drake)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.operator_model import OperatorConfig, operator_wrench, pose_error

CONFIG = OperatorConfig()


def test_pushes_towards_the_target_within_bounds(geometry, rng):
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


def test_twists_about_the_remaining_rotation_then_lets_go(geometry):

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
