"""LimbSensors: quantisation, noise statistics (seeded), offset and gain, sampling."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import InitializeParams, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from spft_drake.stations.limb_sensors import (
    DRAWS_PER_SAMPLE,
    LimbSensorConfig,
    LimbSensorModel,
    LimbSensors,
    SampleNoise,
)

LENGTHS = np.array([0.80001234, 0.81234567, 0.7999999, 0.8250251, 0.79997501, 0.8])
FORCES = np.array([-130.0, -125.5, -140.25, 20.0, -150.0, 0.0])
QUIET = LimbSensorConfig(load_cell_noise_std=0.0, load_cell_common_noise_std=0.0)


def _eval(config, lengths=LENGTHS, forces=FORCES):
    sensors = LimbSensors(config)
    context = sensors.CreateDefaultContext()
    sensors.GetInputPort("limb_lengths_true").FixValue(context, lengths)
    sensors.GetInputPort("limb_forces_true").FixValue(context, forces)
    # Initialisation takes the first sample.
    sensors.ExecuteInitializationEvents(context)
    return (
        sensors.GetOutputPort("limb_lengths_measured").Eval(context),
        sensors.GetOutputPort("limb_forces_measured").Eval(context),
    )


def _record(config, seconds, lengths=LENGTHS, forces=FORCES):
    """Run the sensors alone on constant inputs; returns (times, lengths, forces) per sample."""
    builder = DiagramBuilder()
    sensors = builder.AddSystem(LimbSensors(config))
    lsrc = builder.AddSystem(ConstantVectorSource(lengths))
    fsrc = builder.AddSystem(ConstantVectorSource(forces))
    builder.Connect(lsrc.get_output_port(), sensors.GetInputPort("limb_lengths_true"))
    builder.Connect(fsrc.get_output_port(), sensors.GetInputPort("limb_forces_true"))
    period = 1.0 / config.sample_rate
    # Log half a period after each sample, so each logged value is one sample.
    lengths_log = LogVectorOutput(sensors.GetOutputPort("limb_lengths_measured"), builder, period)
    forces_log = LogVectorOutput(sensors.GetOutputPort("limb_forces_measured"), builder, period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(seconds)
    context = simulator.get_context()
    ll, fl = lengths_log.FindLog(context), forces_log.FindLog(context)
    return ll.sample_times(), ll.data().T, fl.data().T


def test_ports_and_name():
    sensors = LimbSensors(QUIET)
    assert sensors.get_name() == "limb_sensors"
    assert [sensors.get_input_port(i).get_name() for i in range(sensors.num_input_ports())] == [
        "limb_lengths_true",
        "limb_forces_true",
    ]
    assert [sensors.get_output_port(i).get_name() for i in range(sensors.num_output_ports())] == [
        "limb_lengths_measured",
        "limb_forces_measured",
    ]


def test_encoder_quantisation_to_the_paper_resolution():
    lengths, forces = _eval(QUIET)
    res = 5e-5
    # Readings are whole multiples of 0.05 mm, within half a quantum of the truth.
    np.testing.assert_allclose(lengths / res, np.round(lengths / res), atol=1e-9)
    assert np.all(np.abs(lengths - LENGTHS) <= res / 2 + 1e-12)
    np.testing.assert_allclose(lengths, [0.8, 0.81235, 0.8, 0.82505, 0.8, 0.8], atol=1e-12)
    np.testing.assert_array_equal(forces, FORCES)
    unquantised, _ = _eval(dataclasses.replace(QUIET, encoder_resolution=0.0))
    np.testing.assert_array_equal(unquantised, LENGTHS)


def test_offset_and_gain():
    offset = [1.0, -2.0, 0.5, 0.0, 3.0, -0.25]
    gain = [0.01, -0.02, 0.0, 0.05, 0.001, -0.1]
    _, forces = _eval(dataclasses.replace(QUIET, load_cell_offset=offset, load_cell_gain_error=gain))
    np.testing.assert_allclose(forces, (1 + np.array(gain)) * FORCES + offset, rtol=0, atol=1e-12)


def test_noise_statistics_and_correlation():
    config = LimbSensorConfig(
        encoder_resolution=0.0,
        encoder_noise_std=2e-5,
        load_cell_noise_std=4.0,
        load_cell_common_noise_std=3.0,
        load_cell_offset=[5.0] * 6,
        seed=11,
    )
    _, lengths, forces = _record(config, 3.0)
    n = forces.shape[0]
    assert n > 2900
    e_l, e_f = lengths - LENGTHS, forces - FORCES - 5.0
    # Standard errors at n = 3000: mean ~ sigma/55, std ~ 1.3 %.
    np.testing.assert_allclose(e_l.mean(axis=0), 0.0, atol=4 * 2e-5 / np.sqrt(n))
    np.testing.assert_allclose(e_l.std(axis=0, ddof=1), 2e-5, rtol=0.06)
    np.testing.assert_allclose(e_f.mean(axis=0), 0.0, atol=4 * 5.0 / np.sqrt(n))
    np.testing.assert_allclose(e_f.std(axis=0, ddof=1), 5.0, rtol=0.06)  # sqrt(4^2 + 3^2)
    corr = np.corrcoef(e_f.T)[np.triu_indices(6, 1)]
    np.testing.assert_allclose(corr, 9.0 / 25.0, atol=0.08)
    # Encoders and load cells draw independent noise.
    assert abs(np.corrcoef(e_l[:, 0], e_f[:, 0])[0, 1]) < 0.08
    # Samples are white: no lag-1 correlation.
    assert abs(np.corrcoef(e_f[:-1, 0], e_f[1:, 0])[0, 1]) < 0.08


def test_same_seed_same_readings_other_seed_other_readings():
    config = LimbSensorConfig(load_cell_noise_std=4.0, load_cell_common_noise_std=1.0, seed=3)
    _, l1, f1 = _record(config, 0.05)
    _, l2, f2 = _record(config, 0.05)
    np.testing.assert_array_equal(f1, f2)
    np.testing.assert_array_equal(l1, l2)
    _, _, f3 = _record(dataclasses.replace(config, seed=4), 0.05)
    assert not np.allclose(f1, f3)


def test_cloned_context_carries_its_own_generator():
    config = LimbSensorConfig(load_cell_noise_std=4.0, seed=5)
    sensors = LimbSensors(config)
    context = sensors.CreateDefaultContext()
    sensors.GetInputPort("limb_lengths_true").FixValue(context, LENGTHS)
    sensors.GetInputPort("limb_forces_true").FixValue(context, FORCES)
    sim = Simulator(sensors, context)
    sim.AdvanceTo(0.0105)
    clone = context.Clone()
    sim.AdvanceTo(0.0205)
    a = sensors.GetOutputPort("limb_forces_measured").Eval(context).copy()
    sim2 = Simulator(sensors, clone)
    sim2.Initialize(InitializeParams(suppress_initialization_events=True))
    sim2.AdvanceTo(0.0205)
    np.testing.assert_array_equal(sensors.GetOutputPort("limb_forces_measured").Eval(clone), a)


def test_sample_rate_holds_between_samples():
    config = LimbSensorConfig(sample_rate=100.0, load_cell_noise_std=1.0, seed=2)
    sensors = LimbSensors(config)
    context = sensors.CreateDefaultContext()
    sensors.GetInputPort("limb_lengths_true").FixValue(context, LENGTHS)
    sensors.GetInputPort("limb_forces_true").FixValue(context, FORCES)
    sim = Simulator(sensors, context)
    port = sensors.GetOutputPort("limb_forces_measured")
    values = []
    for t in 0.0005 + 0.001 * np.arange(49):
        sim.AdvanceTo(t)
        values.append(port.Eval(context).copy())
    values = np.array(values)
    changes = np.flatnonzero(np.any(np.diff(values, axis=0) != 0, axis=1))
    # 49 ms of 1 ms looks, samples every 10 ms: a new reading at 10, 20, 30, 40 ms only.
    assert changes.size == 4
    assert np.all(np.diff(changes) == 10)


def test_sample_noise_is_one_seeded_stream_read_in_order_of_samples():
    # Sample k uses normals 13k .. 13k+12 of PCG64(seed), however the rows are
    # asked for (in order, out of order, across the memo's block boundaries).
    config = LimbSensorConfig(encoder_noise_std=2e-5, load_cell_noise_std=4.0, load_cell_common_noise_std=3.0, seed=9)
    rows = [0, 1, SampleNoise.BLOCK - 1, SampleNoise.BLOCK, 5 * SampleNoise.BLOCK + 7]
    n = np.random.Generator(np.random.PCG64(config.seed)).standard_normal(DRAWS_PER_SAMPLE * (max(rows) + 1))
    n = n.reshape(-1, DRAWS_PER_SAMPLE)
    for order in (rows, rows[::-1]):
        noise = SampleNoise(config)
        for k in order:
            encoder, load_cell, common = noise.row(k)
            np.testing.assert_array_equal(encoder, 2e-5 * n[k, 0:6])
            np.testing.assert_array_equal(load_cell, 4.0 * n[k, 6:12])
            assert common == 3.0 * n[k, 12]


def test_a_non_finite_length_reads_as_nan_instead_of_raising():
    readings = LimbSensorModel(QUIET).measure(0, [np.nan, 0.8, np.inf, 0.8, 0.8, 0.8], FORCES)
    assert np.isnan(readings[0]) and np.isinf(readings[2]) and readings[1] == pytest.approx(0.8)
    np.testing.assert_array_equal(readings[6:], FORCES)


@pytest.mark.parametrize("bad", [{"sample_rate": 0.0}, {"encoder_resolution": -1.0}, {"load_cell_offset": [0.0]}])
def test_config_rejects_nonsense(bad):
    with pytest.raises(ValueError):
        LimbSensorConfig(**bad)
