"""The machine link's rules, the watchdog and the command sender, driven tick by tick.

Each test gives the newest status the link would have received at each tick
(a machine publishing at 1 kHz, with the fault under test) and reads that
tick's verdict, as ``MachineLink`` does. The whole hardware diagram against a
scripted machine on the bus is ``tests/test_hardware_watchdog.py``.
"""

import math

import numpy as np
import pytest

from spft_drake.hardware.config import WatchdogConfig
from spft_drake.hardware.messages import LIMB_END_STOP, LIMB_FAULT, LIMB_SATURATED, no_status, status_message
from spft_drake.hardware.watchdog import CommandSender, StatusWatchdog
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

DT = 1e-3
LENGTHS = np.linspace(0.80, 0.85, 6)
FORCES = np.linspace(-420.0, -380.0, 6)
SETTLE = 0.1  # WatchdogConfig's default settle_time
SETTLE_TICKS = round(SETTLE / DT)


class Watchdog:
    """A StatusWatchdog alone; ``tick(msg)`` shows it the newest message at the next tick."""

    def __init__(self, **config):
        self.rules = StatusWatchdog(DT, WatchdogConfig(**config))
        self.memory = self.rules.initial_memory()
        self.k = -1
        self.msg = no_status()

    def tick(self, msg=None, between=(), arrived=None):
        """Advances one tick (keeping the last message if None; ``between``: the sequences that came before it
        since the last tick); returns (status, lengths, forces) read then (the readings are NaN until the
        link is established, as ``MachineLink`` gives them)."""
        self.k += 1
        self.msg = self.msg if msg is None else msg
        status, self.memory = self.rules.assess(self.memory, self.msg, self.k * DT, between, arrived)
        if StatusWatchdog.established(self.memory):
            lengths, forces = np.array(self.msg.limb_lengths), np.array(self.msg.limb_forces)
        else:
            lengths = forces = np.full(6, math.nan)
        return np.array(status), lengths, forces

    def machine(self, sequence=None, *, utime=None, flags=(0,) * 6, stop=False, lengths=LENGTHS, forces=FORCES):
        """The machine's status published at this tick (sequence = tick number unless given)."""
        t = (self.k + 1) * DT
        seq = self.k + 1 if sequence is None else sequence
        return status_message(t if utime is None else utime, seq, lengths, forces, flags, protective_stop=stop)

    def publishing(self, ticks, **kwargs):
        """Ticks with a new status each; the statuses read."""
        return [self.tick(self.machine(**kwargs))[0] for _ in range(ticks)]

    def established(self):
        """Publishes until the link is established; the tick count it took."""
        return self.established_with(self.machine)

    def established_with(self, status):
        """Publishes ``status()`` each tick until the link is established; the tick count it took."""
        for n in range(1, 10 * SETTLE_TICKS):
            if self.tick(status())[0][STATION_STATUS_FRESH]:
                return n
        raise AssertionError("never established")


def test_the_constructor_rejects_a_bad_period_or_config():
    for period in (0.0, -DT, math.nan, math.inf):
        with pytest.raises(ValueError, match="period must be positive and finite"):
            StatusWatchdog(period)
        with pytest.raises(ValueError, match="period must be positive and finite"):
            CommandSender(period)
    with pytest.raises(ValueError, match="max_status_age must be at least one status period"):
        StatusWatchdog(DT, WatchdogConfig(max_status_age=0.5 * DT))
    w = Watchdog()
    status = w.tick()[0]
    assert status.size == STATION_STATUS_SIZE and status[STATION_STATUS_STALE] == 1.0


def test_before_any_status_it_is_stale_and_reads_nan():
    w = Watchdog()
    for _ in range(5):
        status, lengths, forces = w.tick()
        assert status[STATION_STATUS_STALE] == 1.0 and status[STATION_STATUS_FRESH] == 0.0
        assert status[STATION_STATUS_SEQUENCE_GAP] == 0.0 and status[STATION_STATUS_FAULT] == 0.0
        assert status[STATION_STATUS_TRIPS] == 0.0 and status[STATION_STATUS_CLOCK] == 0.0
        assert np.isnan(lengths).all() and np.isnan(forces).all()


def test_the_link_is_established_after_settle_time_of_good_statuses_and_reads_the_machine_from_then():
    w = Watchdog()
    w.tick()  # nothing yet at t = 0
    statuses = []
    for _ in range(SETTLE_TICKS + 3):
        statuses.append(w.tick(w.machine()))
    fresh = [s[STATION_STATUS_FRESH] for s, _, _ in statuses]
    # The first status at tick 1; fresh from the tick settle_time after it, and no trip counted before.
    assert fresh == [0.0] * SETTLE_TICKS + [1.0] * 3
    assert all(not s[STATION_STATUS_STALE] for s, _, _ in statuses)
    # The readings come with the first fresh verdict: NaN until then.
    assert all(np.isnan(lengths).all() for _, lengths, _ in statuses[:SETTLE_TICKS])
    _, lengths, forces = statuses[SETTLE_TICKS]
    np.testing.assert_array_equal(lengths, LENGTHS)
    np.testing.assert_array_equal(forces, FORCES)
    assert all(s[STATION_STATUS_TRIPS] == 0.0 for s, _, _ in statuses)


@pytest.mark.parametrize("bad", ["stale", "flag", "nan", "clock", "gap"])
def test_a_hiccup_during_start_up_restarts_the_settle_and_counts_no_trip(bad):
    w = Watchdog()
    w.publishing(SETTLE_TICKS // 2)
    if bad == "stale":
        for _ in range(5):
            w.tick()
    elif bad == "flag":
        w.tick(w.machine(flags=(0, LIMB_FAULT, 0, 0, 0, 0)))
    elif bad == "nan":
        w.tick(w.machine(forces=[math.nan] * 6))
    elif bad == "clock":
        w.tick(w.machine(utime=0.0))  # a stamp back in time
    else:
        w.tick(w.machine(sequence=w.k + 50))
    restart = w.k
    n = w.established()
    # Settled afresh from the first good status after the hiccup (the tick after it, or later: a clock
    # or sequence fault lasts until a sane status, the next one here).
    assert restart + n >= restart + SETTLE_TICKS
    assert n <= SETTLE_TICKS + 2
    assert w.tick(w.machine())[0][STATION_STATUS_TRIPS] == 0.0


def test_a_status_that_waited_in_the_queue_at_start_up_does_not_anchor_the_clock():
    # The first status read waited in the bus's queue while both sides started: against their arrival, the
    # stamps after it are 50 ms later than its own (five times max_clock_skew). The link is established on
    # them; anchored on the first, every status after it was a clock fault and the link never came up.
    w = Watchdog()
    w.tick(w.machine(utime=0.0))
    n = w.established_with(lambda: w.machine(utime=(w.k + 1) * DT + 0.05))
    assert n <= SETTLE_TICKS + 1
    assert w.tick(w.machine(utime=(w.k + 1) * DT + 0.05))[0][STATION_STATUS_CLOCK] == 0.0
    # Once established the check is on: the same jump again is a fault.
    assert w.tick(w.machine(utime=(w.k + 1) * DT + 0.10))[0][STATION_STATUS_CLOCK] == 1.0


def test_with_no_settle_time_the_first_good_status_establishes_the_link():
    w = Watchdog(settle_time=0.0)
    w.tick()
    assert w.tick(w.machine())[0][STATION_STATUS_FRESH] == 1.0


@pytest.mark.parametrize("max_age_ticks", [1, 3, 5])
def test_a_status_gets_stale_at_max_status_age_and_that_is_one_trip(max_age_ticks):
    w = Watchdog(max_status_age=max_age_ticks * DT)
    w.established()
    ages = [w.tick()[0] for _ in range(max_age_ticks + 3)]  # nothing new from here
    stale = [s[STATION_STATUS_STALE] for s in ages]
    # The status of the last tick is 1 period old at the first of these ticks.
    assert stale == [0.0] * (max_age_ticks - 1) + [1.0] * 4
    assert [s[STATION_STATUS_FRESH] for s in ages] == [1.0 - x for x in stale]
    assert [s[STATION_STATUS_TRIPS] for s in ages] == [0.0] * (max_age_ticks - 1) + [1.0] * 4
    # Back to fresh with the next status (delayed, not lost: the next in sequence), and a second outage
    # is a second trip.
    back = w.tick(w.machine(sequence=int(w.msg.sequence) + 1))
    assert back[0][STATION_STATUS_FRESH] == 1.0 and back[0][STATION_STATUS_TRIPS] == 1.0
    np.testing.assert_array_equal(back[1], LENGTHS)
    for _ in range(max_age_ticks):
        status = w.tick()[0]
    assert status[STATION_STATUS_TRIPS] == 2.0
    # The same sequence number again is no new status.
    w.tick(w.machine(sequence=int(w.msg.sequence) + 1))
    for _ in range(max_age_ticks):
        status = w.tick(w.machine(sequence=int(w.msg.sequence)))[0]
    assert status[STATION_STATUS_STALE] == 1.0 and status[STATION_STATUS_TRIPS] == 3.0


@pytest.mark.parametrize("skip", [0, 1, 2, 3])
def test_a_sequence_gap_is_a_skip_beyond_max_sequence_skip_or_a_step_back(skip):
    w = Watchdog(max_sequence_skip=skip)
    w.established()
    seq = int(w.msg.sequence)
    ok = w.tick(w.machine(sequence=seq + 1 + skip))[0]  # skip statuses unseen: tolerated
    assert ok[STATION_STATUS_SEQUENCE_GAP] == 0.0 and ok[STATION_STATUS_FRESH] == 1.0
    seq += 1 + skip
    gap = w.tick(w.machine(sequence=seq + 2 + skip))[0]  # one more: a gap
    assert gap[STATION_STATUS_SEQUENCE_GAP] == 1.0 and gap[STATION_STATUS_FRESH] == 0.0
    assert gap[STATION_STATUS_STALE] == 0.0 and gap[STATION_STATUS_TRIPS] == 1.0
    seq += 2 + skip
    # It stays while no new status comes, and clears at the next one in sequence.
    assert w.tick()[0][STATION_STATUS_SEQUENCE_GAP] == 1.0
    assert w.tick(w.machine(sequence=seq + 1))[0][STATION_STATUS_SEQUENCE_GAP] == 0.0
    # A machine that restarted (its sequence back to 0) is a gap too.
    back = w.tick(w.machine(sequence=0))[0]
    assert back[STATION_STATUS_SEQUENCE_GAP] == 1.0 and back[STATION_STATUS_TRIPS] == 2.0


def test_statuses_read_several_at_once_are_checked_along_their_sequence():
    # A diagram busy for a few periods reads the statuses that came meanwhile at one tick: in sequence they
    # are no gap, however many; a break anywhere among them is one, until the next status in sequence.
    w = Watchdog(max_sequence_skip=0)
    w.established()
    seq = int(w.msg.sequence)
    read = w.tick(w.machine(sequence=seq + 5), between=[seq + 1, seq + 2, seq + 3, seq + 4])[0]
    assert read[STATION_STATUS_SEQUENCE_GAP] == 0.0 and read[STATION_STATUS_FRESH] == 1.0
    seq += 5
    broken = w.tick(w.machine(sequence=seq + 4), between=[seq + 1, seq + 3])[0]  # seq + 2 lost
    assert broken[STATION_STATUS_SEQUENCE_GAP] == 1.0 and broken[STATION_STATUS_TRIPS] == 1.0
    seq += 4
    assert w.tick()[0][STATION_STATUS_SEQUENCE_GAP] == 1.0
    assert w.tick(w.machine(sequence=seq + 1))[0][STATION_STATUS_SEQUENCE_GAP] == 0.0
    # The same statuses read one at a time: the same verdicts.
    v = Watchdog(max_sequence_skip=0)
    v.established()
    seq = int(v.msg.sequence)
    assert all(v.tick(v.machine(sequence=seq + k))[0][STATION_STATUS_FRESH] == 1.0 for k in range(1, 6))


@pytest.mark.parametrize(
    "flags, stop_on, fault",
    [
        ((0, 0, LIMB_FAULT, 0, 0, 0), None, True),
        ((0, 0, 0, 0, 0, LIMB_SATURATED), None, True),
        ((LIMB_END_STOP, 0, 0, 0, 0, 0), None, False),  # not a stop by default
        ((LIMB_END_STOP, 0, 0, 0, 0, 0), ["end_stop"], True),
        ((0, LIMB_SATURATED, 0, 0, 0, 0), ["fault"], False),
        ((0, LIMB_FAULT | LIMB_END_STOP, 0, 0, 0, 0), ["end_stop"], True),
    ],
)
def test_a_limb_flag_is_a_fault_when_the_config_says_so(flags, stop_on, fault):
    w = Watchdog() if stop_on is None else Watchdog(stop_on_limb_flags=stop_on)
    w.established()
    status = w.tick(w.machine(flags=flags))[0]
    assert status[STATION_STATUS_FAULT] == float(fault)
    assert status[STATION_STATUS_FRESH] == 1.0 and status[STATION_STATUS_TRIPS] == float(fault)
    assert w.tick(w.machine())[0][STATION_STATUS_FAULT] == 0.0


@pytest.mark.parametrize("which", ["lengths", "forces"])
def test_a_reading_not_finite_is_a_fault(which):
    w = Watchdog()
    w.established()
    bad = np.array(LENGTHS if which == "lengths" else FORCES)
    bad[4] = math.inf if which == "lengths" else math.nan
    status, lengths, forces = w.tick(w.machine(**{which: bad}))
    assert status[STATION_STATUS_FAULT] == 1.0 and status[STATION_STATUS_TRIPS] == 1.0
    np.testing.assert_array_equal(lengths if which == "lengths" else forces, bad)


def test_the_machines_protective_stop_is_reported_and_is_a_trip():
    w = Watchdog()
    w.established()
    status = w.tick(w.machine(stop=True))[0]
    assert status[STATION_STATUS_PROTECTIVE_STOP] == 1.0 and status[STATION_STATUS_TRIPS] == 1.0
    assert status[STATION_STATUS_FRESH] == 1.0 and status[STATION_STATUS_FAULT] == 0.0
    statuses = w.publishing(5, stop=True)
    assert all(s[STATION_STATUS_TRIPS] == 1.0 for s in statuses)  # one trip per OK -> not OK
    assert w.tick(w.machine())[0][STATION_STATUS_PROTECTIVE_STOP] == 0.0


def test_a_time_stamp_that_goes_back_or_jumps_is_a_clock_fault_until_a_sane_one():
    w = Watchdog(max_clock_skew=0.004)
    w.established()
    t = (w.k + 1) * DT
    back = w.tick(w.machine(utime=t - 0.002))[0]  # before the last stamp
    assert back[STATION_STATUS_CLOCK] == 1.0 and back[STATION_STATUS_TRIPS] == 1.0
    assert w.tick()[0][STATION_STATUS_CLOCK] == 1.0  # stays while nothing new comes
    assert w.tick(w.machine())[0][STATION_STATUS_CLOCK] == 0.0
    # Within the skew of the arrivals' average: fine; beyond it: a fault, either way.
    for _ in range(5):  # a clock that stepped by 3.5 ms
        t = (w.k + 1) * DT
        assert w.tick(w.machine(utime=t + 0.0035))[0][STATION_STATUS_CLOCK] == 0.0
    t = (w.k + 1) * DT
    ahead = w.tick(w.machine(utime=t + 0.0045))[0]
    assert ahead[STATION_STATUS_CLOCK] == 1.0 and ahead[STATION_STATUS_TRIPS] == 2.0
    # Back on time: the first stamp is behind that one (bad), the next ones are sane.
    assert [s[STATION_STATUS_CLOCK] for s in w.publishing(6)] == [1.0] + [0.0] * 5
    t = (w.k + 1) * DT
    late = w.tick(w.machine(utime=t - 0.0045))[0]
    assert late[STATION_STATUS_CLOCK] == 1.0 and late[STATION_STATUS_TRIPS] == 3.0


def test_a_clock_drifting_slowly_is_followed_and_one_running_away_is_caught():
    # A machine clock 0.1 % fast: 1 ms more every second; the average lags it by 0.5 ms.
    w = Watchdog(max_clock_skew=0.0012, clock_time_constant=0.5, settle_time=0.0)
    statuses = [w.tick(w.machine(utime=(w.k + 1) * DT * 1.001))[0] for _ in range(4000)]
    assert not any(s[STATION_STATUS_CLOCK] for s in statuses)
    # 5 % fast: 2 ms off its average within a fraction of a second.
    w = Watchdog(max_clock_skew=0.002, clock_time_constant=10.0, settle_time=0.0)
    statuses = [w.tick(w.machine(utime=(w.k + 1) * DT * 1.05))[0] for _ in range(200)]
    clock = [s[STATION_STATUS_CLOCK] for s in statuses]
    assert 0.0 in clock and 1.0 in clock and clock.index(1.0) < 60


class Sender:
    """A CommandSender alone; ``tick(command, ok)`` gives the message of the next tick, then latches."""

    def __init__(self, period=DT, **kwargs):
        self.rules = CommandSender(period, **kwargs)
        self.latch = self.rules.initial_latch()
        self.period = period
        self.k = -1

    def holding(self):
        return CommandSender.is_holding(self.latch)

    def tick(self, command, ok=True, *, flag=None):
        self.k += 1
        status = [0.0] * STATION_STATUS_SIZE
        status[STATION_STATUS_FRESH] = float(ok)
        if flag is not None:
            status[flag] = 1.0
        command = [float(c) for c in command]
        msg = self.rules.message(self.latch, command, status, self.k * self.period)
        self.latch = self.rules.latch(self.latch, command, status)
        return np.array(msg.limb_length_commands), msg.enable, msg


def test_the_command_goes_out_stamped_and_numbered_and_enabled_only_on_a_good_link():
    s = Sender(period=0.002)
    for k in range(4):
        command, enable, msg = s.tick(LENGTHS + k * 1e-4)
        np.testing.assert_array_equal(command, LENGTHS + k * 1e-4)
        assert enable and msg.sequence == k and msg.utime == round(k * 0.002 * 1e6)
    for flag in (STATION_STATUS_FAULT, STATION_STATUS_CLOCK):
        assert not Sender().tick(LENGTHS, flag=flag)[1], flag
    # The machine's own stop is not the link's: the command stays enabled (the machine holds anyway).
    assert Sender().tick(LENGTHS, flag=STATION_STATUS_PROTECTIVE_STOP)[1]
    bad = LENGTHS.copy()
    bad[2] = math.nan
    command, enable, _ = Sender().tick(bad)
    assert not enable and np.array_equal(command, np.zeros(6))


def test_before_the_link_was_ever_good_nothing_is_latched():
    s = Sender()
    for k in range(3):
        command, enable, _ = s.tick(LENGTHS + k * 1e-3, ok=False)
        np.testing.assert_array_equal(command, LENGTHS + k * 1e-3)
        assert not enable and not s.holding()


@pytest.mark.parametrize("flag", [None, STATION_STATUS_FAULT, STATION_STATUS_CLOCK])
def test_a_link_failure_holds_the_last_enabled_command_until_the_input_comes_back_to_it(flag):
    s = Sender(release_tolerance=1e-6)
    held = LENGTHS + 2e-4
    s.tick(LENGTHS)
    s.tick(held)  # the last command that went out enabled
    moving = [held + k * 1e-4 for k in range(1, 6)]
    # The link fails: that tick's message is not enabled (the machine holds on its side) and the sender
    # latches; the source goes on, the machine is sent the held command.
    assert not s.tick(moving[0], ok=flag is not None, flag=flag)[1] and s.holding()
    for c in moving[1:3]:
        command, enable, _ = s.tick(c, ok=flag is not None, flag=flag)
        np.testing.assert_array_equal(command, held)
        assert not enable and s.holding()
    command, enable, _ = s.tick(moving[3])  # good again, the input elsewhere: still held, now enabled
    np.testing.assert_array_equal(command, held)
    assert enable and s.holding()
    command, enable, _ = s.tick(held + 5e-7)  # back within the tolerance: released
    np.testing.assert_array_equal(command, held)
    assert enable and not s.holding()
    command, enable, _ = s.tick(moving[4])
    np.testing.assert_array_equal(command, moving[4])
    assert enable
    # A second failure holds what went out last.
    s.tick(moving[0], ok=False)
    command, _, _ = s.tick(moving[1], ok=False)
    np.testing.assert_array_equal(command, moving[4])


def test_two_statuses_with_one_time_stamp_are_no_clock_fault():
    # A machine clock coarser than the status period stamps two statuses alike: not back in time.
    w = Watchdog()
    w.established()
    t = (w.k + 1) * DT
    assert w.tick(w.machine(utime=t))[0][STATION_STATUS_CLOCK] == 0.0
    assert w.tick(w.machine(utime=t))[0][STATION_STATUS_CLOCK] == 0.0


def test_a_machine_that_starts_at_sequence_zero_is_checked_from_its_first_status():
    w = Watchdog(settle_time=0.0)
    w.tick()
    assert w.tick(w.machine(sequence=0))[0][STATION_STATUS_FRESH] == 1.0
    assert w.tick(w.machine(sequence=10))[0][STATION_STATUS_SEQUENCE_GAP] == 1.0


def test_the_default_release_tolerance_is_a_nanometre():
    s = Sender()
    s.tick(LENGTHS)
    s.tick(LENGTHS, ok=False)
    s.tick(LENGTHS + 1e-3, ok=False)
    assert s.holding()
    s.tick(LENGTHS + 1e-6)  # a micrometre off: still held
    assert s.holding()
    s.tick(LENGTHS + 1e-10)
    assert not s.holding()


def test_while_held_nothing_new_is_recorded_and_a_command_not_finite_never_is():
    s = Sender(release_tolerance=1e-6)
    s.tick(LENGTHS)
    s.tick(LENGTHS, ok=False)  # latches LENGTHS
    s.tick(LENGTHS + 1e-3)  # good again, input elsewhere: held, not recorded
    s.tick(LENGTHS + 2e-3, ok=False)
    command, _, _ = s.tick(LENGTHS + 3e-3, ok=False)
    np.testing.assert_array_equal(command, LENGTHS)
    # A non-finite command while the link is good goes out disabled and is not what a failure holds.
    s = Sender()
    s.tick(LENGTHS)
    bad = LENGTHS.copy()
    bad[1] = math.nan
    assert not s.tick(bad)[1]
    s.tick(LENGTHS + 1e-3, ok=False)
    command, enable, _ = s.tick(LENGTHS + 2e-3, ok=False)
    np.testing.assert_array_equal(command, LENGTHS)
    assert not enable


def test_statuses_dated_by_their_arrival_are_as_old_as_the_bus_made_them():
    # A paced run's tick j ran 4 ms late (after a busy one) and the next ones catch up at once, with no new
    # status: dated by the ticks, the status read at j is stale three ticks on; dated by when it came (4 ms
    # after t_j, as the clock runs), it is not, and the clock's skew is that of the bus.
    by_tick, by_arrival = Watchdog(), Watchdog()
    for w in (by_tick, by_arrival):
        w.established()
    for w, arrived in ((by_tick, None), (by_arrival, (by_arrival.k + 1) * DT + 0.004)):
        late = w.machine(utime=(w.k + 1) * DT + 0.004)  # stamped when sent: 4 ms after t_j
        w.tick(late, arrived=arrived)
        catching_up = [w.tick()[0] for _ in range(4)]
        stale = [s[STATION_STATUS_STALE] for s in catching_up]
        clock = [s[STATION_STATUS_CLOCK] for s in catching_up]
        if arrived is None:
            assert stale == [0.0, 0.0, 1.0, 1.0] and all(c == 0.0 for c in clock)  # 4 ms off: within the skew
        else:
            assert stale == [0.0, 0.0, 0.0, 0.0] and all(c == 0.0 for c in clock)
    # A link that went quiet is stale max_status_age after its last status came, either way.
    for _ in range(3):
        quiet = by_arrival.tick()[0]
    assert quiet[STATION_STATUS_STALE] == 1.0
