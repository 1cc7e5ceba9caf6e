"""One fault status for several platforms' fault monitors: a fault on any of them stops them all.

The platforms of a cooperative cell share one motion law (the component's),
so one protective stop decelerates them together, under control. This
system hands that law the status of the first platform whose monitor
latched a fault (by the check that latched it), or, while none has, the
first platform's with ``armed`` only once every monitor is armed.
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from spft_drake.core.fault_monitor import (
    FAULT_STATUS_ARMED,
    FAULT_STATUS_DETECTED,
    FAULT_STATUS_FAULTED,
    FAULT_STATUS_SIZE,
)


def first_fault(statuses) -> tuple[np.ndarray, int]:
    """(the combined status, the 1-based index of the platform it is the fault of; 0: none) of N statuses."""
    statuses = [np.asarray(s, dtype=float) for s in statuses]
    faulted = [k for k, s in enumerate(statuses) if s[FAULT_STATUS_FAULTED] > 0.5]
    if faulted:
        k = min(faulted, key=lambda i: (_time(statuses[i][FAULT_STATUS_DETECTED]), i))
        return statuses[k].copy(), k + 1
    out = statuses[0].copy()
    out[FAULT_STATUS_ARMED] = float(all(s[FAULT_STATUS_ARMED] > 0.5 for s in statuses))
    return out, 0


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
