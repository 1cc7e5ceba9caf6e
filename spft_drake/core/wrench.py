"""Screw-theory wrench from six axial limb forces (the paper's eq. 5-12).

``S_i`` is the unit leg direction in P, base joint to platform joint (eq. 6),
``S_0i = A_i x S_i`` (eq. 5), ``G = [[S_1..S_6], [S_01..S_06]]`` (eq. 12) and
``W = G f`` (eq. 9): the wrench [F; M] (N, N·m) applied to the platform at o1,
expressed in P, that the legs react, with ``f_i`` positive in tension.
"""

from __future__ import annotations

import math
import struct

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import cross, leg_vectors


def leg_directions(geometry: PlatformGeometry, q) -> np.ndarray:
    """S_i in P, shape (6, 3) or (n, 6, 3)."""
    L, _, R = leg_vectors(geometry, q)
    n = L / np.sqrt(np.einsum("...ij,...ij->...i", L, L))[..., None]
    return n @ R  # rows n_i^T R = (R^T n_i)^T


def screw_matrix(geometry: PlatformGeometry, q) -> np.ndarray:
    """G(q) (eq. 12), shape (6, 6) or (n, 6, 6); column i is [S_i; A_i x S_i]."""
    S = leg_directions(geometry, q)
    return np.swapaxes(np.concatenate([S, cross(geometry.A, S)], axis=-1), -1, -2)


def leg_directions_one(geometry: PlatformGeometry, q) -> tuple[tuple[float, float, float, float], ...]:
    """[(S_x, S_y, S_z, l_i)] for each leg at one pose, in P, on plain floats (the per-sample path).

    The result (a tuple, so it cannot be changed) is shared with the next caller asking at the same pose.
    """
    pose = q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]
    # G f, the gravity model and the fault monitor all ask at the same pose (X_BP) each sample: the
    # last answer is kept per geometry (a cell's platforms ask in turn), keyed by the pose's bytes (so
    # -0.0 and NaN payloads are told apart).
    key = _POSE_BYTES(*pose)
    last = _LAST_DIRECTIONS.get(id(geometry))  # one read: another thread may replace it meanwhile
    if last is not None and last[0] is geometry and last[1] == key:
        return last[2]
    legs = tuple(_directions(_float_joints(geometry)[2], *pose))
    _LAST_DIRECTIONS[id(geometry)] = (geometry, key, legs)
    return legs


def screw_matrix_one(geometry: PlatformGeometry, q) -> np.ndarray:
    """``screw_matrix`` at one pose from ``leg_directions_one`` (the per-sample path, and its kept answer)."""
    columns = [
        (sx, sy, sz, ay * sz - az * sy, az * sx - ax * sz, ax * sy - ay * sx)
        for (ax, ay, az), (sx, sy, sz, _) in zip(
            platform_joints(geometry), leg_directions_one(geometry, q), strict=True
        )
    ]
    return np.array(columns).T


def _directions(joints, x, y, z, a, b, c):
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    r00, r01, r02 = ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc
    r10, r11, r12 = sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc
    r20, r21, r22 = -sb, cb * sc, cb * cc
    legs = []
    for ax, ay, az, bx, by, bz in joints:
        # L_i = R A_i + M - B_i in B; S_i = R^T L_i / l_i in P.
        lx = r00 * ax + r01 * ay + r02 * az + x - bx
        ly = r10 * ax + r11 * ay + r12 * az + y - by
        lz = r20 * ax + r21 * ay + r22 * az + z - bz
        length = math.sqrt(lx * lx + ly * ly + lz * lz)
        ux, uy, uz = lx / length, ly / length, lz / length
        legs.append(
            (r00 * ux + r10 * uy + r20 * uz, r01 * ux + r11 * uy + r21 * uz, r02 * ux + r12 * uy + r22 * uz, length)
        )
    return legs


_POSE_BYTES = struct.Struct("6d").pack
# Per geometry (by id): (geometry, pose bytes, directions) of its last leg_directions_one call, replaced whole.
_LAST_DIRECTIONS: dict[int, tuple] = {}


def platform_joints(geometry: PlatformGeometry) -> list[list[float]]:
    """A_i as float lists (cached per geometry)."""
    return _float_joints(geometry)[0]


def base_joints(geometry: PlatformGeometry) -> list[list[float]]:
    """B_i as float lists (cached per geometry)."""
    return _float_joints(geometry)[1]


def _float_joints(geometry: PlatformGeometry):
    """(A_i lists, B_i lists, (A_i, B_i) as 6-tuples) of a geometry, cached by identity."""
    key = id(geometry)
    hit = _JOINTS_CACHE.get(key)
    if hit is None or hit[0] is not geometry:
        A, B = (np.asarray(v, dtype=float).tolist() for v in (geometry.A, geometry.B))
        hit = _JOINTS_CACHE[key] = (geometry, (A, B, [(*a, *b) for a, b in zip(A, B, strict=True)]))
    return hit[1]


_JOINTS_CACHE: dict[int, tuple[PlatformGeometry, tuple[list, list, list]]] = {}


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
        return np.array(leg_wrench_one(geometry, q, forces.tolist()))
    G = screw_matrix(geometry, q)
    return np.einsum("...ij,...j->...i", G, forces)


def leg_wrench_one(geometry: PlatformGeometry, q, forces: list[float]) -> list[float]:
    """``leg_wrench`` for one sample on plain floats: [Fx, Fy, Fz, Mx, My, Mz] from a pose and six forces.

    The estimator's per-sample path (inside the simulation loop each small
    numpy call costs about a microsecond).
    """
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    for (ax, ay, az), (sx, sy, sz, _), f in zip(
        platform_joints(geometry), leg_directions_one(geometry, q), forces, strict=True
    ):
        vx, vy, vz = f * sx, f * sy, f * sz
        F0, F1, F2 = F0 + vx, F1 + vy, F2 + vz
        M0, M1, M2 = M0 + ay * vz - az * vy, M1 + az * vx - ax * vz, M2 + ax * vy - ay * vx
    return [F0, F1, F2, M0, M1, M2]


def limb_forces_for_wrench(geometry: PlatformGeometry, q, wrench) -> np.ndarray:
    """f = G(q)^-1 W: the limb forces that react a wrench applied at o1 in P."""
    G = screw_matrix(geometry, q)
    W = np.asarray(wrench, dtype=float)
    return np.linalg.solve(G, W[..., None])[..., 0]


def wrench_of_force_at_point(force_P, point_P) -> np.ndarray:
    """[F; p x F]: a force (in P) applied at a point (in P), moved to o1."""
    force_P = np.asarray(force_P, dtype=float)
    return np.concatenate([force_P, np.cross(np.asarray(point_P, dtype=float), force_P)], axis=-1)


def wrench_about_point(wrench, point_P) -> np.ndarray:
    """[F; M - p x F]: a wrench [F; M] at o1 (in P) as the same load judged at the point p (in P).

    The force is the same anywhere; the moment about p leaves out what the
    force's lever about o1 adds (``wrench_of_force_at_point`` is its inverse
    for a pure force: a force through p has no moment about p). Shapes
    (6,) or (n, 6).
    """
    w = np.asarray(wrench, dtype=float)
    F = w[..., :3]
    return np.concatenate([F, w[..., 3:] - np.cross(np.asarray(point_P, dtype=float), F)], axis=-1)
