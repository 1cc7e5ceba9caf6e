"""The docking law as a LeafSystem: compensated wrench -> the set-point velocity asked for, and a status.

The law is ``spft_drake.core.docking.docking_step`` (how the hand is told from
the contact, the compliance, the force limit, the jam). It reads only what the
estimator makes of the station port contract (the compensated wrench and the
FK pose), so it runs unchanged on hardware; the pins' places on the component
and the handle are data (``models/mating_fixture.yaml``, the scenario's
``operator.handle_point``).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from spft_drake.core.docking import (
    STATUS_SIZE,
    DockingConfig,
    DockingGeometry,
    docking_step,
    initial_state,
)
from spft_drake.core.fault_monitor import SAMPLE_SIZE
from spft_drake.core.wrench import leg_wrench
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID

#: Layout of the ``twist_request`` output (the controller's ``twist_request`` input).
TWIST_REQUEST_ACTIVE = 0  # 1.0: follow the twist instead of the intention
TWIST_REQUEST_TWIST = slice(1, 7)  # [v of the centre; omega], in B (m/s, rad/s)
TWIST_REQUEST_CENTRE = slice(7, 10)  # the point whose velocity v is, in P (m)
TWIST_REQUEST_SIZE = 10


class DockingSystem(LeafSystem):
    """Asks the controller for the docking law's set-point velocity.

    .. pydrake_system::

        name: docking
        input_ports:
        - external_wrench
        - X_BP
        - hold (optional)
        - fk_status (optional)
        - limb_forces_sampled (optional)
        - limb_samples (optional)
        output_ports:
        - twist_request
        - docking_status

    ``external_wrench`` (6) is the compensated wrench [F; M] at o1 in P (the
    intention's input, unfiltered); ``X_BP`` (6) the FK pose. ``hold`` (1),
    optional, > 0.5 while something else drives the platform (the
    calibration run; unconnected: never): the law then asks for nothing and
    its state rests, so that it starts afresh (its hand estimate taken from
    the first sample). ``fk_status`` (FK's), optional: while it says the
    pose is not valid the law asks for rest and its state holds (a wrench
    resolved at a wrong pose is not a contact). ``limb_forces_sampled`` (6, FK's: the load-cell
    forces of the sample the wrench was resolved from) and ``limb_samples``
    (the fault monitor's window of the last sensor samples, newest first,
    ``core.fault_monitor.SAMPLE_SIZE`` each), optional and together: the law
    then reads the wrench of the window's mean forces, ``external_wrench +
    G (mean f - f sampled)``, which has a fifth of one sample's noise
    variance over a window of five (the contact is stiff: the law cannot
    filter long). ``twist_request`` (``TWIST_REQUEST_SIZE``)
    is [active, twist in B, centre in P] (the velocity of the compliance
    centre and omega, and the centre); ``docking_status`` (``core.docking.STATUS_SIZE``)
    the law's status (``core.docking.STATUS_*``).

    Every ``period`` a discrete update steps the law. ``twist_request`` is
    computed from this sample's inputs and the state before the update (the
    same step), so a controller updating at the same instant reads this
    sample's request, not the last one's. The step is computed once per
    sample, into a cache entry that the output and the update both read.
    """

    def __init__(self, config: DockingConfig, geometry: DockingGeometry, period: float, platform=None, window: int = 0):
        """Builds the system.

        Args:
            config: The law's numbers.
            geometry: Axis, compliance centre and handle, in P.
            period: The law's period, s.
            platform: The nominal ``PlatformGeometry`` (its G), needed with ``window``.
            window: Samples in ``limb_samples`` (0: no such inputs).
        """
        super().__init__()
        config.validate()
        self._config = config
        self._geometry = geometry
        self._platform = platform
        self._window = int(window)
        self._period = float(period)
        self._wrench_port = self.DeclareVectorInputPort("external_wrench", 6)
        self._pose_port = self.DeclareVectorInputPort("X_BP", 6)
        self._hold_port = self.DeclareVectorInputPort("hold", 1)
        self._fk_status_port = self.DeclareVectorInputPort("fk_status", FK_STATUS_SIZE)
        if self._window:
            self._sampled_port = self.DeclareVectorInputPort("limb_forces_sampled", 6)
            self._samples_port = self.DeclareVectorInputPort("limb_samples", SAMPLE_SIZE * self._window)
        self._initial = initial_state()
        self._state_index = self.DeclareDiscreteState(BasicVector(self._initial))
        self._status_index = self.DeclareDiscreteState(STATUS_SIZE)
        # The law stepped on this Context's inputs and state, once: the output and the update both read it.
        self._stepped = self.DeclareCacheEntry(
            "the docking law stepped on this sample: (state, twist, status)",
            ValueProducer(allocate=lambda: AbstractValue.Make(((), (), ())), calc=self._CalcStep),
        )
        self.DeclareVectorOutputPort("twist_request", TWIST_REQUEST_SIZE, self._CalcTwistRequest)
        self.DeclareStateOutputPort("docking_status", self._status_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)
        self.set_name("docking")

    @property
    def config(self) -> DockingConfig:
        return self._config

    @property
    def geometry(self) -> DockingGeometry:
        return self._geometry

    def _active(self, context) -> bool:
        return not (self._hold_port.HasValue(context) and self._hold_port.Eval(context)[0] > 0.5)

    def _valid(self, context) -> bool:
        return not self._fk_status_port.HasValue(context) or self._fk_status_port.Eval(context)[FK_STATUS_VALID] > 0.5

    def _step(self, context):
        state = context.get_discrete_state(self._state_index).get_value()
        wrench = self._wrench_port.Eval(context)
        pose = self._pose_port.Eval(context)
        if self._window and self._samples_port.HasValue(context):
            samples = self._samples_port.Eval(context).reshape(self._window, SAMPLE_SIZE)
            mean = samples[:, 6:12].mean(axis=0)
            wrench = wrench + leg_wrench(self._platform, pose, mean - self._sampled_port.Eval(context))
        return docking_step(
            state,
            wrench,
            pose,
            self._geometry,
            self._config,
            self._period,
        )

    def _CalcStep(self, context, value):
        value.set_value(self._step(context))

    def _Update(self, context, discrete_state):
        if not self._active(context):
            if not np.array_equal(context.get_discrete_state(self._state_index).get_value(), self._initial):
                discrete_state.set_value(self._state_index, self._initial)
            return
        if not self._valid(context):
            return
        state, _, status = self._stepped.Eval(context)
        discrete_state.set_value(self._state_index, state)
        discrete_state.set_value(self._status_index, status)

    def _CalcTwistRequest(self, context, output):
        if not self._active(context):
            output.SetZero()
            return
        if not self._valid(context):
            output.set_value(np.concatenate([[1.0], np.zeros(6), self._geometry.centre]))
            return
        _, twist, _ = self._stepped.Eval(context)
        output.set_value(np.concatenate([[1.0], twist, self._geometry.centre]))
