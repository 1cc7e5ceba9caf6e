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
    with pytest.raises(ValueError, match=r"at least 7 poses are needed \(7 parameters per leg\), got 5"):
        kc.identify_kinematics(NOMINAL, poses[:5], readings[:5])
    with pytest.raises(ValueError, match="^poses and readings must be finite$"):
        bad = readings.copy()
        bad[3, 2] = math.nan
        kc.identify_kinematics(NOMINAL, poses, bad)
    with pytest.raises(ValueError, match=r"^at least one noise figure must be positive \(the fit weighs by them\)$"):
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
    loose = kc.design_poses(NOMINAL, 20, target=(0.04e-3, math.radians(0.004)), seed=7, candidates=1000)
    tight = kc.design_poses(NOMINAL, 20, target=(0.02e-3, math.radians(0.002)), seed=7, candidates=1000)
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


# --------------------------------------------------------------------------- the parts, one by one


def test_parameters_round_trip_in_the_documented_order():
    truth = _machine(60)
    theta = kc.parameters_of(truth)
    assert theta.shape == (kc.N_PARAMETERS,) == (42,)
    assert kc.PARAMETER_NAMES[:3] == ("A1.x", "A1.y", "A1.z") and kc.PARAMETER_NAMES[18] == "B1.x"
    assert kc.PARAMETER_NAMES[35] == "B6.z" and kc.PARAMETER_NAMES[36:] == tuple(f"d{i}" for i in range(1, 7))
    assert theta[kc.PARAMETER_NAMES.index("A4.y")] == truth.A[3, 1]
    assert theta[kc.PARAMETER_NAMES.index("B2.z")] == truth.B[1, 2]
    assert theta[kc.PARAMETER_NAMES.index("d5")] == truth.encoder_offsets[4]
    again = kc.with_parameters(NOMINAL, theta)
    np.testing.assert_array_equal(kc.parameters_of(again), theta)
    assert again.workspace == NOMINAL.workspace and again.stroke == NOMINAL.stroke
    theta[:] = 0.0  # the geometry holds copies
    np.testing.assert_array_equal(kc.parameters_of(again), kc.parameters_of(truth))
    with pytest.raises(ValueError, match="expected 42 parameters"):
        kc.with_parameters(NOMINAL, np.zeros(41))


def test_a_machine_without_errors_is_the_nominal_one():
    assert kc.draw_as_built(NOMINAL, 0.0, 0.0, 3) is NOMINAL
    offsets_only = kc.draw_as_built(NOMINAL, 0.0, 2e-4, 3)
    np.testing.assert_array_equal(offsets_only.A, NOMINAL.A)
    np.testing.assert_array_equal(offsets_only.B, NOMINAL.B)
    assert np.all(offsets_only.encoder_offsets != 0.0)
    joints_only = kc.draw_as_built(NOMINAL, 2e-4, 0.0, 3)
    np.testing.assert_array_equal(joints_only.encoder_offsets, NOMINAL.encoder_offsets)
    assert np.all(joints_only.A != NOMINAL.A) and np.all(joints_only.B != NOMINAL.B)
    # The two draws use their own streams: the joints do not move with the offsets' figure.
    np.testing.assert_array_equal(kc.draw_as_built(NOMINAL, 2e-4, 5e-4, 3).A, joints_only.A)
    spread = np.concatenate([joints_only.A - NOMINAL.A, joints_only.B - NOMINAL.B]).ravel()
    assert 0.5e-4 < spread.std() < 4e-4


@pytest.mark.parametrize("field", ["reading", "position", "rotation"])
@pytest.mark.parametrize("value", [-1e-6, math.nan, math.inf])
def test_a_noise_figure_must_be_finite_and_not_negative(field, value):
    with pytest.raises(ValueError, match=f"{field} noise must be a finite number >= 0"):
        kc.MeasurementNoise(**{field: value})


def test_one_noise_figure_may_be_zero():
    for field in ("reading", "position", "rotation"):
        assert getattr(kc.MeasurementNoise(**{field: 0.0}), field) == 0.0
    defaults = kc.MeasurementNoise()
    assert defaults.reading == pytest.approx(5e-5 / math.sqrt(12))
    assert defaults.position == 1e-5 and defaults.rotation == pytest.approx(math.radians(0.001))


def test_the_fit_record_states_what_the_fit_found():
    truth = _machine(61)
    poses = kc.design_poses(NOMINAL, 30, seed=3, candidates=600, random_trials=1).poses
    q, r = kc.synthetic_log(truth, poses, NOISE, RESOLUTION, np.random.default_rng(61))
    fit = kc.identify_kinematics(NOMINAL, q, r, NOISE)
    record = fit.record()
    assert record["poses"] == 30 and record["units"] == "m" and record["rank"] == fit.rank == 42
    assert record["noise"] == {
        "reading_std": NOISE.reading,
        "tracker_position_std": NOISE.position,
        "tracker_rotation_std": NOISE.rotation,
    }
    assert record["reduced_chi_square"] == fit.reduced_chi_square
    assert record["rms_residual"] == pytest.approx(np.sqrt(np.mean(fit.residuals**2)), rel=1e-12)
    assert record["max_abs_residual"] == pytest.approx(np.abs(fit.residuals).max(), rel=1e-12)
    assert record["condition_number"] == fit.condition_number and record["iterations"] == fit.iterations
    assert record["fixed"] == list(kc.FRAME_DEFINITIONS) and record["unobservable"] == []
    assert list(record["parameters"]) == list(kc.PARAMETER_NAMES)
    for j, name in enumerate(kc.PARAMETER_NAMES):
        entry = record["parameters"][name]
        assert entry["value"] == fit.parameters[j] and entry["standard_error"] == fit.standard_errors[j]
        assert entry["change"] == pytest.approx(fit.parameters[j] - fit.nominal[j], abs=1e-18)
    assert "Gauss-Newton" in record["method"]
    # The fit's other figures, checked against their definitions.
    np.testing.assert_allclose(fit.residuals, r - kc.predicted_readings(fit.geometry, q), atol=1e-15)
    np.testing.assert_allclose(fit.standard_errors, np.sqrt(np.diag(fit.covariance)), rtol=1e-12)
    s = fit.singular_values
    assert np.all(np.diff(s) <= 0) and fit.condition_number == pytest.approx(s[0] / s[-1], rel=1e-12)
    assert 1 < fit.iterations < kc.MAX_ITERATIONS and fit.n_poses == 30 and fit.noise is NOISE
    np.testing.assert_array_equal(fit.nominal, kc.parameters_of(NOMINAL))


def test_mismatched_logs_are_refused():
    poses = NOMINAL.sample_workspace(10, np.random.default_rng(0))
    readings = kc.predicted_readings(NOMINAL, poses)
    for p, r in ((poses[:, :5], readings[:, :5]), (poses, readings[:9]), (poses[:9], readings)):
        with pytest.raises(ValueError, match=r"both be \(n, 6\)"):
            kc.identify_kinematics(NOMINAL, p, r)
    bad = poses.copy()
    bad[0, 4] = math.inf
    with pytest.raises(ValueError, match="finite"):
        kc.identify_kinematics(NOMINAL, bad, readings)
    # Seven poses are enough to be heard.
    assert kc.identify_kinematics(NOMINAL, poses[:7], readings[:7]).n_poses == 7


def test_an_unobservable_direction_is_described_by_its_largest_parameters():
    direction = np.zeros(kc.N_PARAMETERS)
    direction[kc.PARAMETER_NAMES.index("d1")] = 0.70
    direction[kc.PARAMETER_NAMES.index("B1.x")] = -0.69
    direction[kc.PARAMETER_NAMES.index("A2.z")] = 0.04  # below 0.05: left out
    assert kc._describe(direction) == "+0.70 d1 -0.69 B1.x"
    direction[kc.PARAMETER_NAMES.index("A2.z")] = 0.05  # 0.05 itself is named
    assert kc._describe(direction) == "+0.70 d1 -0.69 B1.x +0.05 A2.z"
    direction[kc.PARAMETER_NAMES.index("A2.z")] = 0.0
    direction[:6] = [0.3, -0.2, 0.1, 0.09, 0.08, 0.07]
    assert kc._describe(direction) == "+0.70 d1 -0.69 B1.x +0.30 A1.x -0.20 A1.y"


def test_directions_under_rcond_are_left_out_of_the_covariance():
    # With rcond near 1 only the strongest direction is kept: the covariance is that direction's alone,
    # the other 41 are named, and the fit does not move along them.
    poses = kc.design_poses(NOMINAL, 12, seed=5, candidates=400, random_trials=1).poses
    truth = _machine(64)
    readings = kc.predicted_readings(truth, poses)
    fit = kc.identify_kinematics(NOMINAL, poses, readings, NOISE, rcond=0.999999)
    assert fit.rank == 1 and len(fit.unobservable) == kc.N_PARAMETERS - 1
    assert fit.condition_number == 1.0
    Jw = kc.whitened_jacobian(NOMINAL, poses, NOISE)
    _, s, Vt = np.linalg.svd(Jw, full_matrices=False)
    np.testing.assert_allclose(fit.covariance, np.outer(Vt[0], Vt[0]) / fit.singular_values[0] ** 2, atol=1e-15)
    change = fit.parameters - fit.nominal
    np.testing.assert_allclose(change, np.dot(change, Vt[0]) * Vt[0], atol=1e-9)
    assert np.abs(change).max() > 1e-6
    # No parameter lies wholly in the 41 left out, so each keeps a (tiny) standard error.
    assert np.all(np.isfinite(fit.standard_errors))
    full = kc.identify_kinematics(NOMINAL, poses, readings, NOISE)
    assert full.rank == kc.N_PARAMETERS and full.unobservable == ()


def test_condition_number_is_that_of_the_whitened_jacobian():
    poses = NOMINAL.sample_workspace(20, np.random.default_rng(9))
    Jw = kc.whitened_jacobian(NOMINAL, poses, NOISE)
    assert Jw.shape == (120, 42)
    s = np.linalg.svd(Jw, compute_uv=False)
    assert kc.condition_number(NOMINAL, poses) == pytest.approx(s[0] / s[-1], rel=1e-9)
    # Whitening: the Jacobian rows of a pose times the whitener of that pose.
    theta = kc.parameters_of(NOMINAL)
    W = kc.residual_whiteners(theta, poses[3], NOISE)[0]
    np.testing.assert_allclose(Jw[18:24], W @ kc.parameter_jacobian(theta, poses[3])[0], rtol=1e-12)
    # Identical poses repeat one another: the information is rank 6, the condition number infinite or huge.
    same = np.repeat(poses[:1], 10, axis=0)
    assert kc.condition_number(NOMINAL, same) > 1e12


def test_the_readings_model_adds_the_offsets_to_the_joint_distances():
    truth = _machine(62)
    poses = NOMINAL.sample_workspace(4, np.random.default_rng(10))
    readings = kc.predicted_readings(truth, poses)
    np.testing.assert_allclose(readings, inverse_kinematics(truth, poses) + truth.encoder_offsets, atol=1e-15)
    n, RA, R, model = kc._legs(kc.parameters_of(truth), poses)
    np.testing.assert_allclose(model, readings, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(n, axis=2), 1.0, atol=1e-15)
    np.testing.assert_allclose(R, rotation_matrix(poses[:, 3:]), atol=0)
    np.testing.assert_allclose(RA[2, 4], R[2] @ truth.A[4], atol=1e-15)
    assert kc.predicted_readings(truth, poses[0]).shape == (1, 6)


def test_quantise_rounds_to_the_grid():
    readings = np.array([0.80002, 0.800026, -0.000024, 0.8])
    np.testing.assert_allclose(kc.quantise(readings, 5e-5), [0.8, 0.80005, 0.0, 0.8], atol=1e-15)
    np.testing.assert_array_equal(kc.quantise(readings, 0.0), readings)


def test_the_instrument_noise_is_drawn_on_its_own_axes():
    rng = np.random.default_rng(11)
    poses = np.repeat(NOMINAL.sample_workspace(1, rng), 4000, axis=0)
    noise = kc.MeasurementNoise(position=2e-5, rotation=3e-4)
    seen = kc.perturb_poses(poses, noise, rng)
    np.testing.assert_allclose((seen[:, :3] - poses[:, :3]).std(axis=0), 2e-5, rtol=0.06)
    assert np.abs((seen[:, :3] - poses[:, :3]).mean(axis=0)).max() < 2e-6
    turn = Rotation.from_euler("ZYX", seen[:, 3:]) * Rotation.from_euler("ZYX", poses[:, 3:]).inv()
    rotvec = turn.as_rotvec()  # about B's axes, each axis with the stated spread
    np.testing.assert_allclose(rotvec.std(axis=0), 3e-4, rtol=0.06)
    # Poses written as integers are numbers like any other.
    home = kc.perturb_poses([[0, 0, 1, 0, 0, 0]], kc.MeasurementNoise(position=0.0, rotation=0.0), rng)
    np.testing.assert_allclose(home, [[0, 0, 1, 0, 0, 0]], atol=1e-15)
    # Zero noise reports the poses themselves.
    still = kc.perturb_poses(poses[:3], kc.MeasurementNoise(position=0.0, rotation=0.0), rng)
    np.testing.assert_allclose(still, poses[:3], atol=1e-15)


def test_pose_error_norms():
    true = NOMINAL.sample_workspace(3, np.random.default_rng(12))
    est = true.copy()
    est[0, :3] += [3e-4, 0, -4e-4]
    turned = Rotation.from_rotvec([0.0, 0.002, 0.0]) * Rotation.from_euler("ZYX", true[1, 3:])
    est[1, 3:] = turned.as_euler("ZYX")
    est[2, 0] = math.nan
    t, r = kc.pose_error_norms(est, true)
    np.testing.assert_allclose(t[:2], [5e-4, 0.0], atol=1e-15)
    np.testing.assert_allclose(r[:2], [0.0, 0.002], atol=1e-12)
    assert math.isnan(t[2]) and math.isnan(r[2])


def test_fk_with_the_true_model_has_no_model_error():
    truth = _machine(63)
    poses = NOMINAL.sample_workspace(5, np.random.default_rng(13))
    t, r = kc.fk_model_error(truth, truth, poses)
    assert t.max() < 1e-12 and r.max() < 1e-12
    t, r = kc.fk_model_error(truth, NOMINAL, poses)
    assert t.min() > 1e-5  # 0.3 mm joint errors move FK by more than 10 um everywhere


def test_evaluation_poses_hold_the_feasible_corners_and_uniform_poses():
    poses = kc.evaluation_poses(NOMINAL, 50, 3)
    lo, hi = NOMINAL.pose_bounds()
    corners = np.all(np.isclose(poses, lo) | np.isclose(poses, hi), axis=1)
    feasible_corners = kc._feasible(
        NOMINAL, NOMINAL.home_pose + np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T * (hi - lo) / 2
    )
    assert np.count_nonzero(corners) == np.count_nonzero(feasible_corners) > 32
    assert np.unique(poses[corners], axis=0).shape[0] == np.count_nonzero(corners)  # distinct corners
    assert poses.shape[0] == np.count_nonzero(corners) + np.count_nonzero(kc._feasible(NOMINAL, poses[~corners]))
    assert 40 <= np.count_nonzero(~corners) <= 50 and np.all(NOMINAL.in_workspace(poses))
    np.testing.assert_array_equal(kc.evaluation_poses(NOMINAL, 50, 3), poses)  # seeded
    assert not np.array_equal(kc.evaluation_poses(NOMINAL, 50, 4)[-1], poses[-1])


def test_a_pose_with_a_leg_at_its_stroke_limit_is_not_feasible():
    import dataclasses

    from spft_drake.core.geometry import StrokeLimits

    home = NOMINAL.home_pose
    lengths = inverse_kinematics(NOMINAL, home)
    assert kc._feasible(NOMINAL, home[None])[0]
    for stroke in (StrokeLimits(lengths.min(), 2.0), StrokeLimits(0.1, lengths.max())):
        assert not kc._feasible(dataclasses.replace(NOMINAL, stroke=stroke), home[None])[0]
    outside = home.copy()
    outside[0] = NOMINAL.pose_bounds()[1][0] + 1e-3
    assert not kc._feasible(NOMINAL, outside[None])[0]


def test_the_candidates_are_the_box_grid_and_uniform_poses():
    cand = kc._candidates(NOMINAL, 0.5, 10, np.random.default_rng(14))
    half = 0.5 * NOMINAL.workspace.half_widths
    grid = np.round((cand[:-10] - NOMINAL.home_pose) / half, 12) if cand.shape[0] > 10 else None
    assert grid is not None and np.all(np.isin(grid, [-1.0, 0.0, 1.0]))
    assert np.all(np.sum(grid == 0.0, axis=1) <= 1)
    # All 2^6 corners and 6 x 2^5 face points at half the box are feasible on the reference platform.
    assert cand.shape[0] == 64 + 6 * 32 + 10
    assert np.all(np.abs(cand[-10:] - NOMINAL.home_pose) <= half + 1e-15)


def test_design_poses_refuses_too_few_poses_or_candidates():
    with pytest.raises(ValueError, match="at least 7 poses"):
        kc.design_poses(NOMINAL, 6)
    count = kc._candidates(NOMINAL, 1.0, 10, np.random.default_rng([3, 7])).shape[0]
    with pytest.raises(ValueError, match=f"only {count} feasible candidate poses for 5000"):
        kc.design_poses(NOMINAL, 5000, candidates=10, seed=3, random_trials=1)
    # Seven poses, and as many poses as there are candidates, are designs.
    assert kc.design_poses(NOMINAL, 7, candidates=50, random_trials=1).poses.shape == (7, 6)
    every = kc.design_poses(NOMINAL, count, candidates=10, seed=3, random_trials=1)
    assert every.poses.shape == (count, 6) and every.candidates == count


def test_a_design_is_reproducible_from_its_seed():
    a = kc.design_poses(NOMINAL, 10, candidates=200, seed=11, random_trials=2)
    b = kc.design_poses(NOMINAL, 10, candidates=200, seed=11, random_trials=2)
    np.testing.assert_array_equal(a.poses, b.poses)
    assert a.random_condition_number == b.random_condition_number
    c = kc.design_poses(NOMINAL, 10, candidates=200, seed=12, random_trials=2)
    assert not np.array_equal(a.poses, c.poses)


def test_a_target_the_least_poses_already_meet_takes_no_more():
    design = kc.design_poses(NOMINAL, 20, target=(1.0, 1.0), candidates=300, random_trials=1)
    assert design.poses.shape == (20, 6)


def test_the_random_comparison_poses_keep_to_the_fraction_and_the_strokes():
    poses = kc._feasible_random(NOMINAL, 40, 0.5, np.random.default_rng(16))
    assert poses.shape == (40, 6)
    assert np.all(np.abs(poses - NOMINAL.home_pose) <= 0.5 * NOMINAL.workspace.half_widths + 1e-15)
    assert np.all(kc._feasible(NOMINAL, poses))


def test_the_fit_counts_its_gauss_newton_steps_and_stops_at_the_limit(monkeypatch):
    poses = kc.design_poses(NOMINAL, 20, seed=8, candidates=500, random_trials=1).poses
    # The nominal machine's own readings: the first step is already below the tolerance.
    exact = kc.identify_kinematics(NOMINAL, poses, kc.predicted_readings(NOMINAL, poses), NOISE)
    assert exact.iterations == 1
    far = _machine(65, joint=2e-3, offset=2e-3)
    readings = kc.predicted_readings(far, poses)
    free = kc.identify_kinematics(NOMINAL, poses, readings, NOISE)
    assert 2 < free.iterations < kc.MAX_ITERATIONS
    monkeypatch.setattr(kc, "MAX_ITERATIONS", 2)
    held = kc.identify_kinematics(NOMINAL, poses, readings, NOISE)
    assert held.iterations == 2
    assert np.abs(held.parameters - kc.parameters_of(far)).max() > np.abs(free.parameters - kc.parameters_of(far)).max()


def test_a_parameter_no_reading_sees_has_no_standard_error():
    # Leg 1 vertical and the platform moved only up and down: leg 1's unit vector is always z, so no
    # reading depends on A1.x, A1.y, B1.x or B1.y. Those four have no standard error; d1 has one.
    theta = kc.parameters_of(NOMINAL)
    theta[18:20] = theta[0:2]  # B1.xy under A1.xy
    vertical = kc.with_parameters(NOMINAL, theta)
    poses = np.tile(NOMINAL.home_pose, (9, 1))
    poses[:, 2] += np.linspace(-0.04, 0.04, 9)
    fit = kc.identify_kinematics(vertical, poses, kc.predicted_readings(vertical, poses), NOISE)
    blind = [kc.PARAMETER_NAMES.index(name) for name in ("A1.x", "A1.y", "B1.x", "B1.y")]
    assert np.all(np.isnan(fit.standard_errors[blind]))
    seen = np.setdiff1d(np.arange(kc.N_PARAMETERS), blind)
    assert np.all(np.isfinite(fit.standard_errors[seen]))
    assert fit.rank < kc.N_PARAMETERS - 4


def test_the_reduced_chi_square_is_the_whitened_sum_per_degree_of_freedom():
    truth = _machine(66)
    poses = kc.design_poses(NOMINAL, 15, seed=9, candidates=500, random_trials=1).poses
    q, r = kc.synthetic_log(truth, poses, NOISE, RESOLUTION, np.random.default_rng(66))
    fit = kc.identify_kinematics(NOMINAL, q, r, NOISE)
    W = kc.residual_whiteners(fit.parameters, q, NOISE)
    whitened = np.einsum("kij,kj->ki", W, fit.residuals)
    assert fit.reduced_chi_square == pytest.approx(np.sum(whitened**2) / (6 * 15 - fit.rank), rel=1e-9)


def _rotation_vector_of(R_est, R_true):
    return Rotation.from_matrix(R_est @ R_true.T).as_rotvec()


def test_the_predicted_fk_error_is_the_covariance_through_fk_by_finite_differences():
    # At one strongly turned pose: FK's pose error per parameter error, by finite differences of the
    # real FK (the model off by h in one parameter, the readings exact), carries the fit's covariance.
    from spft_drake.core.kinematics import forward_kinematics

    poses = kc.design_poses(NOMINAL, 30, seed=10, candidates=600, random_trials=1).poses
    fit = kc.identify_kinematics(NOMINAL, poses, kc.predicted_readings(NOMINAL, poses), NOISE)
    pose = NOMINAL.home_pose + 0.9 * np.array([1, -1, 1, 1, 1, -1]) * NOMINAL.workspace.half_widths
    readings = kc.predicted_readings(NOMINAL, pose)[0]
    theta = kc.parameters_of(NOMINAL)
    h = 1e-7
    S = np.zeros((6, kc.N_PARAMETERS))
    R0 = rotation_matrix(pose[3:])
    for j in range(kc.N_PARAMETERS):
        model = kc.with_parameters(NOMINAL, theta + h * np.eye(kc.N_PARAMETERS)[j])
        fk = forward_kinematics(model, model.lengths_from_readings(readings), pose)
        assert fk.ok
        S[:3, j] = (fk.pose[:3] - pose[:3]) / h
        S[3:, j] = _rotation_vector_of(rotation_matrix(fk.pose[3:]), R0) / h
    expected_t = kc.PREDICTION_FACTOR * np.sqrt(np.trace(S[:3] @ fit.covariance @ S[:3].T))
    expected_r = kc.PREDICTION_FACTOR * np.sqrt(np.trace(S[3:] @ fit.covariance @ S[3:].T))
    got_t, got_r = kc.predicted_fk_error(NOMINAL, poses, NOISE, evaluation=pose)
    assert got_t == pytest.approx(expected_t, rel=1e-4)
    assert got_r == pytest.approx(expected_r, rel=1e-4)
    # Over the default evaluation poses (seeded) the largest is taken, and it is larger than at one pose.
    default = kc.predicted_fk_error(NOMINAL, poses, NOISE)
    again = kc.predicted_fk_error(
        NOMINAL, poses, NOISE, evaluation=kc.evaluation_poses(NOMINAL, kc.PREDICTION_POSES, 17)
    )
    assert again == default
    home = kc.predicted_fk_error(NOMINAL, poses, NOISE, evaluation=NOMINAL.home_pose)
    assert home[0] < default[0] and home[1] < default[1]
    # The prediction scales with the stated noise.
    double = kc.MeasurementNoise(2 * NOISE.reading, 2 * NOISE.position, 2 * NOISE.rotation)
    np.testing.assert_allclose(kc.predicted_fk_error(NOMINAL, poses, double), 2 * np.array(default), rtol=1e-9)


def test_a_prediction_from_poses_that_leave_directions_undetermined_ignores_them():
    # Pure translations leave 18 directions unseen (see above): the prediction is that of the directions
    # seen, not the huge variance of the unseen ones.
    poses = NOMINAL.sample_workspace(40, np.random.default_rng(15))
    poses[:, 3:] = 0.0
    t, r = kc.predicted_fk_error(NOMINAL, poses, NOISE)
    assert np.isfinite(t) and np.isfinite(r) and t < 1e-3 and r < 1e-2


def test_feasibility_is_judged_pose_by_pose():
    import dataclasses

    from spft_drake.core.geometry import StrokeLimits

    home = NOMINAL.home_pose
    raised = home + np.array([0, 0, 0.02, 0, 0, 0])
    tight = dataclasses.replace(
        NOMINAL, stroke=StrokeLimits(inverse_kinematics(NOMINAL, home).max() + 1e-4, NOMINAL.stroke.max_length)
    )
    np.testing.assert_array_equal(kc._feasible(tight, np.array([raised, home, raised])), [True, False, True])


def test_the_condition_number_of_poses_that_miss_parameters():
    # A parameter no reading sees (see above) leaves a zero singular value: an infinite condition number,
    # without dividing by zero. Pure translations leave directions nearly unseen: finite, huge.
    theta = kc.parameters_of(NOMINAL)
    theta[18:20] = theta[0:2]
    vertical = kc.with_parameters(NOMINAL, theta)
    poses = np.tile(NOMINAL.home_pose, (9, 1))
    poses[:, 2] += np.linspace(-0.04, 0.04, 9)
    with np.errstate(divide="raise", invalid="raise"):
        assert kc.condition_number(vertical, poses) == math.inf
    translations = NOMINAL.sample_workspace(40, np.random.default_rng(17))
    translations[:, 3:] = 0.0
    assert 1e8 < kc.condition_number(NOMINAL, translations) < math.inf


def test_a_design_reports_its_figures_for_the_stated_noise():
    noise = kc.MeasurementNoise(reading=2e-5, position=3e-5, rotation=1e-4)
    design = kc.design_poses(NOMINAL, 25, noise=noise, candidates=300, seed=13, random_trials=2)
    assert design.condition_number == pytest.approx(kc.condition_number(NOMINAL, design.poses, noise), rel=1e-12)
    assert design.condition_number != pytest.approx(kc.condition_number(NOMINAL, design.poses), rel=1e-3)
    randoms = [
        kc.condition_number(NOMINAL, kc._feasible_random(NOMINAL, 25, 1.0, np.random.default_rng([13, 8, t])), noise)
        for t in range(2)
    ]
    assert design.random_condition_number == pytest.approx(np.median(randoms), rel=1e-12)
    # Without a target the prediction is still made, for the poses chosen.
    t, r = kc.predicted_fk_error(NOMINAL, design.poses, noise)
    assert design.predicted_translation == pytest.approx(t, rel=0.01)  # the design adds a weak prior
    assert design.predicted_rotation == pytest.approx(r, rel=0.01)
