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
    per_machine = {f"{n}.{p}": size for n in NAMES for p, size in STATION_OUTPUT_PORTS.items()}
    # And the cell's status, which every machine's command sender holds on.
    assert outputs == {**per_machine, "station_status": STATION_OUTPUT_PORTS["station_status"]}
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


def test_on_machines_the_diagram_reads_nothing_of_the_plant():
    """``hardware: true``: the same chains on the machines' stations; the only input is ``reenable``."""
    from spft_drake.cooperative.builder import build_cooperative_diagram
    from spft_drake.cooperative.scenario import load_cooperative_run

    alignment = build_cooperative_diagram(load_cooperative_run(overrides=HARDWARE), lcm=DrakeLcm("memq://"))
    assert [alignment.get_input_port(i).get_name() for i in range(alignment.num_input_ports())] == ["reenable"]
    names = {s.get_name() for s in alignment.GetSystems()}
    assert not any(n.endswith("_true") for n in names) and "simulated_operator" not in names
    # The motion law watches every machine: one station status for the cell.
    station = alignment.GetSubsystemByName("cooperative_station")
    assert station.HasSubsystemNamed("machine_link") and station.HasOutputPort("station_status")


def test_the_cell_status_is_ok_only_when_every_machine_is():
    from spft_drake.stations.contract import (
        SIMULATED_STATION_STATUS,
        STATION_STATUS_STALE,
        cell_station_status,
        station_ok,
    )

    ok = SIMULATED_STATION_STATUS.copy()
    stale = ok.copy()
    stale[[0, STATION_STATUS_STALE, 5]] = [0.0, 1.0, 3.0]
    assert station_ok(cell_station_status([ok, ok]))
    for pair in ([ok, stale], [stale, ok]):
        combined = cell_station_status(pair)
        assert not station_ok(combined) and combined[STATION_STATUS_STALE] == 1.0 and combined[5] == 3.0


def _limb_flag_on(run, name: str, start: float):
    """The run with the machine ``name`` flagging its limb 2 from ``start`` for 50 ms (the fake hardware plays it)."""
    from spft_drake.cooperative.scenario import resolve_cooperative_run
    from spft_drake.stations.faults import FaultSpec

    scenario = run.scenario
    platforms = []
    for placed in scenario.cell.platforms:
        if placed.name == name:
            fault = FaultSpec(kind="limb_flag", limb=2, start=start, duration=0.05)
            placed = dataclasses.replace(placed, station=dataclasses.replace(placed.station, faults=[fault]))
        platforms.append(placed)
    cell = dataclasses.replace(scenario.cell, platforms=platforms)
    from spft_drake.stations.cooperative_scenario import COOPERATIVE_SCENARIO

    return resolve_cooperative_run(dataclasses.replace(scenario, cell=cell), folders=[COOPERATIVE_SCENARIO.parent])


@pytest.mark.sim
def test_the_run_on_machines_enables_moves_both_and_stops_both(tmp_path):
    """``run_cooperative_on_hardware`` in process (the simulated cell playing the machines on ``memq://``): it
    enables once every machine has been OK, the hand's push moves the component towards its target with both
    platforms together, a flagged limb on the right machine stops both, said with its platform, and every
    status and command crosses the bus as the logs record."""
    import lcm

    from spft_drake.alignment.hardware_run import ENABLE_AFTER
    from spft_drake.cooperative.hardware_run import run_cooperative_on_hardware
    from spft_drake.cooperative.run import reference_error
    from spft_drake.cooperative.scenario import load_cooperative_run

    fault_at = 1.6
    run = _limb_flag_on(load_cooperative_run(overrides=HARDWARE), "right", fault_at)
    said = []
    summary = run_cooperative_on_hardware(run, output_dir=tmp_path, in_process=True, progress=said.append)
    text = "\n".join(said)
    enabled = [float(line.split()[2]) for line in said if line.endswith("enabled")]
    # The links settle (0.1 s), then every machine must be OK for ENABLE_AFTER before the one start-up enable.
    assert len(enabled) == 1 and 0.1 + ENABLE_AFTER <= enabled[0] < fault_at
    assert "PROTECTIVE STOP, every platform" in text and "the right platform's monitor" in text
    assert summary["reason"] == "fault" and summary["faults"][0]["platform"] == "right"
    assert summary["faults"][0]["cause"] == "station_limb_flag" and summary["protective_stops"] == 1
    start = reference_error(run, run.start_pose)[0]
    assert summary["final_position_error_m"] < 0.5 * start
    # The estimate the machines gave agrees with the cell's truth.
    assert abs(summary["final_position_error_estimated_m"] - summary["final_position_error_m"]) < 0.2e-3
    # The push the machines' load cells gave is on its noise floor, as in the simulated cell: the force average
    # works on the link's readings, and the dynamic compensation takes the link's lag into account.
    error = summary["push_error"]
    assert error["force_rms_N"] < 1.3 * error["noise_floor"]["force_rms_N"]
    # Both followed one motion law: once the loop has relieved the cell's as-built squeeze (it acts only once
    # enabled), what they squeeze into the component stays small; and at the stop both machines hold the
    # command of the same tick (the one holding while the other ran on squeezed it some 230 N).
    log = np.genfromtxt(tmp_path / "cooperative_log.csv", delimiter=",", names=True)
    t, internal = log["t"], log["internal_force_true"]
    assert internal[(t > enabled[0] + 0.3) & (t < fault_at)].max() < 5.0
    assert internal[t >= fault_at].max() < 50.0

    events = {}
    log = lcm.EventLog(str(tmp_path / "bus.lcm"), "r")
    for event in log:
        events.setdefault(event.channel, []).append(event.timestamp)
    assert set(events) == {"LEFT_STATUS", "LEFT_COMMAND", "RIGHT_STATUS", "RIGHT_COMMAND"}
    # A status every millisecond from each machine, each one in its own limb log.
    for name in NAMES:
        rows = (tmp_path / f"limb_log_{name}.csv").read_text().splitlines()
        assert len(rows) - 1 == len(events[f"{name.upper()}_STATUS"]) >= 0.95 * summary["t_end_s"] * 1000
    # After the stop neither machine is sent a moving command it would take: both hold.
    commands = {name: [] for name in NAMES}
    for event in lcm.EventLog(str(tmp_path / "bus.lcm"), "r"):
        if event.channel.endswith("_COMMAND"):
            msg = stewart_command.decode(event.data)
            commands[event.channel.split("_")[0].lower()].append(
                (msg.utime * 1e-6, msg.enable, np.array(msg.limb_length_commands))
            )
    for name, sent in commands.items():
        moving = [c for t, enable, c in sent if t > fault_at + 0.1 and enable]
        assert len(moving) < 2 or np.ptp(np.array(moving), axis=0).max() < 2e-6, name


def test_without_the_machines_statuses_nothing_is_enabled():
    """No machine on the bus: the links never settle, the run never enables, and says where the stations are.
    Paced faster than this computer runs the diagram, it says it cannot keep up."""
    from spft_drake.cooperative.hardware_run import run_cooperative_on_hardware
    from spft_drake.cooperative.scenario import load_cooperative_run

    run = load_cooperative_run(overrides=HARDWARE + "max_alignment_time: 0.5\n")
    said = []
    summary = run_cooperative_on_hardware(run, lcm=DrakeLcm("memq://"), realtime_rate=100.0, progress=said.append)
    assert not any(line.endswith("enabled") for line in said)
    assert any("cannot keep up with the machines" in line for line in said)
    assert summary["work_fraction"] > 0.9  # it never waited for the clock
    assert summary["reason"] == "timed out" and not summary["converged"] and summary["protective_stops"] == 0
    assert all(status["fresh"] == 0.0 for status in summary["stations"].values())
    assert summary["max_estimated_internal_force_N"] is None  # no estimate without readings


def test_spft_cooperative_hardware_options_and_drivers_are_checked(tmp_path, capsys):
    """Bad options or drivers: exit 2 naming them, nothing written."""
    from spft_drake.cli import main

    out = tmp_path / "out"
    assert main(["cooperative", "--in-process", "-o", str(out)]) == 2
    assert "--in-process" in capsys.readouterr().err
    one = tmp_path / "one_driver.yaml"
    one.write_text("hardware: true\ndrivers: [{status_channel: A_STATUS, command_channel: A_COMMAND}]\n")
    assert main(["cooperative", "--hardware", "--drivers", str(one), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "'drivers'" in err and "one driver per platform" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.sim
def test_spft_cooperative_hardware_in_process_writes_the_run(tmp_path, capsys):
    """The command: the simulated cell plays the machines; a run too short to align exits 1 and writes its
    files, the bus log and one limb log per platform among them."""
    import json

    from spft_drake.cli import main

    out = tmp_path / "out"
    assert main(["cooperative", "--hardware", "--in-process", "--set", "max_alignment_time: 0.4", "-o", str(out)]) == 1
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and "spft cooperative --hardware" in captured.out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["hardware"] and summary["in_process"] and summary["reason"] == "timed out"
    written = {p.name for p in out.iterdir()}
    assert written == {
        "summary.json",
        "cooperative_log.csv",
        "diagram.dot",
        "bus.lcm",
        *(f"limb_log_{n}.csv" for n in NAMES),
    }
