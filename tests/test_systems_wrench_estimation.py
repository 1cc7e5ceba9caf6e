"""WrenchEstimationSystem alone: G f against the core and a closed form."""

import numpy as np

import spft_drake.systems.wrench_estimation as wrench_estimation
from spft_drake.core.wrench import leg_wrench, limb_forces_for_wrench, wrench_of_force_at_point
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem


def _eval(system, context, q, f):
    system.GetInputPort("X_BP").FixValue(context, q)
    system.GetInputPort("limb_forces_measured").FixValue(context, f)
    return system.GetOutputPort("raw_wrench").Eval(context)


def test_ports(geometry):
    system = WrenchEstimationSystem(geometry)
    assert system.get_name() == "wrench_estimation"
    assert [system.get_input_port(i).get_name() for i in range(2)] == ["X_BP", "limb_forces_measured"]
    assert system.GetOutputPort("raw_wrench").size() == 6
    assert system.HasDirectFeedthrough(0, 0) and system.HasDirectFeedthrough(1, 0)
    assert system.num_discrete_state_groups() == 0


def test_matches_core(geometry, rng):
    system = WrenchEstimationSystem(geometry)
    context = system.CreateDefaultContext()
    for q in geometry.sample_workspace(20, rng):
        f = rng.uniform(-2000.0, 500.0, 6)
        np.testing.assert_array_equal(_eval(system, context, q, f), leg_wrench(geometry, q, f))


def test_recovers_a_known_load(geometry, rng):
    """The paper's 4.1 load (15 kg at a point of P, g = 10) from the limb forces that react it."""
    system = WrenchEstimationSystem(geometry)
    context = system.CreateDefaultContext()
    expected = wrench_of_force_at_point([0.0, 0.0, -150.0], [0.302874, -0.175192, 0.08964])
    np.testing.assert_allclose(expected, [0, 0, -150.0, 26.2788, 45.4311, 0], atol=1e-4)
    for q in np.vstack([geometry.home_pose, geometry.sample_workspace(5, rng)]):
        f = limb_forces_for_wrench(geometry, q, expected)
        np.testing.assert_allclose(_eval(system, context, q, f), expected, atol=1e-9)


def test_recomputes_only_when_inputs_change(geometry, monkeypatch):
    calls = []

    def counting(*args):
        calls.append(1)
        return leg_wrench(*args)

    monkeypatch.setattr(wrench_estimation, "leg_wrench", counting)
    system = WrenchEstimationSystem(geometry)
    context = system.CreateDefaultContext()
    port = system.GetOutputPort("raw_wrench")
    _eval(system, context, geometry.home_pose, -100.0 * np.ones(6))
    context.SetTime(1.0)  # time is not a prerequisite
    port.Eval(context)
    assert len(calls) == 1
    system.GetInputPort("limb_forces_measured").FixValue(context, -101.0 * np.ones(6))
    port.Eval(context)
    assert len(calls) == 2
