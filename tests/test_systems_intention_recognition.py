"""IntentionRecognitionSystem alone: the core's decision, hysteresis and the time debounce."""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator

from spft_drake.core.intention import Intention, Motion, recognise_intention
from spft_drake.systems.intention_recognition import (
    INTENTION_DIRECTION,
    INTENTION_EXCESS,
    INTENTION_MAGNITUDE,
    INTENTION_MOTION,
    INTENTION_SIZE,
    IntentionRecognitionConfig,
    IntentionRecognitionSystem,
    intention_from_vector,
    intention_to_vector,
)


def _w(force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0)):
    return np.concatenate([np.asarray(force, dtype=float), np.asarray(torque, dtype=float)])


def _make(**config):
    system = IntentionRecognitionSystem(IntentionRecognitionConfig(**config))
    return system, system.CreateDefaultContext()


def _run(system, context, wrenches):
    """Feed one wrench per sample; return the motion output after each."""
    port = system.GetInputPort("external_wrench")
    out = system.GetOutputPort("intention")
    motions = []
    for w in wrenches:
        port.FixValue(context, w)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        motions.append(Motion(int(out.Eval(context)[INTENTION_MOTION])))
    return motions


def test_ports_defaults_and_idle_output():
    system, context = _make()
    assert system.get_name() == "intention_recognition"
    assert system.GetInputPort("external_wrench").size() == 6
    assert system.GetOutputPort("intention").size() == INTENTION_SIZE
    assert not system.HasDirectFeedthrough(0, 0)
    assert (system.thresholds.force, system.thresholds.torque) == (60.0, 25.0)
    assert system.debounce_samples == 20  # 20 ms at 1 ms
    np.testing.assert_array_equal(system.GetOutputPort("intention").Eval(context), np.zeros(INTENTION_SIZE))
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 1e-3


def test_without_debounce_the_output_is_the_core_decision(rng):
    system, context = _make(debounce_time=0.0)
    assert system.debounce_samples == 1
    previous = Motion.IDLE
    for _ in range(300):
        w = _w(rng.normal(0, 45.0, 3), rng.normal(0, 18.0, 3))
        expected = recognise_intention(w, previous, system.thresholds)
        assert _run(system, context, [w]) == [expected.motion]
        got = intention_from_vector(system.GetOutputPort("intention").Eval(context))
        np.testing.assert_allclose(got.direction, expected.direction, atol=1e-15)
        assert got.magnitude == pytest.approx(expected.magnitude, abs=1e-12)
        assert got.excess == pytest.approx(expected.excess, abs=1e-12)
        previous = expected.motion


def test_debounce_delays_a_start_by_the_debounce_time():
    system, context = _make()  # 20 samples
    push = _w([0, 0, 70.0])
    motions = _run(system, context, [push] * 25)
    assert motions[:19] == [Motion.IDLE] * 19
    assert motions[19:] == [Motion.TRANSLATE] * 6
    v = system.GetOutputPort("intention").Eval(context)
    np.testing.assert_array_equal(v[INTENTION_DIRECTION], [0, 0, 1.0])
    assert v[INTENTION_MAGNITUDE] == 70.0 and v[INTENTION_EXCESS] == 10.0


def test_noise_at_the_threshold_does_not_chatter(rng):
    # 61 N and 59 N alternating, with a few runs of 61 N shorter than the debounce.
    pattern = []
    for run in rng.integers(1, 19, 30):
        pattern += [_w([61.0, 0, 0])] * int(run) + [_w([59.0, 0, 0])]
    system, context = _make()
    assert set(_run(system, context, pattern)) == {Motion.IDLE}
    # The same sequence without the debounce starts moving (hysteresis then holds it).
    system, context = _make(debounce_time=0.0)
    assert _run(system, context, pattern)[0] is Motion.TRANSLATE


def test_release_is_debounced_and_the_band_holds_with_zero_excess():
    system, context = _make(debounce_time=0.005)  # 5 samples
    assert _run(system, context, [_w([0, -80.0, 0])] * 5)[-1] is Motion.TRANSLATE
    # Hysteresis band (48-60 N): keeps translating, excess 0.
    assert _run(system, context, [_w([0, -50.0, 0])] * 50) == [Motion.TRANSLATE] * 50
    v = system.GetOutputPort("intention").Eval(context)
    assert v[INTENTION_EXCESS] == 0.0 and v[INTENTION_MAGNITUDE] == 50.0
    np.testing.assert_array_equal(v[INTENTION_DIRECTION], [0, -1.0, 0])
    # Let go: the held motion carries on 4 samples (with this sample's F, excess 0), then idle.
    motions = _run(system, context, [_w([0, -10.0, 0])] * 6)
    assert motions == [Motion.TRANSLATE] * 4 + [Motion.IDLE] * 2
    # A glitch shorter than the debounce does not stop a motion.
    system, context = _make(debounce_time=0.005)
    _run(system, context, [_w([0, -80.0, 0])] * 5)
    glitch = [_w([0, -80.0, 0])] * 3 + [_w()] * 4 + [_w([0, -80.0, 0])] * 3
    assert set(_run(system, context, glitch)) == {Motion.TRANSLATE}


def test_held_motion_output_during_a_pending_switch():
    system, context = _make(debounce_time=0.003)  # 3 samples
    _run(system, context, [_w([70.0, 0, 0])] * 3)
    switch = _w([65.0, 0, 0], [0, 0, 50.0])  # rotation leads by more than the margin
    assert recognise_intention(switch, Motion.TRANSLATE).motion is Motion.ROTATE
    motions = _run(system, context, [switch] * 2)
    assert motions == [Motion.TRANSLATE] * 2
    held = intention_from_vector(system.GetOutputPort("intention").Eval(context))
    np.testing.assert_array_equal(held.direction, [1.0, 0, 0])
    assert held.magnitude == 65.0 and held.excess == 5.0
    assert _run(system, context, [switch]) == [Motion.ROTATE]
    v = system.GetOutputPort("intention").Eval(context)
    np.testing.assert_array_equal(v[INTENTION_DIRECTION], [0, 0, 1.0])
    assert v[INTENTION_EXCESS] == 25.0


def test_non_finite_wrench_stops_at_once():
    system, context = _make()
    _run(system, context, [_w(torque=[0, 40.0, 0])] * 20)
    assert _run(system, context, [_w(torque=[0, 40.0, 0])])[-1] is Motion.ROTATE
    bad = _w(torque=[0, 40.0, 0])
    bad[1] = math.nan
    assert _run(system, context, [bad]) == [Motion.IDLE]
    np.testing.assert_array_equal(system.GetOutputPort("intention").Eval(context), np.zeros(INTENTION_SIZE))
    # And the debounce starts afresh afterwards.
    assert _run(system, context, [_w(torque=[0, 40.0, 0])] * 19) == [Motion.IDLE] * 19


def test_simulator_runs_the_periodic_update():
    system = IntentionRecognitionSystem(IntentionRecognitionConfig(sample_period=0.002, debounce_time=0.01))
    assert system.debounce_samples == 5
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    system.GetInputPort("external_wrench").FixValue(context, _w([0, 0, -100.0]))
    out = system.GetOutputPort("intention")
    simulator.AdvanceTo(0.0085)  # samples at 0, 2, 4, 6, 8 ms: the fifth switches
    assert out.Eval(context)[INTENTION_MOTION] == int(Motion.TRANSLATE)
    context2 = system.CreateDefaultContext()
    simulator.reset_context(context2)
    system.GetInputPort("external_wrench").FixValue(context2, _w([0, 0, -100.0]))
    simulator.AdvanceTo(0.0075)
    assert out.Eval(simulator.get_context())[INTENTION_MOTION] == int(Motion.IDLE)


def test_vector_round_trip():
    i = Intention(Motion.ROTATE, np.array([0.6, 0.0, -0.8]), 30.0, 5.0)
    v = intention_to_vector(i)
    np.testing.assert_array_equal(v, [2.0, 0.6, 0.0, -0.8, 30.0, 5.0])
    back = intention_from_vector(v)
    assert back.motion is Motion.ROTATE and back.magnitude == 30.0 and back.excess == 5.0
    np.testing.assert_array_equal(back.direction, i.direction)


def test_config_checks_and_yaml():
    for bad in ({"sample_period": 0.0}, {"debounce_time": -0.01}, {"debounce_time": math.nan}):
        with pytest.raises(ValueError):
            _make(**bad)
    with pytest.raises(ValueError, match="IntentionThresholds"):
        _make(force_threshold=0.0)
    with pytest.raises(ValueError, match="IntentionThresholds"):
        _make(release_fraction=1.5)
    config = yaml_load_typed(
        schema=IntentionRecognitionConfig, data="debounce_time: 0.05\nforce_threshold: 80.0\ntorque_threshold: 30.0\n"
    )
    system = IntentionRecognitionSystem(config)
    assert system.debounce_samples == 50
    assert (system.thresholds.force, system.thresholds.torque, system.thresholds.release_fraction) == (80.0, 30.0, 0.8)
    # Debounce rounds up to whole samples.
    assert _make(debounce_time=0.0101)[0].debounce_samples == 11


def test_low_pass_filter_smooths_the_wrench_before_deciding():
    config = IntentionRecognitionConfig(debounce_time=0.0, filter_time_constant=0.05)
    system = IntentionRecognitionSystem(config)
    context = system.CreateDefaultContext()
    port = system.GetInputPort("external_wrench")
    port.FixValue(context, np.array([100.0, 0, 0, 0, 0, 0]))
    # A step of 100 N reaches 60 N after tau ln(100/40) = 45.8 ms of samples.
    first_move = None
    for k in range(200):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        if first_move is None and system.GetOutputPort("intention").Eval(context)[0] == 1.0:
            first_move = k + 1
    expected = math.ceil(math.log(1 - 0.6) / math.log(math.exp(-0.001 / 0.05)))
    assert first_move == expected
    # A NaN sample goes idle at once and the filter restarts from zero.
    port.FixValue(context, np.full(6, np.nan))
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    assert system.GetOutputPort("intention").Eval(context)[0] == 0.0
    port.FixValue(context, np.array([100.0, 0, 0, 0, 0, 0]))
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    assert system.GetOutputPort("intention").Eval(context)[0] == 0.0


def test_the_port_layout_reads_back_as_floats_whatever_it_is_given():
    got = intention_from_vector([1, 0, 1, 0, 70, 10])
    assert got.motion is Motion.TRANSLATE and got.direction.dtype == float
    np.testing.assert_array_equal(got.direction, [0.0, 1.0, 0.0])
    assert (got.magnitude, got.excess) == (70.0, 10.0)
    assert isinstance(got.magnitude, float) and isinstance(got.excess, float)


def test_construction_checks_name_their_field_and_keep_what_they_were_given():
    default = IntentionRecognitionSystem()
    assert default.config == IntentionRecognitionConfig() and default.thresholds.force == 60.0
    np.testing.assert_array_equal(default.operator_point, np.zeros(3))
    config = IntentionRecognitionConfig(force_threshold=30.0)
    system = IntentionRecognitionSystem(config, operator_point=[0.4, 0.0, 0.35])
    assert system.config is config
    np.testing.assert_array_equal(system.operator_point, [0.4, 0.0, 0.35])
    for bad, field in (
        ({"sample_period": 0.0}, "sample_period"),
        ({"debounce_time": -0.01}, "debounce_time"),
        ({"filter_time_constant": -0.1}, "filter_time_constant"),
        ({"filter_time_constant": math.inf}, "filter_time_constant"),
    ):
        with pytest.raises(ValueError, match=field):
            _make(**bad)
    for point in ([0.1, 0.2], [0.1, math.nan, 0.0]):
        with pytest.raises(ValueError, match="operator_point"):
            IntentionRecognitionSystem(operator_point=point)


def test_unfiltered_the_output_is_the_cores_decision_bit_for_bit_at_the_configured_thresholds(rng):
    system, context = _make(debounce_time=0.0, force_threshold=30.0, torque_threshold=12.0, release_fraction=0.6)
    port, out = system.GetInputPort("external_wrench"), system.GetOutputPort("intention")
    previous = Motion.IDLE
    for w in np.repeat(rng.normal(size=(40, 6)) * [40, 40, 40, 15, 15, 15], 5, axis=0):
        port.FixValue(context, w)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        expected = recognise_intention(w, previous, system.thresholds)
        np.testing.assert_array_equal(out.Eval(context), intention_to_vector(expected))
        previous = expected.motion


def test_a_switch_must_be_asked_for_by_consecutive_samples_of_the_same_motion():
    system, context = _make(debounce_time=0.003)  # 3 samples
    _run(system, context, [_w([70.0, 0, 0])] * 3)
    rotate = _w([65.0, 0, 0], [0, 0, 50.0])
    idle = _w()
    # Two samples asking to rotate, then one asking for idle, then rotate again: the count starts afresh.
    assert _run(system, context, [rotate, rotate, idle, rotate, rotate]) == [Motion.TRANSLATE] * 5
    assert _run(system, context, [rotate]) == [Motion.ROTATE]
    # After a switch the count starts from zero: the next switch takes the full three samples again.
    back = _w([150.0, 0, 0], [0, 0, 5.0])
    assert _run(system, context, [back, back, back]) == [Motion.ROTATE, Motion.ROTATE, Motion.TRANSLATE]


def test_the_held_motion_is_described_from_this_samples_wrench():
    # Asking to rotate while the held translation's force is oblique, small or nil.
    for force, magnitude in (([30.0, -40.0, 20.0], math.sqrt(2900.0)), ([0.3, 0.4, 0.0], 0.5), ([0.0] * 3, 0.0)):
        system, context = _make(debounce_time=0.003)
        _run(system, context, [_w([70.0, 0, 0])] * 3)
        _run(system, context, [_w(force, [0, 0, 80.0])])
        held = intention_from_vector(system.GetOutputPort("intention").Eval(context))
        assert held.motion is Motion.TRANSLATE
        assert held.magnitude == pytest.approx(magnitude, abs=1e-12)
        expected = np.asarray(force) / magnitude if magnitude else np.zeros(3)
        np.testing.assert_allclose(held.direction, expected, atol=1e-12)
        assert held.excess == 0.0  # below the threshold: no speed


def test_a_state_holding_no_motion_is_refused_naming_it():
    # The held motion is the state's; a Context set from outside to a number that is no Motion raises,
    # naming the number, rather than deciding from it.
    system, context = _make()
    state = context.get_discrete_state(0).get_value().copy()
    state[INTENTION_MOTION] = 7.0
    context.SetDiscreteState(0, state)
    system.GetInputPort("external_wrench").FixValue(context, _w(force=(50.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="7"):
        system.EvalUniquePeriodicDiscreteUpdate(context)
