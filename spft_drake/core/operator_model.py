"""A simulated operator who aligns the component by hand (simulation only).

The operator wants the platform (and the component fixed to it) at a target
pose. Seeing the remaining error, they first push the component towards the
target position (a force through o1, with both hands, so it carries no moment
about o1), then twist it about the remaining rotation axis (a pure torque),
then let go. The push grows with the error, is at least ``min_force`` /
``min_torque`` (a person pushes firmly enough to make the machine move) and at
most ``max_force`` / ``max_torque``. Reaction delay and tremor live in the
LeafSystem that calls this; this function is the decision for one instant.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from spft_drake.core.kinematics import rotation_matrix


@dataclass
class OperatorConfig:
    """How the simulated operator pushes.

    Attributes:
        max_force: Largest push, N.
        max_torque: Largest twist, N·m.
        min_force: Push while any position error remains, N.
        min_torque: Twist while any orientation error remains, N·m.
        force_per_metre: Push per metre of position error, N/m.
        torque_per_radian: Twist per radian of orientation error, N·m/rad.
        position_tolerance: Let go of the push below this error, m.
        orientation_tolerance: Let go of the twist below this error, rad.
        reaction_delay: The operator acts on what they saw this long ago, s.
        tremor_force: RMS tremor added to a push, N.
        tremor_torque: RMS tremor added to a twist, N·m.
        tremor_time_constant: Correlation time of the tremor, s.
    """

    max_force: float = 150.0
    max_torque: float = 40.0
    min_force: float = 64.0
    min_torque: float = 27.0
    force_per_metre: float = 4000.0
    torque_per_radian: float = 600.0
    position_tolerance: float = 0.05e-3
    orientation_tolerance: float = math.radians(0.005)
    reaction_delay: float = 0.15
    tremor_force: float = 1.0
    tremor_torque: float = 0.3
    tremor_time_constant: float = 0.05


def pose_error(q, q_target) -> tuple[np.ndarray, np.ndarray]:
    """Remaining error from q to the target: (position error in B, m; rotation vector in B, rad)."""
    q, q_target = np.asarray(q, dtype=float), np.asarray(q_target, dtype=float)
    R, R_target = rotation_matrix(q[3:]), rotation_matrix(q_target[3:])
    # R_target = R_err R, with R_err expressed in B.
    return q_target[:3] - q[:3], _rotation_vector(R_target @ R.T)


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, rad) of a rotation matrix.

    Closed form below 120 degrees, where sin(angle) * axis (the skew part of R)
    is accurate: a tenth of the cost of scipy's Rotation, which an operator
    sampled at 1 kHz notices. scipy beyond, where the skew part loses the axis.
    """
    sx = 0.5 * (R[2, 1] - R[1, 2])
    sy = 0.5 * (R[0, 2] - R[2, 0])
    sz = 0.5 * (R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    if c < -0.5:
        return Rotation.from_matrix(R).as_rotvec()
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    # angle / sin(angle) -> 1 as the angle -> 0 (and 0 / 0 is no rotation).
    k = math.atan2(s, c) / s if s > 0.0 else 1.0
    return np.array([k * sx, k * sy, k * sz])


def operator_wrench(q, q_target, config: OperatorConfig) -> tuple[np.ndarray, bool]:
    """The wrench [F; M] at o1, in B, that the operator applies now.

    Args:
        q: Pose the operator sees (m, rad).
        q_target: Where they want it.
        config: How they push.

    Returns:
        (wrench, aligned): aligned is True once both errors are within the
        tolerances, and the wrench is then zero (they let go).
    """
    dp, dr = pose_error(q, q_target)
    ep, er = float(np.linalg.norm(dp)), float(np.linalg.norm(dr))
    wrench = np.zeros(6)
    if ep > config.position_tolerance:
        f = min(max(config.force_per_metre * ep, config.min_force), config.max_force)
        wrench[:3] = dp / ep * f
        return wrench, False
    if er > config.orientation_tolerance:
        m = min(max(config.torque_per_radian * er, config.min_torque), config.max_torque)
        wrench[3:] = dr / er * m
        return wrench, False
    return wrench, True
