"""The person at the handle: Meshcat sliders, keys and a gamepad push the simulated component (simulation only).

SIMULATION ONLY, like ``SimulatedOperator``, whose place it takes in
``spft simulate --interactive``: a person in the browser decides the push,
this system applies it at the handle point Q through the station's
``external_wrench`` input, and everything downstream (load cells, FK, the
wrench estimate, gravity compensation, the intention's thresholds, the
admittance, the fault monitor) sees it exactly as it would see a hand. It
reads the station's ``platform_pose_true`` only to turn the push, given in
the platform frame P, into the station's input (expressed in B).

What the person has (``controls_help`` prints it):

- six sliders: the push force (N) and the couple (N·m) at the handle, in P;
- keys (and the same-named buttons): each press pushes ``key_force`` (or
  twists ``key_torque``) along one axis of P for ``key_hold``; a held key's
  repeats keep it pushing;
- a gamepad, where the browser has one (Drake's Meshcat reads it): the left
  stick pushes along x and y of P, the right stick along z and twists about
  z, up to ``gamepad_force`` / ``gamepad_torque``; button 1 (B) is the
  protective stop, button 9 (start) re-enables;
- buttons: protective stop, re-enable, calibrate now, release the sliders,
  and "next pivot", which picks the next of the named pivots (the handle,
  the component, o1): the controller takes it once the platform is at rest.
"""

import dataclasses
import math

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.schema import number
from spft_drake.systems.simulated_operator import (
    EXTERNAL_WRENCH_COUPLE,
    EXTERNAL_WRENCH_FORCE,
    EXTERNAL_WRENCH_POINT,
    EXTERNAL_WRENCH_SIZE,
)

#: The six sliders, in the order of ``handle_wrench``: force (N) then couple (N·m), at the handle, in P.
PUSH_SLIDERS = (
    "push Fx (N, in P)",
    "push Fy (N, in P)",
    "push Fz (N, in P)",
    "twist Mx (N m, in P)",
    "twist My (N m, in P)",
    "twist Mz (N m, in P)",
)

#: Push keys: (button label, the key's ``KeyboardEvent.code``, axis of [F; M], sign).
PUSH_KEYS = (
    ("push +x [D]", "KeyD", 0, 1.0),
    ("push -x [A]", "KeyA", 0, -1.0),
    ("push +y [W]", "KeyW", 1, 1.0),
    ("push -y [S]", "KeyS", 1, -1.0),
    ("push +z [E]", "KeyE", 2, 1.0),
    ("push -z [Q]", "KeyQ", 2, -1.0),
    ("twist +x [L]", "KeyL", 3, 1.0),
    ("twist -x [J]", "KeyJ", 3, -1.0),
    ("twist +y [I]", "KeyI", 4, 1.0),
    ("twist -y [K]", "KeyK", 4, -1.0),
    ("twist +z [O]", "KeyO", 5, 1.0),
    ("twist -z [U]", "KeyU", 5, -1.0),
)

#: The command buttons: (label, key code).
STOP_BUTTON = ("protective stop [Space]", "Space")
REENABLE_BUTTON = ("re-enable [R]", "KeyR")
CALIBRATE_BUTTON = ("calibrate now [C]", "KeyC")
RELEASE_BUTTON = ("release sliders [X]", "KeyX")
PIVOT_BUTTON = ("next pivot [P]", "KeyP")
COMMAND_BUTTONS = (STOP_BUTTON, REENABLE_BUTTON, CALIBRATE_BUTTON, RELEASE_BUTTON, PIVOT_BUTTON)

#: Gamepad (the W3C standard layout): axes and buttons read.
GAMEPAD_LEFT_X, GAMEPAD_LEFT_Y, GAMEPAD_RIGHT_X, GAMEPAD_RIGHT_Y = 0, 1, 2, 3
GAMEPAD_STOP_BUTTON = 1  # B / circle
GAMEPAD_REENABLE_BUTTON = 9  # start

# Layout of the memory state group.
_CLICKS = slice(0, len(PUSH_KEYS))  # clicks seen per push key
_EXPIRY = slice(len(PUSH_KEYS), 2 * len(PUSH_KEYS))  # each key pushes until this time, s
_COMMAND_CLICKS = slice(2 * len(PUSH_KEYS), 2 * len(PUSH_KEYS) + len(COMMAND_BUTTONS))
_REENABLE_UNTIL = _COMMAND_CLICKS.stop  # the re-enable output is 1 until this time, s
_PAD_STOP = _REENABLE_UNTIL + 1  # the gamepad's stop button was down at the last look
_PAD_REENABLE = _PAD_STOP + 1
_PIVOT = _PAD_REENABLE + 1  # index of the pivot picked among the named ones
_MEMORY_SIZE = _PIVOT + 1


@dataclasses.dataclass
class InteractiveConfig:
    """How ``spft simulate --interactive`` lets a person push (scenario key ``interactive``).

    Attributes:
        period: How often the sliders, keys and gamepad are read, s (a hand needs no more).
        slider_force_max: Each force slider's range is +- this, N. Beyond the
            fault monitor's force limit, so that the limit can be felt.
        slider_torque_max: Each couple slider's range is +- this, N·m.
        slider_force_step: Force sliders' step, N.
        slider_torque_step: Couple sliders' step, N·m.
        key_force: What a push key applies along its axis, N (beyond the
            intention's 60 N threshold by default: a key press moves the platform).
        key_torque: What a twist key applies about its axis, N·m.
        key_hold: How long one press pushes, s; the browser's key repeat
            (about every 30 ms after the first 0.5 s) keeps a held key pushing.
        gamepad_force: Push at full stick, N.
        gamepad_torque: Twist at full stick, N·m.
        gamepad_deadband: Stick travel ignored around the centre (0..1).
        reenable_pulse: How long the re-enable output stays up after a press, s
            (at least one controller period).
        realtime_rate: The pace the session holds, x real time (the terminal
            and the ``pace`` readout say what it reached).
        report_period: How often the terminal prints the intention and the pose error, s.

    The person pushes at the scenario's ``operator.handle_point``.
    """

    period: float = number(0.01, gt=0.0, le=0.1, unit="s")
    slider_force_max: float = number(300.0, gt=0.0, le=1e4, unit="N")
    slider_torque_max: float = number(120.0, gt=0.0, le=1e4, unit="N m")
    slider_force_step: float = number(1.0, gt=0.0, le=100.0, unit="N")
    slider_torque_step: float = number(0.5, gt=0.0, le=100.0, unit="N m")
    key_force: float = number(100.0, ge=0.0, le=1e4, unit="N")
    key_torque: float = number(40.0, ge=0.0, le=1e4, unit="N m")
    key_hold: float = number(0.5, gt=0.0, le=10.0, unit="s")
    gamepad_force: float = number(150.0, ge=0.0, le=1e4, unit="N")
    gamepad_torque: float = number(60.0, ge=0.0, le=1e4, unit="N m")
    gamepad_deadband: float = number(0.15, ge=0.0, lt=1.0)
    reenable_pulse: float = number(0.1, gt=0.0, le=10.0, unit="s")
    realtime_rate: float = number(1.0, gt=0.0, le=100.0, unit="x real time")
    report_period: float = number(1.0, gt=0.0, le=3600.0, unit="s")


def controls_help(config: InteractiveConfig) -> str:
    """What the person can do, one paragraph for the terminal."""
    keys = ", ".join(f"{code.removeprefix('Key')} {label.split(' [')[0]}" for label, code, _, _ in PUSH_KEYS)
    return (
        f"sliders: push force (+-{config.slider_force_max:g} N) and couple (+-{config.slider_torque_max:g} N m)"
        f" at the handle, in the platform frame P; keys (click the 3D view first): {keys}"
        f" ({config.key_force:g} N / {config.key_torque:g} N m for {config.key_hold:g} s a press; hold to keep"
        " pushing); Space protective stop, R re-enable, C calibrate now, X release the sliders, P next pivot"
        " (taken at rest); a gamepad's"
        f" sticks push (left: x, y; right: z, twist about z) up to {config.gamepad_force:g} N /"
        f" {config.gamepad_torque:g} N m, B stops, start re-enables"
    )


class InteractiveOperator(LeafSystem):
    """A person pushing the component through Meshcat (simulation only).

    .. pydrake_system::

        name: interactive_operator
        input_ports:
        - platform_pose_true
        output_ports:
        - external_wrench
        - handle_wrench
        - stop_request
        - reenable
        - calibrate_requests
        - pivot_request

    ``platform_pose_true`` (6) is the station's true pose of P in B.
    ``external_wrench`` (9) is [F_B, couple_B, p_PoQ_P] for the station's
    ``external_wrench`` input (the layout of ``SimulatedOperator``'s);
    ``handle_wrench`` (6) the same push as the person gives it: [F; couple
    about Q], in P. ``stop_request`` (1) is 1 from a press of the protective
    stop to the next press of re-enable (for the controller's
    ``stop_request``); ``reenable`` (1) is 1 for ``reenable_pulse`` after a
    re-enable press (for the diagram's ``reenable``); ``calibrate_requests``
    (1) counts the presses of "calibrate now". ``pivot_request`` (3, m,
    in P) is the pivot picked with "next pivot" among ``pivots`` (for the
    controller's ``pivot_request``, which takes it at rest).

    Every ``config.period`` (a periodic discrete update) the system reads
    the sliders, the click counts of the buttons (keys click them) and the
    gamepad from Meshcat, and writes its outputs (all state: they lag the
    browser by up to one period, and cost no Python call per plant step).
    The browser is outside the Context: a new Context counts the presses
    made before it as made at its first update.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        config: InteractiveConfig | None = None,
        handle_point=(0.0, 0.0, 0.0),
        pivots: dict | None = None,
    ):
        """Builds the system and adds its sliders and buttons to ``meshcat`` (anew, at zero, if there).

        Args:
            meshcat: Where the person is (its controls are added here).
            config: Ranges, key pushes, gamepad scale; defaults if None.
            handle_point: Where the hand pushes, m, in P.
            pivots: The pivots "next pivot" goes through, name -> point in P
                (m), the one in force first; None: the handle alone.

        Raises:
            ValueError: if the handle point or a pivot is not 3 finite numbers.
        """
        super().__init__()
        config = InteractiveConfig() if config is None else config
        handle = np.array(handle_point, dtype=float)
        if handle.shape != (3,) or not np.all(np.isfinite(handle)):
            raise ValueError(f"handle_point must be 3 finite numbers (m, in P), got {handle_point!r}")
        pivots = {"handle": handle} if not pivots else pivots
        self._pivot_names = list(pivots)
        self._pivots = [np.array(p, dtype=float) for p in pivots.values()]
        for name, point in zip(self._pivot_names, self._pivots, strict=True):
            if point.shape != (3,) or not np.all(np.isfinite(point)):
                raise ValueError(f"pivot {name!r} must be 3 finite numbers (m, in P), got {point!r}")
        self._meshcat = meshcat
        self._config = config
        self._handle = handle
        self._key_push = [config.key_force if axis < 3 else config.key_torque for _, _, axis, _ in PUSH_KEYS]
        existing = set(meshcat.GetSliderNames())
        for k, name in enumerate(PUSH_SLIDERS):
            if name in existing:  # a session built again on the same Meshcat: start from zero
                meshcat.DeleteSlider(name)
            top = config.slider_force_max if k < 3 else config.slider_torque_max
            step = config.slider_force_step if k < 3 else config.slider_torque_step
            meshcat.AddSlider(name, -top, top, step, 0.0)
        for label, code, _, _ in PUSH_KEYS:
            meshcat.AddButton(label, code)
        for label, code in COMMAND_BUTTONS:
            meshcat.AddButton(label, code)

        self._pose_port = self.DeclareVectorInputPort("platform_pose_true", 6)
        idle = np.zeros(EXTERNAL_WRENCH_SIZE)
        idle[EXTERNAL_WRENCH_POINT] = handle
        self._wrench_index = self.DeclareDiscreteState(BasicVector(idle))
        self._handle_index = self.DeclareDiscreteState(6)
        self._stop_index = self.DeclareDiscreteState(1)
        self._reenable_index = self.DeclareDiscreteState(1)
        self._calibrate_index = self.DeclareDiscreteState(1)
        self._pivot_index = self.DeclareDiscreteState(BasicVector(self._pivots[0]))
        memory = np.zeros(_MEMORY_SIZE)
        memory[_EXPIRY] = -math.inf
        memory[_REENABLE_UNTIL] = -math.inf
        self._memory_index = self.DeclareDiscreteState(BasicVector(memory))
        self.DeclareStateOutputPort("external_wrench", self._wrench_index)
        self.DeclareStateOutputPort("handle_wrench", self._handle_index)
        self.DeclareStateOutputPort("stop_request", self._stop_index)
        self.DeclareStateOutputPort("reenable", self._reenable_index)
        self.DeclareStateOutputPort("calibrate_requests", self._calibrate_index)
        self.DeclareStateOutputPort("pivot_request", self._pivot_index)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._ReadBrowser)
        self.set_name("interactive_operator")

    @property
    def config(self) -> InteractiveConfig:
        return self._config

    @property
    def handle_point_P(self) -> np.ndarray:
        return self._handle.copy()

    @property
    def pivot_names(self) -> list[str]:
        """The named pivots "next pivot" goes through, in order."""
        return list(self._pivot_names)

    def pivot_name(self, point) -> str:
        """The name of a pivot point (``pivot_request``'s or the controller's), or its coordinates."""
        for name, p in zip(self._pivot_names, self._pivots, strict=True):
            if np.array_equal(p, point):
                return name
        return str(np.round(np.asarray(point, dtype=float), 3).tolist())

    def release_sliders(self) -> None:
        """Set every push slider back to zero (the browser follows)."""
        for name in PUSH_SLIDERS:
            self._meshcat.SetSliderValue(name, 0.0)

    def _ReadBrowser(self, context, discrete_state):
        meshcat, config = self._meshcat, self._config
        t = context.get_time()
        memory = context.get_discrete_state(self._memory_index).get_value().copy()
        push = np.array([meshcat.GetSliderValue(name) for name in PUSH_SLIDERS])
        for k, (label, _, axis, sign) in enumerate(PUSH_KEYS):
            clicks = meshcat.GetButtonClicks(label)
            if clicks > memory[_CLICKS][k]:
                memory[_CLICKS.start + k] = clicks
                memory[_EXPIRY.start + k] = t + config.key_hold
            if t < memory[_EXPIRY.start + k]:
                push[axis] += sign * self._key_push[k]
        pressed = []
        for k, (label, _) in enumerate(COMMAND_BUTTONS):
            clicks = meshcat.GetButtonClicks(label)
            pressed.append(clicks > memory[_COMMAND_CLICKS.start + k])
            memory[_COMMAND_CLICKS.start + k] = clicks
        stop, reenable, calibrate, release, next_pivot = pressed
        if next_pivot:
            memory[_PIVOT] = (memory[_PIVOT] + 1) % len(self._pivots)
            discrete_state.set_value(self._pivot_index, self._pivots[int(memory[_PIVOT])])
        pad = meshcat.GetGamepad()
        if pad.index is not None:
            push += self._gamepad_push(pad.axes)
            buttons = pad.button_values
            down = [len(buttons) > b and buttons[b] > 0.5 for b in (GAMEPAD_STOP_BUTTON, GAMEPAD_REENABLE_BUTTON)]
            stop = stop or (down[0] and not memory[_PAD_STOP] > 0.5)
            reenable = reenable or (down[1] and not memory[_PAD_REENABLE] > 0.5)
            memory[_PAD_STOP], memory[_PAD_REENABLE] = float(down[0]), float(down[1])
        if release:
            self.release_sliders()
        stopped = context.get_discrete_state(self._stop_index).get_value()[0] > 0.5
        if reenable:
            stopped = False
            memory[_REENABLE_UNTIL] = t + config.reenable_pulse
        elif stop:
            stopped = True
        if calibrate:
            count = context.get_discrete_state(self._calibrate_index).get_value()[0]
            discrete_state.set_value(self._calibrate_index, [count + 1.0])
        discrete_state.set_value(self._stop_index, [float(stopped)])
        discrete_state.set_value(self._reenable_index, [float(t < memory[_REENABLE_UNTIL])])
        discrete_state.set_value(self._memory_index, memory)
        discrete_state.set_value(self._handle_index, push)
        R = rotation_matrix(self._pose_port.Eval(context)[3:])
        wrench = np.empty(EXTERNAL_WRENCH_SIZE)
        wrench[EXTERNAL_WRENCH_FORCE] = R @ push[:3]
        wrench[EXTERNAL_WRENCH_COUPLE] = R @ push[3:]
        wrench[EXTERNAL_WRENCH_POINT] = self._handle
        discrete_state.set_value(self._wrench_index, wrench)

    def _gamepad_push(self, axes) -> np.ndarray:
        """[F; M] in P from the sticks (the standard layout: y is down)."""
        config = self._config
        a = np.zeros(4)
        n = min(len(axes), 4)
        a[:n] = axes[:n]
        dead = config.gamepad_deadband
        # Beyond the deadband, rescaled so that full stick is full push.
        a = np.sign(a) * np.clip((np.abs(a) - dead) / (1.0 - dead), 0.0, 1.0)
        push = np.zeros(6)
        push[0] = config.gamepad_force * a[GAMEPAD_LEFT_X]
        push[1] = -config.gamepad_force * a[GAMEPAD_LEFT_Y]
        push[2] = -config.gamepad_force * a[GAMEPAD_RIGHT_Y]
        push[5] = -config.gamepad_torque * a[GAMEPAD_RIGHT_X]
        return push
