"""Inverse and forward kinematics of the 6-6 Stewart platform (DESIGN.md 1).

Pose ``q = [x, y, z, alpha, beta, gamma]`` of P in B (m, rad), with
``R = Rz(alpha) Ry(beta) Rx(gamma)`` (the paper's eq. 7; Drake's
``RollPitchYaw(gamma, beta, alpha)``). Limb length ``l_i = ||R A_i + M - B_i||``.

Every function takes one pose, shape (6,), or a batch, shape (n, 6).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry

# Newton defaults: a length residual of 1e-12 m puts the pose within ~1e-11 m
# and rad of the solution (cond(G) < 5), far inside the 1e-9 promised.
LENGTH_TOLERANCE = 1e-12
MAX_ITERATIONS = 25
# Largest Newton step (m, rad): keeps a bad start from jumping to a mirror
# assembly mode of the platform.
MAX_STEP_TRANSLATION = 0.1
MAX_STEP_ROTATION = 0.2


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


def _cross(a, b):
    """Row-wise cross product; np.cross costs ~10 us on 6x3 arrays."""
    return a[..., [1, 2, 0]] * b[..., [2, 0, 1]] - a[..., [2, 0, 1]] * b[..., [1, 2, 0]]


def length_jacobian(geometry: PlatformGeometry, q) -> np.ndarray:
    """dl/dq, shape (6, 6) or (n, 6, 6), analytic."""
    q = np.asarray(q, dtype=float)
    L, RA, _ = leg_vectors(geometry, q)
    n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]
    E = angular_velocity_map(q[..., 3:])
    return np.concatenate([n, _cross(RA, n) @ E], axis=-1)


class FkStatus(enum.Enum):
    """Outcome of forward kinematics for one sample."""

    OK = "ok"
    #: Newton did not reach the length tolerance within the iteration limit.
    NO_CONVERGENCE = "no_convergence"
    #: A measured length lies outside the stroke limits.
    STROKE = "stroke"
    #: A measured length is NaN or infinite.
    NONFINITE = "nonfinite"
    #: Converged to a pose outside the workspace box.
    OUTSIDE_WORKSPACE = "outside_workspace"


@dataclass(frozen=True)
class FkResult:
    """Forward kinematics of one sample.

    Attributes:
        pose: The pose found; NaN unless ``status`` is OK or OUTSIDE_WORKSPACE.
        status: What happened; check it (or ``ok``) before using ``pose``.
        iterations: Newton iterations taken.
        residual: max |l(pose) - l_measured| (m); NaN when not evaluated.
    """

    pose: np.ndarray
    status: FkStatus
    iterations: int
    residual: float

    @property
    def ok(self) -> bool:
        """True when the pose solves the measured lengths inside the workspace."""
        return self.status is FkStatus.OK


@dataclass(frozen=True)
class FkBatchResult:
    """Forward kinematics of n samples: arrays of the FkResult fields."""

    poses: np.ndarray
    status: np.ndarray  # object array of FkStatus
    iterations: np.ndarray
    residual: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        return np.array([s is FkStatus.OK for s in self.status], dtype=bool)

    def __len__(self) -> int:
        return self.poses.shape[0]

    def __getitem__(self, k: int) -> FkResult:
        return FkResult(self.poses[k].copy(), self.status[k], int(self.iterations[k]), float(self.residual[k]))


def linearised_guess(geometry: PlatformGeometry, lengths) -> np.ndarray:
    """A start for Newton: the home pose moved by J(home)^-1 (l - l_home)."""
    home = geometry.home_pose
    J0 = length_jacobian(geometry, home)
    dl = np.asarray(lengths, dtype=float) - inverse_kinematics(geometry, home)
    return home + np.linalg.solve(J0, dl[..., None])[..., 0] if dl.ndim > 1 else home + np.linalg.solve(J0, dl)


def _clip_step(dq):
    """Scale Newton steps down to the step limits (keeps direction)."""
    st = np.max(np.abs(dq[..., :3]), axis=-1) / MAX_STEP_TRANSLATION
    sr = np.max(np.abs(dq[..., 3:]), axis=-1) / MAX_STEP_ROTATION
    scale = np.maximum(1.0, np.maximum(st, sr))
    return dq / (scale[..., None] if dq.ndim > 1 else scale)


def _precheck(geometry: PlatformGeometry, lengths):
    """Per-sample flags from the measurement alone: (all finite, all in stroke)."""
    finite = np.all(np.isfinite(lengths), axis=-1)
    inside = np.all(
        (lengths >= geometry.stroke.min_length) & (lengths <= geometry.stroke.max_length), axis=-1
    )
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
        q0: Warm start (the previous pose); None starts from the linearised
            guess about the home pose.
        tolerance: Accepted max |l(q) - lengths|, m.
        max_iterations: Newton iteration limit.

    Returns:
        An FkResult; its pose is NaN unless the solve succeeded.
    """
    lengths = np.asarray(lengths, dtype=float)
    if lengths.shape != (6,):
        raise ValueError(f"lengths must have shape (6,), got {lengths.shape}")
    nan_pose = np.full(6, np.nan)
    finite, inside = _precheck(geometry, lengths)
    if not finite:
        return FkResult(nan_pose, FkStatus.NONFINITE, 0, math.nan)
    if not inside:
        return FkResult(nan_pose, FkStatus.STROKE, 0, math.nan)
    if q0 is None or not np.all(np.isfinite(q0)):
        q = linearised_guess(geometry, lengths)
    else:
        q = np.array(q0, dtype=float)
    A, B = geometry.A, geometry.B
    residual = math.inf
    for iteration in range(max_iterations + 1):
        R = rotation_matrix(q[3:])
        RA = A @ R.T
        L = RA + (q[:3] - B)
        l = np.sqrt(np.einsum("ij,ij->i", L, L))
        r = l - lengths
        residual = float(np.max(np.abs(r)))
        if residual <= tolerance:
            status = FkStatus.OK if geometry.in_workspace(q) else FkStatus.OUTSIDE_WORKSPACE
            return FkResult(q, status, iteration, residual)
        if iteration == max_iterations or not math.isfinite(residual):
            break
        n = L / l[:, None]
        J = np.empty((6, 6))
        J[:, :3] = n
        J[:, 3:] = _cross(RA, n) @ angular_velocity_map(q[3:])
        try:
            dq = np.linalg.solve(J, r)
        except np.linalg.LinAlgError:
            break
        q = q - _clip_step(dq)
    return FkResult(nan_pose, FkStatus.NO_CONVERGENCE, iteration, residual)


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
        q0: Starts, shape (n, 6) or (6,); None uses the linearised guess per
            sample (good to ~1 mm over the workspace, so 3-4 iterations).
        tolerance: Accepted max |l(q) - lengths| per sample, m.
        max_iterations: Newton iteration limit.

    Returns:
        Per-sample poses, statuses, iteration counts and residuals.
    """
    lengths = np.asarray(lengths, dtype=float)
    if lengths.ndim != 2 or lengths.shape[1] != 6:
        raise ValueError(f"lengths must have shape (n, 6), got {lengths.shape}")
    n = lengths.shape[0]
    status = np.full(n, FkStatus.NO_CONVERGENCE, dtype=object)
    poses = np.full((n, 6), np.nan)
    iterations = np.zeros(n, dtype=int)
    residual = np.full(n, np.nan)
    finite, inside = _precheck(geometry, lengths)
    status[~finite] = FkStatus.NONFINITE
    status[finite & ~inside] = FkStatus.STROKE
    active = np.flatnonzero(finite & inside)
    if active.size == 0:
        return FkBatchResult(poses, status, iterations, residual)
    target = lengths[active]
    if q0 is None:
        q = linearised_guess(geometry, target)
    else:
        q = np.broadcast_to(np.asarray(q0, dtype=float), (n, 6))[active].copy()
        bad = ~np.all(np.isfinite(q), axis=1)
        if np.any(bad):
            q[bad] = linearised_guess(geometry, target[bad])
    A, B = geometry.A, geometry.B
    for iteration in range(max_iterations + 1):
        R = rotation_matrix(q[:, 3:])
        RA = np.einsum("jk,nik->nji", A, R)
        L = RA + (q[:, None, :3] - B)
        l = np.sqrt(np.einsum("nij,nij->ni", L, L))
        r = l - target
        res = np.max(np.abs(r), axis=1)
        done = res <= tolerance
        if np.any(done) or iteration == max_iterations:
            idx = active[done]
            poses[idx] = q[done]
            residual[idx] = res[done]
            iterations[idx] = iteration
            inws = geometry.in_workspace(q[done])
            status[idx] = np.where(inws, FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE)
            if iteration == max_iterations:
                left = active[~done]
                residual[left] = res[~done]
                iterations[left] = iteration
                break
            keep = ~done
            active, q, target, L, RA, l, r = active[keep], q[keep], target[keep], L[keep], RA[keep], l[keep], r[keep]
            if active.size == 0:
                break
        nrm = L / l[..., None]
        J = np.concatenate([nrm, _cross(RA, nrm) @ angular_velocity_map(q[:, 3:])], axis=-1)
        ok = np.isfinite(J).all(axis=(1, 2)) & (np.abs(np.linalg.det(J)) > 1e-14)
        dq = np.zeros_like(q)
        dq[ok] = np.linalg.solve(J[ok], r[ok][..., None])[..., 0]
        if not np.all(ok):
            # Singular or non-finite: stop iterating those samples.
            left = active[~ok]
            residual[left] = np.max(np.abs(r[~ok]), axis=1)
            iterations[left] = iteration
            keep = ok
            active, q, target, dq = active[keep], q[keep], target[keep], dq[keep]
            if active.size == 0:
                break
        q = q - _clip_step(dq)
    return FkBatchResult(poses, status, iterations, residual)
