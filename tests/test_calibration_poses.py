"""Calibration pose design and move profile (spft_drake.core.calibration_poses)."""

import math

import numpy as np
import pytest

from spft_drake.core.calibration_poses import (
    DEFAULT_POSE_COUNT,
    MIN_JERK_PEAK_RATE,
    calibration_poses,
    check_poses,
    minimum_jerk,
    move_duration,
    move_setpoint,
    predicted_standard_errors,
    tour_duration,
)
from spft_drake.core.gravity import GravityModel, gravity_direction, identify_gravity
from spft_drake.core.kinematics import angular_velocity_map, inverse_kinematics
from spft_drake.core.wrench import screw_matrix

# The moving rigid system with fixtures (1912 N, C_z about 0.19 m) and the
# default station's load-cell noise (4.939 N per cell, 1.731 N common mode),
# averaged over 200 samples per pose.
MODEL = GravityModel(weight=1912.09, barycenter=np.array([0.0208, -0.0119, 0.191]))
CELL_STD, COMMON_STD, SAMPLES = 4.939, 1.731, 200


def _wrench_covariance(geometry, poses):
    """Covariance of the mean of SAMPLES readings of G f, (n, 6, 6): s^2 G G^T + s_c^2 (G 1)(G 1)^T."""
    G = screw_matrix(geometry, poses)
    G1 = G.sum(axis=-1)
    return (CELL_STD**2 * G @ np.swapaxes(G, 1, 2) + COMMON_STD**2 * np.einsum("ni,nj->nij", G1, G1)) / SAMPLES


def test_default_design_is_inside_workspace_and_strokes(geometry):
    poses = calibration_poses(geometry)
    assert poses.shape == (DEFAULT_POSE_COUNT, 6) == (18, 6)
    assert np.all(geometry.in_workspace(poses))
    lengths = inverse_kinematics(geometry, poses)
    assert lengths.min() > geometry.stroke.min_length and lengths.max() < geometry.stroke.max_length
    np.testing.assert_array_equal(poses, calibration_poses(geometry))  # deterministic
    for n in (3, 4, 6, 7, 18, 31):
        p = calibration_poses(geometry, n, tilt_fraction=1.0, translation_fraction=1.0, yaw_fraction=1.0)
        assert p.shape == (n, 6) and np.all(geometry.in_workspace(p))
        check_poses(geometry, p)


def test_design_tilts_to_the_workspace_edge_in_every_direction(geometry):
    poses = calibration_poses(geometry)
    half = geometry.workspace.half_widths
    tilt = (poses - geometry.home_pose)[:, 4:] / half[4:]
    # Every pose on the edge of the (beta, gamma) box, at 95 % of it.
    np.testing.assert_allclose(np.max(np.abs(tilt), axis=1), 0.95, rtol=1e-12)
    # ... in directions all around: each quadrant of tilt directions is used.
    quadrants = {(bool(b > 0), bool(g > 0)) for b, g in tilt if abs(b) > 1e-9 and abs(g) > 1e-9}
    assert len(quadrants) == 4
    # Gravity directions balanced about -z: m_z does not trade off against m_x, m_y.
    S = gravity_direction(poses)
    assert np.max(np.abs(S[:, :2].mean(axis=0))) < 1e-3 * np.max(np.abs(S[:, :2]))
    # Translation and yaw spread over a good part of the box.
    spread = np.ptp(poses - geometry.home_pose, axis=0)[:4] / (2 * half[:4])
    assert np.all(spread > 0.3), spread


def test_design_determines_cz_better_than_random_poses(geometry):
    n = DEFAULT_POSE_COUNT
    design = calibration_poses(geometry, n)
    mine = predicted_standard_errors(design, MODEL, _wrench_covariance(geometry, design))
    rng = np.random.default_rng(7)
    random = []
    for _ in range(200):
        poses = geometry.sample_workspace(n, rng)
        random.append(predicted_standard_errors(poses, MODEL, _wrench_covariance(geometry, poses)))
    cz = np.array([r.barycenter_std[2] for r in random])
    # About 0.31 mm against a median of 0.42 mm: better than every one of 200 random designs.
    assert mine.barycenter_std[2] < 0.8 * np.median(cz), (mine.barycenter_std, np.median(cz))
    assert mine.barycenter_std[2] < cz.min()
    # ... and no worse on w, C_x, C_y.
    assert mine.weight_std < 1.05 * np.median([r.weight_std for r in random])
    for k in (0, 1):
        assert mine.barycenter_std[k] < 1.05 * np.median([r.barycenter_std[k] for r in random])
    # C_z stays the weakest (the small tilts), but within a factor 12 of C_x.
    assert 5 < mine.barycenter_std[2] / mine.barycenter_std[0] < 12


def test_predicted_errors_match_monte_carlo_of_identify_gravity(geometry):
    poses = calibration_poses(geometry, 18)
    cov = _wrench_covariance(geometry, poses)
    predicted = predicted_standard_errors(poses, MODEL, cov)
    rng = np.random.default_rng(3)
    L = np.linalg.cholesky(cov)
    W0 = MODEL.wrench(poses)
    fits = []
    for _ in range(600):
        W = W0 + np.einsum("nij,nj->ni", L, rng.standard_normal(W0.shape))
        ident = identify_gravity(poses, W)
        fits.append(np.concatenate([[ident.model.weight], ident.model.barycenter]))
    fits = np.array(fits)
    # Sampling error of a standard deviation from 600 draws: about 3 %. The
    # core's weights come from the data, so it is a little less efficient
    # than the fixed-weight prediction (a few per cent on C_z).
    np.testing.assert_allclose(fits.std(axis=0, ddof=1)[0], predicted.weight_std, rtol=0.12)
    np.testing.assert_allclose(fits.std(axis=0, ddof=1)[1:], predicted.barycenter_std, rtol=0.15)
    # Unbiased: the mean of 600 fits is within 4 standard errors of the truth.
    assert np.all(np.abs(fits.mean(axis=0)[1:] - MODEL.barycenter) < 4 * predicted.barycenter_std / math.sqrt(600))
    assert abs(fits.mean(axis=0)[0] - MODEL.weight) < 4 * predicted.weight_std / math.sqrt(600)


def test_predicted_errors_accept_standard_deviations(geometry):
    poses = calibration_poses(geometry, 9)
    std = np.array([0.2, 0.2, 1.0, 0.25, 0.25, 0.2])
    a = predicted_standard_errors(poses, MODEL, std)
    b = predicted_standard_errors(poses, MODEL, np.diag(std**2))
    c = predicted_standard_errors(poses, MODEL, np.tile(std, (9, 1)))
    for other in (b, c):
        assert other.weight_std == pytest.approx(a.weight_std, rel=1e-12)
        np.testing.assert_allclose(other.barycenter_std, a.barycenter_std, rtol=1e-12)
    # Standard errors scale with the noise.
    d = predicted_standard_errors(poses, MODEL, 2 * std)
    np.testing.assert_allclose(d.barycenter_std, 2 * a.barycenter_std, rtol=1e-12)


def test_design_rejects_bad_arguments(geometry):
    for kwargs in ({"n": 2}, {"n": 4.5}, {"tilt_fraction": 0.0}, {"tilt_fraction": 1.1}, {"yaw_fraction": -0.1}):
        with pytest.raises(ValueError):
            calibration_poses(geometry, **kwargs)
    outside = geometry.home_pose + np.array([0, 0, 0, 0, math.radians(5.1), 0])
    with pytest.raises(ValueError, match="outside the workspace"):
        check_poses(geometry, [geometry.home_pose, outside])
    with pytest.raises(ValueError, match="finite"):
        check_poses(geometry, [np.full(6, np.nan)])


# --------------------------------------------------------------------------- moves


def test_minimum_jerk_profile():
    u = np.linspace(0, 1, 2001)
    s, ds = minimum_jerk(u)
    assert s[0] == 0 and s[-1] == 1 and ds[0] == 0 and ds[-1] == 0
    assert np.all(np.diff(s) > 0)
    assert ds.max() == pytest.approx(MIN_JERK_PEAK_RATE, rel=1e-6)
    np.testing.assert_allclose(np.gradient(s, u), ds, atol=1e-5)
    np.testing.assert_array_equal(minimum_jerk(np.array([-1.0, 2.0]))[0], [0.0, 1.0])


MOVES = {
    "translation": ([0.0, 0, 0.7, 0, 0, 0], [0.04, -0.03, 0.72, 0, 0, 0]),
    "tilt": ([0.0, 0, 0.7, 0, 0, 0], [0.0, 0, 0.7, 0, math.radians(4.75), math.radians(-4.75)]),
    "mixed": ([0.02, 0, 0.68, 0.03, -0.08, 0.02], [-0.01, 0.03, 0.71, -0.05, 0.08, -0.07]),
}


@pytest.mark.parametrize("name", sorted(MOVES))
def test_move_respects_speed_bounds_and_ends_at_rest(name):
    q0, q1 = (np.array(q) for q in MOVES[name])
    v_max, w_max = 0.03, 0.06
    T = move_duration(q0, q1, v_max, w_max)
    t = np.linspace(0, T, 4001)
    q, qd = move_setpoint(q0, q1, T, t)
    np.testing.assert_allclose(q[0], q0, atol=0)
    np.testing.assert_allclose(q[-1], q1, atol=1e-15)
    np.testing.assert_allclose(qd[[0, -1]], 0, atol=1e-15)
    np.testing.assert_allclose(np.gradient(q, t, axis=0), qd, atol=1e-6 * max(1.0, np.abs(qd).max()))
    speed = np.linalg.norm(qd[:, :3], axis=1)
    # True angular velocity (in B) from the Euler-angle rates.
    omega = np.einsum("nij,nj->ni", angular_velocity_map(q[:, 3:]), qd[:, 3:])
    angular = np.linalg.norm(omega, axis=1)
    assert speed.max() <= v_max * (1 + 1e-12) and angular.max() <= w_max * (1 + 1e-12)
    # The binding bound is (nearly) reached: the move is not slower than it must be.
    assert max(speed.max() / v_max, angular.max() / w_max) > 0.95
    # Past the end the set-point stays at q1.
    q_after, qd_after = move_setpoint(q0, q1, T, T + 1.0)
    np.testing.assert_array_equal(q_after, q1)
    np.testing.assert_array_equal(qd_after, np.zeros(6))


def test_move_duration_cases():
    q0 = np.array([0.0, 0, 0.7, 0, 0, 0])
    assert move_duration(q0, q0, 0.03, 0.06) == 0.0
    assert move_duration(q0, q0, 0.03, 0.06, min_duration=0.5) == 0.5
    q1 = q0 + [0.03, 0, 0, 0, 0, 0]
    assert move_duration(q0, q1, 0.03, 0.06) == pytest.approx(MIN_JERK_PEAK_RATE)
    assert move_duration(q0, q1, 0.06, 0.06) == pytest.approx(MIN_JERK_PEAK_RATE / 2)
    q, qd = move_setpoint(q0, q1, 0.0, 0.0)
    np.testing.assert_array_equal(q, q1)
    for bad in ((0.0, 0.06), (0.03, -1.0)):
        with pytest.raises(ValueError):
            move_duration(q0, q1, *bad)


def test_tour_duration_is_the_sum_of_the_moves(geometry):
    poses = calibration_poses(geometry, 6)
    home = geometry.home_pose
    path = [home, *poses, home]
    expected = sum(move_duration(a, b, 0.03, 0.06) for a, b in zip(path[:-1], path[1:], strict=True))
    assert tour_duration(poses, home, home, 0.03, 0.06) == pytest.approx(expected, rel=1e-14)
    # The default 18-pose tour: consecutive poses are close, so it takes well under a minute of moves.
    assert tour_duration(calibration_poses(geometry), home, home, 0.03, 0.06) < 45.0
