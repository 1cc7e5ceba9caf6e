"""The one loop that runs an alignment diagram: ``run_chunks`` and the stop conditions it checks.

``run_simulation``, ``run_on_hardware`` and ``run_interactive`` each advance
their Simulator in chunks of simulated time and look between chunks: at the
fault monitor, the calibration run, the operator, the clock. The loop is
here once; each runner gives it the checks it needs, in order, and the first
check that names a reason ends the run. The chunk is coarse (tens of
milliseconds) so the look costs nothing per step; a ``Simulator`` monitor
would run Python after every step (only the ``WallClockPacer`` of a run on
machines does, where it has to).
"""

import time
from collections.abc import Callable, Iterable

from pydrake.systems.framework import EventStatus

#: A check: called with the simulated time; a reason (a non-empty string) ends the run.
Check = Callable[[float], str | None]


def run_chunks(
    simulator,
    *,
    chunk: float,
    t_end: float | None = None,
    before: Iterable[Check] = (),
    after: Iterable[Check] = (),
) -> tuple[float, str | None]:
    """Advance ``simulator`` in chunks of ``chunk`` s, from 0, to ``t_end`` (None: until a check ends it).

    Before each chunk each of ``before`` is called with the time reached so
    far, after it each of ``after``; the first to return a reason ends the run
    there (the checks after it are not called).

    Returns:
        (the time reached, the reason; None when ``t_end`` was reached).
    """
    before, after = tuple(before), tuple(after)
    t = 0.0
    while t_end is None or t < t_end - 1e-9:
        for check in before:
            reason = check(t)
            if reason:
                return t, reason
        t = t + chunk if t_end is None else min(t + chunk, t_end)
        simulator.AdvanceTo(t)
        for check in after:
            reason = check(t)
            if reason:
                return t, reason
    return t, None


class HeldFor:
    """A condition that ends the run once it has held for ``hold`` s.

    Args:
        condition: Called with the time; True while the condition holds.
        hold: How long it must hold, s.
        reason: The reason the run ends with.
        on_start: Called with the time when the condition starts to hold (e.g. says so).
        slack: Ends the run ``slack`` s early (a margin for the chunks' rounding).

    Attributes:
        since: When the condition started to hold this time (None: it does not hold).
        first: When it first held (None: never).
    """

    def __init__(self, condition, hold: float, reason: str, *, on_start=None, slack: float = 0.0):
        self.condition, self.hold, self.reason = condition, hold, reason
        self.on_start, self.slack = on_start, slack
        self.since = self.first = None

    def __call__(self, t: float) -> str | None:
        if not self.condition(t):
            self.since = None
            return None
        if self.since is None:
            self.since = t
            self.first = t if self.first is None else self.first
            if self.on_start is not None:
                self.on_start(t)
        return self.reason if t - self.since >= self.hold - self.slack else None


def every(period: float, action, *, first: float = 0.0, slack: float = 0.0) -> Check:
    """A check that calls ``action(t)`` once each ``period`` s of simulated time (from ``first``); never ends the run.

    ``slack``: calls it that much early (a margin for the chunks' rounding).
    """
    due = [first]

    def check(t: float) -> None:
        if t >= due[0] - slack:
            due[0] += period
            action(t)

    return check


class WallClockPacer:
    """Keeps a Simulator at (not ahead of) the wall clock by spinning after each step, instead of sleeping.

    A run on machines exchanges a status and a command with each every
    millisecond, with half of that millisecond to spare or less. Drake's own
    pacing (``set_target_realtime_rate``) sleeps until the next step is due;
    on the 2-core VM here the work after each sleep then took about 1.8 times
    as long as back to back (the core goes cold), and a cell's diagram paced
    that way was busy 85-95 % of the wall time and its links tripped. This
    waits on the core, so each step runs at its flat-out cost; the price is
    one core kept busy for the run.

    Use: ``simulator.set_monitor(WallClockPacer(rate))`` (Drake calls the
    monitor after every step); the clock starts at the first call.

    Attributes:
        rate: Simulated seconds per wall second.
        waited: Wall seconds spent waiting for the clock so far.
        steps: Steps paced so far.
    """

    def __init__(self, rate: float = 1.0):
        if not rate > 0:
            raise ValueError(f"rate must be positive, got {rate!r}")
        self.rate = float(rate)
        self.waited = 0.0
        self.steps = 0
        self._start = None

    def __call__(self, context) -> EventStatus:
        now = time.perf_counter()
        if self._start is None:
            self._start = (now, context.get_time())
        due = self._start[0] + (context.get_time() - self._start[1]) / self.rate
        if now < due:
            while time.perf_counter() < due:
                pass
            self.waited += time.perf_counter() - now
        self.steps += 1
        return EventStatus.Succeeded()

    def simulated_time(self, wall: float) -> float | None:
        """The simulated time that a wall time (``time.perf_counter``) is due at (None: not started, or NaN)."""
        if self._start is None or wall != wall:
            return None
        return self._start[1] + (wall - self._start[0]) * self.rate

    def restart(self) -> None:
        """Start the clock again at the next step (after a wait outside the simulation)."""
        self._start = None

    def work_fraction(self) -> float | None:
        """The share of the wall time since the start spent working, not waiting (None: not started)."""
        if self._start is None:
            return None
        wall = time.perf_counter() - self._start[0]
        return 1.0 - self.waited / wall if wall > 0 else None


def pace(simulator, realtime_rate: float) -> WallClockPacer | None:
    """Pace ``simulator`` to ``realtime_rate`` times the wall clock with a ``WallClockPacer`` (0: not paced)."""
    if realtime_rate <= 0:
        return None
    pacer = WallClockPacer(realtime_rate)
    simulator.set_monitor(pacer)
    return pacer
