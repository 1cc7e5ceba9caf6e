"""The cooperative cell on machines (issue 36): one driver per platform, the same prefixed ports.

Checked over an in-process bus: each platform's commands go out on its own
channel, and two platforms on one channel are refused.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from spft_drake.errors import SpftInputError
from spft_drake.hardware.config import StewartDriverConfig
from spft_drake.hardware.cooperative_station import MakeCooperativeHardwareStation
from spft_drake.hardware.lcmtypes.spft_lcm import stewart_command
from spft_drake.stations.contract import STATION_INPUT_PORTS, STATION_OUTPUT_PORTS
from spft_drake.stations.cooperative_scenario import load_cooperative_scenario

CELL = load_cooperative_scenario()
NAMES = list(CELL.names)
STATIONS = [p.station for p in CELL.scenario.platforms]


def _drivers():
    return [
        dataclasses.replace(
            StewartDriverConfig(), status_channel=f"{n.upper()}_STATUS", command_channel=f"{n.upper()}_COMMAND"
        )
        for n in NAMES
    ]


def test_each_machine_has_the_contract_under_its_name_and_its_own_channels():
    lcm = DrakeLcm("memq://")
    station = MakeCooperativeHardwareStation(STATIONS, NAMES, _drivers(), lcm=lcm)
    inputs = {station.get_input_port(i).get_name() for i in range(station.num_input_ports())}
    outputs = {
        station.get_output_port(i).get_name(): station.get_output_port(i).size()
        for i in range(station.num_output_ports())
    }
    assert inputs == {f"{n}.{p}" for n in NAMES for p in STATION_INPUT_PORTS}
    assert outputs == {f"{n}.{p}": size for n in NAMES for p, size in STATION_OUTPUT_PORTS.items()}
    received = {}
    for name in NAMES:
        lcm.Subscribe(
            f"{name.upper()}_COMMAND", lambda data, name=name: received.setdefault(name, stewart_command.decode(data))
        )
    context = station.CreateDefaultContext()
    commands = {name: np.full(6, 0.8 + 0.01 * k) for k, name in enumerate(NAMES)}
    for name, command in commands.items():
        station.GetInputPort(f"{name}.limb_length_command").FixValue(context, command)
    Simulator(station, context).AdvanceTo(0.0025)
    lcm.HandleSubscriptions(0)
    assert set(received) == set(NAMES)
    # Each machine is sent its own platform's command (held back until its link is up: enable false then).
    for name in NAMES:
        assert not received[name].enable


def test_two_machines_on_one_channel_are_refused():
    drivers = _drivers()
    drivers[1] = dataclasses.replace(drivers[1], status_channel=drivers[0].status_channel)
    with pytest.raises(SpftInputError) as raised:
        MakeCooperativeHardwareStation(STATIONS, NAMES, drivers, lcm=DrakeLcm("memq://"))
    assert raised.value.field == "drivers[1].status_channel"
    with pytest.raises(SpftInputError) as raised:
        MakeCooperativeHardwareStation(STATIONS, NAMES, drivers[:1], lcm=DrakeLcm("memq://"))
    assert raised.value.field == "drivers"
