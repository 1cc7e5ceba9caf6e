"""What crosses the machine link, recorded as received: a limb log of the statuses and an LCM log of the bus.

``BusRecorder`` subscribes to the status and command channels of a
``DrakeLcmInterface`` through its ``hardware.bus.Receiver`` (beside the
diagram's own subscribers: the bus hands every message to each; the machine
link pumps it every tick, ``spft fake-hardware`` every step) and keeps every
message as it arrived. At the end it writes

- ``limb_log.csv``: one row per status message, in the format the offline
  CLI reads (``logio``'s LCM columns: ``t`` is the machine's ``utime``,
  ``lcm_time`` the arrival on this host's clock, then the sequence numbers,
  protective stop and limb flags); a status that does not decode is a row
  with no readings, as ``spft estimate`` treats a garbled event of an LCM log;
- ``bus.lcm``: both channels in ``lcm-logger``'s file format (``lcm.EventLog``),
  which ``spft estimate`` and ``spft calibrate`` read directly, as they
  would a log taken with ``lcm-logger`` on the real machine.

Both files are written whole, by a rename.
"""

import os
import time
from pathlib import Path

from spft_drake.fileio import atomic_output
from spft_drake.hardware.bus import receiver
from spft_drake.hardware.lcmtypes.spft_lcm import stewart_status
from spft_drake.logio import LimbLog, StatusRows, write_log


class BusRecorder:
    """Every message on the status (and command) channel, as received; see the module docstring."""

    def __init__(self, lcm, status_channel: str, command_channel: str | None = None):
        self.status_channel = status_channel
        self._events: list[tuple[int, str, bytes]] = []
        # Through the bus's one Receiver (pumped by the machine link): every message, not one per pump.
        bus = self._receiver = receiver(lcm)
        bus.subscribe(status_channel, lambda data: self._on(status_channel, data))
        if command_channel:
            bus.subscribe(command_channel, lambda data: self._on(command_channel, data))

    def pump(self) -> None:
        """Take what came since the last pump (where no machine link pumps the bus)."""
        self._receiver.pump()

    def _on(self, channel: str, data: bytes) -> None:
        self._events.append((int(time.time() * 1e6), channel, bytes(data)))

    @property
    def events(self) -> list[tuple[int, str, bytes]]:
        """Every message kept so far: (arrival on this host's clock, us; channel; bytes)."""
        return self._events

    @property
    def statuses(self) -> int:
        """Status messages received so far."""
        return sum(1 for _, channel, _ in self._events if channel == self.status_channel)

    def limb_log(self, path: str = "") -> LimbLog:
        """The statuses as a limb log, as ``write_limb_log`` writes it (a status that does not decode: NaN)."""
        rows = StatusRows(str(path))
        for number, (utime, channel, data) in enumerate(self._events):
            if channel != self.status_channel:
                continue
            try:
                msg = stewart_status.decode(data)
            except Exception:  # lcm-gen raises ValueError (fingerprint), struct.error (short), ...
                msg = None
            rows.add(msg, event_number=number, logger_utime=utime)
        return rows.take(True, self.status_channel)

    def write_limb_log(self, path: Path) -> Path:
        """The statuses as a limb log (CSV or Parquet by the name)."""
        log = self.limb_log(str(path))
        write_log(path, log.t, log.lengths, log.forces, log.extra)
        return path

    def write_lcm_log(self, path: Path) -> Path:
        """Every message in ``lcm-logger``'s file format."""
        return write_bus_log(path, [self])


def write_bus_log(path: Path, recorders) -> Path:
    """Every message the ``recorders`` kept (several machines' channels: one log), in arrival order, in
    ``lcm-logger``'s file format."""
    import lcm

    path = Path(path)
    events = sorted((event for recorder in recorders for event in recorder.events), key=lambda e: e[0])
    with atomic_output(path) as tmp:
        os.unlink(tmp)  # EventLog creates the file itself
        log = lcm.EventLog(tmp, "w", overwrite=True)
        try:
            for utime, channel, data in events:
                log.write_event(utime, channel, data)
        finally:
            log.close()
    return path
