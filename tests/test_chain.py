"""The offline chain (FK + G f + gravity compensation): single vs batch vs direct, warm starts, baseline."""

import itertools
import math

import numpy as np
import pytest

from spft_drake.core import fk_solver
from spft_drake.core.chain import OfflineEstimator, estimate_batch
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import (
    LENGTH_TOLERANCE,
    FkStatus,
    forward_kinematics,
    forward_kinematics_batch,
    forward_kinematics_least_squares,
    inverse_kinematics,
    length_jacobian,
)
from spft_drake.core.wrench import leg_wrench, screw_matrix


@pytest.fixture(scope="module")
def model(geometry):
    masses = (geometry.platform, geometry.fixtures)
    total = sum(b.mass for b in masses)
    return GravityModel(total * geometry.gravity, sum(b.mass * b.barycenter for b in masses) / total)


def smooth_log(geometry, rng, n=400):
    """A 1 kHz slow motion over the workspace with noisy lengths, and plausible forces."""
    t = np.arange(n) / 1000.0
    q = geometry.home_pose + 0.8 * geometry.workspace.half_widths * np.sin(
        2 * np.pi * rng.uniform(0.5, 2.0, 6) * t[:, None] + rng.uniform(0, 2 * np.pi, 6)
    )
    lengths = inverse_kinematics(geometry, q) + rng.normal(0, 15e-6, (n, 6))
    forces = -300.0 + rng.normal(0, 50.0, (n, 6))
    return q, lengths, forces


def direct(geometry, model, q, f):
    """The chain written out from the library's plain pieces."""
    return model.compensate(q, screw_matrix(geometry, q) @ f)


def test_single_matches_batch(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng)
    batch = estimate_batch(geometry, lengths, forces, model)
    est = OfflineEstimator(geometry, model)
    for k in range(len(lengths)):
        fk, W = est.estimate(lengths[k], forces[k])
        assert fk.status is batch.status[k] is FkStatus.OK
        np.testing.assert_allclose(fk.pose, batch.poses[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(W, batch.wrenches[k], rtol=0, atol=1e-9 * np.abs(forces[k]).max())


def test_chain_matches_direct_computation(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng)
    est = OfflineEstimator(geometry, model)
    batch = estimate_batch(geometry, lengths, forces, model)
    batch_raw = estimate_batch(geometry, lengths, forces)
    for k in range(0, len(lengths), 7):
        fk, W = est.estimate(lengths[k], forces[k])
        # At the chain's own pose, reusing FK's leg vectors is only a rearrangement.
        np.testing.assert_allclose(W, direct(geometry, model, fk.pose, forces[k]), rtol=0, atol=1e-9)
        np.testing.assert_allclose(batch.wrenches[k], direct(geometry, model, batch.poses[k], forces[k]), atol=1e-9)
        np.testing.assert_allclose(batch_raw.wrenches[k], leg_wrench(geometry, batch.poses[k], forces[k]), atol=1e-9)
        # Against an independent cold FK: the same pose within the FK accuracy.
        ref = forward_kinematics(geometry, lengths[k])
        assert ref.ok
        np.testing.assert_allclose(fk.pose, ref.pose, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            W, direct(geometry, model, ref.pose, forces[k]), rtol=0, atol=1e-9 * np.abs(forces[k]).max()
        )
    est_raw = OfflineEstimator(geometry)
    fk, W = est_raw.estimate(lengths[0], forces[0])
    np.testing.assert_allclose(W, leg_wrench(geometry, fk.pose, forces[0]), atol=1e-9)


def test_failed_sample_does_not_move_the_warm_start(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng, n=30)
    lo, hi = geometry.stroke.min_length + 0.002, geometry.stroke.max_length - 0.002
    # Non-finite, outside the stroke, and inside the stroke but with no pose
    # that Newton reaches from the last one (legs 3 and 6 long, the rest short).
    bad = [np.full(6, np.nan), lengths[10] + np.r_[0.5, 0, 0, 0, 0, 0], np.array([lo, lo, hi, lo, lo, hi])]
    clean = OfflineEstimator(geometry, model)
    spoiled = OfflineEstimator(geometry, model)
    for k in range(len(lengths)):
        if k == 10:
            statuses = []
            for b in bad:
                fk, W = spoiled.estimate(b, forces[k])
                statuses.append(fk.status)
                assert np.all(np.isnan(fk.pose)) and np.all(np.isnan(W))
            assert statuses == [FkStatus.NONFINITE, FkStatus.STROKE, FkStatus.NO_CONVERGENCE]
        a, b = clean.estimate(lengths[k], forces[k]), spoiled.estimate(lengths[k], forces[k])
        # Bit for bit: the failures left nothing behind.
        assert a[0].status is b[0].status is FkStatus.OK
        assert np.array_equal(a[0].pose, b[0].pose) and np.array_equal(a[1], b[1])
        assert a[0].iterations == b[0].iterations


def test_unreachable_sample_is_reported_not_stale(geometry, model):
    est = OfflineEstimator(geometry, model)
    home_lengths = inverse_kinematics(geometry, geometry.home_pose)
    fk, _ = est.estimate(home_lengths, np.zeros(6))
    assert fk.ok
    lengths = np.clip(
        home_lengths * np.array([1.2, 0.85, 1.2, 0.85, 1.2, 0.85]),
        geometry.stroke.min_length,
        geometry.stroke.max_length,
    )
    fk, W = est.estimate(lengths, np.zeros(6))
    assert not fk.ok
    assert not np.allclose(fk.pose, geometry.home_pose)
    if fk.status is FkStatus.NO_CONVERGENCE:
        assert np.all(np.isnan(fk.pose)) and np.all(np.isnan(W))


def test_warm_start_survives_large_jumps(geometry, model, rng):
    # Independent samples: every warm start is far off, so the kept Jacobian
    # is rejected and replaced; the answer must not suffer.
    q = geometry.sample_workspace(300, rng)
    est = OfflineEstimator(geometry, model)
    for k, lengths in enumerate(inverse_kinematics(geometry, q)):
        fk, _ = est.estimate(lengths, np.zeros(6))
        assert fk.ok, (k, fk)
        assert np.abs(fk.pose - q[k]).max() < 1e-9


def test_batch_reports_each_failure_and_keeps_the_rest(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng, n=20)
    lengths = lengths.copy()
    lengths[3, 2] = np.inf
    lengths[5, 0] = np.nan
    lengths[7, 1] = geometry.stroke.max_length + 0.01
    outside = geometry.home_pose + np.r_[0.06, 0, 0, 0, 0, 0]
    lengths[9] = inverse_kinematics(geometry, outside)
    result = estimate_batch(geometry, lengths, forces, model)
    assert result.status[3] is FkStatus.NONFINITE and result.status[5] is FkStatus.NONFINITE
    assert result.status[7] is FkStatus.STROKE
    assert result.status[9] is FkStatus.OUTSIDE_WORKSPACE
    np.testing.assert_allclose(result.poses[9], outside, atol=1e-9)
    np.testing.assert_allclose(result.wrenches[9], direct(geometry, model, result.poses[9], forces[9]), atol=1e-9)
    for k in (3, 5, 7):
        assert np.all(np.isnan(result.poses[k])) and np.all(np.isnan(result.wrenches[k]))
    good = [k for k in range(20) if k not in (3, 5, 7, 9)]
    assert all(result.status[k] is FkStatus.OK for k in good)
    assert np.all(np.isfinite(result.wrenches[good]))


def test_batch_chunks_and_lapack_fallback_agree(geometry, rng, monkeypatch):
    q = geometry.sample_workspace(50, rng)
    lengths = inverse_kinematics(geometry, q)
    reference = forward_kinematics_batch(geometry, lengths)
    assert np.all(reference.ok)
    # Chunks of 7 columns, and every sample through LAPACK instead of the
    # unpivoted elimination: same poses.
    monkeypatch.setattr(fk_solver, "_BATCH_CHUNK", 7)
    chunked = forward_kinematics_batch(geometry, lengths)
    monkeypatch.setattr(fk_solver, "_PIVOT_FLOOR", np.inf)
    pivoted = forward_kinematics_batch(geometry, lengths)
    for result in (chunked, pivoted):
        assert np.all(result.ok)
        np.testing.assert_allclose(result.poses, q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.poses, reference.poses, rtol=0, atol=1e-11)


def test_results_are_deterministic(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng, n=100)
    a = estimate_batch(geometry, lengths, forces, model)
    b = estimate_batch(geometry, lengths, forces, model)
    assert np.array_equal(a.poses, b.poses) and np.array_equal(a.wrenches, b.wrenches)
    runs = []
    for _ in range(2):
        est = OfflineEstimator(geometry, model)
        runs.append(
            np.array(
                [np.r_[fk.pose, W] for fk, W in (est.estimate(l, f) for l, f in zip(lengths, forces, strict=True))]
            )
        )
    assert np.array_equal(runs[0], runs[1])


def test_least_squares_baseline_agrees_with_newton(geometry, rng):
    q = geometry.sample_workspace(20, rng)
    for lengths in inverse_kinematics(geometry, q):
        newton = forward_kinematics(geometry, lengths)
        baseline = forward_kinematics_least_squares(geometry, lengths)
        assert newton.ok and baseline.ok
        np.testing.assert_allclose(baseline.pose, newton.pose, rtol=0, atol=1e-9)
        assert baseline.residual <= LENGTH_TOLERANCE
    lengths = inverse_kinematics(geometry, geometry.home_pose)
    assert forward_kinematics_least_squares(geometry, np.r_[np.nan, lengths[1:]]).status is FkStatus.NONFINITE
    assert forward_kinematics_least_squares(geometry, np.r_[2.0, lengths[1:]]).status is FkStatus.STROKE


def test_length_tolerance_bounds_the_pose_error(geometry, rng):
    # The derivation in kinematics.py: ||q - q*||_inf <= sqrt(6) tol / sigma_min(dl/dq)
    # over the workspace. Recompute sigma_min (corners are where it is smallest).
    half = geometry.workspace.half_widths
    corners = geometry.home_pose + half * np.array(list(itertools.product((-1.0, 1.0), repeat=6)))
    q = np.vstack([corners, geometry.sample_workspace(2000, rng)])
    sigma_min = np.linalg.svd(length_jacobian(geometry, q), compute_uv=False)[:, -1].min()
    assert sigma_min > 0.51  # the comment quotes 0.519
    assert math.sqrt(6) * LENGTH_TOLERANCE / sigma_min < 1e-9


def test_reset_gives_a_cold_start(geometry, model, rng):
    _, lengths, forces = smooth_log(geometry, rng, n=10)
    est = OfflineEstimator(geometry, model)
    for k in range(10):
        est.estimate(lengths[k], forces[k])
    est.reset()
    a = est.estimate(lengths[3], forces[3])
    b = OfflineEstimator(geometry, model).estimate(lengths[3], forces[3])
    assert np.array_equal(a[0].pose, b[0].pose) and np.array_equal(a[1], b[1])


def test_a_kept_jacobian_that_does_not_contract_is_replaced(geometry):
    solver = fk_solver.fk_solver(geometry)
    _, track = solver.solve_tracked(inverse_kinematics(geometry, geometry.home_pose), None)
    # A chord step with the negated inverse goes the wrong way: the solver must
    # notice, take a fresh Jacobian and still land on the pose.
    track._jinv = -track._jinv
    q = geometry.home_pose + np.r_[0.01, -0.01, 0.02, 0.02, -0.01, 0.03]
    fk, new_track = solver.solve_tracked(inverse_kinematics(geometry, q), track)
    assert fk.ok and new_track is not None
    np.testing.assert_allclose(fk.pose, q, rtol=0, atol=1e-9)


def test_batch_starts_and_iteration_limit(geometry, rng):
    q = geometry.sample_workspace(20, rng)
    lengths = inverse_kinematics(geometry, q)
    q0 = np.tile(geometry.home_pose, (20, 1))
    q0[::3] = np.nan  # falls back to the cold-start guess
    q0[1, 0] += 0.35  # far: the first steps are clipped
    q0[2, 0] = 1e200  # absurd: ignored rather than overflowing
    for starts in (q0, geometry.home_pose):
        result = forward_kinematics_batch(geometry, lengths, starts)
        assert np.all(result.ok)
        np.testing.assert_allclose(result.poses, q, rtol=0, atol=1e-9)
    single = forward_kinematics(geometry, lengths[2], q0[2])
    assert single.ok and np.abs(single.pose - q[2]).max() < 1e-9
    limited = forward_kinematics_batch(geometry, lengths, q0, max_iterations=1)
    stuck = ~limited.ok
    assert np.any(stuck)
    assert all(s is FkStatus.NO_CONVERGENCE for s in limited.status[stuck])
    assert np.all(np.isnan(limited.poses[stuck])) and np.all(np.isfinite(limited.residual[stuck]))
    assert np.all(limited.iterations <= 1) and np.all(limited.residual[stuck] > LENGTH_TOLERANCE)


def test_solvers_follow_the_geometry_numbers(geometry):
    from dataclasses import replace

    for k in range(fk_solver._SOLVER_CACHE_SIZE + 3):
        other = replace(geometry, nominal_height=geometry.nominal_height + 0.001 * k)
        q = other.home_pose + np.r_[0.01, 0, 0, 0, 0.02, 0]
        fk = forward_kinematics(other, inverse_kinematics(other, q))
        assert fk.ok and np.abs(fk.pose - q).max() < 1e-9
    assert len(fk_solver._solvers) <= fk_solver._SOLVER_CACHE_SIZE


def test_batch_sample_without_a_step_stops_alone(geometry, rng, monkeypatch):
    q = geometry.sample_workspace(5, rng)
    lengths = inverse_kinematics(geometry, q)
    # Every sample through LAPACK, and LAPACK finds the first one singular.
    monkeypatch.setattr(fk_solver, "_PIVOT_FLOOR", np.inf)
    real_solve, calls = np.linalg.solve, []

    def solve(J, r):
        calls.append(1)
        if len(calls) == 1:
            raise np.linalg.LinAlgError("singular matrix")
        return real_solve(J, r)

    monkeypatch.setattr(np.linalg, "solve", solve)
    result = forward_kinematics_batch(geometry, lengths)
    assert result.status[0] is FkStatus.NO_CONVERGENCE and np.all(np.isnan(result.poses[0]))
    assert result.iterations[0] == 0 and np.isfinite(result.residual[0])
    assert np.all(result.ok[1:])
    np.testing.assert_allclose(result.poses[1:], q[1:], rtol=0, atol=1e-9)
