"""``MakeHardwareStation``: the station port contract over LCM, for a real machine (or the fake one).

In the manner of manipulation's hardware station (``MakeHardwareStation(..., hardware=True)`` there):
exactly the ports of the station contract (``spft_drake.stations.contract``),
on a ``DrakeLcm`` whose URL the scenario gives (``driver.lcm``, a
``DrakeLcmParams``).

Inside: one ``hardware.link.MachineLink`` (and the ``Demultiplexer`` of its
state into the ports), which pumps the bus every status
period, judges the newest ``spft_lcm.stewart_status`` on
``driver.status_channel`` (the watchdog) and publishes the
``spft_lcm.stewart_command`` of the tick on ``driver.command_channel``. The
simulation-only ports of the simulated station (true pose,
``external_wrench``, ...) are absent; ``require_station_port`` fails with a
clear message when a diagram asks for one.
"""

from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder

from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.link import add_machine_link
from spft_drake.stations.contract import STATION_INPUT_PORTS, STATION_OUTPUT_PORTS


def station_period(scenario) -> float:
    """The status and command period of a station scenario, s (its sensors' sample period)."""
    return 1.0 / scenario.sensors.sample_rate


def checked_driver(driver: StewartDriverConfig | None, period: float) -> StewartDriverConfig:
    """The driver (defaults if None), or ValueError naming each bad field."""
    driver = StewartDriverConfig() if driver is None else driver
    problems = driver.validate(period)
    if problems:
        raise ValueError("; ".join(f"driver.{field}: {message}" for field, message in problems))
    return driver


def MakeHardwareStation(
    scenario,
    driver: StewartDriverConfig | None = None,
    *,
    lcm: DrakeLcmInterface | None = None,
) -> Diagram:
    """Build the hardware station (see the module docstring for its ports).

    Args:
        scenario: The station scenario (``StationScenario``): only its sensor
            sample rate is used, as the status and command period.
        driver: Bus, channels and watchdog; defaults if None.
        lcm: The bus to use instead of a new ``DrakeLcm(driver.lcm)``: pass
            one ``DrakeLcm("memq://")`` to this station and to the fake
            hardware to run both in one process.

    Returns:
        The Diagram, named ``stewart_station`` like the simulated one.

    Raises:
        ValueError: on a bad driver config.
    """
    period = station_period(scenario)
    driver = checked_driver(driver, period)
    builder = DiagramBuilder()
    link, ports = add_machine_link(builder, period, [driver], [DrakeLcm(driver.lcm) if lcm is None else lcm])
    for name in STATION_INPUT_PORTS:
        builder.ExportInput(link.GetInputPort(name), name)
    for name in STATION_OUTPUT_PORTS:
        builder.ExportOutput(ports[name], name)
    diagram = builder.Build()
    diagram.set_name("stewart_station")
    return diagram


def is_hardware_station(station) -> bool:
    """Whether a station Diagram is the hardware one (it has no plant)."""
    return not station.HasSubsystemNamed("plant")
