"""``MakeCooperativeHardwareStation``: several machines, one driver each, with the cooperative station's ports.

The hardware side of ``stations.cooperative_station``: one
``MakeHardwareStation`` per platform, each on its own channels (its
``StewartDriverConfig``), its station contract exported under the
platform's name (``left.limb_length_command``, ``left.limb_lengths_measured``,
``left.limb_forces_measured``, ``left.station_status``), so that the same
chains read them. No simulation-only port: the component's truth and the
hand's ``external_wrench`` exist only in the simulated cell.
"""

from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder

from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.hardware_station import MakeHardwareStation
from spft_drake.stations.contract import STATION_INPUT_PORTS, STATION_OUTPUT_PORTS


def check_drivers(names: list[str], drivers: list[StewartDriverConfig], *, path=None) -> None:
    """One driver per platform, no two on the same channel: else SpftInputError naming the field."""
    if len(drivers) != len(names):
        raise SpftInputError(
            f"one driver per platform: {len(names)} platforms, {len(drivers)} drivers", path=path, field="drivers"
        )
    seen = {}
    for k, driver in enumerate(drivers):
        for field in ("status_channel", "command_channel"):
            channel = getattr(driver, field)
            if channel in seen:
                raise SpftInputError(
                    f"channel {channel!r} is already the {seen[channel]}: each machine needs its own",
                    path=path,
                    field=f"drivers[{k}].{field}",
                )
            seen[channel] = f"{names[k]} platform's {field}"


def MakeCooperativeHardwareStation(
    stations, names: list[str], drivers: list[StewartDriverConfig], *, lcm: DrakeLcmInterface | None = None
) -> Diagram:
    """The platforms' hardware stations in one Diagram, their ports prefixed, named ``cooperative_station``.

    Args:
        stations: Each platform's station scenario (its sensors' sample rate is the link's period).
        names: The platforms' names (the ports' prefixes).
        drivers: Each platform's link (bus, channels, watchdog).
        lcm: One bus for all (e.g. ``memq://`` with fake hardware in the same process); None: each driver's own.
    """
    check_drivers(names, drivers)
    builder = DiagramBuilder()
    for name, station, driver in zip(names, stations, drivers, strict=True):
        machine = builder.AddNamedSystem(f"{name}.stewart_station", MakeHardwareStation(station, driver, lcm=lcm))
        for port in STATION_INPUT_PORTS:
            builder.ExportInput(machine.GetInputPort(port), f"{name}.{port}")
        for port in STATION_OUTPUT_PORTS:
            builder.ExportOutput(machine.GetOutputPort(port), f"{name}.{port}")
    diagram = builder.Build()
    diagram.set_name("cooperative_station")
    return diagram
