"""``MakeCooperativeHardwareStation``: several machines, one driver each, with the cooperative station's ports.

The hardware side of ``stations.cooperative_station``: one
``MakeHardwareStation`` per platform, each on its own channels (its
``StewartDriverConfig``), its station contract exported under the
platform's name (``left.limb_length_command``, ``left.limb_lengths_measured``,
``left.limb_forces_measured``, ``left.station_status``), so that the same
chains read them. No simulation-only port: the component's truth and the
hand's ``external_wrench`` exist only in the simulated cell.

The machines hold together: every machine's command sender watches the
cell's status (``AllStations``, exported as ``station_status``), so a link
or limb fault on one makes each sender latch the command of the same tick
and send ``enable: false``; the one holding while the other finished its
ramp would squeeze the component (about 230 N for a 5 ms segment here).
"""

from pydrake.lcm import DrakeLcmInterface
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem

from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.hardware_station import MakeHardwareStation
from spft_drake.stations.contract import (
    STATION_INPUT_PORTS,
    STATION_OUTPUT_PORTS,
    STATION_STATUS_SIZE,
    cell_station_status,
)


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


class AllStations(LeafSystem):
    """``stations.contract.cell_station_status`` of the machines' statuses: the cell's, which every machine's
    command sender holds on and the one motion law watches.

    .. pydrake_system::

        name: all_stations
        input_ports:
        - <name>.station_status
        output_ports:
        - station_status
    """

    def __init__(self, names: list[str]):
        super().__init__()
        self.set_name("all_stations")
        self._ports = [self.DeclareVectorInputPort(f"{n}.station_status", STATION_STATUS_SIZE) for n in names]
        self.DeclareVectorOutputPort("station_status", STATION_STATUS_SIZE, self._CalcStatus)

    def _CalcStatus(self, context, output):
        output.SetFromVector(cell_station_status([port.Eval(context).tolist() for port in self._ports]))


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
    buses = lcm if isinstance(lcm, list | tuple) else [lcm] * len(names)
    builder = DiagramBuilder()
    cell = builder.AddSystem(AllStations(names))
    machines = []
    for name, station, driver, bus in zip(names, stations, drivers, buses, strict=True):
        machine = builder.AddNamedSystem(
            f"{name}.stewart_station", MakeHardwareStation(station, driver, lcm=bus, sender_status=True)
        )
        for port in STATION_INPUT_PORTS:
            builder.ExportInput(machine.GetInputPort(port), f"{name}.{port}")
        for port in STATION_OUTPUT_PORTS:
            builder.ExportOutput(machine.GetOutputPort(port), f"{name}.{port}")
        builder.Connect(machine.GetOutputPort("station_status"), cell.GetInputPort(f"{name}.station_status"))
        machines.append(machine)
    for machine in machines:
        builder.Connect(cell.get_output_port(), machine.GetInputPort("sender_station_status"))
    builder.ExportOutput(cell.get_output_port(), "station_status")
    diagram = builder.Build()
    diagram.set_name("cooperative_station")
    return diagram
