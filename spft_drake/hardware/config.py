"""Settings of the machine link: LCM bus, channels, watchdog, fake hardware (``driver:`` in a scenario).

Loaded with ``yaml_load_typed`` as part of ``AlignmentScenario`` (so no
``from __future__ import annotations`` here, and the dataclasses are
mutable). The defaults are those of ``diagrams/alignment_hardware.yaml``.
"""

import dataclasses
import math

from pydrake.lcm import DrakeLcmParams

from spft_drake.schema import choice, integer, number

#: LCM's own default bus, kept on this host (ttl=0).
DEFAULT_LCM_URL = "udpm://239.255.76.67:7667?ttl=0"
#: Channel of ``spft_lcm.stewart_status`` (machine -> diagram).
DEFAULT_STATUS_CHANNEL = "SPFT_STATUS"
#: Channel of ``spft_lcm.stewart_command`` (diagram -> machine).
DEFAULT_COMMAND_CHANNEL = "SPFT_COMMAND"
#: Names accepted in ``stop_on_limb_flags`` -> bit of ``stewart_status.limb_flags``.
LIMB_FLAG_BITS = {"saturated": 1, "end_stop": 2, "fault": 4}


def _default_lcm() -> DrakeLcmParams:
    return DrakeLcmParams(lcm_url=DEFAULT_LCM_URL)


@dataclasses.dataclass
class WatchdogConfig:
    """When the hardware station stops trusting the machine's status.

    Attributes:
        max_status_age: The status is stale once no new message has come for
            this long, s (3 ms: three periods at 1 kHz).
        max_sequence_skip: Status messages that may go unseen between two the
            watchdog reads without it being a sequence gap. The subscriber
            keeps only the newest message, and a diagram or a network that
            lags a little delivers two or three at once; 2 tolerates that
            while the data is still within ``max_status_age`` of the last
            (at 1 kHz and 3 ms). 0 is strict: every sequence number must
            follow the last one read.
        stop_on_limb_flags: Limb flags (``saturated``, ``end_stop``,
            ``fault``) that count as a fault: a limb flagged so stops the
            controller. A saturated load cell's force is wrong, so the
            estimated wrench (and the intention) is too.
        settle_time: The link is established once the statuses have been
            fresh and faultless this long, s; until then the station reads
            NaN and reports not fresh, and nothing counts as a trip.
        max_clock_skew: The machine's time stamps may drift from the
            statuses' arrival (against their recent average, so a clock's
            ppm drift is followed) by at most this, s; a time stamp that
            goes back is a clock fault at once.
        clock_time_constant: Time constant of that average, s.
    """

    max_status_age: float = number(0.003, gt=0.0, le=10.0, unit="s")
    max_sequence_skip: int = integer(2, ge=0, le=100)
    stop_on_limb_flags: list[str] = choice(["fault", "saturated"], tuple(LIMB_FLAG_BITS), many=True)
    settle_time: float = number(0.1, ge=0.0, le=60.0, unit="s")
    max_clock_skew: float = number(0.01, gt=0.0, le=60.0, unit="s")
    clock_time_constant: float = number(10.0, gt=0.0, le=1e5, unit="s")

    def flag_mask(self) -> int:
        """The ``limb_flags`` bits that count as a fault."""
        return sum(LIMB_FLAG_BITS[name] for name in set(self.stop_on_limb_flags))

    def validate(self, period: float) -> None:
        """Raises ValueError naming the bad field (``period``: the status period, s)."""
        if not (math.isfinite(self.max_status_age) and self.max_status_age >= period):
            raise ValueError(
                f"max_status_age must be at least one status period ({period:g} s), got {self.max_status_age!r}"
            )
        if isinstance(self.max_sequence_skip, bool) or not (0 <= self.max_sequence_skip <= 100):
            raise ValueError(f"max_sequence_skip must be an integer in 0..100, got {self.max_sequence_skip!r}")
        if not (math.isfinite(self.settle_time) and 0 <= self.settle_time <= 60):
            raise ValueError(f"settle_time must be 0..60 s, got {self.settle_time!r}")
        unknown = sorted(set(self.stop_on_limb_flags) - set(LIMB_FLAG_BITS))
        if unknown:
            raise ValueError(f"unknown limb flags {unknown}; accepted: {', '.join(LIMB_FLAG_BITS)}")


@dataclasses.dataclass
class FakeHardwareConfig:
    """How ``spft fake-hardware`` plays the machine (simulation only).

    Attributes:
        command_timeout: It holds position once no new command has come for
            this long, s, and while commands say ``enable: false``.
        load_cell_range: A load cell reading beyond +-this is flagged
            ``LIMB_SATURATED``, N.
    """

    command_timeout: float = number(0.003, gt=0.0, le=60.0, unit="s")
    load_cell_range: float = number(2.0e4, gt=0.0, le=1e7, unit="N")

    def validate(self, period: float) -> None:
        if not (math.isfinite(self.command_timeout) and self.command_timeout >= period):
            raise ValueError(
                f"command_timeout must be at least one period ({period:g} s), got {self.command_timeout!r}"
            )
        if not (math.isfinite(self.load_cell_range) and self.load_cell_range > 0):
            raise ValueError(f"load_cell_range must be a positive number of N, got {self.load_cell_range!r}")


@dataclasses.dataclass
class StewartDriverConfig:
    """The link to the machine: used when the scenario says ``hardware: true``, and by the fake hardware.

    Attributes:
        lcm: The LCM bus (Drake's ``DrakeLcmParams``: ``lcm_url``,
            ``channel_suffix``); ``memq://`` keeps everything in one process.
        status_channel: Channel of ``spft_lcm.stewart_status``.
        command_channel: Channel of ``spft_lcm.stewart_command``.
        watchdog: When the status is no longer trusted.
        fake_hardware: How the fake hardware behaves.
    """

    lcm: DrakeLcmParams = dataclasses.field(default_factory=_default_lcm)
    status_channel: str = DEFAULT_STATUS_CHANNEL
    command_channel: str = DEFAULT_COMMAND_CHANNEL
    watchdog: WatchdogConfig = dataclasses.field(default_factory=WatchdogConfig)
    fake_hardware: FakeHardwareConfig = dataclasses.field(default_factory=FakeHardwareConfig)

    def validate(self, period: float) -> list[tuple[str, str]]:
        """Problems as (field, message) pairs, fields relative to ``driver`` (empty: none)."""
        problems = []
        for name in ("status_channel", "command_channel"):
            if not getattr(self, name):
                problems.append((name, "must be a non-empty channel name"))
        if self.status_channel and self.status_channel == self.command_channel:
            problems.append(("command_channel", "must differ from status_channel"))
        for name, part in (("watchdog", self.watchdog), ("fake_hardware", self.fake_hardware)):
            try:
                part.validate(period)
            except ValueError as e:
                problems.append((name, str(e)))
        return problems
