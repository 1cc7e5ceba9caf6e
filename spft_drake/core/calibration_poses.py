"""Poses and moves of the gravity calibration run (the paper's eq. 15, n = 18).

Which poses, and why. The identification (``spft_drake.core.gravity``) sees
the barycenter only through how the gravity direction in P,
``S_G = R^T [0, 0, -1] = [sin(beta), -cos(beta) sin(gamma), -cos(beta) cos(gamma)]``,
changes between poses. ``M = w C x S_G`` gives ``m_x``, ``m_y`` (``m = w C``)
through ``S_Gz`` (about -1 at every pose: well determined), but ``m_z`` only
through the tilt components ``S_Gx``, ``S_Gy``: the information on ``C_z``
is about ``w^2 sum_j (beta_j^2 + gamma_j^2) / sigma_M^2``. Yaw (alpha) and
translation do not change ``S_G`` at all. So the design

- tilts every pose as far as the workspace allows: the tilt ``(beta, gamma)``
  of pose k lies on the boundary of the (beta, gamma) box, scaled by
  ``tilt_fraction``, in direction ``phi_k = pi/4 + 2 pi k / n`` (the first pose
  at a corner, the others evenly around: ``sum_k (beta, gamma)_k`` is zero or
  nearly, so ``m_z`` does not trade off against ``m_x``, ``m_y``). Over the box
  boundary the mean squared tilt is ``4/pi`` of the half-width squared, against
  ``2/3`` for uniform random poses in the box: about 1.4x smaller standard
  error of ``C_z`` (``predicted_standard_errors`` computes it; the tests
  compare with random designs);
- spreads translation and yaw over the workspace, so that the calibration
  averages over pose-dependent errors the paper's model leaves (the legs'
  weight, docs/drake.md, section The plant), as harmonics 2 and 3 of the same angle:
  ``x, y = a_t (cos 2 psi_k, sin 2 psi_k)``, ``z = a_t cos 3 psi_k``,
  ``alpha = a_r sin 3 psi_k`` with ``psi_k = 2 pi k / n``. Being other
  harmonics than the tilt's, they are uncorrelated with the tilt direction
  over the tour, and consecutive poses stay close (the tour is one smooth
  loop, so moves are short).

Every pose is inside the workspace box; the reference platform's whole box
is inside the limb strokes (``calibration_poses`` checks both).

Moves. ``move_duration`` and ``move_setpoint`` give a minimum-jerk (quintic)
path in pose space, ``q(t) = q0 + (q1 - q0) s(t / T)`` with
``s(u) = 10 u^3 - 15 u^4 + 6 u^5``: zero velocity and acceleration at both
ends, peak rate ``15/8 |q1 - q0| / T`` at mid-move. ``T`` is the shortest
duration that keeps the speed of o1 below ``max_speed`` and the platform's
angular speed below ``max_angular_speed`` (the true angular velocity, not the
Euler-angle rates: ``|omega| <= sqrt(1 + |sin beta|) |angle rates|`` for
``R = Rz Ry Rx``). Peak acceleration is ``10 / sqrt(3) |q1 - q0| / T^2``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityModel, design_matrix, gravity_direction
from spft_drake.core.kinematics import inverse_kinematics

#: Default number of calibration poses (the paper's n = 18).
DEFAULT_POSE_COUNT = 18
#: Peak of ds/du of the minimum-jerk profile, at u = 1/2.
MIN_JERK_PEAK_RATE = 15.0 / 8.0
#: Peak of ``|d2s/du2|`` of the minimum-jerk profile, at u = 1/2 -+ sqrt(3)/6.
MIN_JERK_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)


def calibration_poses(
    geometry: PlatformGeometry,
    n: int = DEFAULT_POSE_COUNT,
    *,
    tilt_fraction: float = 0.95,
    translation_fraction: float = 0.4,
    yaw_fraction: float = 0.5,
) -> np.ndarray:
    """The calibration poses: tilted to the workspace's edge, spread in translation and yaw.

    See the module docstring for the design and why it determines ``C_z``.

    Args:
        geometry: The platform (its home pose and workspace box).
        n: Number of poses, at least 3.
        tilt_fraction: How far towards the edge of the (beta, gamma) box
            each tilt goes, in (0, 1]; below 1 leaves room for tracking error.
        translation_fraction: Amplitude of x, y, z as a fraction of the
            translation half-widths, in [0, 1].
        yaw_fraction: Amplitude of alpha as a fraction of its half-width, in [0, 1].

    Returns:
        Absolute poses [x, y, z, alpha, beta, gamma], shape (n, 6), m and rad.

    Raises:
        ValueError: bad arguments, or a pose outside the workspace or strokes
            (possible only for a platform whose strokes do not cover its box).
    """
    if int(n) != n or n < 3:
        raise ValueError(f"need at least 3 calibration poses, got {n!r}")
    if not 0 < tilt_fraction <= 1:
        raise ValueError(f"tilt_fraction must be in (0, 1], got {tilt_fraction!r}")
    for name, value in (("translation_fraction", translation_fraction), ("yaw_fraction", yaw_fraction)):
        if not 0 <= value <= 1:
            raise ValueError(f"{name} must be in [0, 1], got {value!r}")
    n = int(n)
    half_t = geometry.workspace.translation
    half_yaw, half_beta, half_gamma = geometry.workspace.rotation
    if not (half_beta > 0 and half_gamma > 0):
        raise ValueError("the workspace allows no tilt: the barycenter cannot be identified")
    k = np.arange(n)
    phi = math.pi / 4 + 2 * math.pi * k / n
    u, v = np.cos(phi), np.sin(phi)
    # Scale the direction (u, v) onto the boundary of the (beta, gamma) box.
    reach = tilt_fraction / np.maximum(np.abs(u) / half_beta, np.abs(v) / half_gamma)
    psi = 2 * math.pi * k / n
    offset = np.column_stack(
        [
            translation_fraction * half_t[0] * np.cos(2 * psi),
            translation_fraction * half_t[1] * np.sin(2 * psi),
            translation_fraction * half_t[2] * np.cos(3 * psi),
            yaw_fraction * half_yaw * np.sin(3 * psi),
            reach * u,
            reach * v,
        ]
    )
    poses = geometry.home_pose + offset
    check_poses(geometry, poses)
    return poses


def check_poses(geometry: PlatformGeometry, poses) -> None:
    """Raise ValueError unless every pose (n, 6) is finite, in the workspace box and within the strokes."""
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 6:
        raise ValueError(f"poses must have shape (n, 6), got {poses.shape}")
    if not np.all(np.isfinite(poses)):
        raise ValueError("poses must be finite")
    outside = np.flatnonzero(~geometry.in_workspace(poses))
    if outside.size:
        raise ValueError(f"pose {int(outside[0])} {poses[outside[0]].tolist()} is outside the workspace box")
    lengths = inverse_kinematics(geometry, poses)
    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    bad = np.flatnonzero(np.any((lengths < lo) | (lengths > hi), axis=1))
    if bad.size:
        raise ValueError(f"pose {int(bad[0])} needs limb lengths outside the stroke [{lo}, {hi}] m")


# --------------------------------------------------------------------------- design quality


@dataclass(frozen=True)
class PredictedErrors:
    """How well a pose design determines the gravity model, for a given wrench noise.

    Attributes:
        weight_std: Standard error of w, N.
        barycenter_std: Standard errors of C, m, shape (3,).
        covariance: Covariance of x = [w, w C_x, w C_y, w C_z], shape (4, 4).
    """

    weight_std: float
    barycenter_std: np.ndarray
    covariance: np.ndarray


def predicted_standard_errors(poses, model: GravityModel, wrench_covariance) -> PredictedErrors:
    """Standard errors of ``identify_gravity`` on these poses, before any data is taken.

    ``identify_gravity`` is a least-squares fit of x = [w, m] weighted per
    wrench component (by the residual scatter of that component over the
    poses). With the same weights, 1 / the RMS over poses of each
    component's standard deviation, the estimator's covariance is the
    sandwich ``(A^T W A)^-1 A^T W Sigma W A (A^T W A)^-1``, exact for
    correlated noise (the load cells' common mode correlates F_z with the
    others) and pose-dependent noise (G changes with the pose); C = m / w
    then by the delta method, as the core does.

    Args:
        poses: The design, (n, 6).
        model: Where to linearise C = m / w: the expected weight and barycenter.
        wrench_covariance: Noise of each pose's (averaged) wrench G f:
            (6, 6) or (n, 6, 6) covariance, or (6,) or (n, 6) standard
            deviations of independent components; N and N·m.

    Returns:
        The predicted standard errors.
    """
    poses = np.asarray(poses, dtype=float)
    n = poses.shape[0]
    cov = np.asarray(wrench_covariance, dtype=float)
    if cov.shape in ((6,), (n, 6)):
        cov = np.einsum("...i,ij->...ij", np.broadcast_to(cov, (n, 6)) ** 2, np.eye(6))
    cov = np.broadcast_to(cov, (n, 6, 6))
    A = design_matrix(gravity_direction(poses))  # (n, 6, 4)
    sigma = np.sqrt(np.mean(np.diagonal(cov, axis1=1, axis2=2), axis=0))
    weights = 1.0 / sigma**2
    AtW = np.swapaxes(A, 1, 2) * weights  # (n, 4, 6)
    bread = np.linalg.inv(np.einsum("nij,njk->ik", AtW, A))
    meat = np.einsum("nij,njk,nlk->il", AtW, cov, AtW)
    cov_x = bread @ meat @ bread
    w, m = model.weight, model.weight * np.asarray(model.barycenter, dtype=float)
    Jc = np.hstack([-(m / w**2)[:, None], np.eye(3) / w])
    cov_C = Jc @ cov_x @ Jc.T
    return PredictedErrors(
        weight_std=float(math.sqrt(cov_x[0, 0])), barycenter_std=np.sqrt(np.diag(cov_C)), covariance=cov_x
    )


# --------------------------------------------------------------------------- moves


def minimum_jerk(u):
    """s(u) = 10 u^3 - 15 u^4 + 6 u^5 and ds/du for u clipped to [0, 1] (scalar or array)."""
    u = np.clip(u, 0.0, 1.0)
    u2 = u * u
    return u2 * u * (10.0 + u * (-15.0 + 6.0 * u)), 30.0 * u2 * (1.0 + u * (u - 2.0))


def move_duration(q0, q1, max_speed: float, max_angular_speed: float, *, min_duration: float = 0.0) -> float:
    """Shortest minimum-jerk move from q0 to q1 within the speed bounds, s.

    Args:
        q0, q1: Start and end poses (6,), m and rad.
        max_speed: Bound on the speed of o1, m/s (> 0).
        max_angular_speed: Bound on the platform's angular speed, rad/s (> 0).
        min_duration: Floor on the duration (0: a null move takes no time).
    """
    if not (max_speed > 0 and max_angular_speed > 0):
        raise ValueError(f"speed bounds must be positive, got {max_speed!r} and {max_angular_speed!r}")
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    d = q1 - q0
    # Linear interpolation keeps beta between its end values, so this bounds
    # sqrt(1 + |sin beta|), the largest singular value of the Euler-rate map.
    beta = max(abs(q0[4]), abs(q1[4]))
    gain = math.sqrt(1.0 + math.sin(min(beta, math.pi / 2)))
    t_translation = MIN_JERK_PEAK_RATE * float(np.linalg.norm(d[:3])) / max_speed
    t_rotation = MIN_JERK_PEAK_RATE * gain * float(np.linalg.norm(d[3:])) / max_angular_speed
    return max(t_translation, t_rotation, float(min_duration))


def move_setpoint(q0, q1, duration: float, t):
    """Pose and pose rate of the minimum-jerk move at time t after its start.

    Args:
        q0, q1: Start and end poses (6,).
        duration: Move duration, s (0: the end pose at every t >= 0).
        t: Time since the start, s: scalar or (m,); clipped to [0, duration].

    Returns:
        (q, q_dot): shape (6,) or (m, 6).
    """
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    t = np.asarray(t, dtype=float)
    if duration <= 0:
        q = np.broadcast_to(q1, t.shape + (6,)).copy()
        return q, np.zeros_like(q)
    s, ds = minimum_jerk(t / duration)
    d = q1 - q0
    # q0 + (q1 - q0) need not round to q1: end exactly there.
    q = np.where((s >= 1.0)[..., None], q1, q0 + s[..., None] * d)
    return q, (ds / duration)[..., None] * d


def tour_duration(poses, start, final, max_speed: float, max_angular_speed: float, *, min_duration: float = 0.0):
    """Total time of the moves start -> poses[0] -> ... -> poses[-1] -> final, s (no settling)."""
    path = np.vstack([np.asarray(start, dtype=float), np.asarray(poses, dtype=float), np.asarray(final, dtype=float)])
    return sum(
        move_duration(a, b, max_speed, max_angular_speed, min_duration=min_duration)
        for a, b in zip(path[:-1], path[1:], strict=True)
    )


def tour_order(geometry, poses, start) -> np.ndarray:
    """A short visiting order (greedy nearest neighbour from ``start``), distances scaled by the workspace."""
    scale = geometry.workspace.half_widths
    X = (np.asarray(poses, dtype=float) - geometry.home_pose) / scale
    here = (np.asarray(start, dtype=float) - geometry.home_pose) / scale
    left = list(range(X.shape[0]))
    order = []
    while left:
        d = np.linalg.norm(X[left] - here, axis=1)
        k = left.pop(int(np.argmin(d)))
        order.append(k)
        here = X[k]
    return np.array(order, dtype=int)
