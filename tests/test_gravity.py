"""Gravity model: identification from unloaded poses, compensation, calibration files."""

import numpy as np
import pytest

from spft_drake.core.gravity import (
    GravityModel,
    gravity_direction,
    identify_gravity,
    load_calibration,
    save_calibration,
)
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.wrench import wrench_of_force_at_point
from spft_drake.errors import SpftInputError

SIGMA_F, SIGMA_M = 2.0, 0.5  # N, N·m: synthetic noise on each wrench component


@pytest.fixture(scope="module")
def truth(geometry):
    m = geometry.platform.mass + geometry.fixtures.mass
    C = (
        geometry.platform.mass * geometry.platform.barycenter + geometry.fixtures.mass * geometry.fixtures.barycenter
    ) / m
    return GravityModel(weight=m * geometry.gravity, barycenter=C)


def _noisy(truth, poses, rng):
    W = truth.wrench(poses)
    return W + np.hstack([rng.normal(0, SIGMA_F, (len(poses), 3)), rng.normal(0, SIGMA_M, (len(poses), 3))])


def test_gravity_wrench_is_a_weight_at_the_barycenter(geometry, truth, rng):
    # Independent of eq. 16: rotate the world's weight into P and move it to o1.
    for q in geometry.sample_workspace(10, rng):
        F_P = rotation_matrix(q[3:]).T @ np.array([0.0, 0.0, -truth.weight])
        np.testing.assert_allclose(truth.wrench(q), wrench_of_force_at_point(F_P, truth.barycenter), atol=1e-9)
    np.testing.assert_allclose(gravity_direction(geometry.home_pose), [0, 0, -1], atol=1e-15)


def test_identification_is_exact_without_noise(geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, truth.wrench(poses))
    assert abs(ident.model.weight - truth.weight) < 1e-8
    np.testing.assert_allclose(ident.model.barycenter, truth.barycenter, atol=1e-10)
    assert ident.residual_rms_force < 1e-8 and ident.residual_rms_torque < 1e-8


def test_identification_with_noise_within_reported_standard_errors(geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    assert abs(ident.model.weight - truth.weight) < 4 * ident.weight_std
    assert np.all(np.abs(ident.model.barycenter - truth.barycenter) < 4 * ident.barycenter_std)
    # The weight is averaged over 3n force components.
    assert ident.weight_std == pytest.approx(SIGMA_F / np.sqrt(18), rel=0.5)


def test_reported_standard_errors_are_honest(geometry, truth):
    # Monte Carlo: the scatter of the estimates over many noise draws must
    # match the standard errors the identification reports.
    rng = np.random.default_rng(7)
    poses = geometry.sample_workspace(18, rng)
    est, reported = [], []
    for _ in range(400):
        ident = identify_gravity(poses, _noisy(truth, poses, rng))
        est.append(np.r_[ident.model.weight, ident.model.barycenter])
        reported.append(np.r_[ident.weight_std, ident.barycenter_std])
    empirical = np.std(est, axis=0, ddof=1)
    np.testing.assert_allclose(np.mean(reported, axis=0), empirical, rtol=0.15)
    # And the estimates are unbiased: the mean of 400 is within 4 of its own standard errors.
    bias = np.abs(np.mean(est, axis=0) - np.r_[truth.weight, truth.barycenter])
    assert np.all(bias < 4 * empirical / np.sqrt(400))


def test_barycenter_height_is_the_weakest_parameter(geometry, truth, rng):
    # With tilts of +-5 deg only the small tilt components of S_G see C_z.
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    sx, sy, sz = ident.barycenter_std
    assert sz > 5 * max(sx, sy)
    assert any("C_z is the least determined" in line for line in ident.summary_lines())


def test_compensation_removes_gravity_and_keeps_the_external_load(geometry, truth, rng):
    q = geometry.sample_workspace(1, rng)[0]
    external = wrench_of_force_at_point([10.0, -20.0, -150.0], [0.3, -0.17, 0.09])
    np.testing.assert_allclose(truth.compensate(q, truth.wrench(q) + external), external, atol=1e-9)


def test_identification_rejects_too_few_or_untilted_poses(geometry, truth):
    poses = np.tile(geometry.home_pose, (2, 1))
    with pytest.raises(ValueError, match="at least 3"):
        identify_gravity(poses, truth.wrench(poses))
    # Translations alone never change S_G: the barycenter is undetermined.
    poses = np.tile(geometry.home_pose, (6, 1))
    poses[:, 0] += np.linspace(-0.04, 0.04, 6)
    with pytest.raises(ValueError, match="different tilts"):
        identify_gravity(poses, truth.wrench(poses))


def test_calibration_file_round_trip(tmp_path, geometry, truth, rng):
    poses = geometry.sample_workspace(18, rng)
    ident = identify_gravity(poses, _noisy(truth, poses, rng))
    path = tmp_path / "cal.yaml"
    save_calibration(path, ident)
    loaded = load_calibration(path)
    assert loaded.weight == ident.model.weight
    np.testing.assert_array_equal(loaded.barycenter, ident.model.barycenter)
    assert "standard_errors" in path.read_text()


@pytest.mark.parametrize(
    "text, field",
    [
        ("weight: [1, 2\n", None),  # not YAML
        ("- 1\n- 2\n", None),  # not a mapping
        ("barycenter: [0, 0, 0]\n", "weight"),
        ("weight: -5\nbarycenter: [0, 0, 0]\n", "weight"),
        ("weight: .nan\nbarycenter: [0, 0, 0]\n", "weight"),
        ("weight: 700\n", "barycenter"),
        ("weight: 700\nbarycenter: [0, 0]\n", "barycenter"),
        ("weight: 700\nbarycenter: [0, a, 0]\n", "barycenter"),
        ("model: magic\nweight: 700\nbarycenter: [0, 0, 0]\n", "model"),
    ],
)
def test_bad_calibration_files_name_file_and_field(tmp_path, text, field):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SpftInputError) as e:
        load_calibration(path)
    assert str(path) in str(e.value)
    assert e.value.field == field


def test_standard_errors_stay_honest_with_load_cell_noise_through_G(geometry, truth):
    # Realistic noise: independent load-cell noise mapped through G, which
    # makes the six wrench components' noise unequal (Fz ~2x Fx, Fy) and
    # correlated. The z-scores of the estimates must still be ~N(0, 1).
    from spft_drake.core.wrench import screw_matrix

    rng = np.random.default_rng(11)
    poses = geometry.sample_workspace(18, rng)
    G = screw_matrix(geometry, poses)
    z = []
    for _ in range(400):
        noise = np.einsum("nij,nj->ni", G, rng.normal(0, 5.0, (18, 6)))
        ident = identify_gravity(poses, truth.wrench(poses) + noise)
        est = np.r_[ident.model.weight, ident.model.barycenter]
        z.append((est - np.r_[truth.weight, truth.barycenter]) / np.r_[ident.weight_std, ident.barycenter_std])
    z_std = np.std(z, axis=0, ddof=1)
    assert np.all((z_std > 0.8) & (z_std < 1.25)), z_std
