"""The hardware station: the same ports as the simulated one, the messages, bad messages rejected."""

import filecmp
import logging
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import PortDataType

from spft_drake import REPO_ROOT
from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.resolved_run import load_alignment_scenario
from spft_drake.alignment.scenario import DEFAULT_DRIVER_FILE
from spft_drake.errors import SpftInputError
from spft_drake.hardware.hardware_station import MakeHardwareStation, is_hardware_station
from spft_drake.hardware.lcmtypes.spft_lcm import stewart_status as lcm_status
from spft_drake.hardware.messages import (
    LIMB_FAULT,
    TolerantSerializer,
    command_message,
    status_message,
    stewart_command,
    stewart_status,
)
from spft_drake.stations import (
    SIMULATION_ONLY_INPUT_PORTS,
    SIMULATION_ONLY_OUTPUT_PORTS,
    STATION_INPUT_PORTS,
    STATION_OUTPUT_PORTS,
    MakeStewartStation,
    is_simulation_only,
    load_scenario,
)
from spft_drake.stations.contract import (
    LIMB_END_STOP,
    LIMB_SATURATED,
    SIMULATED_STATION_STATUS,
    STATION_STATUS_FRESH,
    STATION_STATUS_SEQUENCE_GAP,
    STATION_STATUS_SIZE,
    STATION_STATUS_STALE,
    STATION_STATUS_TRIPS,
    station_ok,
    station_port_names,
)

DT = 1e-3


@pytest.fixture(scope="module")
def station_scenario():
    return load_scenario()


def test_the_contracts_limb_flags_are_the_messages():
    assert (LIMB_SATURATED, LIMB_END_STOP, LIMB_FAULT) == (
        lcm_status.LIMB_SATURATED,
        lcm_status.LIMB_END_STOP,
        lcm_status.LIMB_FAULT,
    )


def test_simulated_and_hardware_stations_expose_identical_ports(station_scenario):
    sim = MakeStewartStation(station_scenario)
    hw = MakeHardwareStation(station_scenario, lcm=DrakeLcm("memq://"))
    assert hw.get_name() == sim.get_name() == "stewart_station"
    assert is_hardware_station(hw) and not is_hardware_station(sim)
    sim_in, sim_out = station_port_names(sim)
    hw_in, hw_out = station_port_names(hw)
    # The hardware station has the contract, exactly: names and sizes.
    assert hw_in == STATION_INPUT_PORTS
    assert hw_out == STATION_OUTPUT_PORTS
    # The simulated one has the same ports (same sizes) and only documented simulation-only ones besides.
    assert {k: sim_in[k] for k in hw_in} == hw_in and {k: sim_out[k] for k in hw_out} == hw_out
    assert set(sim_in) - set(hw_in) == set(SIMULATION_ONLY_INPUT_PORTS)
    assert set(sim_out) - set(hw_out) == set(SIMULATION_ONLY_OUTPUT_PORTS)
    assert not any(is_simulation_only(name) for name in list(hw_in) + list(hw_out))
    for station in (sim, hw):
        for name in list(hw_in):
            assert station.GetInputPort(name).get_data_type() == PortDataType.kVectorValued
        for name in list(hw_out):
            assert station.GetOutputPort(name).get_data_type() == PortDataType.kVectorValued
    # The simulated station's status is constant: fresh, never stopped.
    context = sim.CreateDefaultContext()
    status = sim.GetOutputPort("station_status").Eval(context)
    np.testing.assert_array_equal(status, SIMULATED_STATION_STATUS)
    assert status.size == STATION_STATUS_SIZE and station_ok(status)
    # Every subsystem of the hardware station is named.
    names = {s.get_name() for s in hw.GetSystems()}
    assert names == {"machine_link", "machine_link_ports"}


def test_the_alignment_diagram_is_wired_the_same_on_both_stations(tmp_path):
    sim = build_alignment_diagram(load_alignment_scenario(), with_loggers=False)
    hw = build_alignment_diagram(
        load_alignment_scenario(driver_file=DEFAULT_DRIVER_FILE), with_loggers=False, lcm=DrakeLcm("memq://")
    )
    sim_systems = {s.get_name() for s in sim.GetSystems()}
    hw_systems = {s.get_name() for s in hw.GetSystems()}
    # Downstream of the station nothing changes; only the operator (a person on hardware) is absent,
    # and the fault monitor's sample window: on hardware it checks every sample as it comes (every
    # command period), on the simulated station five at a time behind a zero-order hold.
    window = {"fault_monitor_history", "fault_monitor_shift", "fault_monitor_kept", "fault_monitor_window"}
    assert sim_systems - hw_systems == {"simulated_operator"} | window
    assert hw_systems == sim_systems - {"simulated_operator"} - window
    assert {"fault_monitor", "fault_monitor_sample"} <= hw_systems
    assert hw.HasInputPort("reenable") and sim.HasInputPort("reenable")
    assert not hw.HasInputPort("external_wrench")


def test_builders_refuse_simulation_only_ports_on_hardware():
    scenario = load_alignment_scenario(overrides="hardware: true")
    with pytest.raises(ValueError, match="platform_pose_true.*only the simulated station has"):
        build_alignment_diagram(scenario, with_operator=True, lcm=DrakeLcm("memq://"))
    # With the default loggers the truth signals are left out, not an error.
    diagram = build_alignment_diagram(scenario, lcm=DrakeLcm("memq://"))
    names = {s.get_name() for s in diagram.GetSystems()}
    assert "log_pose_estimated" in names and "log_pose_true" not in names and "log_wrench_true" not in names


@pytest.mark.parametrize(
    "overrides, field",
    [
        ("driver: {watchdog: {max_status_age: 0.0}}", "driver.watchdog.max_status_age"),
        # Below one status period (1 ms): a rule between two fields.
        ("driver: {watchdog: {max_status_age: 0.0005}}", "driver.watchdog"),
        ("driver: {watchdog: {stop_on_limb_flags: [smoke]}}", "driver.watchdog.stop_on_limb_flags"),
        ("driver: {watchdog: {max_sequence_skip: -1}}", "driver.watchdog.max_sequence_skip"),
        ("driver: {status_channel: ''}", "driver.status_channel"),
        ("driver: {command_channel: SPFT_STATUS}", "driver.command_channel"),
        ("driver: {fake_hardware: {command_timeout: .nan}}", "driver.fake_hardware.command_timeout"),
    ],
)
def test_bad_driver_settings_name_the_field(overrides, field):
    with pytest.raises(SpftInputError) as e:
        load_alignment_scenario(overrides=overrides)
    assert e.value.field == field


def test_driver_file_sets_hardware_and_the_bus():
    scenario = load_alignment_scenario(driver_file=DEFAULT_DRIVER_FILE)
    assert scenario.hardware
    assert scenario.driver.lcm.lcm_url.startswith("udpm://")
    assert scenario.driver.watchdog.max_status_age == pytest.approx(3 * DT)
    # The alignment scenario itself is untouched by the driver file.
    plain = load_alignment_scenario()
    assert not plain.hardware and plain.controller == scenario.controller and plain.estimator == scenario.estimator
    with pytest.raises(SpftInputError, match="cannot read"):
        load_alignment_scenario(driver_file="/nonexistent/driver.yaml")


def test_messages_round_trip():
    status = status_message(1.25, 7, np.arange(6) * 0.1 + 1.0, -np.arange(6), [0, 0, LIMB_FAULT, 0, 0, 0])
    back = stewart_status.decode(status.encode())
    assert back.utime == 1_250_000 and back.sequence == 7 and back.limb_flags[2] == LIMB_FAULT
    np.testing.assert_array_equal(back.limb_lengths, np.arange(6) * 0.1 + 1.0)
    command = command_message(0.5, 3, np.full(6, 1.1), enable=False)
    back = stewart_command.decode(command.encode())
    assert back.sequence == 3 and not back.enable and list(back.limb_length_commands) == [1.1] * 6
    # Drake copies messages with deepcopy; ours is a true copy.
    import copy

    twin = copy.deepcopy(status)
    twin.limb_lengths[0] = 99.0
    assert status.limb_lengths[0] == 1.0 and twin.sequence == status.sequence


@pytest.mark.skipif(shutil.which("lcm-gen", path=str(Path(sys.executable).parent)) is None, reason="needs lcm-gen")
def test_generated_python_matches_the_lcm_files(tmp_path):
    lcm_gen = shutil.which("lcm-gen", path=str(Path(sys.executable).parent))
    sources = sorted((REPO_ROOT / "lcmtypes").glob("*.lcm"))
    assert [p.name for p in sources] == ["stewart_command.lcm", "stewart_status.lcm"]
    subprocess.run([lcm_gen, "--python", "--ppath", str(tmp_path), *map(str, sources)], check=True)
    committed = REPO_ROOT / "spft_drake" / "hardware" / "lcmtypes" / "spft_lcm"
    names = sorted(p.name for p in (tmp_path / "spft_lcm").glob("*.py"))
    assert names == sorted(p.name for p in committed.glob("*.py"))
    _, mismatch, errors = filecmp.cmpfiles(tmp_path / "spft_lcm", committed, names, shallow=False)
    assert not mismatch and not errors, f"regenerate with `make lcmtypes`: {mismatch or errors}"


def test_garbled_and_wrong_type_messages_are_rejected_with_a_log_line(station_scenario, caplog):
    lcm = DrakeLcm("memq://")
    station = MakeHardwareStation(station_scenario, lcm=lcm)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("limb_length_command").FixValue(context, np.full(6, 1.0))
    lengths = station.GetOutputPort("limb_lengths_measured")
    status = station.GetOutputPort("station_status")
    good = np.linspace(0.9, 1.1, 6)
    simulator.Initialize()
    assert np.all(np.isnan(lengths.Eval(context)))  # nothing received yet
    assert status.Eval(context)[STATION_STATUS_STALE] == 1.0
    seq = 0
    settle = round(load_alignment_scenario().driver.watchdog.settle_time / DT)
    for k in range(settle + 5):
        lcm.Publish("SPFT_STATUS", status_message(k * DT, seq, good, np.zeros(6)).encode())
        seq += 1
        simulator.AdvanceTo((k + 1) * DT)
        if k == settle - 5:  # not yet established: no reading, not fresh
            assert np.all(np.isnan(lengths.Eval(context))) and status.Eval(context)[STATION_STATUS_FRESH] == 0
    assert status.Eval(context)[STATION_STATUS_FRESH] == 1.0
    np.testing.assert_array_equal(lengths.Eval(context), good)
    caplog.set_level(logging.WARNING, logger="spft_drake.hardware")
    valid = status_message(0.0, seq, good, np.zeros(6)).encode()
    bad = [
        b"\x00\x01garbage",  # not an LCM message at all
        valid[: len(valid) // 2],  # truncated: right fingerprint, too short
        command_message(0.0, seq, good).encode(),  # another type on the channel
    ]
    for k, payload in enumerate(bad, start=settle + 5):
        lcm.Publish("SPFT_STATUS", payload)
        simulator.AdvanceTo((k + 1) * DT)  # no exception
    rejected = [r for r in caplog.records if "rejected a message that is not a valid stewart_status" in r.getMessage()]
    assert len(rejected) == 3, caplog.text
    assert all(r.levelno == logging.WARNING and "SPFT_STATUS" in r.getMessage() for r in rejected)
    # The last good reading stays; bad messages are silence to the watchdog: stale after 3 ms.
    np.testing.assert_array_equal(lengths.Eval(context), good)
    assert status.Eval(context)[STATION_STATUS_STALE] == 1.0
    # Good data again: fresh again (the machine's next sequence number follows on).
    for k in range(settle + 8, settle + 10):
        lcm.Publish("SPFT_STATUS", status_message(k * DT, seq, good + 1e-3, np.zeros(6)).encode())
        seq += 1
        simulator.AdvanceTo((k + 1) * DT)
    assert status.Eval(context)[STATION_STATUS_FRESH] == 1.0
    np.testing.assert_array_equal(lengths.Eval(context), good + 1e-3)


def test_statuses_that_come_together_are_no_gap_and_a_lost_one_among_them_is(station_scenario):
    """A diagram that was busy reads the statuses that came meanwhile at one tick: checked along their
    sequence, not only the newest against the last one read."""
    lcm = DrakeLcm("memq://")
    config = load_alignment_scenario().driver.watchdog
    station = MakeHardwareStation(station_scenario, lcm=lcm)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    station.GetInputPort("limb_length_command").FixValue(context, np.full(6, 1.0))
    status = station.GetOutputPort("station_status")
    simulator.Initialize()
    seq, k = 0, 0

    def statuses(count, lose=()):
        nonlocal seq
        for j in range(count):
            if j not in lose:
                lcm.Publish("SPFT_STATUS", status_message(k * DT, seq, np.full(6, 1.0), np.zeros(6)).encode())
            seq += 1

    settle = round(config.settle_time / DT) + 5
    for k in range(settle):
        statuses(1)
        simulator.AdvanceTo((k + 1) * DT)
    assert status.Eval(context)[STATION_STATUS_FRESH] == 1.0
    # Four ticks' statuses at once, more than max_sequence_skip + 1 of them (the newest alone would be a gap).
    burst = config.max_sequence_skip + 3
    for k in range(settle, settle + 3):
        statuses(burst)
        simulator.AdvanceTo((k + 1) * DT)
        assert status.Eval(context)[STATION_STATUS_FRESH] == 1.0, k
    assert status.Eval(context)[STATION_STATUS_TRIPS] == 0.0
    # More than max_sequence_skip lost in the middle of a burst: a gap, one trip.
    k = settle + 3
    statuses(burst + 1, lose=range(1, config.max_sequence_skip + 2))
    simulator.AdvanceTo((k + 1) * DT)
    simulator.AdvanceTo((k + 2) * DT)  # read the tick after it was pumped
    after = status.Eval(context)
    assert after[STATION_STATUS_SEQUENCE_GAP] == 1.0 and after[STATION_STATUS_TRIPS] == 1.0


def test_a_paced_link_dates_each_status_by_when_it_came(station_scenario):
    """``MachineLink.follow``: with a clock, a status's age is counted from when it came (the host's clock as
    the simulation's), not from the tick that read it; without, from the tick."""

    class Clock:  # every status came 4 ms after the simulated time of the tick that reads it
        def __init__(self, context):
            self.context = context

        def simulated_time(self, wall):
            return self.context.get_time() + 0.004

    stale = {}
    for followed in (False, True):
        lcm = DrakeLcm("memq://")
        station = MakeHardwareStation(station_scenario, lcm=lcm)
        simulator = Simulator(station)
        context = simulator.get_mutable_context()
        station.GetInputPort("limb_length_command").FixValue(context, np.full(6, 1.0))
        if followed:
            station.GetSubsystemByName("machine_link").follow(Clock(context))
        simulator.Initialize()
        settle = round(load_alignment_scenario().driver.watchdog.settle_time / DT) + 5
        for k in range(settle):
            lcm.Publish("SPFT_STATUS", status_message(k * DT, k, np.full(6, 1.0), np.zeros(6)).encode())
            simulator.AdvanceTo((k + 1) * DT)
        assert station.GetOutputPort("station_status").Eval(context)[STATION_STATUS_FRESH] == 1.0
        simulator.AdvanceTo((settle + 4) * DT)  # four ticks with no new status
        stale[followed] = station.GetOutputPort("station_status").Eval(context)[STATION_STATUS_STALE]
    assert stale == {False: 1.0, True: 0.0}


def test_serializer_refuses_to_publish_another_type():
    serializer = TolerantSerializer(stewart_command, "SPFT_COMMAND")
    from pydrake.common.value import AbstractValue

    with pytest.raises(TypeError, match="expected a stewart_command"):
        serializer.Serialize(AbstractValue.Make(stewart_status()))


def test_a_source_that_does_not_stop_is_held_after_a_link_failure(station_scenario):
    """The station's own latch: a command that keeps moving through a failure is never followed again."""
    from pydrake.systems.framework import DiagramBuilder

    from spft_drake.systems.command_ramp import command_ramp

    lcm = DrakeLcm("memq://")
    sent = []
    lcm.Subscribe(channel="SPFT_COMMAND", handler=lambda raw: sent.append(stewart_command.decode(raw)))
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeHardwareStation(station_scenario, lcm=lcm))
    # A source that moves 10 mm/s whatever happens (as the calibration run does): a 1 kHz ramp.
    source = builder.AddSystem(command_ramp(np.full(6, 1.0), DT))
    builder.Connect(source.get_output_port(), station.GetInputPort("limb_length_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    source.get_input_port().FixValue(source.GetMyMutableContextFromRoot(context), np.full(6, 1e-5))
    link = station.GetSubsystemByName("machine_link")
    simulator.Initialize()
    for k in range(160):
        if not 120 <= k < 130:  # ten statuses lost, after the link was established (0.1 s)
            lcm.Publish("SPFT_STATUS", status_message(k * DT, k, np.full(6, 1.0), np.zeros(6)).encode())
        simulator.AdvanceTo((k + 1) * DT)
        lcm.HandleSubscriptions(0)
    first_off = min(m.sequence for m in sent if not m.enable and m.sequence > 110)
    last_on = next(m for m in sent if m.sequence == first_off - 1)
    assert last_on.enable
    after = [m for m in sent if m.sequence > first_off]
    # Everything after the failure is the last enabled command, enabled again once the link is back;
    # the source is 3e-4 m further by the end, and the machine never follows it.
    assert all(m.limb_length_commands == last_on.limb_length_commands for m in after)
    assert any(m.enable for m in after) and link.is_holding(link.GetMyContextFromRoot(context))
    assert (
        source.get_output_port().Eval(source.GetMyContextFromRoot(context))[0] - last_on.limb_length_commands[0] > 2e-4
    )


def test_the_receiver_keeps_every_status_between_two_pumps_on_a_real_bus():
    """``hardware.bus.Receiver``: DrakeLcm keeps one message per subscription between pumps on udpm://; the
    receiver keeps them all, in order (and on memq:// DrakeLcm itself does)."""
    import time

    from spft_drake.hardware.bus import Receiver

    for url in ("udpm://239.255.76.67:7669?ttl=0", "memq://"):
        bus = DrakeLcm(url)
        got, drake = [], []
        receiver = Receiver(bus)
        receiver.subscribe("SPFT_TEST", lambda data, got=got: got.append(lcm_status.decode(data).sequence))
        bus.Subscribe(
            channel="SPFT_TEST", handler=lambda data, drake=drake: drake.append(lcm_status.decode(data).sequence)
        )
        receiver.pump()
        for k in range(10):
            bus.Publish(channel="SPFT_TEST", buffer=status_message(k * DT, k, np.ones(6), np.zeros(6)).encode())
        deadline = time.monotonic() + 2.0
        while len(got) < 10 and time.monotonic() < deadline:
            time.sleep(0.01)
            receiver.pump()
        assert got == list(range(10)), url
        # What Drake's own subscription kept meanwhile: all on memq, one or so of the ten on udpm (the point
        # of the receiver).
        assert len(drake) == 10 if url == "memq://" else len(drake) < 10, (url, drake)
