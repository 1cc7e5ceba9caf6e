"""What the simulated machine's sensors read, and what is true, read off the plant.

- ``LegReadout``: the arithmetic (plain Python on the plant's output values):
  limb lengths, rod-tip forces, actuator forces, platform pose.
- ``StewartPlantIO``: the station's one Python system. It samples the limb
  sensors (``LegReadout`` + ``LimbSensorModel``, one Python call per sample),
  computes the simulation-only truth only when it is evaluated, and applies
  the external wrench. Both read ``plant_signals`` (``add_plant_signals``),
  the plant's state, accelerations and net actuation in one vector.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce, MultibodyPlant
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import Multiplexer, ZeroOrderHold

from spft_drake.multibody.external_wrench import EXTERNAL_WRENCH_SIZE, applied_spatial_forces, wrench_in_platform
from spft_drake.multibody.plant import StewartModel
from spft_drake.stations.limb_sensors import LimbSensorConfig, LimbSensorModel

if TYPE_CHECKING:
    from spft_drake.stations.faults import SensorFaults

#: The name of the Multiplexer ``add_plant_signals`` adds.
PLANT_SIGNALS = "plant_signals"


def add_plant_signals(builder: DiagramBuilder, plant: MultibodyPlant) -> OutputPort:
    """Add (once) a Multiplexer of the plant's ``[x; v'; u]``: state, accelerations, net actuation.

    Returns:
        Its output port (the ``plant_signals`` input of ``LegReadout`` users).
    """
    if builder.HasSubsystemNamed(PLANT_SIGNALS):
        return builder.GetSubsystemByName(PLANT_SIGNALS).get_output_port()
    sizes = [plant.num_multibody_states(), plant.num_velocities(), plant.num_actuated_dofs()]
    mux = builder.AddNamedSystem(PLANT_SIGNALS, Multiplexer(sizes))
    builder.Connect(plant.get_state_output_port(), mux.get_input_port(0))
    builder.Connect(plant.get_generalized_acceleration_output_port(), mux.get_input_port(1))
    builder.Connect(plant.get_net_actuation_output_port(), mux.get_input_port(2))
    return mux.get_output_port()


#: The name of the Multiplexer ``add_truth_signals`` adds.
TRUTH_SIGNALS = "truth_signals"


def add_truth_signals(builder: DiagramBuilder, plant: MultibodyPlant) -> OutputPort:
    """Add (once) the plant's ``[x; v'; u]`` as a sampled plant gives them: its step held, its state as it is.

    A sampled plant (``use_sampled_output_ports``) holds its step's
    accelerations and actuation in abstract state, so its plant signals are
    these already (``add_plant_signals``). An unsampled one computes them
    from the step it will take: here two C++ zero-order holds at its time
    step keep the step it took, beside its state (an abstract hold, e.g. of
    the reaction forces, would be an unrestricted update, which makes Drake
    ask every Python system for witness functions after each step). The
    truth ports read these, so reading the truth never runs the plant's step.

    Returns:
        Its output port (``StewartPlantIO``'s ``truth_signals`` input).
    """
    if plant.has_sampled_output_ports() or not plant.time_step() > 0:
        return add_plant_signals(builder, plant)
    if builder.HasSubsystemNamed(TRUTH_SIGNALS):
        return builder.GetSubsystemByName(TRUTH_SIGNALS).get_output_port()
    sizes = [plant.num_multibody_states(), plant.num_velocities(), plant.num_actuated_dofs()]
    mux = builder.AddNamedSystem(TRUTH_SIGNALS, Multiplexer(sizes))
    builder.Connect(plant.get_state_output_port(), mux.get_input_port(0))
    h = plant.time_step()
    for i, (name, port) in enumerate(
        (
            ("step_accelerations", plant.get_generalized_acceleration_output_port()),
            ("step_net_actuation", plant.get_net_actuation_output_port()),
        ),
        start=1,
    ):
        hold = builder.AddNamedSystem(name, ZeroOrderHold(h, port.size()))
        builder.Connect(port, hold.get_input_port())
        builder.Connect(hold.get_output_port(), mux.get_input_port(i))
    return mux.get_output_port()


class LegReadout:
    """Ideal limb lengths and rod-tip forces from the plant's outputs.

    - Limb length l_i: the prismatic coordinate (the model makes it the
      distance between joint centres).
    - Limb force f_i (tension positive): the axial force between rod tip and
      platform, where the load cell sits. From Newton's law for the rod along
      its axis: ``f_i = m_r a_i - F_i + m_r g (u_i . e_z)``, with F_i the
      prismatic joint's axial force on the rod (actuation included),
      ``a_i = l''_i - (l_i - s_r) |u'_i|^2`` the axial acceleration of the rod's
      barycenter and u_i the unit leg axis. At rest it is F_i plus the rod's
      weight; in motion it carries the rod's inertia too.
    - Actuator force: ``-F_i`` (tension positive), what a sensor in the
      actuator would read.

    F_i is by definition the axial component of the prismatic joint's
    reaction force (the plant's reaction-forces output), but that output
    costs about 10 us to read from Python (one SpatialForce per joint). Along
    its axis the joint itself transmits nothing: F_i is the actuator's force
    plus, when SAP adds one, the stroke-limit constraint's (these joints have
    no damping). So away from the stroke limits the net actuation in
    ``plant_signals`` equals F_i to round-off (nanonewtons), and
    ``lengths_and_tip_forces(s)`` uses it. SAP adds a limit constraint only
    while the limit lies within ``2 dt max(|v0|, |v*|)`` of the joint (v0 the
    start-of-step velocity, v* the unconstrained one); this wants 1 mm plus
    ``10 dt |l'|`` of clearance instead (safe unless a leg loses more than
    about 0.4 m/s in one step) and returns None without it, and then
    ``lengths_and_tip_forces(s, reactions)`` reads the reactions.

    Six legs' worth of scalar arithmetic is cheaper in plain Python floats
    than in numpy (whose per-call overhead dominates at this size).

    Args:
        plant: The finalized plant.
        model: The platform's handles in it.
    """

    def __init__(self, plant: MultibodyPlant, model: StewartModel):
        legs = model.geometry.legs
        nq, nv = plant.num_positions(), plant.num_velocities()
        nx = nq + nv
        self.num_signals = nx + nv + plant.num_actuated_dofs()
        self.num_joints = plant.num_joints()
        self._m_rod = legs.rod_mass
        self._s_rod = legs.rod_barycenter_from_platform
        self._g = -float(plant.gravity_field().gravity_vector()[2])
        self._margin = 10.0 * plant.time_step()
        actuation_start = {}
        for a in plant.GetJointActuatorIndices(model.instance):
            actuator = plant.get_joint_actuator(a)
            actuation_start[actuator.joint().index()] = nx + nv + actuator.input_start()
        # Per leg, indices into s = [x; v'; u] of t0, t1, t0', t1' (universal joint), l, l', l'' and the
        # actuation; the prismatic joint's index among the reactions; its stroke limits; and the vertical
        # row e_z^T R_WB R_BC_i of the universal joint's parent frame (the leg axis there is
        # [sin t1, -sin t0 cos t1, cos t0 cos t1]).
        # The vertical in each cylinder frame: e_z^T R_WB R_BC_i (a base placed tilted in the world turns it).
        R_BC = model.R_BC if model.X_WB.IsExactlyIdentity() else model.X_WB.rotation().matrix() @ model.R_BC
        vertical = [[float(R_BC[i, 2, k]) for k in range(3)] for i in range(6)]
        self._legs = []
        for i in range(6):
            u, p = model.universal_joints[i], model.prismatic_joints[i]
            self._legs.append(
                (
                    u.position_start(),
                    u.position_start() + 1,
                    nq + u.velocity_start(),
                    nq + u.velocity_start() + 1,
                    p.position_start(),
                    nq + p.velocity_start(),
                    nx + p.velocity_start(),
                    actuation_start[p.index()],
                    int(p.index()),
                    float(p.position_lower_limits()[0]),
                    float(p.position_upper_limits()[0]),
                    *vertical[i],
                )
            )
        self._length_index = [leg[4] for leg in self._legs]
        #: Per leg, the index of its actuation in the signals.
        self.actuation_index = [leg[7] for leg in self._legs]
        self._actuation_is_axial_force = all(float(p.default_damping()) == 0.0 for p in model.prismatic_joints)
        self._platform_q = model.platform.floating_positions_start()
        # A base placed in the plant's world (several platforms in one plant): B's pose there, else None (W = B).
        X_WB = model.X_WB
        placed = not X_WB.IsExactlyIdentity()
        self._R_BW = X_WB.rotation().matrix().T if placed else None
        self._p_WB = X_WB.translation() if placed else None
        self._platform_v = nq + model.platform.floating_velocities_start_in_v()
        self._platform_vdot = nx + model.platform.floating_velocities_start_in_v()
        # Per leg, the indices of t0'' and t1'' (the universal joint's accelerations), for post_step.
        self._joint_accelerations = [
            (nx + u.velocity_start(), nx + u.velocity_start() + 1) for u in model.universal_joints
        ]
        #: Whether the plant's outputs describe the step it will take (True: unsampled output ports) rather
        #: than the step it took; then ``post_step`` turns its signals into the sampled ones.
        self.predicts = plant.time_step() > 0 and not plant.has_sampled_output_ports()
        self._h = plant.time_step() if self.predicts else 0.0

    def post_step(self, s: list[float]) -> list[float]:
        """The signals ``[x; v'; u]`` as a sampled plant would give them: with the state after its step.

        An unsampled discrete plant's outputs at a state x_n describe the
        step it takes from there (SAP's v_{n+1}, with v' = (v_{n+1} - v_n)/dt,
        and that step's actuation), while its state is still x_n; a sampled
        plant's outputs, read after the step, pair the same step with
        x_{n+1}. This rebuilds x_{n+1} as the plant's discrete update does
        (``v_{n+1} = v_n + dt v'``, ``q_{n+1} = q_n + dt N(q_n) v_{n+1}``) for
        the coordinates ``LegReadout`` reads: the legs' joints (q' = v) and
        the platform's floating joint (quaternion and position), equal to the
        plant's own to round-off. A sampled plant's signals come back as they
        are.
        """
        h = self._h
        if not h:
            return s
        s = list(s)
        for (a, b, ad, bd, li, ldi, lddi, *_), (add, bdd) in zip(self._legs, self._joint_accelerations, strict=True):
            for q, v, vdot in ((a, ad, add), (b, bd, bdd), (li, ldi, lddi)):
                s[v] = s[v] + h * s[vdot]
                s[q] = s[q] + h * s[v]
        k, kv, ka = self._platform_q, self._platform_v, self._platform_vdot
        for i in range(6):
            s[kv + i] = s[kv + i] + h * s[ka + i]
        wx, wy, wz = s[kv], s[kv + 1], s[kv + 2]
        # q_FM' = 0.5 Q(q_FM) w_FM_F, as Drake's QuaternionFloatingMobilizer (0.5 applied to q first).
        qw, qx, qy, qz = (0.5 * s[k + i] for i in range(4))
        rates = (
            -qx * wx - qy * wy - qz * wz,
            qw * wx + qz * wy - qy * wz,
            -qz * wx + qw * wy + qx * wz,
            qy * wx - qx * wy + qw * wz,
        )
        for i in range(4):
            s[k + i] = s[k + i] + h * rates[i]
        for i in range(3):
            s[k + 4 + i] = s[k + 4 + i] + h * s[kv + 3 + i]
        return s

    def lengths(self, s) -> list[float]:
        """Limb lengths (m) from the plant signals."""
        return [float(s[k]) for k in self._length_index]

    def axial_reactions(self, reactions) -> list[float]:
        """F_i: the prismatic joints' axial reaction on the rods (N), from the reaction-forces output."""
        return [reactions[leg[8]].translational()[2] for leg in self._legs]

    def near_limits(self, s: list[float]) -> list[bool]:
        """Per leg, whether it is too close to a stroke limit for the net actuation to be its F_i.

        Always True for damped prismatic joints (their F_i is never the actuation alone).
        """
        if not self._actuation_is_axial_force:
            return [True] * 6
        margin = self._margin
        near = []
        for _, _, _, _, li, ldi, _, _, _, lower, upper, *_ in self._legs:
            clear = 1e-3 + margin * abs(s[ldi])
            near.append(not lower + clear < s[li] < upper - clear)
        return near

    def axial_forces(self, s: list[float], near_limit: Callable[[], list[float]] | None = None) -> list[float] | None:
        """F_i of the step held in ``s``, leg by leg: the net actuation where a leg is clear of its stroke limits.

        Args:
            s: The plant signals ``[x; v'; u]`` as a list (a sampled view: ``post_step``).
            near_limit: ``() -> the six axial reactions`` (``axial_reactions``), called only when a leg
                is too close to a stroke limit for the net actuation (``near_limits``), for those legs.
                None: the result is None instead.
        """
        near = self.near_limits(s)
        if not any(near):
            return [s[leg[7]] for leg in self._legs]
        if near_limit is None:
            return None
        reactions = near_limit()
        return [r if n else s[leg[7]] for leg, n, r in zip(self._legs, near, reactions, strict=True)]

    def tip_forces(self, s: list[float], axial: list[float]) -> list[float]:
        """Rod-tip forces (N, tension positive) from the signals and the joints' axial forces F_i."""
        m, s_rod, g = self._m_rod, self._s_rod, self._g
        cos, sin = math.cos, math.sin
        forces = []
        for (a, b, ad, bd, li, _, lddi, _, _, _, _, rz0, rz1, rz2), F in zip(self._legs, axial, strict=True):
            t0, t1, t0d, t1d = s[a], s[b], s[ad], s[bd]
            c1 = cos(t1)
            w0 = t0d * c1
            u_z = rz0 * sin(t1) - rz1 * sin(t0) * c1 + rz2 * cos(t0) * c1
            axial_acc = s[lddi] - (s[li] - s_rod) * (w0 * w0 + t1d * t1d)
            forces.append(m * (axial_acc + g * u_z) - F)
        return forces

    def lengths_and_tip_forces(self, s: list[float], reactions=None) -> tuple[list[float], list[float]] | None:
        """Limb lengths (m) and rod-tip forces (N, tension positive), six floats each.

        Args:
            s: The plant signals ``[x; v'; u]`` as a list (a sampled view: ``post_step``).
            reactions: The reaction-forces output. If None, F_i comes from the
                net actuation, and the result is None when a leg is too close
                to a stroke limit for that (call again with the reactions).
        """
        axial = self.axial_forces(s) if reactions is None else self.axial_reactions(reactions)
        if axial is None:
            return None
        return self.lengths(s), self.tip_forces(s, axial)

    def make_sampler(self, sensors: LimbSensorModel) -> Callable[[np.ndarray, int, np.ndarray], bool]:
        """A function ``(s, k, out) -> bool``: sample k's twelve readings into ``out``, the per-sample hot path.

        It computes ``sensors.measure(k, *self.lengths_and_tip_forces(self.post_step(s)))``
        with the compiled ``sensor_kernel.sample_legs``: the same operations
        in the same order, so the same doubles (a test checks), at a fraction
        of the cost per sample. It returns False where
        ``lengths_and_tip_forces`` returns None (``out`` then holds a partial
        result). ``s`` is the signals' array, ``out`` at least 12 floats.
        """
        if not self._actuation_is_axial_force:
            return lambda s, k, out: False
        from spft_drake.stations.sensor_kernel import kernel_table, sample_legs

        common = (self._m_rod, self._s_rod, self._g, self._margin, self._h)
        table = kernel_table(self._legs, self._joint_accelerations, sensors, common)
        size = sensors.sample_noise.BLOCK
        memo, make = sensors.sample_noise.block_lookup()

        def measured(s: np.ndarray, k: int, out: np.ndarray) -> bool:
            b, i = divmod(k, size)
            block = memo.get(b)
            return sample_legs(s, table, make(b) if block is None else block, i, out)

        return measured

    def rotation(self, s) -> tuple[float, ...]:
        """R_BP of the platform, row by row (nine floats), from the plant signals (or state); B its base frame."""
        k = self._platform_q
        w, a, b, c = (float(x) for x in s[k : k + 4])
        n = 1.0 / math.sqrt(w * w + a * a + b * b + c * c)
        w, a, b, c = w * n, a * n, b * n, c * n
        if self._R_BW is not None:
            R_WP = np.array(
                (
                    (1 - 2 * (b * b + c * c), 2 * (a * b - c * w), 2 * (a * c + b * w)),
                    (2 * (a * b + c * w), 1 - 2 * (a * a + c * c), 2 * (b * c - a * w)),
                    (2 * (a * c - b * w), 2 * (b * c + a * w), 1 - 2 * (a * a + b * b)),
                )
            )
            return tuple((self._R_BW @ R_WP).ravel().tolist())
        return (
            1 - 2 * (b * b + c * c),
            2 * (a * b - c * w),
            2 * (a * c + b * w),
            2 * (a * b + c * w),
            1 - 2 * (a * a + c * c),
            2 * (b * c - a * w),
            2 * (a * c - b * w),
            2 * (b * c + a * w),
            1 - 2 * (a * a + b * b),
        )

    def pose(self, s) -> np.ndarray:
        """Platform pose q = [x, y, z, alpha, beta, gamma] of P in B, from the plant signals (or state)."""
        return np.array(self.pose_list(s))

    def pose_list(self, s, R=None) -> list[float]:
        """``pose`` as six floats (R: ``rotation(s)`` when the caller has it)."""
        r00, _, _, r10, _, _, r20, r21, r22 = self.rotation(s) if R is None else R
        k = self._platform_q + 4
        x, y, z = float(s[k]), float(s[k + 1]), float(s[k + 2])
        if self._R_BW is not None:
            x, y, z = (self._R_BW @ (np.array((x, y, z)) - self._p_WB)).tolist()
        return [
            x,
            y,
            z,
            math.atan2(r10, r00),
            -math.asin(min(1.0, max(-1.0, r20))),
            math.atan2(r21, r22),
        ]


class StewartPlantIO(LeafSystem):
    """The simulated machine's limb sensors, its simulation-only truth, and the external load on it.

    One Python system: with a sampled plant each one in the station costs a
    few microseconds a step even when idle (Drake asks every Python system
    for witness functions after each of the plant's unrestricted updates);
    with the station's unsampled plant, nothing, but each Python event does.

    - Limb sensors: every 1/sample_rate seconds (and at initialisation) the
      plant's limb lengths and rod-tip forces (``LegReadout``) go through
      ``LimbSensorModel`` (encoder quantisation, load-cell gain, offset,
      seeded noise) into the discrete state ``limb_readings_measured`` =
      [six lengths (m), six forces (N), samples taken]; the output port is
      that state (reading it runs no Python). The station splits it into
      ``limb_lengths_measured`` and ``limb_forces_measured``.
    - Truth (simulation only), computed only when evaluated, from
      ``truth_signals``: ``limb_lengths_true``, ``limb_forces_true`` and
      ``actuator_forces_true`` (F_i as the sensors take it: the net
      actuation, the reactions near a stroke limit), ``platform_pose_true``
      and ``external_wrench_true`` (the load as [F; M] at o1 in P).
    - External wrench: ``external_wrench`` = ``[F_B, M_B, p_PoQ_P]`` becomes
      ``applied_spatial_forces`` on the platform body, recomputed only when
      that input changes; unconnected means no load.

    .. pydrake_system::

        name: stewart_plant_io
        input_ports:
        - plant_signals
        - truth_signals
        - reaction_forces
        - external_wrench
        output_ports:
        - limb_readings_measured
        - limb_lengths_true
        - limb_forces_true
        - actuator_forces_true
        - platform_pose_true
        - external_wrench_true
        - applied_spatial_forces

    Connect ``plant_signals`` to ``add_plant_signals(builder, plant)``,
    ``truth_signals`` to ``add_truth_signals(builder, plant)`` and
    ``reaction_forces`` to the plant's reaction-forces output.

    When a sample is taken: a sample at t_k reads the state the plant's step
    at t_k produces, with that step's accelerations, actuation and reactions,
    so at each sample time the reading and the truth describe the same state.
    A sampled plant steps in an unrestricted update, which Drake applies
    before the discrete updates of the same instant: the sample reads its
    outputs as they are. An unsampled plant (the station's) steps in a
    discrete update, with the sample: the sample reads the state before the
    step and the outputs of the step it takes (computed once, for both), and
    ``LegReadout.post_step`` rebuilds the state after it. The readings are
    the same either way to round-off (``tests/test_plant_output_sampling.py``).
    The truth of a leg near its stroke limit reads the reactions, which an
    unsampled plant gives for the step it will take from the state the truth
    is read at: that leg's truth is then the next sample's step.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        model: StewartModel,
        sensors: LimbSensorConfig,
        initial_truth=None,
        faults: SensorFaults | None = None,
        encoder_offset=None,
    ):
        """Builds the system.

        Args:
            plant: The finalized plant.
            model: The Stewart model in it.
            sensors: Encoder and load-cell figures.
            initial_truth: (lengths, tip forces) of the platform resting at
                its initial pose, from statics. A sampled plant's outputs
                (net actuation, accelerations, reactions) are zero until its
                first step, so a sample at initialization would read the legs
                as unloaded; with this it reads these tip forces instead (and
                the lengths of the initial state), with either plant. None:
                sample as usual.
            faults: Faults to rehearse (``stations.faults``): they change the
                readings, and a shove the load, while they act. None: none.
            encoder_offset: Each encoder's zero offset, m (what it reads at
                zero joint-centre distance); None: zero.
        """
        super().__init__()
        self.set_name("stewart_plant_io")
        self._legs = LegReadout(plant, model)
        self._sensors = LimbSensorModel(sensors, encoder_offset)
        self._sampler = self._legs.make_sampler(self._sensors)
        self._body_index = model.platform.index()
        self._signals_in = self.DeclareVectorInputPort(PLANT_SIGNALS, self._legs.num_signals)
        self._truth_in = self.DeclareVectorInputPort(TRUTH_SIGNALS, self._legs.num_signals)
        self._reactions_in = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * self._legs.num_joints)
        )
        self._wrench_in = self.DeclareVectorInputPort("external_wrench", EXTERNAL_WRENCH_SIZE)

        self._faults = faults if faults is not None and faults.faults else None
        self._initial_forces = None if initial_truth is None else [float(f) for f in initial_truth[1]]
        self._readings = self.DeclareDiscreteState(13)  # six lengths, six forces, samples taken
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / sensors.sample_rate, 0.0, self._Sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._InitialSample)
        self.DeclareStateOutputPort("limb_readings_measured", self._readings)

        signals, reactions = {self._truth_in.ticket()}, {self._reactions_in.ticket()}
        wrench = {self._wrench_in.ticket()}
        if self._faults is not None and self._faults.has_shove:
            wrench.add(self.time_ticket())  # a shove comes and goes with time
        self.DeclareVectorOutputPort("limb_lengths_true", 6, self._CalcLengths, prerequisites_of_calc=signals)
        # Near a stroke limit the forces read the live signals too (_truth_step).
        step = signals | reactions | {self._signals_in.ticket()}
        self.DeclareVectorOutputPort("limb_forces_true", 6, self._CalcForces, prerequisites_of_calc=step)
        self.DeclareVectorOutputPort("actuator_forces_true", 6, self._CalcActuatorForces, prerequisites_of_calc=step)
        self.DeclareVectorOutputPort("platform_pose_true", 6, self._CalcPose, prerequisites_of_calc=signals)
        self.DeclareVectorOutputPort(
            "external_wrench_true", 6, self._CalcTrueWrench, prerequisites_of_calc=signals | wrench
        )
        self.DeclareAbstractOutputPort(
            "applied_spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._CalcSpatialForces,
            prerequisites_of_calc=wrench,
        )

    @property
    def legs(self) -> LegReadout:
        return self._legs

    @property
    def sensor_config(self) -> LimbSensorConfig:
        return self._sensors.config

    def _Sample(self, context, discrete_state):
        signals = self._signals_in.Eval(context)
        # discrete_state arrives holding the current values (Drake's contract for update handlers).
        readings = discrete_state.get_mutable_value(self._readings)
        k = int(readings[12])
        if self._faults is None:
            if self._sampler(signals, k, readings):  # the compiled model, in place
                readings[12] = k + 1.0
                return
            measured = self._general_sample(context, signals, k)
        else:
            previous = readings[:12].tolist()
            fast = self._sampler(signals, k, readings)
            measured = readings[:12].tolist() if fast else self._general_sample(context, signals, k)
            legs, s = self._legs, signals.tolist()
            self._faults.apply(context.get_time(), measured, previous, lambda: legs.pose(legs.post_step(s)))
        readings[:] = measured + [k + 1.0]

    def _general_sample(self, context, signals, k: int) -> list[float]:
        """Sample k's readings by the Python model, the reactions read for a leg near a stroke limit."""
        legs = self._legs
        after = legs.post_step(signals.tolist())
        axial = legs.axial_forces(after, lambda: legs.axial_reactions(self._reactions_in.Eval(context)))
        return self._sensors.measure(k, legs.lengths(after), legs.tip_forces(after, axial))

    def _InitialSample(self, context, discrete_state):
        if self._initial_forces is None:
            self._Sample(context, discrete_state)
            return
        signals = self._signals_in.Eval(context)
        readings = discrete_state.get_mutable_value(self._readings)
        measured = self._sensors.measure(0, list(self._legs.lengths(signals)), self._initial_forces)
        if self._faults is not None:
            self._faults.apply(context.get_time(), measured, measured[:], lambda: self._legs.pose(signals))
        readings[:] = measured + [1.0]

    def _wrench(self, context) -> np.ndarray:
        if not self._wrench_in.HasValue(context):
            return np.zeros(EXTERNAL_WRENCH_SIZE)
        return self._wrench_in.Eval(context)

    def _CalcLengths(self, context, output: BasicVector):
        output.SetFromVector(self._legs.lengths(self._truth_in.Eval(context)))

    def _truth_step(self, context) -> tuple[list[float], list[float], list[float]]:
        """Lengths, rod-tip forces and actuator forces (tension positive) of the step that led to this state.

        Leg by leg: away from its stroke limits from the truth signals alone;
        near one (or with damped prismatic joints) from the reactions, which
        an unsampled plant gives for the step it will take from here: such a
        leg's truth is then that step, as the next sample will read it.
        """
        s = self._truth_in.Eval(context).tolist()
        legs = self._legs
        axial = legs.axial_forces(s)
        if axial is not None:
            return legs.lengths(s), legs.tip_forces(s, axial), [-f for f in axial]
        reactions = legs.axial_reactions(self._reactions_in.Eval(context))
        if not legs.predicts:  # a sampled plant's reactions are the step it took, as its signals are
            axial = legs.axial_forces(s, lambda: reactions)
            return legs.lengths(s), legs.tip_forces(s, axial), [-f for f in axial]
        # An unsampled plant's reactions are the step it will take: a leg near its limit reads that step
        # whole, as the next sample will (the others, the step held).
        near = legs.near_limits(s)
        held = legs.tip_forces(s, [s[i] for i in legs.actuation_index])
        after = legs.post_step(self._signals_in.Eval(context).tolist())
        axial = legs.axial_forces(after, lambda: reactions)
        ahead = legs.tip_forces(after, axial)
        tip = [a if n else h for n, a, h in zip(near, ahead, held, strict=True)]
        actuator = [-(a if n else s[i]) for n, a, i in zip(near, axial, legs.actuation_index, strict=True)]
        return legs.lengths(s), tip, actuator

    def _CalcForces(self, context, output: BasicVector):
        output.SetFromVector(self._truth_step(context)[1])

    def _CalcActuatorForces(self, context, output: BasicVector):
        output.SetFromVector(self._truth_step(context)[2])

    def _CalcPose(self, context, output: BasicVector):
        output.SetFromVector(self._legs.pose_list(self._truth_in.Eval(context)))

    def _shoves(self, context) -> list:
        return self._faults.shoves(context.get_time()) if self._faults is not None else []

    def _CalcTrueWrench(self, context, output: BasicVector):
        R = self._legs.rotation(self._truth_in.Eval(context))
        total = wrench_in_platform(self._wrench(context).tolist(), R)
        for shove in self._shoves(context):
            total = [a + b for a, b in zip(total, wrench_in_platform(list(shove), R), strict=True)]
        output.SetFromVector(total)

    def _CalcSpatialForces(self, context, output: AbstractValue):
        forces = applied_spatial_forces(self._body_index, self._wrench(context))
        for shove in self._shoves(context):
            forces += applied_spatial_forces(self._body_index, shove)
        output.set_value(forces)
