"""The fault monitor as a LeafSystem: every sensor sample checked, one Python call per check.

A thin wrapper over ``spft_drake.core.fault_monitor`` (the checks and their
limits). It reads only what the station port contract gives (encoder
lengths, load-cell forces, the station's status, the command sent to it) and
what the estimator chain and the controller derive from it (FK status and
pose, the compensated wrench, the intention, the controller's status), so it
runs unchanged on the simulated station and on a machine.

``add_sample_window`` puts in front of it a sample window (one C++
zero-order hold that shifts itself): each check sees the last
``check_period / sample_period`` samples of [lengths, forces, command], so
at 200 Hz nothing of the 1 kHz stream goes unseen while Python runs once
per 5 ms. The batch is checked once per tick, into a cache entry: the
``fault_status`` output is computed from it when read, so the controller,
reading it at the same tick, stops on the batch just checked (no one-check
lag), and a periodic update at the same ticks remembers the verdict.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem, OutputPort, ValueProducer
from pydrake.systems.primitives import Demultiplexer, Multiplexer, ZeroOrderHold

from spft_drake.core.fault_monitor import (
    FAULT_CODES,
    FAULT_STATUS_ACTIVE,
    FAULT_STATUS_ARMED,
    FAULT_STATUS_CAUSE,
    FAULT_STATUS_COUNT,
    FAULT_STATUS_DETECTED,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_LIMB,
    FAULT_STATUS_SIZE,
    FAULT_STATUS_TIME,
    FAULT_STATUS_VALUE,
    SAMPLE_SIZE,
    FaultChecker,
    MonitorLimits,
)
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.stations.contract import (
    STATION_STATUS_CLOCK,
    STATION_STATUS_FAULT,
    STATION_STATUS_PROTECTIVE_STOP,
    STATION_STATUS_SEQUENCE_GAP,
    STATION_STATUS_SIZE,
    STATION_STATUS_STALE,
    STATION_STATUS_TRIPS,
    station_ok,
)
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_HELD,
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_SIZE,
)
from spft_drake.systems.forward_kinematics import FK_STATUS_RESIDUAL, FK_STATUS_SIZE, FK_STATUS_VALID
from spft_drake.systems.intention_recognition import INTENTION_MOTION, INTENTION_SIZE

# Layout of the latch state group.
_REENABLE_SEEN = FAULT_STATUS_SIZE  # 1.0 if reenable was > 0.5 at the last check
_TRIPS_SEEN = FAULT_STATUS_SIZE + 1  # station trips at the last check
_LAST_CHECK = FAULT_STATUS_SIZE + 2  # time of the last check, s (NaN: none yet)
_UP_BATCHES = FAULT_STATUS_SIZE + 3  # batches in a row with the link up, before arming
_LATCH_SIZE = FAULT_STATUS_SIZE + 4

#: Which station_status entry names a trip's cause, in order of precedence.
_STATION_CAUSES = (
    (STATION_STATUS_CLOCK, FAULT_CODES["station_clock"]),
    (STATION_STATUS_STALE, FAULT_CODES["station_stale"]),
    (STATION_STATUS_SEQUENCE_GAP, FAULT_CODES["station_sequence_gap"]),
    (STATION_STATUS_FAULT, FAULT_CODES["station_limb_flag"]),
    (STATION_STATUS_PROTECTIVE_STOP, FAULT_CODES["station_machine_stop"]),
)


class FaultMonitor(LeafSystem):
    """Latches the first sign of a faulty sensor, link or load, with its cause and limb.

    .. pydrake_system::

        name: fault_monitor
        input_ports:
        - limb_samples
        - fk_status
        - X_BP
        - external_wrench (optional)
        - station_status (optional)
        - intention (optional)
        - controller_status (optional)
        - reenable (optional)
        output_ports:
        - fault_status

    ``limb_samples`` (``SAMPLE_SIZE`` x ``samples_per_check``) is the sample
    window: per sample six lengths (m), six forces (N) and the six commanded
    lengths (m) the legs were following, newest first (``add_sample_window``
    builds it). ``fk_status`` and ``X_BP`` are the forward kinematics'
    outputs, ``external_wrench`` the compensated wrench the intention reads,
    ``station_status`` the station's, ``intention`` and
    ``controller_status`` tell when the loop is at rest and idle (the
    single-cell drift check runs only then; unconnected: never) and when a
    calibration run holds it (the compensated wrench is not checked then:
    its gravity model is not identified yet).
    ``reenable`` rising through 0.5 clears a latched fault whose cause is no
    longer present.

    ``fault_status`` (``FAULT_STATUS_SIZE``) is laid out by the
    ``FAULT_STATUS_*`` constants of ``spft_drake.core.fault_monitor``; read
    between two checks it is the last check's verdict. The monitor arms once
    it has seen a healthy machine (station OK, FK valid, finite readings)
    for long enough to fill its memory: before that (a link
    still coming up) nothing latches; from then on a fault latches at once,
    also one present from the start.
    """

    def __init__(
        self,
        geometry: PlatformGeometry,
        limits: MonitorLimits,
        check_period: float,
        samples_per_check: int,
    ):
        """Builds the system.

        Args:
            geometry: The platform (the estimator's nominal model).
            limits: The checks' numbers (``core.fault_monitor.monitor_limits``).
            check_period: How often a batch is checked, s.
            samples_per_check: Samples in the window (check period / sample period).
        """
        super().__init__()
        if not (math.isfinite(check_period) and check_period > 0):
            raise ValueError(f"check_period must be positive and finite, got {check_period!r}")
        if int(samples_per_check) != samples_per_check or samples_per_check < 1:
            raise ValueError(f"samples_per_check must be a positive integer, got {samples_per_check!r}")
        self._checker = FaultChecker(limits, geometry)
        self._limits = limits
        self._period = float(check_period)
        self._n = int(samples_per_check)
        # Batches until the checker's memory (command history, last sample) is all real samples.
        self._batches_to_arm = 1 + math.ceil((limits.command_lag + 2) / self._n)
        self._samples_port = self.DeclareVectorInputPort("limb_samples", SAMPLE_SIZE * self._n)
        self._fk_status_port = self.DeclareVectorInputPort("fk_status", FK_STATUS_SIZE)
        self._pose_port = self.DeclareVectorInputPort("X_BP", 6)
        self._wrench_port = self.DeclareVectorInputPort("external_wrench", 6)
        self._station_port = self.DeclareVectorInputPort("station_status", STATION_STATUS_SIZE)
        self._intention_port = self.DeclareVectorInputPort("intention", INTENTION_SIZE)
        self._controller_port = self.DeclareVectorInputPort("controller_status", CONTROLLER_STATUS_SIZE)
        self._reenable_port = self.DeclareVectorInputPort("reenable", 1)
        self._memory_index = self.DeclareDiscreteState(BasicVector(self._checker.initial_memory()))
        latch = np.zeros(_LATCH_SIZE)
        latch[FAULT_STATUS_TIME] = latch[FAULT_STATUS_VALUE] = latch[_LAST_CHECK] = math.nan
        latch[FAULT_STATUS_DETECTED] = math.nan
        self._latch_index = self.DeclareDiscreteState(BasicVector(latch))
        # The batch's verdict, computed once per Context: the output and the update both read it.
        self._verdict = self.DeclareCacheEntry(
            "the batch checked at this tick: (checker memory, latch)",
            ValueProducer(allocate=lambda: AbstractValue.Make(([], [])), calc=self._CalcVerdict),
        )
        self.DeclareVectorOutputPort("fault_status", FAULT_STATUS_SIZE, self._CalcStatus)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Remember)
        self.set_name("fault_monitor")

    @property
    def limits(self) -> MonitorLimits:
        return self._limits

    def _CalcVerdict(self, context, value):
        value.set_value(self._assess(context))

    def _CalcStatus(self, context, output):
        output.SetFromVector(self._verdict.Eval(context)[1][:FAULT_STATUS_SIZE])

    def _Remember(self, context, discrete_state):
        memory, latch = self._verdict.Eval(context)
        discrete_state.set_value(self._memory_index, np.array(memory))
        if latch != context.get_discrete_state(self._latch_index).get_value().tolist():
            discrete_state.set_value(self._latch_index, np.array(latch))

    def _assess(self, context) -> tuple[list, list]:
        """(checker memory, latch) after the batch at the Context's time."""
        t = context.get_time()
        latch = context.get_discrete_state(self._latch_index).get_value().tolist()
        memory = context.get_discrete_state(self._memory_index).get_value()  # check_window copies it
        ticks = t / self._period
        if abs(ticks - round(ticks)) > 1e-6 or abs(t - latch[_LAST_CHECK]) < 1e-6 * self._period:
            # Between checks, or just after one (a reader at another time): the window has moved on
            # since the last batch, or this batch is done; the verdict is the last check's.
            return memory, latch
        latch[_LAST_CHECK] = t
        window = self._samples_port.Eval(context)  # newest first
        fk = self._fk_status_port.Eval(context)
        fk_valid = fk[FK_STATUS_VALID] > 0.5
        station_cause, station_fine = 0, True
        if self._station_port.HasValue(context):
            station = self._station_port.Eval(context)
            station_fine = station_ok(station)
            trips = float(station[STATION_STATUS_TRIPS])
            if trips > latch[_TRIPS_SEEN]:
                station_cause = next(
                    (code for index, code in _STATION_CAUSES if station[index] > 0.5), FAULT_CODES["station_stale"]
                )
            latch[_TRIPS_SEEN] = trips
        at_rest_idle = held = False
        if self._controller_port.HasValue(context):
            status = self._controller_port.Eval(context)
            # Held: a calibration run drives the legs, the gravity model is not identified yet, so the
            # compensated wrench means nothing (the limb forces are still checked).
            held = status[CONTROLLER_STATUS_HELD] > 0.5
            at_rest_idle = (
                self._intention_port.HasValue(context)
                and self._intention_port.Eval(context)[INTENTION_MOTION] == 0.0
                and not status[CONTROLLER_STATUS_MOVING] > 0.5
                and not held
                and not status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
            )
        wrench = self._wrench_port.Eval(context) if self._wrench_port.HasValue(context) and not held else None
        finding, memory = self._checker.check_window(
            window,
            memory,
            fk_valid=fk_valid,
            fk_residual=float(fk[FK_STATUS_RESIDUAL]),
            wrench=wrench,
            pose=self._pose_port.Eval(context) if at_rest_idle else None,
            at_rest_idle=at_rest_idle,
            station_cause=station_cause,
        )
        if not latch[FAULT_STATUS_ARMED] > 0.5:
            # Arm once the link is up (station OK, FK solving, finite readings) for enough batches that the
            # checker's memory holds real samples only (the window's holds start at zero); a machine
            # faulty from the start is then caught at the next batch.
            if station_fine and fk_valid and np.isfinite(window).all():
                latch[_UP_BATCHES] += 1.0
                if latch[_UP_BATCHES] >= self._batches_to_arm:
                    latch[FAULT_STATUS_ARMED] = 1.0
            else:
                latch[_UP_BATCHES] = 0.0
            return memory, latch
        active = finding.cause if finding is not None else 0
        latch[FAULT_STATUS_ACTIVE] = float(active)
        reenable = self._reenable_port.HasValue(context) and self._reenable_port.Eval(context)[0] > 0.5
        rising = reenable and not latch[_REENABLE_SEEN] > 0.5
        latch[_REENABLE_SEEN] = float(reenable)
        if latch[FAULT_STATUS_FAULTED] > 0.5 and rising and not active:
            latch[FAULT_STATUS_FAULTED] = 0.0
        if active and not latch[FAULT_STATUS_FAULTED] > 0.5:
            dt = self._limits.sample_period
            sample = finding.sample if finding.sample >= 0 else self._n - 1
            latch[FAULT_STATUS_FAULTED] = 1.0
            latch[FAULT_STATUS_CAUSE] = float(finding.cause)
            latch[FAULT_STATUS_LIMB] = float(finding.limb)
            # The newest sample of the window was taken one sample period before the check.
            latch[FAULT_STATUS_TIME] = t - (self._n - sample) * dt
            latch[FAULT_STATUS_VALUE] = finding.value
            latch[FAULT_STATUS_DETECTED] = t
            latch[FAULT_STATUS_COUNT] += 1.0
        return memory, latch


def add_sample_window(
    builder: DiagramBuilder,
    lengths: OutputPort,
    forces: OutputPort,
    command: OutputPort,
    sample_period: float,
    samples: int,
    name: str = "fault_monitor",
) -> OutputPort:
    """The last ``samples`` sensor samples as one vector, newest first, from one C++ zero-order hold.

    Each sample is [lengths (6), forces (6), command (6)] as they stood at a
    sample tick. One hold of the ``samples - 1`` samples before the newest
    shifts itself: at each tick it takes the newest sample and the first
    ``samples - 2`` it held (one periodic event for the whole window). The
    systems are named ``<name>_sample``, ``<name>_history``, ``<name>_shift``,
    ``<name>_kept`` and ``<name>_window``.

    Returns:
        The window's output port (``SAMPLE_SIZE * samples``).
    """
    now = builder.AddNamedSystem(f"{name}_sample", Multiplexer([6, 6, 6]))
    builder.Connect(lengths, now.get_input_port(0))
    builder.Connect(forces, now.get_input_port(1))
    builder.Connect(command, now.get_input_port(2))
    if samples == 1:
        return now.get_output_port()
    older = SAMPLE_SIZE * (samples - 1)
    hold = builder.AddNamedSystem(f"{name}_history", ZeroOrderHold(sample_period, older))
    if samples == 2:
        builder.Connect(now.get_output_port(), hold.get_input_port())
    else:
        shift = builder.AddNamedSystem(f"{name}_shift", Multiplexer([SAMPLE_SIZE, older - SAMPLE_SIZE]))
        kept = builder.AddNamedSystem(f"{name}_kept", Demultiplexer([older - SAMPLE_SIZE, SAMPLE_SIZE]))
        builder.Connect(now.get_output_port(), shift.get_input_port(0))
        builder.Connect(hold.get_output_port(), kept.get_input_port())
        builder.Connect(kept.get_output_port(0), shift.get_input_port(1))
        builder.Connect(shift.get_output_port(), hold.get_input_port())
    window = builder.AddNamedSystem(f"{name}_window", Multiplexer([SAMPLE_SIZE, older]))
    builder.Connect(now.get_output_port(), window.get_input_port(0))
    builder.Connect(hold.get_output_port(), window.get_input_port(1))
    return window.get_output_port()
