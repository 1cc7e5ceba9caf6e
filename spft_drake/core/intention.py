"""Operator-intention logic (the paper's section 4.3, Fig. 13), as a pure function.

From the compensated external wrench [F; M] (in P), decide whether the
operator wants the component to translate (along F), rotate (about M) or
stay. Below the thresholds nothing moves: they sit above the measurement's
own scatter. Hysteresis keeps a push that hovers at the threshold from
toggling the motion on and off: a motion starts above ``threshold`` and ends
only below ``release_fraction * threshold``. When force and torque both
exceed their thresholds the one further beyond (relative to its threshold)
wins, and a running motion switches to the other only when that one leads by
the same hysteresis factor.

The time debounce belongs to the LeafSystem that calls this (it has a clock).
"""

import enum
import math
from dataclasses import dataclass

import numpy as np


class Motion(enum.IntEnum):
    """What the operator wants; an int so a Drake vector port can carry it."""

    IDLE = 0
    TRANSLATE = 1
    ROTATE = 2


@dataclass
class IntentionThresholds:
    """Thresholds of the intention logic.

    Attributes:
        force: Force magnitude that starts a translation, N (paper: 60 N).
        torque: Torque magnitude that starts a rotation, N·m (paper: 25 N·m).
        release_fraction: A motion ends when its magnitude falls below this
            fraction of its threshold, in (0, 1].
    """

    force: float = 60.0
    torque: float = 25.0
    release_fraction: float = 0.8

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raise ValueError naming the field when a value is out of range (call after YAML loading)."""
        for name in ("force", "torque"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"IntentionThresholds.{name} must be a positive finite number, got {v!r}")
        if not (0 < self.release_fraction <= 1):
            raise ValueError(f"IntentionThresholds.release_fraction must be in (0, 1], got {self.release_fraction!r}")


@dataclass(frozen=True)
class Intention:
    """The decision for one wrench sample.

    Attributes:
        motion: IDLE, TRANSLATE or ROTATE.
        direction: Unit vector in P along F (translate) or M (rotate); zeros
            when idle.
        magnitude: ``|F|`` in N (translate) or ``|M|`` in N·m (rotate); 0 when idle.
        excess: How far the magnitude is beyond the start threshold (>= 0),
            the quantity an admittance law turns into speed; 0 in the
            hysteresis band, so a fading push slows the platform to a stop.
    """

    motion: Motion
    direction: np.ndarray
    magnitude: float
    excess: float


def _frozen_zeros() -> np.ndarray:
    z = np.zeros(3)
    z.flags.writeable = False  # shared by every idle result: nobody may write into it
    return z


IDLE = Intention(Motion.IDLE, _frozen_zeros(), 0.0, 0.0)


def recognise_intention(
    wrench, previous: Motion = Motion.IDLE, thresholds: IntentionThresholds = IntentionThresholds()
) -> Intention:
    """Decide idle / translate / rotate from a compensated wrench.

    Args:
        wrench: [Fx, Fy, Fz, Mx, My, Mz] (N, N·m), external, in P.
        previous: The motion decided for the previous sample (hysteresis).
        thresholds: Start thresholds and release fraction.

    Returns:
        The intention. A non-finite wrench gives IDLE: never move on a sensor
        fault.
    """
    w = np.asarray(wrench, dtype=float)
    if w.shape != (6,):
        raise ValueError(f"wrench must have shape (6,), got {w.shape}")
    values = w.tolist()
    if not all(map(math.isfinite, values)):
        return IDLE
    decision = decide_one(values, Motion(previous), thresholds.force, thresholds.torque, thresholds.release_fraction)
    if decision is None:
        return IDLE
    motion, d0, d1, d2, magnitude, excess = decision
    return Intention(Motion(motion), np.array((d0, d1, d2)), magnitude, excess)


def decide_one(w: list, previous: int, force: float, torque: float, keep: float) -> tuple | None:
    """``recognise_intention`` on plain floats: (motion, d_x, d_y, d_z, magnitude, excess), None for idle.

    Args:
        w: The wrench, six finite floats (the caller checks).
        previous: The previous sample's motion, as its number.
        force, torque, keep: The thresholds and the release fraction.
    """
    # The per-sample path of a 200 Hz loop: no numpy (~1 us a call on 3-vectors) and no result object.
    f0, f1, f2, m0, m1, m2 = w
    f_mag, m_mag = math.sqrt(f0 * f0 + f1 * f1 + f2 * f2), math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
    # Magnitudes relative to their own thresholds, so N and N·m compare.
    rf, rm = f_mag / force, m_mag / torque
    if previous == _TRANSLATE and rf >= keep:
        motion = _ROTATE if (rm > 1.0 and rm * keep > rf) else _TRANSLATE
    elif previous == _ROTATE and rm >= keep:
        motion = _TRANSLATE if (rf > 1.0 and rf * keep > rm) else _ROTATE
    elif max(rf, rm) > 1.0:
        motion = _TRANSLATE if rf >= rm else _ROTATE
    else:
        return None
    if motion == _TRANSLATE:
        return motion, f0 / f_mag, f1 / f_mag, f2 / f_mag, f_mag, max(0.0, f_mag - force)
    return motion, m0 / m_mag, m1 / m_mag, m2 / m_mag, m_mag, max(0.0, m_mag - torque)


_TRANSLATE, _ROTATE = int(Motion.TRANSLATE), int(Motion.ROTATE)
