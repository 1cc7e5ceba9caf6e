"""The inertial wrench of the moving rigid system, for dynamic compensation (numpy only).

Newton-Euler for the rigid system (platform + fixtures + component) of mass
``m``, barycenter ``C`` (in P) and rotational inertia ``I_C`` (about C, in
P): the legs, gravity and the external load together give it the rate of
change of its momentum. With this project's sign convention (``G f`` is the
load on the platform, docs/method.md) that reads

    G f = F_ext + w [S_G; C x S_G] + W_in,

    W_in = -[m a_C;  C x m a_C + I_C alpha + omega x I_C omega]   (at o1, in P),

``a_C = a_o + alpha x C + omega x (omega x C)`` the acceleration of the
barycenter, ``a_o`` that of o1, ``omega``, ``alpha`` the angular velocity and
acceleration, all expressed in P. ``W_in`` is the d'Alembert (inertial)
wrench: what the motion adds to ``G f``. Dynamic compensation subtracts it,
as gravity compensation subtracts the weight wrench:
``F_ext = G f - w [S_G; C x S_G] - W_in``.

The legs move too. Each one (cylinder on its base universal joint, rod on
the platform's ball joint) swings about its base joint B_i; the rod-tip
load cell sees the axial part of what it puts on the platform, but not the
lateral force that swings it. For a leg with rotational inertia ``J_i``
about B_i (perpendicular to its axis; the universal joint takes the twist
about the axis) whose platform end accelerates by ``a_Ai``, that force is the
d'Alembert load ``-(J_i / l_i^2) a_Ai,perp`` at A_i: the leg's moment balance
about B_i, with the velocity terms (of order ``|v|^2 / l``, about a hundredth
of ``a`` at alignment speeds) dropped. ``leg_inertial_wrench`` is their sum
as a wrench at o1 in P. With the reference legs (10 kg cylinders, 4 kg rods)
it adds ~10 % (horizontal) and ~3 % (vertical) to the rigid system's ``m a``
for the 200 kg demo load.

Motion comes in the pose conventions of ``spft_drake.core.kinematics``:
pose ``q = [x, y, z, alpha, beta, gamma]`` of P in B (``R = Rz Ry Rx``), its
time derivatives ``q'``, ``q''``; the twist ``[v; omega]`` of
``pose_rate_to_twist`` (velocity of o1 and angular velocity, both expressed
in P) and the twist rate, the time derivative of those P components.

``setpoint_motion`` estimates ``q, q', q''`` from a set-point sampled at a
fixed period (the alignment controller's ``pose_setpoint``), some time back.

Single samples are written out on floats (the dynamic compensation system
calls them every 5 ms, where numpy's per-call overhead would dominate);
batches (``(n, 6)``) go through numpy.
"""

from __future__ import annotations

import math

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import angular_velocity_map, leg_vectors, rotation_matrix
from spft_drake.core.wrench import base_joints, platform_joints


def _cross(a, b):
    return a[..., [1, 2, 0]] * b[..., [2, 0, 1]] - a[..., [2, 0, 1]] * b[..., [1, 2, 0]]


def angular_velocity_map_rate(angles, angle_rates) -> np.ndarray:
    """dE/dt for ``E = angular_velocity_map(angles)``, (3, 3) or (n, 3, 3)."""
    angles = np.asarray(angles, dtype=float)
    rates = np.asarray(angle_rates, dtype=float)
    a, b = angles[..., 0], angles[..., 1]
    ad, bd = rates[..., 0], rates[..., 1]
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    Ed = np.zeros(angles.shape[:-1] + (3, 3))
    Ed[..., 0, 1] = -ca * ad
    Ed[..., 1, 1] = -sa * ad
    Ed[..., 0, 2] = -sa * cb * ad - ca * sb * bd
    Ed[..., 1, 2] = ca * cb * ad - sa * sb * bd
    Ed[..., 2, 2] = -cb * bd
    return Ed


def body_motion(q, q_rate, q_accel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """P's motion in P components from the pose and its derivatives.

    Args:
        q: Pose (6,) or (n, 6).
        q_rate: dq/dt, same shape.
        q_accel: d2q/dt2, same shape.

    Returns:
        (v, omega, a_o, alpha), each (3,) or (n, 3), expressed in P: the
        velocity of o1, the angular velocity, the acceleration of o1 and the
        angular acceleration (B-frame derivatives of the B-frame vectors).
    """
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, q_rate, q_accel))
    R = rotation_matrix(q[..., 3:])
    Rt = np.swapaxes(R, -1, -2)
    E = angular_velocity_map(q[..., 3:])
    Ed = angular_velocity_map_rate(q[..., 3:], qd[..., 3:])

    def mv(M, x):
        return np.einsum("...ij,...j->...i", M, x)

    omega_B = mv(E, qd[..., 3:])
    alpha_B = mv(E, qdd[..., 3:]) + mv(Ed, qd[..., 3:])
    return mv(Rt, qd[..., :3]), mv(Rt, omega_B), mv(Rt, qdd[..., :3]), mv(Rt, alpha_B)


def twist_and_rate(q, q_rate, q_accel) -> tuple[np.ndarray, np.ndarray]:
    """The twist ``[v; omega]`` in P (``pose_rate_to_twist(q) @ q_rate``) and its time derivative.

    The twist rate is ``d/dt`` of the P components: ``v' = a_o - omega x v``
    (P turns under v), ``omega' = alpha``.

    Returns:
        (twist, twist_rate), each (6,) or (n, 6).
    """
    v, omega, a_o, alpha = body_motion(q, q_rate, q_accel)
    return np.concatenate([v, omega], axis=-1), np.concatenate([a_o - _cross(omega, v), alpha], axis=-1)


def inertial_wrench(mass: float, barycenter, rotational_inertia, twist, twist_rate) -> np.ndarray:
    """The d'Alembert wrench ``W_in`` of a rigid body on P, at o1 in P (see the module docstring).

    Args:
        mass: m, kg.
        barycenter: C in P, m (3,).
        rotational_inertia: I_C, about C, in P, kg·m^2 (3, 3).
        twist: [v; omega] of P in P (6,) or (n, 6), as ``pose_rate_to_twist``.
        twist_rate: Time derivative of the twist's P components, same shape.

    Returns:
        [F; M], N and N·m, (6,) or (n, 6): what the motion adds to ``G f``.
    """
    twist, twist_rate = np.asarray(twist, dtype=float), np.asarray(twist_rate, dtype=float)
    v, omega = twist[..., :3], twist[..., 3:]
    a_o = twist_rate[..., :3] + _cross(omega, v)
    return _rigid_wrench(mass, barycenter, rotational_inertia, omega, a_o, twist_rate[..., 3:])


def _rigid_wrench(mass, barycenter, rotational_inertia, omega, a_o, alpha):
    c = np.asarray(barycenter, dtype=float)
    I = np.asarray(rotational_inertia, dtype=float)
    a_C = a_o + _cross(alpha, c) + _cross(omega, _cross(omega, c))
    F = -mass * a_C
    Iw = np.einsum("ij,...j->...i", I, omega)
    M = _cross(np.broadcast_to(c, F.shape), F) - np.einsum("ij,...j->...i", I, alpha) - _cross(omega, Iw)
    return np.concatenate([F, M], axis=-1)


def inertial_wrench_from_pose_motion(mass: float, barycenter, rotational_inertia, q, q_rate, q_accel) -> np.ndarray:
    """``inertial_wrench`` from the pose and its first two time derivatives.

    Args:
        mass: m, kg.
        barycenter: C in P, m (3,).
        rotational_inertia: I_C, about C, in P, kg·m^2 (3, 3).
        q: Pose (6,) or (n, 6).
        q_rate: dq/dt (m/s, rad/s), same shape.
        q_accel: d2q/dt2, same shape.

    Returns:
        [F; M] at o1 in P (6,) or (n, 6).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        motion = _body_motion_one(_floats(q), _floats(q_rate), _floats(q_accel))
        return np.array(_rigid_wrench_one(mass, _floats(barycenter), _floats(np.ravel(rotational_inertia)), motion))
    _, omega, a_o, alpha = body_motion(q, q_rate, q_accel)
    return _rigid_wrench(mass, barycenter, rotational_inertia, omega, a_o, alpha)


def _floats(x) -> list[float]:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


def _body_motion_one(q, qd, qdd):
    """``body_motion`` for one sample, on float lists: (R as nine floats row by row, omega, a_o, alpha in P)."""
    _, _, _, a, b, c = q
    _, _, _, ad, bd, gd = qd
    xdd, ydd, zdd, add, bdd, gdd = qdd
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    # omega_B = E rates, alpha_B = E rates' + E' rates (angular_velocity_map and its rate).
    wx, wy, wz = -sa * bd + ca * cb * gd, ca * bd + sa * cb * gd, ad - sb * gd
    ex = -sa * bdd + ca * cb * gdd - ca * ad * bd + (-sa * cb * ad - ca * sb * bd) * gd
    ey = ca * bdd + sa * cb * gdd - sa * ad * bd + (ca * cb * ad - sa * sb * bd) * gd
    ez = add - sb * gdd - cb * bd * gd
    R = r00, r01, r02, r10, r11, r12, r20, r21, r22 = (
        ca * cb,
        ca * sb * sc - sa * cc,
        ca * sb * cc + sa * sc,
        sa * cb,
        sa * sb * sc + ca * cc,
        sa * sb * cc - ca * sc,
        -sb,
        cb * sc,
        cb * cc,
    )
    # R^T [x, y, z] of each.
    omega = (r00 * wx + r10 * wy + r20 * wz, r01 * wx + r11 * wy + r21 * wz, r02 * wx + r12 * wy + r22 * wz)
    a_o = (r00 * xdd + r10 * ydd + r20 * zdd, r01 * xdd + r11 * ydd + r21 * zdd, r02 * xdd + r12 * ydd + r22 * zdd)
    alpha = (r00 * ex + r10 * ey + r20 * ez, r01 * ex + r11 * ey + r21 * ez, r02 * ex + r12 * ey + r22 * ez)
    return R, omega, a_o, alpha


def _rigid_wrench_one(mass, barycenter, inertia, motion) -> list[float]:
    """``inertial_wrench_from_pose_motion`` for one sample, on floats (same formulas), from ``_body_motion_one``.

    ``barycenter``: three floats; ``inertia``: nine floats, row by row.
    """
    _, (w0, w1, w2), (a0, a1, a2), (e0, e1, e2) = motion
    c0, c1, c2 = barycenter
    # a_C = a_o + alpha x C + omega x (omega x C)
    u0, u1, u2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0
    g0 = a0 + e1 * c2 - e2 * c1 + w1 * u2 - w2 * u1
    g1 = a1 + e2 * c0 - e0 * c2 + w2 * u0 - w0 * u2
    g2 = a2 + e0 * c1 - e1 * c0 + w0 * u1 - w1 * u0
    F0, F1, F2 = -mass * g0, -mass * g1, -mass * g2
    i00, i01, i02, i10, i11, i12, i20, i21, i22 = inertia
    h0, h1, h2 = i00 * w0 + i01 * w1 + i02 * w2, i10 * w0 + i11 * w1 + i12 * w2, i20 * w0 + i21 * w1 + i22 * w2
    M0 = c1 * F2 - c2 * F1 - (i00 * e0 + i01 * e1 + i02 * e2) - (w1 * h2 - w2 * h1)
    M1 = c2 * F0 - c0 * F2 - (i10 * e0 + i11 * e1 + i12 * e2) - (w2 * h0 - w0 * h2)
    M2 = c0 * F1 - c1 * F0 - (i20 * e0 + i21 * e1 + i22 * e2) - (w0 * h1 - w1 * h0)
    return [F0, F1, F2, M0, M1, M2]


def leg_rotational_inertia(geometry: PlatformGeometry, lengths, own_inertia: float = 0.0) -> np.ndarray:
    """J_i about the base joint, perpendicular to the leg, kg·m^2, shape like ``lengths``.

    Cylinder and rod as point masses at their barycentres (the geometry's leg
    masses and barycentre distances) plus ``own_inertia``, the two parts'
    inertias about their own barycentres (a constant: the CAD's figure).
    """
    lm = geometry.legs
    l = np.asarray(lengths, dtype=float)
    return (
        lm.cylinder_mass * lm.cylinder_barycenter_from_base**2
        + lm.rod_mass * (l - lm.rod_barycenter_from_platform) ** 2
        + own_inertia
    )


def leg_inertial_wrench(geometry: PlatformGeometry, q, q_rate, q_accel, own_inertia: float = 0.0) -> np.ndarray:
    """The legs' d'Alembert loads on the platform, ``sum_i [F_i; A_i x F_i]`` at o1 in P.

    ``F_i = -(J_i / l_i^2) a_Ai,perp``: J_i from ``leg_rotational_inertia``,
    ``a_Ai = a_o + alpha x A_i`` the acceleration of platform joint i, its
    component perpendicular to leg i. Velocity terms (the centripetal
    acceleration of A_i, the legs' own Coriolis terms, all of order
    ``|v|^2 / l``) are dropped (see the module docstring).

    Args:
        geometry: The platform (joint centres, leg masses).
        q, q_rate, q_accel: Pose and its time derivatives, (6,) or (n, 6).
        own_inertia: Per leg, cylinder and rod inertias about their own
            barycentres, perpendicular to the leg, kg·m^2.

    Returns:
        [F; M], (6,) or (n, 6).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        motion = _body_motion_one(q.tolist(), _floats(q_rate), _floats(q_accel))
        return np.array(_leg_wrench_one(leg_constants(geometry, own_inertia), q.tolist(), motion))
    _, _, a_o, alpha = body_motion(q, q_rate, q_accel)
    A = geometry.A
    L, _, R = leg_vectors(geometry, q)
    l = np.sqrt(np.einsum("...ij,...ij->...i", L, L))
    S = (L / l[..., None]) @ R  # unit leg directions in P (rows)
    a_A = a_o[..., None, :] + _cross(np.broadcast_to(alpha[..., None, :], S.shape), A)
    a_perp = a_A - np.einsum("...ij,...ij->...i", a_A, S)[..., None] * S
    F = -(leg_rotational_inertia(geometry, l, own_inertia) / l**2)[..., None] * a_perp
    return np.concatenate([F.sum(axis=-2), _cross(np.broadcast_to(A, F.shape), F).sum(axis=-2)], axis=-1)


def leg_constants(geometry: PlatformGeometry, own_inertia: float) -> tuple:
    """What ``_leg_wrench_one`` needs of the geometry: ((A_i, B_i) float triples, J_i at l = 0 less the rod's, rod)."""
    legs = geometry.legs
    joints = tuple((tuple(a), tuple(b)) for a, b in zip(platform_joints(geometry), base_joints(geometry), strict=True))
    j0 = legs.cylinder_mass * legs.cylinder_barycenter_from_base**2 + own_inertia
    return joints, j0, legs.rod_mass, legs.rod_barycenter_from_platform


def _leg_wrench_one(constants: tuple, q, motion) -> list[float]:
    """``leg_inertial_wrench`` for one sample, on floats (same formulas, leg by leg), from ``_body_motion_one``.

    ``constants``: ``leg_constants``; ``q``: the pose, six floats.
    """
    (r00, r01, r02, r10, r11, r12, r20, r21, r22), _, (a0, a1, a2), (e0, e1, e2) = motion
    joints, j0, mr, sr = constants
    mx, my, mz = q[0], q[1], q[2]
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    for (x, y, z), (bx, by, bz) in joints:
        # Leg vector in P: A_i - R^T (B_i - M); a_A = a_o + alpha x A_i.
        dx, dy, dz = bx - mx, by - my, bz - mz
        lx = x - (r00 * dx + r10 * dy + r20 * dz)
        ly = y - (r01 * dx + r11 * dy + r21 * dz)
        lz = z - (r02 * dx + r12 * dy + r22 * dz)
        l2 = lx * lx + ly * ly + lz * lz
        l = math.sqrt(l2)
        sx, sy, sz = lx / l, ly / l, lz / l
        ax, ay, az = a0 + e1 * z - e2 * y, a1 + e2 * x - e0 * z, a2 + e0 * y - e1 * x
        d = ax * sx + ay * sy + az * sz
        k = -(j0 + mr * (l - sr) ** 2) / l2
        fx, fy, fz = k * (ax - d * sx), k * (ay - d * sy), k * (az - d * sz)
        F0, F1, F2 = F0 + fx, F1 + fy, F2 + fz
        M0, M1, M2 = M0 + y * fz - z * fy, M1 + z * fx - x * fz, M2 + x * fy - y * fx
    return [F0, F1, F2, M0, M1, M2]


def motion_wrench(
    mass: float,
    barycenter,
    rotational_inertia,
    q,
    q_rate,
    q_accel,
    *,
    geometry: PlatformGeometry | None = None,
    leg_own_inertia: float = 0.0,
) -> np.ndarray:
    """What the motion adds to ``G f``: the rigid system's inertial wrench, plus the legs' with a geometry.

    ``inertial_wrench_from_pose_motion`` + ``leg_inertial_wrench``, sharing
    the kinematics for one sample.

    Args:
        mass, barycenter, rotational_inertia: The rigid system (kg; m, in P; kg·m^2 about C, in P).
        q, q_rate, q_accel: Pose and its time derivatives, (6,) or (n, 6).
        geometry: The platform, for the legs' term; None leaves the legs out.
        leg_own_inertia: See ``leg_inertial_wrench``.

    Returns:
        [F; M] at o1 in P, (6,) or (n, 6).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim != 1:
        w = inertial_wrench_from_pose_motion(mass, barycenter, rotational_inertia, q, q_rate, q_accel)
        return w if geometry is None else w + leg_inertial_wrench(geometry, q, q_rate, q_accel, leg_own_inertia)
    legs = None if geometry is None else leg_constants(geometry, leg_own_inertia)
    inertia = _floats(np.ravel(rotational_inertia))
    return np.array(
        motion_wrench_one(mass, _floats(barycenter), inertia, q.tolist(), _floats(q_rate), _floats(q_accel), legs)
    )


def motion_wrench_one(mass: float, barycenter, inertia, q, q_rate, q_accel, legs) -> list[float]:
    """``motion_wrench`` for one sample, on floats: six floats.

    Args:
        mass: m, kg.
        barycenter: C in P, three floats.
        inertia: I_C, nine floats row by row.
        q, q_rate, q_accel: Pose and its time derivatives, six floats each.
        legs: ``leg_constants`` for the legs' term; None leaves the legs out.
    """
    motion = _body_motion_one(q, q_rate, q_accel)
    w = _rigid_wrench_one(mass, barycenter, inertia, motion)
    if legs is None:
        return w
    w0, w1, w2, w3, w4, w5 = w
    l0, l1, l2, l3, l4, l5 = _leg_wrench_one(legs, q, motion)
    return [w0 + l0, w1 + l1, w2 + l2, w3 + l3, w4 + l4, w5 + l5]


def setpoint_weights(n: int, period: float, lag: float) -> np.ndarray:
    """The weights that make ``setpoint_motion`` of n samples: ``(q, q', q'') = weights @ samples``.

    Returns:
        (3, n): rows for the pose, the rate and the acceleration.
    """
    if n < 3:
        raise ValueError(f"need at least 3 samples, got {n}")
    if not (math.isfinite(period) and period > 0) or not math.isfinite(lag):
        raise ValueError(f"period must be positive and lag finite, got {period!r}, {lag!r}")
    x = lag / period  # in periods, back from the newest sample
    w = np.zeros((3, n))
    if x <= 0.0:  # ahead of the newest sample: carried on at the newest rate
        w[0, 0], w[0, 1] = 1.0 - x, x
    else:
        _hat(w[0], x, n - 1, (1.0,))
    _hat(w[1], x - 0.5, n - 2, (1.0 / period, -1.0 / period))
    _hat(w[2], x - 1.0, n - 3, (1.0 / period**2, -2.0 / period**2, 1.0 / period**2))
    return w


def _hat(row: np.ndarray, x: float, last: int, stencil: tuple) -> None:
    """Add to row the weights of linear interpolation at x of the stencil's values at 0..last, held outside."""
    if x <= 0.0:
        k, f = 0, 0.0
    elif x >= last:
        k, f = last, 0.0
    else:
        k = int(x)
        f = x - k
    for j, c in enumerate(stencil):
        row[k + j] += (1.0 - f) * c
        if f:
            row[k + 1 + j] += f * c


def setpoint_motion(samples, period: float, lag: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose, rate and acceleration of a sampled set-point, ``lag`` seconds before its newest sample.

    The set-point is taken as the line through its samples, averaged over
    one period (what a machine that ramps to each new sample over the next
    period, as ``command_ramp`` does, follows): its rate is the line through
    the segment rates ``(s_k - s_k+1) / period`` placed at the segment
    middles ``k + 1/2``, its acceleration the line through the second
    differences ``(s_k - 2 s_k+1 + s_k+2) / period^2`` placed at ``k + 1``
    (k periods back from the newest sample, s_0), each held at its newest
    and oldest value outside that span. The pose is the line through the
    samples, carried on past the newest one at the newest rate.

    Args:
        samples: Set-point samples (n, 6), n >= 3, newest first, one period apart.
        period: Sample period, s.
        lag: How far back from the newest sample, s (negative: ahead of it).

    Returns:
        (q, q', q''), each (6,).
    """
    s = np.asarray(samples, dtype=float)
    if s.ndim != 2 or s.shape[1] != 6:
        raise ValueError(f"samples must be (n, 6), got {s.shape}")
    q, rate, accel = setpoint_weights(s.shape[0], period, lag) @ s
    return q, rate, accel
