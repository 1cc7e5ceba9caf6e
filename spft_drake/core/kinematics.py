"""Inverse and forward kinematics of the 6-6 Stewart platform (docs/method.md, section Kinematics).

Pose ``q = [x, y, z, alpha, beta, gamma]`` of P in B (m, rad), with
``R = Rz(alpha) Ry(beta) Rx(gamma)`` (the paper's eq. 7; Drake's
``RollPitchYaw(gamma, beta, alpha)``). Limb length ``l_i = ||R A_i + M - B_i||``.

Every function takes one pose, shape (6,), or a batch, shape (n, 6).

Forward kinematics runs on an ``FkSolver`` (``spft_drake.core.fk_solver``),
which holds the geometry as plain arrays and floats; the module functions
here fetch one from a small cache keyed by the geometry's numbers, so calling
them repeatedly costs no set-up.
"""

from __future__ import annotations

import math

import numpy as np

from spft_drake.core import fk_solver as _fk
from spft_drake.core.fk_result import (  # noqa: F401 (re-exported: import them from here)
    LENGTH_TOLERANCE,
    MAX_ITERATIONS,
    MAX_STEP_ROTATION,
    MAX_STEP_TRANSLATION,
    FkBatchResult,
    FkResult,
    FkStatus,
)
from spft_drake.core.fk_solver import FkSolver, FkTrack  # noqa: F401 (re-exported)
from spft_drake.core.geometry import PlatformGeometry


def rotation_matrix(angles) -> np.ndarray:
    """R = Rz(alpha) Ry(beta) Rx(gamma) for [alpha, beta, gamma] (3,) or (n, 3)."""
    angles = np.asarray(angles, dtype=float)
    if angles.ndim == 1:
        a, b, c = angles
        ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
        return np.array(
            [
                [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
                [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
                [-sb, cb * sc, cb * cc],
            ]
        )
    ca, sa = np.cos(angles[:, 0]), np.sin(angles[:, 0])
    cb, sb = np.cos(angles[:, 1]), np.sin(angles[:, 1])
    cc, sc = np.cos(angles[:, 2]), np.sin(angles[:, 2])
    R = np.empty((angles.shape[0], 3, 3))
    R[:, 0, 0] = ca * cb
    R[:, 0, 1] = ca * sb * sc - sa * cc
    R[:, 0, 2] = ca * sb * cc + sa * sc
    R[:, 1, 0] = sa * cb
    R[:, 1, 1] = sa * sb * sc + ca * cc
    R[:, 1, 2] = sa * sb * cc - ca * sc
    R[:, 2, 0] = -sb
    R[:, 2, 1] = cb * sc
    R[:, 2, 2] = cb * cc
    return R


def angular_velocity_map(angles) -> np.ndarray:
    """E(angles) with omega_B = E @ [alpha', beta', gamma'] (angular velocity in B)."""
    angles = np.asarray(angles, dtype=float)
    a, b = angles[..., 0], angles[..., 1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    E = np.zeros(angles.shape[:-1] + (3, 3))
    E[..., 2, 0] = 1.0
    E[..., 0, 1] = -sa
    E[..., 1, 1] = ca
    E[..., 0, 2] = ca * cb
    E[..., 1, 2] = sa * cb
    E[..., 2, 2] = -sb
    return E


def angle_rates_from_angular_velocity(angles, omega_B) -> np.ndarray:
    """[alpha', beta', gamma'] = E(angles)^-1 omega_B, in closed form (one sample).

    From omega = alpha' e_z + beta' Rz e_y + gamma' Rz Ry e_x: gamma' =
    (c_a w_x + s_a w_y) / c_b, beta' = c_a w_y - s_a w_x, alpha' = w_z + s_b gamma'.
    Singular only at beta = +-90 deg, far outside any workspace here.
    """
    a, b = float(angles[0]), float(angles[1])
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    wx, wy, wz = float(omega_B[0]), float(omega_B[1]), float(omega_B[2])
    gamma_rate = (ca * wx + sa * wy) / cb
    return np.array([wz + sb * gamma_rate, ca * wy - sa * wx, gamma_rate])


def pose_rate_to_twist(q) -> np.ndarray:
    """T(q) with twist_P = T @ q': [v; omega] of P, both expressed in P.

    This is the map that makes ``dl/dq = G(q)^T T(q)`` (statics duality).
    """
    q = np.asarray(q, dtype=float)
    R = rotation_matrix(q[..., 3:])
    Rt = np.swapaxes(R, -1, -2)
    T = np.zeros(q.shape[:-1] + (6, 6))
    T[..., :3, :3] = Rt
    T[..., 3:, 3:] = Rt @ angular_velocity_map(q[..., 3:])
    return T


def leg_vectors(geometry: PlatformGeometry, q):
    """Leg vectors in B, base joint to platform joint, and R A_i.

    Returns:
        (L, RA, R): L = R A_i + M - B_i and RA = R A_i, shape (..., 6, 3);
        R the rotation, shape (..., 3, 3).
    """
    q = np.asarray(q, dtype=float)
    R = rotation_matrix(q[..., 3:])
    RA = geometry.A @ np.swapaxes(R, -1, -2)
    L = RA + (q[..., None, :3] - geometry.B)
    return L, RA, R


def inverse_kinematics(geometry: PlatformGeometry, q) -> np.ndarray:
    """Limb lengths l_i = ||R A_i + M - B_i|| (m), shape (6,) or (n, 6)."""
    L, _, _ = leg_vectors(geometry, q)
    return np.sqrt(np.einsum("...ij,...ij->...i", L, L))


def cross(a, b):
    """Row-wise cross product, ``np.cross``'s numbers (the same products and differences): np.cross costs
    ~10 us on 6x3 arrays and on single 3-vectors, this a few."""
    return a[..., [1, 2, 0]] * b[..., [2, 0, 1]] - a[..., [2, 0, 1]] * b[..., [1, 2, 0]]


def length_jacobian(geometry: PlatformGeometry, q) -> np.ndarray:
    """dl/dq, shape (6, 6) or (n, 6, 6), analytic."""
    q = np.asarray(q, dtype=float)
    L, RA, _ = leg_vectors(geometry, q)
    n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]
    E = angular_velocity_map(q[..., 3:])
    return np.concatenate([n, cross(RA, n) @ E], axis=-1)


def linearised_guess(geometry: PlatformGeometry, lengths) -> np.ndarray:
    """A start for Newton: the home pose moved by J(home)^-1 (l - l_home)."""
    home = geometry.home_pose
    J0 = length_jacobian(geometry, home)
    dl = np.asarray(lengths, dtype=float) - inverse_kinematics(geometry, home)
    return home + np.linalg.solve(J0, dl[..., None])[..., 0] if dl.ndim > 1 else home + np.linalg.solve(J0, dl)


def _precheck(geometry: PlatformGeometry, lengths):
    """Per-sample flags from the measurement alone: (all finite, all in stroke)."""
    finite = np.all(np.isfinite(lengths), axis=-1)
    inside = np.all((lengths >= geometry.stroke.min_length) & (lengths <= geometry.stroke.max_length), axis=-1)
    return finite, inside


def forward_kinematics(
    geometry: PlatformGeometry,
    lengths,
    q0=None,
    *,
    tolerance: float = LENGTH_TOLERANCE,
    max_iterations: int = MAX_ITERATIONS,
) -> FkResult:
    """Pose from six limb lengths by Newton iteration.

    Args:
        geometry: The platform.
        lengths: Measured limb lengths (6,), m.
        q0: Warm start (the previous pose); None (or a non-finite or absurd
            pose) starts from a polynomial fit of the inverse map over the
            workspace (better than the linearised guess about the home pose,
            which it falls back to).
        tolerance: Accepted max ``|l(q) - lengths|``, m.
        max_iterations: Newton iteration limit.

    Returns:
        An FkResult; its pose is NaN unless the solve succeeded.
    """
    return _fk.fk_solver(geometry).solve(lengths, q0, tolerance=tolerance, max_iterations=max_iterations)


def forward_kinematics_batch(
    geometry: PlatformGeometry,
    lengths,
    q0=None,
    *,
    tolerance: float = LENGTH_TOLERANCE,
    max_iterations: int = MAX_ITERATIONS,
) -> FkBatchResult:
    """Forward kinematics of n samples at once (vectorised Newton).

    Args:
        geometry: The platform.
        lengths: Limb lengths, shape (n, 6), m.
        q0: Starts, shape (n, 6) or (6,); None (or a non-finite or absurd row)
            uses the polynomial start per sample (good to ~1e-5 over the workspace, so
            1-2 iterations).
        tolerance: Accepted max ``|l(q) - lengths|`` per sample, m.
        max_iterations: Newton iteration limit.

    Returns:
        Per-sample poses, statuses, iteration counts and residuals.
    """
    return _fk.fk_solver(geometry).solve_batch(lengths, q0, tolerance=tolerance, max_iterations=max_iterations)


def forward_kinematics_least_squares(
    geometry: PlatformGeometry, lengths, q0=None, *, tolerance: float = LENGTH_TOLERANCE
) -> FkResult:
    """Reference FK by ``scipy.optimize.least_squares`` (slow; the benchmarks' baseline).

    Straightforward use: residual l(q) - lengths with the analytic Jacobian,
    Levenberg-Marquardt, tight tolerances, started from q0 or the linearised
    guess. Same statuses and checks as ``forward_kinematics``.
    """
    from scipy.optimize import least_squares

    lengths = np.asarray(lengths, dtype=float)
    if lengths.shape != (6,):
        raise ValueError(f"lengths must have shape (6,), got {lengths.shape}")
    finite, inside = _precheck(geometry, lengths)
    if not finite or not inside:
        return FkResult(np.full(6, np.nan), FkStatus.NONFINITE if not finite else FkStatus.STROKE, 0, math.nan)
    start = linearised_guess(geometry, lengths) if q0 is None or not np.all(np.isfinite(q0)) else np.array(q0, float)
    solution = least_squares(
        lambda q: inverse_kinematics(geometry, q) - lengths,
        start,
        jac=lambda q: length_jacobian(geometry, q),
        method="lm",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
    )
    residual = float(np.max(np.abs(solution.fun)))
    if not residual <= tolerance:
        return FkResult(np.full(6, np.nan), FkStatus.NO_CONVERGENCE, int(solution.nfev), residual)
    status = FkStatus.OK if geometry.in_workspace(solution.x) else FkStatus.OUTSIDE_WORKSPACE
    return FkResult(solution.x, status, int(solution.nfev), residual)


def fk_solver(geometry: PlatformGeometry):
    """The cached ``FkSolver`` for a geometry (see ``spft_drake.core.fk_solver``)."""
    return _fk.fk_solver(geometry)
