"""Layout of the station's ``station_status`` output, shared by the simulated and the hardware station.

Both stations have it, so a diagram is wired the same way on either. The
simulated station's is a constant (``SIMULATED_STATION_STATUS``: fresh, never
stopped); the hardware station's comes from its watchdog
(``spft_drake.hardware.watchdog.StatusWatchdog``). The alignment controller
obeys it (``station_ok``): anything but OK puts it into a protective stop.

Plain numbers, no Drake: importing this module costs nothing.
"""

import numpy as np

#: 1.0: the machine's newest status arrived within the watchdog's max age, in sequence.
STATION_STATUS_FRESH = 0
#: 1.0: no new status for ``max_status_age`` or longer (dropped or delayed messages, or none yet).
STATION_STATUS_STALE = 1
#: 1.0: the newest status skipped sequence numbers (more than ``max_sequence_skip``) or went back.
STATION_STATUS_SEQUENCE_GAP = 2
#: 1.0: a limb is flagged (fault, or another flag the watchdog stops on) or a reading is not finite.
STATION_STATUS_FAULT = 3
#: 1.0: the machine reports it is in its own protective stop (holds position, ignores commands).
STATION_STATUS_PROTECTIVE_STOP = 4
#: Times the station went from OK to not OK since the start; never decreases, so a reader
#: that samples less often than the watchdog still sees a short trip.
STATION_STATUS_TRIPS = 5
#: 1.0: the machine's time stamp went back, or drifted from the statuses' arrival by more than
#: ``max_clock_skew`` (appended after the original six, whose indices are unchanged).
STATION_STATUS_CLOCK = 6
STATION_STATUS_SIZE = 7

#: What the simulated station reports: always fresh, never a fault or a stop.
SIMULATED_STATION_STATUS = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])

#: Names of the status entries, in order (for logs and summaries).
STATION_STATUS_NAMES = ("fresh", "stale", "sequence_gap", "fault", "protective_stop", "trips", "clock")


def station_ok(status) -> bool:
    """Whether a ``station_status`` vector lets the controller move: fresh, no fault, no stop, a sane clock."""
    return (
        status[STATION_STATUS_FRESH] > 0.5
        and not status[STATION_STATUS_FAULT] > 0.5
        and not status[STATION_STATUS_PROTECTIVE_STOP] > 0.5
        and not status[STATION_STATUS_CLOCK] > 0.5
    )


def describe_station_status(status) -> str:
    """One phrase saying why a status is not OK (``"ok"`` when it is), for progress lines."""
    reasons = [
        name
        for name, index in (
            ("stale", STATION_STATUS_STALE),
            ("sequence gap", STATION_STATUS_SEQUENCE_GAP),
            ("limb fault", STATION_STATUS_FAULT),
            ("machine in protective stop", STATION_STATUS_PROTECTIVE_STOP),
            ("machine clock went back or drifted", STATION_STATUS_CLOCK),
        )
        if status[index] > 0.5
    ]
    if not reasons and not status[STATION_STATUS_FRESH] > 0.5:
        reasons.append("not fresh")
    return ", ".join(reasons) or "ok"
