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
discrete update for all machines; the measured ports are state output
ports (no Python when they are read).

Timing, at the tick j (time t_j = j * period), in one periodic discrete update:

- the bus is pumped (``HandleSubscriptions(0)``): the newest status received
  on each channel is the one judged (older ones between two ticks are
  skipped, as a subscriber system would);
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
tick at which the interface system pumped the bus).

A status is decoded as it arrives (``messages.TolerantSerializer``: one that
does not decode is logged and skipped, so a run of bad ones looks like
silence and goes stale). The command goes out from the update, the one side
effect of an update event here: the link exists to have it.
"""

import math

import numpy as np
from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.messages import TolerantSerializer, no_status, stewart_status
from spft_drake.hardware.watchdog import MEMORY_SIZE, CommandSender, StatusWatchdog
from spft_drake.stations.contract import cell_station_status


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
        self.subscription = bus.Subscribe(channel=driver.status_channel, handler=self._on_status)

    def _on_status(self, data: bytes) -> None:
        message = self.serializer.decode(data)
        if message is not None:
            self.newest = message


class MachineLink(LeafSystem):
    """The machines' link: their statuses as the station's measured ports, the station's commands to them.

    .. pydrake_system::

        name: machine_link
        input_ports:
        - <prefix>limb_length_command
        output_ports:
        - <prefix>limb_lengths_measured
        - <prefix>limb_forces_measured
        - <prefix>station_status
        - station_status (a cell's)

    Per machine (``prefix`` "" for a single platform, ``"left."`` ... for a
    cell): ``limb_length_command`` (6, m) in; ``limb_lengths_measured`` (6,
    m) and ``limb_forces_measured`` (6, N, tension positive), the newest
    status's readings, NaN until its link is established; its
    ``station_status`` (``STATION_STATUS_SIZE``, ``watchdog.StatusWatchdog``).
    A cell also has ``station_status``, ``cell_station_status`` of its
    machines': every machine's commands go out on it, so a fault on one
    makes each latch the command of the same tick and send ``enable:
    false``. See the module docstring for the timing.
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
        self._buses = list({id(b): b for b in buses}.values())
        self._commands, self._memory, self._lengths, self._forces, self._status = [], [], [], [], []
        for m in self._machines:
            self._commands.append(self.DeclareVectorInputPort(f"{m.prefix}limb_length_command", 6))
            memory = m.watchdog.initial_memory() + m.sender.initial_latch()
            self._memory.append(self.DeclareDiscreteState(BasicVector(memory)))
            self._lengths.append(self.DeclareDiscreteState(np.full(6, math.nan)))
            self._forces.append(self.DeclareDiscreteState(np.full(6, math.nan)))
            # Before the first tick: the verdict on no status yet (stale).
            before, _ = m.watchdog.assess(m.watchdog.initial_memory(), no_status(), 0.0)
            self._status.append(self.DeclareDiscreteState(BasicVector(before)))
            self.DeclareStateOutputPort(f"{m.prefix}limb_lengths_measured", self._lengths[-1])
            self.DeclareStateOutputPort(f"{m.prefix}limb_forces_measured", self._forces[-1])
            self.DeclareStateOutputPort(f"{m.prefix}station_status", self._status[-1])
        self._cell = self._status[0]
        if len(self._machines) > 1:
            self._cell = self.DeclareDiscreteState(BasicVector(cell_station_status([before] * len(prefixes))))
            self.DeclareStateOutputPort("station_status", self._cell)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Tick)
        self.set_name("machine_link")

    def _Tick(self, context, discrete):
        t = context.get_time()
        for bus in self._buses:
            bus.HandleSubscriptions(0)
        memories, statuses = [], []
        for m, index in zip(self._machines, self._memory, strict=True):
            memory = context.get_discrete_state(index).get_value().tolist()
            status, watchdog_memory = m.watchdog.assess(memory[:MEMORY_SIZE], m.newest, t)
            memories.append((watchdog_memory, memory[MEMORY_SIZE:]))
            statuses.append(status)
        # The commands go out on the cell's verdict that the diagram reads at this tick (the last tick's),
        # as the controller does: the two stop, and hold, at the same tick.
        verdict = context.get_discrete_state(self._cell).get_value().tolist()
        for k, m in enumerate(self._machines):
            watchdog_memory, latch = memories[k]
            command = self._commands[k].Eval(context).tolist()
            message = m.sender.message(latch, command, verdict, t)
            m.bus.Publish(channel=m.driver.command_channel, buffer=message.encode(), time_sec=t)
            latch = m.sender.latch(latch, command, verdict)
            discrete.get_mutable_vector(self._memory[k]).SetFromVector(watchdog_memory + latch)
            discrete.get_mutable_vector(self._status[k]).SetFromVector(statuses[k])
            if StatusWatchdog.established(watchdog_memory):
                discrete.get_mutable_vector(self._lengths[k]).SetFromVector(m.newest.limb_lengths)
                discrete.get_mutable_vector(self._forces[k]).SetFromVector(m.newest.limb_forces)
        if len(self._machines) > 1:
            discrete.get_mutable_vector(self._cell).SetFromVector(cell_station_status(statuses))

    def is_holding(self, context, machine: int = 0) -> bool:
        """Whether the machine's command sender holds a latched command in this Context."""
        memory = context.get_discrete_state(self._memory[machine]).get_value()
        return CommandSender.is_holding(memory[MEMORY_SIZE:])

    def rejected(self, machine: int = 0) -> int:
        """How many statuses did not decode so far on the machine's channel (a diagnostic)."""
        return self._machines[machine].serializer.rejected
