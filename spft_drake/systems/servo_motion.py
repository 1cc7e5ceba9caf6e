"""``servo_motion``: the modelled motion of a load on its legs' servos, as one C++ AffineSystem.

The model is ``core.servo_response`` stepped as the plant steps (backward
Euler at the command period), driven by the leg commands the ramps give the
legs (every platform's, in order). Its output is what the dynamic
compensation reads in place of the set-point's history: the reference
frame's motion ``[q; q'; q'']`` (the pose ``[x, y, z, alpha, beta, gamma]``
and its rates: the model's small motion about the pose it was taken at) and
the d'Alembert wrench of the legs' swing (``-M_legs x''``) at that frame's origin, in it, both
``delay`` steps back (the load cells' lag behind the motion). No Python
runs per step.
"""

import numpy as np
from pydrake.systems.primitives import AffineSystem

from spft_drake.core.servo_response import ServoResponse, pose_from_motion

#: Layout of the output: motion [q, q', q''] (18), then the legs' wrench (6).
SERVO_MOTION_SIZE = 24


def servo_motion(response: ServoResponse, pose, period: float, delay_steps: int = 0) -> AffineSystem:
    """The system: input ``u0`` the leg commands (6N readings, m); output ``y0`` (``SERVO_MOTION_SIZE``).

    Args:
        response: The model (``core.servo_response.servo_response``), about ``pose``.
        pose: The reference frame's pose the model was taken about (6,).
        period: The command period, s (the ramps' and the plant's step).
        delay_steps: How many steps back the rates, the acceleration and the legs' wrench are given (>= 0).

    Its default state is at rest at ``pose``, for commands ``response.l_0``.
    """
    d = int(delay_steps)
    if d < 0:
        raise ValueError(f"delay_steps must be >= 0, got {delay_steps!r}")
    A, Bd = response.discrete(period)
    # State [x; x'_n; x'_(n-1); ...; x'_(n-d-1)]: the rate and the step's own acceleration d steps back,
    # (x'_(n-d) - x'_(n-d-1)) / h.
    kept = 6 * (d + 1)
    n = 12 + kept
    A_full = np.zeros((n, n))
    A_full[:12, :12] = A
    A_full[12:, 6 : 6 + kept] = np.eye(kept)  # each kept rate <- the one a step newer
    B_full = np.vstack([Bd, np.zeros((kept, Bd.shape[1]))])
    l_0 = response.l_0

    def rate(j):  # selects x'_(n-j)
        S = np.zeros((6, n))
        S[:, 6 + 6 * j : 12 + 6 * j] = np.eye(6)
        return S

    to_pose = pose_from_motion(pose)
    x = np.hstack([np.eye(6), np.zeros((6, n - 6))])
    acceleration = (rate(d) - rate(d + 1)) / period
    C = np.vstack([to_pose @ x, to_pose @ rate(d), to_pose @ acceleration, -response.M_legs @ acceleration])
    y0 = np.concatenate([np.asarray(pose, dtype=float), np.zeros(18)])
    D = np.zeros((SERVO_MOTION_SIZE, len(l_0)))
    system = AffineSystem(A_full, B_full, -B_full @ l_0, C, D, y0, period)
    system.set_name("servo_motion")
    return system
