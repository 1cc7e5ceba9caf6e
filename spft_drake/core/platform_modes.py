"""The platform on its legs' servo stiffness: natural frequencies and the wrench estimate's frequency response.

A model of its own (numpy only), beside the simulated station's sweep
(``spft experiment bandwidth``). Small motions ``x = [dp; dtheta]`` of P about
a pose (o1's displacement and the small rotation, both in P) stretch leg i by
``G_i^T x`` (``G`` of ``core.wrench``: column i is ``[S_i; A_i x S_i]``), so six
axial springs ``k`` (the legs' servo stiffness, the multibody data's ``kp``)
and dampers ``c`` (``kd``) give

    K = G diag(k) G^T,    C = G diag(c) G^T.

The moving masses: the rigid system's spatial inertia at o1 in P
(``spatial_inertia``), plus the legs (``leg_mass_matrices``): each rod moves
axially with its platform joint A_i (its mass ``m_r`` along the leg), and the
whole leg swings about its base joint, ``J_i / l_i^2`` across the leg at A_i
(``core.inertia.leg_rotational_inertia``). The natural frequencies are
``sqrt(eig(M^-1 K)) / 2 pi``, M the sum (``natural_frequencies``).

What the estimate sees (``estimate_response``): the load cells sit between the
rods' tips and the platform, so ``G f`` carries the external wrench less the
inertial loads of the rigid system and of the legs' swing (the rods' axial
inertia is on the cells' other side). For a sinusoidal wrench ``W e^{j w t}``
at o1, ``x = (K + j w C - w^2 M)^-1 W`` and

    G f = W + w^2 (M - M_axial) x,

so ``H(w) = I + w^2 (M - M_axial) (K + j w C - w^2 M)^-1``: 1 well below the
natural frequencies, a peak near them (the platform ringing on the legs),
falling to ``M_axial M^-1`` above. The commanded motion is not in it: a
compensation from the set-point (``systems.dynamic_compensation``) cannot
remove this part. Sampling, hold and the estimator's delays are not in it either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.inertia import leg_rotational_inertia
from spft_drake.core.kinematics import leg_vectors
from spft_drake.core.wrench import screw_matrix


def skew(p) -> np.ndarray:
    """[p]x: ``skew(p) @ v == cross(p, v)``."""
    x, y, z = (float(v) for v in p)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def spatial_inertia(mass: float, barycenter, rotational_inertia) -> np.ndarray:
    """The rigid system's 6x6 spatial inertia at o1 in P, for twists ``[v_o1; omega]`` and wrenches ``[F; M_o1]``."""
    c = skew(barycenter)
    M = np.zeros((6, 6))
    M[:3, :3] = mass * np.eye(3)
    M[:3, 3:] = -mass * c
    M[3:, :3] = mass * c
    M[3:, 3:] = np.asarray(rotational_inertia, dtype=float) - mass * c @ c
    return M


def leg_stiffness(geometry: PlatformGeometry, q, stiffness, damping=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(K, C) at o1 in P: six axial springs and dampers along the legs at pose q (N/m, N·s/m each)."""
    G = screw_matrix(geometry, q)
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (6,))
    c = np.broadcast_to(np.asarray(damping, dtype=float), (6,))
    return G @ np.diag(k) @ G.T, G @ np.diag(c) @ G.T


def leg_mass_matrices(geometry: PlatformGeometry, q, own_inertia: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(axial, swing) 6x6 mass matrices of the six legs at o1 in P.

    Axial: each rod's mass along its leg at A_i (on the legs' side of the load
    cells). Swing: ``J_i / l_i^2`` across leg i at A_i, ``J_i`` the leg's
    rotational inertia about its base joint (``leg_rotational_inertia``).
    """
    L, _, R = leg_vectors(geometry, q)
    lengths = np.linalg.norm(L, axis=1)
    S = (L / lengths[:, None]) @ R  # unit leg directions in P (rows)
    J = leg_rotational_inertia(geometry, lengths, own_inertia)
    axial, swing = np.zeros((6, 6)), np.zeros((6, 6))
    for i in range(6):
        T = np.hstack([np.eye(3), -skew(geometry.A[i])])  # velocity of A_i from [v_o1; omega]
        uu = np.outer(S[i], S[i])
        axial += geometry.legs.rod_mass * T.T @ uu @ T
        swing += (J[i] / lengths[i] ** 2) * T.T @ (np.eye(3) - uu) @ T
    return axial, swing


@dataclass(frozen=True)
class PlatformModes:
    """The platform's small-motion model about one pose (see the module docstring).

    Attributes:
        M: Total mass matrix (rigid system and legs), at o1 in P.
        M_axial: The rods' axial part of it (what the load cells do not carry).
        K: The legs' stiffness matrix.
        C: The legs' damping matrix.
    """

    M: np.ndarray
    M_axial: np.ndarray
    K: np.ndarray
    C: np.ndarray

    def natural_frequencies(self) -> tuple[np.ndarray, np.ndarray]:
        """(frequencies in Hz, ascending; mode shapes as columns): undamped, ``M^-1 K``'s eigenvalues."""
        values, vectors = np.linalg.eig(np.linalg.solve(self.M, self.K))
        order = np.argsort(values.real)
        return np.sqrt(np.abs(values.real[order])) / (2 * np.pi), vectors.real[:, order]

    def damping_ratios(self) -> np.ndarray:
        """The modes' damping ratios (ascending natural frequency): ``phi^T C phi / (2 w phi^T M phi)``.

        Exact for damping proportional to stiffness, which equal legs give (``C = (c / k) K``:
        ``zeta = w c / 2 k``, growing with the frequency).
        """
        f, phi = self.natural_frequencies()
        w = 2 * np.pi * f
        modal_c = np.einsum("ij,ik,kj->j", phi, self.C, phi)
        modal_m = np.einsum("ij,ik,kj->j", phi, self.M, phi)
        return modal_c / (2 * np.where(w > 0, w, 1.0) * modal_m)

    def response(self, frequency: float, point=None, time_step: float = 0.0) -> np.ndarray:
        """H (6x6 complex): the estimated wrench over the applied one at ``frequency`` Hz.

        ``point`` (m, in P): both wrenches judged there (``[F; M - p x F]``), as the
        intention judges them; None: at o1. ``time_step`` (s): the plant stepped by
        backward Euler at this step (``s -> (1 - e^{-s h}) / h``, what SAP's implicit
        step does to a spring and damper: it adds damping of about ``w h / 2``); 0:
        continuous time.
        """
        w = 2 * np.pi * float(frequency)
        s = 1j * w if time_step <= 0 else (1.0 - np.exp(-1j * w * time_step)) / time_step
        x = np.linalg.solve(self.K + s * self.C + s * s * self.M, np.eye(6))
        H = np.eye(6) - s * s * (self.M - self.M_axial) @ x
        if point is None:
            return H
        T = np.eye(6)
        T[3:, :3] = skew(point)  # [F; M_Q] -> [F; M_o1]
        return np.linalg.solve(T, H @ T)

    def peak_frequency(self, axis: int, frequencies, point=None, time_step: float = 0.0) -> float:
        """The frequency (Hz, among ``frequencies``) where axis ``axis``'s gain is largest."""
        gains = [abs(self.response(f, point, time_step)[axis, axis]) for f in frequencies]
        return float(np.asarray(frequencies, dtype=float)[int(np.argmax(gains))])


def platform_modes(
    geometry: PlatformGeometry,
    q,
    mass: float,
    barycenter,
    rotational_inertia,
    stiffness: float,
    damping: float = 0.0,
    *,
    legs: bool = True,
    own_inertia: float = 0.0,
) -> PlatformModes:
    """The model at pose q: the rigid system (mass, barycentre and inertia about it, in P) on the legs.

    ``legs``: add the legs' masses (``leg_mass_matrices``); False: the rigid system alone.
    """
    M = spatial_inertia(mass, barycenter, rotational_inertia)
    K, C = leg_stiffness(geometry, q, stiffness, damping)
    axial = np.zeros((6, 6))
    if legs:
        axial, swing = leg_mass_matrices(geometry, q, own_inertia)
        M = M + axial + swing
    return PlatformModes(M=M, M_axial=axial, K=K, C=C)
