"""The alignment controller's motion law, as pure functions (admittance).

An intention (translate along / rotate about a direction in P, with an excess
over its threshold) becomes a set-point velocity whose size grows with the
excess, bounded in speed and acceleration. The set-point pose integrates that
velocity and is kept inside the workspace box and the limb strokes; when the
intention ends the set-point decelerates to rest and holds.

The set-point velocity is kept in B: ``v`` (m/s) for the origin of P and
``omega`` (rad/s) for its rotation.
"""

import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.intention import Intention, Motion
from spft_drake.core.kinematics import (
    angle_rates_from_angular_velocity,
    angular_velocity_map,
    inverse_kinematics,
    rotation_matrix,
)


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
    """

    translation_gain: float = 2.5e-4
    rotation_gain: float = 2.0e-3
    max_speed: float = 0.02
    max_angular_speed: float = math.radians(2.0)
    max_acceleration: float = 0.05
    max_angular_acceleration: float = math.radians(5.0)
    stroke_margin: float = 0.002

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


def desired_velocity(intention: Intention, R_BP: np.ndarray, config: AdmittanceConfig) -> np.ndarray:
    """[v; omega] in B that the intention asks for, before acceleration limits."""
    out = np.zeros(6)
    if intention.motion is Motion.TRANSLATE:
        out[:3] = (R_BP @ intention.direction) * min(config.translation_gain * intention.excess, config.max_speed)
    elif intention.motion is Motion.ROTATE:
        out[3:] = (R_BP @ intention.direction) * min(config.rotation_gain * intention.excess, config.max_angular_speed)
    return out


def _limit_change(current: np.ndarray, target: np.ndarray, max_change: float) -> tuple[np.ndarray, bool]:
    d = target - current
    n = math.sqrt(float(d.dot(d)))  # what np.linalg.norm computes for a 1-D array, without its overhead
    if n <= max_change:
        return target.copy(), False
    return current + d * (max_change / n), True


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
    R = rotation_matrix(q[3:])
    target = desired_velocity(intention, R, config)
    speed_limited = intention.motion is not Motion.IDLE and (
        config.translation_gain * intention.excess > config.max_speed
        if intention.motion is Motion.TRANSLATE
        else config.rotation_gain * intention.excess > config.max_angular_speed
    )
    v, _ = _limit_change(velocity[:3], target[:3], config.max_acceleration * dt)
    w, _ = _limit_change(velocity[3:], target[3:], config.max_angular_acceleration * dt)
    # Integrate: translation directly, rotation through the Euler-angle rates
    # (E is far from singular at tilts of a few degrees).
    angle_rates = angle_rates_from_angular_velocity(q[3:], w)
    q_new = q.copy()
    q_new[:3] += v * dt
    q_new[3:] += angle_rates * dt
    lo, hi = geometry.pose_bounds()
    clipped = np.clip(q_new, lo, hi)
    hit_workspace = bool(np.any(clipped != q_new))
    if hit_workspace:
        # Stop the motion into the wall; keep the motion along it.
        rate = np.concatenate([v, angle_rates])
        rate[clipped != q_new] = 0.0
        v = rate[:3]
        w = angular_velocity_map(q[3:]) @ rate[3:]
        q_new = clipped
    lengths = inverse_kinematics(geometry, q_new)
    violation = _stroke_violation(geometry, lengths, config.stroke_margin)
    # Inside the strokes (the usual case) no step can be worse than the last
    # one, so the last pose's lengths are needed only outside them.
    if violation > 0.0:
        old_lengths = inverse_kinematics(geometry, q)
        if violation > _stroke_violation(geometry, old_lengths, config.stroke_margin):
            # Hold the last pose: this step would take a limb (further)
            # outside its stroke less the margin.
            return q.copy(), np.zeros(6), LimitFlags(speed_limited, hit_workspace, True), old_lengths
    return q_new, np.concatenate([v, w]), LimitFlags(speed_limited, hit_workspace, False), lengths


def _stroke_violation(geometry: PlatformGeometry, lengths: np.ndarray, margin: float) -> float:
    """How far (m) the worst limb is outside [min + margin, max - margin]; 0 inside."""
    lo, hi = geometry.stroke.min_length + margin, geometry.stroke.max_length - margin
    return float(max(0.0, lo - lengths.min(), lengths.max() - hi))
