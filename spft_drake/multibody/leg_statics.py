"""What the legs' own weight does to ``G f`` at rest (numpy only, no Drake).

Each leg (cylinder + rod) hangs on its base universal joint and leans on the
platform through the ball joint at A_i. At rest, the moment balance about B_i
of the whole leg fixes the lateral force (perpendicular to the leg) that the
leg puts on the platform:

    F_lat_i = m_eff_i g_perp_i,  m_eff_i = (m_c s_c + m_r (l_i - s_r)) / l_i,

with ``g_perp_i`` the component of gravity perpendicular to leg i, ``s_c`` the
cylinder barycenter's distance from B_i and ``s_r`` the rod barycenter's
distance from A_i. An axial load cell at the rod tip does not see F_lat_i, so
(docs/method.md, section The wrench and the force transformation G: G f = load on the platform)

    G f_tip = W_gravity + W_ext + sum_i [F_lat_i; A_i x F_lat_i]     (in P, at o1).

The paper's estimator ignores the last term; ``leg_weight_wrench`` is that
term, the correction that makes ``G f`` match gravity plus external wrench.
A force measured at the actuator instead (the prismatic joint) also carries
the rod's axial weight: ``f_act = f_tip - m_r g (S_i . e_z)`` for the
tension-positive actuator force (more compressive), see ``actuator_force_from_tip``.
"""

from __future__ import annotations

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.gravity import weight_wrench
from spft_drake.core.gravity_extended import leg_basis, true_leg_parameters
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.wrench import leg_directions, screw_matrix


def leg_weight_wrench(geometry: PlatformGeometry, q, gravity: float | None = None) -> np.ndarray:
    """sum_i [F_lat_i; A_i x F_lat_i] at o1 in P (N, N·m), shape (6,) or (n, 6).

    The extended gravity model's leg term (``core.gravity_extended.leg_basis``)
    with the geometry's true leg masses: one formula, which the station
    tests check against Drake's plant.

    Args:
        geometry: The platform (its leg masses are used).
        q: Pose(s), (6,) or (n, 6).
        gravity: Gravitational acceleration, m/s^2; the geometry's by default.
    """
    return leg_basis(geometry, q) @ true_leg_parameters(geometry, gravity)


def leg_axial_up(geometry: PlatformGeometry, q) -> np.ndarray:
    """S_i . e_z in B (the leg's vertical direction cosine), shape (6,) or (n, 6)."""
    R = rotation_matrix(np.asarray(q, dtype=float)[..., 3:])
    S_B = np.einsum("...jk,...ik->...ij", R, leg_directions(geometry, q))
    return S_B[..., 2]


def actuator_force_from_tip(geometry: PlatformGeometry, q, f_tip, gravity: float | None = None) -> np.ndarray:
    """Tension-positive actuator force from the tip force, at rest: the rod's axial weight adds compression."""
    g = geometry.gravity if gravity is None else gravity
    return np.asarray(f_tip, dtype=float) - geometry.legs.rod_mass * g * leg_axial_up(geometry, q)


def static_tip_forces(geometry: PlatformGeometry, q, load_wrench, gravity: float | None = None) -> np.ndarray:
    """Rod-tip forces (tension positive) that hold a load at rest, legs' weight included.

    Args:
        geometry: The platform (leg masses used).
        q: Pose (6,).
        load_wrench: Gravity of the rigid system plus external load, [F; M] at
            o1 in P, (6,).
    """
    G = screw_matrix(geometry, q)
    return np.linalg.solve(G, np.asarray(load_wrench, dtype=float) + leg_weight_wrench(geometry, q, gravity))


def gravity_wrench(mass: float, barycenter, q, gravity: float) -> np.ndarray:
    """[F; C x F] at o1 in P of a mass at barycenter C (in P), at pose q."""
    return weight_wrench(mass * gravity, barycenter, q)
