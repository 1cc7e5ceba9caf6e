"""Several platforms carrying one rigid component: the operator's push and the internal wrench from their wrenches.

Each platform k holds the component at an attachment point p_k and, with its
own gravity model removed, measures the wrench h_k = [f_k; m_k] that the
component applies to it there. With all of them expressed in one frame (the
world W), the resultant at a point o is

    w_o = sum_k [f_k; m_k + (p_k - o) x f_k] = G h,    h = [h_1; ...; h_N],

with G the grasp matrix (6 x 6N). The component's weight and the operator's
push make up w_o. Whatever the platforms press into the component and cancel
among themselves (squeezing, twisting it) is in the null space of G: the
internal wrench h_int = (I - G^+ G) h, the part of h the resultant does not
explain (G^+ the Moore-Penrose inverse; with the wrenches at the attachment
points, it is the non-squeezing load distribution of Erhart and Hirche,
IEEE T-RO 31(5), 2015, for the forces). Its forces pair up equal and
opposite; ``internal_wrench`` returns it per platform.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from spft_drake.core.kinematics import cross, rotation_matrix
from spft_drake.core.platform_modes import skew


def grasp_matrix(points, o=(0.0, 0.0, 0.0)) -> np.ndarray:
    """G (6 x 6N): the resultant at ``o`` of wrenches [f; m] applied at ``points`` (N x 3), all in one frame."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 1:
        raise ValueError(f"points must be (N, 3), got shape {points.shape}")
    G = np.zeros((6, 6 * len(points)))
    for k, p in enumerate(points - np.asarray(o, dtype=float)):
        G[0:3, 6 * k : 6 * k + 3] = np.eye(3)
        G[3:6, 6 * k : 6 * k + 3] = skew(p)
        G[3:6, 6 * k + 3 : 6 * k + 6] = np.eye(3)
    return G


def resultant(wrenches, points, o=(0.0, 0.0, 0.0)) -> np.ndarray:
    """[F; M] at ``o`` of the wrenches (N x 6, [f; m] each at its point of ``points``), all in one frame."""
    wrenches = np.asarray(wrenches, dtype=float)
    return grasp_matrix(points, o) @ wrenches.reshape(-1)


def internal_wrench(wrenches, points) -> np.ndarray:
    """(N x 6): each attachment's share of the internal wrench, (I - G^+ G) h, in the wrenches' frame.

    Independent of the point the resultant is taken at: moving it changes G
    by an invertible map on the left, which leaves its null space alone.
    """
    wrenches = np.asarray(wrenches, dtype=float)
    h = wrenches.reshape(-1)
    return (null_projector(grasp_matrix(points)) @ h).reshape(wrenches.shape)


def null_projector(G: np.ndarray) -> np.ndarray:
    """``I - G^+ G`` for a grasp matrix (full row rank: its identity blocks), with ``G^+ = G^T (G G^T)^-1``:
    one 6 x 6 solve instead of an SVD."""
    return np.eye(G.shape[1]) - G.T @ np.linalg.solve(G @ G.T, G)


@dataclass(frozen=True)
class CooperativeLayout:
    """What the estimator knows of a cooperative cell, all nominal (the scenario's, not the plant's).

    Attributes:
        X_WB: Per platform, its base frame B_k in the world W (4 x 4 homogeneous transforms, (N, 4, 4)).
        X_PF: Per platform, the attachment frame F_k on its P_k ((N, 4, 4)): where C's attachment point
            ``attachments[k]`` sits, turned as C.
        attachments: The attachment points in C, (N, 3), m.
        weight: The component's weight, N.
        barycenter: Its barycentre in C, m.
        gravity_direction: Unit vector of gravity in W (``[0, 0, -1]``).
    """

    X_WB: np.ndarray
    X_PF: np.ndarray
    attachments: np.ndarray
    weight: float
    barycenter: np.ndarray
    gravity_direction: np.ndarray = dataclasses.field(default_factory=lambda: np.array([0.0, 0.0, -1.0]))

    def component_pose(self, X_BP0: np.ndarray) -> np.ndarray:
        """X_WC (4 x 4) from platform 0's pose in its base: C hangs from F_0 at its first attachment point."""
        X_FC = np.eye(4)
        X_FC[:3, 3] = -self.attachments[0]
        return self.X_WB[0] @ X_BP0 @ self.X_PF[0] @ X_FC


@dataclass(frozen=True)
class CooperativeEstimate:
    """The operator's push and the internal wrench, from the platforms' compensated wrenches.

    Attributes:
        push: [F; M] the operator applies to the component, at the operator point, expressed in C.
        internal: (N, 6) each attachment's share of the internal wrench, [f; m] at its point, in C.
        push_std, internal_std: Their standard errors from the load cells' noise (NaN: no noise given).
        X_WC: The component's pose the estimate used (4 x 4).
    """

    push: np.ndarray
    internal: np.ndarray
    push_std: np.ndarray
    internal_std: np.ndarray
    X_WC: np.ndarray


def _to_world_at_attachment(X_WP: np.ndarray, X_PF: np.ndarray) -> np.ndarray:
    """A (6 x 6): [f; m] at o1 in P -> [f; m] at F's origin in W."""
    R = X_WP[:3, :3]
    r = R @ X_PF[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, :3] = -skew(r) @ R
    A[3:, 3:] = R
    return A


def estimate_cooperative(layout: CooperativeLayout, X_BPs, wrenches, point, covariances=None) -> CooperativeEstimate:
    """The operator's push at ``point`` (in C) and the internal wrench, from N platforms' compensated wrenches.

    Args:
        layout: The cell, nominal.
        X_BPs: (N, 4, 4) each platform's pose in its base (from its FK).
        wrenches: (N, 6) each platform's compensated wrench [F; M] at its o1 in its P: what the component
            applies to it (its own gravity model removed).
        point: The operator point in C (m): where the push is reported.
        covariances: (N, 6, 6) each wrench's covariance (``wrench_covariance``); None: no standard errors.
    """
    X_BPs, wrenches = np.asarray(X_BPs, dtype=float), np.asarray(wrenches, dtype=float)
    n = len(wrenches)
    X_WPs = [layout.X_WB[k] @ X_BPs[k] for k in range(n)]
    A = np.zeros((6 * n, 6 * n))
    points = np.empty((n, 3))
    for k in range(n):
        A[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = _to_world_at_attachment(X_WPs[k], layout.X_PF[k])
        points[k] = (X_WPs[k] @ layout.X_PF[k])[:3, 3]
    h = A @ wrenches.reshape(-1)
    X_WC = layout.component_pose(X_BPs[0])
    R_WC, o = X_WC[:3, :3], X_WC[:3, :3] @ np.asarray(point, dtype=float) + X_WC[:3, 3]
    G = grasp_matrix(points, o)
    gravity = layout.weight * np.asarray(layout.gravity_direction, dtype=float)
    lever = R_WC @ (np.asarray(layout.barycenter, dtype=float) - np.asarray(point, dtype=float))
    push_W = G @ h - np.concatenate([gravity, cross(lever, gravity)])
    P = null_projector(G)
    to_C = np.kron(np.eye(2 * n), R_WC.T)  # every 3-vector block into C
    push = to_C[:6, :6] @ push_W
    internal = (to_C @ (P @ h)).reshape(n, 6)
    if covariances is None:
        return CooperativeEstimate(push, internal, np.full(6, np.nan), np.full((n, 6), np.nan), X_WC)
    cov_h = A @ _block_diagonal(np.asarray(covariances, dtype=float)) @ A.T
    push_cov = to_C[:6, :6] @ G @ cov_h @ G.T @ to_C[:6, :6].T
    internal_cov = to_C @ P @ cov_h @ P.T @ to_C.T
    return CooperativeEstimate(
        push,
        internal,
        np.sqrt(np.clip(np.diag(push_cov), 0.0, None)),
        np.sqrt(np.clip(np.diag(internal_cov), 0.0, None)).reshape(n, 6),
        X_WC,
    )


def _block_diagonal(blocks: np.ndarray) -> np.ndarray:
    n = len(blocks)
    out = np.zeros((6 * n, 6 * n))
    for k in range(n):
        out[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = blocks[k]
    return out


def wrench_covariance(G: np.ndarray, independent: float, common: float) -> np.ndarray:
    """Cov(G f) (6 x 6) of a platform's estimated wrench with load cells of that noise (N): see ``noise_budget``."""
    G1 = G @ np.ones(6)
    return independent**2 * G @ G.T + common**2 * np.outer(G1, G1)


def pose_matrix(pose) -> np.ndarray:
    """The 4 x 4 transform of a pose [x, y, z, alpha, beta, gamma] (R = Rz(alpha) Ry(beta) Rx(gamma))."""
    pose = np.asarray(pose, dtype=float)
    X = np.eye(4)
    X[:3, :3] = rotation_matrix(pose[3:])
    X[:3, 3] = pose[:3]
    return X


def pose_vector(X: np.ndarray) -> np.ndarray:
    """[x, y, z, alpha, beta, gamma] of a 4 x 4 transform (the inverse of ``pose_matrix``)."""
    R = X[:3, :3]
    return np.array(
        [
            X[0, 3],
            X[1, 3],
            X[2, 3],
            np.arctan2(R[1, 0], R[0, 0]),
            -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)),
            np.arctan2(R[2, 1], R[2, 2]),
        ]
    )


def attachment_frames(X_WB, home_poses, X_WC, attachments, misalignments=None) -> np.ndarray:
    """X_Pk_Fk (N, 4, 4): C's attachment point c_k as it sits on P_k with every platform at home and C at X_WC.

    Args:
        X_WB: (N, 4, 4) the bases in W; home_poses: (N, 6) each platform's home pose in its base.
        X_WC: (4, 4) the component in W; attachments: (N, 3) the points c_k in C.
        misalignments: Per platform, the fixture's mounting error, a pose of the actual F_k in the nominal one
            (None, or None per platform: none).
    """
    frames = []
    for k, c in enumerate(np.asarray(attachments, dtype=float)):
        X_Cc = np.eye(4)
        X_Cc[:3, 3] = c
        X_PF = np.linalg.inv(np.asarray(X_WB[k]) @ pose_matrix(home_poses[k])) @ np.asarray(X_WC) @ X_Cc
        if misalignments is not None and misalignments[k] is not None:
            X_PF = X_PF @ pose_matrix(misalignments[k])
        frames.append(X_PF)
    return np.array(frames)


def platform_setpoints(layout: CooperativeLayout, X_WC: np.ndarray, corrections=None) -> np.ndarray:
    """(N, 6): each platform's pose in its base that puts its fixture F_k on the component at X_WC.

    Args:
        corrections: (N, 6) or None: per platform, a small displacement of where its fixture meets the
            component, [dx, dy, dz, rx, ry, rz] along and about C's axes at the attachment point (m, rad;
            the internal-wrench loop's); None: none.
    """
    poses = []
    for k, c in enumerate(layout.attachments):
        X_Cc = np.eye(4)
        X_Cc[:3, 3] = c
        if corrections is not None:
            d = np.asarray(corrections[k], dtype=float)
            D = np.eye(4)
            D[:3, :3] = _rotation_vector_matrix(d[3:])
            D[:3, 3] = d[:3]
            X_Cc = X_Cc @ D
        X_BP = np.linalg.inv(layout.X_WB[k]) @ X_WC @ X_Cc @ np.linalg.inv(layout.X_PF[k])
        poses.append(pose_vector(X_BP))
    return np.array(poses)


def _rotation_vector_matrix(r) -> np.ndarray:
    """The rotation of the rotation vector r (rad), Rodrigues."""
    angle = float(np.linalg.norm(r))
    if angle == 0.0:
        return np.eye(3)
    K = skew(np.asarray(r, dtype=float) / angle)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def leader_workspace(layout: CooperativeLayout, home_poses, half_widths, margin: float = 0.8) -> np.ndarray:
    """Half-widths (6,) of a box about the first platform's home that keeps every platform in its own box.

    The first platform's motion moves the others through the component:
    near home each platform's offset is J_k times the first's (J_k by finite
    differences of ``platform_setpoints``). Each row j of each J_k shares its
    platform's half-width ``margin * h_k[j]`` evenly among the first
    platform's axes that move it; an axis gets the least it is given over
    all rows (and at most its own half-width). A component turned about a
    vertical axis 2.5 m long moves the far platform 1.25 m per radian
    sideways: the first platform's yaw is bounded by that.

    Args:
        home_poses: (N, 6) each platform's home; half_widths: (N, 6) each one's workspace box.
    """
    home_poses, half_widths = np.asarray(home_poses, dtype=float), np.asarray(half_widths, dtype=float)
    step = 1e-6

    def setpoints(q0):
        return platform_setpoints(layout, layout.component_pose(pose_matrix(q0)))

    J = np.empty((len(home_poses), 6, 6))
    for i in range(6):
        up, down = home_poses[0].copy(), home_poses[0].copy()
        up[i] += step
        down[i] -= step
        J[:, :, i] = (setpoints(up) - setpoints(down)) / (2 * step)
    box = half_widths[0].copy()
    for k in range(len(home_poses)):
        for j in range(6):
            moving = np.abs(J[k, j]) > 1e-4  # a lever under 0.1 mm per radian moves nothing
            if moving.any():
                share = margin * half_widths[k, j] / moving.sum()
                box[moving] = np.minimum(box[moving], share / np.abs(J[k, j, moving]))
    return box


def composite_inertia(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, barycentre, rotational inertia about it) of rigid parts fixed to one frame.

    Args:
        parts: (mass kg, barycentre (3,), inertia about the barycentre (3, 3), X (4, 4): the part's frame in the
            common one) per part.
    """
    masses, centres, inertias = [], [], []
    for mass, barycenter, inertia, X in parts:
        R = np.asarray(X)[:3, :3]
        masses.append(float(mass))
        centres.append(R @ np.asarray(barycenter, dtype=float) + np.asarray(X)[:3, 3])
        inertias.append(R @ np.asarray(inertia, dtype=float) @ R.T)
    total = sum(masses)
    centre = sum(m * c for m, c in zip(masses, centres, strict=True)) / total
    inertia = np.zeros((3, 3))
    for m, c, I in zip(masses, centres, inertias, strict=True):
        d = c - centre
        inertia += I + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return total, centre, inertia
