"""The fault monitor as a LeafSystem: what it latches, when it arms, when it clears, what it reads.

The system is driven batch by batch through its ports (its periodic update
applied as the simulator would) and checked against the core checker run on
the same samples (``tests/test_fault_monitor.py`` checks the checker itself):
the cause, limb and value latched are the checker's first finding, the time
is that sample's, and the rest is the system's own (arming, the latch, the
re-enable, the station's trips, the at-rest gate, the sample window).
"""

import math

import numpy as np
import pytest
from fault_streams import DT, healthy_stream, limits_for
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from spft_drake.core.fault_monitor import (
    FAULT_CODES,
    FAULT_STATUS_ACTIVE,
    FAULT_STATUS_ARMED,
    FAULT_STATUS_CAUSE,
    FAULT_STATUS_COUNT,
    FAULT_STATUS_DETECTED,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_LIMB,
    FAULT_STATUS_TIME,
    FAULT_STATUS_VALUE,
    SAMPLE_SIZE,
    FaultChecker,
)
from spft_drake.core.wrench import screw_matrix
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
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_HELD,
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_SIZE,
)
from spft_drake.systems.fault_monitor import FaultMonitor, add_sample_window
from spft_drake.systems.forward_kinematics import FK_STATUS_RESIDUAL, FK_STATUS_SIZE, FK_STATUS_VALID
from spft_drake.systems.intention_recognition import INTENTION_MOTION, INTENTION_SIZE

N = 5  # samples per check
PERIOD = N * DT


def fk_status(valid=True, residual=0.0):
    fk = np.zeros(FK_STATUS_SIZE)
    fk[FK_STATUS_VALID], fk[FK_STATUS_RESIDUAL] = float(valid), residual
    return fk


class Harness:
    """A FaultMonitor alone, its inputs fixed and its periodic update applied one check at a time."""

    def __init__(self, geometry, *, station=True, controller=True, intention=True, reenable=True, n=N, **limits):
        self.geometry = geometry
        self.n, self.period = n, n * DT
        self.limits = limits_for(geometry, check_period=self.period, **limits)
        self.monitor = FaultMonitor(geometry, self.limits, self.period, n)
        self.context = self.monitor.CreateDefaultContext()
        self.k = 0
        self.fix("fk_status", fk_status())
        self.fix("X_BP", geometry.home_pose)
        self.fix("external_wrench", np.zeros(6))
        self.station = np.zeros(STATION_STATUS_SIZE)
        self.station[STATION_STATUS_FRESH] = 1.0
        if station:
            self.fix("station_status", self.station)
        if controller:
            self.fix("controller_status", np.zeros(CONTROLLER_STATUS_SIZE))
        if intention:
            self.fix("intention", np.zeros(INTENTION_SIZE))
        if reenable:
            self.fix("reenable", [0.0])

    def fix(self, name, value):
        self.monitor.GetInputPort(name).FixValue(self.context, np.asarray(value, dtype=float))

    def status(self):
        return self.monitor.GetOutputPort("fault_status").Eval(self.context).copy()

    def check(self, rows):
        """Checks one batch (N rows of 18, oldest first) at the next tick; returns the status read then."""
        self.k += 1
        self.context.SetTime(self.k * self.period)
        self.fix("limb_samples", np.asarray(rows)[::-1].ravel())  # the window is newest first
        status = self.status()
        update = self.monitor.EvalUniquePeriodicDiscreteUpdate(self.context)
        self.context.SetDiscreteState(update)
        return status

    def feed(self, stream):
        """Checks a stream batch by batch; returns the status after each."""
        n = self.n
        return [self.check(stream[i : i + n]) for i in range(0, len(stream) - n + 1, n)]


def batches_to_arm(limits, n=N):
    return 1 + math.ceil((limits.command_lag + 2) / n)


def first_finding(geometry, stream, **kwargs):
    """(sample index, Finding) of the core checker's first finding, N samples at a time."""
    checker = FaultChecker(limits_for(geometry, check_period=PERIOD), geometry)
    memory = checker.initial_memory()
    for start in range(0, len(stream), N):
        finding, memory = checker.check(stream[start : start + N].ravel().tolist(), memory, **kwargs)
        if finding is not None:
            return start + max(finding.sample, 0), finding
    return None, None


def test_the_constructor_rejects_a_period_or_window_that_cannot_be(geometry):
    limits = limits_for(geometry, check_period=PERIOD)
    for period in (0.0, -PERIOD, math.nan, math.inf):
        with pytest.raises(ValueError, match="check_period must be positive and finite"):
            FaultMonitor(geometry, limits, period, N)
    for samples in (0, -1, 2.5):
        with pytest.raises(ValueError, match="samples_per_check must be a positive integer"):
            FaultMonitor(geometry, limits, PERIOD, samples)
    FaultMonitor(geometry, limits_for(geometry, check_period=DT), DT, 1)  # one sample a check is fine
    monitor = FaultMonitor(geometry, limits, PERIOD, N)
    assert monitor.limits is limits and monitor.get_name() == "fault_monitor"
    assert monitor.GetInputPort("limb_samples").size() == SAMPLE_SIZE * N
    assert monitor.GetOutputPort("fault_status").size() == 9


@pytest.mark.parametrize("limb, start, n", [(0, 203, N), (4, 341, N), (2, 200, N), (3, 204, N), (5, 222, 1)])
def test_a_fault_latches_the_checkers_first_finding_at_its_samples_time(geometry, limb, start, n):
    stream = healthy_stream(n=500)
    stream[start:, limb] += 0.004  # the encoder jumps 4 mm
    index, finding = first_finding(geometry, stream)
    assert index == start and finding.cause == FAULT_CODES["encoder_rate"] and finding.limb == limb + 1
    harness = Harness(geometry, n=n)
    statuses = harness.feed(stream)
    check = start // n  # the batch holding the jump, checked at tick check + 1
    before, at = statuses[check - 1], statuses[check]
    assert before[FAULT_STATUS_FAULTED] == 0.0 and before[FAULT_STATUS_ARMED] == 1.0
    assert at[FAULT_STATUS_FAULTED] == 1.0 and at[FAULT_STATUS_CAUSE] == finding.cause
    assert at[FAULT_STATUS_LIMB] == limb + 1 and at[FAULT_STATUS_VALUE] == pytest.approx(finding.value)
    assert at[FAULT_STATUS_ACTIVE] == finding.cause and at[FAULT_STATUS_COUNT] == 1.0
    # The window's newest sample was taken one sample period before its check: sample m at m dt.
    assert at[FAULT_STATUS_TIME] == pytest.approx(start * DT, abs=1e-12)
    assert at[FAULT_STATUS_DETECTED] == pytest.approx((check + 1) * harness.period, abs=1e-12)
    # Latched: the same fault, its time and count stay while the cause lasts and after.
    later = statuses[-1]
    for i in (FAULT_STATUS_FAULTED, FAULT_STATUS_CAUSE, FAULT_STATUS_LIMB, FAULT_STATUS_TIME, FAULT_STATUS_COUNT):
        assert later[i] == at[i]


def test_a_healthy_stream_arms_the_monitor_and_latches_nothing(geometry):
    harness = Harness(geometry)
    statuses = harness.feed(healthy_stream(n=400, seed=3))
    arm = batches_to_arm(harness.limits)
    # Read at the tick of the check that arms it: the arm-th healthy batch.
    assert [s[FAULT_STATUS_ARMED] for s in statuses[:arm]] == [0.0] * (arm - 1) + [1.0]
    assert all(s[FAULT_STATUS_FAULTED] == 0.0 and s[FAULT_STATUS_COUNT] == 0.0 for s in statuses)
    assert all(s[FAULT_STATUS_ACTIVE] == 0.0 for s in statuses)
    assert all(math.isnan(s[FAULT_STATUS_TIME]) and math.isnan(s[FAULT_STATUS_DETECTED]) for s in statuses)


@pytest.mark.parametrize("n", [N, 1])
@pytest.mark.parametrize("what", ["nan", "station", "fk"])
def test_the_monitor_arms_only_after_enough_healthy_batches_in_a_row(geometry, what, n):
    harness = Harness(geometry, n=n)
    arm = batches_to_arm(harness.limits, n)
    assert arm == (2 if n == N else 6)  # command_lag 3: its history and the last sample all real
    stream = healthy_stream(n=300)
    bad = 3  # batches of a link still coming up, after arm - 1 healthy ones
    statuses = []
    for b in range(len(stream) // n):
        rows = stream[b * n : (b + 1) * n].copy()
        up = not (arm - 1 <= b < arm - 1 + bad)
        if what == "nan" and not up:
            rows[-1, 3] = math.nan
        if what == "station":
            harness.station[STATION_STATUS_FRESH] = float(up)
            harness.fix("station_status", harness.station)
        if what == "fk":
            harness.fix("fk_status", fk_status(valid=up))
        statuses.append(harness.check(rows))
    armed = [s[FAULT_STATUS_ARMED] for s in statuses]
    # Nothing latches before arming (a NaN, a station not fresh, FK not solving); the count starts again.
    first = armed.index(1.0)
    assert first == arm - 1 + bad + arm - 1
    assert all(s[FAULT_STATUS_FAULTED] == 0.0 for s in statuses)


def test_a_fault_present_from_the_start_latches_at_the_first_check_after_arming(geometry):
    harness = Harness(geometry)
    arm = batches_to_arm(harness.limits)
    # A load cell over its limb's limit from the first sample: finite, so the monitor arms, then latches.
    stream = healthy_stream(n=200)
    stream[:, 6 + 2] = -1.05 * harness.limits.limb_force_limit + np.arange(len(stream)) * 1e-3  # not flat
    statuses = harness.feed(stream)
    assert all(s[FAULT_STATUS_FAULTED] == 0.0 for s in statuses[:arm])
    latched = statuses[arm]
    assert latched[FAULT_STATUS_FAULTED] == 1.0 and latched[FAULT_STATUS_LIMB] == 3
    assert latched[FAULT_STATUS_CAUSE] in (FAULT_CODES["limb_overforce"], FAULT_CODES["load_cell_saturated"])


def test_between_checks_the_status_is_the_last_checks_verdict(geometry):
    harness = Harness(geometry)
    stream = healthy_stream(n=100)
    harness.feed(stream)
    settled = harness.status()
    assert settled[FAULT_STATUS_ARMED] == 1.0 and settled[FAULT_STATUS_FAULTED] == 0.0
    # Half a sample after the tick, and again at the tick just checked: a NaN in the window is not seen.
    bad = stream[-N:].copy()
    bad[0, 0] = math.nan
    harness.fix("limb_samples", bad[::-1].ravel())
    for t in (harness.k * PERIOD + 0.5 * DT, harness.k * PERIOD):
        harness.context.SetTime(t)
        assert np.array_equal(harness.status(), settled, equal_nan=True)
    # At the next tick it is.
    harness.context.SetTime((harness.k + 1) * PERIOD)
    assert harness.status()[FAULT_STATUS_CAUSE] == FAULT_CODES["encoder_nonfinite"]


def test_a_reenable_clears_only_on_its_rising_edge_once_the_cause_is_gone(geometry):
    harness = Harness(geometry)
    stream = healthy_stream(n=300)
    harness.feed(stream[:100])
    spike = stream[100:110].copy()
    spike[2, 7] = spike[7, 7] = math.nan  # a NaN force in two batches
    harness.check(spike[:5])
    harness.fix("reenable", [1.0])  # pressed while the cause is present: nothing clears
    status = harness.check(spike[5:])
    assert status[FAULT_STATUS_FAULTED] == 1.0 and status[FAULT_STATUS_ACTIVE] == FAULT_CODES["load_cell_nonfinite"]
    harness.feed(stream[110:140])  # healthy again, the button still held: no rising edge
    status = harness.status()
    assert status[FAULT_STATUS_FAULTED] == 1.0 and status[FAULT_STATUS_ACTIVE] == 0.0
    assert status[FAULT_STATUS_CAUSE] == FAULT_CODES["load_cell_nonfinite"] and status[FAULT_STATUS_LIMB] == 2
    harness.fix("reenable", [0.0])
    assert harness.check(stream[140:145])[FAULT_STATUS_FAULTED] == 1.0
    harness.fix("reenable", [1.0])
    cleared = harness.check(stream[145:150])
    assert cleared[FAULT_STATUS_FAULTED] == 0.0 and cleared[FAULT_STATUS_COUNT] == 1.0
    # A second fault latches again and counts.
    jump = stream[150:160].copy()
    jump[:, 5] += 0.004
    harness.feed(jump)
    again = harness.status()
    assert again[FAULT_STATUS_FAULTED] == 1.0 and again[FAULT_STATUS_COUNT] == 2.0
    assert again[FAULT_STATUS_CAUSE] == FAULT_CODES["encoder_rate"] and again[FAULT_STATUS_LIMB] == 6


def test_without_a_reenable_port_a_fault_stays_latched(geometry):
    harness = Harness(geometry, reenable=False)
    stream = healthy_stream(n=300)
    spike = stream.copy()
    spike[102, 7] = math.nan
    statuses = harness.feed(spike)
    assert statuses[-1][FAULT_STATUS_FAULTED] == 1.0 and statuses[-1][FAULT_STATUS_ACTIVE] == 0.0


@pytest.mark.parametrize(
    "flags, cause",
    [
        ((STATION_STATUS_STALE,), "station_stale"),
        ((STATION_STATUS_SEQUENCE_GAP,), "station_sequence_gap"),
        ((STATION_STATUS_FAULT,), "station_limb_flag"),
        ((STATION_STATUS_PROTECTIVE_STOP,), "station_machine_stop"),
        ((STATION_STATUS_CLOCK,), "station_clock"),
        ((), "station_stale"),  # a trip with no flag still set: the link went stale and came back
        ((STATION_STATUS_FAULT, STATION_STATUS_SEQUENCE_GAP), "station_sequence_gap"),
        ((STATION_STATUS_PROTECTIVE_STOP, STATION_STATUS_STALE), "station_stale"),
        ((STATION_STATUS_STALE, STATION_STATUS_CLOCK), "station_clock"),
    ],
)
def test_a_station_trip_latches_its_cause(geometry, flags, cause):
    harness = Harness(geometry)
    stream = healthy_stream(n=200)
    harness.station[STATION_STATUS_TRIPS] = 2.0  # trips before the monitor came up are not faults
    harness.fix("station_status", harness.station)
    statuses = harness.feed(stream[:100])
    assert statuses[-1][FAULT_STATUS_ARMED] == 1.0 and statuses[-1][FAULT_STATUS_FAULTED] == 0.0
    for flag in flags:  # flags set without a new trip are not a station cause
        harness.station[flag] = 1.0
    harness.fix("station_status", harness.station)
    assert harness.check(stream[100:105])[FAULT_STATUS_FAULTED] == 0.0
    harness.station[STATION_STATUS_TRIPS] = 3.0
    harness.fix("station_status", harness.station)
    status = harness.check(stream[105:110])
    assert status[FAULT_STATUS_FAULTED] == 1.0 and status[FAULT_STATUS_CAUSE] == FAULT_CODES[cause]
    assert status[FAULT_STATUS_LIMB] == 0.0
    # The trip counted once: with the flags cleared the cause is gone.
    for flag in flags:
        harness.station[flag] = 0.0
    harness.fix("station_status", harness.station)
    assert harness.check(stream[110:115])[FAULT_STATUS_ACTIVE] == 0.0


@pytest.mark.parametrize("valid", [True, False])
def test_the_fk_status_is_checked_once_armed_and_a_batchs_finding_is_stamped_at_its_newest_sample(geometry, valid):
    harness = Harness(geometry)
    stream = healthy_stream(n=200)
    harness.feed(stream[:100])
    # Solved with a residual above an encoder quantum, or not solved (then no residual either).
    harness.fix("fk_status", fk_status(valid, 3 * harness.limits.resolution if valid else math.nan))
    status = harness.check(stream[100:105])
    assert status[FAULT_STATUS_CAUSE] == FAULT_CODES["fk_failure"]
    if valid:
        assert status[FAULT_STATUS_VALUE] == pytest.approx(3 * harness.limits.resolution)
    else:
        assert math.isnan(status[FAULT_STATUS_VALUE])
    # FK solves the newest sample, taken one sample period before the check.
    assert status[FAULT_STATUS_TIME] == pytest.approx(harness.k * PERIOD - DT, abs=1e-12)


def drifting(harness, stream, *, controller=None, motion=0.0, batches=400):
    """Feeds a still stream with a compensated wrench along cell 3's column growing 20 N/s; the last status."""
    q = harness.geometry.home_pose + np.array([0.005, 0.0, -0.004, 0.01, 0.0, 0.0])
    column = screw_matrix(harness.geometry, q)[:, 2]
    harness.fix("X_BP", q)
    if controller is not None:
        harness.fix("controller_status", controller)
    if harness.monitor.GetInputPort("intention").HasValue(harness.context):
        intention = np.zeros(INTENTION_SIZE)
        intention[INTENTION_MOTION] = motion
        harness.fix("intention", intention)
    for b in range(batches):
        harness.fix("external_wrench", column * 20.0 * b * PERIOD)
        status = harness.check(stream)
        if status[FAULT_STATUS_FAULTED]:
            return status
    return status


def still(n=N):
    return healthy_stream(n=n, speeds=np.zeros(6))


def test_a_drift_is_checked_only_at_rest_and_idle(geometry):
    status = drifting(Harness(geometry), still())
    assert status[FAULT_STATUS_CAUSE] == FAULT_CODES["load_cell_drift"] and status[FAULT_STATUS_LIMB] == 3
    for flag in (CONTROLLER_STATUS_MOVING, CONTROLLER_STATUS_HELD, CONTROLLER_STATUS_PROTECTIVE_STOP):
        controller = np.zeros(CONTROLLER_STATUS_SIZE)
        controller[flag] = 1.0
        assert drifting(Harness(geometry), still(), controller=controller)[FAULT_STATUS_FAULTED] == 0.0, flag
    assert drifting(Harness(geometry), still(), motion=1.0)[FAULT_STATUS_FAULTED] == 0.0
    assert drifting(Harness(geometry, intention=False), still())[FAULT_STATUS_FAULTED] == 0.0
    assert drifting(Harness(geometry, controller=False), still())[FAULT_STATUS_FAULTED] == 0.0


def test_the_compensated_wrench_is_not_checked_while_a_calibration_run_holds_the_loop(geometry):
    over = np.array([300.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # beyond the 240 N limit
    for held, expected in ((0.0, FAULT_CODES["wrench_overforce"]), (1.0, 0.0)):
        harness = Harness(geometry)
        stream = healthy_stream(n=150)
        harness.feed(stream[:100])
        controller = np.zeros(CONTROLLER_STATUS_SIZE)
        controller[CONTROLLER_STATUS_HELD] = held
        harness.fix("controller_status", controller)
        harness.fix("external_wrench", over)
        assert harness.check(stream[100:105])[FAULT_STATUS_CAUSE] == expected
    # Without a controller nothing holds it: the wrench is checked.
    harness = Harness(geometry, controller=False)
    harness.feed(stream[:100])
    harness.fix("external_wrench", over)
    assert harness.check(stream[100:105])[FAULT_STATUS_CAUSE] == FAULT_CODES["wrench_overforce"]


def sensor_window(builder, stream, samples):
    """The window of ``samples`` over a stream as the sensors show it (row m taken at m dt, held from (m + 1) dt)."""
    times = (np.arange(len(stream)) + 1) * DT
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, np.asarray(stream).T)))
    split = builder.AddSystem(Demultiplexer([6, 6, 6]))
    builder.Connect(source.get_output_port(), split.get_input_port())
    lengths, forces, command = (split.get_output_port(i) for i in range(3))
    return add_sample_window(builder, lengths, forces, command, DT, samples)


@pytest.mark.parametrize("samples", [1, 2, 3, 5])
def test_the_sample_window_holds_the_last_samples_newest_first(samples):
    stream = np.arange(40 * SAMPLE_SIZE, dtype=float).reshape(40, SAMPLE_SIZE)
    builder = DiagramBuilder()
    window = sensor_window(builder, stream, samples)
    builder.ExportOutput(window, "window")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    for m in (10, 17, 30):
        simulator.AdvanceTo(m * DT)  # before the holds update at this tick, as the monitor reads it
        got = diagram.GetOutputPort("window").Eval(simulator.get_context())
        # At m dt the sensors show row m - 1; the window holds rows m - 1, m - 2, ... newest first.
        expected = np.concatenate([stream[m - 1 - k] for k in range(samples)])
        np.testing.assert_array_equal(got, expected)
    if samples > 1:
        names = {s.get_name() for s in diagram.GetSystems()}
        assert {"fault_monitor_sample", "fault_monitor_history", "fault_monitor_window"} <= names


def test_in_a_diagram_the_monitor_latches_a_jump_at_its_samples_time(geometry):
    stream = healthy_stream(n=400)
    start = 257
    stream[start:, 1] -= 0.003
    builder = DiagramBuilder()
    window = sensor_window(builder, stream, N)
    limits = limits_for(geometry, check_period=PERIOD)
    monitor = builder.AddSystem(FaultMonitor(geometry, limits, PERIOD, N))
    builder.Connect(window, monitor.GetInputPort("limb_samples"))
    for name, value in (("fk_status", fk_status()), ("X_BP", geometry.home_pose)):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), monitor.GetInputPort(name))
    builder.ExportOutput(monitor.GetOutputPort("fault_status"), "fault_status")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.39)
    status = diagram.GetOutputPort("fault_status").Eval(simulator.get_context())
    assert status[FAULT_STATUS_FAULTED] == 1.0 and status[FAULT_STATUS_CAUSE] == FAULT_CODES["encoder_rate"]
    assert status[FAULT_STATUS_LIMB] == 2 and status[FAULT_STATUS_TIME] == pytest.approx(start * DT, abs=1e-9)
    assert status[FAULT_STATUS_VALUE] == pytest.approx(-0.003, abs=2 * limits.resolution)
