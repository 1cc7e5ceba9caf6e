"""Dynamic compensation as a LeafSystem: the moving system's inertial wrench out of the external wrench.

While the platform moves, ``G f`` carries the d'Alembert wrench of the
rigid system and of the legs (``spft_drake.core.inertia``): about ``m a``,
10 N for the 200 kg demo load at the controller's 0.05 m/s^2 limit. This
system removes it from the gravity-compensated wrench:
``F_ext = G f - w [S_G; C x S_G] - W_in - W_legs``.

The motion comes from the alignment controller's ``pose_setpoint``: exact
(it is what the motion law integrated), where the encoders' 0.05 mm counts
differentiated twice at 1 kHz would give accelerations of ~50 m/s^2 of
noise. The set-point leads the platform, so the motion is taken ``delay``
seconds back (``core.inertia.setpoint_motion``): the ramp reaches each
set-point one command period after the next controller update, the legs'
PD follows ~3 ms behind, and the load cells show each change of
acceleration as it rises over ~5 ms; on this station the error is least at
12 ms (``DynamicCompensationConfig.delay``). The encoders' pose ``X_BP``
only checks that the machine follows its set-point: where it does not (the
calibration run drives the legs while the controller holds its set-point;
a fault), the compensation is off and the input passes through.

The set-point samples are kept by a C++ shift register
(``setpoint_history``, no Python call per step); the compensation itself is
computed only when its output is read (the intention samples it every
5 ms). ``add_dynamic_compensation`` wires both.

Reads only the station port contract's descendants (the estimator's and the
controller's outputs), never a simulation-only port.
"""

import dataclasses
import functools
import math
import operator
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import AffineSystem

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.inertia import leg_constants, motion_wrench_one, setpoint_weights
from spft_drake.schema import number, vector
from spft_drake.systems.gravity_compensation import GRAVITY_MODEL_SIZE

#: Layout of the ``dynamic_compensation_status`` output port.
DYNAMIC_STATUS_ACTIVE = 0  # 1.0 when the inertial wrench was subtracted, 0.0 when the input passed through
DYNAMIC_STATUS_TRACKING_ERROR = 1  # |position of X_BP - delayed set-point|, m
DYNAMIC_STATUS_ANGULAR_TRACKING_ERROR = 2  # max |angle of X_BP - delayed set-point|, rad
DYNAMIC_STATUS_SIZE = 3


@dataclass
class DynamicCompensationConfig:
    """Numbers of the dynamic compensation.

    Attributes:
        enabled: Subtract the inertial wrench (False: ``add_dynamic_compensation``
            adds nothing and returns the gravity-compensated wrench).
        delay: How far the platform's motion, as the load cells see it, lags
            the controller's set-point samples, s. 12 ms on the simulated
            station (1 ms plant, 5 ms controller with a 1 kHz ramp, legs' PD
            kp 2e7 N/m, kd 4e4 N·s/m): the least force error at the
            intention's samples over 8-16 ms; measure it again for another
            machine or controller period.
        rotational_inertia: I_C of the moving rigid system (platform,
            fixtures, component) about its barycenter, in P, kg·m^2, 3x3 as
            nine numbers row by row: the user's CAD estimate. Empty (the
            default): the machine's multibody model's (``Machine.rotational_inertia``,
            filled in by ``with_model_inertia``). The mass and barycenter come
            from the gravity model in force (``w / g``, C); zeros treat the
            system as a point mass at C.
        legs: Subtract the legs' inertial loads too (``core.inertia.leg_inertial_wrench``,
            from the geometry's leg masses): ~10 % of ``m a`` horizontally here.
        leg_own_inertia: Per leg, the cylinder's and rod's rotational
            inertias about their own barycentres, perpendicular to the leg,
            kg·m^2 (the CAD's figure; 0 counts them as point masses; None,
            the default: the machine's multibody model's).
        servo_model: Take the motion from a model of the load on the legs'
            servos, driven by the commands the legs get (``core.servo_response``,
            ``systems.servo_motion``), instead of the set-point ``delay`` back;
            ``delay`` is then only the sensors' lag behind that motion (in
            whole command periods: 2 ms on the simulated cell). For a
            load whose lowest natural frequency on the legs is within a few
            times the motion's (a long component on several platforms: ~30 Hz,
            where the set-point's inertia is a third short at 14 Hz). Only the
            cooperative run builds it.
        tracking_tolerance: Largest distance between the encoders' position
            (``X_BP``) and the delayed set-point for the set-point to count as
            the platform's motion, m. Beyond it the compensation is off.
        angular_tracking_tolerance: The same for each angle, rad.
    """

    enabled: bool = True
    delay: float = number(0.012, ge=0.0, le=1.0, unit="s")
    rotational_inertia: list[float] = vector([], length=(0, 9), ge=-1e6, le=1e6, unit="kg m^2")
    legs: bool = True
    leg_own_inertia: float | None = number(None, ge=0.0, le=1e3, unit="kg m^2", optional=True)
    servo_model: bool = False
    tracking_tolerance: float = number(1.0e-3, gt=0.0, le=1.0, unit="m")
    angular_tracking_tolerance: float = number(3.5e-3, gt=0.0, le=1.0, unit="rad")

    def validate(self) -> None:
        """Raise ValueError naming the field when a value is out of range (call after YAML loading)."""
        if not (math.isfinite(self.delay) and self.delay >= 0):
            raise ValueError(f"DynamicCompensationConfig.delay must be >= 0 and finite, got {self.delay!r}")
        inertia = np.asarray(self.rotational_inertia, dtype=float)
        if inertia.shape == (0,):
            inertia = np.zeros(9)  # from the machine's model (``with_model_inertia``)
        if inertia.shape != (9,) or not np.all(np.isfinite(inertia)):
            raise ValueError(
                "DynamicCompensationConfig.rotational_inertia needs nine finite numbers (3x3 row by row),"
                f" got {self.rotational_inertia!r}"
            )
        I = inertia.reshape(3, 3)
        # A rotational inertia is symmetric, positive semi-definite, and its
        # principal moments obey the triangle inequality.
        if np.max(np.abs(I - I.T)) > 1e-9 * max(1.0, float(np.max(np.abs(I)))):
            raise ValueError("DynamicCompensationConfig.rotational_inertia must be symmetric")
        moments = np.linalg.eigvalsh(I)
        tol = 1e-9 * max(1.0, float(np.max(np.abs(moments))))
        if moments[0] < -tol or moments[2] > moments[0] + moments[1] + tol:
            raise ValueError(
                "DynamicCompensationConfig.rotational_inertia is not a physical inertia (principal moments"
                f" {moments.tolist()} must be >= 0 and obey the triangle inequality)"
            )
        for name in ("leg_own_inertia",):
            if getattr(self, name) is not None and not (
                math.isfinite(getattr(self, name)) and getattr(self, name) >= 0
            ):
                raise ValueError(f"DynamicCompensationConfig.{name} must be >= 0 and finite")
        for name in ("tracking_tolerance", "angular_tracking_tolerance"):
            if not (getattr(self, name) > 0):
                raise ValueError(f"DynamicCompensationConfig.{name} must be positive")


def with_model_inertia(config: DynamicCompensationConfig, machine) -> DynamicCompensationConfig:
    """The config with the inertias it leaves to the model taken from the machine (``spft_drake.stations.machine``)."""
    if len(config.rotational_inertia) == 0:
        config = dataclasses.replace(config, rotational_inertia=np.asarray(machine.rotational_inertia).ravel().tolist())
    if config.leg_own_inertia is None:
        config = dataclasses.replace(config, leg_own_inertia=machine.leg_own_inertia)
    return config


@functools.lru_cache(maxsize=64)
def _weights(n: int, period: float, lag_ns: int) -> np.ndarray:
    """``setpoint_weights`` at a lag rounded to the nanosecond (read-only).

    The lag is ``delay - (t - t_0)``: at the intention's samples the same few
    values each time up to a few ulps, so rounding makes it a cache key (and
    the weights a pure function of it); a nanosecond is 2e-7 of a period.
    """
    w = setpoint_weights(n, period, lag_ns * 1e-9)
    w.flags.writeable = False
    return w


def history_length(config: DynamicCompensationConfig, period: float) -> int:
    """Set-point samples (the newest included) that ``setpoint_motion`` needs for ``config.delay``."""
    # The acceleration at lag <= delay reads second differences up to floor(delay / period).
    return int(math.floor(config.delay / period + 1e-9)) + 3


def setpoint_history(initial_setpoint, period: float, samples: int) -> AffineSystem:
    """A C++ shift register of the set-point: ``[q_0, q_1, ..., q_(samples-1), t_0]``.

    Input ``u0``: the controller's ``pose_setpoint``. Output ``y0``: the
    input (``q_0``, the newest sample, passed through), the ``samples - 1``
    before it (state, shifted every ``period``), and ``t_0``, the time at
    which ``q_0`` was computed (state, advanced by ``period`` each update).
    Sampled at the controller's period and phase, each update at ``t_k``
    stores the set-point the controller computed at ``t_(k-1)`` while the
    controller computes the next one, so ``q_i`` dates from ``t_0 - i period``
    whether the context is read before or after the updates at an instant.

    Args:
        initial_setpoint: The controller's initial ``pose_setpoint`` (6,).
        period: The controller's period, s (its updates at ``k * period``).
        samples: Samples in the output, >= 3.

    Returns:
        The system, named ``setpoint_history``; its default state says the
        set-point stood at ``initial_setpoint`` before time 0.
    """
    q0 = np.asarray(initial_setpoint, dtype=float)
    if q0.shape != (6,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"initial_setpoint must be six finite numbers, got {initial_setpoint!r}")
    if not (math.isfinite(period) and period > 0) or samples < 3:
        raise ValueError(f"need a positive period and samples >= 3, got {period!r}, {samples!r}")
    n = 6 * (samples - 1)  # stored samples q_1 .. q_(samples-1)
    A = np.zeros((n + 1, n + 1))
    A[6:n, : n - 6] = np.eye(n - 6)  # q_(i+1) <- q_i
    A[n, n] = 1.0
    B = np.zeros((n + 1, 6))
    B[:6, :] = np.eye(6)  # q_1 <- the input
    f0 = np.zeros(n + 1)
    f0[n] = period
    C = np.zeros((n + 7, n + 1))
    C[6:, :] = np.eye(n + 1)
    D = np.zeros((n + 7, 6))
    D[:6, :] = np.eye(6)
    register = AffineSystem(A, B, f0, C, D, np.zeros(n + 7), period)
    register.configure_default_state(np.concatenate([np.tile(q0, samples - 1), [-period]]))
    register.set_name("setpoint_history")
    return register


class DynamicCompensationSystem(LeafSystem):
    """The external wrench less the inertial wrench of the commanded motion.

    .. pydrake_system::

        name: dynamic_compensation
        input_ports:
        - external_wrench
        - setpoint_history (or motion)
        - gravity_model
        - X_BP
        output_ports:
        - external_wrench
        - inertial_wrench
        - dynamic_compensation_status

    ``external_wrench`` (in, 6) is the gravity-compensated wrench [F; M] (N,
    N·m) at o1 in P. ``setpoint_history`` (6 n + 1) is the output of
    ``setpoint_history``: the controller's last n pose set-points, newest
    first, and the time of the newest. ``gravity_model``
    (``GRAVITY_MODEL_SIZE``) is the gravity compensation's model in force;
    only its first four numbers, [w, C_x, C_y, C_z], are read (mass ``w / g``,
    barycenter C). ``X_BP`` (6) is the encoders' pose (forward kinematics).
    With ``config.servo_model`` the port ``motion`` (18) replaces
    ``setpoint_history``: ``[q; q'; q'']`` as ``systems.servo_motion`` gives it,
    already ``delay`` back, and taken as it comes.

    ``inertial_wrench`` (6) is ``W_in + W_legs`` (``core.inertia``) for the
    set-point's motion ``config.delay`` seconds back, or zeros when the
    platform does not follow the set-point (``X_BP`` further from it than
    the tracking tolerances); ``external_wrench`` (out, 6) is the input less
    it. ``dynamic_compensation_status`` (3): [active, position tracking
    error (m), largest angle tracking error (rad)]. All are computed when
    read, from the inputs and the time.
    """

    def __init__(self, geometry: PlatformGeometry, config: DynamicCompensationConfig, period: float, samples: int):
        """Builds the system.

        Args:
            geometry: The platform (g, leg masses and joints): the nominal model.
            config: Delay, inertia, tolerances.
            period: The set-point's sample period (the controller's), s.
            samples: Set-point samples in ``setpoint_history`` (>= ``history_length``).
        """
        super().__init__()
        config.validate()
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period must be positive and finite, got {period!r}")
        if samples < history_length(config, period):
            raise ValueError(f"delay {config.delay} s needs {history_length(config, period)} samples, got {samples}")
        self._geometry = geometry
        self._config = config
        self._period = float(period)
        self._samples = int(samples)
        self._g = float(geometry.gravity)
        if len(config.rotational_inertia) != 9 or config.leg_own_inertia is None:
            raise ValueError("rotational_inertia / leg_own_inertia not given: fill them in with with_model_inertia")
        # The per-sample path works on floats: the numbers it needs, converted once.
        self._inertia = np.asarray(config.rotational_inertia, dtype=float).ravel().tolist()
        self._legs = leg_constants(geometry, config.leg_own_inertia) if config.legs else None
        self._tolerances = (float(config.tracking_tolerance), float(config.angular_tracking_tolerance))
        self._wrench_port = self.DeclareVectorInputPort("external_wrench", 6)
        self._servo = bool(config.servo_model)
        if self._servo:
            # The modelled motion [q; q'; q''] (``systems.servo_motion``), already ``delay`` back.
            self._history_port = self.DeclareVectorInputPort("motion", 18)
        else:
            self._history_port = self.DeclareVectorInputPort("setpoint_history", 6 * samples + 1)
        self._model_port = self.DeclareVectorInputPort("gravity_model", GRAVITY_MODEL_SIZE)
        self._pose_port = self.DeclareVectorInputPort("X_BP", 6)
        motion = {
            self._history_port.ticket(),
            self._model_port.ticket(),
            self._pose_port.ticket(),
            self.time_ticket(),
        }
        self.DeclareVectorOutputPort("inertial_wrench", 6, self._CalcInertialWrench, prerequisites_of_calc=motion)
        self.DeclareVectorOutputPort(
            "external_wrench",
            6,
            self._CalcExternalWrench,
            prerequisites_of_calc=motion | {self._wrench_port.ticket()},
        )
        self.DeclareVectorOutputPort(
            "dynamic_compensation_status", DYNAMIC_STATUS_SIZE, self._CalcStatus, prerequisites_of_calc=motion
        )
        self.set_name("dynamic_compensation")

    @property
    def config(self) -> DynamicCompensationConfig:
        return self._config

    def motion(self, context, history=None):
        """(q, q', q'') of the set-point ``config.delay`` back, and the tracking errors (position, largest angle).

        ``history``: the ``setpoint_history`` input already evaluated, if the caller has it.
        """
        h = self._history_port.Eval(context) if history is None else history
        q, qd, qdd, ep, er = self._motion(context, h)
        return np.array(q), np.array(qd), np.array(qdd), ep, er

    def _motion(self, context, h):
        """``motion`` of the evaluated history ``h``, the three motions as lists of six floats."""
        if self._servo:
            values = h.tolist()
            q, qd, qdd = values[:6], values[6:12], values[12:]
        else:
            n = self._samples
            lag = self._config.delay - (context.get_time() - float(h[6 * n]))
            q, qd, qdd = (_weights(n, self._period, round(lag * 1e9)) @ h[: 6 * n].reshape(n, 6)).tolist()
        x, y, z, a, b, c = self._pose_port.Eval(context).tolist()
        dx, dy, dz, da, db, dc = x - q[0], y - q[1], z - q[2], a - q[3], b - q[4], c - q[5]
        return q, qd, qdd, math.sqrt(dx * dx + dy * dy + dz * dz), max(abs(da), abs(db), abs(dc))

    def _inertial_wrench(self, context) -> list[float]:
        """``inertial_wrench``'s six floats."""
        h = self._history_port.Eval(context)
        values = h.tolist()
        n6 = 6 * self._samples
        if not any(values[6:]) if self._servo else not any(map(operator.sub, values[6:n6], values[: n6 - 6])):
            return [0.0] * 6  # a set-point at rest: no motion to compensate (most of the time, and cheap)
        q, qd, qdd, ep, er = self._motion(context, h)
        if ep > self._tolerances[0] or er > self._tolerances[1]:
            return [0.0] * 6
        w, c0, c1, c2 = self._model_port.Eval(context).tolist()[:4]
        return motion_wrench_one(w / self._g, [c0, c1, c2], self._inertia, q, qd, qdd, self._legs)

    # The two wrench outputs compute separately: in the loop only external_wrench is read (every 5 ms).
    def _CalcInertialWrench(self, context, output):
        output.set_value(self._inertial_wrench(context))

    def _CalcExternalWrench(self, context, output):
        f0, f1, f2, m0, m1, m2 = self._wrench_port.Eval(context).tolist()
        w0, w1, w2, w3, w4, w5 = self._inertial_wrench(context)
        output.set_value([f0 - w0, f1 - w1, f2 - w2, m0 - w3, m1 - w4, m2 - w5])

    def _CalcStatus(self, context, output):
        _, _, _, ep, er = self._motion(context, self._history_port.Eval(context))
        tracking = ep <= self._tolerances[0] and er <= self._tolerances[1]
        output.set_value([float(tracking), ep, er])


def add_dynamic_compensation(
    builder: DiagramBuilder,
    gravity_compensation,
    controller,
    fk,
    geometry: PlatformGeometry,
    config: DynamicCompensationConfig,
) -> OutputPort:
    """Add the dynamic compensation between gravity compensation and intention.

    Args:
        builder: The diagram builder holding the other three systems.
        gravity_compensation: Its ``external_wrench`` and ``gravity_model`` are read.
        controller: The alignment controller (its ``pose_setpoint``, its
            period and its initial set-point).
        fk: The forward kinematics (its ``X_BP``).
        geometry: The nominal platform.
        config: The compensation's numbers.

    Returns:
        The port to feed the intention (and loggers) with: the dynamically
        compensated ``external_wrench``, or gravity compensation's own when
        ``config.enabled`` is False (nothing is added then).
    """
    if not config.enabled:
        return gravity_compensation.GetOutputPort("external_wrench")
    period = float(controller.config.period)
    samples = history_length(config, period)
    initial = controller.GetOutputPort("pose_setpoint").Eval(controller.CreateDefaultContext())
    history = builder.AddSystem(setpoint_history(initial, period, samples))
    dynamic = builder.AddSystem(DynamicCompensationSystem(geometry, config, period, samples))
    builder.Connect(controller.GetOutputPort("pose_setpoint"), history.get_input_port())
    builder.Connect(history.get_output_port(), dynamic.GetInputPort("setpoint_history"))
    builder.Connect(gravity_compensation.GetOutputPort("external_wrench"), dynamic.GetInputPort("external_wrench"))
    builder.Connect(gravity_compensation.GetOutputPort("gravity_model"), dynamic.GetInputPort("gravity_model"))
    builder.Connect(fk.GetOutputPort("X_BP"), dynamic.GetInputPort("X_BP"))
    return dynamic.GetOutputPort("external_wrench")
