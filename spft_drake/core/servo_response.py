"""How a load on its legs' servos follows their commands: the motion whose inertia the load cells carry.

The legs' position servos (the multibody data's ``kp``, ``kd``: a PD on each
leg's length with zero desired rate) hold the moving system on springs. For
small motions ``x = [dp; dtheta]`` of a reference frame (o1 of a platform's P,
displacement and small rotation both in that P) and leg commands ``l_c``,

    M x'' + C x' + K x = B (l_c - l_0),

with ``K = G diag(kp) G^T``, ``C = G diag(kd) G^T`` and ``B = G diag(kp)``
(``core.platform_modes``), summed over every platform that carries the load:
each platform's ``G`` moved to the reference frame by the rigid link between
them. ``M`` is the moving system's spatial inertia with the legs' masses.

Well below the lowest natural frequency the load follows the commands (a
set-point taken some milliseconds back is its motion, which is what
``systems.dynamic_compensation`` assumes). A long component on two platforms
rings on the legs at ~30 Hz, so at 14 Hz its inertial wrench is a third more
than the set-point's and lags it (``core.platform_modes.PlatformModes.response``
shows the same peak for a wrench). ``ServoResponse.discrete`` steps this model
as the plant does (backward Euler: SAP's implicit step of a spring and damper),
driven by the commands the legs actually get, so that the compensation can
take the modelled motion instead of the set-point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import inverse_kinematics, pose_rate_to_twist
from spft_drake.core.platform_modes import platform_modes, skew, spatial_inertia
from spft_drake.core.wrench import screw_matrix


@dataclass(frozen=True)
class ServoResponse:
    """The load on its servos about one configuration (see the module docstring), in the reference frame.

    Attributes:
        M: Mass matrix of everything that moves (rigid parts and legs), 6 x 6.
        M_legs: The legs' part of it that the load cells carry (their swing; the rods'
            axial inertia is on the cells' other side), 6 x 6.
        K, C: The legs' stiffness and damping, 6 x 6.
        B: Leg commands (6 per platform, in order) to the wrench they drive, 6 x 6N.
        l_0: The commands at which the model is at rest at x = 0 (6N).
    """

    M: np.ndarray
    M_legs: np.ndarray
    K: np.ndarray
    C: np.ndarray
    B: np.ndarray
    l_0: np.ndarray

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies, Hz, ascending."""
        values = np.linalg.eigvals(np.linalg.solve(self.M, self.K))
        return np.sort(np.sqrt(np.abs(values.real))) / (2 * np.pi)

    def discrete(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(A, Bd): the model stepped by backward Euler at ``h`` s, state ``z = [x; x']``, input ``l_c - l_0``.

        ``(M + h C + h^2 K) x'_n = M x'_(n-1) - h K x_(n-1) + h B u_n``, ``x_n = x_(n-1) + h x'_n``.
        """
        S = np.linalg.inv(self.M + h * self.C + h * h * self.K)
        A = np.block([[np.eye(6) - h * h * S @ self.K, h * S @ self.M], [-h * S @ self.K, S @ self.M]])
        Bd = np.vstack([h * h * S @ self.B, h * S @ self.B])
        return A, Bd


def frame_map(X_RF: np.ndarray) -> np.ndarray:
    """T (6 x 6): the small motion of frame F, in F, from that of the reference frame R, in R
    (F fixed to R; ``X_RF`` F's pose in R, 4 x 4): ``x_F = T x_R``."""
    R, p = X_RF[:3, :3], X_RF[:3, 3]
    T = np.zeros((6, 6))
    T[:3, :3] = R.T
    T[:3, 3:] = -R.T @ skew(p)
    T[3:, 3:] = R.T
    return T


@dataclass(frozen=True)
class CarryingPlatform:
    """One platform that carries the load, for ``servo_response``.

    Attributes:
        geometry: Its nominal geometry.
        pose: Its pose about which the model is taken, [x, y, z, alpha, beta, gamma] (P in its B).
        X_RP: Its P in the reference frame (4 x 4; the identity for the reference platform itself).
        mass, barycenter, rotational_inertia: Its own rigid system (platform, fixtures), in its P.
        kp, kd: Its legs' servo gains, N/m and N·s/m.
        leg_own_inertia: Each leg's own rotational inertia about its barycentre, kg·m^2.
    """

    geometry: PlatformGeometry
    pose: np.ndarray
    X_RP: np.ndarray
    mass: float
    barycenter: np.ndarray
    rotational_inertia: np.ndarray
    kp: float
    kd: float
    leg_own_inertia: float = 0.0


def servo_response(platforms: list[CarryingPlatform], load=None) -> ServoResponse:
    """The model of ``platforms`` carrying ``load`` (a spatial inertia at the reference frame's origin, in it,
    ``core.platform_modes.spatial_inertia``; None: nothing beyond the platforms' own rigid systems)."""
    M = np.zeros((6, 6)) if load is None else np.array(load, dtype=float)
    M_legs, K, C = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6))
    B, l_0 = [], []
    for p in platforms:
        modes = platform_modes(
            p.geometry,
            p.pose,
            p.mass,
            p.barycenter,
            p.rotational_inertia,
            p.kp,
            p.kd,
            legs=True,
            own_inertia=p.leg_own_inertia,
        )
        T = frame_map(p.X_RP)
        rigid = spatial_inertia(p.mass, p.barycenter, p.rotational_inertia)
        M += T.T @ modes.M @ T
        M_legs += T.T @ (modes.M - modes.M_axial - rigid) @ T
        K += T.T @ modes.K @ T
        C += T.T @ modes.C @ T
        B.append(T.T @ screw_matrix(p.geometry, p.pose) * p.kp)
        l_0.append(p.geometry.readings_from_lengths(inverse_kinematics(p.geometry, p.pose)))
    return ServoResponse(M, M_legs, K, C, np.hstack(B), np.concatenate(l_0))


def pose_from_motion(q0) -> np.ndarray:
    """(6 x 6): a small motion ``x`` of P about pose ``q0`` as the pose's increment, ``dq = T(q0)^-1 x``."""
    return np.linalg.inv(pose_rate_to_twist(np.asarray(q0, dtype=float)))
