"""The watchdog: dropped, delayed, out-of-sequence and faulty status each stop the controller until re-enabled.

The hardware alignment diagram runs on ``memq://`` against a scripted
machine: each millisecond the test publishes a ``stewart_status`` (the
platform at rest at the start pose, the load cells reading its weight plus a
120 N push along x: an intention to move), then advances the diagram by one
millisecond and records the commands it publishes. The platform does not
follow (open loop), so a moving command can only come from the controller.
"""

import math

import numpy as np
import pytest
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.builder import build_alignment_diagram
from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.hardware.messages import LIMB_FAULT, status_message, stewart_command
from spft_drake.multibody.leg_statics import gravity_wrench, static_tip_forces
from spft_drake.stations.contract import STATION_STATUS_TRIPS
from spft_drake.stations.stewart_station import nominal_geometry, rigid_system_mass
from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_MOVING, CONTROLLER_STATUS_PROTECTIVE_STOP

DT = 1e-3
PUSH = np.array([120.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # [F; M] at o1 in P, N and N·m: above the 60 N threshold
T_ENABLE = 0.15  # the explicit enable at start-up (the link is established after settle_time, 0.1 s)
T_PUSH = 0.15
T_FAULT = 0.6  # by then the set-point moves
FAULT_LENGTH = 0.02  # how long the data is bad
T_EARLY_PRESS = T_FAULT + 0.005  # a re-enable while the data is still bad: ignored
T_REENABLE = T_FAULT + 0.2
T_END = T_REENABLE + 0.15
# A status published between two steps of the test reaches the watchdog two ticks later: the bus is
# pumped when the simulator next computes its next event (after the tick it is at), and the watchdog
# reads it at the tick after that.
LINK = 2 * DT


@pytest.fixture(scope="module")
def scenario(paper_calibration):
    path = paper_calibration
    # The scripted machine below reads the same lengths whatever it is commanded: the link and the
    # controller's freeze are under test here, so the fault monitor (which would rightly see encoders
    # that do not follow their commands, tests/test_fault_monitor.py) is off.
    return load_alignment_scenario(
        # A link that delivers every status late from the fault on ("delayed") is also a clock fault
        # (its stamps fall behind their arrival): this test is about the staleness check alone.
        overrides=f"hardware: true\ncalibration: {{run: false, file: {path}}}"
        "\ndriver: {lcm: {lcm_url: 'memq://'}, watchdog: {max_clock_skew: 1.0}}"
        "\nfault_monitor: {enabled: false}"
    )


class Machine:
    """A scripted machine on the bus: what it publishes each millisecond, and the commands it got."""

    def __init__(self, scenario, lcm):
        geometry = nominal_geometry(scenario.station)
        q = resolve_run(scenario).start_pose
        mass, barycenter = rigid_system_mass(scenario.station)
        weight = gravity_wrench(mass, barycenter, q, geometry.gravity)
        self.lengths = inverse_kinematics(geometry, q)
        self.rest = static_tip_forces(geometry, q, weight)
        self.pushed = static_tip_forces(geometry, q, weight + PUSH)
        self.lcm = lcm
        self.commands = []  # (utime s, sequence, lengths, enable)
        lcm.Subscribe(channel="SPFT_COMMAND", handler=self._on_command)

    def _on_command(self, raw):
        msg = stewart_command.decode(raw)
        self.commands.append((msg.utime * 1e-6, msg.sequence, np.array(msg.limb_length_commands), msg.enable))

    def publish(self, t, sequence, *, pushed, flags=(0,) * 6):
        forces = self.pushed if pushed else self.rest
        self.lcm.Publish("SPFT_STATUS", status_message(t, sequence, self.lengths, forces, flags).encode())


def run(scenario, fault: str):
    """Run the script with one kind of fault at T_FAULT; returns the logs."""
    lcm = DrakeLcm("memq://")
    machine = Machine(scenario, lcm)
    diagram = build_alignment_diagram(scenario, lcm=lcm, with_loggers=False)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    controller = diagram.GetSubsystemByName("alignment_controller")
    station = diagram.GetSubsystemByName("stewart_station")
    controller_context = controller.GetMyContextFromRoot(context)
    station_context = station.GetMyContextFromRoot(context)
    reenable = diagram.GetInputPort("reenable")
    reenable.FixValue(context, [0.0])
    simulator.Initialize()
    log = {"t": [], "stopped": [], "moving": [], "setpoint": [], "command": [], "trips": []}
    delayed = []  # messages held back by a slow link
    sequence = 0
    steps = round(T_END / DT)
    for k in range(steps):
        t = k * DT
        bad = T_FAULT <= t < T_FAULT + FAULT_LENGTH - 1e-9
        pushed = t >= T_PUSH
        flags = (0,) * 6
        publish = True
        if fault == "dropped" and bad:
            publish = False  # lost on the way; the machine keeps counting
        elif fault == "delayed" and t >= T_FAULT:
            delayed.append((t, sequence, pushed))  # each arrives FAULT_LENGTH late, in order
            publish = False
        elif fault == "sequence_gap" and math.isclose(t, T_FAULT):
            sequence += 5  # five statuses never sent
        elif fault == "limb_fault" and bad:
            flags = (0, 0, LIMB_FAULT, 0, 0, 0)
        if publish:
            machine.publish(t, sequence, pushed=pushed, flags=flags)
        while delayed and delayed[0][0] <= t - FAULT_LENGTH + 1e-9:
            t_sent, seq_sent, pushed_sent = delayed.pop(0)
            machine.publish(t_sent, seq_sent, pushed=pushed_sent)
        sequence += 1
        # (A gap is one status: the data is good again before an early press could come.)
        presses = (T_ENABLE, T_REENABLE) if fault == "sequence_gap" else (T_ENABLE, T_EARLY_PRESS, T_REENABLE)
        for t_press in presses:
            if math.isclose(t, t_press):
                reenable.FixValue(context, [1.0])
            elif math.isclose(t, t_press + 0.01):
                reenable.FixValue(context, [0.0])
        simulator.AdvanceTo(t + DT)
        status = controller.GetOutputPort("controller_status").Eval(controller_context)
        log["t"].append(t + DT)
        log["stopped"].append(status[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5)
        log["moving"].append(status[CONTROLLER_STATUS_MOVING] > 0.5)
        log["setpoint"].append(controller.GetOutputPort("pose_setpoint").Eval(controller_context).copy())
        log["command"].append(controller.GetOutputPort("limb_length_command").Eval(controller_context).copy())
        log["trips"].append(station.GetOutputPort("station_status").Eval(station_context)[STATION_STATUS_TRIPS])
    out = {k: np.array(v) for k, v in log.items()}
    out["sent"] = machine.commands
    return out


def published_between(log, t0, t1):
    """The commands the machine got with utime in [t0, t1)."""
    return [(t, lengths, enable) for t, _, lengths, enable in log["sent"] if t0 - 1e-9 <= t < t1 - 1e-9]


@pytest.mark.parametrize("fault", ["dropped", "delayed", "sequence_gap", "limb_fault"])
def test_fault_stops_within_the_watchdog_period_and_nothing_moves_until_reenabled(scenario, fault):
    log = run(scenario, fault)
    t, stopped = log["t"], log["stopped"]
    max_age = scenario.driver.watchdog.max_status_age
    # Start-up: stopped until the explicit enable, then moving under the push before the fault.
    assert stopped[0] and not stopped[(t > T_ENABLE + 0.002) & (t < T_FAULT)].any()
    before = (t > T_FAULT - 0.05) & (t <= T_FAULT)
    assert log["moving"][before].all()
    assert np.linalg.norm(log["setpoint"][before][-1] - log["setpoint"][0]) > 1e-4
    # The stop: a gap or a fault flag at the tick that reads it; silence max_status_age (3 ms) after
    # the last good status was read. Counted as one trip.
    t_stop = t[np.flatnonzero(stopped & (t > T_FAULT))[0]]
    if fault in ("dropped", "delayed"):
        last_good_read = T_FAULT - DT + LINK
        assert t_stop - last_good_read == pytest.approx(max_age, abs=1e-9), (fault, t_stop)
    else:
        assert t_stop - T_FAULT == pytest.approx(LINK, abs=1e-9), (fault, t_stop)
    assert log["trips"][-1] == 1
    # Nothing moves from the stop to the re-enable, though the push goes on and the data is good again
    # (an early re-enable, while the data was still bad, did not count).
    frozen = (t >= t_stop) & (t < T_REENABLE)
    assert stopped[frozen].all() and not log["moving"][frozen].any()
    setpoints = log["setpoint"][frozen]
    np.testing.assert_array_equal(setpoints, np.broadcast_to(setpoints[0], setpoints.shape))
    sent = published_between(log, t_stop, T_REENABLE)
    held = sent[0][1]
    for _, lengths, _ in sent:
        # (the station holds the command exactly, then passes the controller's frozen one, equal to
        # rounding: the ramp's sums drift by a few ulps, command_ramp.py)
        np.testing.assert_allclose(lengths, held, rtol=0, atol=1e-12)
    # What the machine holds is the last command it was sent while the data was good, and it is what
    # the controller says (to rounding: the ramp's sums drift by a few ulps, command_ramp.py).
    # (t_stop is when the stop is seen, one tick after the stop's tick, whose message was already
    # disabled: the tick before it sent the last enabled command.)
    before = published_between(log, T_ENABLE, t_stop)
    assert before[-2][2] and not before[-1][2]
    np.testing.assert_array_equal(held, before[-2][1])
    np.testing.assert_allclose(log["command"][frozen][-1], held, rtol=0, atol=1e-12)
    # While the data is bad the commands say enable: false, so the machine holds on its side too.
    during = [enable for tt, _, enable in sent if tt < T_FAULT + FAULT_LENGTH - max_age]
    if fault != "sequence_gap":
        assert not any(during[1:])
    # After the re-enable it moves again, smoothly: no jump from the held command.
    after = published_between(log, T_REENABLE, T_END)
    lengths = np.array([held] + [x for _, x, _ in after])
    assert np.abs(lengths[-1] - held).max() > 1e-5
    max_step = scenario.controller.admittance.max_speed * DT * 2
    assert np.abs(np.diff(lengths, axis=0)).max() <= max_step
    assert not stopped[t > T_REENABLE + 0.002].any()
