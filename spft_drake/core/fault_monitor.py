"""The fault monitor's maths: could a healthy machine have read this? (plain Python, no Drake)

``FaultChecker.check`` looks at a batch of consecutive sensor samples (each
the six encoder lengths, the six load-cell forces and the six limb-length
commands the legs were following) plus, once per batch, the FK status, the
compensated external wrench, the station's status and whether the loop is
at rest and idle. It returns the first cause it finds, with the limb and the
value, and the memory to carry to the next batch. One call per batch, so a
system that sees its 1 kHz samples five at a time (``systems.fault_monitor``
behind a C++ sample window) runs one Python call per 5 ms and still sees
every sample: a single-sample spike, a NaN, the first sample of a stuck
encoder. ``FaultChecker.check_window`` is the same check with its
per-sample part compiled (``core.fault_kernel``), on the window as the
system reads it.

Checks, per sample and limb (load cell first: a wrong force also makes the
encoder check's sag term wrong):

- ``encoder_nonfinite`` / ``load_cell_nonfinite``: a reading is NaN or inf.
- ``encoder_rate``: a length changed between two samples by more than the
  limb can move in one sample (``max_limb_speed`` dt, two quanta, noise).
- ``encoder_tracking``: a length is further from where the legs' servo puts
  it than quantisation allows. A leg follows its command ``command_lag``
  samples late and sags by its force over the servo stiffness, so a healthy
  reading is ``c[j - lag] + f / kp`` to within half a quantum and a few
  micrometres (measured on the simulated station: 28.8 um worst case at
  0.05 mm resolution, moving at calibration speed); the tolerance is half a
  quantum, ``tracking_margin``, the noise, the command's travel over one
  sample either side of the lag, and the sag's change while the force
  changes (a shove moves the forces at once, the legs over the lag). The
  sag is the measured force's: a load cell offset by more than about
  400 N (20 um of sag at kp = 2e7 N/m) makes its encoder fail this check.
  A stuck, jumping or offset encoder, or a consistent pose offset (all
  six), ends here or in ``encoder_rate``.
- ``encoder_stuck``: that, on a reading that has not changed since before
  the last sample that tracked (named so, since it says more).
- ``load_cell_saturated``: ``|f| >= (1 - saturation_margin)`` x the rated range.
- ``load_cell_step``: a force changed between two samples by more than
  ``load_cell_step_limit`` (a spike; a real load on the legs changes slower).
- ``limb_overforce``: ``|f|`` beyond the limb force limit (the rating).
- ``load_cell_flat``: a reading repeated exactly for ``flat_samples``
  samples, though the cell's noise moves every reading: a cell that clips
  silently below its rated range, or a frozen one (a saturated gauge
  repeats its last value).

Per batch:

- ``station_*``: the station reported a trip (its trip count rose): stale,
  sequence gap, a flagged limb, the machine's own stop.
- ``fk_failure``: FK did not solve the newest sample (or left a residual
  above an encoder quantum).
- ``wrench_overforce`` / ``torque_overforce``: the compensated wrench beyond
  ``force_limit_factor`` / ``torque_limit_factor`` times the intention's
  thresholds (a shove far beyond anything alignment needs). The torque is
  the moment about the operator point (``MonitorLimits.torque_point``),
  where the intention's torque threshold is applied: the twist a person
  gives, not a push's lever about o1 (a push at the handle carries ~0.5 m
  times its force there). The force is the same at any point. The machine's
  own loads, whatever their lever, are the limbs' (``limb_overforce``).
- ``load_cell_drift``: while the set-point is at rest and no push is
  intended, the low-passed compensated wrench is one that a single cell's
  error would explain (it lies along that cell's column of G, residual below
  ``drift_residual``) of more than ``drift_limit``: caught before it reaches
  the intention's thresholds and moves the platform on its own.
"""

import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core import fault_kernel
from spft_drake.core.fault_kernel import CMDS as _CMDS
from spft_drake.core.fault_kernel import FLAT as _FLAT
from spft_drake.core.fault_kernel import PREV_F as _PREV_F
from spft_drake.core.fault_kernel import PREV_L as _PREV_L
from spft_drake.core.fault_kernel import REF_L as _REF_L
from spft_drake.core.fault_kernel import SAMPLE_SIZE
from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.wrench import leg_directions_one, platform_joints
from spft_drake.schema import integer, number

#: Fault causes: code -> (name, what it means). Code 0 is "none".
FAULT_CAUSES = {
    1: ("encoder_nonfinite", "encoder reading not finite"),
    2: ("encoder_rate", "encoder reading jumped faster than the limb can move"),
    3: ("encoder_tracking", "encoder reading far from the commanded length"),
    4: ("encoder_stuck", "encoder reading stuck while its command moves"),
    5: ("fk_failure", "forward kinematics failed on the measured lengths"),
    6: ("load_cell_nonfinite", "load-cell reading not finite"),
    7: ("load_cell_saturated", "load cell at its rated range (saturated)"),
    8: ("load_cell_step", "load-cell reading changed faster than the legs allow (spike)"),
    9: ("load_cell_drift", "at rest, a wrench that one drifting load cell explains"),
    10: ("limb_overforce", "limb force beyond its limit"),
    11: ("wrench_overforce", "external force beyond the force limit"),
    12: ("torque_overforce", "external torque beyond the torque limit"),
    13: ("station_stale", "the machine's status went stale"),
    14: ("station_sequence_gap", "the machine's status skipped or repeated sequence numbers"),
    15: ("station_limb_flag", "the machine flagged a limb (fault or saturation) or sent a non-finite reading"),
    16: ("station_machine_stop", "the machine reported its own protective stop"),
    17: ("station_clock", "the machine's time stamps went back or drifted from their arrival"),
    18: ("load_cell_flat", "load-cell reading repeats exactly (clipped or stuck) though its noise should move it"),
}
#: Cause name -> code.
FAULT_CODES = {name: code for code, (name, _) in FAULT_CAUSES.items()}

#: Layout of a ``fault_status`` vector (``systems.fault_monitor``).
FAULT_STATUS_FAULTED = 0  # 1.0 while a fault is latched (until its cause has cleared and a re-enable)
FAULT_STATUS_CAUSE = 1  # FAULT_CAUSES code of the latched fault (0: none)
FAULT_STATUS_LIMB = 2  # its limb, 1..6 (0: not one limb's)
FAULT_STATUS_TIME = 3  # time of the sample that showed it, s (NaN: none)
FAULT_STATUS_VALUE = 4  # the value that tripped (m, N, N·m; see the cause)
FAULT_STATUS_ACTIVE = 5  # code of a cause present in this batch (0: none): a re-enable clears only at 0
FAULT_STATUS_COUNT = 6  # faults latched so far (never decreases)
FAULT_STATUS_ARMED = 7  # 1.0 once the monitor has seen a healthy machine (it checks from then on)
FAULT_STATUS_DETECTED = 8  # time of the check that latched it, s: the controller stops at that tick (NaN: none)
FAULT_STATUS_SIZE = 9


def describe_fault(cause: int, limb: int = 0, value: float = math.nan) -> str:
    """One phrase naming a fault, e.g. ``"load_cell_step on limb 3 (4012.5): load-cell reading ..."``."""
    name, meaning = FAULT_CAUSES.get(int(cause), (f"cause {int(cause)}", "unknown"))
    where = f" on limb {int(limb)}" if limb else ""
    what = f" ({value:.6g})" if math.isfinite(value) else ""
    return f"{name}{where}{what}: {meaning}"


@dataclass
class FaultMonitorConfig:
    """Limits of the fault monitor (``fault_monitor:`` in an alignment scenario).

    Attributes:
        enabled: Run the monitor (False: no checks; the station's own status
            still stops the controller).
        saturation_margin: A load cell within this fraction of its rated
            range (the platform file's ``ratings.load_cell_range``) counts as
            saturated.
        load_cell_step_limit: Largest change of a load-cell reading between
            two samples, N. The cells' noise changes a reading by ~7 N rms
            per sample and an operator's grip by ~60 N at once; 1 kN is a
            spike no load on these legs makes.
        limb_force_limit: Largest ``|limb force|``, N; None: the platform file's
            ``ratings.limb_force``.
        force_limit_factor: The compensated external force may reach this
            many times the intention's force threshold (4 x 60 N = 240 N by
            default; the simulated operator pushes up to 150 N).
        torque_limit_factor: The same for the torque (4 x 25 N·m = 100 N·m).
        drift_limit: A single cell's error that the at-rest check stops on,
            N (about half of what would move the platform: a cell error e
            gives a force of about e and a torque of about 0.45 m x e, against
            60 N and 25 N·m).
        drift_residual: The at-rest wrench counts as one cell's when the part
            of it off that cell's column of G is below this fraction.
        drift_time_constant: Low-pass of the compensated wrench for that
            check, s (the cells' noise then leaves ~2 N).
        drift_lever: Length that weighs torques against forces in the
            residual, m.
        command_lag: Samples a leg's reading lags its command by; None:
            ``1 + (kd / kp) / sample period`` from the multibody data (the
            sample pairs each reading with the command of the same tick, and
            a PD on position with zero desired rate trails a ramp by kd/kp),
            plus ``link_lag`` on the hardware path.
        link_lag: Samples the bus adds on the hardware path (command out,
            status back), for the derived ``command_lag`` (and a cooperative
            cell's dynamic compensation on machines, which takes the motion
            that much further back).
        tracking_margin: Added to every encoder tolerance, m.
        speed_margin: Factor on the fastest limb speed the commands ask for.
        flat_samples: A load-cell reading repeated exactly this many samples
            in a row is a fault (0: off). Only checked when the cells are
            noisy (``sensors.load_cell_noise_std`` > 0): a healthy noisy
            cell never repeats a reading twice. 5 (5 ms) keeps the latency
            within two 5 ms control periods wherever the checks fall.
        leg_stiffness: Servo stiffness of a leg, N/m (for the static sag
            ``|f|/kp``); None: the multibody data's ``leg.kp``.
    """

    enabled: bool = True
    saturation_margin: float = number(0.02, ge=0.0, lt=1.0)
    load_cell_step_limit: float = number(1000.0, gt=0.0, le=1e7, unit="N")
    limb_force_limit: float | None = number(None, gt=0.0, le=1e7, unit="N", optional=True)
    force_limit_factor: float = number(4.0, ge=1.0, le=1000.0)
    torque_limit_factor: float = number(4.0, ge=1.0, le=1000.0)
    drift_limit: float = number(25.0, gt=0.0, le=1e5, unit="N")
    drift_residual: float = number(0.25, gt=0.0, lt=1.0)
    drift_time_constant: float = number(0.1, gt=0.0, le=10.0, unit="s")
    drift_lever: float = number(0.3, gt=0.0, le=10.0, unit="m")
    command_lag: int | None = integer(None, ge=1, le=1000, optional=True)
    link_lag: int = integer(2, ge=0, le=1000)
    tracking_margin: float = number(2.0e-5, ge=0.0, le=0.1, unit="m")
    speed_margin: float = number(1.5, ge=1.0, le=100.0)
    flat_samples: int = integer(5, ge=0, le=100000)
    leg_stiffness: float | None = number(None, gt=0.0, le=1e12, unit="N/m", optional=True)


@dataclass(frozen=True)
class MonitorLimits:
    """The monitor's numbers for one machine and loop, derived once (``monitor_limits``); SI units.

    Attributes:
        sample_period: Sensor sample period, s.
        resolution: Encoder quantum, m (0: none).
        encoder_noise: Encoder noise std, m.
        max_limb_speed: Fastest a limb may move, m/s.
        leg_compliance: 1/kp, m/N (0: not modelled).
        command_lag: Samples the legs may lag their command by.
        tracking_margin: Added to the encoder tolerances, m.
        saturation_level: ``|f|`` at which a load cell counts as saturated, N.
        load_cell_step_limit: Largest per-sample change of a force, N.
        limb_force_limit: Largest ``|f|``, N.
        force_limit: Largest compensated ``|F|``, N.
        torque_limit: Largest compensated ``|M|`` about ``torque_point``, N·m.
        drift_limit, drift_residual, drift_lever: The at-rest single-cell check.
        drift_alpha: Weight of a new batch in its low-pass (check period / time constant).
        flat_samples: Repeats of a load-cell reading that are a fault (0: not checked).
        torque_point: Where the torque limit is evaluated, in P, m (the
            operator point; (0, 0, 0): o1).
    """

    sample_period: float
    resolution: float
    encoder_noise: float
    max_limb_speed: float
    leg_compliance: float
    command_lag: int
    tracking_margin: float
    saturation_level: float
    load_cell_step_limit: float
    limb_force_limit: float
    force_limit: float
    torque_limit: float
    drift_limit: float
    drift_residual: float
    drift_lever: float
    drift_alpha: float
    flat_samples: int = 0
    torque_point: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def rate_limit(self) -> float:
        """Largest change of an encoder reading between two samples, m."""
        return self.max_limb_speed * self.sample_period + 2.0 * self.resolution + 8.0 * self.encoder_noise

    def to_dict(self) -> dict:
        out = dict(vars(self))
        out["rate_limit"] = self.rate_limit
        return out


def max_limb_speed(geometry: PlatformGeometry, speed: float, angular_speed: float, reach: float = 0.0) -> float:
    """Bound on a limb's rate when the platform moves at most ``speed`` (m/s) and ``angular_speed`` (rad/s).

    ``speed`` is that of a point ``reach`` (m) from o1 that the platform
    turns about (o1 itself by default): a limb's joint is then at most
    ``|A_i| + reach`` from it.
    """
    lever = max(math.sqrt(sum(c * c for c in a)) for a in platform_joints(geometry))
    return speed + angular_speed * (lever + reach)


def monitor_limits(
    config: FaultMonitorConfig,
    geometry: PlatformGeometry,
    *,
    sample_period: float,
    check_period: float,
    resolution: float,
    encoder_noise: float,
    speeds: list[tuple[float, float]],
    force_threshold: float,
    torque_threshold: float,
    leg_stiffness: float | None,
    leg_damping: float = 0.0,
    hardware: bool = False,
    load_cell_noise: float = 0.0,
    torque_point=(0.0, 0.0, 0.0),
) -> MonitorLimits:
    """The monitor's numbers from its config, the machine and the loop.

    Args:
        config: The monitor's settings.
        geometry: The platform (its ``ratings`` and joints).
        sample_period: Sensor sample period, s.
        check_period: How often a batch is checked, s.
        resolution: Encoder quantum, m.
        encoder_noise: Encoder noise std, m.
        speeds: (speed m/s, angular speed rad/s) caps of everything that
            commands the legs (the controller, the calibration run), each
            optionally with a third number: how far from o1 the point whose
            speed is capped may lie (the controller's pivot), m.
        force_threshold, torque_threshold: The intention's thresholds.
        leg_stiffness: kp of a leg (N/m) when the config does not give one; None: no sag term.
        leg_damping: kd of a leg's servo (N s/m), for the derived lag.
        hardware: The hardware path (the bus adds ``link_lag`` to the derived lag).
        load_cell_noise: The cells' noise std, N (the flat-reading check needs some).
        torque_point: Where the torque limit is evaluated, in P, m (the operator point).
    """
    kp = config.leg_stiffness if config.leg_stiffness is not None else leg_stiffness
    ratings = geometry.ratings
    lag = config.command_lag
    if lag is None:
        lag = 1 + (round(leg_damping / kp / sample_period) if kp else 0) + (config.link_lag if hardware else 0)
    return MonitorLimits(
        sample_period=float(sample_period),
        resolution=float(resolution),
        encoder_noise=float(encoder_noise),
        max_limb_speed=config.speed_margin * max(max_limb_speed(geometry, *caps) for caps in speeds),
        leg_compliance=1.0 / kp if kp else 0.0,
        command_lag=int(lag),
        tracking_margin=float(config.tracking_margin),
        saturation_level=(1.0 - config.saturation_margin) * ratings.load_cell_range,
        load_cell_step_limit=float(config.load_cell_step_limit),
        limb_force_limit=float(config.limb_force_limit if config.limb_force_limit is not None else ratings.limb_force),
        force_limit=config.force_limit_factor * force_threshold,
        torque_limit=config.torque_limit_factor * torque_threshold,
        drift_limit=float(config.drift_limit),
        drift_residual=float(config.drift_residual),
        drift_lever=float(config.drift_lever),
        drift_alpha=min(1.0, check_period / config.drift_time_constant),
        flat_samples=int(config.flat_samples) if load_cell_noise > 0 else 0,
        torque_point=tuple(float(c) for c in torque_point),
    )


# The checker's memory is a flat list of floats, kept by the system in its state: the last sample's
# lengths (_PREV_L) and forces (_PREV_F), per limb its reading at the last sample that tracked its
# command (_REF_L) and the samples in a row its force repeated (_FLAT), then (_CMDS) the last
# command_lag + 1 [command (6), force (6)] pairs, oldest first, and the low-passed wrench (6).


def _pairs_kept(limits: MonitorLimits) -> int:
    """[command, force] pairs before the current sample the tracking check needs: j - lag - 1 .. j - 1."""
    return limits.command_lag + 1


def memory_size(limits: MonitorLimits) -> int:
    """Floats of checker memory: samples before plus the low-passed wrench (6)."""
    return _CMDS + 12 * _pairs_kept(limits) + 6


@dataclass(frozen=True)
class Finding:
    """A cause found in a batch: code, limb (1..6, 0: none), value, index of the sample in the batch (-1: batch)."""

    cause: int
    limb: int
    value: float
    sample: int


def _base_tolerance(limits: MonitorLimits) -> float:
    """The tracking check's tolerance before the command's travel and the sag's change, m."""
    return 0.5 * limits.resolution + limits.tracking_margin + 8.0 * limits.encoder_noise


class _First:
    """The first finding of a batch, as the checks call it (the later ones are not kept)."""

    def __init__(self):
        self.finding = None

    def __call__(self, cause, limb, value, sample):
        if self.finding is None:
            self.finding = Finding(cause, limb, float(value), sample)


class FaultChecker:
    """The checks of the module docstring for one machine (``monitor_limits``) and platform."""

    def __init__(self, limits: MonitorLimits, geometry: PlatformGeometry):
        self.limits = limits
        self._geometry = geometry
        self._wrench_at = _CMDS + 12 * _pairs_kept(limits)
        self.size = memory_size(limits)
        self._A = platform_joints(geometry)
        self._pairs = _pairs_kept(limits)
        # fault_kernel's limits, computed as _check_samples computes them.
        self._kernel_limits = fault_kernel.pack_limits(
            rate=limits.rate_limit,
            step=limits.load_cell_step_limit,
            compliance=limits.leg_compliance,
            saturation=limits.saturation_level,
            force_max=limits.limb_force_limit,
            flat_samples=limits.flat_samples,
            base_tolerance=_base_tolerance(limits),
        )

    def initial_memory(self) -> list[float]:
        memory = [math.nan] * self.size
        memory[_FLAT : _FLAT + 6] = [0.0] * 6
        return memory

    def check(
        self,
        samples: list[float],
        memory: list[float],
        *,
        fk_valid: bool = True,
        fk_residual: float = 0.0,
        wrench=None,
        pose=None,
        at_rest_idle: bool = False,
        station_cause: int = 0,
    ) -> tuple[Finding | None, list[float]]:
        """Check one batch.

        Args:
            samples: ``n * SAMPLE_SIZE`` floats, oldest sample first.
            memory: What the last call returned (``initial_memory()`` at first).
            fk_valid: FK solved the newest sample.
            fk_residual: That solve's residual, m (NaN: not known).
            wrench: The compensated external wrench [F; M] at o1, in P (None: not checked).
            pose: The FK pose (for the single-cell check; None: skip it).
            at_rest_idle: The set-point is at rest and no push is intended
                (the single-cell check runs only then).
            station_cause: A ``station_*`` code when the station reported a trip, else 0.

        Returns:
            (the first finding or None, the memory for the next call). The
            memory is updated whatever is found, so a fault that persists is
            found again next time (its cause is "active").
        """
        memory = list(memory)
        found = _First()
        if station_cause:
            found(station_cause, 0, math.nan, -1)
        self._check_samples(samples, memory, found)
        self._check_batch(memory, found, fk_valid, fk_residual, wrench, pose, at_rest_idle)
        return found.finding, memory

    def check_window(
        self,
        window,
        memory,
        *,
        fk_valid: bool = True,
        fk_residual: float = 0.0,
        wrench=None,
        pose=None,
        at_rest_idle: bool = False,
        station_cause: int = 0,
    ) -> tuple[Finding | None, list[float]]:
        """``check`` of the sample window as the system reads it (newest sample first), compiled per sample.

        The same checks, findings and memory as ``check`` on the window's
        samples oldest first (``core.fault_kernel``); the keywords are ``check``'s.
        """
        memory = np.array(memory, dtype=float)
        cause, limb, value, sample = fault_kernel.check_window(window, memory, self._pairs, self._kernel_limits)
        found = _First()
        if station_cause:
            found(station_cause, 0, math.nan, -1)
        if cause:
            found(cause, limb, value, sample)
        memory = memory.tolist()
        self._check_batch(memory, found, fk_valid, fk_residual, wrench, pose, at_rest_idle)
        return found.finding, memory

    def _check_batch(self, memory, found, fk_valid, fk_residual, wrench, pose, at_rest_idle) -> None:
        """The once-per-batch checks after the samples': FK, then the compensated wrench."""
        res = self.limits.resolution
        if not fk_valid:
            found(5, 0, math.nan, -1)
        elif math.isfinite(fk_residual) and res > 0.0 and fk_residual > res:
            found(5, 0, fk_residual, -1)
        if wrench is not None:
            self._check_wrench(wrench, memory, pose, at_rest_idle, found)

    def _check_samples(self, samples: list[float], memory: list[float], found) -> None:
        """The per-sample, per-limb checks of the encoders and load cells, oldest sample first; updates ``memory``."""
        lim = self.limits
        rate_limit, step_limit = lim.rate_limit, lim.load_cell_step_limit
        compliance = lim.leg_compliance
        sat, fmax, flat = lim.saturation_level, lim.limb_force_limit, lim.flat_samples
        base_tol = _base_tolerance(lim)
        # [c, f] of samples j - lag - 1 .. j - 1 before sample j; with sample j's appended, c[j - lag - 1],
        # c[j - lag], f[j - lag] and c[j - lag + 1] (lag >= 1) sit at offsets 0, 12, 18 and 24.
        history = memory[_CMDS : self._wrench_at]
        isfinite = math.isfinite
        n = len(samples) // SAMPLE_SIZE
        for j in range(n):
            s = samples[j * SAMPLE_SIZE : (j + 1) * SAMPLE_SIZE]
            history = history + s[12:18] + s[6:12]
            for i in range(6):
                l, f = s[i], s[6 + i]
                if not isfinite(l):
                    found(1, i + 1, l, j)
                    continue
                if not isfinite(f):
                    found(6, i + 1, f, j)
                    continue
                # The load cell first: a wrong force also makes a wrong sag below.
                if abs(f) >= sat:
                    found(7, i + 1, f, j)
                prev_f = memory[_PREV_F + i]
                if isfinite(prev_f) and abs(f - prev_f) > step_limit:
                    found(8, i + 1, f - prev_f, j)
                if flat:
                    repeats = memory[_FLAT + i] + 1.0 if f == prev_f else 0.0
                    memory[_FLAT + i] = repeats
                    if repeats >= flat:
                        found(18, i + 1, f, j)
                if abs(f) > fmax:
                    found(10, i + 1, f, j)
                prev_l = memory[_PREV_L + i]
                if isfinite(prev_l) and abs(l - prev_l) > rate_limit:
                    found(2, i + 1, l - prev_l, j)
                c0, c1, f1, c2 = history[i], history[12 + i], history[18 + i], history[24 + i]
                if isfinite(c0) and isfinite(c1) and isfinite(c2):
                    # Where the servo puts the leg: its command lag samples back, sagged by its force
                    # (by one between this force and the one then, while the force changes: a shove).
                    error = l - c1 - f * compliance
                    sagging = abs(f - f1) * compliance if isfinite(f1) else 0.0
                    if abs(error) > base_tol + abs(c2 - c0) + sagging:
                        # Stuck when the reading has not changed since it last tracked.
                        found(4 if l == memory[_REF_L + i] else 3, i + 1, error, j)
                    else:
                        memory[_REF_L + i] = l
            memory[_PREV_L : _PREV_L + 6] = s[0:6]
            memory[_PREV_F : _PREV_F + 6] = s[6:12]
            history = history[12:]
        memory[_CMDS : self._wrench_at] = history

    def _check_wrench(self, wrench, memory: list[float], pose, at_rest_idle: bool, found) -> None:
        """The compensated wrench against the force and torque limits, then the single-cell drift check."""
        lim = self.limits
        isfinite = math.isfinite
        w = [float(v) for v in wrench]
        if all(map(isfinite, w)):
            force = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
            # The moment about the torque point: M - p x F.
            px, py, pz = lim.torque_point
            mx = w[3] - (py * w[2] - pz * w[1])
            my = w[4] - (pz * w[0] - px * w[2])
            mz = w[5] - (px * w[1] - py * w[0])
            torque = math.sqrt(mx * mx + my * my + mz * mz)
            if force > lim.force_limit:
                found(11, 0, force, -1)
            if torque > lim.torque_limit:
                found(12, 0, torque, -1)
            self._drift(w, memory, pose, at_rest_idle, found)

    def _drift(self, w, memory, pose, at_rest_idle, found) -> None:
        """Low-pass the wrench; at rest and idle, does one cell's error explain it?"""
        lim = self.limits
        k = self._wrench_at
        ema = memory[k : k + 6]
        if not all(map(math.isfinite, ema)):
            ema = list(w)
        else:
            a = lim.drift_alpha
            ema = [e + a * (x - e) for e, x in zip(ema, w, strict=True)]
        memory[k : k + 6] = ema
        if not at_rest_idle or pose is None:
            return
        inv = 1.0 / lim.drift_lever
        weighted = [*ema[:3], *(m * inv for m in ema[3:])]
        norm2 = sum(x * x for x in weighted)
        # One cell's error e gives a weighted norm of at least |e| (its force part is a unit vector
        # times e): below (1 - residual) x the limit, no cell's error of more than the limit fits.
        floor = lim.drift_limit * (1.0 - lim.drift_residual)
        if norm2 < floor * floor:
            return
        best = None
        for i, (sx, sy, sz, _) in enumerate(leg_directions_one(self._geometry, pose)):
            ax, ay, az = self._A[i]
            g = [sx, sy, sz, (ay * sz - az * sy) * inv, (az * sx - ax * sz) * inv, (ax * sy - ay * sx) * inv]
            gg = sum(x * x for x in g)
            e = sum(x * y for x, y in zip(g, weighted, strict=True)) / gg
            residual2 = max(0.0, norm2 - e * e * gg)
            if best is None or residual2 < best[2]:
                best = (i, e, residual2)
        i, e, residual2 = best
        if abs(e) > lim.drift_limit and residual2 < lim.drift_residual**2 * norm2:
            found(9, i + 1, e, -1)
