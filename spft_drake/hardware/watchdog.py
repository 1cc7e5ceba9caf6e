"""The hardware station's two Python systems: the status watchdog and the command sender.

``StatusWatchdog`` turns the newest ``stewart_status`` the LCM subscriber
holds into the station's measured ports and ``station_status`` (fresh,
stale, sequence gap, fault, protective stop, trips). ``CommandSender`` turns
the station's ``limb_length_command`` input into a ``stewart_command`` for
the LCM publisher, with ``enable`` false while the status is not fresh or a
limb is faulty, so that the machine holds position on its side too.

Both run only on hardware, where the diagram is paced to the wall clock:
their Python calls cost nothing that matters there.
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.hardware.config import WatchdogConfig
from spft_drake.hardware.messages import command_message, no_command, no_status
from spft_drake.stations.contract import (
    STATION_STATUS_CLOCK,
    STATION_STATUS_FAULT,
    STATION_STATUS_FRESH,
    STATION_STATUS_PROTECTIVE_STOP,
    STATION_STATUS_SEQUENCE_GAP,
    STATION_STATUS_SIZE,
    STATION_STATUS_STALE,
    STATION_STATUS_TRIPS,
)

# Layout of the watchdog's memory (one discrete state group).
_SEQ = 0  # sequence of the newest status seen at a tick (-1: none yet)
_PREVIOUS_SEQ = 1  # sequence of the status seen before that one (-1: none)
_ARRIVAL = 2  # time of the tick that first saw the newest status, s (NaN: none yet)
_TRIPS = 3  # OK -> not OK transitions so far
_WAS_OK = 4  # 1.0 if the station was OK at the last tick
_OK_SINCE = 5  # start-up: since when the link has been fresh and faultless, s (NaN: it is not)
_ESTABLISHED = 6  # 1.0 once it has been so for settle_time
_UTIME = 7  # machine time of the newest status, s (NaN: none yet)
_OFFSET = 8  # recent average of arrival - machine time, s (NaN: none yet)
_CLOCK_BAD = 9  # 1.0 while the newest status's time stamp went back or is off the average
_MEMORY_SIZE = 10

# Slack of time comparisons: tick times are multiples of the period.
_TIME_SLACK = 1e-9


class StatusWatchdog(LeafSystem):
    """The machine's newest status as the station's measured ports, and whether to trust it.

    .. pydrake_system::

        name: status_watchdog
        input_ports:
        - status_message
        output_ports:
        - limb_lengths_measured
        - limb_forces_measured
        - station_status

    ``status_message`` is the ``spft_lcm.stewart_status`` an
    ``LcmSubscriberSystem`` holds (sequence -1 before the first one).
    ``limb_lengths_measured`` (6, m) and ``limb_forces_measured`` (6, N,
    tension positive) are its readings, NaN until the link is established.
    ``station_status`` (``STATION_STATUS_SIZE``) is laid out as in
    ``spft_drake.stations.contract``:

    - stale once no new status (a new sequence number) has come for
      ``max_status_age`` or longer: dropped, delayed or garbled messages, or
      none yet;
    - sequence gap when the newest status's sequence is more than
      ``1 + max_sequence_skip`` past the one before it, or not past it
      (a machine that restarted); it stays until the next status in sequence;
    - fresh = not stale and no gap;
    - fault when a limb has one of ``stop_on_limb_flags``, or a reading is
      not finite;
    - protective stop as the machine reports it;
    - clock when the newest status's time stamp went back, or differs from
      its arrival by more than ``max_clock_skew`` from the recent average
      of that difference (a frozen or racing machine clock); it stays until
      a status whose stamp is sane;
    - trips counts the ticks at which the station went from OK (fresh, no
      fault, no stop) to not OK.

    Start-up: the link is established once the statuses have been fresh and
    faultless for ``settle_time``; a start-up of both sides (first steps,
    first calls) can stall for tens of milliseconds, and the diagram should
    neither start moving nor count a trip on that. Until then the readings
    are NaN (a calibration run, a controller wait for them), fresh is 0 and
    trips do not count; once established it stays so (a later failure is a
    trip).

    The outputs are computed from the Context's time, so whoever reads them
    at a tick gets that tick's verdict (no one-tick lag); a periodic update
    every ``period`` (the status period) remembers what was seen.
    """

    def __init__(self, period: float, config: WatchdogConfig | None = None):
        """Builds the system.

        Args:
            period: The machine's status period, s (the station's sample period).
            config: Age, sequence and flag limits; defaults if None.

        Raises:
            ValueError: on a bad period or config.
        """
        super().__init__()
        config = WatchdogConfig() if config is None else config
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be positive and finite, got {period!r}")
        config.validate(period)
        self._max_age = float(config.max_status_age)
        self._max_step = 1 + int(config.max_sequence_skip)
        self._mask = config.flag_mask()
        self._settle = float(config.settle_time)
        self._max_skew = float(config.max_clock_skew)
        self._clock_alpha = min(1.0, period / config.clock_time_constant)

        self._message_port = self.DeclareAbstractInputPort("status_message", AbstractValue.Make(no_status()))
        memory = np.array([-1.0, -1.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0])
        self._memory_index = self.DeclareDiscreteState(BasicVector(memory))
        readings = {self._message_port.ticket(), self.discrete_state_ticket(self._memory_index)}
        self.DeclareVectorOutputPort("limb_lengths_measured", 6, self._CalcLengths, prerequisites_of_calc=readings)
        self.DeclareVectorOutputPort("limb_forces_measured", 6, self._CalcForces, prerequisites_of_calc=readings)
        self.DeclareVectorOutputPort("station_status", STATION_STATUS_SIZE, self._CalcStatus)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Remember)
        self.set_name("status_watchdog")

    def _established(self, context) -> bool:
        return context.get_discrete_state(self._memory_index).get_value()[_ESTABLISHED] > 0.5

    def _CalcLengths(self, context, output):
        if self._established(context):
            output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_lengths, dtype=float))
        else:
            output.SetFromVector(np.full(6, math.nan))

    def _CalcForces(self, context, output):
        if self._established(context):
            output.SetFromVector(np.asarray(self._message_port.Eval(context).limb_forces, dtype=float))
        else:
            output.SetFromVector(np.full(6, math.nan))

    def _CalcStatus(self, context, output):
        output.SetFromVector(np.array(self._assess(context)[0]))

    def _Remember(self, context, discrete_state):
        memory = self._assess(context)[1]
        if memory != context.get_discrete_state(self._memory_index).get_value().tolist():
            discrete_state.set_value(self._memory_index, np.array(memory))

    def _assess(self, context) -> tuple[list, list]:
        """(station_status, memory after this tick) at the Context's time."""
        # Plain Python on the message's lists: this runs a few times per tick.
        t = context.get_time()
        msg = self._message_port.Eval(context)
        memory = context.get_discrete_state(self._memory_index).get_value().tolist()
        seq, previous, arrival, trips, was_ok, ok_since, established, utime, offset, clock_bad = memory
        have = msg.sequence >= 0
        if have and msg.sequence != seq:
            previous, seq, arrival = seq, float(msg.sequence), t
            # The machine's clock: never back, and in step with the arrivals (against their recent
            # average offset, which follows a clock's slow drift).
            machine_time = msg.utime * 1e-6
            skew = t - machine_time
            clock_bad = float(
                (not math.isnan(utime) and machine_time < utime)
                or (not math.isnan(offset) and abs(skew - offset) > self._max_skew)
            )
            utime = machine_time
            if not clock_bad:
                offset = skew if math.isnan(offset) else offset + self._clock_alpha * (skew - offset)
        stale = not (arrival <= t + _TIME_SLACK and t - arrival < self._max_age - _TIME_SLACK)
        gap = previous >= 0 and not (1 <= seq - previous <= self._max_step)
        fault = have and (
            any(flag & self._mask for flag in msg.limb_flags)
            or not math.isfinite(sum(msg.limb_lengths) + sum(msg.limb_forces))
        )
        stop = have and bool(msg.protective_stop)
        clock = clock_bad > 0.5
        fresh = not stale and not gap
        if not established > 0.5:
            if fresh and not fault and not clock:
                ok_since = t if math.isnan(ok_since) else ok_since
                established = float(t - ok_since >= self._settle - _TIME_SLACK)
            else:
                ok_since = math.nan
            fresh = fresh and established > 0.5
        ok = fresh and not fault and not stop and not clock
        if was_ok > 0.5 and not ok:
            trips += 1.0
        status = [0.0] * STATION_STATUS_SIZE
        status[STATION_STATUS_FRESH] = float(fresh)
        status[STATION_STATUS_STALE] = float(stale)
        status[STATION_STATUS_SEQUENCE_GAP] = float(gap)
        status[STATION_STATUS_FAULT] = float(fault)
        status[STATION_STATUS_PROTECTIVE_STOP] = float(stop)
        status[STATION_STATUS_TRIPS] = trips
        status[STATION_STATUS_CLOCK] = float(clock)
        return status, [seq, previous, arrival, trips, float(ok), ok_since, established, utime, offset, clock_bad]


class CommandSender(LeafSystem):
    """The station's limb-length command as the message the machine reads, held through a link failure.

    .. pydrake_system::

        name: command_sender
        input_ports:
        - limb_length_command
        - station_status
        output_ports:
        - command_message

    ``command_message`` is a ``spft_lcm.stewart_command`` for an
    ``LcmPublisherSystem`` that publishes every ``period``: ``utime`` is the
    Context's time, ``sequence`` the number of the period (it goes up by one
    per message), ``enable`` is false while the link is bad (``station_status``
    not fresh, or a fault) or the command is not six finite numbers, so the
    machine holds position on its side too.

    A second line of defence behind the controller's protective stop: once
    the link has been good, the first tick at which it is bad latches the
    last command sent with ``enable: true``, and that is what is sent from
    then on, whatever the input does, until the link is good again *and* the
    input has come back to it (within ``release_tolerance``). The alignment
    controller freezes its command exactly there, so the two agree and
    commands flow again once it is re-enabled; a source that does not stop
    (the calibration run, a diagram without the controller's stop) leaves
    the machine held for the rest of the run, never jumping to where that
    source has got to meanwhile. Before the link was first good nothing is
    latched (the commands say ``enable: false``).

    Timing: the publisher publishes at a tick before the updates of that
    tick, so the message of tick j carries the input as it was after tick
    j-1, with the verdict of tick j; the update at tick j sees the same input
    and verdict, and records what went out. (So the input must change only
    in updates, as a ramp's or a controller's state output does.)
    """

    def __init__(self, period: float, release_tolerance: float = 1e-9):
        """Builds the system.

        Args:
            period: The command period, s (the publisher's).
            release_tolerance: How close the input must come back to the held
                command to release it, m.
        """
        super().__init__()
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be positive and finite, got {period!r}")
        self._period = float(period)
        self._tolerance = float(release_tolerance)
        self._command_port = self.DeclareVectorInputPort("limb_length_command", 6)
        self._status_port = self.DeclareVectorInputPort("station_status", STATION_STATUS_SIZE)
        # [link was good once, latched, held command (6), last command sent enabled (6)]
        self._latch_index = self.DeclareDiscreteState(BasicVector(np.r_[0.0, 0.0, np.full(12, np.nan)]))
        self.DeclareAbstractOutputPort("command_message", lambda: AbstractValue.Make(no_command()), self._CalcMessage)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Latch)
        self.set_name("command_sender")

    def _link_ok(self, context) -> bool:
        status = self._status_port.Eval(context)
        return (
            status[STATION_STATUS_FRESH] > 0.5
            and not status[STATION_STATUS_FAULT] > 0.5
            and not status[STATION_STATUS_CLOCK] > 0.5
        )

    def _Latch(self, context, discrete_state):
        # The input and the verdict are those of this tick's message (published just before).
        latch = context.get_discrete_state(self._latch_index).get_value()
        ok = self._link_ok(context)
        command = np.asarray(self._command_port.Eval(context), dtype=float)
        new = latch.copy()
        latched = latch[1] > 0.5
        if ok:
            new[0] = 1.0
            if latched and np.all(np.abs(command - latch[2:8]) <= self._tolerance):
                new[1] = latched = 0.0
            if not latched and np.all(np.isfinite(command)):
                new[8:] = command  # went out with enable: true
        elif latch[0] > 0.5 and not latched and np.all(np.isfinite(latch[8:])):
            new[1], new[2:8] = 1.0, latch[8:]
        if not np.array_equal(new, latch, equal_nan=True):
            discrete_state.set_value(self._latch_index, new)

    def is_holding(self, context) -> bool:
        """Whether the sender holds a latched command in this Context."""
        return context.get_discrete_state(self._latch_index).get_value()[1] > 0.5

    def _CalcMessage(self, context, output):
        t = context.get_time()
        latch = context.get_discrete_state(self._latch_index).get_value()
        command = latch[2:8] if latch[1] > 0.5 else np.asarray(self._command_port.Eval(context), dtype=float)
        finite = bool(np.all(np.isfinite(command)))
        enable = finite and self._link_ok(context)
        output.set_value(command_message(t, round(t / self._period), command if finite else np.zeros(6), enable=enable))
