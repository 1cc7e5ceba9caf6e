"""Forward kinematics as a LeafSystem: limb lengths -> platform pose (docs/method.md, section Kinematics).

A thin wrapper over the core's FK solver (``spft_drake.core.fk_solver``,
``FkSolver.solve_tracked``: ``forward_kinematics`` warm-started from the last
pose, keeping the last solve's Jacobian inverse while it contracts), sampled
by a periodic discrete update and warm-started from the pose it holds in its
own state. Both outputs are the state itself (``DeclareStateOutputPort``), so
reading them costs no Python call; the Newton solve runs once per sample.
The state also keeps the lengths the pose was solved from and the solver's
track at that pose (evaluation and Jacobian inverse): a repeated sample costs
no solve, a new one usually no Jacobian factorisation.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import Adder, Gain, ZeroOrderHold

from spft_drake.core.fk_solver import WARM_EVALUATION_SIZE, fk_solver
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import MAX_ITERATIONS, FkStatus
from spft_drake.schema import integer, number

#: Layout of the ``fk_status`` output port.
FK_STATUS_VALID = 0  # 1.0 when X_BP was solved from this sample's lengths, else 0.0
FK_STATUS_CODE = 1  # FK_STATUS_CODES[FkStatus] of this sample, or FK_STATUS_NO_SAMPLE
FK_STATUS_ITERATIONS = 2  # Newton iterations this sample took
FK_STATUS_RESIDUAL = 3  # max |l(X_BP) - l_measured| of this sample's solve, m (NaN if not evaluated)
FK_STATUS_FAILURES = 4  # solves in a row that failed since the last good one (0 when valid)
FK_STATUS_SIZE = 5

#: Numeric code of each FK outcome, as carried by ``fk_status[FK_STATUS_CODE]``.
FK_STATUS_CODES = {
    FkStatus.OK: 0,
    FkStatus.OUTSIDE_WORKSPACE: 1,
    FkStatus.NO_CONVERGENCE: 2,
    FkStatus.STROKE: 3,
    FkStatus.NONFINITE: 4,
}
#: The FkStatus of each code.
FK_STATUS_FROM_CODE = {code: status for status, code in FK_STATUS_CODES.items()}
#: How much earlier than ``offset + k sample_period`` an offset solve comes, s (see ``__init__``).
OFFSET_LEAD = 1e-6
#: ``fk_status[FK_STATUS_CODE]`` before the first sample has been solved.
FK_STATUS_NO_SAMPLE = -1


@dataclass
class ForwardKinematicsConfig:
    """Numbers of the forward kinematics system.

    Attributes:
        sample_period: Period of the solve, s (the estimator's rate).
        offset: Time of the first periodic solve, s (0 <= offset <
            sample_period). The alignment diagram solves every 5 ms, one
            sensor sample before the intention's ticks (offset 4 ms): at
            those ticks the pose is that of the sample before last, the
            same sample a 1 kHz solve would show there, for a fifth of the
            Python calls.
        tolerance: Accepted max ``|l(q) - l_measured|``, m. 0.1 nm is 5e5 times
            below the encoder resolution (0.05 mm) and keeps the pose within
            1e-9 m and rad, and so the wrench within ~2e-7 N of an exact
            solve: ``spft estimate`` on the run's limb log (which solves to
            the core's ``LENGTH_TOLERANCE``) then gives the loop's wrench to
            1e-6 N. Against that tighter tolerance it still saves about one
            Newton iteration per sample while the platform moves.
        max_iterations: Newton iteration limit per sample; bounds the worst
            case cost of one sample.
        force_samples: Load-cell samples averaged into each solve's forces:
            the one read with the lengths and the ``n - 1`` before it, at the
            sensors' rate (``add_force_average``: a C++ shift register ahead
            of this system). Each sample's noise is its own, so ``n`` samples
            cut it by ``sqrt(n)``; the forces then date from ``(n - 1) / 2``
            samples before the lengths. At most the samples between two
            solves, and at most ``offset`` worth of samples, so that the first
            solve averages samples the sensors have taken
            (``force_average_problem``). 1: the one sample (as before).
    """

    sample_period: float = number(1e-3, gt=0.0, le=1.0, unit="s")
    offset: float = number(0.0, ge=0.0, le=1.0, unit="s")
    tolerance: float = number(1e-10, gt=0.0, le=1e-3, unit="m")
    max_iterations: int = integer(MAX_ITERATIONS, ge=1, le=1000)
    force_samples: int = integer(1, ge=1, le=100)

    def log_lag(self) -> float:
        """How far a logged ``X_BP`` lags the logged encoders, s, at multiples of ``sample_period``.

        A logger publishes at t before the updates at t (Drake's order), so
        it records the pose of the last solve before t, which read the
        sample the encoders' logger recorded ``sample_period - offset``
        earlier (the solve reads the station's output as it stood entering
        its tick, which is what a logger records there). 1 ms for a 1 kHz
        solve, and 1 ms for the alignment diagram's 5 ms solve 1 ms before
        the intention's ticks: the same pairing.
        """
        return self.sample_period - self.offset


class ForwardKinematicsSystem(LeafSystem):
    """Platform pose from the six measured limb lengths, by warm-started Newton.

    .. pydrake_system::

        name: ForwardKinematicsSystem
        input_ports:
        - limb_lengths_measured
        - limb_forces_measured (optional)
        - limb_forces_average (optional)
        output_ports:
        - X_BP
        - fk_status
        - limb_forces_sampled

    ``limb_lengths_measured`` (6, m) is the station's encoder port; FK
    solves from the readings less the platform file's ``encoder_offsets``.
    ``X_BP`` (6) is the pose of P in B as [x, y, z, alpha, beta, gamma]
    (m, rad; ``R = Rz(alpha) Ry(beta) Rx(gamma)``), not a RigidTransform.
    ``fk_status`` (5) is [valid, code, iterations, residual, failures]; see
    the ``FK_STATUS_*`` constants of this module.

    Each solve (a periodic discrete update every ``config.sample_period``
    from ``config.offset``, plus one at initialization) solves FK from the
    lengths, starting from the pose in the state. On failure (no
    convergence, a length outside the stroke or not finite) the state keeps
    the last good pose, so the next solve starts from it, and ``X_BP`` keeps
    showing it; ``fk_status`` then says valid = 0, the failure's code, and
    for how many solves in a row the pose has not been refreshed (samples,
    at one solve per sample). Consumers that must not act on an old pose
    gate on ``fk_status[FK_STATUS_VALID]``. The outputs are the state: they
    show the last solve, of the sample the encoders showed then. Before the
    first solve ``X_BP`` is the home pose with valid = 0 and code
    ``FK_STATUS_NO_SAMPLE``.

    ``limb_forces_sampled`` (6, N) is the ``limb_forces_measured`` read with
    the lengths ``X_BP`` was solved from (kept, like the pose, when a sample
    fails; the input itself until a first pose is solved; NaN while the
    input is unconnected): ``G f`` from ``X_BP`` and these forces is the
    wrench of one sample, as ``spft estimate`` computes it from a log row.
    (``X_BP`` with the station's forces directly would pair each pose with
    the forces of the next sample.) With ``limb_forces_average`` connected
    (``add_force_average``: the mean of the last ``config.force_samples``
    samples), the periodic solves keep those instead; the solve at
    initialization, and the output before a first solve, still take
    ``limb_forces_measured`` (an average then would reach back before the
    sensors' first sample).
    """

    def __init__(self, geometry: PlatformGeometry, config: ForwardKinematicsConfig | None = None):
        """Builds the system.

        Args:
            geometry: The platform (the estimator's nominal model).
            config: Sample period and Newton settings; defaults if None.
        """
        super().__init__()
        config = ForwardKinematicsConfig() if config is None else config
        if not (math.isfinite(config.sample_period) and config.sample_period > 0):
            raise ValueError(f"sample_period must be positive and finite, got {config.sample_period!r}")
        if not (math.isfinite(config.tolerance) and config.tolerance > 0):
            raise ValueError(f"tolerance must be positive and finite, got {config.tolerance!r}")
        if not (math.isfinite(config.offset) and 0.0 <= config.offset < config.sample_period):
            raise ValueError(f"offset must be in [0, sample_period = {config.sample_period!r}), got {config.offset!r}")
        if int(config.max_iterations) != config.max_iterations or config.max_iterations < 1:
            raise ValueError(f"max_iterations must be a positive integer, got {config.max_iterations!r}")
        self._geometry = geometry
        # The core's solver for this geometry, held so each sample skips the cache look-up.
        self._solver = fk_solver(geometry)
        # Encoder readings minus these are joint-centre distances (None: the encoders have no offsets).
        self._encoder_offsets = np.array(geometry.encoder_offsets) if geometry.has_encoder_offsets else None
        self._config = config
        self._tolerance = float(config.tolerance)
        self._max_iterations = int(config.max_iterations)

        self._lengths_port = self.DeclareVectorInputPort("limb_lengths_measured", 6)
        self._pose_index = self.DeclareDiscreteState(BasicVector(geometry.home_pose))
        initial_status = np.zeros(FK_STATUS_SIZE)
        initial_status[FK_STATUS_CODE] = FK_STATUS_NO_SAMPLE
        initial_status[FK_STATUS_RESIDUAL] = math.nan
        self._status_index = self.DeclareDiscreteState(BasicVector(initial_status))
        # The lengths the pose in state was solved from, and what the solver
        # evaluated at that pose [pose, L, l, frame] (NaN: none yet). The solve
        # uses the evaluation only while its pose is the one in state.
        self._solved_lengths_index = self.DeclareDiscreteState(BasicVector(np.full(6, math.nan)))
        self._evaluation_index = self.DeclareDiscreteState(BasicVector(np.full(WARM_EVALUATION_SIZE, math.nan)))
        # The load cells' readings of the same sample (when ``limb_forces_measured`` is connected),
        # so that G f pairs each pose with the forces read with its lengths.
        self._forces_port = self.DeclareVectorInputPort("limb_forces_measured", 6)
        self._forces_index = self.DeclareDiscreteState(BasicVector(np.full(6, math.nan)))
        self._average_port = self.DeclareVectorInputPort("limb_forces_average", 6)
        self._pose_port = self.DeclareStateOutputPort("X_BP", self._pose_index)
        self._status_port = self.DeclareStateOutputPort("fk_status", self._status_index)
        self.DeclareVectorOutputPort(
            "limb_forces_sampled",
            6,
            self._CalcForcesSampled,
            prerequisites_of_calc={self.discrete_state_ticket(self._forces_index), self._forces_port.ticket()},
        )
        self.DeclareInitializationDiscreteUpdateEvent(self._UpdatePoseAtStart)
        # A solve at a sensor tick reads the sample shown entering it; at an offset, offset + k period and the
        # station's k' / sample_rate can round an ulp apart, and a solve an ulp late would read the tick's
        # new sample: offset solves come OFFSET_LEAD early (between two samples, always the intended one).
        offset = max(config.offset - OFFSET_LEAD, 0.0)
        self.DeclarePeriodicDiscreteUpdateEvent(config.sample_period, offset, self._UpdatePose)
        self.set_name("forward_kinematics")

    @property
    def config(self) -> ForwardKinematicsConfig:
        return self._config

    def _CalcForcesSampled(self, context, output):
        forces = context.get_discrete_state().value(self._forces_index)
        if math.isnan(forces[0]) and self._forces_port.HasValue(context):
            forces = self._forces_port.Eval(context)  # no pose solved yet: the forces as they come
        output.SetFromVector(forces)

    def _UpdatePoseAtStart(self, context, discrete_state):
        self._UpdatePose(context, discrete_state, self._forces_port)

    def _UpdatePose(self, context, discrete_state, forces_port=None):
        # discrete_state arrives holding the current state: a failed sample
        # leaves the pose group untouched.
        lengths = self._lengths_port.Eval(context)
        if self._encoder_offsets is not None:
            lengths = lengths - self._encoder_offsets
        if forces_port is None:
            forces_port = self._average_port if self._average_port.HasValue(context) else self._forces_port
        forces = forces_port.Eval(context) if forces_port.HasValue(context) else None
        # All groups through one DiscreteValues: each get_discrete_state(i) costs ~2 us.
        state = context.get_discrete_state()
        q0 = state.value(self._pose_index)
        evaluation = state.value(self._evaluation_index)
        if evaluation[:6].tolist() != q0.tolist():
            evaluation = None  # the pose in state is not the last solve's (set from outside)
        status = state.value(self._status_index)
        if (
            evaluation is not None
            and status[FK_STATUS_VALID] == 1.0
            and lengths.tolist() == state.value(self._solved_lengths_index).tolist()
        ):
            # The lengths the pose in state was solved from, again (encoders
            # at rest): Newton would stop at once, with the same pose, code
            # and residual, after 0 iterations.
            if status[FK_STATUS_ITERATIONS] != 0.0:
                status = status.copy()
                status[FK_STATUS_ITERATIONS] = 0.0
                discrete_state.set_value(self._status_index, status)
            if forces is not None:
                discrete_state.set_value(self._forces_index, forces)
            return
        code, pose, evaluation, iterations, residual = self._solver.solve_warm(
            lengths, q0, evaluation, tolerance=self._tolerance, max_iterations=self._max_iterations
        )
        if pose is not None:
            discrete_state.set_value(self._pose_index, pose)
            discrete_state.set_value(self._solved_lengths_index, lengths)
            discrete_state.set_value(self._evaluation_index, evaluation)
            if forces is not None:
                discrete_state.set_value(self._forces_index, forces)
            failures = 0.0
        else:
            failures = status[FK_STATUS_FAILURES] + 1.0
        discrete_state.set_value(
            self._status_index,
            np.array([0.0 if pose is None else 1.0, FK_STATUS_CODES[code], iterations, residual, failures]),
        )


def force_average_problem(config: ForwardKinematicsConfig, sensor_period: float) -> str | None:
    """Why ``config.force_samples`` cannot be averaged at this sensor period (None: it can)."""
    n = config.force_samples
    if n == 1:
        return None
    between = round(config.sample_period / sensor_period)
    first = round(config.offset / sensor_period)
    most = min(between, first)
    if n > most:
        return (
            f"{n} samples: at most the {between} between two solves and the {first} before the first"
            f" (sample_period and offset over the sensors' {sensor_period!r} s): accepted range [1, {most}]"
        )
    return None


def add_force_average(
    builder: DiagramBuilder, forces: OutputPort, config: ForwardKinematicsConfig, sensor_period: float, name: str
) -> OutputPort | None:
    """The mean of the last ``config.force_samples`` load-cell samples, in C++ (a chain of ``ZeroOrderHold`` s
    at the sensors' period, an ``Adder`` and a ``Gain``), for ``ForwardKinematicsSystem``'s
    ``limb_forces_average`` (None for one sample: nothing is added). The delays' updates at the sensors' ticks
    keep the samples shown before each tick; the sum adds the one shown now, so that a solve between two ticks
    averages the newest ``n``. A hold copies its sample (a shift register as a matrix product would multiply
    it by zeros, and keep it): a NaN the machine's link shows before its first status leaves the average
    ``n`` samples later.

    Raises:
        ValueError: ``force_average_problem``'s reason.
    """
    n = config.force_samples
    problem = force_average_problem(config, sensor_period)
    if problem is not None:
        raise ValueError(f"ForwardKinematicsConfig.force_samples: {problem}")
    if n == 1:
        return None
    total = builder.AddNamedSystem(f"{name}.sum", Adder(n, 6))
    builder.Connect(forces, total.get_input_port(0))
    older = forces
    for k in range(1, n):
        delay = builder.AddNamedSystem(f"{name}.delay_{k}", ZeroOrderHold(sensor_period, 6))
        builder.Connect(older, delay.get_input_port())
        older = delay.get_output_port()
        builder.Connect(older, total.get_input_port(k))
    average = builder.AddNamedSystem(name, Gain(1.0 / n, 6))
    builder.Connect(total.get_output_port(), average.get_input_port())
    return average.get_output_port()
