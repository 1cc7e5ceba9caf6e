"""Intention recognition as a LeafSystem: external wrench -> idle / translate / rotate.

The decision per sample is ``spft_drake.core.intention.recognise_intention``
(thresholds and hysteresis); this system adds the clock: a time debounce, so a
push that hovers at a threshold does not make the motion chatter.

The wrench is judged at the *operator point* p (in P; the handle by default
in a scenario): ``M_p = M_o1 - p x F``. A hand pushing through the handle
then reads as the translation it is, whatever its lever about o1, and a
couple as a rotation. The paper judges it at o1 (p = 0, this system's
default).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem

from spft_drake.core.intention import Intention, IntentionThresholds, Motion, decide_one
from spft_drake.schema import number

#: Layout of the ``intention`` output port.
INTENTION_MOTION = 0  # Motion as a number: 0 idle, 1 translate, 2 rotate
INTENTION_DIRECTION = slice(1, 4)  # unit vector in P along F (translate) or M (rotate); zeros when idle
INTENTION_MAGNITUDE = 4  # |F| (N) or |M| (N·m) of the motion held; 0 when idle
INTENTION_EXCESS = 5  # magnitude beyond the start threshold, >= 0
INTENTION_SIZE = 6

# Layout of the debounce state group: the motion waiting to take over, and
# for how many consecutive samples recognise_intention has asked for it.
_PENDING_MOTION = 0
_PENDING_COUNT = 1

_DEFAULT_THRESHOLDS = IntentionThresholds()


def intention_to_vector(intention: Intention) -> np.ndarray:
    """An Intention in the layout of the ``intention`` port."""
    v = np.zeros(INTENTION_SIZE)
    v[INTENTION_MOTION] = int(intention.motion)
    v[INTENTION_DIRECTION] = intention.direction
    v[INTENTION_MAGNITUDE] = intention.magnitude
    v[INTENTION_EXCESS] = intention.excess
    return v


def intention_from_vector(v) -> Intention:
    """The ``intention`` port's value as an Intention."""
    v = np.asarray(v, dtype=float)
    return Intention(
        Motion(int(round(v[INTENTION_MOTION]))),
        v[INTENTION_DIRECTION].copy(),
        float(v[INTENTION_MAGNITUDE]),
        float(v[INTENTION_EXCESS]),
    )


@dataclass
class IntentionRecognitionConfig:
    """Numbers of the intention recognition system.

    Attributes:
        sample_period: Period of the decision, s.
        debounce_time: A change of motion takes effect only once asked for
            by every sample over this long, s (rounded up to whole samples;
            0 switches on the first sample). A non-finite wrench (sensor
            fault) goes to idle at once.
        force_threshold: Force magnitude that starts a translation, N.
        torque_threshold: Torque magnitude that starts a rotation, N·m.
        release_fraction: A motion ends below this fraction of its threshold.
        filter_time_constant: First-order low-pass applied to the wrench
            before deciding, s (0: none). Load-cell noise through G is
            ~5-14 N per sample; unfiltered, its rectified part would turn
            into speed in the admittance law even while the true push sits
            in the hysteresis band. 50 ms cuts it ~10x at 1 kHz.
    """

    sample_period: float = number(1e-3, gt=0.0, le=1.0, unit="s")
    debounce_time: float = number(0.02, ge=0.0, le=10.0, unit="s")
    force_threshold: float = number(_DEFAULT_THRESHOLDS.force, gt=0.0, le=1e5, unit="N")
    torque_threshold: float = number(_DEFAULT_THRESHOLDS.torque, gt=0.0, le=1e5, unit="N m")
    release_fraction: float = number(_DEFAULT_THRESHOLDS.release_fraction, gt=0.0, le=1.0)
    filter_time_constant: float = number(0.0, ge=0.0, le=10.0, unit="s")

    def thresholds(self) -> IntentionThresholds:
        """The core's thresholds (validated there)."""
        return IntentionThresholds(self.force_threshold, self.torque_threshold, self.release_fraction)


class IntentionRecognitionSystem(LeafSystem):
    """What the operator wants, from the compensated external wrench (the paper's 4.3).

    .. pydrake_system::

        name: IntentionRecognitionSystem
        input_ports:
        - external_wrench
        output_ports:
        - intention

    ``external_wrench`` (6) is [F; M] (N, N·m) at o1 in P, gravity
    compensated; it is judged as [F; M - p x F] at ``operator_point`` p.
    ``intention`` (6) is [motion, direction (3), magnitude, excess]; see the
    ``INTENTION_*`` constants and ``intention_from_vector``: a rotation's
    direction is that of the moment about p.

    Every ``config.sample_period`` a periodic discrete update asks
    ``recognise_intention`` for a decision, with the motion held as its
    hysteresis memory. The held motion changes only when the same new
    motion has been asked for by ``ceil(debounce_time / sample_period)``
    consecutive samples (at least one). Meanwhile the output keeps the held
    motion, with direction and magnitude of this sample's F (translate) or M
    (rotate) and an excess beyond its threshold that is usually 0 by then;
    idle stays all zeros. A non-finite wrench gives idle at once. The output
    is the state, so it lags the input by one sample. With
    ``filter_time_constant`` > 0 the decision sees the low-passed wrench
    (kept in state; reset to zero by a non-finite sample).
    """

    def __init__(self, config: IntentionRecognitionConfig | None = None, *, operator_point=None):
        """Builds the system.

        Args:
            config: Sample period, debounce time and thresholds; defaults if None.
            operator_point: Where the wrench is judged, in P (3,), m; None or
                zeros: o1 (the wrench as it comes, bit for bit).

        Raises:
            ValueError: on a bad period, debounce, filter or operator point.
        """
        super().__init__()
        config = IntentionRecognitionConfig() if config is None else config
        point = np.zeros(3) if operator_point is None else np.asarray(operator_point, dtype=float)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"operator_point must be 3 finite numbers (m, in P), got {operator_point!r}")
        self._operator_point = point
        self._point = tuple(point.tolist()) if point.any() else None
        if not (math.isfinite(config.sample_period) and config.sample_period > 0):
            raise ValueError(f"sample_period must be positive and finite, got {config.sample_period!r}")
        if not (math.isfinite(config.debounce_time) and config.debounce_time >= 0):
            raise ValueError(f"debounce_time must be finite and >= 0, got {config.debounce_time!r}")
        self._config = config
        self._thresholds = config.thresholds()
        # The 1e-9 keeps 0.02 / 0.001 = 20.000000000000004 at 20 samples.
        self._debounce_samples = max(1, math.ceil(config.debounce_time / config.sample_period - 1e-9))
        tau = config.filter_time_constant
        if not (math.isfinite(tau) and tau >= 0):
            raise ValueError(f"filter_time_constant must be finite and >= 0, got {tau!r}")
        # Exact discretisation of the first-order filter at the sample period.
        self._filter_gain = 1.0 if tau == 0 else -math.expm1(-config.sample_period / tau)

        self._wrench_port = self.DeclareVectorInputPort("external_wrench", 6)
        self._intention_index = self.DeclareDiscreteState(INTENTION_SIZE)
        self._pending_index = self.DeclareDiscreteState(2)
        self._filtered_index = self.DeclareDiscreteState(6)
        self._intention_port = self.DeclareStateOutputPort("intention", self._intention_index)
        self.DeclarePeriodicDiscreteUpdateEvent(config.sample_period, 0.0, self._UpdateIntention)
        self.set_name("intention_recognition")

    @property
    def config(self) -> IntentionRecognitionConfig:
        return self._config

    @property
    def thresholds(self) -> IntentionThresholds:
        return self._thresholds

    @property
    def operator_point(self) -> np.ndarray:
        """Where the wrench is judged, in P, m."""
        return self._operator_point.copy()

    @property
    def debounce_samples(self) -> int:
        """Consecutive samples a new motion must be asked for before it takes over."""
        return self._debounce_samples

    def _UpdateIntention(self, context, discrete_state):
        # Plain floats throughout: a 200 Hz callback, where each small numpy call costs ~1 us.
        state = context.get_discrete_state()
        wrench = self._wrench_port.Eval(context).tolist()
        if self._point is not None:
            wrench = _about_point(wrench, self._point)
        finite = all(map(math.isfinite, wrench))
        if self._filter_gain != 1.0:
            if finite:
                gain, previous = self._filter_gain, state.value(self._filtered_index).tolist()
                wrench = [p + gain * (r - p) for p, r in zip(previous, wrench, strict=True)]
                discrete_state.set_value(self._filtered_index, np.array(wrench))
                finite = all(map(math.isfinite, wrench))
            else:
                # A sensor fault: idle now (below), and start the filter afresh from zero.
                discrete_state.set_value(self._filtered_index, _ZEROS)
        held = int(state.value(self._intention_index)[INTENTION_MOTION])
        if held not in _MOTIONS:
            Motion(held)  # raises: the state holds no motion
        t = self._thresholds
        decision = decide_one(wrench, held, t.force, t.torque, t.release_fraction) if finite else None
        pending, count = held, 0
        motion = _IDLE if decision is None else decision[0]
        # A non-finite wrench (sensor fault) stops at once: no debounce.
        if motion != held and finite:
            last = state.value(self._pending_index).tolist()
            count = last[_PENDING_COUNT] + 1 if last[_PENDING_MOTION] == motion else 1
            pending = motion
            if count < self._debounce_samples:
                decision = self._hold(held, wrench)
            else:
                count = 0
        intention = _ZERO_INTENTION if decision is None else [float(decision[0]), *decision[1:]]
        discrete_state.set_value(self._intention_index, np.array(intention))
        discrete_state.set_value(self._pending_index, np.array((float(pending), float(count))))

    def _hold(self, motion: int, wrench: list) -> tuple | None:
        """The held motion, described from this sample's wrench (``decide_one``'s tuple, None for idle)."""
        if motion == _IDLE:
            return None
        if motion == Motion.TRANSLATE:
            v0, v1, v2 = wrench[:3]
            threshold = self._thresholds.force
        else:
            v0, v1, v2 = wrench[3:]
            threshold = self._thresholds.torque
        magnitude = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if magnitude > 0:
            return motion, v0 / magnitude, v1 / magnitude, v2 / magnitude, magnitude, max(0.0, magnitude - threshold)
        return motion, 0.0, 0.0, 0.0, magnitude, max(0.0, magnitude - threshold)


_IDLE = int(Motion.IDLE)
_MOTIONS = frozenset(int(m) for m in Motion)
_ZEROS = np.zeros(6)
_ZERO_INTENTION = [0.0] * INTENTION_SIZE


def _about_point(w: list, p: tuple) -> list:
    """[F; M - p x F] on floats (``core.wrench.wrench_about_point`` for one sample)."""
    f0, f1, f2, m0, m1, m2 = w
    p0, p1, p2 = p
    return [f0, f1, f2, m0 - (p1 * f2 - p2 * f1), m1 - (p2 * f0 - p0 * f2), m2 - (p0 * f1 - p1 * f0)]
