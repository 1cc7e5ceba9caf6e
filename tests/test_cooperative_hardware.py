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


HARDWARE = (
    "hardware: true\n"
    "drivers: [{status_channel: LEFT_STATUS, command_channel: LEFT_COMMAND},"
    " {status_channel: RIGHT_STATUS, command_channel: RIGHT_COMMAND}]\n"
    "target_pose_offset: [0.004, -0.003, 0.002, 0.0012, -0.0009, 0.006]\n"
)


@pytest.mark.sim
def test_the_cooperative_alignment_drives_the_machines_over_the_bus():
    """``hardware: true``: the same chains on the machines' stations, nothing of the plant read, and with the
    simulated cell as the machines on an in-process bus (``MakeCooperativeFakeHardware``, the hand on its
    side) the hand's push moves the component towards its target, both platforms together."""
    from pydrake.systems.framework import DiagramBuilder

    from spft_drake.cooperative.builder import build_cooperative_diagram
    from spft_drake.cooperative.fake_hardware import MakeCooperativeFakeHardware
    from spft_drake.cooperative.run import reference_error
    from spft_drake.cooperative.scenario import load_cooperative_run

    run = load_cooperative_run(overrides=HARDWARE)
    lcm = DrakeLcm("memq://")
    alignment = build_cooperative_diagram(run, lcm=lcm)
    assert [alignment.get_input_port(i).get_name() for i in range(alignment.num_input_ports())] == ["reenable"]
    names = {s.get_name() for s in alignment.GetSystems()}
    assert not any(n.endswith("_true") for n in names) and "simulated_operator" not in names
    builder = DiagramBuilder()
    builder.AddSystem(alignment)
    fake = builder.AddSystem(MakeCooperativeFakeHardware(run, lcm))
    builder.ExportInput(alignment.GetInputPort("reenable"), "reenable")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("reenable").FixValue(context, [0.0])
    pose = fake.GetOutputPort("component_pose_true")
    internal = fake.GetOutputPort("internal_wrench_true")
    fake_context = fake.GetMyContextFromRoot(context)
    safety = alignment.GetSubsystemByName("pair_safety")
    start = reference_error(run, pose.Eval(fake_context))[0]
    simulator.Initialize()
    squeeze = 0.0
    for t in np.arange(0.5, 2.01, 0.1):
        simulator.AdvanceTo(t)
        squeeze = max(squeeze, np.linalg.norm(internal.Eval(fake_context).reshape(2, 6)[:, :3], axis=1).max())
    # The hand started at 0.5 s; 1.5 s later the reference point has come most of the way.
    assert reference_error(run, pose.Eval(fake_context))[0] < 0.4 * start
    assert safety.GetOutputPort("faulted_platform").Eval(safety.GetMyContextFromRoot(context))[0] == 0.0
    # Every machine followed the one motion law: what they squeeze into the component stays small.
    assert squeeze < 15.0


def test_spft_cooperative_refuses_the_machines_naming_the_field(tmp_path, capsys):
    """The command simulates the cell (its summary reads the plant's truth): a run on machines is refused."""
    from spft_drake.cli import main

    out = tmp_path / "out"
    assert main(["cooperative", "--set", HARDWARE, "--no-replay", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "'hardware'" in err and "Traceback" not in err and not out.exists()
