"""Docking: the last millimetres, where the component's locating pins enter their bushings (docs/docking.md).

Pure functions; ``spft_drake.systems.docking`` samples them in the diagram.

**Telling the hand from the contact, by the line of action.** The one
six-axis measurement (the compensated wrench ``[F; M]`` at o1, in P) holds
both the operator's push and the contact forces on the pins. The docking
procedure has the operator push along the insertion axis ``a`` on the handle
``h``; the contacts act at the pins, near their tips ``c`` (the compliance
centre, the mean of the tips). A force whose line passes through ``h`` has no
moment about ``h``; so

- **no contact** when the force across the axis, ``F - (F.a) a``, and the
  moment about the handle, ``M - h x F``, are both below their thresholds
  (and the contact force below is small): the wrench is the hand's, and its
  push ``f`` along the axis is tracked (followed at once as it grows, since
  a contact never pulls the pins in; low-passed as it eases, once free for
  ``hand_free_time``);
- **an axial force falling short of the push** by the contact threshold is
  contact too, even while the line of action cannot show it (an axial
  contact's moment about ``h`` is only its force times the lever between the
  lines): the pins meeting the chamfers resist mostly along the axis, and a
  hand estimate that followed that resistance down would miss the push by it;
  a missed push reads as a couple ``(c - h) x a`` per newton about the
  compliance centre, which turns the pins out of line (it wedged them 19 mrad
  tilted before this rule). On the fast filter this also tells a first touch
  a period or two before the slow one;
- **once the pins have touched** the push is held, and raised only by
  evidence (a contact never pulls the pins in, so ``F.a`` can only fall short
  of the push); the contact is the rest: ``F_c = F - f a``, with the couple
  about the compliance centre ``M_c = M - h x (f a) - c x F_c``;
- **nothing at all** (no force past the contact threshold, no moment about
  the handle) for ``hand_free_time``: the hand has let go and nothing
  touches; the estimate starts afresh. Until then the held push reads as a
  contact, which holds the pins still.

An axial force at ``h`` and one at ``c`` differ only by a couple, which the
contact can make too (a pin touching its bore at two depths): no measurement
tells a change of the hand's push during contact from such a couple, and an
axial contact's moment about the handle is only its force times the lever
between the two lines (0.13 m here), too small to see under 50 N. Holding
``f`` makes a push easing off read as contact, which slows the insertion:
the safe side.

**The motion.** The set-point moves as a remote centre of compliance at
``c``: the contact's force across the axis moves ``c`` sideways
(``lateral_gain``), its couple turns the component about ``c``
(``rotation_gain``, past a deadband against noise). Along the axis the push
(``f`` above ``push_threshold``) asks for ``insertion_speed`` until the first
touch; in contact, and ``contact_hold_time`` after, the insertion is
regulated on the contact force: ``insertion_gain * (contact_force_target -
|F_c|)``, at most ``contact_speed``, zero past the target, backing off (at
most at the contact speed) only past the relief level halfway to the limit,
and at the insertion speed past ``contact_force_limit``. So at a chamfer the
component advances only as fast as the sideways yield keeps the contact
force at the target, and a harder push adds nothing: the speed is the
contact's, not the push's.

**A jam**: in contact, pushed, and less than ``jam_progress`` of insertion
in ``jam_time``. The law then never advances, backs off until the contact
force is under ``contact_threshold`` (it still yields), and says so until the
operator pulls back, or lets go with the contact gone.
"""

import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.kinematics import rotation_matrix
from spft_drake.schema import number

# Layout of the law's state vector.
STATE_WRENCH = slice(0, 6)  # the low-passed wrench [F; M] at o1, in P
STATE_PUSH = 6  # the hand's push along the axis, N (held in contact)
STATE_JAMMED = 7  # 1.0 while jammed
STATE_STALL = 8  # time in contact and pushed without progress, s
STATE_TRAVEL = 9  # insertion travel of the set-point since the docking began, m
STATE_TRAVEL_MARK = 10  # the travel when the stall timer last restarted, m
STATE_STARTED = 11  # 1.0 once the filter holds a sample
STATE_SLOW = slice(12, 18)  # the wrench low-passed more, for telling contact and for the couple
STATE_FREE_TIME = 18  # how long the wrench has been contact-free, s
STATE_SINCE_CONTACT = 19  # time since the last sample in contact, s (inf: none yet)
STATE_TOUCHED = 20  # 1.0 once the pins have touched, until the operator pulls back
STATE_HAND_AXIAL = 21  # the axial force low-passed at the hand's time constant, N
STATE_NULL_TIME = 22  # how long the wrench has been nothing at all (no hand, no contact), s
STATE_SIZE = 23

# Layout of the ``docking_status`` vector.
STATUS_IN_CONTACT = 0  # 1.0 when the contact estimate says touching
STATUS_CONTACT_FORCE = 1  # |F_c|, the estimated contact force, N
STATUS_CONTACT_COUPLE = 2  # |M_c|, the estimated contact couple about c, N·m
STATUS_PUSH = 3  # the hand's push along the axis, N
STATUS_JAMMED = 4  # 1.0 while jammed
STATUS_LIMIT = 5  # 1.0 when the estimated contact force is above the limit (backing off)
STATUS_TRAVEL = 6  # insertion travel since the docking began, m
STATUS_INSERTION_SPEED = 7  # the axial speed asked for, m/s
STATUS_SIZE = 8


@dataclass
class DockingConfig:
    """Numbers of the docking law (see the module docstring for what each does).

    The defaults are those measured on the reference station with its mating fixture (docs/docking.md):
    the gains against the contact's stiffness with the legs in series (1.8 MN/m) at the
    200 Hz law; a stiffer fixture or a faster loop needs them measured again.

    Attributes:
        enabled: Dock: the controller follows this law instead of the intention.
        contact_force_limit: The estimated contact force is kept below this, N; above it the component backs off.
        contact_force_target: The insertion regulates the contact force to this while it slides, N.
        contact_threshold: A force across the axis above this is contact, N.
        contact_moment_threshold: A moment about the handle above this is contact, N·m.
        push_threshold: The hand's push along the axis that asks for insertion, N (a pull below
            minus this retracts).
        insertion_speed: Largest insertion (and retraction) speed, m/s.
        contact_speed: Largest insertion speed while the insertion is regulated (in contact, and for
            ``contact_hold_time`` after), m/s: the next touch comes at this speed.
        insertion_gain: Axial speed per newton of contact force below the target, m/s per N.
        lateral_gain: Sideways speed of the compliance centre per newton of contact force across the axis.
        rotation_gain: Angular speed per N·m of contact couple about the compliance centre, across the
            insertion axis (a pin's tilt in its bore: the couple's lever is the engagement, stiffness
            about 1.4 kN·m/rad here).
        roll_gain: The same about the insertion axis: there the two pins' contacts act across their
            spacing, about 40 times stiffer (5e4 N·m/rad here), and ``rotation_gain`` would make the
            roll ring (the pins bound in turn, +-40 N·m every 0.1 s).
        couple_deadband: Contact couples below this turn nothing, N·m (noise, tremor).
        max_lateral_speed: Largest sideways speed of the compliance centre, m/s.
        max_angular_speed: Largest angular speed, rad/s.
        filter_time_constant: Low-pass of the wrench the force regulation and the sideways yield read, s
            (short: the contact is stiff, and lag in that loop makes it ring).
        detect_time_constant: Low-pass of the wrench for telling contact, tracking the hand and the
            couple, s (longer: the load cells' noise through G is several N and N·m a sample).
        hand_time_constant: Low-pass of the hand's push while contact-free, s.
        contact_hold_time: After a contact the insertion stays regulated this long, s: a pin sliding
            on a chamfer touches and lets go many times a second, and meeting it again at the
            free insertion speed would strike it.
        hand_free_time: The hand's push is tracked only once the wrench has been contact-free this
            long, s: an axial contact force has a moment about the handle only through the lever
            from the handle's line to the pins', and may read as free for a sample or two.
        jam_time: In contact and pushed this long with less than ``jam_progress`` of insertion: jammed, s.
        jam_progress: Insertion that counts as progress, m.
        max_acceleration: The set-point's acceleration limit while docking, m/s^2.
        max_angular_acceleration: The same for rotation, rad/s^2.
    """

    enabled: bool = False
    contact_force_limit: float = number(150.0, gt=0.0, le=1e5, unit="N")
    contact_force_target: float = number(60.0, gt=0.0, le=1e5, unit="N")
    contact_threshold: float = number(15.0, gt=0.0, le=1e4, unit="N")
    contact_moment_threshold: float = number(6.0, gt=0.0, le=1e4, unit="N m")
    push_threshold: float = number(30.0, gt=0.0, le=1e4, unit="N")
    insertion_speed: float = number(0.002, gt=0.0, le=0.1, unit="m/s")
    contact_speed: float = number(0.001, gt=0.0, le=0.1, unit="m/s")
    insertion_gain: float = number(3.0e-5, gt=0.0, le=1.0, unit="m/s per N")
    lateral_gain: float = number(3.0e-5, gt=0.0, le=1.0, unit="m/s per N")
    rotation_gain: float = number(2.0e-2, gt=0.0, le=10.0, unit="rad/s per N m")
    roll_gain: float = number(1.0e-3, gt=0.0, le=10.0, unit="rad/s per N m")
    couple_deadband: float = number(2.5, ge=0.0, le=1e3, unit="N m")
    max_lateral_speed: float = number(0.001, gt=0.0, le=0.1, unit="m/s")
    max_angular_speed: float = number(0.005, gt=0.0, le=1.0, unit="rad/s")
    filter_time_constant: float = number(0.005, ge=0.0, le=1.0, unit="s")
    detect_time_constant: float = number(0.03, ge=0.0, le=1.0, unit="s")
    hand_time_constant: float = number(0.5, gt=0.0, le=10.0, unit="s")
    hand_free_time: float = number(1.0, ge=0.0, le=60.0, unit="s")
    contact_hold_time: float = number(0.5, ge=0.0, le=60.0, unit="s")
    jam_time: float = number(1.5, gt=0.0, le=600.0, unit="s")
    jam_progress: float = number(2.0e-4, gt=0.0, le=0.1, unit="m")
    max_acceleration: float = number(0.2, gt=0.0, le=100.0, unit="m/s^2")
    max_angular_acceleration: float = number(0.05, gt=0.0, le=200.0, unit="rad/s^2")

    def validate(self) -> None:
        """Raise ValueError naming the field when the numbers contradict each other."""
        if not self.contact_force_target < self.contact_force_limit:
            raise ValueError(
                f"contact_force_target ({self.contact_force_target!r} N) must be below contact_force_limit"
                f" ({self.contact_force_limit!r} N)"
            )
        if not self.contact_threshold < self.contact_force_target:
            raise ValueError(
                f"contact_threshold ({self.contact_threshold!r} N) must be below contact_force_target"
                f" ({self.contact_force_target!r} N)"
            )


@dataclass(frozen=True)
class DockingGeometry:
    """Where things are on the component, in P: the insertion axis, the compliance centre, the handle."""

    axis: np.ndarray
    centre: np.ndarray
    handle: np.ndarray

    @classmethod
    def of(cls, fixture, handle) -> "DockingGeometry":
        """From a ``MatingFixture`` (the pins) and the handle point (m, in P)."""
        a = fixture.axis
        tips = np.asarray(fixture.pins, dtype=float) + fixture.pin_length * a
        return cls(a, tips.mean(axis=0), np.asarray(handle, dtype=float))


def initial_state() -> np.ndarray:
    s = np.zeros(STATE_SIZE)
    s[STATE_SINCE_CONTACT] = math.inf
    return s


def split_wrench(wrench, push: float, geometry: DockingGeometry):
    """The contact's part of a wrench, the hand's push along the axis taken as ``push``.

    Returns:
        (F_c, M_c): the contact force (N, in P) and its couple about the compliance centre (N·m, in P).
    """
    w = np.asarray(wrench, dtype=float)
    a, c, h = geometry.axis, geometry.centre, geometry.handle
    F_c = w[:3] - push * a
    M_c = w[3:] - np.cross(h, push * a) - np.cross(c, F_c)
    return F_c, M_c


def contact_free(wrench, geometry: DockingGeometry, config: DockingConfig) -> bool:
    """True when the wrench is a force along the axis through the handle, to within the thresholds."""
    w = np.asarray(wrench, dtype=float)
    F, a = w[:3], geometry.axis
    across = F - (F @ a) * a
    about_handle = w[3:] - np.cross(geometry.handle, F)
    return bool(
        np.linalg.norm(across) < config.contact_threshold
        and np.linalg.norm(about_handle) < config.contact_moment_threshold
    )


def _low_pass(previous, sample, tau: float, dt: float, started: bool) -> np.ndarray:
    if not started or tau == 0.0:
        return sample.copy()
    return previous + (-math.expm1(-dt / tau)) * (sample - previous)


def _cap(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


def _track_push(s, axial: float, free: bool, null: bool, started: bool, config: DockingConfig, dt: float) -> bool:
    """Update the hand's push estimate, the free and null timers and the touched flag in ``s``; returns ``free``.

    ``free`` comes in as the slow wrench's line of action says, and goes out false also when the axial
    force falls short of the push.
    """
    s[STATE_NULL_TIME] = s[STATE_NULL_TIME] + dt if null else 0.0
    # An axial force falling short of the push is a contact (the pins meeting the chamfers or a bore's
    # end along the axis), even while its line is too near the hand's to tell by the moment. Without
    # this the hand's estimate would follow the axial force down, and the push it misses reads as a
    # couple about the compliance centre ((c - h) x a per newton), which turns the pins. A hand easing
    # off by the threshold within its time constant reads as contact too: the law slows, the safe side.
    if started and not null and s[STATE_PUSH] - axial > config.contact_threshold:
        free = False
    s[STATE_FREE_TIME] = s[STATE_FREE_TIME] + dt if free else 0.0
    if not started or s[STATE_NULL_TIME] >= config.hand_free_time:
        s[STATE_PUSH] = s[STATE_HAND_AXIAL] = axial
        s[STATE_TOUCHED] = 0.0
    else:
        s[STATE_HAND_AXIAL] += (-math.expm1(-dt / config.hand_time_constant)) * (axial - s[STATE_HAND_AXIAL])
        if s[STATE_TOUCHED] < 0.5:
            if free and axial > s[STATE_PUSH]:
                # More force along the axis through the handle than the push is the hand's (a contact
                # never pulls the pins in): the estimate follows a push building up at once. Left to the
                # slow tracking, a push gathering read as a contact pulling the pins in, with the couple
                # (c - h) x a per newton of it, and the compliance tilted the component in free space.
                s[STATE_PUSH] = axial
            elif free and s[STATE_FREE_TIME] >= config.hand_free_time:
                # A hand easing off is followed down at its own time constant, never below the axial
                # force itself (the slow estimate still lags a push that has just built up).
                s[STATE_PUSH] = max(s[STATE_HAND_AXIAL], axial)
        else:
            # Once the pins have touched, a contact may resist along the axis unseen (sliding friction
            # has no moment about the handle but through the lever between the lines): the push is held,
            # and raised only by evidence, since a contact never pulls the pins in (F.a <= the push).
            s[STATE_PUSH] = max(s[STATE_PUSH], s[STATE_HAND_AXIAL])
    s[STATE_STARTED] = 1.0
    return free


def _axial_speed(config: DockingConfig, force: float, in_contact: bool, pushing: bool, pulling: bool, regulated: bool):
    """The insertion speed asked for: the push asks, the contact force regulates."""
    # Back (at most at the contact speed) only past the relief level halfway to the limit: between the
    # target and it the insertion holds, since a push easing off when the pins are home reads as contact
    # too, and must not pull them out.
    relief = 0.5 * (config.contact_force_target + config.contact_force_limit)
    if pulling or force > config.contact_force_limit:
        return -config.insertion_speed
    if in_contact and force > relief:
        return max(-config.contact_speed, config.insertion_gain * (config.contact_force_target - force))
    if pushing and regulated:
        # Slower as the contact force nears the target, and no further past it.
        return max(0.0, min(config.contact_speed, config.insertion_gain * (config.contact_force_target - force)))
    if pushing:
        return config.insertion_speed
    return 0.0


def _track_jam(s, in_contact: bool, pushing: bool, pulling: bool, free: bool, config: DockingConfig, dt: float):
    """Update the jam flag and its stall timer in ``s``: in contact and pushed without progress."""
    if s[STATE_JAMMED] > 0.5:
        if pulling or (free and not pushing):
            s[STATE_JAMMED] = 0.0
            s[STATE_STALL] = 0.0
            s[STATE_TRAVEL_MARK] = s[STATE_TRAVEL]
    elif in_contact and pushing:
        if s[STATE_TRAVEL] - s[STATE_TRAVEL_MARK] >= config.jam_progress:
            s[STATE_STALL] = 0.0
            s[STATE_TRAVEL_MARK] = s[STATE_TRAVEL]
        else:
            s[STATE_STALL] += dt
            if s[STATE_STALL] >= config.jam_time:
                s[STATE_JAMMED] = 1.0
    else:
        s[STATE_STALL] = 0.0
        s[STATE_TRAVEL_MARK] = s[STATE_TRAVEL]


def _compliance(F_c, M_c, a, config: DockingConfig):
    """(sideways speed of the compliance centre, angular speed) of the remote centre of compliance, in P."""
    across = F_c - (F_c @ a) * a
    v_lateral = _cap(config.lateral_gain * across, config.max_lateral_speed)
    couple = float(np.linalg.norm(M_c))
    excess = max(0.0, couple - config.couple_deadband)
    omega = np.zeros(3)
    if excess:
        past = M_c * (excess / couple)
        roll = (past @ a) * a
        omega = _cap(config.rotation_gain * (past - roll) + config.roll_gain * roll, config.max_angular_speed)
    return v_lateral, omega


def docking_step(state, wrench, pose, geometry: DockingGeometry, config: DockingConfig, dt: float):
    """One period of the docking law.

    Args:
        state: The law's state (``STATE_SIZE``; ``initial_state()`` at first).
        wrench: The compensated wrench [F; M] at o1, in P (N, N·m), this sample.
        pose: The platform's pose (6,), for the frame of the velocity asked for.
        geometry: Axis, compliance centre and handle, in P.
        config: Gains, thresholds and limits.
        dt: The period, s.

    Returns:
        (new state, twist [v of the compliance centre; omega] in B (6,), status (``STATUS_SIZE``)). A non-finite
        wrench or pose asks for rest and leaves the state alone.
    """
    s = np.array(state, dtype=float)
    w = np.asarray(wrench, dtype=float)
    q = np.asarray(pose, dtype=float)
    status = np.zeros(STATUS_SIZE)
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(q))):
        status[STATUS_JAMMED] = s[STATE_JAMMED]
        status[STATUS_TRAVEL] = s[STATE_TRAVEL]
        return s, np.zeros(6), status
    started = s[STATE_STARTED] > 0.5
    fast = _low_pass(s[STATE_WRENCH], w, config.filter_time_constant, dt, started)
    slow = _low_pass(s[STATE_SLOW], w, config.detect_time_constant, dt, started)
    s[STATE_WRENCH], s[STATE_SLOW] = fast, slow
    a = geometry.axis
    axial = float(slow[:3] @ a)
    free = hand_only = contact_free(slow, geometry, config)
    # Nothing at all (no force past the threshold, no moment about the handle) for ``hand_free_time``:
    # the hand has let go and nothing touches; the push is what is left, and a new push is tracked
    # afresh. (Not at once: a contact may balance the push for a sample or two.)
    null = free and abs(axial) < config.contact_threshold
    free = _track_push(s, axial, free, null, started, config, dt)
    push = float(s[STATE_PUSH])
    F_c, _ = split_wrench(fast, push, geometry)
    F_slow, M_c = split_wrench(slow, push, geometry)
    force = float(np.linalg.norm(F_c))
    # An axial contact has a moment about the handle only through the lever between the handle's
    # line and the pins': it shows first as the push falling short of the hand's. Told on the slower
    # filter: the fast one holds a sample's noise (14 N along z of P), which would switch the
    # compliance on in free space, and the motion it makes shakes the estimate further. Along the
    # axis, though, the noise is a few newtons (the legs stand across it), and a first touch at the
    # insertion speed builds several newtons a millisecond: the fast filter's axial shortfall tells it
    # a period or two before the slow filter would.
    in_contact = (
        not free
        or float(np.linalg.norm(F_slow)) > config.contact_threshold
        or -float(F_c @ a) > config.contact_threshold
    )
    if not free and push > config.push_threshold:
        # The pins touched: a force across the axis, a moment about the handle, or the axial force
        # short of the push (not the fast filter's shortfall alone, which may be a sample's noise).
        s[STATE_TOUCHED] = 1.0
    s[STATE_SINCE_CONTACT] = 0.0 if in_contact else s[STATE_SINCE_CONTACT] + dt
    regulated = s[STATE_SINCE_CONTACT] < config.contact_hold_time
    pushing = push > config.push_threshold and axial > 0.0
    pulling = axial < -config.push_threshold
    if pulling:
        s[STATE_TOUCHED] = 0.0  # pulled back: the push is tracked afresh
        if hand_only:
            # A pull through the handle's line (no contact's moment about the handle, nothing across):
            # the hand's, and the push is tracked from it, so that a push after it is not read as a
            # contact short of the old one. (A contact out-pushing the hand at the pins keeps it.)
            s[STATE_PUSH] = axial

    v_axial = _axial_speed(config, force, in_contact, pushing, pulling, regulated)
    _track_jam(s, in_contact, pushing, pulling, free, config, dt)
    if s[STATE_JAMMED] > 0.5 and not pulling:
        # Jammed: never forwards; back off until the parts are unloaded, then hold.
        v_axial = -config.contact_speed if force > config.contact_threshold else min(v_axial, 0.0)
    s[STATE_TRAVEL] += v_axial * dt

    # Across the axis and in rotation: a remote centre of compliance at c.
    v_lateral, omega = _compliance(F_c, M_c, a, config) if in_contact else (np.zeros(3), np.zeros(3))
    v_centre = v_axial * a + v_lateral
    R = rotation_matrix(q[3:])
    twist = np.concatenate([R @ v_centre, R @ omega])

    status[STATUS_IN_CONTACT] = float(in_contact)
    status[STATUS_CONTACT_FORCE] = force
    status[STATUS_CONTACT_COUPLE] = float(np.linalg.norm(M_c))
    status[STATUS_PUSH] = push
    status[STATUS_JAMMED] = s[STATE_JAMMED]
    status[STATUS_LIMIT] = float(force > config.contact_force_limit)
    status[STATUS_TRAVEL] = s[STATE_TRAVEL]
    status[STATUS_INSERTION_SPEED] = v_axial
    return s, twist, status
