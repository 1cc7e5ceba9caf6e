"""The rules of the machine link: the status watchdog and the command sender, as plain Python.

``StatusWatchdog`` judges the newest ``stewart_status`` at a tick: the
station's measured readings and ``station_status`` (fresh, stale, sequence
gap, fault, protective stop, clock, trips). ``CommandSender`` turns the
station's ``limb_length_command`` into the ``stewart_command`` of that tick,
with ``enable`` false while the status is not fresh or a limb is faulty, so
that the machine holds position on its side too, and latches the last
enabled command through a link failure.

Both are state machines on short lists of floats, with no Drake in them:
``hardware.link.MachineLink`` runs them every status period for each machine,
in one Python call per tick for the whole cell (the link's cost on hardware,
where the diagram must keep up with the wall clock), and the tests drive them
tick by tick.
"""

import math

from spft_drake.hardware.config import WatchdogConfig
from spft_drake.hardware.messages import command_message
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

# Layout of the watchdog's memory.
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
MEMORY_SIZE = 10

# Slack of time comparisons: tick times are multiples of the period.
_TIME_SLACK = 1e-9


def _check_period(period: float) -> float:
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period must be positive and finite, got {period!r}")
    return float(period)


class StatusWatchdog:
    """The machine's newest status judged at a tick: whether to trust it, and what it reads.

    ``assess(memory, msg, t)`` gives this tick's ``station_status``
    (``STATION_STATUS_SIZE``, laid out as in ``spft_drake.stations.contract``)
    and the memory after the tick, from the memory after the last one and the
    newest status received (``messages.no_status()``, sequence -1, before the
    first one):

    - stale once no new status (a new sequence number) has come for
      ``max_status_age`` or longer: dropped, delayed or garbled messages, or
      none yet;
    - sequence gap when a status's sequence is more than
      ``1 + max_sequence_skip`` past the one received before it, or not
      past it (a machine that restarted); it stays until the next status in
      sequence;
    - fresh = not stale and no gap;
    - fault when a limb has one of ``stop_on_limb_flags``, or a reading is
      not finite;
    - protective stop as the machine reports it;
    - clock when the newest status's time stamp went back, or differs from
      its arrival by more than ``max_clock_skew`` from the recent average
      of that difference (a frozen or racing machine clock); it stays until
      a status whose stamp is sane. Until the link is established only a
      stamp back in time counts, and the average follows the stamps: the
      first statuses read can have waited in the bus's queue while both
      sides started, and anchoring on them would fault every status after;
    - trips counts the ticks at which the station went from OK (fresh, no
      fault, no stop) to not OK.

    Start-up: the link is established once the statuses have been fresh and
    faultless for ``settle_time``; a start-up of both sides (first steps,
    first calls) can stall for tens of milliseconds, and the diagram should
    neither start moving nor count a trip on that. Until then
    ``established(memory)`` is false (the readings are NaN for the diagram:
    a calibration run and a controller wait for them), fresh is 0 and trips
    do not count; once established it stays so (a later failure is a trip).
    """

    def __init__(self, period: float, config: WatchdogConfig | None = None):
        """Args:
            period: The machine's status period, s (the station's sample period).
            config: Age, sequence and flag limits; defaults if None.

        Raises:
            ValueError: on a bad period or config.
        """
        config = WatchdogConfig() if config is None else config
        period = _check_period(period)
        config.validate(period)
        self._max_age = float(config.max_status_age)
        self._max_step = 1 + int(config.max_sequence_skip)
        self._mask = config.flag_mask()
        self._settle = float(config.settle_time)
        self._max_skew = float(config.max_clock_skew)
        self._clock_alpha = min(1.0, period / config.clock_time_constant)

    @staticmethod
    def initial_memory() -> list[float]:
        """The memory before the first tick."""
        return [-1.0, -1.0, math.nan, 0.0, 0.0, math.nan, 0.0, math.nan, math.nan, 0.0]

    @staticmethod
    def established(memory) -> bool:
        """Whether the link was established at the tick that left this memory."""
        return memory[_ESTABLISHED] > 0.5

    def assess(
        self, memory, msg, t: float, between=(), arrived: float | None = None
    ) -> tuple[list[float], list[float]]:
        """(station_status, memory after this tick) at time t (s), the newest status being ``msg``.

        ``between``: the sequence numbers of the statuses that came since the last tick before ``msg``,
        oldest first (a diagram that was busy for a few periods reads several at once): a gap is a step
        out of range anywhere along them, not a status the diagram read late.
        ``arrived``: when ``msg`` came, on the simulation's clock (after t when this tick runs late);
        None: at this tick. A run paced to the wall clock gives it (``MachineLink.follow``), so that the
        age of a status and its clock's skew are the bus's, not how late the diagram's ticks ran.
        """
        seq, previous, arrival, trips, was_ok, ok_since, established, utime, offset, clock_bad = memory
        have = msg.sequence >= 0
        if have and msg.sequence != seq:
            chain = ([seq] if seq >= 0 else []) + [float(s) for s in between] + [float(msg.sequence)]
            broken = any(not (1 <= b - a <= self._max_step) for a, b in zip(chain[:-1], chain[1:], strict=True))
            # A break anywhere stays a gap until the next status in sequence (a step of 0 is one).
            previous = float(msg.sequence) if broken else chain[-2] if len(chain) > 1 else -1.0
            seq, arrival = float(msg.sequence), t if arrived is None else arrived
            # The machine's clock: never back, and in step with the arrivals (against their recent
            # average offset, which follows a clock's slow drift).
            machine_time = msg.utime * 1e-6
            skew = arrival - machine_time
            back = not math.isnan(utime) and machine_time < utime
            if established > 0.5:
                clock_bad = float(back or (not math.isnan(offset) and abs(skew - offset) > self._max_skew))
                if not clock_bad:
                    offset = skew if math.isnan(offset) else offset + self._clock_alpha * (skew - offset)
            else:
                # Start-up: the reference follows the stamps (the first statuses read may have waited in the
                # bus's queue while both sides started); only a stamp back in time is a fault.
                clock_bad, offset = float(back), skew
            utime = machine_time
        stale = not (t - arrival < self._max_age - _TIME_SLACK)  # (NaN, none yet: stale)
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


# Layout of the sender's latch: [link was good once, latched, held command (6), last command sent enabled (6)].
LATCH_SIZE = 14


def link_ok(status) -> bool:
    """Whether a ``station_status`` lets commands go out enabled: fresh, no limb fault, a sane clock (the
    machine's own protective stop is not the link's: it holds anyway)."""
    return (
        status[STATION_STATUS_FRESH] > 0.5
        and not status[STATION_STATUS_FAULT] > 0.5
        and not status[STATION_STATUS_CLOCK] > 0.5
    )


def _finite(values) -> bool:
    return math.isfinite(sum(values))


class CommandSender:
    """The station's limb-length command as the message the machine reads, held through a link failure.

    ``message(latch, command, status, t)`` is the ``spft_lcm.stewart_command``
    of the tick at time t: ``utime`` is t, ``sequence`` the number of the
    period (it goes up by one per message), ``enable`` is false while the
    link is bad (``status`` not fresh, or a fault) or the command is not six
    finite numbers, so the machine holds position on its side too.
    ``latch(latch, command, status)`` is the latch after that tick.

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
    """

    def __init__(self, period: float, release_tolerance: float = 1e-9):
        """Args:
            period: The command period, s.
            release_tolerance: How close the input must come back to the held
                command to release it, m.

        Raises:
            ValueError: on a bad period.
        """
        self._period = _check_period(period)
        self._tolerance = float(release_tolerance)

    @staticmethod
    def initial_latch() -> list[float]:
        """The latch before the first tick: never good, nothing held."""
        return [0.0, 0.0] + [math.nan] * 12

    @staticmethod
    def is_holding(latch) -> bool:
        """Whether the sender holds a latched command."""
        return latch[1] > 0.5

    def message(self, latch, command, status, t: float):
        """The ``stewart_command`` of the tick at time t (s)."""
        command = latch[2:8] if latch[1] > 0.5 else list(command)
        finite = _finite(command)
        enable = finite and link_ok(status)
        return command_message(t, round(t / self._period), command if finite else [0.0] * 6, enable=enable)

    def latch(self, latch, command, status) -> list[float]:
        """The latch after the tick whose message was ``message(latch, command, status, t)``."""
        new = list(latch)
        latched = latch[1] > 0.5
        if link_ok(status):
            new[0] = 1.0
            if latched and all(abs(c - h) <= self._tolerance for c, h in zip(command, latch[2:8], strict=True)):
                new[1] = 0.0
                latched = False
            if not latched and _finite(command):
                new[8:] = list(command)  # went out with enable: true
        elif latch[0] > 0.5 and not latched and _finite(latch[8:]):
            new[1] = 1.0
            new[2:8] = latch[8:]
        return new
