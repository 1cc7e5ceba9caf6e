"""ForwardKinematicsSystem alone: named ports, one sample at a time, failures."""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator

from spft_drake.core.fk_solver import fk_solver
from spft_drake.core.kinematics import FkStatus, forward_kinematics, inverse_kinematics
from spft_drake.systems.forward_kinematics import (
    FK_STATUS_CODE,
    FK_STATUS_CODES,
    FK_STATUS_FAILURES,
    FK_STATUS_FROM_CODE,
    FK_STATUS_ITERATIONS,
    FK_STATUS_NO_SAMPLE,
    FK_STATUS_RESIDUAL,
    FK_STATUS_SIZE,
    FK_STATUS_VALID,
    ForwardKinematicsConfig,
    ForwardKinematicsSystem,
)


def _sample(system, context):
    """Apply one periodic sample (what the Simulator does at each period)."""
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


@pytest.fixture
def fk(geometry):
    system = ForwardKinematicsSystem(geometry)
    context = system.CreateDefaultContext()
    return system, context


def _outputs(system, context):
    return system.GetOutputPort("X_BP").Eval(context), system.GetOutputPort("fk_status").Eval(context)


def test_ports_and_default_outputs(fk, geometry):
    system, context = fk
    assert system.get_name() == "forward_kinematics"
    assert system.num_input_ports() == 3 and system.num_output_ports() == 3
    assert system.GetInputPort("limb_lengths_measured").size() == 6
    assert system.GetInputPort("limb_forces_measured").size() == 6
    assert system.GetInputPort("limb_forces_average").size() == 6
    assert np.all(np.isnan(system.GetOutputPort("limb_forces_sampled").Eval(context)))  # unconnected
    assert system.GetOutputPort("X_BP").size() == 6
    pose, status = _outputs(system, context)
    assert status.shape == (FK_STATUS_SIZE,)
    np.testing.assert_array_equal(pose, geometry.home_pose)
    assert status[FK_STATUS_VALID] == 0.0
    assert status[FK_STATUS_CODE] == FK_STATUS_NO_SAMPLE
    assert math.isnan(status[FK_STATUS_RESIDUAL])
    # Outputs are state: they do not feed through from the lengths.
    assert not system.HasDirectFeedthrough(0, 0) and not system.HasDirectFeedthrough(0, 1)
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing.period_sec() == system.config.sample_period == 1e-3
    assert timing.offset_sec() == 0.0


def test_sample_matches_core(fk, geometry, rng):
    system, context = fk
    solver = fk_solver(geometry)
    tolerance = system.config.tolerance
    q0, track = geometry.home_pose, None
    for q in geometry.sample_workspace(20, rng):
        # Far jumps, then small steps (where the kept Jacobian inverse is used).
        for lengths in (inverse_kinematics(geometry, q), inverse_kinematics(geometry, q + 3e-5)):
            system.GetInputPort("limb_lengths_measured").FixValue(context, lengths)
            code, expected, track, iterations, residual = solver.solve_warm(
                lengths, q0, track, tolerance=tolerance, max_iterations=system.config.max_iterations
            )
            _sample(system, context)
            pose, status = _outputs(system, context)
            # The core's tracked solve, warm-started from the previous pose ...
            np.testing.assert_array_equal(pose, expected)
            assert status[FK_STATUS_ITERATIONS] == iterations
            assert status[FK_STATUS_RESIDUAL] == residual <= tolerance
            # ... and, independently, a pose whose IK gives the lengths back.
            assert np.abs(inverse_kinematics(geometry, pose) - lengths).max() <= tolerance
            np.testing.assert_allclose(pose, forward_kinematics(geometry, lengths, q0).pose, atol=1e-8)
            assert status[FK_STATUS_VALID] == 1.0
            assert FK_STATUS_FROM_CODE[status[FK_STATUS_CODE]] is code is FkStatus.OK
            assert status[FK_STATUS_FAILURES] == 0
            q0 = pose


def test_warm_start_from_own_state(fk, geometry):
    system, context = fk
    q = geometry.home_pose + np.array([0.03, -0.02, 0.01, 0.05, -0.03, 0.02])
    system.GetInputPort("limb_lengths_measured").FixValue(context, inverse_kinematics(geometry, q))
    _sample(system, context)
    cold = system.GetOutputPort("fk_status").Eval(context)[FK_STATUS_ITERATIONS]
    # Next sample: the platform moved 10 um; the solve starts from the held pose.
    q_next = q + 1e-5
    system.GetInputPort("limb_lengths_measured").FixValue(context, inverse_kinematics(geometry, q_next))
    _sample(system, context)
    pose, status = _outputs(system, context)
    warm = status[FK_STATUS_ITERATIONS]
    # One Newton step, or two chord steps with the last solve's Jacobian inverse.
    assert warm <= 2 and warm < cold
    np.testing.assert_allclose(pose, q_next, atol=1e-9)
    # Unchanged lengths: nothing to iterate.
    _sample(system, context)
    assert system.GetOutputPort("fk_status").Eval(context)[FK_STATUS_ITERATIONS] == 0


def test_default_tolerance_accuracy(geometry, rng):
    """1e-9 m on the lengths keeps the pose within 1e-8 m and rad (the config's promise)."""
    tol = ForwardKinematicsConfig().tolerance
    worst = 0.0
    for q in geometry.sample_workspace(200, rng):
        start = q + rng.uniform(-5e-5, 5e-5, 6)  # an encoder step away
        r = forward_kinematics(geometry, inverse_kinematics(geometry, q), start, tolerance=tol)
        assert r.ok
        worst = max(worst, np.abs(r.pose - q).max())
    assert worst < 1e-8


@pytest.mark.parametrize(
    "bad, code",
    [
        (lambda l: np.where(np.arange(6) == 2, np.nan, l), FkStatus.NONFINITE),
        (lambda l: l + np.where(np.arange(6) == 4, 1.0, 0.0), FkStatus.STROKE),
    ],
)
def test_failure_keeps_last_good_pose_and_flags_it(fk, geometry, bad, code):
    system, context = fk
    q = geometry.home_pose + np.array([0.01, 0.02, -0.01, 0.02, 0.01, -0.03])
    good = inverse_kinematics(geometry, q)
    port = system.GetInputPort("limb_lengths_measured")
    port.FixValue(context, good)
    _sample(system, context)
    good_pose = system.GetOutputPort("X_BP").Eval(context).copy()
    port.FixValue(context, bad(good))
    for k in (1, 2, 3):
        _sample(system, context)
        pose, status = _outputs(system, context)
        np.testing.assert_array_equal(pose, good_pose)
        assert status[FK_STATUS_VALID] == 0.0
        assert status[FK_STATUS_CODE] == FK_STATUS_CODES[code]
        assert status[FK_STATUS_FAILURES] == k
    # Recovery: valid again, counter reset.
    q2 = q + 1e-4
    port.FixValue(context, inverse_kinematics(geometry, q2))
    _sample(system, context)
    pose, status = _outputs(system, context)
    np.testing.assert_allclose(pose, q2, atol=1e-8)
    assert status[FK_STATUS_VALID] == 1.0 and status[FK_STATUS_FAILURES] == 0


def test_no_convergence_is_a_failure(geometry):
    system = ForwardKinematicsSystem(geometry, ForwardKinematicsConfig(max_iterations=1))
    context = system.CreateDefaultContext()
    q = geometry.home_pose + np.array([0.04, -0.04, 0.04, 0.08, -0.08, 0.08])
    system.GetInputPort("limb_lengths_measured").FixValue(context, inverse_kinematics(geometry, q))
    _sample(system, context)
    pose, status = _outputs(system, context)
    np.testing.assert_array_equal(pose, geometry.home_pose)
    assert status[FK_STATUS_VALID] == 0.0
    assert status[FK_STATUS_CODE] == FK_STATUS_CODES[FkStatus.NO_CONVERGENCE]
    assert status[FK_STATUS_ITERATIONS] == 1
    assert status[FK_STATUS_RESIDUAL] > system.config.tolerance


def test_outside_workspace_is_a_solved_pose(fk, geometry):
    system, context = fk
    q = geometry.home_pose + np.array([0.07, 0.0, 0.0, 0.0, 0.0, 0.0])  # beyond +-50 mm, inside the stroke
    system.GetInputPort("limb_lengths_measured").FixValue(context, inverse_kinematics(geometry, q))
    _sample(system, context)
    pose, status = _outputs(system, context)
    np.testing.assert_allclose(pose, q, atol=1e-8)
    assert status[FK_STATUS_VALID] == 1.0
    assert status[FK_STATUS_CODE] == FK_STATUS_CODES[FkStatus.OUTSIDE_WORKSPACE]


def test_simulator_solves_at_initialization_and_each_period(geometry):
    system = ForwardKinematicsSystem(geometry, ForwardKinematicsConfig(sample_period=0.01))
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    q = geometry.home_pose + np.array([0.0, 0.01, 0.0, 0.0, 0.0, 0.02])
    port = system.GetInputPort("limb_lengths_measured")
    port.FixValue(context, inverse_kinematics(geometry, q))
    simulator.Initialize()
    np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q, atol=1e-8)
    q2 = q + 2e-3
    port.FixValue(context, inverse_kinematics(geometry, q2))
    simulator.AdvanceTo(0.005)  # the sample at t = 0 has seen q2, none since
    np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q2, atol=1e-8)
    q3 = q2 - 1e-3
    port.FixValue(context, inverse_kinematics(geometry, q3))
    simulator.AdvanceTo(0.009)
    np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q2, atol=1e-8)
    simulator.AdvanceTo(0.0101)
    np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q3, atol=1e-8)


def test_config_checks_and_yaml(geometry):
    for bad in (
        ForwardKinematicsConfig(sample_period=0.0),
        ForwardKinematicsConfig(sample_period=math.inf),
        ForwardKinematicsConfig(tolerance=-1e-9),
        ForwardKinematicsConfig(max_iterations=0),
        ForwardKinematicsConfig(max_iterations=2.5),
    ):
        with pytest.raises(ValueError):
            ForwardKinematicsSystem(geometry, bad)
    config = yaml_load_typed(schema=ForwardKinematicsConfig, data="sample_period: 0.002\nmax_iterations: 8\n")
    assert config == ForwardKinematicsConfig(sample_period=0.002, max_iterations=8)
    assert ForwardKinematicsSystem(geometry, config).GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.002


def test_every_sample_is_the_core_solve_from_the_pose_in_state(fk, geometry):
    """What the system keeps between samples (the last lengths, the solver's
    evaluation at the last pose) changes only its cost: repeated lengths,
    lengths back after a failure, and a pose set from outside all give the
    core's solve from the pose in state."""
    system, context = fk
    port = system.GetInputPort("limb_lengths_measured")
    q = geometry.home_pose + np.array([0.01, -0.02, 0.01, 0.02, -0.01, 0.03])
    good = inverse_kinematics(geometry, q)
    stroke = good + np.where(np.arange(6) == 1, 1.0, 0.0)
    other = inverse_kinematics(geometry, q + 2e-5)
    elsewhere = geometry.home_pose + np.array([0.02, 0.0, 0.0, 0.0, 0.01, 0.0])
    for lengths, set_pose in [
        (good, None),
        (good, None),
        (other, None),
        (stroke, None),
        (other, None),
        (other, elsewhere),
        (other, None),
        (good, None),
    ]:
        if set_pose is not None:
            context.SetDiscreteState(0, set_pose)
        q0 = system.GetOutputPort("X_BP").Eval(context).copy()
        expected = forward_kinematics(geometry, lengths, q0, tolerance=system.config.tolerance)
        port.FixValue(context, lengths)
        _sample(system, context)
        pose, status = _outputs(system, context)
        if expected.ok:
            # The same solution within the solve's tolerance (a kept Jacobian
            # inverse changes the path, not the answer).
            np.testing.assert_allclose(pose, expected.pose, atol=1e-8)
            assert status[FK_STATUS_VALID] == 1.0 and status[FK_STATUS_FAILURES] == 0
            assert status[FK_STATUS_RESIDUAL] <= system.config.tolerance
        else:
            np.testing.assert_array_equal(pose, q0)
            assert status[FK_STATUS_VALID] == 0.0
        assert FK_STATUS_FROM_CODE[status[FK_STATUS_CODE]] is expected.status
        # Chord steps are cheaper, and at most one more than Newton's here.
        assert status[FK_STATUS_ITERATIONS] <= expected.iterations + (1 if expected.ok else 0)


def test_forces_sampled_are_those_read_with_the_solved_lengths(geometry, rng):
    """X_BP and limb_forces_sampled describe one sample: the forces read in the update that solved the pose."""
    from spft_drake.systems.forward_kinematics import ForwardKinematicsSystem

    system = ForwardKinematicsSystem(geometry)
    context = system.CreateDefaultContext()
    lengths_in, forces_in = system.GetInputPort("limb_lengths_measured"), system.GetInputPort("limb_forces_measured")
    sampled = system.GetOutputPort("limb_forces_sampled")
    q = geometry.sample_workspace(3, rng)
    forces_in.FixValue(context, np.full(6, 7.0))
    assert np.all(sampled.Eval(context) == 7.0)  # no pose yet: the forces as they come
    for k in range(2):
        lengths_in.FixValue(context, inverse_kinematics(geometry, q[k]))
        forces_in.FixValue(context, np.full(6, float(k)))
        update = system.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update)
        forces_in.FixValue(context, np.full(6, 100.0 + k))  # the next sample's forces arrive
        np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q[k], atol=1e-8)
        assert np.all(sampled.Eval(context) == float(k))
    # A sample FK cannot solve keeps the last pose and its forces.
    lengths_in.FixValue(context, np.full(6, geometry.stroke.max_length + 1.0))
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    np.testing.assert_allclose(system.GetOutputPort("X_BP").Eval(context), q[1], atol=1e-8)
    assert np.all(sampled.Eval(context) == 1.0)


def test_force_average_is_the_mean_of_the_last_samples_at_each_solve(geometry, rng):
    """In a diagram: a 5 ms solve 4 ms into each period keeps the mean of the 4 samples since the last
    (the C++ average against numpy's mean of the samples fed), and before a first solve the sample itself; a
    NaN sample spoils only the averages it is in."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource, ZeroOrderHold
    from pydrake.trajectories import PiecewisePolynomial

    from spft_drake.systems.forward_kinematics import add_force_average

    config = ForwardKinematicsConfig(sample_period=0.005, offset=0.004, force_samples=4)
    times = np.arange(0.0, 0.03, 0.001)
    samples = rng.normal(0.0, 50.0, (len(times), 6)) + 700.0
    # As a machine's link shows its readings before its first status: a NaN, which must not stay.
    samples[1, 2] = np.nan
    builder = DiagramBuilder()
    # The samples as a station shows them: taken at each 1 ms tick, shown until the next.
    trajectory = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, samples.T)))
    forces = builder.AddSystem(ZeroOrderHold(0.001, 6))
    builder.Connect(trajectory.get_output_port(), forces.get_input_port())
    lengths = builder.AddSystem(ConstantVectorSource(inverse_kinematics(geometry, geometry.home_pose)))
    fk = builder.AddSystem(ForwardKinematicsSystem(geometry, config))
    average = add_force_average(builder, forces.get_output_port(), config, 0.001, "force_average")
    builder.Connect(lengths.get_output_port(), fk.GetInputPort("limb_lengths_measured"))
    builder.Connect(forces.get_output_port(), fk.GetInputPort("limb_forces_measured"))
    builder.Connect(average, fk.GetInputPort("limb_forces_average"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    forces.GetMyMutableContextFromRoot(root).SetDiscreteState(samples[0])  # the first sample, shown at t = 0
    context = fk.GetMyContextFromRoot(root)
    simulator.Initialize()
    # The solve at initialization keeps the sample shown then, not an average reaching before it.
    np.testing.assert_array_equal(fk.GetOutputPort("limb_forces_sampled").Eval(context), samples[0])
    for k in range(5):
        simulator.AdvanceTo(0.005 * k + 0.0045)
        # The solve at 5k + 4 ms read the samples shown from 5k to 5k + 3 ms.
        expected = samples[5 * k : 5 * k + 4].mean(axis=0)
        np.testing.assert_allclose(fk.GetOutputPort("limb_forces_sampled").Eval(context), expected, rtol=1e-12)
        assert np.isnan(expected[2]) == (k == 0)


def test_force_average_refuses_windows_it_cannot_fill():
    """More samples than lie between two solves, or before the first, are refused by name; one sample adds
    nothing."""
    from pydrake.systems.framework import DiagramBuilder

    from spft_drake.systems.forward_kinematics import add_force_average, force_average_problem

    assert (
        force_average_problem(ForwardKinematicsConfig(sample_period=0.005, offset=0.004, force_samples=4), 1e-3) is None
    )
    assert "[1, 4]" in force_average_problem(
        ForwardKinematicsConfig(sample_period=0.005, offset=0.004, force_samples=5), 1e-3
    )
    assert "[1, 2]" in force_average_problem(
        ForwardKinematicsConfig(sample_period=0.002, offset=0.004 - 0.002, force_samples=3), 1e-3
    )
    with pytest.raises(ValueError, match="force_samples"):
        add_force_average(DiagramBuilder(), None, ForwardKinematicsConfig(force_samples=2), 1e-3, "x")
    assert add_force_average(DiagramBuilder(), None, ForwardKinematicsConfig(), 1e-3, "x") is None
