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
from pydrake.systems.primitives import Multiplexer

from spft_drake.multibody.external_wrench import EXTERNAL_WRENCH_SIZE, applied_spatial_forces, wrench_in_platform
from spft_drake.multibody.plant import StewartModel
from spft_drake.systems.limb_sensors import LimbSensorConfig, LimbSensorModel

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
        # row e_z^T R_BC_i of the universal joint's parent frame (the leg axis there is
        # [sin t1, -sin t0 cos t1, cos t0 cos t1]).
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
                    *(float(model.R_BC[i, 2, k]) for k in range(3)),
                )
            )
        self._length_index = [leg[4] for leg in self._legs]
        self._actuation_is_axial_force = all(float(p.default_damping()) == 0.0 for p in model.prismatic_joints)
        self._platform_q = model.platform.floating_positions_start()

    def lengths(self, s) -> list[float]:
        """Limb lengths (m) from the plant signals."""
        return [float(s[k]) for k in self._length_index]

    def axial_reactions(self, reactions) -> list[float]:
        """F_i: the prismatic joints' axial reaction on the rods (N), from the reaction-forces output."""
        return [reactions[leg[8]].translational()[2] for leg in self._legs]

    def lengths_and_tip_forces(self, s: list[float], reactions=None) -> tuple[list[float], list[float]] | None:
        """Limb lengths (m) and rod-tip forces (N, tension positive), six floats each.

        Args:
            s: The plant signals ``[x; v'; u]`` as a list.
            reactions: The reaction-forces output. If None, F_i comes from the
                net actuation, and the result is None when a leg is too close
                to a stroke limit for that (call again with the reactions).
        """
        if reactions is None and not self._actuation_is_axial_force:
            return None
        m, s_rod, g, margin = self._m_rod, self._s_rod, self._g, self._margin
        cos, sin = math.cos, math.sin
        lengths, forces = [], []
        for a, b, ad, bd, li, ldi, lddi, ui, j, lower, upper, rz0, rz1, rz2 in self._legs:
            l = s[li]
            if reactions is None:
                clear = 1e-3 + margin * abs(s[ldi])
                if not lower + clear < l < upper - clear:
                    return None
                F = s[ui]
            else:
                F = reactions[j].translational()[2]
            t0, t1, t0d, t1d = s[a], s[b], s[ad], s[bd]
            c1 = cos(t1)
            w0 = t0d * c1
            u_z = rz0 * sin(t1) - rz1 * sin(t0) * c1 + rz2 * cos(t0) * c1
            axial_acc = s[lddi] - (l - s_rod) * (w0 * w0 + t1d * t1d)
            lengths.append(l)
            forces.append(m * (axial_acc + g * u_z) - F)
        return lengths, forces

    def make_sampler(self, sensors: LimbSensorModel) -> Callable[[list[float], int], list[float] | None]:
        """A function ``(s, k) -> sample k's twelve readings`` for these sensors: the per-sample hot path.

        It computes ``sensors.measure(k, *self.lengths_and_tip_forces(s))`` in
        one loop over precomputed per-leg tables: the same operations in the
        same order, so the same doubles (a test checks), at less cost per
        sample. It returns None where ``lengths_and_tip_forces(s)`` does.
        """
        table = [
            (*leg, gain, offset, i)
            for i, (leg, gain, offset) in enumerate(zip(self._legs, sensors.gain, sensors.offset, strict=True))
        ]
        m, s_rod, g, margin = self._m_rod, self._s_rod, self._g, self._margin
        res = sensors.resolution
        noise = sensors.noise
        cos, sin = math.cos, math.sin
        if not self._actuation_is_axial_force:
            return lambda s, k: None

        def measured(s: list[float], k: int) -> list[float] | None:
            encoder, load_cell, common = noise(k)
            readings = [0.0] * 12
            for a, b, ad, bd, li, ldi, lddi, ui, _, lower, upper, rz0, rz1, rz2, gain, offset, i in table:
                l = s[li]
                clear = 1e-3 + margin * abs(s[ldi])
                if not lower + clear < l < upper - clear:
                    return None
                t0, t1, t0d, t1d = s[a], s[b], s[ad], s[bd]
                c1 = cos(t1)
                w0 = t0d * c1
                u_z = rz0 * sin(t1) - rz1 * sin(t0) * c1 + rz2 * cos(t0) * c1
                axial_acc = s[lddi] - (l - s_rod) * (w0 * w0 + t1d * t1d)
                readings[i] = res * round((l + encoder[i]) / res) if res else l + encoder[i]
                readings[6 + i] = gain * (m * (axial_acc + g * u_z) - s[ui]) + offset + load_cell[i] + common
            return readings

        return measured

    def rotation(self, s) -> tuple[float, ...]:
        """R_BP of the platform, row by row (nine floats), from the plant signals (or state)."""
        k = self._platform_q
        w, a, b, c = (float(x) for x in s[k : k + 4])
        n = 1.0 / math.sqrt(w * w + a * a + b * b + c * c)
        w, a, b, c = w * n, a * n, b * n, c * n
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
        return [
            float(s[k]),
            float(s[k + 1]),
            float(s[k + 2]),
            math.atan2(r10, r00),
            -math.asin(min(1.0, max(-1.0, r20))),
            math.atan2(r21, r22),
        ]


class StewartPlantIO(LeafSystem):
    """The simulated machine's limb sensors, its simulation-only truth, and the external load on it.

    One Python system, because each one in the station costs a few
    microseconds a step even when idle (Drake asks every Python system for
    witness functions and notifies its ports at every step).

    - Limb sensors: every 1/sample_rate seconds (and at initialisation) the
      plant's limb lengths and rod-tip forces (``LegReadout``) go through
      ``LimbSensorModel`` (encoder quantisation, load-cell gain, offset,
      seeded noise) into the discrete state ``limb_readings_measured`` =
      [six lengths (m), six forces (N), samples taken]; the output port is
      that state (reading it runs no Python). The station splits it into
      ``limb_lengths_measured`` and ``limb_forces_measured``.
    - Truth (simulation only), computed only when evaluated:
      ``limb_lengths_true``, ``limb_forces_true`` (from the reactions),
      ``actuator_forces_true``, ``platform_pose_true`` and
      ``external_wrench_true`` (the load as [F; M] at o1 in P).
    - External wrench: ``external_wrench`` = ``[F_B, M_B, p_PoQ_P]`` becomes
      ``applied_spatial_forces`` on the platform body, recomputed only when
      that input changes; unconnected means no load.

    .. pydrake_system::

        name: stewart_plant_io
        input_ports:
        - plant_signals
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

    Connect ``plant_signals`` to ``add_plant_signals(builder, plant)`` and
    ``reaction_forces`` to the plant's reaction-forces output. The plant steps
    in an unrestricted update, which Drake applies before the discrete
    updates of the same instant: a sample reads the state the plant's step
    has just produced, with that step's reactions and accelerations (sampled
    plant outputs, the default), so at each sample time the reading and the
    truth describe the same state.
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
                its initial pose, from statics. The plant's sampled outputs
                (net actuation, accelerations, reactions) are zero until its
                first step, so a sample at initialization would read the legs
                as unloaded; with this it reads these tip forces instead (and
                the lengths from the state, as always). None: sample as usual.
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

        signals, reactions = {self._signals_in.ticket()}, {self._reactions_in.ticket()}
        wrench = {self._wrench_in.ticket()}
        if self._faults is not None and self._faults.has_shove:
            wrench.add(self.time_ticket())  # a shove comes and goes with time
        self.DeclareVectorOutputPort("limb_lengths_true", 6, self._CalcLengths, prerequisites_of_calc=signals)
        self.DeclareVectorOutputPort("limb_forces_true", 6, self._CalcForces, prerequisites_of_calc=signals | reactions)
        self.DeclareVectorOutputPort(
            "actuator_forces_true", 6, self._CalcActuatorForces, prerequisites_of_calc=reactions
        )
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
        s = self._signals_in.Eval(context).tolist()
        # discrete_state arrives holding the current values (Drake's contract for update handlers).
        readings = discrete_state.get_mutable_value(self._readings)
        k = int(readings[12])
        try:
            measured = self._sampler(s, k)
        except (ValueError, OverflowError):  # a non-finite length: the general path carries the nan through
            measured = None
        if measured is None:  # near a stroke limit, where the reactions carry the end stop's force too
            truth = self._legs.lengths_and_tip_forces(s) or self._legs.lengths_and_tip_forces(
                s, self._reactions_in.Eval(context)
            )
            measured = self._sensors.measure(k, *truth)
        if self._faults is not None:
            measured = list(measured)
            self._faults.apply(context.get_time(), measured, readings[:12].tolist(), lambda: self._legs.pose(s))
        readings[:] = measured + [k + 1.0]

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
        output.SetFromVector(self._legs.lengths(self._signals_in.Eval(context)))

    def _CalcForces(self, context, output: BasicVector):
        s = self._signals_in.Eval(context).tolist()
        output.SetFromVector(self._legs.lengths_and_tip_forces(s, self._reactions_in.Eval(context))[1])

    def _CalcActuatorForces(self, context, output: BasicVector):
        output.SetFromVector([-f for f in self._legs.axial_reactions(self._reactions_in.Eval(context))])

    def _CalcPose(self, context, output: BasicVector):
        output.SetFromVector(self._legs.pose_list(self._signals_in.Eval(context)))

    def _shoves(self, context) -> list:
        return self._faults.shoves(context.get_time()) if self._faults is not None else []

    def _CalcTrueWrench(self, context, output: BasicVector):
        R = self._legs.rotation(self._signals_in.Eval(context))
        total = wrench_in_platform(self._wrench(context).tolist(), R)
        for shove in self._shoves(context):
            total = [a + b for a, b in zip(total, wrench_in_platform(list(shove), R), strict=True)]
        output.SetFromVector(total)

    def _CalcSpatialForces(self, context, output: AbstractValue):
        forces = applied_spatial_forces(self._body_index, self._wrench(context))
        for shove in self._shoves(context):
            forces += applied_spatial_forces(self._body_index, shove)
        output.set_value(forces)
