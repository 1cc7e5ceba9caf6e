"""One fault status for several platforms' fault monitors: a fault on any of them stops them all.

The platforms of a cooperative cell share one motion law (the component's),
so one protective stop decelerates them together, under control. This
system hands that law the status of the first platform whose monitor
latched a fault (by the check that latched it, then by the sample that
showed it, a machine's own stop last: ``_order``), or, while none has, the
first platform's with ``armed`` only once every monitor is armed.
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from spft_drake.core.fault_monitor import (
    FAULT_CAUSES,
    FAULT_STATUS_ARMED,
    FAULT_STATUS_CAUSE,
    FAULT_STATUS_DETECTED,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_SIZE,
    FAULT_STATUS_TIME,
)


def first_fault(statuses) -> tuple[np.ndarray, int]:
    """(the combined status, the 1-based index of the platform it is the fault of; 0: none) of N statuses."""
    statuses = [np.asarray(s, dtype=float) for s in statuses]
    faulted = [k for k, s in enumerate(statuses) if s[FAULT_STATUS_FAULTED] > 0.5]
    if faulted:
        k = min(faulted, key=lambda i: _order(statuses[i], i))
        return statuses[k].copy(), k + 1
    out = statuses[0].copy()
    out[FAULT_STATUS_ARMED] = float(all(s[FAULT_STATUS_ARMED] > 0.5 for s in statuses))
    return out, 0


#: ``FAULT_CAUSES``' code of a machine's own protective stop.
_MACHINE_STOP = next(code for code, (name, _) in FAULT_CAUSES.items() if name == "station_machine_stop")


def _order(status, i: int) -> tuple:
    """Which fault came first: the one latched first; latched by the same check, the one whose sample showed it
    first; and then a machine's own stop last. On machines a fault of one makes every machine hold (told
    ``enable: false``), and the others' monitors see their machines' own stops in the same status sample."""
    machine_stop = int(status[FAULT_STATUS_CAUSE]) == _MACHINE_STOP
    return _time(status[FAULT_STATUS_DETECTED]), _time(status[FAULT_STATUS_TIME]), machine_stop, i


def _time(t: float) -> float:
    return t if math.isfinite(t) else math.inf


class FirstFault(LeafSystem):
    """``first_fault`` of the platforms' monitors.

    .. pydrake_system::

        name: pair_safety
        input_ports:
        - <name>.fault_status
        output_ports:
        - fault_status
        - faulted_platform

    ``faulted_platform`` (1): the 1-based index of the platform whose fault
    ``fault_status`` reports (0: none).
    """

    def __init__(self, names: list[str]):
        super().__init__()
        self.set_name("pair_safety")
        self._ports = [self.DeclareVectorInputPort(f"{n}.fault_status", FAULT_STATUS_SIZE) for n in names]
        self.DeclareVectorOutputPort("fault_status", FAULT_STATUS_SIZE, self._CalcStatus)
        self.DeclareVectorOutputPort("faulted_platform", 1, self._CalcPlatform)

    def _combined(self, context):
        return first_fault([port.Eval(context) for port in self._ports])

    def _CalcStatus(self, context, output):
        output.SetFromVector(self._combined(context)[0])

    def _CalcPlatform(self, context, output):
        output.SetFromVector([float(self._combined(context)[1])])
