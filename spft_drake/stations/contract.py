"""The station port contract: what every station, simulated or hardware, offers a diagram.

One module for both stations and for the systems that read them
(docs/station-contract.md): the ports, the layout of ``station_status``, the limb flags a
machine reports, and which ports exist only in simulation.

=========================  ====  ====  ============================================
port                       dir   size  meaning
=========================  ====  ====  ============================================
``limb_length_command``    in    6     commanded limb lengths, m
``limb_lengths_measured``  out   6     encoder readings, m
``limb_forces_measured``   out   6     load-cell readings, N, tension positive
``station_status``         out   7     fresh, stale, gap, fault, stop, trips, clock
=========================  ====  ====  ============================================

The simulated station (``stations.stewart_station.MakeStewartStation``) has
these and the simulation-only ports below; the hardware station
(``hardware.hardware_station.MakeHardwareStation``) has exactly these, its
``station_status`` computed by its watchdog (``hardware.watchdog``), the
simulated one's a constant (fresh, never stopped). Estimators and
controllers read only the contract ports; the simulation-only ones are for
tests, evaluation and pictures.

Plain numbers, no Drake: importing this module costs nothing.
"""

import numpy as np

# --------------------------------------------------------------------------- the limb flags

#: Bits of a limb's flags in the machine's status (the LCM ``stewart_status.limb_flags``; 0: all well).
#: The load cell is at the end of its range.
LIMB_SATURATED = 1
#: The limb is at an end stop of its stroke.
LIMB_END_STOP = 2
#: The drive reports a fault on the limb.
LIMB_FAULT = 4

# --------------------------------------------------------------------------- station_status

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


def cell_station_status(statuses) -> list[float]:
    """One ``station_status`` for several machines (a cell's): fresh only if every one is, each fault or stop
    flag if any machine's is, and the trips summed (so a trip on any is a new trip). Plain Python on a few
    short lists: the cell's command senders read it every millisecond."""
    columns = list(zip(*(list(map(float, s)) for s in statuses), strict=True))
    out = [max(column) for column in columns]
    out[STATION_STATUS_FRESH] = min(columns[STATION_STATUS_FRESH])
    out[STATION_STATUS_TRIPS] = sum(columns[STATION_STATUS_TRIPS])
    return out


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


# --------------------------------------------------------------------------- the ports

#: The contract's input ports: name -> size.
STATION_INPUT_PORTS = {"limb_length_command": 6}
#: The contract's output ports: name -> size (``station_status``: laid out above).
STATION_OUTPUT_PORTS = {"limb_lengths_measured": 6, "limb_forces_measured": 6, "station_status": STATION_STATUS_SIZE}
#: Ports only the simulated station has (size None: abstract, or sized by the model).
SIMULATION_ONLY_INPUT_PORTS = {"external_wrench": 9}
SIMULATION_ONLY_OUTPUT_PORTS = {
    "platform_pose_true": 6,
    "external_wrench_true": 6,
    "limb_lengths_true": 6,
    "limb_forces_true": 6,
    "actuator_forces_true": 6,
    "plant_state": None,
    "query_object": None,
}
#: Simulation-only outputs of a station with a mating fixture (``mating:``): the pins' contact
#: wrench on the platform, [F; M] at o1 in P, from the plant's contact results.
MATING_OUTPUT_PORTS = {"contact_wrench_true": 6}


def is_simulation_only(port_name: str) -> bool:
    """Whether a station port exists only in simulation (never read it in a controller)."""
    return (
        port_name in SIMULATION_ONLY_INPUT_PORTS
        or port_name in SIMULATION_ONLY_OUTPUT_PORTS
        or port_name in MATING_OUTPUT_PORTS
    )


def station_port_names(station) -> tuple[dict[str, int | None], dict[str, int | None]]:
    """(inputs, outputs) of a station: name -> size (None for abstract ports)."""

    def size(port):
        try:
            return port.size()
        except Exception:  # abstract port
            return None

    inputs = {station.get_input_port(i).get_name(): station.get_input_port(i) for i in range(station.num_input_ports())}
    outputs = {
        station.get_output_port(i).get_name(): station.get_output_port(i) for i in range(station.num_output_ports())
    }
    return {k: size(v) for k, v in inputs.items()}, {k: size(v) for k, v in outputs.items()}


def require_station_port(station, name: str, *, needed_by: str, output: bool = True):
    """The station's port ``name``, or a ValueError that says it is simulation-only.

    Args:
        station: A station Diagram (simulated or hardware).
        name: The port's name.
        needed_by: Who asks (for the message), e.g. "the simulated operator".
        output: An output port (else an input port).
    """
    has = station.HasOutputPort(name) if output else station.HasInputPort(name)
    if has:
        return station.GetOutputPort(name) if output else station.GetInputPort(name)
    inputs, outputs = station_port_names(station)
    available = ", ".join(list(inputs) + list(outputs))
    if is_simulation_only(name):
        raise ValueError(
            f"{needed_by} needs the station's {name!r} port, which only the simulated station has:"
            f" simulation-only ports are absent on hardware (this station has {available}). Build the diagram"
            " without it (e.g. with_operator=False, no truth loggers) or use the simulated station (hardware: false)."
        )
    raise ValueError(f"{needed_by} needs the station's {name!r} port; the station has {available}")
