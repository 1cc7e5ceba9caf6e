"""What the safety layer did in a run, from its logs: faults, protective stops, limits (for ``summary.json``).

``safety_summary`` reads the logged ``fault_status`` (the fault monitor's,
``systems.fault_monitor``), ``controller_status`` and ``pose_setpoint`` and
returns plain lists of dicts: every fault the monitor latched (time, cause,
limb, value, and, when the scenario injected faults, the latency from the
injected fault's start), every protective stop (start, when the set-point
was at rest again, the stop deceleration reached) and every limit the
set-point met. Used by ``spft simulate`` on both paths and by ``spft faults``.
"""

from __future__ import annotations

import math

import numpy as np

from spft_drake.core.fault_monitor import (
    FAULT_CAUSES,
    FAULT_STATUS_CAUSE,
    FAULT_STATUS_COUNT,
    FAULT_STATUS_DETECTED,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_LIMB,
    FAULT_STATUS_TIME,
    FAULT_STATUS_VALUE,
    describe_fault,
)
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_PROTECTIVE_STOP,
    CONTROLLER_STATUS_SPEED_LIMITED,
    CONTROLLER_STATUS_STROKE_LIMIT,
    CONTROLLER_STATUS_WORKSPACE_LIMIT,
)

#: Set-point speeds below these count as at rest (m/s, rad/s): far below an encoder count per second.
REST_SPEED = 1e-9


def fault_events(times, fault_status, injected=(), control_period: float | None = None) -> list[dict]:
    """Every fault the monitor latched, in order: ``time_s`` of the sample that showed it, ``detected_s`` of
    the check that latched it (the controller stops at that tick).

    Args:
        times: Log times (k,), s.
        fault_status: The logged ``fault_status`` (k, FAULT_STATUS_SIZE).
        injected: The scenario's injected faults (``FaultSpec``), to give
            each detection the latency from the latest injected start before it.
        control_period: The controller's period, s (latency in periods too).
    """
    events = []
    if len(times) == 0:
        return events
    count = np.asarray(fault_status)[:, FAULT_STATUS_COUNT]
    previous = 0.0
    starts = sorted(f.start for f in injected)
    for k in np.flatnonzero(np.diff(np.r_[0.0, count]) > 0):
        row = fault_status[k]
        cause, limb, value = int(row[FAULT_STATUS_CAUSE]), int(row[FAULT_STATUS_LIMB]), float(row[FAULT_STATUS_VALUE])
        event = {
            "time_s": float(row[FAULT_STATUS_TIME]),
            "detected_s": float(row[FAULT_STATUS_DETECTED]),
            "reported_s": float(times[k]),
            "cause": FAULT_CAUSES.get(cause, (str(cause), ""))[0],
            "limb": limb or None,
            "value": value if math.isfinite(value) else None,
            "description": describe_fault(cause, limb, value),
            "faults_latched": int(count[k] - previous),
        }
        previous = count[k]
        before = [s for s in starts if s <= event["time_s"] + 1e-9]
        if before:
            # From the injected start to the check that stopped the controller.
            event["onset_s"] = before[-1]
            event["latency_s"] = event["detected_s"] - before[-1]
            if control_period:
                event["latency_control_periods"] = event["latency_s"] / control_period
        events.append(event)
    return events


#: The cause of a stop asked for by the stop button (``stop_request``).
STOP_BUTTON_CAUSE = "stop button"


def stop_events(times, controller_status, setpoint_times, setpoints, faults=(), requests=None) -> list[dict]:
    """Every protective stop: when it started, when the set-point was at rest, how hard it braked.

    Args:
        times, controller_status: The logged ``controller_status``.
        setpoint_times, setpoints: The logged ``pose_setpoint`` (k, 6).
        faults: ``fault_events`` (the cause of each stop is the latest fault before it).
        requests: The logged ``stop_request`` of a stop button, (times, values (k, 1)), or None: a
            stop shown while it was up is the button's.
    """
    stops = []
    stopped = np.asarray(controller_status)[:, CONTROLLER_STATUS_PROTECTIVE_STOP] > 0.5
    q = np.asarray(setpoints, dtype=float)
    ts = np.asarray(setpoint_times, dtype=float)
    dt = np.diff(ts)
    speed = np.linalg.norm(np.diff(q[:, :3], axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    angular = np.linalg.norm(np.diff(q[:, 3:], axis=0), axis=1) / np.where(dt > 0, dt, np.inf)
    rises = np.flatnonzero(stopped & ~np.r_[False, stopped[:-1]])
    for k in rises:
        # A log row shows the state after an update since the row before it: the stop began in between,
        # at the fault that caused it when that is known (the latest one shown by then).
        shown = float(times[k])
        start = float(times[k - 1] if k > 0 else times[k])
        cause = [f for f in faults if f["time_s"] <= shown + 1e-9]
        if requests is not None and _up_at(requests, shown):
            cause = [{"time_s": start, "description": STOP_BUTTON_CAUSE}]
        if cause and start < cause[-1]["time_s"] <= shown + 1e-9:
            start = cause[-1]["time_s"]
        ends = np.flatnonzero(~stopped[k:])
        end = float(times[k + ends[0]]) if ends.size else None
        # Set-point intervals from the start on (the update at the start made the first braking step).
        after = np.flatnonzero(ts[:-1] >= start - 1e-9)
        still = [j for j in after if speed[j] < REST_SPEED and angular[j] < REST_SPEED]
        rest = float(ts[still[0]]) if still else None
        braking = after[after < still[0]] if still else after
        before = after[0] - 1 if after.size and after[0] > 0 else None
        v0 = float(speed[before]) if before is not None else 0.0
        w0 = float(angular[before]) if before is not None else 0.0
        stops.append(
            {
                "start_s": start,
                "at_rest_s": rest,
                "rest_after_s": None if rest is None else rest - start,
                "speed_at_start_m_per_s": v0,
                "angular_speed_at_start_rad_per_s": w0,
                "max_speed_after_start_m_per_s": float(speed[braking].max()) if braking.size else 0.0,
                "cleared_s": end,
                "cause": cause[-1]["description"]
                if cause
                else ("start-up: until the link is up and the first enable" if k == 0 else "station not OK (link)"),
            }
        )
    return stops


def _up_at(log, t: float) -> bool:
    """Whether a logged 0/1 signal was up at t (its latest row at or before t)."""
    times, values = log
    k = int(np.searchsorted(np.asarray(times), t + 1e-9)) - 1
    return k >= 0 and float(np.asarray(values)[k, 0]) > 0.5


def limit_events(times, controller_status) -> dict:
    """Seconds of log (and first time) the set-point met each limit."""
    status = np.asarray(controller_status)
    t = np.asarray(times)
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    out = {}
    for name, index in (
        ("speed", CONTROLLER_STATUS_SPEED_LIMITED),
        ("workspace", CONTROLLER_STATUS_WORKSPACE_LIMIT),
        ("stroke", CONTROLLER_STATUS_STROKE_LIMIT),
    ):
        hit = status[:, index] > 0.5
        if hit.any():
            out[name] = {"first_s": float(t[np.argmax(hit)]), "duration_s": float(hit.sum() * period)}
    return out


def safety_summary(logs: dict, *, injected=(), control_period: float | None = None, limits=None) -> dict:
    """The ``faults``, ``stops`` and ``limits`` entries of ``summary.json`` from a run's logs.

    Args:
        logs: name -> (times, values): ``fault_status`` (absent when the
            monitor is off), ``controller_status``, ``pose_setpoint``, and
            ``stop_request`` when a stop button was wired.
        injected: The scenario's injected faults (``station.faults``).
        control_period: The controller's period, s.
        limits: The monitor's ``MonitorLimits`` (written out, so a reader sees the numbers used).
    """
    faults = []
    if "fault_status" in logs:
        faults = fault_events(*logs["fault_status"], injected=injected, control_period=control_period)
    stops = stop_events(
        *logs["controller_status"], *logs["pose_setpoint"], faults=faults, requests=logs.get("stop_request")
    )
    out = {
        "faults": faults,
        "stops": stops,
        "limits": limit_events(*logs["controller_status"]),
        "injected_faults": [
            {k: v for k, v in vars(f).items() if k in ("kind", "limb", "start", "duration", "sensor", "magnitude")}
            for f in injected
        ],
        "monitor": "on" if "fault_status" in logs else "off",
    }
    if limits is not None:
        out["monitor_limits"] = limits.to_dict()
    return out


def run_safety_summary(scenario, logs: dict, monitor) -> dict:
    """``safety_summary`` of a run of ``scenario`` (``monitor``: its fault monitor, or None), and ``fault``.

    ``fault`` is the first fault in words, when there was one.
    """
    out = safety_summary(
        logs,
        injected=scenario.station.faults,
        control_period=scenario.controller.period,
        limits=monitor.limits if monitor is not None else None,
    )
    if out["faults"]:
        out["fault"] = out["faults"][0]["description"]
    return out


def latched_fault(monitor, context) -> tuple[int, str]:
    """(faults latched so far, the latest in words: its sample's time and cause) from a monitor in a Context."""
    status = monitor.GetOutputPort("fault_status").Eval(monitor.GetMyContextFromRoot(context))
    cause = describe_fault(status[FAULT_STATUS_CAUSE], status[FAULT_STATUS_LIMB], status[FAULT_STATUS_VALUE])
    text = f"t = {status[FAULT_STATUS_TIME]:.3f} s: {cause}"
    if not status[FAULT_STATUS_FAULTED] > 0.5:
        text += " (cleared)"
    return int(status[FAULT_STATUS_COUNT]), text
