"""``MakeHardwareStation``: the station port contract over LCM, for a real machine (or the fake one).

In the manner of manipulation's hardware station (``MakeHardwareStation(..., hardware=True)`` there):
exactly the ports of the station contract (``spft_drake.stations.contract``),
built from Drake's LCM systems on a ``DrakeLcm`` whose URL the scenario gives
(``driver.lcm``, a ``DrakeLcmParams``).

Inside: an ``LcmInterfaceSystem`` (pumps the bus during the simulation), an
``LcmSubscriberSystem`` of ``spft_lcm.stewart_status`` on
``driver.status_channel``, the ``StatusWatchdog``, the ``CommandSender`` and
an ``LcmPublisherSystem`` of ``spft_lcm.stewart_command`` on
``driver.command_channel`` publishing every sensor period. The simulation-
only ports of the simulated station (true pose, ``external_wrench``, ...)
are absent; ``require_station_port`` fails with a clear message when a
diagram asks for one.
"""

from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem

from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.messages import TolerantSerializer, no_command, no_status, stewart_command, stewart_status
from spft_drake.hardware.watchdog import CommandSender, StatusWatchdog
from spft_drake.stations.contract import STATION_OUTPUT_PORTS


#: Ports of the hardware station: name -> size (the simulated station has these too).
def station_period(scenario) -> float:
    """The status and command period of a station scenario, s (its sensors' sample period)."""
    return 1.0 / scenario.sensors.sample_rate


def MakeHardwareStation(
    scenario,
    driver: StewartDriverConfig | None = None,
    *,
    lcm: DrakeLcmInterface | None = None,
    sender_status: bool = False,
) -> Diagram:
    """Build the hardware station (see the module docstring for its ports).

    Args:
        scenario: The station scenario (``StationScenario``): only its sensor
            sample rate is used, as the status and command period.
        driver: Bus, channels and watchdog; defaults if None.
        lcm: The bus to use instead of a new ``DrakeLcm(driver.lcm)``: pass
            one ``DrakeLcm("memq://")`` to this station and to the fake
            hardware to run both in one process.
        sender_status: Export the command sender's ``station_status`` as the input
            ``sender_station_status`` instead of feeding it this station's own: the machines of a cell hold
            together, on the cell's status (``hardware.cooperative_station``).

    Returns:
        The Diagram, named ``stewart_station`` like the simulated one.

    Raises:
        ValueError: on a bad driver config.
    """
    driver = StewartDriverConfig() if driver is None else driver
    period = station_period(scenario)
    problems = driver.validate(period)
    if problems:
        raise ValueError("; ".join(f"driver.{field}: {message}" for field, message in problems))
    if lcm is None:
        lcm = DrakeLcm(driver.lcm)

    builder = DiagramBuilder()
    interface = builder.AddNamedSystem("lcm_interface", LcmInterfaceSystem(lcm))
    subscriber = builder.AddNamedSystem(
        "status_subscriber",
        LcmSubscriberSystem(
            driver.status_channel, TolerantSerializer(stewart_status, driver.status_channel, no_status()), interface
        ),
    )
    watchdog = builder.AddSystem(StatusWatchdog(period, driver.watchdog))
    builder.Connect(subscriber.get_output_port(), watchdog.GetInputPort("status_message"))
    sender = builder.AddSystem(CommandSender(period))
    if sender_status:
        builder.ExportInput(sender.GetInputPort("station_status"), "sender_station_status")
    else:
        builder.Connect(watchdog.GetOutputPort("station_status"), sender.GetInputPort("station_status"))
    publisher = builder.AddNamedSystem(
        "command_publisher",
        LcmPublisherSystem(
            driver.command_channel,
            TolerantSerializer(stewart_command, driver.command_channel, no_command()),
            interface,
            publish_period=period,
        ),
    )
    builder.Connect(sender.GetOutputPort("command_message"), publisher.get_input_port())

    builder.ExportInput(sender.GetInputPort("limb_length_command"), "limb_length_command")
    for name in STATION_OUTPUT_PORTS:
        builder.ExportOutput(watchdog.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("stewart_station")
    return diagram


def is_hardware_station(station) -> bool:
    """Whether a station Diagram is the hardware one (it has no plant)."""
    return not station.HasSubsystemNamed("plant")
