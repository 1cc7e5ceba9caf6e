"""What forward kinematics returns, and the limits it works to (shared by ``kinematics`` and ``fk_solver``).

``spft_drake.core.kinematics`` is the module to import from: it re-exports
everything here. This module exists so that the solver
(``spft_drake.core.fk_solver``) and the kinematics functions that call it
both build on it, without importing each other.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

# Newton stops when max_i |l_i(q) - l_i| <= LENGTH_TOLERANCE. Why that bounds
# the pose error: with q* the exact solution and e = q - q*, the residual is
# r = l(q) - l(q*) = Jbar e, Jbar the mean of J = dl/dq on the segment q*..q, so
#     ||e||_inf <= ||e||_2 <= ||r||_2 / sigma_min(Jbar) <= sqrt(6) ||r||_inf / sigma_min(Jbar).
# Jbar differs from J(q*) by at most (Lipschitz constant of J, a few 1/m) x
# ||e|| / 2 ~ 1e-9, so sigma_min(Jbar) = sigma_min(J(q*)) to 1e-8 relative.
# For the reference platform the smallest singular value of dl/dq (m and rad
# columns as they are) over the workspace box is 0.519, at the corner
# x = y = -50 mm, z = +50 mm, alpha = beta = gamma = -5 deg (20000 uniform
# samples, all 64 corners, local search from the worst; tests/test_chain.py
# recomputes it); the largest is 2.14. So ||e||_inf <= 4.72 x tolerance for
# every OK pose: 1e-9 m and rad would hold up to a tolerance of 2.1e-10 m.
# The default stays at 1e-12 m (pose within 4.7e-12) because callers compare
# at that level (residuals below 1e-12, wrenches of ~1e3 N to 1e-9 N); 1e-10
# would make the warm single-sample chain ~11 % and batch FK ~17 % faster.
# l itself is evaluated to ~1e-16 m, far below either.
LENGTH_TOLERANCE = 1e-12
MAX_ITERATIONS = 25
# Largest Newton step (m, rad): keeps a bad start from jumping to a mirror
# assembly mode of the platform.
MAX_STEP_TRANSLATION = 0.1
MAX_STEP_ROTATION = 0.2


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
        residual: max ``|l(pose) - l_measured|`` (m); NaN when not evaluated.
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


def _clip_step(dq):
    """Scale Newton steps down to the step limits (keeps direction)."""
    st = np.max(np.abs(dq[..., :3]), axis=-1) / MAX_STEP_TRANSLATION
    sr = np.max(np.abs(dq[..., 3:]), axis=-1) / MAX_STEP_ROTATION
    scale = np.maximum(1.0, np.maximum(st, sr))
    return dq / (scale[..., None] if dq.ndim > 1 else scale)
