"""Kinematic calibration: the as-built joint centres and encoder offsets from externally measured poses.

The measurement. At each of n poses an external instrument (a laser tracker,
a coordinate measuring machine) reports the pose of P in B, with its own
noise, and the six encoders are read. The model of reading i at pose k is

    r_ki = || R(q_k) A_i + p_k - B_i || + d_i,

A_i the platform joint centre in P, B_i the base joint centre in B, d_i the
encoder's zero offset (its reading minus the joint-centre distance): 42
parameters, ``PARAMETER_NAMES`` in that order (A1.x .. A6.z, B1.x .. B6.z,
d1 .. d6), all in metres.

What is not a parameter: the frame definitions. B and P are the frames the
instrument reports, fixed by its registration to the base's and the
platform's datums, as the platform file's frames are (docs/method.md, section Frames and pose). Were
they free, they would add 12 numbers that no reading can tell apart from a
rigid motion of all B_i (6) or of all A_i (6): so they are fixed, not fitted,
and the fit names them in ``KinematicFit.fixed``. Given the frames every leg's
seven parameters are observable from poses that rotate the platform, but the
encoder offset d_i and the joint centres' components along the leg trade off
closely (a shift along the leg changes the length almost as an offset does);
``design_poses`` picks poses that keep that apart. A direction of the
parameters the log does not determine (relative singular value below
``rcond``) is fixed at the nominal values and named in
``KinematicFit.unobservable``.

The fit. Weighted nonlinear least squares (Gauss-Newton; the model is
nearly linear in the parameters, so it converges in a few steps). The
residual of pose k has covariance

    Sigma_k = s_r^2 I + J_k diag(s_p^2 I, s_t^2 I) J_k^T,

s_r the reading's noise (the encoder's quantum / sqrt(12) and its noise),
s_p, s_t the instrument's position (m) and orientation (rad, a small rotation
about B's axes) noise per axis, and J_k the readings' derivative with respect
to that position and rotation (rows ``[n_i, R A_i x n_i]``, n_i the leg's unit
vector): the pose's own noise moves all six readings together, so each
pose's residual is whitened by its Cholesky factor. Standard errors are the
square roots of the diagonal of ``(J_w^T J_w)^-1`` for the stated noise; the
reduced chi-square says whether the stated noise fits the residuals (about 1
when it does).

Everything here is numpy; ``spft calibrate-kinematics`` reads a tracker log
and writes a platform file (``spft_drake.kinematics_cli``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import (
    angular_velocity_map,
    forward_kinematics_batch,
    inverse_kinematics,
    length_jacobian,
    rotation_matrix,
)

#: Parameter names, in the order of ``KinematicFit.parameters``.
PARAMETER_NAMES = tuple(
    [f"A{i}.{a}" for i in range(1, 7) for a in "xyz"] + [f"B{i}.{a}" for i in range(1, 7) for a in "xyz"]
) + tuple(f"d{i}" for i in range(1, 7))
N_PARAMETERS = len(PARAMETER_NAMES)
#: What is held fixed by definition, not fitted (see the module docstring).
FRAME_DEFINITIONS = (
    "frame B: the instrument's base frame (its 6 numbers fix where the base joints are reported)",
    "frame P: the instrument's platform frame (its 6 numbers fix where the platform joints are reported)",
)
#: Relative singular value under which a direction of the parameters counts as unobservable.
DEFAULT_RCOND = 1e-7
MAX_ITERATIONS = 20
#: Gauss-Newton stops when the step is smaller than this (m).
STEP_TOLERANCE = 1e-13
#: ``predicted_fk_error`` is this many times the largest predicted RMS error over the workspace. Measured
#: on both shipped platforms (12 seeded machines each, 100 and 300 poses): a machine's realised worst pose
#: is 1.7-1.9 times that RMS on average and at most 2.7 times.
PREDICTION_FACTOR = 3.0
#: Held-out poses (besides the 64 corners) over which ``predicted_fk_error`` takes its largest value.
PREDICTION_POSES = 200


@dataclass(frozen=True)
class MeasurementNoise:
    """Standard deviations of what a calibration log holds.

    Attributes:
        reading: Of an encoder reading, m (quantum / sqrt(12) with the
            reference 0.05 mm encoder and no other noise).
        position: Of the instrument's position of P in B, per axis, m.
        rotation: Of its orientation, per axis (a small rotation about B's
            axes), rad.
    """

    reading: float = 5.0e-5 / math.sqrt(12.0)
    position: float = 1.0e-5
    rotation: float = math.radians(0.001)

    def __post_init__(self):
        for name in ("reading", "position", "rotation"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} noise must be a finite number >= 0, got {value!r}")
        if self.reading == 0.0 and self.position == 0.0 and self.rotation == 0.0:
            raise ValueError("at least one noise figure must be positive (the fit weighs by them)")


@dataclass(frozen=True)
class KinematicFit:
    """The identified geometry, with what the fit knows about it.

    Attributes:
        geometry: The nominal geometry with the identified joint centres and
            encoder offsets (everything else as it was).
        parameters: The 42 identified parameters (``PARAMETER_NAMES``), m.
        nominal: The same parameters of the nominal geometry, m.
        standard_errors: Their standard errors for the stated noise, m
            (NaN for parameters wholly inside an unobservable direction).
        covariance: Their covariance (42 x 42, m^2).
        residuals: Reading residuals at the identified parameters (n, 6), m.
        reduced_chi_square: Whitened residual sum of squares per degree of
            freedom (about 1 when the stated noise is right).
        rank: Directions of the parameters the log determines (42 when all).
        singular_values: Of the whitened Jacobian, largest first.
        condition_number: Largest over smallest kept singular value.
        unobservable: The parameters most involved in each direction that
            was not determined, as text (empty when none).
        fixed: What is held fixed by definition (``FRAME_DEFINITIONS``).
        iterations: Gauss-Newton iterations taken.
        noise: The stated noise the fit weighed by.
        n_poses: Poses in the log.
    """

    geometry: PlatformGeometry
    parameters: np.ndarray
    nominal: np.ndarray
    standard_errors: np.ndarray
    covariance: np.ndarray
    residuals: np.ndarray
    reduced_chi_square: float
    rank: int
    singular_values: np.ndarray
    condition_number: float
    unobservable: tuple[str, ...]
    fixed: tuple[str, ...]
    iterations: int
    noise: MeasurementNoise
    n_poses: int

    def record(self) -> dict:
        """A JSON/YAML-ready summary of the fit (SI units), for the platform file and reports."""
        change = self.parameters - self.nominal
        return {
            "method": "weighted nonlinear least squares (Gauss-Newton) on tracker poses and encoder readings",
            "poses": self.n_poses,
            "noise": {
                "reading_std": self.noise.reading,
                "tracker_position_std": self.noise.position,
                "tracker_rotation_std": self.noise.rotation,
            },
            "reduced_chi_square": float(self.reduced_chi_square),
            "rms_residual": float(np.sqrt(np.mean(self.residuals**2))),
            "max_abs_residual": float(np.max(np.abs(self.residuals))),
            "condition_number": float(self.condition_number),
            "rank": int(self.rank),
            "fixed": list(self.fixed),
            "unobservable": list(self.unobservable),
            "iterations": int(self.iterations),
            "parameters": {
                name: {"value": float(v), "change": float(c), "standard_error": float(s)}
                for name, v, c, s in zip(PARAMETER_NAMES, self.parameters, change, self.standard_errors, strict=True)
            },
            "units": "m",
        }


def parameters_of(geometry: PlatformGeometry) -> np.ndarray:
    """The 42 kinematic parameters of a geometry: A (18), B (18), encoder offsets (6), m."""
    return np.concatenate([np.asarray(geometry.A).ravel(), np.asarray(geometry.B).ravel(), geometry.encoder_offsets])


def with_parameters(geometry: PlatformGeometry, theta) -> PlatformGeometry:
    """``geometry`` with its joint centres and encoder offsets replaced by ``theta`` (``PARAMETER_NAMES``)."""
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (N_PARAMETERS,):
        raise ValueError(f"expected {N_PARAMETERS} parameters, got shape {theta.shape}")
    return dataclasses.replace(
        geometry,
        A=theta[:18].reshape(6, 3).copy(),
        B=theta[18:36].reshape(6, 3).copy(),
        encoder_offsets=theta[36:].copy(),
    )


def draw_as_built(
    nominal: PlatformGeometry, joint_centre_std: float, encoder_offset_std: float, seed: int
) -> PlatformGeometry:
    """A seeded as-built machine: the station's draw (``stations.machine``) of joint-centre and offset errors.

    Joint centres get Gaussian errors of ``joint_centre_std`` per axis (one
    generator seeded ``[seed, 0]``: A then B), encoder offsets of
    ``encoder_offset_std`` (``[seed, 2]``), added to the nominal's.
    """
    A, B, offsets = nominal.A, nominal.B, nominal.encoder_offsets
    if joint_centre_std > 0:
        rng = np.random.default_rng([seed, 0])
        A = A + rng.normal(0.0, joint_centre_std, (6, 3))
        B = B + rng.normal(0.0, joint_centre_std, (6, 3))
    if encoder_offset_std > 0:
        offsets = offsets + np.random.default_rng([seed, 2]).normal(0.0, encoder_offset_std, 6)
    if A is nominal.A and B is nominal.B and offsets is nominal.encoder_offsets:
        return nominal
    return dataclasses.replace(nominal, A=A, B=B, encoder_offsets=offsets)


# --------------------------------------------------------------------------- the model and its derivatives


def predicted_readings(geometry: PlatformGeometry, poses) -> np.ndarray:
    """What the encoders read at these poses: joint-centre distances plus the encoder offsets, (n, 6)."""
    return geometry.readings_from_lengths(inverse_kinematics(geometry, np.atleast_2d(poses)))


def _legs(theta: np.ndarray, poses: np.ndarray):
    """(unit leg vectors n (k, 6, 3), R A (k, 6, 3), R (k, 3, 3), readings (k, 6)) at parameters theta."""
    A, B, d = theta[:18].reshape(6, 3), theta[18:36].reshape(6, 3), theta[36:]
    R = rotation_matrix(poses[:, 3:])
    RA = np.einsum("kab,ib->kia", R, A)
    L = RA + poses[:, None, :3] - B
    lengths = np.linalg.norm(L, axis=2)
    return L / lengths[..., None], RA, R, lengths + d


def parameter_jacobian(theta, poses) -> np.ndarray:
    """d(readings)/d(theta), (k, 6, 42): rows ``[n_i^T R]`` (A_i), ``[-n_i^T]`` (B_i), 1 (d_i)."""
    theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))
    n, _, R, _ = _legs(theta, poses)
    k = poses.shape[0]
    J = np.zeros((k, 6, N_PARAMETERS))
    nR = np.einsum("kia,kab->kib", n, R)
    for i in range(6):
        J[:, i, 3 * i : 3 * i + 3] = nR[:, i]
        J[:, i, 18 + 3 * i : 18 + 3 * i + 3] = -n[:, i]
        J[:, i, 36 + i] = 1.0
    return J


def pose_noise_jacobian(theta, poses) -> np.ndarray:
    """d(readings)/d(position of P, small rotation about B's axes), (k, 6, 6): rows ``[n_i, R A_i x n_i]``."""
    theta, poses = np.asarray(theta, dtype=float), np.atleast_2d(np.asarray(poses, dtype=float))
    n, RA, _, _ = _legs(theta, poses)
    return np.concatenate([n, np.cross(RA, n)], axis=2)


def residual_whiteners(theta, poses, noise: MeasurementNoise) -> np.ndarray:
    """Per pose, the inverse Cholesky factor W_k of the residual's covariance Sigma_k, (k, 6, 6)."""
    Jt = pose_noise_jacobian(theta, poses)
    S = np.array([noise.position**2] * 3 + [noise.rotation**2] * 3)
    cov = np.einsum("kia,a,kja->kij", Jt, S, Jt) + noise.reading**2 * np.eye(6)
    return np.linalg.inv(np.linalg.cholesky(cov))


def whitened_jacobian(geometry: PlatformGeometry, poses, noise: MeasurementNoise) -> np.ndarray:
    """The whitened parameter Jacobian (6 n, 42) of a set of poses at a geometry: what ``design_poses`` conditions."""
    theta = parameters_of(geometry)
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    W = residual_whiteners(theta, poses, noise)
    return np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, poses)).reshape(-1, N_PARAMETERS)


def condition_number(geometry: PlatformGeometry, poses, noise: MeasurementNoise | None = None) -> float:
    """Condition number of the whitened Jacobian of these poses (how well they determine the 42 parameters)."""
    s = np.linalg.svd(whitened_jacobian(geometry, poses, noise or MeasurementNoise()), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


# --------------------------------------------------------------------------- the fit


def identify_kinematics(
    nominal: PlatformGeometry,
    poses,
    readings,
    noise: MeasurementNoise | None = None,
    *,
    rcond: float = DEFAULT_RCOND,
) -> KinematicFit:
    """Identify the joint centres and encoder offsets from measured poses and encoder readings.

    Args:
        nominal: The geometry the fit starts from (the drawing); the result
            keeps everything else of it (workspace, strokes, masses).
        poses: The instrument's poses of P in B, (n, 6), m and rad.
        readings: The encoder readings at each, (n, 6), m.
        noise: What the readings and poses are believed accurate to (the
            weights and the standard errors).
        rcond: Relative singular value under which a direction is not
            determined by the log: it stays at the nominal values and is named.

    Raises:
        ValueError: shapes that do not match, fewer than 7 poses (7 readings
            per leg for 7 parameters), non-finite numbers.
    """
    noise = noise or MeasurementNoise()
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    readings = np.atleast_2d(np.asarray(readings, dtype=float))
    if poses.ndim != 2 or poses.shape[1] != 6 or readings.shape != poses.shape:
        raise ValueError(f"poses and readings must both be (n, 6), got {poses.shape} and {readings.shape}")
    if poses.shape[0] < 7:
        raise ValueError(f"at least 7 poses are needed (7 parameters per leg), got {poses.shape[0]}")
    if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(readings))):
        raise ValueError("poses and readings must be finite")
    theta0 = parameters_of(nominal)
    theta = theta0.copy()
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007 (reported)
        Jw, rw, _ = _whitened(theta, poses, readings, noise)
        U, s, Vt = np.linalg.svd(Jw, full_matrices=False)
        keep = s > rcond * s[0]
        step = Vt[keep].T @ ((U[:, keep].T @ -rw) / s[keep])
        theta = theta + step
        if float(np.max(np.abs(step))) < STEP_TOLERANCE:
            break
    Jw, rw, _ = _whitened(theta, poses, readings, noise)
    U, s, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = s > rcond * s[0]
    rank = int(np.count_nonzero(keep))
    covariance = (Vt[keep].T / s[keep] ** 2) @ Vt[keep]
    se = np.sqrt(np.diag(covariance))
    unobservable = tuple(_describe(v) for v in Vt[~keep])
    if unobservable:
        # A parameter whose every bit lies in a fixed direction has no standard error to report.
        involvement = np.sum(Vt[~keep] ** 2, axis=0)
        se = np.where(involvement > 1.0 - 1e-9, math.nan, se)
    residuals = readings - _legs(theta, poses)[3]
    dof = max(readings.size - rank, 1)
    return KinematicFit(
        geometry=with_parameters(nominal, theta),
        parameters=theta,
        nominal=theta0,
        standard_errors=se,
        covariance=covariance,
        residuals=residuals,
        reduced_chi_square=float(rw @ rw) / dof,
        rank=rank,
        singular_values=s,
        condition_number=float(s[0] / s[keep][-1]),
        unobservable=unobservable,
        fixed=FRAME_DEFINITIONS,
        iterations=iterations,
        noise=noise,
        n_poses=int(poses.shape[0]),
    )


def _whitened(theta, poses, readings, noise):
    """(whitened Jacobian of the residual (6n, 42), whitened residual (6n,), whiteners)."""
    W = residual_whiteners(theta, poses, noise)
    r = readings - _legs(theta, poses)[3]
    J = -parameter_jacobian(theta, poses)
    Jw = np.einsum("kij,kjp->kip", W, J).reshape(-1, N_PARAMETERS)
    rw = np.einsum("kij,kj->ki", W, r).ravel()
    return Jw, rw, W


def _describe(direction: np.ndarray) -> str:
    """A direction of the parameters as its largest components, e.g. ``0.71 d1 - 0.70 B1.x``."""
    order = np.argsort(-np.abs(direction))[:4]
    terms = [f"{direction[j]:+.2f} {PARAMETER_NAMES[j]}" for j in order if abs(direction[j]) >= 0.05]
    return " ".join(terms)


# --------------------------------------------------------------------------- choosing the poses


@dataclass(frozen=True)
class PoseDesign:
    """Measurement poses chosen for a well-conditioned fit.

    Attributes:
        poses: The poses, (n, 6), in the order they were picked (most
            informative first; a run visits them in a short tour order).
        condition_number: Of the whitened Jacobian at the nominal geometry.
        random_condition_number: Median over ``random_trials`` sets of as
            many uniform random poses in the same box (the comparison).
        candidates: How many feasible candidates the design chose from.
        predicted_translation: ``predicted_fk_error`` of these poses, m.
        predicted_rotation: ``predicted_fk_error`` of these poses, rad.
    """

    poses: np.ndarray
    condition_number: float
    random_condition_number: float
    candidates: int
    predicted_translation: float = math.nan
    predicted_rotation: float = math.nan


class _FkPrediction:
    """The FK error a parameter covariance predicts over the workspace (see ``predicted_fk_error``)."""

    def __init__(self, geometry: PlatformGeometry, evaluation=None):
        E = evaluation_poses(geometry, PREDICTION_POSES, 17) if evaluation is None else np.atleast_2d(evaluation)
        # FK with parameters off by dtheta, from exact readings: J_q dq + J_p dtheta = 0.
        P = -np.linalg.solve(length_jacobian(geometry, E), parameter_jacobian(parameters_of(geometry), E))
        self._translation = P[:, :3]
        self._rotation = angular_velocity_map(E[:, 3:]) @ P[:, 3:]  # angle rates -> rotation vector in B

    def __call__(self, covariance: np.ndarray) -> tuple[float, float]:
        t = np.einsum("eip,pq,eiq->e", self._translation, covariance, self._translation)
        r = np.einsum("eip,pq,eiq->e", self._rotation, covariance, self._rotation)
        return PREDICTION_FACTOR * math.sqrt(float(np.max(t))), PREDICTION_FACTOR * math.sqrt(float(np.max(r)))


def predicted_fk_error(
    geometry: PlatformGeometry, poses, noise: MeasurementNoise | None = None, *, evaluation=None
) -> tuple[float, float]:
    """The FK error over the workspace a fit from these poses should leave, before any is measured.

    ``PREDICTION_FACTOR`` times the largest, over the workspace (its corners
    and ``PREDICTION_POSES`` uniform poses, or ``evaluation``), of the RMS
    translation and rotation error that the fit's parameter covariance (at
    the nominal geometry, for the stated noise) gives FK: what a machine's
    worst pose should stay under.

    Returns:
        (translation, m; rotation, rad).
    """
    Jw = whitened_jacobian(geometry, poses, noise or MeasurementNoise())
    _, s, Vt = np.linalg.svd(Jw, full_matrices=False)
    keep = s > DEFAULT_RCOND * s[0]
    return _FkPrediction(geometry, evaluation)((Vt[keep].T / s[keep] ** 2) @ Vt[keep])


def design_poses(
    geometry: PlatformGeometry,
    n: int,
    *,
    noise: MeasurementNoise | None = None,
    fraction: float = 1.0,
    candidates: int = 3000,
    seed: int = 0,
    random_trials: int = 5,
    target: tuple[float, float] | None = None,
    max_poses: int = 2000,
) -> PoseDesign:
    """Pick ``n`` poses (or more, for a ``target``) in the workspace that make the kinematic fit well conditioned.

    Greedy D-optimal design: from feasible candidates (the box's corners and
    edge midpoints, and uniform random poses, all within ``fraction`` of the
    workspace and inside the strokes), add each time the pose that most
    increases the log-determinant of the information ``J_w^T J_w`` (a
    rank-6 update per pose). The fit's weak directions (an encoder offset
    against its leg's joint centres along the leg) need the legs to turn
    far, so the design takes large rotations and translations together.

    With ``target`` = (translation m, rotation rad), ``n`` is the least: the
    design goes on adding poses, up to ``max_poses``, until
    ``predicted_fk_error`` is within the target (how many poses a machine
    needs, before it is measured).

    Raises:
        ValueError: n < 7, or fewer than n feasible candidates.
    """
    if n < 7:
        raise ValueError(f"at least 7 poses are needed, got {n}")
    noise = noise or MeasurementNoise()
    rng = np.random.default_rng([seed, 7])
    cand = _candidates(geometry, fraction, candidates, rng)
    if cand.shape[0] < n:
        raise ValueError(f"only {cand.shape[0]} feasible candidate poses for {n}")
    theta = parameters_of(geometry)
    W = residual_whiteners(theta, cand, noise)
    Jw = np.einsum("kij,kjp->kip", W, parameter_jacobian(theta, cand))  # (c, 6, 42)
    scale = float(np.mean(np.sum(Jw**2, axis=(1, 2)))) / N_PARAMETERS
    info = 1e-6 * scale * np.eye(N_PARAMETERS)  # a weak prior, so the first picks are defined
    chosen = []
    available = np.ones(cand.shape[0], dtype=bool)
    predict = _FkPrediction(geometry)
    predicted = (math.nan, math.nan)
    limit = n if target is None else max(n, min(int(max_poses), cand.shape[0]))
    while len(chosen) < limit:
        # log det(I + J_c M^-1 J_c^T) for every candidate at once (M = L L^T: X = J_c L^-T).
        X = np.linalg.solve(np.linalg.cholesky(info), Jw.reshape(-1, N_PARAMETERS).T).T.reshape(Jw.shape)
        gain = np.linalg.slogdet(np.eye(6) + X @ X.transpose(0, 2, 1))[1]
        gain[~available] = -np.inf
        j = int(np.argmax(gain))
        chosen.append(j)
        available[j] = False
        info = info + Jw[j].T @ Jw[j]
        if target is not None and len(chosen) >= n:
            predicted = predict(np.linalg.inv(info))
            if predicted[0] <= target[0] and predicted[1] <= target[1]:
                break
    poses = cand[chosen]
    n = len(chosen)
    if target is None:
        predicted = predict(np.linalg.inv(info))
    randoms = []
    for trial in range(random_trials):
        r = np.random.default_rng([seed, 8, trial])
        randoms.append(condition_number(geometry, _feasible_random(geometry, n, fraction, r), noise))
    return PoseDesign(
        poses=poses,
        condition_number=condition_number(geometry, poses, noise),
        random_condition_number=float(np.median(randoms)),
        candidates=int(cand.shape[0]),
        predicted_translation=predicted[0],
        predicted_rotation=predicted[1],
    )


def _feasible(geometry: PlatformGeometry, poses: np.ndarray) -> np.ndarray:
    lengths = inverse_kinematics(geometry, poses)
    lo, hi = geometry.stroke.min_length, geometry.stroke.max_length
    return geometry.in_workspace(poses) & np.all((lengths > lo) & (lengths < hi), axis=1)


def _feasible_random(geometry: PlatformGeometry, n: int, fraction: float, rng) -> np.ndarray:
    out = np.zeros((0, 6))
    while out.shape[0] < n:
        q = geometry.sample_workspace(4 * n, rng, fraction=fraction)
        out = np.vstack([out, q[_feasible(geometry, q)]])
    return out[:n]


def _candidates(geometry: PlatformGeometry, fraction: float, count: int, rng) -> np.ndarray:
    half = fraction * geometry.workspace.half_widths
    levels = np.array(np.meshgrid(*[[-1.0, 0.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T
    # Corners (every coordinate at a bound) and the points with one coordinate at the centre.
    grid = levels[np.sum(levels == 0.0, axis=1) <= 1]
    cand = np.vstack([geometry.home_pose + grid * half, geometry.sample_workspace(count, rng, fraction=fraction)])
    return cand[_feasible(geometry, cand)]


# --------------------------------------------------------------------------- evaluation and simulation


def perturb_poses(poses, noise: MeasurementNoise, rng: np.random.Generator) -> np.ndarray:
    """What an instrument with this noise reports for the true poses: position plus Gaussian noise, the
    rotation turned by a small Gaussian rotation about B's axes (the model the fit weighs by)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    out = poses.copy()
    out[:, :3] += rng.normal(0.0, noise.position, (poses.shape[0], 3))
    turn = Rotation.from_rotvec(rng.normal(0.0, noise.rotation, (poses.shape[0], 3)))
    # R = Rz(alpha) Ry(beta) Rx(gamma) is scipy's intrinsic "ZYX" sequence.
    out[:, 3:] = (turn * Rotation.from_euler("ZYX", poses[:, 3:])).as_euler("ZYX")
    return out


def pose_error_norms(estimated, true) -> tuple[np.ndarray, np.ndarray]:
    """(``|p_est - p|`` (n,), m; angle of R_est R^T (n,), rad) of pose pairs; NaN where an estimate is not finite."""
    estimated, true = np.atleast_2d(estimated), np.atleast_2d(true)
    translation = np.linalg.norm(estimated[:, :3] - true[:, :3], axis=1)
    bad = ~np.all(np.isfinite(estimated), axis=1)
    est = Rotation.from_euler("ZYX", np.nan_to_num(estimated[:, 3:]))
    rotation = (est * Rotation.from_euler("ZYX", true[:, 3:]).inv()).magnitude()
    translation[bad] = math.nan
    rotation[bad] = math.nan
    return translation, rotation


def quantise(readings, resolution: float) -> np.ndarray:
    """Readings on the encoders' grid (resolution 0: unchanged)."""
    readings = np.asarray(readings, dtype=float)
    return resolution * np.round(readings / resolution) if resolution > 0 else readings


def fk_model_error(truth: PlatformGeometry, model: PlatformGeometry, poses) -> tuple[np.ndarray, np.ndarray]:
    """How far FK with ``model`` puts the platform from where it is, from exact readings of ``truth``.

    The encoders read the true machine exactly (no quantum, no noise): this
    is the model's own error, what a kinematic calibration can remove.

    Returns:
        (translation error ``|p_fk - p|`` (n,), m; rotation error angle of
        R_fk R^T (n,), rad). NaN where FK found no pose.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    readings = predicted_readings(truth, poses)
    fk = forward_kinematics_batch(model, model.lengths_from_readings(readings), poses)
    return pose_error_norms(fk.poses, poses)


def evaluation_poses(geometry: PlatformGeometry, n: int, seed: int) -> np.ndarray:
    """Held-out poses over the whole workspace: its 64 corners (where the error peaks) and n uniform ones."""
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T
    rng = np.random.default_rng([seed, 9])
    box = geometry.home_pose + corners * geometry.workspace.half_widths
    poses = np.vstack([box, geometry.sample_workspace(n, rng)])
    return poses[_feasible(geometry, poses)]


def synthetic_log(
    truth: PlatformGeometry, poses, noise: MeasurementNoise, resolution: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """(instrument poses, encoder readings) of a machine measured at these poses, without a simulator.

    The readings are the true machine's, quantised to ``resolution`` (the
    quantum is the reading noise then); the poses carry the instrument's noise.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    return perturb_poses(poses, noise, rng), quantise(predicted_readings(truth, poses), resolution)
