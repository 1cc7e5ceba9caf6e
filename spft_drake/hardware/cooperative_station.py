"""``MakeCooperativeHardwareStation``: several machines, one driver each, with the cooperative station's ports.

The hardware side of ``stations.cooperative_station``: one
``hardware.link.MachineLink`` for all the machines, each on its own channels
(its ``StewartDriverConfig``), its station contract exported under the
platform's name (``left.limb_length_command``, ``left.limb_lengths_measured``,
``left.limb_forces_measured``, ``left.station_status``), so that the same
chains read them. No simulation-only port: the component's truth and the
hand's ``external_wrench`` exist only in the simulated cell.

The machines hold together: every machine's commands go out on the cell's
status (``stations.contract.cell_station_status``, exported as
``station_status``), so a link or limb fault on one makes each latch the
command of the same tick and send ``enable: false``; the one holding while
the other finished its ramp would squeeze the component (about 230 N for a
5 ms segment here).
"""

from pydrake.lcm import DrakeLcm, DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder

from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.hardware_station import checked_driver, station_period
from spft_drake.hardware.link import add_machine_link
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
    stations,
    names: list[str],
    drivers: list[StewartDriverConfig],
    *,
    lcm: DrakeLcmInterface | list[DrakeLcmInterface] | None = None,
) -> Diagram:
    """The platforms' hardware stations in one Diagram, their ports prefixed, named ``cooperative_station``.

    Args:
        stations: Each platform's station scenario (its sensors' sample rate is the link's period).
        names: The platforms' names (the ports' prefixes).
        drivers: Each platform's link (bus, channels, watchdog).
        lcm: One bus for all (e.g. ``memq://`` with fake hardware in the same process), or one per platform;
            None: each driver's own.
    """
    check_drivers(names, drivers)
    period = station_period(stations[0])
    if any(station_period(station) != period for station in stations):
        raise SpftInputError(
            "the cell's machines share one status and command period: "
            + ", ".join(f"{n} {station_period(s) * 1e3:g} ms" for n, s in zip(names, stations, strict=True)),
            field="sensors.sample_rate",
        )
    drivers = [checked_driver(driver, period) for driver in drivers]
    buses = lcm if isinstance(lcm, list | tuple) else [lcm] * len(names)
    buses = [DrakeLcm(driver.lcm) if bus is None else bus for driver, bus in zip(drivers, buses, strict=True)]
    builder = DiagramBuilder()
    link, ports = add_machine_link(builder, period, drivers, buses, [f"{name}." for name in names])
    for name in names:
        for port in STATION_INPUT_PORTS:
            builder.ExportInput(link.GetInputPort(f"{name}.{port}"), f"{name}.{port}")
        for port in STATION_OUTPUT_PORTS:
            builder.ExportOutput(ports[f"{name}.{port}"], f"{name}.{port}")
    builder.ExportOutput(ports["station_status"], "station_status")
    diagram = builder.Build()
    diagram.set_name("cooperative_station")
    return diagram
