"""The fake hardware alone: it follows fresh enabled commands, holds when they go stale, reports its sensors."""

import math

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.fake_hardware import MakeFakeHardware, run_fake_hardware
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.core.gravity import save_calibration
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.hardware.messages import LIMB_FAULT, command_message, stewart_status
from spft_drake.stations.stewart_station import nominal_geometry

DT = 1e-3


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    # No calibration run: the station starts at the start pose. The file (the nominal model) is not used here.
    path = tmp_path_factory.mktemp("cal") / "nominal.yaml"
    save_calibration(path, resolve_run(load_alignment_scenario()).nominal_gravity_model)
    return load_alignment_scenario(overrides=f"calibration: {{run: false, file: {path}}}")


class Bus:
    """The diagram's side of the bus, scripted: publish commands, collect statuses."""

    def __init__(self, lcm):
        self.lcm = lcm
        self.statuses = []
        lcm.Subscribe(channel="SPFT_STATUS", handler=lambda raw: self.statuses.append(stewart_status.decode(raw)))

    def command(self, t, sequence, lengths, enable=True):
        self.lcm.Publish("SPFT_COMMAND", command_message(t, sequence, lengths, enable=enable).encode())


def test_follows_fresh_enabled_commands_and_holds_when_they_go_stale(scenario):
    lcm = DrakeLcm("memq://")
    bus = Bus(lcm)
    fake = MakeFakeHardware(scenario, lcm=lcm, with_operator=False)
    simulator = Simulator(fake)
    context = simulator.get_mutable_context()
    applied = fake.GetOutputPort("limb_length_command")
    true_lengths = fake.GetOutputPort("limb_lengths_true")
    machine = fake.GetSubsystemByName("fake_machine")
    machine_context = machine.GetMyContextFromRoot(context)
    simulator.Initialize()
    home = inverse_kinematics(nominal_geometry(scenario.station), resolve_run(scenario).start_pose)
    np.testing.assert_allclose(applied.Eval(context), home)
    target = home + np.array([5e-4, 0, 0, 0, 0, 0])

    log = []  # (t, holding, applied command)

    def step(k, command=None, enable=True):
        if command is not None:
            bus.command(k * DT, k, command, enable)
        simulator.AdvanceTo((k + 1) * DT)
        lcm.HandleSubscriptions(0)
        log.append((k + 1, machine.is_holding(machine_context), applied.Eval(context).copy()))

    for k in range(0, 10):  # no command yet: holds
        step(k)
    assert all(h for _, h, _ in log)
    for k in range(10, 300):  # fresh enabled commands: follows (leg 1 out by 0.5 mm)
        step(k, target)
    assert not log[-1][1]
    np.testing.assert_array_equal(log[-1][2], target)
    assert abs(true_lengths.Eval(context)[0] - target[0]) < 5e-5  # the leg got there (PD sag aside)
    for k in range(300, 320):  # silence: holds 3 ms later, at the last command
        step(k)
    # The last command (sent at 299 ms) is read at the 301 ms tick (a message published between two
    # steps is pumped after the next tick); 3 ms without a new one: holding from the 304 ms tick on.
    first_hold = min(k for k, h, _ in log if k > 300 and h)
    assert first_hold == 301 + round(scenario.driver.fake_hardware.command_timeout / DT)
    for k in range(320, 340):  # commands again, but enable: false: still holds, does not follow
        step(k, home, enable=False)
    assert all(h for k, h, _ in log if k > 303)
    np.testing.assert_array_equal(log[-1][2], target)
    for k in range(340, 360):  # a command no limb can reach: refused, holds
        step(k, np.full(6, 10.0))
    assert log[-1][1]
    np.testing.assert_array_equal(log[-1][2], target)
    for k in range(360, 370):  # fresh enabled again: follows at once
        step(k, home)
    assert not log[-1][1]
    np.testing.assert_array_equal(log[-1][2], home)

    # Its statuses: one per period, in sequence, the station's sensors, its holding flag.
    seqs = [s.sequence for s in bus.statuses]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))
    assert len(seqs) >= 369
    by_seq = {s.sequence: s for s in bus.statuses}
    assert by_seq[5].protective_stop and not by_seq[200].protective_stop and by_seq[310].protective_stop
    # The status of 200 ms reports command 198 applied (the scripted link takes two periods).
    assert by_seq[200].command_sequence == 198 and by_seq[5].command_sequence == -1
    assert all(s.limb_flags == (0,) * 6 for s in bus.statuses)
    last = by_seq[max(seqs)]
    assert last.utime == round(max(seqs) * DT * 1e6)
    station = fake.GetSubsystemByName("stewart_station")
    station_context = station.GetMyContextFromRoot(context)
    np.testing.assert_array_equal(
        last.limb_lengths, station.GetOutputPort("limb_lengths_measured").Eval(station_context)
    )
    np.testing.assert_array_equal(last.limb_forces, station.GetOutputPort("limb_forces_measured").Eval(station_context))


def test_limb_faults_input_flags_the_status(scenario):
    lcm = DrakeLcm("memq://")
    bus = Bus(lcm)
    fake = MakeFakeHardware(scenario, lcm=lcm, with_operator=False)
    simulator = Simulator(fake)
    context = simulator.get_mutable_context()
    fake.GetInputPort("limb_faults").FixValue(context, [0, 0, 0, 1.0, 0, 0])
    simulator.AdvanceTo(3 * DT)
    lcm.HandleSubscriptions(0)
    assert bus.statuses and all(s.limb_flags[3] & LIMB_FAULT and s.limb_flags[0] == 0 for s in bus.statuses)


def test_run_fake_hardware_on_the_wall_clock_is_paced(scenario):
    lcm = DrakeLcm("memq://")
    bus = Bus(lcm)
    lines = []
    run = run_fake_hardware(scenario, duration=0.3, wait=0, lcm=lcm, progress=lines.append)
    assert run.simulated_time == pytest.approx(0.3)
    assert 0.25 <= run.wall_time < 3.0  # at real time (not as fast as it goes)
    lcm.HandleSubscriptions(0)
    assert len(bus.statuses) >= 290
    assert any("holds position" in line for line in lines)
    assert math.isfinite(run.final_pose.sum())
