"""The kinematic calibration's maths (issue 17): no Drake, synthetic logs of seeded as-built machines.

Checked against independent references: finite differences of the
reading model, the exact parameters of a noise-free log, the FK of the true
machine, and the spread of the errors over further machines (the standard
errors must be honest). Machines and seeds here are not the experiment's.
"""

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spft_drake.core import kinematic_calibration as kc
from spft_drake.core.geometry import load_platform
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.errors import SpftInputError

NOMINAL = load_platform()
NOISE = kc.MeasurementNoise()
RESOLUTION = 5.0e-5


@pytest.fixture(scope="module")
def design_300():
    return kc.design_poses(NOMINAL, 300, seed=4)


def _machine(seed, joint=3e-4, offset=3e-4):
    return kc.draw_as_built(NOMINAL, joint, offset, seed)


def test_parameter_jacobian_matches_finite_differences():
    truth = _machine(41)
    theta = kc.parameters_of(truth)
    poses = NOMINAL.sample_workspace(5, np.random.default_rng(1))
    J = kc.parameter_jacobian(theta, poses)
    h = 1e-7
    for p in range(kc.N_PARAMETERS):
        step = np.zeros(kc.N_PARAMETERS)
        step[p] = h
        plus = kc.predicted_readings(kc.with_parameters(NOMINAL, theta + step), poses)
        minus = kc.predicted_readings(kc.with_parameters(NOMINAL, theta - step), poses)
        np.testing.assert_allclose(J[:, :, p], (plus - minus) / (2 * h), atol=1e-7)


def test_pose_noise_jacobian_matches_finite_differences():
    truth = _machine(42)
    theta = kc.parameters_of(truth)
    q = NOMINAL.sample_workspace(1, np.random.default_rng(2))[0]
    Jt = kc.pose_noise_jacobian(theta, q)[0]
    h = 1e-7
    R = rotation_matrix(q[3:])
    for a in range(6):
        readings = []
        for sign in (1.0, -1.0):
            delta = np.zeros(6)
            delta[a] = sign * h
            L = (R @ truth.A.T).T
            if a >= 3:  # a small rotation about B's axis a - 3, applied on the left
                L = Rotation.from_rotvec(delta[3:]).apply(L)
            L = L + q[:3] + delta[:3] - truth.B
            readings.append(np.linalg.norm(L, axis=1) + truth.encoder_offsets)
        np.testing.assert_allclose(Jt[:, a], (readings[0] - readings[1]) / (2 * h), atol=1e-7)


def test_a_noise_free_log_gives_back_the_machine_exactly():
    truth = _machine(43, joint=5e-4, offset=5e-4)
    poses = kc.design_poses(NOMINAL, 40, seed=1).poses
    tiny = kc.MeasurementNoise(reading=1e-9, position=1e-9, rotation=1e-9)
    fit = kc.identify_kinematics(NOMINAL, poses, kc.predicted_readings(truth, poses), tiny)
    assert fit.rank == kc.N_PARAMETERS and fit.unobservable == ()
    np.testing.assert_allclose(fit.parameters, kc.parameters_of(truth), atol=1e-10)
    np.testing.assert_allclose(fit.geometry.A, truth.A, atol=1e-10)
    np.testing.assert_allclose(fit.geometry.encoder_offsets, truth.encoder_offsets, atol=1e-10)
    assert np.max(np.abs(fit.residuals)) < 1e-12
    # What is held fixed is named: the frames the instrument reports.
    assert len(fit.fixed) == 2 and all("frame" in f for f in fit.fixed)


def test_poses_without_rotation_cannot_tell_platform_from_base_joints():
    # Pure translations: each reading sees A_i - B_i only, so 18 directions (A_i + B_i moved together)
    # are undetermined; the fit names them and leaves them at the nominal values.
    truth = _machine(44)
    rng = np.random.default_rng(3)
    poses = NOMINAL.sample_workspace(60, rng)
    poses[:, 3:] = 0.0
    fit = kc.identify_kinematics(NOMINAL, poses, kc.predicted_readings(truth, poses), NOISE)
    assert fit.rank == kc.N_PARAMETERS - 18
    assert len(fit.unobservable) == 18
    # A_i - B_i and the offsets are found; the common part of A_i and B_i stays nominal.
    dA = fit.geometry.A - NOMINAL.A
    dB = fit.geometry.B - NOMINAL.B
    np.testing.assert_allclose(fit.geometry.A - fit.geometry.B, truth.A - truth.B, atol=1e-7)
    np.testing.assert_allclose(dA + dB, 0.0, atol=1e-7)
    np.testing.assert_allclose(fit.geometry.encoder_offsets, truth.encoder_offsets, atol=1e-7)


def test_designed_poses_condition_the_fit_far_better_than_random_ones():
    design = kc.design_poses(NOMINAL, 60, seed=2)
    assert design.condition_number < design.random_condition_number / 2
    assert design.poses.shape == (60, 6)
    assert np.all(NOMINAL.in_workspace(design.poses))
    lengths = inverse_kinematics(NOMINAL, design.poses)
    assert np.all((lengths > NOMINAL.stroke.min_length) & (lengths < NOMINAL.stroke.max_length))
    # Reported against the same count of random poses, recomputed here.
    rng = np.random.default_rng(5)
    random_cond = kc.condition_number(NOMINAL, NOMINAL.sample_workspace(60, rng))
    assert design.condition_number < random_cond / 2


def test_the_calibrated_fk_meets_the_target_over_the_workspace(design_300):
    # 0.3 mm joint-centre errors, 0.3 mm encoder offsets, 0.01 mm / 0.001 deg tracker, 0.05 mm encoders:
    # held-out poses over the whole workspace (its corners included), machines the experiment never sees.
    held = kc.evaluation_poses(NOMINAL, 1000, 21)
    for seed in (201, 202, 203):
        truth = _machine(seed)
        before_t, before_r = kc.fk_model_error(truth, NOMINAL, held)
        q, r = kc.synthetic_log(truth, design_300.poses, NOISE, RESOLUTION, np.random.default_rng([seed, 1]))
        fit = kc.identify_kinematics(NOMINAL, q, r, NOISE)
        after_t, after_r = kc.fk_model_error(truth, fit.geometry, held)
        assert np.nanmax(before_t) > 0.1e-3  # the drawing is far off: the check can fail
        assert np.nanmax(after_t) <= 0.02e-3, seed
        assert np.nanmax(after_r) <= math.radians(0.002), seed
        assert 0.6 < fit.reduced_chi_square < 1.4


def _z_scores(poses, noise, seeds, stream):
    """(identified - true) / standard error over machines drawn with these seeds, and each fit's chi-square."""
    z, chi2 = [], []
    for seed in seeds:
        truth = _machine(seed)
        q, r = kc.synthetic_log(truth, poses, noise, RESOLUTION, np.random.default_rng([seed, stream]))
        fit = kc.identify_kinematics(NOMINAL, q, r, noise)
        z.append((fit.parameters - kc.parameters_of(truth)) / fit.standard_errors)
        chi2.append(fit.reduced_chi_square)
    return np.concatenate(z), np.array(chi2)


def test_the_standard_errors_are_honest(design_300):
    # Over machines, (identified - true) / standard error is standard normal.
    poses = design_300.poses[::2]  # 150 poses: larger errors, the same law
    z, _ = _z_scores(poses, NOISE, range(300, 312), 2)
    assert 0.85 < z.std() < 1.15
    assert 0.92 < np.mean(np.abs(z) <= 2) < 0.98
    assert abs(z.mean()) < 0.15


def test_the_standard_errors_are_honest_for_a_tracker_whose_rotation_noise_dominates(design_300):
    # 2 um in position against 0.1 mrad in rotation (50 um at the joints' 0.5 m): the two figures are
    # weighed each on its own axes, so the z-scores stay standard normal. Swapped, the errors read 6x small.
    noise = kc.MeasurementNoise(reading=NOISE.reading, position=2.0e-6, rotation=1.0e-4)
    z, chi2 = _z_scores(design_300.poses[::2], noise, range(500, 508), 3)
    assert np.all((0.7 < chi2) & (chi2 < 1.4))
    assert 0.85 < z.std() < 1.15
    assert abs(z.mean()) < 0.15


def test_the_whitener_whitens_a_pose_noise_drawn_on_its_own_axes():
    # Readings at poses disturbed by the tracker's noise (exact lengths, not the Jacobian), whitened per
    # pose: unit covariance, whichever of the position and rotation noise is the larger.
    rng = np.random.default_rng(77)
    theta = kc.parameters_of(NOMINAL)
    q = NOMINAL.sample_workspace(1, rng)[0]
    exact = inverse_kinematics(NOMINAL, q)
    for noise in (
        kc.MeasurementNoise(reading=1e-6, position=2e-6, rotation=1e-4),
        kc.MeasurementNoise(reading=1e-6, position=5e-5, rotation=2e-6),
    ):
        W = kc.residual_whiteners(theta, q, noise)[0]
        n = 4000
        dp = noise.position * rng.standard_normal((n, 3))
        dr = noise.rotation * rng.standard_normal((n, 3))
        R = Rotation.from_rotvec(dr) * Rotation.from_matrix(rotation_matrix(q[3:]))
        gamma, beta, alpha = R.as_euler("xyz").T  # R = Rz(alpha) Ry(beta) Rx(gamma)
        disturbed = np.column_stack([q[:3] + dp, alpha, beta, gamma])
        residual = inverse_kinematics(NOMINAL, disturbed) - exact + noise.reading * rng.standard_normal((n, 6))
        cov = np.cov((residual @ W.T).T)
        np.testing.assert_allclose(cov, np.eye(6), atol=0.12)


def test_understated_noise_shows_in_the_chi_square(design_300):
    truth = _machine(55)
    q, r = kc.synthetic_log(truth, design_300.poses[:100], NOISE, RESOLUTION, np.random.default_rng(8))
    stated = kc.MeasurementNoise(reading=NOISE.reading / 4, position=NOISE.position / 4, rotation=NOISE.rotation / 4)
    assert kc.identify_kinematics(NOMINAL, q, r, stated).reduced_chi_square > 8
    assert 0.6 < kc.identify_kinematics(NOMINAL, q, r, NOISE).reduced_chi_square < 1.4


def test_the_station_draws_the_same_machine():
    from spft_drake.stations import load_scenario
    from spft_drake.stations.machine import resolve_machine

    scenario = load_scenario(overrides="as_built: {joint_centre_std: 2.0e-4, encoder_offset_std: 4.0e-4, seed: 9}")
    machine = resolve_machine(scenario)
    drawn = kc.draw_as_built(NOMINAL, 2e-4, 4e-4, 9)
    np.testing.assert_array_equal(machine.as_built.A, drawn.A)
    np.testing.assert_array_equal(machine.as_built.B, drawn.B)
    np.testing.assert_array_equal(machine.as_built.encoder_offsets, drawn.encoder_offsets)
    assert np.all(machine.nominal.encoder_offsets == 0.0)


def test_bad_logs_are_refused():
    poses = NOMINAL.sample_workspace(10, np.random.default_rng(0))
    readings = kc.predicted_readings(NOMINAL, poses)
    with pytest.raises(ValueError, match="at least 7"):
        kc.identify_kinematics(NOMINAL, poses[:5], readings[:5])
    with pytest.raises(ValueError, match="finite"):
        bad = readings.copy()
        bad[3, 2] = math.nan
        kc.identify_kinematics(NOMINAL, poses, bad)
    with pytest.raises(ValueError, match="at least one noise"):
        kc.MeasurementNoise(reading=0.0, position=0.0, rotation=0.0)


def test_encoder_offsets_in_a_platform_file(tmp_path):
    text = Path(NOMINAL.source).read_text() + "\nencoder_offsets: [1.0e-4, 0, 0, 0, 0, -2.0e-4]\n"
    path = tmp_path / "p.yaml"
    path.write_text(text)
    g = load_platform(path)
    np.testing.assert_array_equal(g.encoder_offsets, [1e-4, 0, 0, 0, 0, -2e-4])
    lengths = np.array([0.8, 0.81, 0.82, 0.83, 0.84, 0.85])
    np.testing.assert_allclose(g.lengths_from_readings(g.readings_from_lengths(lengths)), lengths, atol=1e-15)
    np.testing.assert_allclose(g.readings_from_lengths(lengths) - lengths, g.encoder_offsets, atol=1e-15)
    for bad, message in (
        ("[0, 0, 0]", "shape"),
        ("[0, 0, 0, 0, 0, 0.5]", "accepted range"),
        ("[0, 0, .nan, 0, 0, 0]", "non-finite"),
    ):
        path.write_text(text.replace("[1.0e-4, 0, 0, 0, 0, -2.0e-4]", bad))
        with pytest.raises(SpftInputError, match=message) as e:
            load_platform(path)
        assert "encoder_offsets" in str(e.value)


@pytest.mark.parametrize("platform", ["reference_platform.yaml", "examples/compact_hexapod.yaml"])
def test_the_predicted_fk_error_bounds_what_machines_show(platform):
    from spft_drake import MODELS_DIR

    nominal = load_platform(MODELS_DIR / platform)
    poses = kc.design_poses(nominal, 100, seed=6).poses
    held = kc.evaluation_poses(nominal, 500, 22)
    predicted_t, predicted_r = kc.predicted_fk_error(nominal, poses, NOISE)
    worst_t, worst_r = [], []
    for seed in range(400, 408):
        truth = kc.draw_as_built(nominal, 3e-4, 3e-4, seed)
        q, r = kc.synthetic_log(truth, poses, NOISE, RESOLUTION, np.random.default_rng([seed, 3]))
        t, a = kc.fk_model_error(truth, kc.identify_kinematics(nominal, q, r, NOISE).geometry, held)
        worst_t.append(np.nanmax(t))
        worst_r.append(np.nanmax(a))
    # Every machine's worst pose stays under the prediction, and the prediction is not idly loose.
    assert max(worst_t) <= predicted_t and max(worst_r) <= predicted_r
    assert np.mean(worst_t) >= predicted_t / 3 and np.mean(worst_r) >= predicted_r / 3


def test_a_target_takes_as_many_poses_as_it_needs():
    loose = kc.design_poses(NOMINAL, 20, target=(0.04e-3, math.radians(0.004)), seed=7)
    tight = kc.design_poses(NOMINAL, 20, target=(0.02e-3, math.radians(0.002)), seed=7)
    assert 20 <= loose.poses.shape[0] < tight.poses.shape[0]
    for design, (t, r) in ((loose, (0.04e-3, math.radians(0.004))), (tight, (0.02e-3, math.radians(0.002)))):
        assert design.predicted_translation <= t and design.predicted_rotation <= r
        # The design's own figure is predicted_fk_error of its poses.
        again = kc.predicted_fk_error(NOMINAL, design.poses, NOISE)
        assert again[0] == pytest.approx(design.predicted_translation, rel=0.05)
        assert again[1] == pytest.approx(design.predicted_rotation, rel=0.05)
    # One pose fewer would not have met it (greedy: the first picks are the smaller design).
    fewer = kc.predicted_fk_error(NOMINAL, tight.poses[:-1], NOISE)
    assert fewer[0] > 0.02e-3 or fewer[1] > math.radians(0.002)
