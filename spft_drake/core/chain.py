"""The offline estimation chain: limb lengths + forces -> pose + wrench.

FK (Newton) -> G f (eq. 9) -> optional gravity compensation (eq. 13), for one
sample (warm-started from the previous one) or for a whole log at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import FkResult, FkStatus, forward_kinematics, forward_kinematics_batch
from spft_drake.core.wrench import leg_wrench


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
        lengths: (n, 6) limb lengths, m.
        forces: (n, 6) axial limb forces, N, tension positive.
        gravity: Gravity model to compensate with; None gives the raw G f.
    """
    lengths = np.asarray(lengths, dtype=float)
    forces = np.asarray(forces, dtype=float)
    fk = forward_kinematics_batch(geometry, lengths)
    wrenches = np.full(lengths.shape, np.nan)
    solved = np.array([s in (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE) for s in fk.status], dtype=bool)
    if np.any(solved):
        W = leg_wrench(geometry, fk.poses[solved], forces[solved])
        if gravity is not None:
            W = gravity.compensate(fk.poses[solved], W)
        wrenches[solved] = W
    return ChainBatchResult(fk.poses, wrenches, fk.status)


class OfflineEstimator:
    """The chain for one sample at a time, warm-started from the last pose.

    A failed sample does not update the warm start; the next sample starts
    from the last good pose (or the linearised guess if there is none).
    """

    def __init__(self, geometry: PlatformGeometry, gravity: GravityModel | None = None):
        self._geometry = geometry
        self._gravity = gravity
        self._last_pose = None

    def reset(self) -> None:
        self._last_pose = None

    def estimate(self, lengths, forces) -> tuple[FkResult, np.ndarray]:
        """Returns (FK result, wrench); the wrench is NaN when FK failed."""
        fk = forward_kinematics(self._geometry, lengths, self._last_pose)
        if fk.status not in (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE):
            return fk, np.full(6, np.nan)
        self._last_pose = fk.pose
        W = leg_wrench(self._geometry, fk.pose, forces)
        if self._gravity is not None:
            W = self._gravity.compensate(fk.pose, W)
        return fk, W
