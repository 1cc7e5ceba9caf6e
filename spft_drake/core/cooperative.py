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

import numpy as np


def _cross_matrix(p) -> np.ndarray:
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_matrix(points, o=(0.0, 0.0, 0.0)) -> np.ndarray:
    """G (6 x 6N): the resultant at ``o`` of wrenches [f; m] applied at ``points`` (N x 3), all in one frame."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 1:
        raise ValueError(f"points must be (N, 3), got shape {points.shape}")
    G = np.zeros((6, 6 * len(points)))
    for k, p in enumerate(points - np.asarray(o, dtype=float)):
        G[0:3, 6 * k : 6 * k + 3] = np.eye(3)
        G[3:6, 6 * k : 6 * k + 3] = _cross_matrix(p)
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
    G = grasp_matrix(points)
    h = wrenches.reshape(-1)
    return (h - np.linalg.pinv(G) @ (G @ h)).reshape(wrenches.shape)
