"""The extended gravity model: the paper's eq. 13-16 plus the legs' weight and the load-cell offsets.

What the paper's model leaves (docs/method.md, section The extended model). Each leg (cylinder +
rod) hangs on its base joint B_i and leans on the platform through A_i; at
rest, its moment balance about B_i fixes the lateral force on the platform,

    F_lat_i = (p_c / l_i + p_r) g_perp_i,    g_perp_i = S_G - (S_i . S_G) S_i,

with ``S_G = R^T [0, 0, -1]`` and two parameters shared by the six legs:
``p_c = g (m_c s_c - m_r s_r)`` (N·m; cylinder mass times its barycenter's
distance from B_i, less the rod's mass times its barycenter's distance from
A_i) and ``p_r = g m_r`` (N, the rod's weight). An axial load cell does not
see F_lat_i, so ``G f`` carries ``sum_i [F_lat_i; A_i x F_lat_i]``
(``spft_drake.multibody.leg_statics`` derives it). A load cell's offset o_i
adds ``G(q) o`` to ``G f``. So the unloaded ``G f`` is linear in twelve
parameters,

    x = [w, m_x, m_y, m_z, p_c, p_r, o_1 .. o_6],    m = w C,

and the columns of its design matrix are ``design_matrix`` below. Gains and
joint-centre errors are not in it: with the unloaded platform's nearly
constant forces a gain error looks like an offset, and a joint error's effect
over +-50 mm is below this noise (say so rather than fit it).

What the data can separate. With tilts of +-5 deg, ``S_G`` stays near -z, so
three columns are nearly the same vertical force: the weight ``w``, the rods'
weight ``p_r`` (through ``sum_i g_perp_i``, about ``-6 sin^2(lean) e_z``) and the
mean offset (``G 1`` is about ``[0, 0, 5.1, 0, 0, 0]``). Each alone is poorly
determined (``w`` to some tens of N), but the wrench they predict together is
well determined over the workspace: compensation needs only that, and an
external load adds to ``G f`` without touching the legs or the offsets, so
the lumping costs nothing when a load is measured. ``identify_gravity``
reports both: each parameter's standard error, the nearly collinear groups,
and the standard error of the predicted wrench over the workspace.
"""

from __future__ import annotations

import math

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.wrench import leg_directions, leg_directions_one, platform_joints, screw_matrix

#: Names of the parameters x, in order (SI: N, N·m, N).
PARAMETER_NAMES = (
    "weight",
    "m_x",
    "m_y",
    "m_z",
    "leg_moment",
    "rod_weight",
    "offset_1",
    "offset_2",
    "offset_3",
    "offset_4",
    "offset_5",
    "offset_6",
)
N_PARAMETERS = len(PARAMETER_NAMES)


def leg_basis(geometry: PlatformGeometry, q) -> np.ndarray:
    """The legs' two columns: d(G f)/d(p_c, p_r) at pose(s) q, shape (6, 2) or (n, 6, 2).

    Column 0 is ``sum_i (1 / l_i) [g_perp_i; A_i x g_perp_i]``, column 1
    ``sum_i [g_perp_i; A_i x g_perp_i]``, with the unit gravity direction.
    """
    q = np.asarray(q, dtype=float)
    lengths = inverse_kinematics(geometry, q)
    S = leg_directions(geometry, q)
    # S_G = R^T [0, 0, -1] = [sin b, -cos b sin c, -cos b cos c].
    b, c = q[..., 4], q[..., 5]
    S_G = np.stack([np.sin(b), -np.cos(b) * np.sin(c), -np.cos(b) * np.cos(c)], axis=-1)
    perp = S_G[..., None, :] - np.einsum("...ij,...j->...i", S, S_G)[..., None] * S
    per_leg = np.concatenate([perp, np.cross(geometry.A, perp)], axis=-1)  # (..., 6 legs, 6)
    return np.stack([np.einsum("...i,...ik->...k", 1.0 / lengths, per_leg), per_leg.sum(axis=-2)], axis=-1)


def true_leg_parameters(geometry: PlatformGeometry, gravity: float | None = None) -> np.ndarray:
    """[p_c, p_r] of the geometry's leg masses: what identification should find on a nominal machine."""
    g = geometry.gravity if gravity is None else gravity
    legs = geometry.legs
    return g * np.array(
        [
            legs.cylinder_mass * legs.cylinder_barycenter_from_base - legs.rod_mass * legs.rod_barycenter_from_platform,
            legs.rod_mass,
        ]
    )


def design_matrix(geometry: PlatformGeometry, poses, paper_columns: np.ndarray) -> np.ndarray:
    """Rows of the extended model for x (``PARAMETER_NAMES``), shape (n, 6, 12).

    Args:
        geometry: The platform model.
        poses: (n, 6).
        paper_columns: The paper model's design (n, 6, 4) at these poses
            (``spft_drake.core.gravity.design_matrix``).
    """
    poses = np.asarray(poses, dtype=float)
    return np.concatenate([paper_columns, leg_basis(geometry, poses), screw_matrix(geometry, poses)], axis=-1)


def extended_wrench(geometry: PlatformGeometry, q, leg_parameters, offsets) -> np.ndarray:
    """The legs' and offsets' part of the unloaded ``G f``, (6,) or (n, 6)."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        return np.array(_extended_wrench_one(geometry, q, leg_parameters, offsets))
    return _extended_wrench_batch(geometry, q.reshape(-1, 6), leg_parameters, offsets).reshape(q.shape)


def _extended_wrench_batch(geometry: PlatformGeometry, q, leg_parameters, offsets) -> np.ndarray:
    # The per-sample formula of _extended_wrench_one on (6 legs, n) arrays: the
    # offline chain runs it on whole logs (``leg_basis`` builds the design
    # matrix, a slower route to the same numbers).
    x, y, z, a, b, c = np.asarray(q, dtype=float).T
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    r00, r01, r02 = ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc
    r10, r11, r12 = sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc
    r20, r21, r22 = -sb, cb * sc, cb * cc
    (ax, ay, az), (bx, by, bz) = (
        np.asarray(geometry.A, float).T[:, :, None],
        np.asarray(geometry.B, float).T[:, :, None],
    )
    # L_i = R A_i + M - B_i in B; S_i = R^T L_i / l_i in P.
    lx = r00 * ax + r01 * ay + r02 * az + (x - bx)
    ly = r10 * ax + r11 * ay + r12 * az + (y - by)
    lz = r20 * ax + r21 * ay + r22 * az + (z - bz)
    length = np.sqrt(lx * lx + ly * ly + lz * lz)
    lx, ly, lz = lx / length, ly / length, lz / length
    sx, sy, sz = r00 * lx + r10 * ly + r20 * lz, r01 * lx + r11 * ly + r21 * lz, r02 * lx + r12 * ly + r22 * lz
    g0, g1, g2 = sb, -cb * sc, -cb * cc  # S_G in P
    p_c, p_r = (float(v) for v in leg_parameters)
    k = p_c / length + p_r
    d = sx * g0 + sy * g1 + sz * g2
    o = np.asarray(offsets, dtype=float)[:, None]
    vx = k * (g0 - d * sx) + o * sx
    vy = k * (g1 - d * sy) + o * sy
    vz = k * (g2 - d * sz) + o * sz
    return np.column_stack(
        [
            vx.sum(axis=0),
            vy.sum(axis=0),
            vz.sum(axis=0),
            (ay * vz - az * vy).sum(axis=0),
            (az * vx - ax * vz).sum(axis=0),
            (ax * vy - ay * vx).sum(axis=0),
        ]
    )


def _extended_wrench_one(geometry: PlatformGeometry, q, leg_parameters, offsets) -> list[float]:
    # One pose, in a 200 Hz loop, on plain floats (inside the simulation loop
    # each small numpy call costs several microseconds). Each leg's force
    # V_i = (p_c / l_i + p_r) g_perp_i + o_i S_i acts at A_i.
    b, c = float(q[4]), float(q[5])
    g0, g1, g2 = math.sin(b), -math.cos(b) * math.sin(c), -math.cos(b) * math.cos(c)  # S_G in P
    p_c, p_r = leg_parameters
    p_c, p_r = float(p_c), float(p_r)
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    for (ax, ay, az), (sx, sy, sz, length), o in zip(
        platform_joints(geometry), leg_directions_one(geometry, q), offsets, strict=True
    ):
        k = p_c / length + p_r
        d = sx * g0 + sy * g1 + sz * g2
        o = float(o)
        vx = k * (g0 - d * sx) + o * sx
        vy = k * (g1 - d * sy) + o * sy
        vz = k * (g2 - d * sz) + o * sz
        F0, F1, F2 = F0 + vx, F1 + vy, F2 + vz
        M0, M1, M2 = M0 + ay * vz - az * vy, M1 + az * vx - ax * vz, M2 + ax * vy - ay * vx
    return [F0, F1, F2, M0, M1, M2]
