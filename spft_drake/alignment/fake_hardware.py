"""The fake hardware: the simulated station playing the machine over LCM (simulation only).

``MakeFakeHardware`` wires the simulated station (``MakeStewartStation``) to
the bus the way a machine's controller would: it subscribes to
``spft_lcm.stewart_command`` on ``driver.command_channel``, applies each
fresh enabled command to the legs, holds position when commands go stale
(``driver.fake_hardware.command_timeout``) or say ``enable: false``, and
publishes ``spft_lcm.stewart_status`` on ``driver.status_channel`` every
sensor period. The simulated operator, if any, pushes on the component here,
on the machine's side, as a person would.

``run_fake_hardware`` runs it paced to the wall clock (``spft fake-hardware``)
so that ``spft simulate SCENARIO --hardware`` in another process drives it
exactly as it would drive a machine. Tests put both sides in one Diagram on
one ``DrakeLcm("memq://")`` instead and run them in lockstep (``run.py``).
"""

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, Diagram, DiagramBuilder, EventStatus, LeafSystem
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem

from spft_drake.core.geometry import StrokeLimits
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.hardware.config import FakeHardwareConfig
from spft_drake.hardware.messages import (
    LIMB_END_STOP,
    LIMB_FAULT,
    LIMB_SATURATED,
    TolerantSerializer,
    no_command,
    no_status,
    status_message,
    stewart_command,
    stewart_status,
)

# Layout of the fake machine's memory (one discrete state group).
_SEQ = 0  # sequence of the newest command seen at a tick (-1: none yet)
_ARRIVAL = 1  # time of the tick that first saw it, s (NaN: none yet)
_APPLIED = 2  # sequence of the last command applied (-1: none)
_HOLDING = 3  # 1.0 while holding position (stale, disabled or refused commands)
_MEMORY_SIZE = 4

_TIME_SLACK = 1e-9


class FakeMachine(LeafSystem):
    """What a machine's controller does with the messages, on top of the simulated station.

    .. pydrake_system::

        name: fake_machine
        input_ports:
        - command_message
        - limb_lengths_measured
        - limb_forces_measured
        - limb_faults (optional)
        output_ports:
        - limb_length_command
        - status_message

    ``command_message`` is the ``spft_lcm.stewart_command`` the subscriber
    holds; ``limb_lengths_measured`` and ``limb_forces_measured`` are the
    simulated station's sensors; ``limb_faults`` (6), optional, flags limb i
    ``LIMB_FAULT`` while > 0.5 (fault injection; unconnected: none).
    With ``link_faults`` the messages carry the scenario's link faults
    (``stations.faults``: a silent machine, sequence numbers that skip, go
    back or repeat, time stamps that go back or run fast, flags).
    ``limb_length_command`` (6, m) goes to the station: every ``period`` a
    periodic update applies the newest command if it is fresh (seen within
    ``command_timeout``), enabled, finite and within the strokes, and
    otherwise holds the last one applied (at first: ``initial_command``).
    ``status_message`` is the ``spft_lcm.stewart_status`` to publish every
    ``period``: the sensors, the flags (saturated beyond
    ``load_cell_range``, end stop at a stroke end, faults), whether it holds
    (``protective_stop``), the last command applied.
    """

    def __init__(
        self,
        initial_command,
        stroke: StrokeLimits,
        period: float,
        config: FakeHardwareConfig | None = None,
        link_faults=None,
    ):
        """Builds the system.

        Args:
            initial_command: Limb lengths held before the first command (6,), m.
            stroke: The limbs' stroke limits (a command outside is refused).
            period: Status and command period, s.
            config: Timeout and load-cell range; defaults if None.
            link_faults: ``stations.faults.LinkFaults`` to play in the status
                messages (sequence, time stamps, flags); None: none.
        """
        super().__init__()
        config = FakeHardwareConfig() if config is None else config
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be positive and finite, got {period!r}")
        config.validate(period)
        initial_command = np.asarray(initial_command, dtype=float)
        if initial_command.shape != (6,) or not np.all(np.isfinite(initial_command)):
            raise ValueError(f"initial_command must be six finite lengths, got {initial_command!r}")
        self._period = float(period)
        self._timeout = float(config.command_timeout)
        self._range = float(config.load_cell_range)
        self._stroke = (float(stroke.min_length), float(stroke.max_length))
        self._link_faults = link_faults if link_faults is not None and link_faults.faults else None

        self._message_port = self.DeclareAbstractInputPort("command_message", AbstractValue.Make(no_command()))
        self._lengths_port = self.DeclareVectorInputPort("limb_lengths_measured", 6)
        self._forces_port = self.DeclareVectorInputPort("limb_forces_measured", 6)
        self._faults_port = self.DeclareVectorInputPort("limb_faults", 6)
        self._command_index = self.DeclareDiscreteState(BasicVector(initial_command))
        self._memory_index = self.DeclareDiscreteState(BasicVector([-1.0, math.nan, -1.0, 1.0]))
        self.DeclareStateOutputPort("limb_length_command", self._command_index)
        self.DeclareAbstractOutputPort(
            "status_message", lambda: AbstractValue.Make(no_status()), self._CalcStatusMessage
        )
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._ApplyCommand)
        self.set_name("fake_machine")

    def is_holding(self, context) -> bool:
        """Whether the machine holds position (its ``protective_stop``) in this Context."""
        return context.get_discrete_state(self._memory_index).get_value()[_HOLDING] > 0.5

    def _ApplyCommand(self, context, discrete_state):
        # Plain Python on the message's lists: this runs every tick.
        t = context.get_time()
        msg = self._message_port.Eval(context)
        memory = context.get_discrete_state(self._memory_index).get_value().tolist()
        if msg.sequence >= 0 and msg.sequence != memory[_SEQ]:
            memory[_SEQ], memory[_ARRIVAL] = float(msg.sequence), t
        fresh = memory[_ARRIVAL] <= t + _TIME_SLACK and t - memory[_ARRIVAL] < self._timeout - _TIME_SLACK
        command = msg.limb_length_commands
        lo, hi = self._stroke
        valid = all(lo <= x <= hi for x in command)  # False for NaN too
        if fresh and msg.enable and valid:
            discrete_state.set_value(self._command_index, np.array(command, dtype=float))
            memory[_APPLIED], memory[_HOLDING] = float(msg.sequence), 0.0
        else:
            memory[_HOLDING] = 1.0
        discrete_state.set_value(self._memory_index, np.array(memory))

    def _CalcStatusMessage(self, context, output):
        t = context.get_time()
        lengths = self._lengths_port.Eval(context).tolist()
        forces = self._forces_port.Eval(context).tolist()
        lo, hi = self._stroke
        flags = [
            (LIMB_SATURATED if abs(f) >= self._range else 0) | (LIMB_END_STOP if not lo < x < hi else 0)
            for x, f in zip(lengths, forces, strict=True)
        ]
        if self._faults_port.HasValue(context):
            faults = self._faults_port.Eval(context).tolist()
            flags = [flag | (LIMB_FAULT if fault > 0.5 else 0) for flag, fault in zip(flags, faults, strict=True)]
        sequence, stamp = round(t / self._period), t
        if self._link_faults is not None:
            sequence, stamp, flags = self._link_faults.message_fields(t, sequence, stamp, flags)
        memory = context.get_discrete_state(self._memory_index).get_value()
        msg = status_message(
            stamp,
            sequence,
            lengths,
            forces,
            flags,
            protective_stop=memory[_HOLDING] > 0.5,
            command_sequence=int(memory[_APPLIED]),
        )
        output.set_value(msg)


@dataclass
class FakeHardwareRun:
    """What ``run_fake_hardware`` did.

    Attributes:
        simulated_time: Seconds simulated.
        wall_time: Seconds on the wall clock.
        commands_seen: Whether any command arrived.
        final_pose: The platform's true pose at the end (6,).
    """

    simulated_time: float
    wall_time: float
    commands_seen: bool
    final_pose: np.ndarray = field(default_factory=lambda: np.zeros(6))


def MakeFakeHardware(
    run,
    *,
    lcm: DrakeLcmInterface | None = None,
    with_operator: bool = True,
    meshcat=None,
) -> Diagram:
    """The simulated station as a machine on the bus (see the module docstring).

    Args:
        run: The alignment run (``ResolvedRun``; a scenario is resolved first): its
            station (as built for the alignment: with no calibration run it starts
            at the start pose), its operator and its ``driver``.
        lcm: The bus instead of a new ``DrakeLcm(scenario.driver.lcm)``.
        with_operator: Add the simulated operator (pushing as in
            ``spft simulate``); False exports the station's ``external_wrench``.
        meshcat: Draw the platform there.

    Returns:
        The Diagram, named ``fake_hardware``. It exports the station's
        truth ports (``platform_pose_true``, ``external_wrench_true``,
        ``limb_lengths_true``), the machine's applied ``limb_length_command``,
        the operator's ``aligned`` (with the operator) and the inputs
        ``limb_faults`` (fault injection) and, without the operator,
        ``external_wrench``.
    """
    from spft_drake.alignment.builder import make_simulated_operator
    from spft_drake.alignment.resolved_run import as_run
    from spft_drake.stations.stewart_station import MakeStewartStation

    run = as_run(run)
    driver = run.scenario.driver
    station_config = run.station
    if lcm is None:
        lcm = DrakeLcm(driver.lcm)

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(station_config, machine=run.station_machine, meshcat=meshcat))
    interface = builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
    machine = add_fake_machine(builder, interface, station, station_config, run.station_machine, driver)
    builder.ExportInput(machine.GetInputPort("limb_faults"), "limb_faults")

    if with_operator:
        operator = builder.AddSystem(make_simulated_operator(run))
        builder.Connect(station.GetOutputPort("platform_pose_true"), operator.GetInputPort("platform_pose_true"))
        builder.Connect(operator.GetOutputPort("external_wrench"), station.GetInputPort("external_wrench"))
        builder.ExportOutput(operator.GetOutputPort("aligned"), "aligned")
    else:
        builder.ExportInput(station.GetInputPort("external_wrench"), "external_wrench")
    for name in ("platform_pose_true", "external_wrench_true", "limb_lengths_true"):
        builder.ExportOutput(station.GetOutputPort(name), name)
    builder.ExportOutput(machine.GetOutputPort("limb_length_command"), "limb_length_command")
    diagram = builder.Build()
    diagram.set_name("fake_hardware")
    return diagram


def add_fake_machine(builder: DiagramBuilder, interface, station, station_config, machine, driver, prefix: str = ""):
    """One machine's controller on the bus: its command subscriber, ``FakeMachine`` and status publisher, on
    ``driver``'s channels, between the bus and ``station``'s ``<prefix>`` contract ports. Returns the
    ``FakeMachine``. Before the first command the legs hold the pose the station starts at (as the station's
    own PD does when its command input is the initial pose's lengths)."""
    from spft_drake.hardware.hardware_station import station_period
    from spft_drake.stations.faults import LinkFaults

    period = station_period(station_config)
    geometry = machine.nominal
    subscriber = builder.AddNamedSystem(
        f"{prefix}command_subscriber",
        LcmSubscriberSystem(
            driver.command_channel, TolerantSerializer(stewart_command, driver.command_channel, no_command()), interface
        ),
    )
    fake = builder.AddNamedSystem(
        f"{prefix}fake_machine",
        FakeMachine(
            geometry.readings_from_lengths(inverse_kinematics(geometry, machine.initial_pose)),
            geometry.stroke,
            period,
            driver.fake_hardware,
            link_faults=LinkFaults(station_config.faults, period),
        ),
    )
    builder.Connect(subscriber.get_output_port(), fake.GetInputPort("command_message"))
    for port in ("limb_lengths_measured", "limb_forces_measured"):
        builder.Connect(station.GetOutputPort(f"{prefix}{port}"), fake.GetInputPort(port))
    builder.Connect(fake.GetOutputPort("limb_length_command"), station.GetInputPort(f"{prefix}limb_length_command"))
    publisher = builder.AddNamedSystem(
        f"{prefix}status_publisher",
        LcmPublisherSystem(
            driver.status_channel,
            TolerantSerializer(stewart_status, driver.status_channel, no_status()),
            interface,
            publish_period=period,
        ),
    )
    builder.Connect(fake.GetOutputPort("status_message"), publisher.get_input_port())
    return fake


def wait_for_first_command(lcm: DrakeLcmInterface, channel: str, *, timeout: float, poll_ms: int = 100) -> bool:
    """Pump the bus until a message arrives on ``channel`` or ``timeout`` s pass; whether one came."""
    seen = []
    lcm.Subscribe(channel=channel, handler=lambda _raw: seen.append(True) if not seen else None)
    deadline = time.monotonic() + timeout
    while not seen and time.monotonic() < deadline:
        lcm.HandleSubscriptions(poll_ms)
    return bool(seen)


def run_fake_hardware(
    run,
    *,
    duration: float | None = None,
    wait: float = math.inf,
    lcm: DrakeLcmInterface | None = None,
    realtime_rate: float = 1.0,
    with_operator: bool = True,
    output_dir=None,
    progress=print,
) -> FakeHardwareRun:
    """Run the fake hardware paced to the wall clock (what ``spft fake-hardware`` does).

    It first waits (up to ``wait`` s) for a command on the bus, so that its
    clock, and the simulated operator's start, line up with the diagram's;
    then it simulates for ``duration`` s (default: the scenario's planned
    calibration, start delay, alignment time and hold), or until interrupted
    (Ctrl-C ends it cleanly).

    Args:
        run: The alignment run (``ResolvedRun``; a scenario is resolved first).
        duration: Seconds to run after the first command; None: see above.
        wait: Seconds to wait for the first command (inf: for ever; 0: don't).
        lcm: The bus instead of ``DrakeLcm(scenario.driver.lcm)``.
        realtime_rate: Pace to this multiple of the wall clock (1: as a machine).
        with_operator: Let the simulated operator push.
        output_dir: Where to write ``limb_log.csv`` (every status published,
            as a limb log) and ``bus.lcm`` (both channels, lcm-logger format);
            None writes nothing.
        progress: Called with one line of text now and then (None: silent).
    """
    from spft_drake.alignment.resolved_run import as_run

    run = as_run(run)
    say = progress or (lambda _line: None)
    driver = run.scenario.driver
    lcm = DrakeLcm(driver.lcm) if lcm is None else lcm
    diagram = MakeFakeHardware(run, lcm=lcm, with_operator=with_operator)
    from spft_drake.alignment.status_log import BusRecorder

    recorder = BusRecorder(lcm, driver.status_channel, driver.command_channel) if output_dir is not None else None
    if duration is None:
        duration = run.t_end + run.scenario.hold_after_aligned
    url = lcm.get_lcm_url()
    # Everything is built and initialized before the wait, so that the first status follows the
    # first command at once (the diagram's watchdog is waiting for it).
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    if recorder is not None:

        def take_recorded(_context):  # every step: no machine link pumps the recorder's bus here
            recorder.pump()
            return EventStatus.Succeeded()

        simulator.set_monitor(take_recorded)
    context = simulator.get_mutable_context()
    machine = diagram.GetSubsystemByName("fake_machine")
    machine_context = machine.GetMyContextFromRoot(context)
    pose_port = diagram.GetOutputPort("platform_pose_true")
    simulator.Initialize()
    seen = True
    if wait > 0:
        say(f"spft fake-hardware: waiting for commands on {driver.command_channel} ({url}); Ctrl-C to stop")
        seen = wait_for_first_command(lcm, driver.command_channel, timeout=wait)
        if not seen:
            say(f"spft fake-hardware: no command within {wait:g} s; starting anyway")
    say(
        f"spft fake-hardware: running {duration:.1f} s at {realtime_rate:g}x real time; status on"
        f" {driver.status_channel}, commands on {driver.command_channel}"
    )
    simulator.ResetStatistics()  # pace from now, not from before the wait
    wall0 = time.perf_counter()
    holding_reported = None
    t = 0.0
    try:
        while t < duration - 1e-9:
            t = min(t + 0.1, duration)
            simulator.AdvanceTo(t)
            holding = machine.is_holding(machine_context)
            if holding != holding_reported:
                holding_reported = holding
                what = "holds position (no fresh enabled command)" if holding else "follows the commands"
                say(f"  t = {t:6.1f} s  machine {what}")
    except KeyboardInterrupt:
        say("spft fake-hardware: interrupted")
    wall = time.perf_counter() - wall0
    sim_time = context.get_time()
    pose = pose_port.Eval(context).copy()
    say(f"spft fake-hardware: simulated {sim_time:.1f} s in {wall:.1f} s wall")
    if recorder is not None:
        out = Path(output_dir)
        out.mkdir(parents=True, exist_ok=True)
        recorder.write_limb_log(out / "limb_log.csv")
        recorder.write_lcm_log(out / "bus.lcm")
        say(f"spft fake-hardware: wrote {recorder.statuses} statuses to {out / 'limb_log.csv'} and {out / 'bus.lcm'}")
    return FakeHardwareRun(simulated_time=sim_time, wall_time=wall, commands_seen=seen, final_pose=pose)
