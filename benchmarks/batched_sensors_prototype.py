"""A prototype of issue 19's "Python at the decision rate, data at the sample rate", for its benchmark only.

Not the station: what its sensors would cost if the 1 kHz Python sample were
replaced by a C++ window of the plant's signals (one hold shifting itself,
with a C++ sample counter) and Python that applies the same sensor model
(``LegReadout.make_sampler``) to the five buffered samples when a 200 Hz
reader asks, plus the newest sample alone 1 ms before (where forward
kinematics reads it in the alignment diagram). The readers are C++
zero-order holds, so the figure is the design's cost, not a consumer's.

What the prototype leaves out, and a product version would need: the
stroke-limit fallback (near an end stop the tip force needs the plant's
reaction forces, which are not a vector a C++ hold can buffer), the
rehearsed sensor faults (a stuck encoder repeats readings older than any
window) and the initial sample before the first tick.
"""

from __future__ import annotations

import numpy as np
from bench_plant import bare_plant
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import AffineSystem, Demultiplexer, Multiplexer, ZeroOrderHold

from spft_drake.stations.limb_sensors import LimbSensorModel
from spft_drake.stations.readout import LegReadout, add_plant_signals


class BatchedSensors(LeafSystem):
    """Readings of the buffered samples, computed only when an output is evaluated (no event of its own)."""

    def __init__(self, readout: LegReadout, sensors: LimbSensorModel, samples: int):
        super().__init__()
        self.set_name("batched_sensors")
        self._row = readout.num_signals + 1  # the plant signals, then the sample's index
        self._n = samples
        self._sampler = readout.make_sampler(sensors)
        self._window = self.DeclareVectorInputPort("signal_window", self._row * samples)
        self.DeclareVectorOutputPort("limb_samples_measured", 12 * samples, self._CalcWindow)
        self.DeclareVectorOutputPort("limb_readings_measured", 12, self._CalcNewest)

    def _readings(self, rows: list[float], m: int) -> list[float]:
        s = rows[m * self._row : (m + 1) * self._row]
        k = int(s[-1])
        if k == 0:  # not sampled yet
            return [0.0] * 12
        out = np.empty(12)
        return out.tolist() if self._sampler(np.array(s), k, out) else [float("nan")] * 12

    def _CalcWindow(self, context, output: BasicVector):
        rows = self._window.Eval(context).tolist()
        out = []
        for m in range(self._n):
            out += self._readings(rows, m)
        output.SetFromVector(out)

    def _CalcNewest(self, context, output: BasicVector):
        output.SetFromVector(self._readings(self._window.Eval(context).tolist(), 0))


def batched_sensor_station(scenario, *, samples: int = 5, decision_period: float = 0.005, reads: str = "both"):
    """The bare plant with the prototype's sensors and its 200 Hz C++ readers: (diagram, context).

    reads: "both": the window every 5 ms and the newest sample alone 1 ms before (where forward
    kinematics reads it today); "window": only the window, once per 5 ms (FK would take its sample
    from it); "none": nothing is read (the C++ window's own cost, with the Python system idle).
    """

    def add(builder, plant, model, machine):
        readout = LegReadout(plant, model)
        period = 1.0 / machine.sensors.sample_rate
        row = readout.num_signals + 1
        # Sample index of the row a hold takes at tick j: j + 1 (0 marks a row not taken yet).
        counter = builder.AddNamedSystem(
            "sample_counter",
            AffineSystem(np.eye(1), np.zeros((1, 0)), [1.0], np.eye(1), np.zeros((1, 0)), [0.0], period),
        )
        now = builder.AddNamedSystem("signal_now", Multiplexer([readout.num_signals, 1]))
        builder.Connect(add_plant_signals(builder, plant), now.get_input_port(0))
        builder.Connect(counter.get_output_port(), now.get_input_port(1))
        older = row * (samples - 1)
        shift = builder.AddNamedSystem("signal_shift", Multiplexer([row, older]))
        hold = builder.AddNamedSystem("signal_window", ZeroOrderHold(period, row * samples))
        kept = builder.AddNamedSystem("signal_kept", Demultiplexer([older, row]))
        builder.Connect(now.get_output_port(), shift.get_input_port(0))
        builder.Connect(hold.get_output_port(), kept.get_input_port())
        builder.Connect(kept.get_output_port(0), shift.get_input_port(1))
        builder.Connect(shift.get_output_port(), hold.get_input_port())
        sensors = builder.AddSystem(BatchedSensors(readout, LimbSensorModel(machine.sensors), samples))
        builder.Connect(hold.get_output_port(), sensors.GetInputPort("signal_window"))
        if reads in ("both", "window"):
            window = builder.AddNamedSystem("window_reader", ZeroOrderHold(decision_period, 12 * samples))
            builder.Connect(sensors.GetOutputPort("limb_samples_measured"), window.get_input_port())
        if reads == "both":
            newest = builder.AddNamedSystem(
                "newest_reader", ZeroOrderHold(decision_period, 12, offset_sec=decision_period - period)
            )
            builder.Connect(sensors.GetOutputPort("limb_readings_measured"), newest.get_input_port())

    return bare_plant(scenario, add)
