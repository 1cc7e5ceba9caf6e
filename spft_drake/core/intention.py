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
    if not np.all(np.isfinite(w)):
        return IDLE
    F, M = w[:3], w[3:]
    f_mag, m_mag = float(np.linalg.norm(F)), float(np.linalg.norm(M))
    # Magnitudes relative to their own thresholds, so N and N·m compare.
    rf, rm = f_mag / thresholds.force, m_mag / thresholds.torque
    keep = thresholds.release_fraction
    previous = Motion(previous)
    if previous is Motion.TRANSLATE and rf >= keep:
        motion = Motion.ROTATE if (rm > 1.0 and rm * keep > rf) else Motion.TRANSLATE
    elif previous is Motion.ROTATE and rm >= keep:
        motion = Motion.TRANSLATE if (rf > 1.0 and rf * keep > rm) else Motion.ROTATE
    elif max(rf, rm) > 1.0:
        motion = Motion.TRANSLATE if rf >= rm else Motion.ROTATE
    else:
        return IDLE
    if motion is Motion.TRANSLATE:
        return Intention(motion, F / f_mag, f_mag, max(0.0, f_mag - thresholds.force))
    return Intention(motion, M / m_mag, m_mag, max(0.0, m_mag - thresholds.torque))
