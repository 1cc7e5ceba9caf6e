"""``MachineLink``: the machines' statuses in and their commands out, one Python call per tick for the cell.

The hardware station's one system. Every status period it pumps the bus,
judges each machine's newest ``stewart_status`` (``watchdog.StatusWatchdog``),
sends each machine the ``stewart_command`` of the tick
(``watchdog.CommandSender``, on the cell's status) and keeps what the
station's ports read in its state. One machine is a single platform's
station; several are a cell's, holding together.

Why one system and not Drake's ``LcmSubscriberSystem`` / ``LcmPublisherSystem``
around a watchdog and a sender: on hardware the diagram is paced to the
wall clock and must run faster than its machines. Those systems cost eight
to nine Python calls per machine per millisecond (the serializers, the
abstract-value copies, the watchdog's and the sender's ports and updates),
and the interface system adds a simulator step for each message it pumps:
the link alone was 0.34 s per simulated second per machine on a 2-core VM,
and a two-platform cell could not keep real time. Here it is one periodic
discrete update for all machines, and one write of its state; the measured
ports are that state, split by a C++ ``Demultiplexer`` (no Python when they
are read).

Timing, at the tick j (time t_j = j * period), in one periodic discrete update:

- the bus is pumped (``hardware.bus.Receiver``, which keeps every status
  received since the last tick: Drake's own subscriptions keep one): the
  newest status received on each channel is the one judged, and the gap
  check runs along all of them;
- each machine is sent the command of tick j: the ``limb_length_command``
  input as it was after tick j-1, on the cell's verdict that the diagram
  reads at tick j (the state of tick j-1), as the controller does, so that
  the two stop and hold at the same tick;
- each machine's verdict of this tick and its readings become the state
  (the ports) that the diagram reads from tick j+1: as a discrete update it
  runs beside the other systems' updates of tick j, which read the state of
  tick j-1, so a logger at t_j and an update at t_j read the same values
  (the estimator chain is computed once per tick).

So a status is read by the diagram at the tick after the one that pumped
it, as Drake's subscriber systems would give it (they update after the
tick at which the interface system pumped the bus). A status is dated by
that tick, or, on a run paced to the wall clock (``follow``), by when the
pump took it.

A status is decoded as the pump takes it (``messages.TolerantSerializer``:
one that does not decode is logged and skipped, so a run of bad ones looks
like silence and goes stale). The command goes out from the update, the one
side effect of an update event here: the link exists to have it.
"""

import math
import time

from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from spft_drake.hardware.bus import receiver
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.messages import TolerantSerializer, no_status, stewart_status
from spft_drake.hardware.watchdog import LATCH_SIZE, MEMORY_SIZE, CommandSender, StatusWatchdog
from spft_drake.stations.contract import STATION_STATUS_SIZE, cell_station_status


class _Machine:
    """One machine's channel, rules and newest status (what the bus handed over, outside the Context)."""

    def __init__(self, prefix: str, driver: StewartDriverConfig, bus: DrakeLcmInterface, period: float):
        self.prefix = prefix
        self.driver = driver
        self.bus = bus
        self.watchdog = StatusWatchdog(period, driver.watchdog)
        self.sender = CommandSender(period)
        self.serializer = TolerantSerializer(stewart_status, driver.status_channel, no_status())
        self.newest = no_status()
        self.between: list[int] = []  # the sequences received since the last tick, before the newest
        self.unread = False  # whether the newest came since the last tick
        self.arrived = math.nan  # when the link took the newest from the bus, host's clock (perf_counter), s
        receiver(bus).subscribe(driver.status_channel, self._on_status)

    def _on_status(self, data: bytes) -> None:
        message = self.serializer.decode(data)
        if message is not None:
            if self.unread:
                self.between.append(self.newest.sequence)
            self.newest, self.unread, self.arrived = message, True, time.perf_counter()

    def take(self) -> tuple:
        """(the newest status, the sequences received before it since the last call, when it was taken)."""
        between, self.between, self.unread = self.between, [], False
        return self.newest, between, self.arrived


class MachineLink(LeafSystem):
    """The machines' link: their statuses as the station's measured ports, the station's commands to them.

    .. pydrake_system::

        name: machine_link
        input_ports:
        - <prefix>limb_length_command
        output_ports:
        - link_state

    Per machine (``prefix`` "" for a single platform, ``"left."`` ... for a
    cell): ``limb_length_command`` (6, m) in. ``link_state`` is its whole
    state, one vector (one write per tick): per machine, in order, its
    ``limb_lengths_measured`` (6, m) and ``limb_forces_measured`` (6, N,
    tension positive), the newest status's readings, NaN until its link is
    established; its ``station_status`` (``STATION_STATUS_SIZE``,
    ``watchdog.StatusWatchdog``); the watchdog's memory and the sender's
    latch; then the cell's ``station_status``, ``cell_station_status`` of
    the machines' (a single machine's own): every machine's commands go out
    on it, so a fault on one makes each latch the command of the same tick
    and send ``enable: false``. ``add_machine_link`` splits it into the
    station's ports (a C++ ``Demultiplexer``). See the module docstring for
    the timing.
    """

    def __init__(self, period: float, drivers: list[StewartDriverConfig], buses, prefixes: list[str] | None = None):
        """Builds the system.

        Args:
            period: The status and command period, s (the stations' sample period).
            drivers: Each machine's link: channels and watchdog.
            buses: Each machine's ``DrakeLcmInterface`` (one may serve several).
            prefixes: Each machine's port prefix; None: one machine, unprefixed.

        Raises:
            ValueError: on a bad period or watchdog config, or prefixes that do not match the drivers.
        """
        super().__init__()
        prefixes = [""] if prefixes is None else list(prefixes)
        if not (len(prefixes) == len(drivers) == len(buses)) or (len(prefixes) > 1 and "" in prefixes):
            raise ValueError(f"one prefix, driver and bus per machine: {prefixes!r}, {len(drivers)}, {len(buses)}")
        self._period = float(period)
        self._machines = [_Machine(p, d, b, period) for p, d, b in zip(prefixes, drivers, buses, strict=True)]
        self._receivers = [receiver(b) for b in {id(b): b for b in buses}.values()]
        self._clock = None
        self._commands = [self.DeclareVectorInputPort(f"{m.prefix}limb_length_command", 6) for m in self._machines]
        state, statuses = [], []
        for m in self._machines:
            # Before the first tick: no readings, the verdict on no status yet (stale).
            status, _ = m.watchdog.assess(m.watchdog.initial_memory(), no_status(), 0.0)
            state += [math.nan] * 12 + status + m.watchdog.initial_memory() + m.sender.initial_latch()
            statuses.append(status)
        state += cell_station_status(statuses)
        self._cell = len(state) - STATION_STATUS_SIZE
        self.DeclareStateOutputPort("link_state", self.DeclareDiscreteState(BasicVector(state)))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Tick)
        self.set_name("machine_link")

    @staticmethod
    def block_sizes() -> list[int]:
        """One machine's part of ``link_state``: lengths, forces, station status, memory and latch."""
        return list(_BLOCK_SIZES)

    def _Tick(self, context, discrete):
        t = context.get_time()
        for bus in self._receivers:
            bus.pump()
        state = context.get_discrete_state(0).get_value().tolist()
        # The commands go out on the cell's verdict that the diagram reads at this tick (the last tick's),
        # as the controller does: the two stop, and hold, at the same tick.
        verdict = state[self._cell :]
        new, statuses = [], []
        for k, m in enumerate(self._machines):
            block = state[k * _BLOCK : (k + 1) * _BLOCK]
            newest, between, arrived = m.take()
            arrived = None if self._clock is None else self._clock.simulated_time(arrived)
            status, memory = m.watchdog.assess(block[_MEMORY:_LATCH], newest, t, between, arrived)
            latch = block[_LATCH:]
            command = self._commands[k].Eval(context).tolist()
            message = m.sender.message(latch, command, verdict, t)
            m.bus.Publish(channel=m.driver.command_channel, buffer=message.encode(), time_sec=t)
            readings = [*newest.limb_lengths, *newest.limb_forces] if StatusWatchdog.established(memory) else block[:12]
            new += readings + status + memory + m.sender.latch(latch, command, verdict)
            statuses.append(status)
        new += cell_station_status(statuses)
        discrete.get_mutable_vector(0).SetFromVector(new)

    def follow(self, clock) -> None:
        """Date the statuses by when the link took them from the bus, on ``clock`` (a
        ``runner.WallClockPacer``: the host's clock as the paced simulation's), instead of by the simulated
        time of the tick that reads them. (The bus hands a status over at the tick's pump, so that is at
        most the tick's lateness plus one period after it came.)

        Unpaced (in process, in tests) a status is dated by its tick. Paced to machines, a tick can run
        late (after a busy one) and the next ones catch up at once: dated by the ticks, the statuses would
        look as old as the ticks are apart, and stale; dated on the clock, they are as old as the bus and
        the link's pumps made them.
        """
        self._clock = clock

    def is_holding(self, context, machine: int = 0) -> bool:
        """Whether the machine's command sender holds a latched command in this Context."""
        latch = context.get_discrete_state(0).get_value()[machine * _BLOCK + _LATCH : (machine + 1) * _BLOCK]
        return CommandSender.is_holding(latch)

    def rejected(self, machine: int = 0) -> int:
        """How many statuses did not decode so far on the machine's channel (a diagnostic)."""
        return self._machines[machine].serializer.rejected


# One machine's block of the link's state: [lengths (6), forces (6), status, watchdog memory, latch].
_BLOCK_SIZES = (6, 6, STATION_STATUS_SIZE, MEMORY_SIZE + LATCH_SIZE)
_MEMORY = sum(_BLOCK_SIZES[:3])  # where the watchdog's memory starts in a block, then the latch
_LATCH = _MEMORY + MEMORY_SIZE
_BLOCK = sum(_BLOCK_SIZES)


def add_machine_link(builder: DiagramBuilder, period: float, drivers, buses, prefixes=None) -> tuple:
    """A ``MachineLink`` and the ``Demultiplexer`` that splits its state into the station's ports.

    Returns:
        (the link, {port name: OutputPort}): per machine ``<prefix>limb_lengths_measured``,
        ``<prefix>limb_forces_measured`` and ``<prefix>station_status``; with prefixes, the cell's
        ``station_status`` as well.
    """
    link = builder.AddSystem(MachineLink(period, drivers, buses, prefixes))
    prefixes = [""] if prefixes is None else list(prefixes)
    sizes = MachineLink.block_sizes() * len(prefixes) + [STATION_STATUS_SIZE]
    split = builder.AddNamedSystem("machine_link_ports", Demultiplexer(sizes))
    builder.Connect(link.get_output_port(), split.get_input_port())
    ports = {}
    for k, prefix in enumerate(prefixes):
        for j, name in enumerate(("limb_lengths_measured", "limb_forces_measured", "station_status")):
            ports[f"{prefix}{name}"] = split.get_output_port(4 * k + j)
    if prefixes != [""]:
        ports["station_status"] = split.get_output_port(4 * len(prefixes))
    return link, ports
