"""A simulated operator who aligns the component by hand (simulation only).

SIMULATION ONLY: the operator watches the true pose of the platform (the
station's simulation-only ``platform_pose_true``) and pushes through the
station's simulation-only ``external_wrench`` input. On hardware a person
stands there instead; nothing in the estimator or the controller may read
this system's ports.

The decision for one sample is ``spft_drake.core.operator_model.push_step``
(the velocity-tracking law: push towards the remaining position error with a
magnitude adjusted from the speed they see, then twist, then let go) or, with
``push_law: proportional``, ``operator_wrench``; this system adds what needs
a clock and a memory: a reaction delay, the operator's impression of the
platform's velocity, a start time, tremor, letting go once aligned, and the
hand's place on the component (the handle point Q).

Where they push and what they aim: a hand at Q pushes a force whose line
runs through the *operator point* p (with p = Q, the scenario's default, a
plain push on the handle, no couple), and twists with a pure couple; they
bring the *pivot* c (where the platform turns) to its target position, then
turn the component about it. With p = c = o1 this is the paper's operator,
whose two hands cancel the push's moment about o1.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.kinematics import cross, rotation_matrix
from spft_drake.core.operator_model import (
    PROPORTIONAL,
    OperatorConfig,
    Phase,
    PushState,
    operator_wrench,
    pose_error,
    push_step,
    seen_velocity,
)
from spft_drake.schema import number

#: Layout of the ``external_wrench`` output (the station's ``external_wrench`` input).
EXTERNAL_WRENCH_FORCE = slice(0, 3)  # F, N, expressed in B
EXTERNAL_WRENCH_COUPLE = slice(3, 6)  # couple about Q, N·m, expressed in B
EXTERNAL_WRENCH_POINT = slice(6, 9)  # p_PoQ_P: the handle point Q, m, in P
EXTERNAL_WRENCH_SIZE = 9

#: Layout of the ``intended_wrench`` output: what the operator means to apply, at o1.
INTENDED_WRENCH_FORCE = slice(0, 3)  # F, N, expressed in B
INTENDED_WRENCH_MOMENT = slice(3, 6)  # moment about o1, N·m, expressed in B
INTENDED_WRENCH_SIZE = 6

# Layout of the memory state group (one group: one write per sample).
_SLOT = 0  # next ring-buffer slot to read (the oldest pose) and overwrite
_TREMOR = slice(1, 7)  # tremor [force (3, N); torque (3, N·m)], in B
_RNG = slice(7, 11)  # the PCG64 generator's 128-bit state as four exact 32-bit words
_PHASE = 11  # core.operator_model.Phase (velocity tracking)
_FORCE = 12  # push magnitude, N (velocity tracking)
_TORQUE = 13  # twist magnitude, N·m (velocity tracking)
_PREVIOUS_SEEN = slice(14, 20)  # the pose seen one sample ago (NaN: none yet)
_VELOCITY_SEEN = slice(20, 26)  # the operator's impression of [v; omega] in B (m/s, rad/s)
_MEMORY_SIZE = 26

# Relative slack when checking that the delay is a whole number of periods.
_WHOLE_SAMPLES_TOLERANCE = 1e-9


@dataclass
class SimulatedOperatorConfig:
    """Numbers of the simulated operator.

    Attributes:
        operator: How they push (forces, tolerances, reaction delay, tremor).
            ``operator.reaction_delay`` must be a whole number of periods.
        period: Period of the operator's decision and of the tremor filter, s.
            5 ms: a person needs no kilohertz, and at 1 ms this system
            would cost the closed loop about 40 us per millisecond (against
            about 9) on a budget of about 330.
        regrip_factor: Once aligned the operator lets go; they take hold again
            only if the position error grows beyond ``regrip_factor *
            position_tolerance`` or the orientation error beyond
            ``regrip_factor * orientation_tolerance`` (velocity tracking: as
            it is and as extrapolated over ``operator.anticipation``; while
            twisting, a position error beyond it brings them back to
            pushing). ``math.inf``: let go for good.
    """

    operator: OperatorConfig = field(default_factory=OperatorConfig)
    period: float = number(5e-3, gt=0.0, le=1.0, unit="s")
    regrip_factor: float = number(2.0, ge=1.0, le=100.0)


def tremor_coefficients(config: SimulatedOperatorConfig) -> tuple[float, np.ndarray]:
    """The tremor's AR(1) filter ``x <- a x + b * n`` (n standard normal, per axis).

    The tremor is first-order low-pass noise, sampled every period: ``a =
    exp(-period / tremor_time_constant)`` (0, white noise, for a zero time
    constant). Each of the three force axes has stationary standard deviation
    ``tremor_force / sqrt(3)``, so the RMS of the tremor force vector is
    ``tremor_force``; the same for the torque.

    Returns:
        (a, b): b (6,) scales the force axes, then the torque axes.
    """
    op = config.operator
    tau = op.tremor_time_constant
    a = math.exp(-config.period / tau) if tau > 0 else 0.0
    sigma = np.repeat([op.tremor_force, op.tremor_torque], 3) / math.sqrt(3.0)
    return a, sigma * math.sqrt(1.0 - a * a)


def wrench_at_point(wrench_o1_B, R_BP, p_PoQ_P) -> np.ndarray:
    """The station's ``external_wrench`` (9) that applies ``wrench_o1_B`` = [F; M] at o1, in B.

    A force F at Q carries the moment p_PoQ x F about o1, so the couple to
    apply with it at Q is ``M - (R_BP p_PoQ_P) x F`` (all in B).
    """
    w = np.asarray(wrench_o1_B, dtype=float)
    F = w[:3]
    p = R_BP @ np.asarray(p_PoQ_P, dtype=float)
    couple = w[3:] - np.array([p[1] * F[2] - p[2] * F[1], p[2] * F[0] - p[0] * F[2], p[0] * F[1] - p[1] * F[0]])
    return np.concatenate([F, couple, p_PoQ_P])


def _pack128(x: int) -> np.ndarray:
    """A 128-bit integer as four 32-bit words, each exact in a double."""
    return np.array([(x >> (32 * k)) & 0xFFFFFFFF for k in range(4)], dtype=float)


def _unpack128(words) -> int:
    return sum(int(w) << (32 * k) for k, w in enumerate(words))


class SimulatedOperator(LeafSystem):
    """A person who pushes the component towards a target pose (simulation only).

    .. pydrake_system::

        name: simulated_operator
        input_ports:
        - platform_pose_true
        output_ports:
        - external_wrench
        - intended_wrench
        - aligned

    ``platform_pose_true`` (6) is the station's simulation-only true pose
    [x, y, z, alpha, beta, gamma] of P in B (m, rad): the person sees the
    real component. ``external_wrench`` (9) is [F_B, M_B, p_PoQ_P] for the
    station's ``external_wrench`` input: force and couple (in B) at the handle
    point Q (in P). ``intended_wrench`` (6) is the same load as [F; M] at o1,
    in B: what the push law decided, tremor included; the station's
    ``external_wrench_true`` is it expressed in P. ``aligned`` (1) is 1.0
    while the operator considers the job done and keeps their hands off.

    Every ``config.period`` (a periodic discrete update) the operator:

    - reads the true pose into a ring buffer of ``delay_samples`` poses (in
      state) and acts on the pose seen ``reaction_delay`` ago. Until they have
      watched that long they do nothing.
    - updates their impression of the platform's velocity (in state): the
      difference of the last two poses seen (``seen_velocity``), low-passed
      with ``operator.speed_time_constant`` (exact first-order
      discretisation). It is as late as the poses they see.
    - does nothing before ``start_time`` (a calibration run comes first).
    - otherwise asks the push law what to do. Velocity tracking
      (``push_step``): the phase (take hold, translate, rotate, aligned) and
      the push and twist magnitudes live in the Context; the law lets go
      once aligned and takes hold again only if an error grows beyond
      ``regrip_factor`` times its tolerance. Proportional
      (``operator_wrench``): once it says aligned they let go (``aligned`` =
      1, zero wrench) and take hold again the same way.
    - adds tremor while their hands are on the handle: first-order filtered
      Gaussian noise per axis (``tremor_coefficients``). The noise comes from
      a PCG64 generator seeded with ``seed`` whose 128-bit state lives in the
      Context (four exact 32-bit words): a run is a function of the seed and
      the inputs only, and a cloned Context carries on identically.
    - applies the push at the handle point Q: a force whose line runs
      through the operator point (with the couple ``(R (p - Q)) x F`` that
      takes it there: none with p = Q), or a pure couple, at the pose read
      now (``wrench_at_point``).

    All outputs are the state, so they lag the pose by one sample.
    """

    def __init__(
        self,
        config: SimulatedOperatorConfig | None,
        target_pose,
        handle_point_P,
        seed: int = 0,
        start_time: float = 0.0,
        *,
        operator_point_P=None,
        pivot_P=None,
    ):
        """Builds the system.

        Args:
            config: How the operator pushes and at what rate; defaults if None.
            target_pose: Where they want the platform (6,), m and rad.
            handle_point_P: The handle point Q on the component, in P (3,), m.
            seed: Seed of the tremor.
            start_time: No push before this time, s.
            operator_point_P: The push's line of action runs through this
                point, in P (3,), m; None: o1.
            pivot_P: The point they bring to its target position first (the
                controller's pivot), in P (3,), m; None: o1.

        Raises:
            ValueError: on a bad period, a delay that is not a whole number of
                periods, an operator figure out of range
                (``OperatorConfig.validate``) or a regrip factor <= 1.
        """
        super().__init__()
        config = SimulatedOperatorConfig() if config is None else config
        op = config.operator
        if not (math.isfinite(config.period) and config.period > 0):
            raise ValueError(f"period must be positive and finite, got {config.period!r}")
        samples = op.reaction_delay / config.period
        delay_samples = round(samples) if math.isfinite(samples) else -1
        if delay_samples < 0 or abs(samples - delay_samples) > _WHOLE_SAMPLES_TOLERANCE * max(1.0, samples):
            raise ValueError(
                f"reaction_delay ({op.reaction_delay!r} s) must be >= 0 and a whole number of periods"
                f" ({config.period!r} s)"
            )
        op.validate()
        if not config.regrip_factor > 1.0:
            raise ValueError(f"regrip_factor must be > 1 (math.inf: never), got {config.regrip_factor!r}")
        target = np.asarray(target_pose, dtype=float)
        handle = np.asarray(handle_point_P, dtype=float)
        if target.shape != (6,) or not np.all(np.isfinite(target)):
            raise ValueError(f"target_pose must be a finite pose (6,), got {target_pose!r}")
        if handle.shape != (3,) or not np.all(np.isfinite(handle)):
            raise ValueError(f"handle_point_P must be a finite point (3,), got {handle_point_P!r}")
        points = []
        for name, point in (("operator_point_P", operator_point_P), ("pivot_P", pivot_P)):
            point = np.zeros(3) if point is None else np.asarray(point, dtype=float)
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise ValueError(f"{name} must be a finite point (3,), got {point!r}")
            points.append(point if point.any() else None)
        self._operator_point, self._pivot = points
        if not math.isfinite(start_time):
            raise ValueError(f"start_time must be finite, got {start_time!r}")
        self._config = config
        self._operator = op
        self._target = target
        self._handle = handle
        self._seed = int(seed)
        self._start_time = float(start_time)
        self._delay_samples = delay_samples
        self._tremor_a, self._tremor_b = tremor_coefficients(config)
        self._regrip_position = config.regrip_factor * op.position_tolerance
        self._regrip_orientation = config.regrip_factor * op.orientation_tolerance
        self._proportional = op.push_law == PROPORTIONAL
        tau = op.speed_time_constant
        self._velocity_gain = 1.0 if tau == 0 else -math.expm1(-config.period / tau)

        self._pose_port = self.DeclareVectorInputPort("platform_pose_true", 6)
        # Poses not yet seen are NaN: no push on them.
        self._buffer_index = self.DeclareDiscreteState(BasicVector(np.full(6 * max(delay_samples, 1), math.nan)))
        # The tremor starts from its stationary distribution; then the
        # generator's state goes into the Context.
        generator = np.random.Generator(np.random.PCG64(self._seed))
        sigma = np.repeat([op.tremor_force, op.tremor_torque], 3) / math.sqrt(3.0)
        memory = np.zeros(_MEMORY_SIZE)
        memory[_TREMOR] = sigma * generator.standard_normal(6)
        bit_state = generator.bit_generator.state
        self._inc = bit_state["state"]["inc"]
        memory[_RNG] = _pack128(bit_state["state"]["state"])
        memory[_PREVIOUS_SEEN] = math.nan
        self._memory_index = self.DeclareDiscreteState(BasicVector(memory))
        # Scratch generator: reloaded from the Context at every sample, so it holds no state of its own.
        self._bitgen = np.random.PCG64()
        self._gen = np.random.Generator(self._bitgen)
        self._idle_wrench = np.zeros(EXTERNAL_WRENCH_SIZE)
        self._idle_wrench[EXTERNAL_WRENCH_POINT] = handle
        self._wrench_index = self.DeclareDiscreteState(BasicVector(self._idle_wrench))
        self._intended_index = self.DeclareDiscreteState(INTENDED_WRENCH_SIZE)
        self._aligned_index = self.DeclareDiscreteState(1)
        self._wrench_port = self.DeclareStateOutputPort("external_wrench", self._wrench_index)
        self._intended_port = self.DeclareStateOutputPort("intended_wrench", self._intended_index)
        self._aligned_port = self.DeclareStateOutputPort("aligned", self._aligned_index)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._UpdatePush)
        self.set_name("simulated_operator")

    @property
    def config(self) -> SimulatedOperatorConfig:
        return self._config

    @property
    def delay_samples(self) -> int:
        """Samples between seeing a pose and acting on it (``reaction_delay / period``)."""
        return self._delay_samples

    @property
    def target_pose(self) -> np.ndarray:
        return self._target.copy()

    @property
    def handle_point_P(self) -> np.ndarray:
        return self._handle.copy()

    def _UpdatePush(self, context, discrete_state):
        # discrete_state arrives holding the current state: write only what changes.
        q_now = self._pose_port.Eval(context)
        memory = discrete_state.get_mutable_value(self._memory_index)
        if self._delay_samples == 0:
            q_seen = q_now
        else:
            slot = int(memory[_SLOT])
            buffer = discrete_state.get_mutable_value(self._buffer_index)
            rows = slice(6 * slot, 6 * slot + 6)
            q_seen = buffer[rows].copy()
            buffer[rows] = q_now
            memory[_SLOT] = (slot + 1) % self._delay_samples
        tremor = self._StepTremor(memory)
        seen = bool(np.all(np.isfinite(q_seen)))
        if seen:
            previous = memory[_PREVIOUS_SEEN]
            if np.all(np.isfinite(previous)):
                velocity = memory[_VELOCITY_SEEN]
                velocity += self._velocity_gain * (seen_velocity(q_seen, previous, self._config.period) - velocity)
            memory[_PREVIOUS_SEEN] = q_seen
        pivot = self._pivot

        was_aligned = context.get_discrete_state(self._aligned_index).get_value()[0] > 0.5
        aligned = was_aligned
        wrench = None  # hands off
        if context.get_time() + 1e-9 >= self._start_time and seen:
            if self._proportional:
                aligned, wrench = self._Proportional(q_seen, aligned)
            else:
                state = PushState(Phase(int(memory[_PHASE])), float(memory[_FORCE]), float(memory[_TORQUE]))
                velocity = memory[_VELOCITY_SEEN]
                if pivot is not None:
                    # The pivot's velocity: v + omega x (R c).
                    velocity = velocity.copy()
                    velocity[:3] += cross(velocity[3:], rotation_matrix(q_seen[3:]) @ pivot)
                state, push = push_step(
                    state,
                    q_seen,
                    velocity,
                    self._target,
                    self._operator,
                    self._config.period,
                    self._config.regrip_factor,
                    pivot,
                )
                memory[_PHASE], memory[_FORCE], memory[_TORQUE] = float(state.phase), state.force, state.torque
                aligned = state.phase is Phase.ALIGNED
                if state.phase in (Phase.TRANSLATE, Phase.ROTATE):
                    wrench = push
            if wrench is not None:
                wrench = wrench + tremor
        if aligned != was_aligned:
            discrete_state.set_value(self._aligned_index, [1.0 if aligned else 0.0])
        if wrench is not None:
            R = rotation_matrix(q_now[3:])
            if self._operator_point is not None:
                # The push's line through the operator point: its moment about o1 is (R p) x F.
                wrench[3:] += cross(R @ self._operator_point, wrench[:3])
            discrete_state.set_value(self._intended_index, wrench)
            discrete_state.set_value(self._wrench_index, wrench_at_point(wrench, R, self._handle))
        elif discrete_state.get_value(self._intended_index).any():
            # Letting go.
            discrete_state.set_value(self._intended_index, np.zeros(INTENDED_WRENCH_SIZE))
            discrete_state.set_value(self._wrench_index, self._idle_wrench)

    def _Proportional(self, q_seen, aligned: bool) -> tuple[bool, np.ndarray | None]:
        """The proportional law with the let-go latch: (aligned, push or None for hands off)."""
        if aligned:
            dp, dr = pose_error(q_seen, self._target, self._pivot)
            aligned = not (
                math.sqrt(dp.dot(dp)) > self._regrip_position or math.sqrt(dr.dot(dr)) > self._regrip_orientation
            )
        if aligned:
            return True, None
        push, aligned = operator_wrench(q_seen, self._target, self._operator, self._pivot)
        return aligned, None if aligned else push

    def _StepTremor(self, memory: np.ndarray) -> np.ndarray:
        """Advances the tremor filter and its generator in ``memory`` (a view of the state); returns the tremor."""
        self._bitgen.state = {
            "bit_generator": "PCG64",
            "state": {"state": _unpack128(memory[_RNG]), "inc": self._inc},
            "has_uint32": 0,
            "uinteger": 0,
        }
        tremor = self._tremor_a * memory[_TREMOR] + self._tremor_b * self._gen.standard_normal(6)
        memory[_TREMOR] = tremor
        memory[_RNG] = _pack128(self._bitgen.state["state"]["state"])
        return tremor
