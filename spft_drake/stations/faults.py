"""Faults the simulated station can rehearse: scenario data (``station: {faults: [...]}``), simulation only.

Each ``FaultSpec`` changes what the station's sensors read (or, for a
shove, what load acts on the platform) from ``start`` for ``duration``
seconds (for ever when None). The truth ports stay true, so a run can
measure what the fault did. Kinds:

=================  ==========================================================
kind               effect
=================  ==========================================================
nan_reading        ``sensor`` (encoder or load_cell) of ``limb`` reads NaN
stuck_encoder      ``limb``'s encoder repeats its last reading before ``start``
encoder_jump       ``limb``'s encoder reads ``magnitude`` m more (and stays)
pose_offset        all six encoders read the lengths of the true pose plus
                   ``offset`` (m, rad): FK solves a consistent wrong pose
load_cell_spike    ``limb``'s load cell reads ``magnitude`` N more for one sample
load_cell_clip     ``limb``'s load cell clips silently at +-``magnitude`` N
load_cell_drift    ``limb``'s load cell drifts by ``magnitude`` N/s
shove              a force of ``magnitude`` N along ``direction`` (in B) at
                   ``point`` (in P) pushes the platform
status_drop        the machine goes silent (no new status arrives)
sequence_jump      the status sequence skips ``magnitude`` numbers (and stays so)
sequence_back      the status sequence goes back ``magnitude`` numbers (a restart)
sequence_repeat    statuses keep the sequence number of the one before ``start``
timestamp_back     the machine's time stamps go back ``magnitude`` s (and stay so)
timestamp_skew     the machine's clock runs ``magnitude`` s per s fast
limb_flag          the machine flags ``limb`` LIMB_FAULT
saturation_flag    the machine flags ``limb``'s load cell LIMB_SATURATED
=================  ==========================================================

The last eight are faults of the machine link: only the fake hardware plays
them (``spft fake-hardware``, ``spft simulate --hardware --in-process``); a
simulated station without it refuses them.

``SensorFaults`` applies them, sample by sample, inside the station's one
Python system (``stations.readout.StewartPlantIO``); with no faults it is
not called at all.
"""

import dataclasses
import math

import numpy as np

from spft_drake.schema import choice, integer, number, vector
from spft_drake.stations.contract import LIMB_FAULT, LIMB_SATURATED

#: Fault kinds of the simulated station (see the module docstring).
STATION_FAULT_KINDS = (
    "nan_reading",
    "stuck_encoder",
    "encoder_jump",
    "pose_offset",
    "load_cell_spike",
    "load_cell_clip",
    "load_cell_drift",
    "shove",
)
#: Fault kinds of the machine link, played by the fake hardware (``spft fake-hardware``, or
#: ``spft simulate --hardware --in-process``): what the machine's status messages carry.
LINK_FAULT_KINDS = (
    "status_drop",
    "sequence_jump",
    "sequence_back",
    "sequence_repeat",
    "timestamp_back",
    "timestamp_skew",
    "limb_flag",
    "saturation_flag",
)
FAULT_KINDS = STATION_FAULT_KINDS + LINK_FAULT_KINDS


@dataclasses.dataclass
class FaultSpec:
    """One fault to rehearse (see the module docstring for the kinds).

    Attributes:
        kind: What goes wrong.
        limb: Which limb, 1..6 (ignored by pose_offset and shove).
        start: When it starts, s of simulated time.
        duration: How long it lasts, s; None: to the end of the run.
        sensor: For nan_reading: ``encoder`` or ``load_cell``.
        magnitude: m (encoder_jump), N (load_cell_spike, load_cell_clip,
            shove), N/s (load_cell_drift), sequence numbers (sequence_jump,
            sequence_back), s (timestamp_back) or s/s (timestamp_skew).
        offset: For pose_offset: [x, y, z, alpha, beta, gamma] added to the
            true pose, m and rad.
        direction: For shove: the force's direction in B (normalised).
        point: For shove: where it acts, m, in P.
    """

    kind: str = choice("nan_reading", FAULT_KINDS)
    limb: int = integer(1, ge=1, le=6)
    start: float = number(0.0, ge=0.0, le=1e6, unit="s")
    duration: float | None = number(None, gt=0.0, le=1e6, unit="s", optional=True)
    sensor: str = choice("encoder", ("encoder", "load_cell"))
    magnitude: float = number(0.0, ge=-1e6, le=1e6)
    offset: list[float] = vector([0.0] * 6, length=6, ge=-1.0, le=1.0, unit="m, rad")
    direction: list[float] = vector([1.0, 0.0, 0.0], length=3, ge=-1.0, le=1.0)
    point: list[float] = vector([0.4, 0.0, 0.35], length=3, ge=-5.0, le=5.0, unit="m")

    def active(self, t: float, slack: float = 1e-9) -> bool:
        """Whether it acts at time t."""
        return t >= self.start - slack and (self.duration is None or t < self.start + self.duration - slack)

    def problem(self) -> tuple[str, str] | None:
        """(field, message) when the fields do not make a fault of this kind, else None."""
        if self.kind == "load_cell_clip" and not self.magnitude > 0:
            return "magnitude", "a clip level must be a positive number of N"
        if self.kind == "shove" and not math.sqrt(sum(d * d for d in self.direction)) > 0:
            return "direction", "a shove needs a non-zero direction"
        if self.kind in ("sequence_jump", "sequence_back") and not (
            self.magnitude >= 1 and float(self.magnitude).is_integer()
        ):
            return "magnitude", "a number of sequence numbers must be a whole number >= 1"
        if self.kind in ("timestamp_back", "timestamp_skew") and not self.magnitude > 0:
            return "magnitude", "must be positive (s, or s per s)"
        return None

    @property
    def on_link(self) -> bool:
        """Whether the fake hardware plays it (a fault of the machine link)."""
        return self.kind in LINK_FAULT_KINDS


class LinkFaults:
    """Applies the link faults of a ``FaultSpec`` list to the fake machine's status messages.

    Args:
        faults: The faults (those not on the link are ignored).
        period: The status period, s.
    """

    def __init__(self, faults, period: float):
        self.faults = [f for f in faults if f.on_link]
        self._period = float(period)

    def message_fields(self, t: float, sequence: int, utime: float, flags: list[int]):
        """(sequence, time stamp s, flags) of the status message at t.

        A dropped status is played as one the receiver does not take as new:
        the sequence number and time stamp of the last one before the drop.
        """
        flags = list(flags)
        for f in self.faults:
            kind = f.kind
            if kind in ("sequence_jump", "sequence_back"):
                if t >= f.start - 1e-9:  # from then on, for good
                    sequence += int(f.magnitude) if kind == "sequence_jump" else -int(f.magnitude)
            elif kind == "timestamp_back":
                if t >= f.start - 1e-9:
                    utime -= f.magnitude
            elif kind == "timestamp_skew":
                if t >= f.start - 1e-9:
                    utime += f.magnitude * (t - f.start)
            elif f.active(t):
                last = round(f.start / self._period) - 1
                if kind == "status_drop":
                    sequence, utime = last, last * self._period
                elif kind == "sequence_repeat":
                    sequence = last
                elif kind == "limb_flag":
                    flags[f.limb - 1] |= LIMB_FAULT
                elif kind == "saturation_flag":
                    flags[f.limb - 1] |= LIMB_SATURATED
        return sequence, utime, flags


class SensorFaults:
    """Applies a station's ``FaultSpec`` list to each sample of readings (and the shove to the load).

    Args:
        faults: The faults.
        sample_period: The sensors' period, s (a spike lasts one sample).
        resolution: The encoder quantum, m (changed readings are quantised again).
        lengths_of_pose: ``q -> six limb lengths`` of the as-built machine
            (for pose_offset).
    """

    def __init__(self, faults, sample_period: float, resolution: float, lengths_of_pose):
        self.faults = list(faults)
        self._dt = float(sample_period)
        self._res = float(resolution)
        self._ik = lengths_of_pose
        self.has_shove = any(f.kind == "shove" for f in self.faults)

    def _quantise(self, x: float) -> float:
        return self._res * round(x / self._res) if self._res else x

    def apply(self, t: float, readings: list[float], previous: list[float], true_pose) -> None:
        """Change the twelve ``readings`` of the sample at time t in place.

        Args:
            t: The sample's time, s.
            readings: [six lengths, six forces] as the healthy sensors read them.
            previous: The readings of the sample before (what a stuck encoder repeats).
            true_pose: ``() -> q``, the true pose (called only by pose_offset).
        """
        for f in self.faults:
            if not f.active(t):
                continue
            i = f.limb - 1
            kind = f.kind
            if kind == "nan_reading":
                readings[i if f.sensor == "encoder" else 6 + i] = math.nan
            elif kind == "stuck_encoder":
                readings[i] = previous[i]
            elif kind == "encoder_jump":
                readings[i] = self._quantise(readings[i] + f.magnitude)
            elif kind == "pose_offset":
                q = np.asarray(true_pose(), dtype=float)
                shift = self._ik(q + np.asarray(f.offset)) - self._ik(q)
                for k in range(6):
                    readings[k] = self._quantise(readings[k] + float(shift[k]))
            elif kind == "load_cell_spike":
                if t < f.start + self._dt - 1e-9:
                    readings[6 + i] += f.magnitude
            elif kind == "load_cell_clip":
                readings[6 + i] = min(max(readings[6 + i], -f.magnitude), f.magnitude)
            elif kind == "load_cell_drift":
                readings[6 + i] += f.magnitude * (t - f.start)

    def shoves(self, t: float) -> list[np.ndarray]:
        """The shoves acting at t, each an ``external_wrench`` [F_B, M_B, p_PoQ_P]."""
        out = []
        for f in self.faults:
            if f.kind == "shove" and f.active(t):
                d = np.asarray(f.direction, dtype=float)
                out.append(np.r_[f.magnitude * d / np.linalg.norm(d), np.zeros(3), np.asarray(f.point, dtype=float)])
        return out
