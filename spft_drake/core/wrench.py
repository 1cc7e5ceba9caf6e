"""Screw-theory wrench from six axial limb forces (the paper's eq. 5-12).

``S_i`` is the unit leg direction in P, base joint to platform joint (eq. 6),
``S_0i = A_i x S_i`` (eq. 5), ``G = [[S_1..S_6], [S_01..S_06]]`` (eq. 12) and
``W = G f`` (eq. 9): the wrench [F; M] (N, N·m) applied to the platform at o1,
expressed in P, that the legs react, with ``f_i`` positive in tension.
"""

from __future__ import annotations

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import _cross, leg_vectors


def leg_directions(geometry: PlatformGeometry, q) -> np.ndarray:
    """S_i in P, shape (6, 3) or (n, 6, 3)."""
    L, _, R = leg_vectors(geometry, q)
    n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]
    return n @ R  # rows n_i^T R = (R^T n_i)^T


def screw_matrix(geometry: PlatformGeometry, q) -> np.ndarray:
    """G(q) (eq. 12), shape (6, 6) or (n, 6, 6); column i is [S_i; A_i x S_i]."""
    S = leg_directions(geometry, q)
    return np.swapaxes(np.concatenate([S, _cross(geometry.A, S)], axis=-1), -1, -2)


def _moment_map(geometry: PlatformGeometry) -> np.ndarray:
    """H (6, 18) with [F; M] = H @ vec(V) for leg forces V_i (rows) at A_i: [[I ...], [[A_i]x ...]]."""
    key = id(geometry)
    hit = _MOMENT_MAP_CACHE.get(key)
    if hit is not None and hit[0] is geometry:
        return hit[1]
    H = np.zeros((6, 18))
    for i, (x, y, z) in enumerate(geometry.A):
        H[:3, 3 * i : 3 * i + 3] = np.eye(3)
        H[3:, 3 * i : 3 * i + 3] = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]
    _MOMENT_MAP_CACHE[key] = (geometry, H)
    return H


_MOMENT_MAP_CACHE: dict[int, tuple[PlatformGeometry, np.ndarray]] = {}


def leg_wrench(geometry: PlatformGeometry, q, forces) -> np.ndarray:
    """W = G(q) f (eq. 9): shape (6,) for one sample or (n, 6) for a batch.

    Args:
        geometry: The platform.
        q: Pose(s), (6,) or (n, 6).
        forces: Axial limb forces, tension positive (N), (6,) or (n, 6).
    """
    forces = np.asarray(forces, dtype=float)
    q = np.asarray(q, dtype=float)
    if q.ndim == 1 and forces.ndim == 1:
        # One sample sits in a 1 kHz loop: f_i S_i = (f_i / l_i) R^T L_i, then
        # one matrix product sums forces and moments (4x cheaper than via G).
        L, _, R = leg_vectors(geometry, q)
        l = np.sqrt(np.einsum("ij,ij->i", L, L))
        return _moment_map(geometry) @ ((forces / l)[:, None] * (L @ R)).ravel()
    G = screw_matrix(geometry, q)
    return np.einsum("...ij,...j->...i", G, forces)


def limb_forces_for_wrench(geometry: PlatformGeometry, q, wrench) -> np.ndarray:
    """f = G(q)^-1 W: the limb forces that react a wrench applied at o1 in P."""
    G = screw_matrix(geometry, q)
    W = np.asarray(wrench, dtype=float)
    return np.linalg.solve(G, W[..., None])[..., 0]


def wrench_of_force_at_point(force_P, point_P) -> np.ndarray:
    """[F; p x F]: a force (in P) applied at a point (in P), moved to o1."""
    force_P = np.asarray(force_P, dtype=float)
    return np.concatenate([force_P, np.cross(np.asarray(point_P, dtype=float), force_P)], axis=-1)
