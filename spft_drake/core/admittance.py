"""The alignment controller's motion law, as pure functions (admittance).

An intention (translate along / rotate about a direction in P, with an excess
over its threshold) becomes a set-point velocity whose size grows with the
excess, bounded in speed and acceleration. The set-point pose integrates that
velocity and is kept inside the workspace box and the limb strokes; when the
intention ends the set-point decelerates to rest and holds.

The set-point velocity is kept in B: ``v`` (m/s) for the origin of P and
``omega`` (rad/s) for its rotation. A *pivot* c (a point of the component,
in P) may take o1's place: the intention then asks for the pivot's velocity
(a translation moves it along the push, a rotation leaves it where it is),
the speed and acceleration limits hold at the pivot, and o1 follows,
``v = v_c + omega x (o1 - c)``. The walls hold for the whole platform.
"""

import math
import struct
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.intention import Intention, Motion
from spft_drake.core.kinematics import (
    inverse_kinematics,
)
from spft_drake.schema import number


@dataclass
class AdmittanceConfig:
    """Gains and limits of the admittance law.

    Attributes:
        translation_gain: Set-point speed per newton of excess force, m/(s·N).
        rotation_gain: Set-point angular speed per N·m of excess torque, rad/(s·N·m).
        max_speed: Speed limit of the set-point, m/s.
        max_angular_speed: Angular speed limit, rad/s.
        max_acceleration: Acceleration limit, m/s^2.
        max_angular_acceleration: Angular acceleration limit, rad/s^2.
        stroke_margin: The set-point keeps every limb this far inside its
            stroke limits, m.
        stop_deceleration: Deceleration of a protective stop, and of the
            approach to a workspace or stroke wall, m/s^2: 2 m/s^2 (40 times
            ``max_acceleration``) stops 20 mm/s in 10 ms.
        stop_angular_deceleration: The same for rotation, rad/s^2: 4 rad/s^2
            (46 times ``max_angular_acceleration``) stops 2 deg/s in 10 ms.
    """

    translation_gain: float = number(2.5e-4, gt=0.0, le=1.0, unit="m/s per N")
    rotation_gain: float = number(2.0e-3, gt=0.0, le=10.0, unit="rad/s per N m")
    max_speed: float = number(0.02, gt=0.0, le=1.0, unit="m/s")
    max_angular_speed: float = number(math.radians(2.0), gt=0.0, le=2.0, unit="rad/s")
    max_acceleration: float = number(0.05, gt=0.0, le=10.0, unit="m/s^2")
    max_angular_acceleration: float = number(math.radians(5.0), gt=0.0, le=20.0, unit="rad/s^2")
    stroke_margin: float = number(0.002, gt=0.0, le=0.1, unit="m")
    stop_deceleration: float = number(2.0, gt=0.0, le=100.0, unit="m/s^2")
    stop_angular_deceleration: float = number(4.0, gt=0.0, le=200.0, unit="rad/s^2")

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the field when a value is out of range (call after YAML loading)."""
        for name, value in vars(self).items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"AdmittanceConfig.{name} must be a positive finite number, got {value!r}")


@dataclass(frozen=True)
class LimitFlags:
    """Which limits the last step hit (for status outputs and reports)."""

    speed: bool = False
    workspace: bool = False
    stroke: bool = False

    def as_vector(self) -> np.ndarray:
        return np.array([self.speed, self.workspace, self.stroke], dtype=float)


def admittance_step(
    geometry: PlatformGeometry,
    q: np.ndarray,
    velocity: np.ndarray,
    intention: Intention,
    dt: float,
    config: AdmittanceConfig,
) -> tuple[np.ndarray, np.ndarray, LimitFlags]:
    """Advance the set-point by one period.

    Args:
        geometry: The platform (workspace and stroke limits).
        q: Set-point pose (6,).
        velocity: Set-point velocity [v; omega] in B (6,).
        intention: What the operator wants now.
        dt: Period, s.
        config: Gains and limits.

    Returns:
        (new pose, new velocity, flags). The pose never leaves the workspace
        box or the strokes (less the margin); a velocity component that would
        take it out is zeroed.
    """
    q_new, v_new, flags, _ = admittance_step_with_lengths(geometry, q, velocity, intention, dt, config)
    return q_new, v_new, flags


def admittance_step_with_lengths(
    geometry: PlatformGeometry,
    q: np.ndarray,
    velocity: np.ndarray,
    intention: Intention,
    dt: float,
    config: AdmittanceConfig,
) -> tuple[np.ndarray, np.ndarray, LimitFlags, np.ndarray]:
    """``admittance_step`` that also returns the limb lengths of the new pose.

    The stroke check computes them anyway, so a controller that commands
    them (``inverse_kinematics(geometry, new pose)``) need not again.

    Returns:
        (new pose, new velocity, flags, limb lengths of the new pose, m).
    """
    q = np.asarray(q, dtype=float)
    motion = int(intention.motion)
    direction = intention.direction.tolist() if motion else None
    q_new, v_new, flags, lengths = AdmittanceStepper(geometry, dt, config).step(
        q, np.asarray(velocity, dtype=float).tolist(), motion, direction, float(intention.excess)
    )
    return q_new, v_new, LimitFlags(*flags), lengths


class AdmittanceStepper:
    """``admittance_step_with_lengths`` for one geometry and period, in plain float arithmetic.

    The same law, step for step, for a controller that calls it every
    millisecond: at this size each small numpy call costs about a microsecond
    whatever it does, so the motion law is written out on floats and only the
    limb lengths are ``inverse_kinematics`` itself. ``admittance_step`` and
    ``admittance_step_with_lengths`` are this, so all three agree exactly.

    The products of the rotation (``A R^T`` for the lengths, ``R c`` for a
    pivot) are kept for the last angles, bit pattern for bit pattern: the
    set-point turns seldom, and each costs microseconds of numpy.
    """

    def __init__(self, geometry: PlatformGeometry, dt: float, config: AdmittanceConfig, *, stopping: bool = False):
        """For one geometry, period and config.

        Args:
            geometry: The platform (workspace box, strokes).
            dt: The period, s.
            config: Gains and limits.
            stopping: A protective stop's stepper: its acceleration limits are
                the stop decelerations (it is stepped idle, to rest).
        """
        lo, hi = geometry.pose_bounds()
        self._lo = [float(v) for v in lo]
        self._hi = [float(v) for v in hi]
        self._dt = float(dt)
        self._tg, self._rg = float(config.translation_gain), float(config.rotation_gain)
        self._vmax, self._wmax = float(config.max_speed), float(config.max_angular_speed)
        accel = config.stop_deceleration if stopping else config.max_acceleration
        angular = config.stop_angular_deceleration if stopping else config.max_angular_acceleration
        self._dv = float(accel) * self._dt
        self._dw = float(angular) * self._dt
        # Walls are approached at the stop decelerations: per pose coordinate (m, rad).
        self._brake = [float(config.stop_deceleration)] * 3 + [float(config.stop_angular_deceleration)] * 3
        self._smin = float(geometry.stroke.min_length + config.stroke_margin)
        self._smax = float(geometry.stroke.max_length - config.stroke_margin)
        # A limb this close to its (margin) stroke limit may need braking: the distance the fastest
        # limb the caps allow takes to stop, plus one step of it.
        self._lever = float(np.max(np.linalg.norm(geometry.A, axis=1)))
        self._limb_brake = float(config.stop_deceleration)
        self._stroke_zone = self._zone(0.0)
        self._geometry = geometry
        self._A, self._B = geometry.A, geometry.B
        self._rotation_key = self._centre_key = None
        self._rotation_value = self._centre_value = None

    def _zone(self, reach: float) -> float:
        """How close to a stroke limit a limb may need braking, turning about a point ``reach`` from o1, m.

        The distance the fastest limb the caps allow takes to stop, plus one
        step of it: a limb at A_i moves at most ``max_speed + max_angular_speed
        |A_i - c|``, and ``|A_i - c| <= |A_i| + |c|``.
        """
        limb_speed = self._vmax + self._wmax * (self._lever + reach)
        return limb_speed * limb_speed / (2.0 * self._limb_brake) + 2.0 * limb_speed * self._dt

    def _rotated_joints(self, a: float, b: float, c: float) -> np.ndarray:
        """``A R^T`` (6 x 3): the platform joints turned into B, for the last angles asked."""
        key = _PACK3(a, b, c)
        if key != self._rotation_key:
            self._rotation_key, self._rotation_value = key, self._A @ _rotation(a, b, c).T
        return self._rotation_value

    def _centre_in_b(self, a: float, b: float, c: float, centre) -> tuple[float, float, float]:
        """R c: the point ``centre`` of P (three floats) from o1, in B, for the last angles and centre asked."""
        c0, c1, c2 = centre
        key = _PACK6(a, b, c, c0, c1, c2)
        if key != self._centre_key:
            r = _rotation(a, b, c) @ np.asarray(centre, dtype=float)
            self._centre_key, self._centre_value = key, tuple(r.tolist())
        return self._centre_value

    def _lengths(self, q) -> list[float]:
        """``inverse_kinematics(geometry, q)`` of six floats, as six floats: its numpy operations, ``A R^T`` kept."""
        L = self._rotated_joints(q[3], q[4], q[5]) + np.subtract(q[:3], self._B)
        return np.sqrt(np.einsum("...ij,...ij->...i", L, L)).tolist()

    def _violation(self, values: list[float]) -> float:
        return max(0.0, self._smin - min(values), max(values) - self._smax)

    def step(self, q: np.ndarray, velocity, motion: int, direction, excess: float, pivot=None):
        """One period of the law.

        Args:
            q: Set-point pose (6,).
            velocity: Set-point velocity [v; omega] in B, 6 floats.
            motion: ``int(Motion)``.
            direction: Unit vector in P (3 floats); ignored when idle.
            excess: Push beyond its threshold; ignored when idle.
            pivot: The point the component turns about and whose speed the
                law sets, in P (3 floats, m); None: o1 (the paper's law).

        Returns:
            (new pose (6,) array, new velocity (6,) array, (speed, workspace,
            stroke) flags, limb lengths of the new pose (6,) array).
        """
        q = _pose_floats(q)
        a, b, c = q[3:]
        t0 = t1 = t2 = u0 = u1 = u2 = 0.0
        speed_limited = False
        if motion == Motion.TRANSLATE or motion == Motion.ROTATE:
            ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
            cc, sc = math.cos(c), math.sin(c)
            d0, d1, d2 = direction
            # R d, R = Rz(a) Ry(b) Rx(c) as in rotation_matrix().
            r0 = ca * cb * d0 + (ca * sb * sc - sa * cc) * d1 + (ca * sb * cc + sa * sc) * d2
            r1 = sa * cb * d0 + (sa * sb * sc + ca * cc) * d1 + (sa * sb * cc - ca * sc) * d2
            r2 = -sb * d0 + cb * sc * d1 + cb * cc * d2
            if motion == Motion.TRANSLATE:
                ask = self._tg * excess
                s = min(ask, self._vmax)
                speed_limited = ask > self._vmax
                t0, t1, t2 = r0 * s, r1 * s, r2 * s
            else:
                ask = self._rg * excess
                s = min(ask, self._wmax)
                speed_limited = ask > self._wmax
                u0, u1, u2 = r0 * s, r1 * s, r2 * s
        if pivot is None:
            return self._advance(q, velocity, (t0, t1, t2, u0, u1, u2), speed_limited)
        return self._about_centre(q, velocity, (t0, t1, t2, u0, u1, u2), pivot, speed_limited)

    def step_twist(self, q: np.ndarray, velocity, twist, centre=None):
        """One period of the law towards a set-point velocity asked for directly (e.g. by the docking law).

        Args:
            q: Set-point pose (6,).
            velocity: Set-point velocity [v; omega] in B, 6 floats.
            twist: The velocity wanted, [v; omega] in B, 6 floats (m/s, rad/s):
                ``v`` of the point ``centre``; capped at the speed limits,
                reached at the acceleration limits, inside the box and the
                strokes as ``step``.
            centre: The point whose velocity ``v`` is, in P (3 floats, m);
                None: o1. The acceleration limits apply to that point's
                velocity and to omega, and o1's velocity follows from both, so
                that a turn about the centre stays one while omega is still
                gathering speed.

        Returns:
            As ``step``.
        """
        q = _pose_floats(q)
        t0, t1, t2, u0, u1, u2 = twist
        speed_limited = False
        s = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        if s > self._vmax:
            k = self._vmax / s
            t0, t1, t2, speed_limited = t0 * k, t1 * k, t2 * k, True
        s = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        if s > self._wmax:
            k = self._wmax / s
            u0, u1, u2, speed_limited = u0 * k, u1 * k, u2 * k, True
        if centre is None:
            return self._advance(q, velocity, (t0, t1, t2, u0, u1, u2), speed_limited)
        return self._about_centre(q, velocity, (t0, t1, t2, u0, u1, u2), centre, speed_limited)

    def _about_centre(self, q, velocity, target, centre, speed_limited: bool):
        """``_advance`` towards ``target`` = [v of ``centre`` (P); omega] (B), the acceleration limits at the centre."""
        t0, t1, t2, u0, u1, u2 = target
        r0, r1, r2 = self._centre_in_b(q[3], q[4], q[5], centre)  # the centre from o1, in B
        v0, v1, v2, w0, w1, w2 = velocity
        # The centre's velocity now: v + omega x r.
        c0, c1, c2 = v0 + w1 * r2 - w2 * r1, v1 + w2 * r0 - w0 * r2, v2 + w0 * r1 - w1 * r0
        c0, c1, c2 = _limit_change3(c0, c1, c2, t0, t1, t2, self._dv)
        w0, w1, w2 = _limit_change3(w0, w1, w2, u0, u1, u2, self._dw)
        # o1's velocity from the centre's and omega: v = v_c - omega x r.
        v0, v1, v2 = c0 - (w1 * r2 - w2 * r1), c1 - (w2 * r0 - w0 * r2), c2 - (w0 * r1 - w1 * r0)
        velocity = (v0, v1, v2, w0, w1, w2)
        reach = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        return self._advance(q, velocity, velocity, speed_limited, zone=self._zone(reach))

    def _advance(self, q_list, velocity, target, speed_limited: bool, zone: float | None = None):
        """The rest of a step: reach ``target`` [v; omega] (B) at the acceleration limits, keep inside the walls.

        ``q_list``: the pose, six floats. ``zone``: how near a stroke limit
        the limbs are checked for braking (``_zone``); None: for turns about o1.
        """
        _, _, _, a, b, c = q_list
        v0, v1, v2, w0, w1, w2 = velocity
        t0, t1, t2, u0, u1, u2 = target
        ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
        v0, v1, v2 = _limit_change3(v0, v1, v2, t0, t1, t2, self._dv)
        w0, w1, w2 = _limit_change3(w0, w1, w2, u0, u1, u2, self._dw)
        # angle_rates_from_angular_velocity, written out.
        gamma_rate = (ca * w0 + sa * w1) / cb
        rates = [v0, v1, v2, w2 + sb * gamma_rate, ca * w1 - sa * w0, gamma_rate]
        dt = self._dt
        # Approach each wall of the box no faster than the stop deceleration can stop at it.
        braked = False
        for i, r in enumerate(rates):
            if r:
                distance = self._hi[i] - q_list[i] if r > 0 else q_list[i] - self._lo[i]
                cap = _braking_rate(max(distance, 0.0), self._brake[i], dt)
                if abs(r) > cap:
                    rates[i] = math.copysign(cap, r)
                    braked = True
        new = [qi + ri * dt for qi, ri in zip(q_list, rates, strict=True)]
        clipped = [min(max(v, lo), hi) for v, lo, hi in zip(new, self._lo, self._hi, strict=True)]
        hit_workspace = braked or clipped != new
        if hit_workspace:
            # Stop the motion into the wall; keep the motion along it.
            rates = [0.0 if cl != nw else r for cl, nw, r in zip(clipped, new, rates, strict=True)]
        values = self._lengths(clipped)
        stroke_braked = False
        zone = self._stroke_zone if zone is None else zone
        if min(values) - self._smin < zone or self._smax - max(values) < zone:
            # Near a stroke limit: scale the step so that no limb approaches it faster than it can stop.
            old_lengths = self._lengths(q_list)
            scale = 1.0
            for before, after in zip(old_lengths, values, strict=True):
                rate = (after - before) / dt
                if rate:
                    distance = self._smax - before if rate > 0 else before - self._smin
                    cap = _braking_rate(max(distance, 0.0), self._limb_brake, dt)
                    if abs(rate) > cap:
                        scale = min(scale, cap / abs(rate))
            if scale < 1.0:
                stroke_braked = True
                rates = [r * scale for r in rates]
                clipped = [
                    min(max(qi + ri * dt, lo), hi)
                    for qi, ri, lo, hi in zip(q_list, rates, self._lo, self._hi, strict=True)
                ]
                values = self._lengths(clipped)
        if hit_workspace or stroke_braked:
            v0, v1, v2 = rates[:3]
            ar, br, gr = rates[3:]
            # angular_velocity_map(q[3:]) @ rates.
            w0 = -sa * br + ca * cb * gr
            w1 = ca * br + sa * cb * gr
            w2 = ar - sb * gr
        violation = self._violation(values)
        if violation > 0.0:
            q = np.array(q_list)
            old_lengths = inverse_kinematics(self._geometry, q)
            if violation > self._violation(old_lengths.tolist()):
                return q, np.zeros(6), (speed_limited, hit_workspace, True), old_lengths
        return (
            np.array(clipped),
            np.array((v0, v1, v2, w0, w1, w2)),
            (speed_limited, hit_workspace, stroke_braked),
            np.array(values),
        )


_PACK3 = struct.Struct("3d").pack  # a cache key: the bit patterns (-0.0 and 0.0 give different R)
_PACK6 = struct.Struct("6d").pack


def _pose_floats(q) -> list[float]:
    return q.tolist() if isinstance(q, np.ndarray) else [float(v) for v in q]


def _rotation(a: float, b: float, c: float) -> np.ndarray:
    """R = Rz(a) Ry(b) Rx(c), as ``core.kinematics.rotation_matrix``."""
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    return np.array(
        [
            [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
            [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
            [-sb, cb * sc, cb * cc],
        ]
    )


def _braking_rate(distance: float, deceleration: float, dt: float) -> float:
    """The fastest rate r that can still stop within ``distance`` at ``deceleration`` after one step of r dt.

    Solves ``r dt + r^2 / (2 a) = distance``: never past the wall, and the
    cap shrinks by about ``a dt`` per step on the way in.
    """
    return deceleration * (math.sqrt(dt * dt + 2.0 * distance / deceleration) - dt)


def _limit_change3(c0, c1, c2, t0, t1, t2, max_change):
    """Move (c0, c1, c2) towards (t0, t1, t2) by at most max_change (Euclidean)."""
    d0, d1, d2 = t0 - c0, t1 - c1, t2 - c2
    n = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    if n <= max_change:
        return t0, t1, t2
    k = max_change / n
    return c0 + d0 * k, c1 + d1 * k, c2 + d2 * k
