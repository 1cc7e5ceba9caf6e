"""The one loop of the runs (``alignment.runner``): chunks, the order of the checks, what ends a run."""

import pytest

from spft_drake.alignment.runner import HeldFor, every, run_chunks


class FakeSimulator:
    """Records the times it is advanced to."""

    def __init__(self):
        self.times = []

    def AdvanceTo(self, t):
        self.times.append(t)


def test_the_loop_advances_in_chunks_to_the_end():
    sim = FakeSimulator()
    t, reason = run_chunks(sim, chunk=0.25, t_end=1.1)
    assert reason is None
    assert sim.times == pytest.approx([0.25, 0.5, 0.75, 1.0, 1.1])
    assert t == sim.times[-1]


def test_the_first_check_with_a_reason_ends_the_run_and_the_later_ones_are_not_called():
    sim = FakeSimulator()
    seen = []

    def first(t):
        seen.append(("first", t))
        return "done" if t >= 0.3 else None

    def second(t):
        seen.append(("second", t))

    t, reason = run_chunks(sim, chunk=0.1, t_end=10.0, after=[first, second])
    assert reason == "done"
    assert t == pytest.approx(0.3)
    assert seen[-1] == ("first", t) and ("second", t) not in seen
    assert len(sim.times) == 3


def test_a_check_before_the_chunk_stops_before_advancing():
    sim = FakeSimulator()
    t, reason = run_chunks(sim, chunk=0.1, t_end=None, before=[lambda t: "stop" if t > 0.15 else None])
    assert reason == "stop"
    assert sim.times == pytest.approx([0.1, 0.2])
    assert t == pytest.approx(0.2)


def test_held_for_ends_once_the_condition_held_long_enough_and_restarts_when_it_breaks():
    state = {"on": False}
    starts = []
    hold = HeldFor(lambda t: state["on"], 0.3, "held", on_start=starts.append)
    assert hold(0.0) is None and hold.since is None
    state["on"] = True
    assert hold(0.1) is None
    assert hold(0.3) is None  # 0.2 s so far
    state["on"] = False
    assert hold(0.4) is None and hold.since is None
    state["on"] = True
    assert hold(0.5) is None
    assert hold(0.8) == "held"
    assert starts == [0.1, 0.5]
    assert hold.first == 0.1


def test_held_for_slack_ends_a_rounding_early():
    hold = HeldFor(lambda t: True, 0.3, "held", slack=1e-9)
    hold(0.1)
    assert hold(0.1 + 0.3 - 5e-10) == "held"
    strict = HeldFor(lambda t: True, 0.3, "held")
    strict(0.1)
    assert strict(0.1 + 0.3 - 5e-10) is None


def test_every_calls_once_per_period_from_its_first_time():
    calls = []
    check = every(2.0, calls.append, first=1.0)
    for t in (0.5, 1.0, 1.5, 2.9, 3.0, 3.1, 5.5):
        assert check(t) is None
    assert calls == [1.0, 3.0, 5.5]


def test_the_wall_clock_pacer_never_lets_the_simulation_run_ahead_of_the_clock():
    import time

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import ZeroOrderHold

    from spft_drake.alignment.runner import WallClockPacer, pace

    hold = ZeroOrderHold(1e-3, 1)
    simulator = Simulator(hold)
    hold.get_input_port().FixValue(simulator.get_mutable_context(), [0.0])
    assert pace(simulator, 0.0) is None  # not paced
    pacer = pace(simulator, 10.0)
    assert isinstance(pacer, WallClockPacer) and pacer.work_fraction() is None
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    # 0.5 simulated s at 10x the wall clock: at least 50 ms of wall time, almost all of it waited (a 1 kHz
    # zero-order hold costs microseconds a step), one paced step per millisecond.
    assert time.perf_counter() - start >= 0.05 - 1e-4
    assert pacer.waited > 0.0 and pacer.steps >= 500
    assert 0.0 <= pacer.work_fraction() < 1.0
    pacer.restart()
    assert pacer.work_fraction() is None
    with pytest.raises(ValueError, match="rate"):
        WallClockPacer(0.0)
