"""The offline estimation chain: limb lengths + forces -> pose + wrench.

FK (Newton) -> G f (eq. 9) -> optional gravity compensation (eq. 13), for one
sample (warm-started from the previous one) or for a whole log at once.

The wrench is computed from what FK already evaluated at the converged pose
(leg vectors L_i, their lengths, R) rather than from the pose again: with
S_i = R^T L_i / l_i,

    G f = sum_i f_i [S_i; A_i x S_i],   F_ext = G f - (the gravity model's unloaded G f at q),

and the first sum is a constant matrix applied to f_i S_i. The compensation
is ``GravityModel.wrench``: the same function the loop's gravity compensation
subtracts, paper or extended model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import FkResult, FkStatus, FkTrack, fk_solver

# Samples per pass in estimate_batch (see kinematics._BATCH_CHUNK).
_CHUNK = 2048


def _skew(v) -> np.ndarray:
    """[v]x, so that [v]x u = v x u."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


class _WrenchMap:
    """G f as constant matrices for one platform, then the gravity model's compensation.

    The compensation is ``GravityModel.wrench`` (``gravity.model_wrench``),
    the function the loop's ``GravityCompensationSystem`` subtracts too, for
    the paper's and the extended model alike.
    """

    def __init__(self, geometry: PlatformGeometry, gravity: GravityModel | None):
        A = np.asarray(geometry.A, dtype=float)
        blocks = [np.vstack([np.eye(3), _skew(a)]) for a in A]  # [I; [A_i]x], (6, 3) per leg
        # Leg-major for one sample (f_i S_i flattened as (6, 3)), component-major
        # for a batch (f_i S_i as (3, 6, n) flattened to (18, n)).
        self.single = np.hstack(blocks)
        self.batch = np.stack(blocks, axis=2).reshape(6, 18)
        self.gravity = gravity

    def one(self, track: FkTrack, forces) -> np.ndarray:
        """The wrench at the pose of ``track`` (6,)."""
        R = track.rotation
        fS = ((np.asarray(forces, dtype=float) / track.leg_lengths)[:, None] * track.leg_vectors) @ R
        W = self.single @ fS.ravel()
        if self.gravity is not None:
            W -= self.gravity.wrench(track.pose)
        return W

    def many(self, poses, L, l, R, forces) -> np.ndarray:
        """Wrenches (n, 6) at poses (n, 6), from FkSolver.evaluate's (L, l, R) there and forces (n, 6)."""
        X = L * (forces.T / l)  # f_i n_i in B, (3, 6, n)
        # R^T X per leg, in component-major order: fS[k] = sum_c R[c, k] X[c].
        fS = R[0, :, None, :] * X[0] + R[1, :, None, :] * X[1] + R[2, :, None, :] * X[2]
        W = (self.batch @ fS.reshape(18, -1)).T
        if self.gravity is not None:
            W -= self.gravity.wrench(poses)
        return W


@dataclass(frozen=True)
class ChainBatchResult:
    """Per-sample results of the chain.

    Attributes:
        poses: (n, 6); NaN rows where FK failed.
        wrenches: (n, 6) [F; M] at o1 in P (compensated when a model was
            given); NaN rows where FK failed.
        status: (n,) object array of FkStatus.
    """

    poses: np.ndarray
    wrenches: np.ndarray
    status: np.ndarray

    @property
    def ok(self) -> np.ndarray:
        return np.array([s is FkStatus.OK for s in self.status], dtype=bool)


def estimate_batch(
    geometry: PlatformGeometry, lengths, forces, gravity: GravityModel | None = None
) -> ChainBatchResult:
    """FK + G f (+ compensation) for n samples.

    Args:
        geometry: The platform (the estimator's nominal model).
        lengths: (n, 6) encoder readings, m (less the geometry's
            ``encoder_offsets``, the joint-centre distances).
        forces: (n, 6) axial limb forces, N, tension positive.
        gravity: Gravity model to compensate with; None gives the raw G f.
    """
    lengths = geometry.lengths_from_readings(lengths)
    forces = np.asarray(forces, dtype=float)
    if forces.shape != lengths.shape:
        raise ValueError(f"forces must have the shape of lengths {lengths.shape}, got {forces.shape}")
    solver = fk_solver(geometry)
    fk = solver.solve_batch(lengths)
    wrenches = np.full(lengths.shape, np.nan)
    # The pose is finite exactly where FK found one (OK or OUTSIDE_WORKSPACE).
    solved = np.flatnonzero(~np.isnan(fk.poses[:, 0]))
    wrench_map = _WrenchMap(geometry, gravity)
    # In chunks, like FK: cache-sized temporaries, single-threaded BLAS products.
    for first in range(0, solved.size, _CHUNK):
        rows = solved[first : first + _CHUNK]
        poses = fk.poses[rows]
        L, l, R = solver.evaluate(poses)
        wrenches[rows] = wrench_map.many(poses, L, l, R, forces[rows])
    return ChainBatchResult(fk.poses, wrenches, fk.status)


class OfflineEstimator:
    """The chain for one sample at a time, warm-started from the last pose.

    A failed sample does not update the warm start; the next sample starts
    from the last good pose (or the cold-start guess if there is none). Each
    sample reuses the evaluation FK made at the last good pose and keeps its
    Jacobian while that still converges fast: on a noisy 1 kHz log a sample
    costs two length evaluations, and a fresh Jacobian for one in three.
    """

    def __init__(self, geometry: PlatformGeometry, gravity: GravityModel | None = None):
        self._solver = fk_solver(geometry)
        self._wrench = _WrenchMap(geometry, gravity)
        self._track: FkTrack | None = None
        self._encoder_offsets = np.array(geometry.encoder_offsets) if geometry.has_encoder_offsets else None

    def reset(self) -> None:
        self._track = None

    def estimate(self, lengths, forces) -> tuple[FkResult, np.ndarray]:
        """Returns (FK result, wrench) of one sample of encoder readings and forces; the wrench is NaN
        when FK failed."""
        if self._encoder_offsets is not None:
            lengths = np.asarray(lengths, dtype=float) - self._encoder_offsets
        fk, track = self._solver.solve_tracked(lengths, self._track)
        if track is None:
            return fk, np.full(6, np.nan)
        self._track = track
        return fk, self._wrench.one(track, forces)
