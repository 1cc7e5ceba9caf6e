"""InteractiveOperator: what the browser's sliders, keys, buttons and gamepad become, without a browser.

The browser's messages are injected into Meshcat as its websocket would
deliver them (msgpack), on the simulation's thread between steps.
"""

import math

import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.stations import is_simulation_only
from spft_drake.systems.interactive_operator import (
    CALIBRATE_BUTTON,
    PIVOT_BUTTON,
    PUSH_KEYS,
    PUSH_SLIDERS,
    REENABLE_BUTTON,
    RELEASE_BUTTON,
    STOP_BUTTON,
    InteractiveConfig,
    InteractiveOperator,
    controls_help,
)

HANDLE = np.array([0.4, -0.1, 0.35])
POSE = np.array([0.01, -0.02, 0.7, 0.3, -0.2, 0.5])  # turned well away from B, so the frames differ


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat()


class Rig:
    def __init__(self, meshcat, config=None, pose=POSE, pivots=None):
        self.meshcat = meshcat
        builder = DiagramBuilder()
        self.system = builder.AddSystem(InteractiveOperator(meshcat, config, handle_point=HANDLE, pivots=pivots))
        source = builder.AddSystem(ConstantVectorSource(np.asarray(pose, dtype=float)))
        builder.Connect(source.get_output_port(), self.system.GetInputPort("platform_pose_true"))
        self.simulator = Simulator(builder.Build())
        self.context = self.system.GetMyContextFromRoot(self.simulator.get_mutable_context())
        self.simulator.Initialize()

    def send(self, message: dict):
        self.meshcat._InjectWebsocketMessage(message=msgpack.packb(message))

    def press(self, label: str):
        self.send({"type": "button", "name": label})

    def slide(self, name: str, value: float):
        self.send({"type": "slider", "name": name, "value": value})

    def until(self, t: float):
        self.simulator.AdvanceTo(t)
        return self

    def out(self, name: str) -> np.ndarray:
        return self.system.GetOutputPort(name).Eval(self.context).copy()


def test_ports_controls_and_help(meshcat):
    rig = Rig(meshcat)
    system = rig.system
    assert system.get_name() == "interactive_operator"
    assert [system.get_input_port(i).get_name() for i in range(system.num_input_ports())] == ["platform_pose_true"]
    sizes = {system.get_output_port(i).get_name(): system.get_output_port(i).size() for i in range(5)}
    assert sizes == {
        "external_wrench": 9,
        "handle_wrench": 6,
        "stop_request": 1,
        "reenable": 1,
        "calibrate_requests": 1,
    }
    assert is_simulation_only("platform_pose_true")
    assert set(PUSH_SLIDERS) <= set(meshcat.GetSliderNames())
    labels = {label for label, *_ in PUSH_KEYS} | {label for label, _ in (STOP_BUTTON, REENABLE_BUTTON)}
    assert labels <= set(meshcat.GetButtonNames())
    # Idle: no push, the handle point in place, nothing asked for.
    np.testing.assert_array_equal(rig.out("external_wrench"), [0, 0, 0, 0, 0, 0, *HANDLE])
    assert rig.out("stop_request")[0] == rig.out("reenable")[0] == rig.out("calibrate_requests")[0] == 0.0
    text = controls_help(InteractiveConfig())
    assert "protective stop" in text and "100 N" in text and "gamepad" in text
    # Every key with what it does, as its button says.
    for label, code, _, _ in PUSH_KEYS:
        assert f"{code.removeprefix('Key')} {label.split(' [')[0]}" in text, label
    assert "D push +x, A push -x, W push +y" in text
    assert (
        "; Space protective stop, R re-enable, C calibrate now, X release the sliders, P next pivot (taken at rest);"
        in text
    )


def test_sliders_push_in_the_platform_frame_at_the_handle(meshcat):
    rig = Rig(meshcat)
    push = np.array([120.0, -40.0, 15.0, 6.0, -3.0, 9.0])
    for name, value in zip(PUSH_SLIDERS, push, strict=True):
        rig.slide(name, value)
    rig.until(0.02)
    np.testing.assert_array_equal(rig.out("handle_wrench"), push)
    wrench = rig.out("external_wrench")
    R = rotation_matrix(POSE[3:])
    np.testing.assert_allclose(wrench[:3], R @ push[:3], atol=1e-12)
    np.testing.assert_allclose(wrench[3:6], R @ push[3:], atol=1e-12)
    np.testing.assert_array_equal(wrench[6:], HANDLE)
    # Its magnitude is the person's: a rotation keeps it.
    assert np.linalg.norm(wrench[:3]) == pytest.approx(np.linalg.norm(push[:3]), rel=1e-12)
    # The release button sets every slider back to zero, and the push with them.
    rig.press(RELEASE_BUTTON[0])
    rig.until(0.04)
    assert [meshcat.GetSliderValue(name) for name in PUSH_SLIDERS] == [0.0] * 6
    rig.until(0.06)
    np.testing.assert_array_equal(rig.out("handle_wrench"), np.zeros(6))


#: The documented keys (docs/alignment.md, ``controls_help``), written out here, not read from the key table:
#: key -> (component of [Fx, Fy, Fz, Mx, My, Mz] at the handle, in P; sign).
DOCUMENTED_KEYS = {
    "D": (0, 1.0),
    "A": (0, -1.0),
    "W": (1, 1.0),
    "S": (1, -1.0),
    "E": (2, 1.0),
    "Q": (2, -1.0),
    "L": (3, 1.0),
    "J": (3, -1.0),
    "I": (4, 1.0),
    "K": (4, -1.0),
    "O": (5, 1.0),
    "U": (5, -1.0),
}


@pytest.mark.parametrize("key", sorted(DOCUMENTED_KEYS))
def test_each_key_pushes_its_axis_for_the_hold_time(meshcat, key):
    config = InteractiveConfig(key_force=90.0, key_torque=35.0, key_hold=0.3)
    rig = Rig(meshcat, config)
    axis, sign = DOCUMENTED_KEYS[key]
    (label,) = [label for label, code, _, _ in PUSH_KEYS if code == f"Key{key}"]
    # The button says what the key does: "push +x [D]", "twist -z [U]".
    words = ("push " if axis < 3 else "twist ") + ("+" if sign > 0 else "-") + "xyz"[axis % 3] + f" [{key}]"
    assert label == words
    rig.until(0.1)
    rig.press(label)
    expected = np.zeros(6)
    expected[axis] = sign * (90.0 if axis < 3 else 35.0)
    # Read by the update at 0.1 (still to come when AdvanceTo(0.1) returns) and held for key_hold from there.
    np.testing.assert_array_equal(rig.until(0.105).out("handle_wrench"), expected)
    np.testing.assert_array_equal(rig.until(0.395).out("handle_wrench"), expected)
    np.testing.assert_array_equal(rig.until(0.405).out("handle_wrench"), np.zeros(6))


def test_a_held_key_keeps_pushing_and_opposite_keys_cancel(meshcat):
    rig = Rig(meshcat, InteractiveConfig(key_hold=0.1))
    plus, minus = PUSH_KEYS[0][0], PUSH_KEYS[1][0]
    for k in range(10):  # the browser's key repeat: a keydown every 30 ms
        rig.press(plus)
        rig.until(0.03 * (k + 1))
        assert rig.out("handle_wrench")[0] == 100.0
    rig.press(minus)
    rig.until(0.32)
    np.testing.assert_array_equal(rig.out("handle_wrench"), np.zeros(6))


def test_stop_latches_until_reenable_which_pulses(meshcat):
    config = InteractiveConfig(reenable_pulse=0.05)
    rig = Rig(meshcat, config)
    rig.press(STOP_BUTTON[0])
    rig.until(0.1)
    assert rig.out("stop_request")[0] == 1.0
    rig.press(STOP_BUTTON[0])  # pressed again: still stopped
    rig.until(0.5)
    assert rig.out("stop_request")[0] == 1.0 and rig.out("reenable")[0] == 0.0
    rig.press(REENABLE_BUTTON[0])
    rig.until(0.52)
    assert rig.out("stop_request")[0] == 0.0 and rig.out("reenable")[0] == 1.0
    rig.until(0.58)
    assert rig.out("reenable")[0] == 0.0  # a pulse: the next re-enable rises again
    rig.press(CALIBRATE_BUTTON[0])
    rig.until(0.6)
    rig.press(CALIBRATE_BUTTON[0])
    rig.until(0.62)
    assert rig.out("calibrate_requests")[0] == 2.0


def test_next_pivot_goes_round_the_named_pivots(meshcat):
    pivots = {"handle": HANDLE, "component": np.array([0.12, 0.08, 0.45]), "o1": np.zeros(3)}
    rig = Rig(meshcat, pivots=pivots)
    rig.until(0.02)
    np.testing.assert_array_equal(rig.out("pivot_request"), HANDLE)  # the one in force first
    seen = []
    for k in range(4):
        rig.press(PIVOT_BUTTON[0])
        rig.until(0.05 * (k + 1))
        seen.append(rig.system.pivot_name(rig.out("pivot_request")))
    assert seen == ["component", "o1", "handle", "component"]
    # Any other point by its coordinates, in metres to the millimetre, whatever numbers it comes as.
    assert rig.system.pivot_name([1, 2, 3]) == "[1.0, 2.0, 3.0]"
    assert rig.system.pivot_name([0.12345, -0.5, 0.0004]) == "[0.123, -0.5, 0.0]"
    # Without named pivots there is one: the handle.
    alone = Rig(meshcat)
    alone.press(PIVOT_BUTTON[0])
    alone.until(0.05)
    np.testing.assert_array_equal(alone.out("pivot_request"), HANDLE)


def test_a_gamepad_pushes_beyond_its_deadband_and_its_buttons_stop_and_reenable(meshcat):
    config = InteractiveConfig(gamepad_force=150.0, gamepad_torque=60.0, gamepad_deadband=0.2)
    rig = Rig(meshcat, config)

    def pad(axes, buttons=(0.0,) * 10):
        rig.send({"type": "gamepad", "name": "", "gamepad": {"index": 0, "button_values": list(buttons), "axes": axes}})

    pad([0.1, -0.15, 0.19, 0.0])  # all inside the deadband
    np.testing.assert_array_equal(rig.until(0.02).out("handle_wrench"), np.zeros(6))
    pad([1.0, -0.6, -0.2 - 0.8 * 0.25, 0.6])  # full right; half up; a quarter left; half down
    push = rig.until(0.04).out("handle_wrench")
    np.testing.assert_allclose(push, [150.0, 75.0, -75.0, 0.0, 0.0, 15.0], atol=1e-12)
    # A pad with more axes (triggers) reads the first four; a value past full travel is full travel.
    pad([1.5, 0.0, 0.0, -1.5, 0.7, -0.3])
    np.testing.assert_allclose(rig.until(0.05).out("handle_wrench"), [150.0, 0.0, 150.0, 0.0, 0.0, 0.0], atol=1e-12)
    pressed = [0.0] * 10
    pressed[1] = 1.0
    pad([0.0] * 4, pressed)
    assert rig.until(0.06).out("stop_request")[0] == 1.0
    pad([0.0] * 4)
    pressed = [0.0] * 10
    pressed[9] = 1.0
    pad([0.0] * 4, pressed)
    rig.until(0.08)
    assert rig.out("stop_request")[0] == 0.0 and rig.out("reenable")[0] == 1.0


def test_bad_handle_point_is_refused(meshcat):
    with pytest.raises(ValueError, match="handle_point"):
        InteractiveOperator(meshcat, handle_point=[0.0, math.nan, 0.0])
