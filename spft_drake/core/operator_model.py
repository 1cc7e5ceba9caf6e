"""A simulated operator who aligns the component by hand (simulation only).

The operator wants the platform (and the component fixed to it) at a target
pose. Seeing the remaining error, they first push the component towards the
target position of a point of it (the *pivot*: where the platform turns; a
force through the operator point, so it carries no moment there), then twist
it about the remaining rotation axis (a pure couple), then let go. With the
pivot and the operator point at o1 this is the paper's operator, who pushes
with both hands so that the push carries no moment about o1. Two push laws:

``velocity_tracking`` (the default, ``push_step``): a person does not push a
fixed force; they push harder while the machine does not move and ease off
as it approaches, watching its speed. Per sample of period T, translating
(the twist is the same with the angles, the torques and their own figures):

- error ``e = |dp|`` and direction ``u = dp / e`` from the pose they see;
- the speed they want: ``v_d = clamp(e / approach_time, min_approach_speed,
  max_approach_speed)``: the remaining distance in ``approach_time``, not too
  fast, and not so slow that the last tenth of a millimetre takes forever;
- the speed they see towards the target: ``v_s = v_seen . u`` (``v_seen``
  their low-passed impression of the platform's velocity, from the poses
  they see, so as late as those; see ``seen_velocity``);
- the push magnitude, integrally: ``P <- clamp(P + T force_gain (v_d - v_s),
  0, max_force)``. Standing still, the push grows at ``force_gain v_d``:
  briskly far from the target, gently near it (a push that finds the
  machine's breakaway point in a hurry would overshoot the last tenth of a
  millimetre within the reaction delay); moving faster than wanted, it eases;
- the push is ``F = P u``; it starts at ``first_force`` (about the threshold
  a trained operator knows) each time they take hold;
- they let go of the push once the error is within ``position_tolerance``
  or the platform, at the velocity they see, is about to reach the target:
  ``dp . (dp - anticipation v_seen) <= 0`` (a person lets go just before
  the mark, knowing the machine carries on while they react), then twist
  the same way, then let go for good. While twisting they go back to
  pushing only if the position error has grown beyond ``regrip_factor``
  times its tolerance; once let go they take hold again only if an error is
  beyond ``regrip_factor`` times its tolerance both as it is and as
  extrapolated over ``anticipation`` (they do not chase a platform still
  gliding to the mark).

The integral law needs no knowledge of the machine: it finds the push at
which the platform moves as wanted, whatever the estimator's pose-dependent
error adds to the push it reads or the thresholds take away, because the
speed it watches is the truth.

``proportional`` (``operator_wrench``, memoryless): the push grows with the
error, is at least ``min_force`` / ``min_torque`` and at most ``max_force`` /
``max_torque``. Kept for comparison: with the reaction delay and the
estimator's error it overshoots or stalls.

Reaction delay, tremor and the clock live in the LeafSystem that calls this;
these functions are the decision for one sample.
"""

import enum
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.schema import choice, number

#: Names of the push laws (``OperatorConfig.push_law``).
VELOCITY_TRACKING = "velocity_tracking"
PROPORTIONAL = "proportional"
PUSH_LAWS = (VELOCITY_TRACKING, PROPORTIONAL)


@dataclass
class OperatorConfig:
    """How the simulated operator pushes.

    Attributes:
        push_law: ``"velocity_tracking"`` (``push_step``) or
            ``"proportional"`` (``operator_wrench``).
        max_force: Largest push, N.
        max_torque: Largest twist, N·m.
        min_force: Proportional law: push while any position error remains, N.
        min_torque: Proportional law: twist while any orientation error remains, N·m.
        force_per_metre: Proportional law: push per metre of position error, N/m.
        torque_per_radian: Proportional law: twist per radian of orientation error, N·m/rad.
        position_tolerance: Let go of the push below this error, m (both laws).
        orientation_tolerance: Let go of the twist below this error, rad (both laws).
        reaction_delay: The operator acts on what they saw this long ago, s.
        tremor_force: RMS tremor added to a push, N.
        tremor_torque: RMS tremor added to a twist, N·m.
        tremor_time_constant: Correlation time of the tremor, s.
        approach_time: Velocity tracking: the speed wanted is the remaining
            error over this time, s.
        max_approach_speed: Velocity tracking: fastest speed wanted, m/s.
        min_approach_speed: Velocity tracking: slowest speed wanted while
            pushing, m/s.
        max_approach_angular_speed: Velocity tracking: fastest angular speed
            wanted, rad/s.
        min_approach_angular_speed: Velocity tracking: slowest angular speed
            wanted while twisting, rad/s.
        first_force: Velocity tracking: push on taking hold, N.
        first_torque: Velocity tracking: twist on taking hold, N·m.
        force_gain: Velocity tracking: rate of change of the push per m/s of
            speed short of the wanted one, N/s per m/s.
        torque_gain: Velocity tracking: rate of change of the twist per rad/s
            of angular speed short of the wanted one, N·m/s per rad/s.
        speed_time_constant: Velocity tracking: time constant of the
            operator's impression of the platform's velocity (a first-order
            low-pass of what they see), s.
        anticipation: Velocity tracking: they let go once the platform,
            moving on at the velocity they see, would reach the target within
            this time (about the reaction delay: the machine carries on while
            they react), s.
        correction_fraction: Velocity tracking: for a correction (an error
            within ``correction_band`` tolerances) they take hold at this
            fraction of ``first_force`` / ``first_torque`` and ease up to the
            threshold: a correction of a few hundredths of a millimetre or a
            degree takes less time than the reaction delay at the speed of a
            push just past the threshold (whose reading the estimator's error
            moves by a newton or so), so a person creeps up on it.
        correction_band: Velocity tracking: an error within this many
            tolerances is a correction.
    """

    push_law: str = choice(VELOCITY_TRACKING, PUSH_LAWS)
    max_force: float = number(150.0, gt=0.0, le=1e4, unit="N")
    max_torque: float = number(40.0, gt=0.0, le=1e4, unit="N m")
    min_force: float = number(64.0, ge=0.0, le=1e4, unit="N")
    min_torque: float = number(27.0, ge=0.0, le=1e4, unit="N m")
    force_per_metre: float = number(4000.0, ge=0.0, le=1e7, unit="N/m")
    torque_per_radian: float = number(600.0, ge=0.0, le=1e7, unit="N m/rad")
    position_tolerance: float = number(0.04e-3, gt=0.0, le=0.1, unit="m")
    orientation_tolerance: float = number(math.radians(0.004), gt=0.0, le=0.5, unit="rad")
    reaction_delay: float = number(0.15, ge=0.0, le=10.0, unit="s")
    tremor_force: float = number(1.0, ge=0.0, le=1e3, unit="N")
    tremor_torque: float = number(0.3, ge=0.0, le=1e3, unit="N m")
    tremor_time_constant: float = number(0.05, ge=0.0, le=10.0, unit="s")
    approach_time: float = number(1.5, gt=0.0, le=600.0, unit="s")
    max_approach_speed: float = number(0.01, gt=0.0, le=1.0, unit="m/s")
    min_approach_speed: float = number(0.4e-3, gt=0.0, le=1.0, unit="m/s")
    max_approach_angular_speed: float = number(math.radians(1.0), gt=0.0, le=2.0, unit="rad/s")
    min_approach_angular_speed: float = number(math.radians(0.04), gt=0.0, le=2.0, unit="rad/s")
    first_force: float = number(60.0, ge=0.0, le=1e4, unit="N")
    first_torque: float = number(25.0, ge=0.0, le=1e4, unit="N m")
    force_gain: float = number(12000.0, gt=0.0, le=1e7, unit="N/s per m/s")
    torque_gain: float = number(1500.0, gt=0.0, le=1e7, unit="N m/s per rad/s")
    speed_time_constant: float = number(0.05, ge=0.0, le=10.0, unit="s")
    anticipation: float = number(0.17, ge=0.0, le=10.0, unit="s")
    correction_fraction: float = number(1.0, gt=0.0, le=1.0)
    correction_band: float = number(5.0, ge=1.0, le=1e4)

    def validate(self) -> None:
        """Raise ValueError naming the field when a value is out of range (call after YAML loading)."""
        if self.push_law not in PUSH_LAWS:
            raise ValueError(f"OperatorConfig.push_law must be one of {PUSH_LAWS}, got {self.push_law!r}")
        positive = (
            "max_force",
            "max_torque",
            "position_tolerance",
            "orientation_tolerance",
            "approach_time",
            "max_approach_speed",
            "min_approach_speed",
            "max_approach_angular_speed",
            "min_approach_angular_speed",
            "force_gain",
            "torque_gain",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"OperatorConfig.{name} must be a positive finite number, got {value!r}")
        for name in (
            "min_force",
            "min_torque",
            "force_per_metre",
            "torque_per_radian",
            "reaction_delay",
            "tremor_force",
            "tremor_torque",
            "tremor_time_constant",
            "first_force",
            "first_torque",
            "speed_time_constant",
            "anticipation",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"OperatorConfig.{name} must be finite and >= 0, got {value!r}")
        if self.min_approach_speed > self.max_approach_speed:
            raise ValueError("OperatorConfig.min_approach_speed must not exceed max_approach_speed")
        if self.min_approach_angular_speed > self.max_approach_angular_speed:
            raise ValueError("OperatorConfig.min_approach_angular_speed must not exceed max_approach_angular_speed")
        if self.first_force > self.max_force or self.first_torque > self.max_torque:
            raise ValueError("OperatorConfig.first_force / first_torque must not exceed max_force / max_torque")


class Phase(enum.IntEnum):
    """What the operator is doing (velocity tracking); an int so a Drake state can hold it."""

    GRIP = 0  # about to take hold: the next sample decides what comes first
    TRANSLATE = 1  # pushing towards the target position
    ROTATE = 2  # twisting about the remaining rotation
    ALIGNED = 3  # hands off: the job is done


@dataclass(frozen=True)
class PushState:
    """The operator's memory between samples (velocity tracking).

    Attributes:
        phase: What they are doing.
        force: Magnitude of the push, N (meaningful while translating).
        torque: Magnitude of the twist, N·m (meaningful while rotating).
    """

    phase: Phase = Phase.GRIP
    force: float = 0.0
    torque: float = 0.0


def pose_error(q, q_target, point=None) -> tuple[np.ndarray, np.ndarray]:
    """Remaining error from q to the target: (position error in B, m; rotation vector in B, rad).

    The position error is that of o1, or of ``point`` (in P, m) when given:
    ``(M_t + R_t c) - (M + R c)``.
    """
    q, q_target = np.asarray(q, dtype=float), np.asarray(q_target, dtype=float)
    R, R_target = rotation_matrix(q[3:]), rotation_matrix(q_target[3:])
    dp = q_target[:3] - q[:3]
    if point is not None:
        dp = dp + (R_target - R) @ np.asarray(point, dtype=float)
    # R_target = R_err R, with R_err expressed in B.
    return dp, _rotation_vector(R_target @ R.T)


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (axis times angle, rad) of a rotation matrix.

    Closed form below 120 degrees, where sin(angle) * axis (the skew part of R)
    is accurate: a tenth of the cost of scipy's Rotation, which an operator
    sampled at 1 kHz notices. scipy beyond, where the skew part loses the axis.
    """
    sx = 0.5 * (R[2, 1] - R[1, 2])
    sy = 0.5 * (R[0, 2] - R[2, 0])
    sz = 0.5 * (R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    if c < -0.5:
        return Rotation.from_matrix(R).as_rotvec()
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    # angle / sin(angle) -> 1 as the angle -> 0 (and 0 / 0 is no rotation).
    k = math.atan2(s, c) / s if s > 0.0 else 1.0
    return np.array([k * sx, k * sy, k * sz])


def _norm(v: np.ndarray) -> float:
    return math.sqrt(float(v.dot(v)))


def operator_wrench(q, q_target, config: OperatorConfig, point=None) -> tuple[np.ndarray, bool]:
    """The proportional law: the push [F; couple], in B, that the operator applies now.

    Args:
        q: Pose the operator sees (m, rad).
        q_target: Where they want it.
        config: How they push.
        point: The point whose position they bring to its target (the
            pivot), in P; None: o1.

    Returns:
        (wrench, aligned): aligned is True once both errors are within the
        tolerances, and the wrench is then zero (they let go).
    """
    dp, dr = pose_error(q, q_target, point)
    ep, er = _norm(dp), _norm(dr)
    wrench = np.zeros(6)
    if ep > config.position_tolerance:
        f = min(max(config.force_per_metre * ep, config.min_force), config.max_force)
        wrench[:3] = dp / ep * f
        return wrench, False
    if er > config.orientation_tolerance:
        m = min(max(config.torque_per_radian * er, config.min_torque), config.max_torque)
        wrench[3:] = dr / er * m
        return wrench, False
    return wrench, True


def seen_velocity(q_seen, q_seen_before, period: float) -> np.ndarray:
    """The platform's velocity [v; omega] in B between two poses seen ``period`` apart.

    ``v`` is the velocity of o1 (m/s), ``omega`` the angular velocity (rad/s,
    the rotation vector of ``R R_before^T`` over the period).
    """
    dp, dr = pose_error(q_seen_before, q_seen)
    return np.concatenate([dp, dr]) / period


def wanted_speed(error: float, approach_time: float, min_speed: float, max_speed: float) -> float:
    """``clamp(error / approach_time, min_speed, max_speed)``: the speed the operator wants."""
    return min(max(error / approach_time, min_speed), max_speed)


def update_push(push: float, wanted: float, seen: float, *, gain: float, max_push: float, period: float) -> float:
    """One sample of the integral push law: ``clamp(push + period * gain * (wanted - seen), 0, max_push)``.

    Args:
        push: Magnitude of the push now (N or N·m).
        wanted: Speed wanted towards the target (m/s or rad/s).
        seen: Speed seen towards the target (negative: away from it).
        gain: Rate of change of the push per unit of speed short of the wanted one.
        max_push: Upper bound of the push.
        period: Sample period, s.
    """
    return min(max(push + period * gain * (wanted - seen), 0.0), max_push)


def _reaches(error: np.ndarray, velocity: np.ndarray, lookahead: float) -> bool:
    """Whether moving at ``velocity`` for ``lookahead`` takes the error to or past zero (along itself)."""
    return float(error.dot(error - lookahead * velocity)) <= 0.0


def push_step(
    state: PushState,
    q_seen,
    velocity_seen,
    q_target,
    config: OperatorConfig,
    period: float,
    regrip_factor: float,
    point=None,
) -> tuple[PushState, np.ndarray]:
    """One sample of the velocity-tracking operator (see the module docstring).

    Args:
        state: The operator's memory from the last sample.
        q_seen: Pose the operator sees (m, rad).
        velocity_seen: Their impression of the platform's velocity [v; omega]
            in B (m/s, rad/s), ``v`` that of ``point`` (o1 if None).
        q_target: Where they want it.
        config: How they push.
        period: Time since the last sample, s.
        regrip_factor: Once let go (or while twisting, for the position) they
            take hold again only beyond this many tolerances of error.
        point: The point whose position they bring to its target (the
            pivot), in P; None: o1.

    Returns:
        (new state, [F; couple] in B: a push or a twist, zero when hands
        off). The operator considers the job done while ``state.phase`` is
        ALIGNED.
    """
    dp, dr = pose_error(q_seen, q_target, point)
    velocity_seen = np.asarray(velocity_seen, dtype=float)
    v, w = velocity_seen[:3], velocity_seen[3:]
    a = config.anticipation
    ep, er = _norm(dp), _norm(dr)
    tol_p, tol_r = config.position_tolerance, config.orientation_tolerance
    # Done once within the tolerance or about to reach the mark; taking hold
    # again only when an error is beyond the regrip band both as it is and as
    # it will be (they do not chase a platform still gliding to the mark).
    done_p = ep <= tol_p or _reaches(dp, v, a)
    done_r = er <= tol_r or _reaches(dr, w, a)
    off_p = ep > regrip_factor * tol_p and _norm(dp - a * v) > regrip_factor * tol_p
    off_r = er > regrip_factor * tol_r and _norm(dr - a * w) > regrip_factor * tol_r
    phase, force, torque = state.phase, state.force, state.torque

    if phase is Phase.ALIGNED and (off_p or off_r):
        phase = Phase.GRIP
    # Corrections are eased into.
    band, ease = config.correction_band, config.correction_fraction
    first_force = config.first_force * (ease if ep <= band * tol_p else 1.0)
    first_torque = config.first_torque * (ease if er <= band * tol_r else 1.0)
    if phase is Phase.GRIP:
        if ep > tol_p:
            phase, force = Phase.TRANSLATE, first_force
        elif er > tol_r:
            phase, torque = Phase.ROTATE, first_torque
        else:
            phase = Phase.ALIGNED
    if phase is Phase.TRANSLATE and done_p:
        if er > tol_r:
            phase, torque = Phase.ROTATE, first_torque
        else:
            phase = Phase.ALIGNED
    elif phase is Phase.ROTATE:
        if off_p:
            phase, force = Phase.TRANSLATE, first_force
        elif done_r:
            phase = Phase.ALIGNED

    wrench = np.zeros(6)
    if phase is Phase.TRANSLATE:
        u = dp / ep
        force = update_push(
            force,
            wanted_speed(ep, config.approach_time, config.min_approach_speed, config.max_approach_speed),
            float(v.dot(u)),
            gain=config.force_gain,
            max_push=config.max_force,
            period=period,
        )
        wrench[:3] = force * u
    elif phase is Phase.ROTATE:
        u = dr / er
        torque = update_push(
            torque,
            wanted_speed(
                er, config.approach_time, config.min_approach_angular_speed, config.max_approach_angular_speed
            ),
            float(w.dot(u)),
            gain=config.torque_gain,
            max_push=config.max_torque,
            period=period,
        )
        wrench[3:] = torque * u
    return PushState(phase, force, torque), wrench
