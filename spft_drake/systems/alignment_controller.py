"""The alignment controller as a LeafSystem: intention -> pose set-point -> limb length command.

A thin wrapper over ``spft_drake.core.admittance`` (the motion law: speed
grows with how far the push exceeds its threshold, bounded in speed and
acceleration, kept inside the workspace box and the limb strokes), sampled by
a periodic discrete update. Rotations turn the component about the *pivot*
(a point in P; o1 unless given), whose speed the law sets. It reads only signals derived from the station
port contract (``intention`` and ``fk_status`` of the estimator chain, the
station's ``station_status``), never a simulation-only port, so it runs
unchanged against the hardware.

Protective stop, on a fault the monitor latched (``fault_status``, from
``systems.fault_monitor``) or a station that is not OK (``station_status``:
stale, sequence gap, limb fault, the machine's own stop, or a trip since the
last sample). Intentions are then ignored, and:

- on a monitor fault with the station OK, the set-point decelerates to rest
  at the stop decelerations (``admittance.stop_deceleration``, 40 times the
  comfort acceleration: 20 mm/s stops in 10 ms, two updates), never as a
  velocity step, and holds there;
- while the station is not OK the controller freezes: the link cannot be
  trusted to deliver a deceleration, the machine holds position on its side
  (its commands say ``enable: false``), and the command holds the last one
  the machine was sent while the station was OK.

It stays stopped until the station is OK, the monitor no longer faulted,
*and* the ``reenable`` input rises through 0.5 (an explicit re-enable; one
given while a cause is present does not count).
"""

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from spft_drake.core.admittance import AdmittanceConfig, AdmittanceStepper
from spft_drake.core.fault_monitor import FAULT_STATUS_FAULTED, FAULT_STATUS_SIZE
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.intention import Motion
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.schema import number
from spft_drake.stations.contract import STATION_STATUS_SIZE, STATION_STATUS_TRIPS, station_ok
from spft_drake.systems.docking import (
    TWIST_REQUEST_ACTIVE,
    TWIST_REQUEST_CENTRE,
    TWIST_REQUEST_SIZE,
    TWIST_REQUEST_TWIST,
)
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID
from spft_drake.systems.intention_recognition import (
    INTENTION_DIRECTION,
    INTENTION_EXCESS,
    INTENTION_MOTION,
    INTENTION_SIZE,
)

#: Layout of the ``controller_status`` output port (each 1.0 or 0.0, for the last sample).
CONTROLLER_STATUS_MOVING = 0  # the set-point velocity is not zero
CONTROLLER_STATUS_SPEED_LIMITED = 1  # the push asks for more than the speed limit
CONTROLLER_STATUS_WORKSPACE_LIMIT = 2  # the set-point was stopped at the workspace box
CONTROLLER_STATUS_STROKE_LIMIT = 3  # the set-point was held back by a limb stroke (less the margin)
CONTROLLER_STATUS_HOLDING_FOR_FK = 4  # fk_status says not valid: the intention is ignored
CONTROLLER_STATUS_HELD = 5  # the hold input is > 0.5: the intention is ignored
CONTROLLER_STATUS_PROTECTIVE_STOP = 6  # a fault or a station not OK: stopped until the cause clears and a re-enable
CONTROLLER_STATUS_SIZE = 7

# Layout of the protective-stop state group.
_STOPPED = 0  # 1.0 while in a protective stop
_TRIPS_SEEN = 1  # station_status[STATION_STATUS_TRIPS] at the last check
_REENABLE_SEEN = 2  # 1.0 if reenable was > 0.5 at the last check
_FROZEN = 3  # 1.0 once this stop froze the set-point (the station was not OK)
_STOP_SIZE = 4

_MOTIONS = (float(Motion.TRANSLATE), float(Motion.ROTATE))

# What a protective stop does (``_protective_stop``'s result).
_BRAKING_STOP = 1  # decelerate to rest at the stop decelerations
_FROZEN_STOP = 2  # set-point and command held where the machine was last commanded


@dataclass
class AlignmentControllerConfig:
    """Numbers of the alignment controller.

    Attributes:
        admittance: Gains and limits of the motion law.
        period: Period of the set-point update, s: a whole number of
            ``command_period``.
        command_period: Period at which the station takes limb-length
            commands, s. Between two set-point updates the ``limb_length_step``
            output spreads the change of the command evenly over the
            ``period / command_period`` command periods (see ``command_ramp``).
    """

    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    period: float = number(1e-3, gt=0.0, le=0.1, unit="s")
    command_period: float = number(1e-3, gt=0.0, le=0.1, unit="s")


def _periods(config: AlignmentControllerConfig, status_period: float | None) -> tuple[int, float, int]:
    """(command periods per period, the status check's period, checks per period), each checked.

    Raises:
        ValueError: on a period that is not positive and finite, or not a whole number of the next.
    """
    if not (math.isfinite(config.period) and config.period > 0):
        raise ValueError(f"period must be positive and finite, got {config.period!r}")
    if not (math.isfinite(config.command_period) and config.command_period > 0):
        raise ValueError(f"command_period must be positive and finite, got {config.command_period!r}")
    substeps = round(config.period / config.command_period)
    if substeps < 1 or abs(substeps * config.command_period - config.period) > 1e-9 * config.period:
        raise ValueError(
            f"period ({config.period!r} s) must be a whole number of command periods ({config.command_period!r} s)"
        )
    check = config.period if status_period is None else status_period
    checks = round(config.period / check) if math.isfinite(check) and check > 0 else 0
    ramp_ticks = round(check / config.command_period) if checks else 0
    if (
        checks < 1
        or abs(checks * check - config.period) > 1e-9 * config.period
        or ramp_ticks < 1
        or abs(ramp_ticks * config.command_period - check) > 1e-9 * check
    ):
        raise ValueError(
            f"status_period ({status_period!r} s) must be a whole number of command periods"
            f" ({config.command_period!r} s) that divides period ({config.period!r} s)"
        )
    return substeps, check, checks


class AlignmentController(LeafSystem):
    """Moves the pose set-point the way the operator pushes, and commands its limb lengths.

    .. pydrake_system::

        name: alignment_controller
        input_ports:
        - intention
        - fk_status
        - hold (optional)
        - station_status (optional)
        - fault_status (optional)
        - reenable (optional)
        - stop_request (optional)
        - twist_request (optional)
        - pivot_request (optional)
        output_ports:
        - limb_length_command
        - pose_setpoint
        - controller_status
        - limb_length_step
        - pivot

    ``intention`` (6) is the intention recognition's output [motion,
    direction (3, in P), magnitude, excess]; ``fk_status`` (5) the forward
    kinematics' status (only ``FK_STATUS_VALID`` is read); ``hold`` (1),
    optional, holds the set-point while > 0.5 (a calibration run is driving
    the platform), unconnected means not held. ``station_status``
    (``STATION_STATUS_SIZE``), optional, is the station's (layout in
    ``spft_drake.stations.contract``): anything but OK, or a rise of
    its trip count, starts a protective stop (frozen); unconnected means
    always OK. ``fault_status`` (``FAULT_STATUS_SIZE``), optional, is the
    fault monitor's: while it says faulted, a protective stop decelerates
    the set-point to rest; unconnected means never. ``reenable`` (1),
    optional, clears a protective stop when it rises through 0.5 while the
    station is OK and the monitor not faulted; unconnected means never.
    ``stop_request`` (1), optional, is a stop button (the interactive
    session's): while > 0.5 a protective stop decelerates the set-point to
    rest, as a monitor fault does, and stays until a re-enable once it is
    released; unconnected means never.
    ``twist_request`` (10), optional, is the docking law's
    (``systems.docking``): while its first element is > 0.5 the set-point
    follows the velocity it asks for ([v of a centre; omega] in B, then the
    centre in P)
    at the speed limits and ``twist_acceleration``, inside the workspace and
    strokes, instead of the intention; a hold, an invalid FK or a protective
    stop overrides it as it does the intention; unconnected means never.
    ``pivot_request`` (3, m, in P), optional, moves the pivot: taken only
    while the set-point is at rest (as a PI hexapod takes ``SPI``), a
    non-finite request ignored; unconnected means the constructor's pivot
    for good. ``pivot`` (3, m, in P) is the pivot in force: rotations turn
    the component about it and translations move it along the push (the
    speed and acceleration limits hold there; ``core.admittance``).
    ``limb_length_command`` (6, m)
    is ``inverse_kinematics(pose_setpoint)`` plus the platform file's
    encoder offsets (what the encoders read there); ``pose_setpoint`` (6) is
    [x, y, z, alpha, beta, gamma] of P in B (m, rad); ``controller_status``
    (7), see the ``CONTROLLER_STATUS_*`` constants. ``limb_length_step`` (6,
    m) is the last update's change of ``limb_length_command`` divided by
    ``period / command_period``: what a ``command_ramp`` adds each command
    period to reach the new command by the next update, so the machine sees
    a smooth 1 kHz command while the motion law runs at ``period``.

    Every ``config.period`` a periodic discrete update advances the set-point
    pose and velocity (both in state) by ``admittance_step``. While held, or
    while FK is not valid (the intention then comes from a wrench resolved at
    an old pose: a controller never moves on one), the intention is taken as
    idle: the set-point decelerates at the acceleration limit, then holds.
    When the operator lets go the intention goes idle and the same happens.
    The outputs are the state (no Python call to read them), so they lag the
    inputs by one sample.

    ``status_period`` (default: ``period``) is how often ``station_status``
    and ``reenable`` are checked: on hardware, every command period, so a
    stop freezes the command within one command period of the station
    reporting it; the motion law still runs every ``period``. A stop between
    two updates of the motion law takes the ``command_ramp`` back to the
    last command the hardware station sent with ``enable: true`` (two ticks
    back), and the command state is set to it (see ``_freeze``).
    """

    def __init__(
        self,
        geometry: PlatformGeometry,
        config: AlignmentControllerConfig | None = None,
        initial_pose=None,
        *,
        status_period: float | None = None,
        twist_acceleration: tuple[float, float] | None = None,
        pivot=None,
    ):
        """Builds the system.

        Args:
            geometry: The platform (workspace box and strokes; the nominal model).
            config: Motion law and period; defaults if None.
            initial_pose: Set-point to start from (6,); the home pose if None.
                It must lie inside the workspace box.
            status_period: How often the protective stop is checked, s: a
                whole number of ``command_period`` that divides ``period``;
                ``period`` if None (one periodic event either way).
            twist_acceleration: (m/s^2, rad/s^2): the acceleration limits while
                following ``twist_request`` (the docking law's); the
                admittance's if None.
            pivot: The point the component turns about, in P (3,), m; None:
                o1 (the paper's law, bit for bit).

        Raises:
            ValueError: on a bad period, an initial pose outside the workspace
                or a pivot that is not 3 finite numbers.
        """
        super().__init__()
        config = AlignmentControllerConfig() if config is None else config
        substeps, check, checks = _periods(config, status_period)
        q0 = geometry.home_pose if initial_pose is None else np.asarray(initial_pose, dtype=float)
        if q0.shape != (6,) or not np.all(np.isfinite(q0)) or not geometry.in_workspace(q0):
            raise ValueError(f"initial_pose must be a finite pose (6,) inside the workspace box, got {initial_pose!r}")
        pivot = np.zeros(3) if pivot is None else np.asarray(pivot, dtype=float)
        if pivot.shape != (3,) or not np.all(np.isfinite(pivot)):
            raise ValueError(f"pivot must be 3 finite numbers (m, in P), got {pivot!r}")
        # In the box exactly, so that at rest an idle step leaves the pose alone.
        q0 = np.clip(q0, *geometry.pose_bounds())
        self._geometry = geometry
        self._config = config
        self._admittance = config.admittance
        self._period = float(config.period)
        self._stepper = AdmittanceStepper(geometry, self._period, config.admittance)
        self._stop_stepper = AdmittanceStepper(geometry, self._period, config.admittance, stopping=True)
        twist_config = config.admittance
        if twist_acceleration is not None:
            twist_config = dataclasses.replace(
                twist_config, max_acceleration=twist_acceleration[0], max_angular_acceleration=twist_acceleration[1]
            )
        self._twist_stepper = AdmittanceStepper(geometry, self._period, twist_config)
        self._substeps = float(substeps)
        self._ramp_substeps = int(substeps)
        self._check_period = float(check)
        self._checks_per_update = int(checks)
        self._command_period = float(config.command_period)

        self._declare_ports_and_state(geometry, q0, pivot)
        self.set_name("alignment_controller")

    def _declare_ports_and_state(self, geometry: PlatformGeometry, q0: np.ndarray, pivot: np.ndarray) -> None:
        """The input ports, the discrete state (set-point, command, status, stop) and the outputs it gives."""
        self._intention_port = self.DeclareVectorInputPort("intention", INTENTION_SIZE)
        self._fk_status_port = self.DeclareVectorInputPort("fk_status", FK_STATUS_SIZE)
        self._hold_port = self.DeclareVectorInputPort("hold", 1)
        self._station_status_port = self.DeclareVectorInputPort("station_status", STATION_STATUS_SIZE)
        self._fault_port = self.DeclareVectorInputPort("fault_status", FAULT_STATUS_SIZE)
        self._reenable_port = self.DeclareVectorInputPort("reenable", 1)
        self._stop_request_port = self.DeclareVectorInputPort("stop_request", 1)
        self._twist_port = self.DeclareVectorInputPort("twist_request", TWIST_REQUEST_SIZE)
        self._pivot_request_port = self.DeclareVectorInputPort("pivot_request", 3)
        self._pose_index = self.DeclareDiscreteState(BasicVector(q0))
        self._velocity_index = self.DeclareDiscreteState(6)
        # Commands are encoder readings (the servo closes on the encoder): lengths plus the encoder offsets.
        self._command_index = self.DeclareDiscreteState(
            BasicVector(geometry.readings_from_lengths(inverse_kinematics(geometry, q0)))
        )
        self._readings_from_lengths = geometry.readings_from_lengths if geometry.has_encoder_offsets else None
        self._status_index = self.DeclareDiscreteState(CONTROLLER_STATUS_SIZE)
        self._step_index = self.DeclareDiscreteState(6)
        self._stop_index = self.DeclareDiscreteState(_STOP_SIZE)
        # The ramp's step at the last check (kept only when checked every command period).
        self._applied_step_index = self.DeclareDiscreteState(6)
        self._command_port = self.DeclareStateOutputPort("limb_length_command", self._command_index)
        self._setpoint_port = self.DeclareStateOutputPort("pose_setpoint", self._pose_index)
        self._status_port = self.DeclareStateOutputPort("controller_status", self._status_index)
        self.DeclareStateOutputPort("limb_length_step", self._step_index)
        self._pivot_index = self.DeclareDiscreteState(BasicVector(pivot))
        self.DeclareStateOutputPort("pivot", self._pivot_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._check_period, 0.0, self._UpdateSetpoint)

    @property
    def config(self) -> AlignmentControllerConfig:
        return self._config

    def _UpdateSetpoint(self, context, discrete_state):
        # discrete_state arrives holding the current state: read it there (cheaper than from the
        # context; each group before it is written), write only what changes.
        held = self._hold_port.HasValue(context) and self._hold_port.Eval(context)[0] > 0.5
        fk_invalid = not self._fk_status_port.Eval(context)[FK_STATUS_VALID] > 0.5
        stop = self._protective_stop(context, discrete_state)
        last = discrete_state.get_value(self._status_index).tolist()
        if stop == _FROZEN_STOP:
            status = [0.0, 0.0, 0.0, 0.0, float(fk_invalid), float(held), 1.0]
            if status != last:
                discrete_state.set_value(self._status_index, np.array(status))
            return
        if self._checks_per_update > 1 and round(context.get_time() / self._check_period) % self._checks_per_update:
            # A check between two updates of the motion law: a braking stop starts braking at the next
            # one (the set-point moves only there), and says so from now.
            if stop and not last[CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5:
                discrete_state.set_value(self._status_index, np.array([*last[:-1], 1.0]))
            return
        motion = 0
        twist = None
        if not (held or fk_invalid or stop):
            if self._twist_port.HasValue(context):
                request = self._twist_port.Eval(context).tolist()
                if request[TWIST_REQUEST_ACTIVE] > 0.5:
                    # The docking law drives; a garbled request asks for rest.
                    if all(map(math.isfinite, request)):
                        twist, centre = request[TWIST_REQUEST_TWIST], request[TWIST_REQUEST_CENTRE]
                    else:
                        twist, centre = [0.0] * 6, None
            if twist is None:
                v = self._intention_port.Eval(context).tolist()
                # Anything but a finite translate / rotate (idle, a garbled vector) moves nothing.
                if v[INTENTION_MOTION] in _MOTIONS and all(map(math.isfinite, v)):
                    motion = int(round(v[INTENTION_MOTION]))
        velocity = discrete_state.get_value(self._velocity_index).tolist()
        pivot = discrete_state.get_value(self._pivot_index).tolist()
        if not any(velocity) and self._pivot_request_port.HasValue(context):
            # At rest: a new pivot may take over (moving, the turn keeps the one it started about).
            request = self._pivot_request_port.Eval(context).tolist()
            if request != pivot and all(map(math.isfinite, request)):
                pivot = request
                discrete_state.set_value(self._pivot_index, np.array(pivot))
        if not motion and not any(velocity) and not (twist and any(twist)):
            # At rest and asked for nothing: admittance_step would return the
            # same pose (always inside the box and strokes), so skip it.
            moving = speed = workspace = stroke = False
            if any(discrete_state.get_value(self._step_index).tolist()):
                discrete_state.set_value(self._step_index, np.zeros(6))
        else:
            q = discrete_state.get_value(self._pose_index).tolist()
            # A braking stop decelerates idle at the stop decelerations.
            if twist is not None:
                q_new, v_new, (speed, workspace, stroke), lengths = self._twist_stepper.step_twist(
                    q, velocity, twist, centre
                )
            else:
                stepper = self._stop_stepper if stop else self._stepper
                q_new, v_new, (speed, workspace, stroke), lengths = stepper.step(
                    q,
                    velocity,
                    motion,
                    v[INTENTION_DIRECTION] if motion else None,
                    v[INTENTION_EXCESS] if motion else 0.0,
                    pivot if any(pivot) else None,
                )
            moving = self._command(discrete_state, q_new, v_new, lengths)
        status = [float(moving), float(speed), float(workspace), float(stroke), float(fk_invalid), float(held)]
        status.append(float(bool(stop)))
        if status != last:
            discrete_state.set_value(self._status_index, np.array(status))

    def _command(self, discrete_state, q_new, v_new, lengths) -> bool:
        """Write a step's set-point, velocity, command and ramp step; whether the set-point moves."""
        discrete_state.set_value(self._pose_index, q_new)
        discrete_state.set_value(self._velocity_index, v_new)
        if self._readings_from_lengths is not None:
            lengths = self._readings_from_lengths(lengths)
        # The step from the old command, read before the command is written (a view of the state).
        discrete_state.set_value(
            self._step_index, (lengths - discrete_state.get_value(self._command_index)) / self._substeps
        )
        discrete_state.set_value(self._command_index, lengths)
        return any(v_new.tolist())

    def _protective_stop(self, context, discrete_state) -> int:
        """Update the protective-stop state for this check; 0, ``_BRAKING_STOP`` or ``_FROZEN_STOP``."""
        watched = self._station_status_port.HasValue(context)
        faults_watched = self._fault_port.HasValue(context)
        reenable_connected = self._reenable_port.HasValue(context)
        requested = self._stop_request_port.HasValue(context) and self._stop_request_port.Eval(context)[0] > 0.5
        if not (watched or faults_watched or reenable_connected or requested):
            return 0
        if self._check_period == self._command_period:
            # The ramp applies this step at this tick; a freeze at the next one needs it.
            step = context.get_discrete_state(self._step_index).get_value()
            if not np.array_equal(step, context.get_discrete_state(self._applied_step_index).get_value()):
                discrete_state.set_value(self._applied_step_index, step.copy())
        stop = discrete_state.get_value(self._stop_index).tolist()
        was_stopped = stop[_STOPPED] > 0.5
        station_fine, trips = True, stop[_TRIPS_SEEN]
        if watched:
            station = self._station_status_port.Eval(context).tolist()
            trips = float(station[STATION_STATUS_TRIPS])
            station_fine = station_ok(station) and trips <= stop[_TRIPS_SEEN]
        faulted = faults_watched and self._fault_port.Eval(context)[FAULT_STATUS_FAULTED] > 0.5
        reenable = reenable_connected and self._reenable_port.Eval(context)[0] > 0.5
        rising = reenable and not stop[_REENABLE_SEEN] > 0.5
        stopped = not station_fine or faulted or requested or (was_stopped and not rising)
        frozen = stopped and (not station_fine or stop[_FROZEN] > 0.5)
        new = [float(stopped), trips, float(reenable), float(frozen)]
        if new != stop:
            discrete_state.set_value(self._stop_index, np.array(new))
        if frozen and not stop[_FROZEN] > 0.5:
            self._freeze(context, discrete_state)
        elif frozen and any(discrete_state.get_value(self._step_index).tolist()):
            discrete_state.set_value(self._step_index, np.zeros(6))  # the freeze's one step back is done
        if not stopped:
            return 0
        return _FROZEN_STOP if frozen else _BRAKING_STOP

    def _freeze(self, context, discrete_state):
        """Start a protective stop: velocity zero, the set-point where it is, the ramp stopped.

        The ramp applies the step of the last motion-law update at the command
        ticks (t_k, t_k + period], and at this tick once more (it reads the
        state from before this instant). The hardware station publishes at a
        tick what the ramp reached at the tick before, and this tick's message
        already says ``enable: false``: the last command the machine took is
        the ramp's of two ticks ago. Checked every command period, the
        controller takes the ramp back there in one command period (the step
        is minus the last two for one period, then zero) and sets the command
        state to it, so that the machine holds, and the station's
        ``CommandSender`` releases, exactly that command. Checked less often,
        the ramp stops where it is; checked every ``period`` (the simulated
        station, whose status never changes), it has just reached the command.
        """
        discrete_state.set_value(self._velocity_index, np.zeros(6))
        step = context.get_discrete_state(self._step_index).get_value()
        command = context.get_discrete_state(self._command_index).get_value()
        # Ramp ticks of the current segment still to come after this one; where the ramp is after it.
        remaining = (-round(context.get_time() / self._command_period)) % self._ramp_substeps
        reached = command - remaining * step
        if self._check_period == self._command_period:
            back = step + context.get_discrete_state(self._applied_step_index).get_value()
            if any(back.tolist()):
                discrete_state.set_value(self._command_index, reached - back)
                discrete_state.set_value(self._step_index, -back)
        elif any(step.tolist()):  # checked less often: stop where the ramp is
            discrete_state.set_value(self._command_index, reached)
            discrete_state.set_value(self._step_index, np.zeros(6))
