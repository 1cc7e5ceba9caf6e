"""SimulatedOperator alone (delay, start time, tremor, handle couple, letting go), then on the real station."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from scipy.spatial.transform import Rotation

from spft_drake.core.intention import IDLE
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.operator_model import (
    OperatorConfig,
    Phase,
    PushState,
    operator_wrench,
    pose_error,
    push_step,
    seen_velocity,
)
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.stewart_station import initial_pose, nominal_geometry
from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_HELD, AlignmentController
from spft_drake.systems.intention_recognition import intention_to_vector
from spft_drake.systems.simulated_operator import (
    EXTERNAL_WRENCH_COUPLE,
    EXTERNAL_WRENCH_FORCE,
    EXTERNAL_WRENCH_POINT,
    EXTERNAL_WRENCH_SIZE,
    INTENDED_WRENCH_SIZE,
    SimulatedOperator,
    SimulatedOperatorConfig,
    tremor_coefficients,
    wrench_at_point,
)

pytestmark = pytest.mark.sim

HANDLE = np.array([0.35, -0.1, 0.25])
STEADY = OperatorConfig(tremor_force=0.0, tremor_torque=0.0, reaction_delay=0.0)
PERIOD = 5e-3


def config(operator=STEADY, **kwargs):
    return SimulatedOperatorConfig(operator=operator, **kwargs)


def make(cfg, target, seed=0, start_time=0.0):
    system = SimulatedOperator(cfg, target, HANDLE, seed=seed, start_time=start_time)
    return system, system.CreateDefaultContext()


def step(system, context, pose):
    """One sample seeing ``pose``; returns (external_wrench, intended_wrench, aligned)."""
    system.GetInputPort("platform_pose_true").FixValue(context, pose)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    context.SetTime(context.get_time() + system.config.period)
    return (
        system.GetOutputPort("external_wrench").Eval(context).copy(),
        system.GetOutputPort("intended_wrench").Eval(context).copy(),
        system.GetOutputPort("aligned").Eval(context)[0],
    )


def run(system, context, poses):
    external, intended, aligned = zip(*[step(system, context, q) for q in poses], strict=True)
    return np.array(external), np.array(intended), np.array(aligned)


def replay(poses, target, op, *, regrip_factor=2.0, start=0):
    """What the system should do, from the core alone: delay, the seen velocity's low-pass, push_step.

    Returns (intended wrench without tremor, aligned) per sample; ``start`` is the first sample
    at or after the start time.
    """
    delay = round(op.reaction_delay / PERIOD)
    tau = op.speed_time_constant
    gain = 1.0 if tau == 0 else -math.expm1(-PERIOD / tau)
    buffer = [np.full(6, np.nan)] * delay
    state, velocity, previous = PushState(), np.zeros(6), None
    intended, aligned = [], []
    was_aligned = False
    for k, q in enumerate(poses):
        buffer.append(np.asarray(q, dtype=float))
        seen = buffer.pop(0)
        W = np.zeros(6)
        if np.all(np.isfinite(seen)):
            if previous is not None:
                velocity = velocity + gain * (seen_velocity(seen, previous, PERIOD) - velocity)
            previous = seen
            if k >= start:
                state, W = push_step(state, seen, velocity, target, op, PERIOD, regrip_factor)
                was_aligned = state.phase is Phase.ALIGNED
        intended.append(W)
        aligned.append(float(was_aligned))
    return np.array(intended), np.array(aligned)


def approach(start_pose, target, n, hold):
    """Poses from start_pose to target in n samples (linear in the pose numbers), then ``hold`` at target."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    return list(start_pose + s * (target - start_pose)) + [target] * hold


@pytest.fixture
def target(geometry):
    return geometry.home_pose + [0.02, -0.01, 0.005, math.radians(1.0), math.radians(-0.5), 0.0]


def test_ports_and_initial_outputs(geometry, target):
    system, context = make(None, target)
    assert system.get_name() == "simulated_operator"
    assert system.num_input_ports() == 1 and system.GetInputPort("platform_pose_true").size() == 6
    sizes = {system.get_output_port(i).get_name(): system.get_output_port(i).size() for i in range(3)}
    assert sizes == {"external_wrench": EXTERNAL_WRENCH_SIZE, "intended_wrench": INTENDED_WRENCH_SIZE, "aligned": 1}
    assert not system.HasDirectFeedthrough(0, 0)
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 5e-3
    assert system.delay_samples == 30  # 0.15 s at 5 ms
    external = system.GetOutputPort("external_wrench").Eval(context)
    np.testing.assert_array_equal(external, np.r_[np.zeros(6), HANDLE])
    np.testing.assert_array_equal(system.GetOutputPort("intended_wrench").Eval(context), np.zeros(6))
    assert system.GetOutputPort("aligned").Eval(context)[0] == 0


def test_without_tremor_it_is_the_core_law_on_the_delayed_pose_and_seen_velocity(geometry, target):
    # The platform glides to the target in 4 s, overshoots a little, comes back and rests there.
    op = dataclasses.replace(STEADY, reaction_delay=0.05)
    overshoot = target + [2e-4, 0, 0, 0, 0, 2e-4]
    poses = approach(geometry.home_pose, overshoot, 800, 0) + approach(overshoot, target, 100, 200)
    system, context = make(config(op), target)
    _, intended, aligned = run(system, context, poses)
    expected, expected_aligned = replay(poses, target, op)
    np.testing.assert_array_equal(intended, expected)
    np.testing.assert_array_equal(aligned, expected_aligned)
    # It pushed, twisted and let go.
    assert np.any(intended[:, :3].any(axis=1)) and np.any(intended[:, 3:].any(axis=1))
    assert aligned[-1] == 1 and not intended[-1].any()


def test_the_proportional_law_is_still_there(geometry, target, rng):
    system, context = make(config(dataclasses.replace(STEADY, push_law="proportional")), target)
    for q in geometry.sample_workspace(50, rng):
        _, intended, aligned = step(system, context, q)
        expected, expected_aligned = operator_wrench(q, target, STEADY)
        np.testing.assert_array_equal(intended, expected)
        assert aligned == float(expected_aligned) == 0.0


def test_the_couple_at_the_handle_gives_the_intended_wrench_at_o1(geometry, target, rng):
    # Twisting (pure torque at o1: the position is on target) and pushing (pure force at o1) from tilted poses.
    system, context = make(config(), target)
    twisting = target.copy()
    twisting[3:] = [0.03, 0.02, -0.04]
    for k, q in enumerate([twisting] + list(geometry.sample_workspace(20, rng))):
        external, intended, _ = step(system, context, q)
        if k == 0:
            assert not intended[:3].any() and np.linalg.norm(intended[3:]) >= STEADY.first_torque
        else:
            assert intended[:3].any() and not intended[3:].any()
        np.testing.assert_array_equal(external[EXTERNAL_WRENCH_POINT], HANDLE)
        F, couple = external[EXTERNAL_WRENCH_FORCE], external[EXTERNAL_WRENCH_COUPLE]
        np.testing.assert_array_equal(F, intended[:3])
        # Closed form: the moment about o1 of F at Q plus the couple is the intended moment.
        p_B = rotation_matrix(q[3:]) @ HANDLE
        np.testing.assert_allclose(couple + np.cross(p_B, F), intended[3:], atol=1e-12)
        # And the station's convention (ExternalWrenchApplier's external_wrench_true, at o1 in P).
        R = rotation_matrix(q[3:])
        at_o1_P = np.r_[R.T @ F, R.T @ couple + np.cross(HANDLE, R.T @ F)]
        np.testing.assert_allclose(at_o1_P, np.r_[R.T @ intended[:3], R.T @ intended[3:]], atol=1e-12)


def test_wrench_at_point_moves_a_force_to_the_handle():
    R = rotation_matrix([0.3, -0.2, 0.1])
    w = wrench_at_point([10.0, 0, 0, 0, 0, 5.0], R, [0, 1.0, 0])
    # F = 10 x at Q = R [0, 1, 0]: the couple loses (R y) x F.
    np.testing.assert_allclose(w[3:6], [0, 0, 5.0] - np.cross(R @ [0, 1.0, 0], [10.0, 0, 0]), atol=1e-15)


def test_pose_error_rotation_is_scipys(geometry, rng):
    # operator_model.pose_error takes the rotation vector in closed form (for speed) below 120 degrees.
    for angle in (0.0, 1e-9, 1e-5, 1e-2, 0.5, 2.0, 2.2, 3.1):
        for _ in range(20):
            axis = rng.normal(size=3)
            rotvec = angle * axis / np.linalg.norm(axis)
            q = geometry.home_pose + np.r_[0, 0, 0, rng.uniform(-0.1, 0.1, 3)]
            R_target = Rotation.from_rotvec(rotvec).as_matrix() @ rotation_matrix(q[3:])
            target = np.r_[q[:3], Rotation.from_matrix(R_target).as_euler("ZYX")]
            expected = Rotation.from_matrix(rotation_matrix(target[3:]) @ rotation_matrix(q[3:]).T).as_rotvec()
            np.testing.assert_allclose(pose_error(q, target)[1], expected, rtol=0, atol=2e-15)
            np.testing.assert_allclose(pose_error(q, target)[1], rotvec, rtol=0, atol=1e-12)


def test_a_step_in_the_pose_shows_exactly_after_the_delay(geometry):
    target = geometry.home_pose
    op = dataclasses.replace(STEADY, reaction_delay=0.04)
    system, context = make(config(op), target)
    n = system.delay_samples
    assert n == 8
    before = target + [-0.01, 0, 0, 0, 0, 0]  # pushed towards +x
    after = target + [0, 0.01, 0, 0, 0, 0]  # pushed towards -y
    k = 20
    poses = [before] * k + [after] * 30
    _, intended, _ = run(system, context, poses)
    # Nothing seen long enough ago for the first n samples; then the first push, along +x.
    np.testing.assert_array_equal(intended[:n], np.zeros((n, 6)))
    v_d = 0.01 / op.approach_time
    np.testing.assert_allclose(intended[n], [op.first_force + PERIOD * op.force_gain * v_d, 0, 0, 0, 0, 0])
    assert np.all(intended[n : k + n, 0] > 0) and not intended[n : k + n, 1:].any()
    # The jump shows exactly n samples late: along -y from then on.
    assert np.all(intended[k + n :, 1] < 0) and not intended[k + n :, [0, 2, 3, 4, 5]].any()
    np.testing.assert_array_equal(intended, replay(poses, target, op)[0])


def test_the_push_rises_while_the_platform_stands_and_falls_when_it_is_faster_than_wanted(geometry):
    """With the default reaction delay: the operator responds to the speed they saw 0.15 s ago."""
    op = dataclasses.replace(OperatorConfig(), tremor_force=0.0, tremor_torque=0.0)
    target = geometry.home_pose
    system, context = make(config(op), target)
    n = system.delay_samples
    start = target + [-0.1, 0, 0, 0, 0, 0]
    standing = 200
    # Stands for 1 s, then moves towards the target at 3x the speed wanted, for 1 s.
    v = 3 * op.max_approach_speed
    moving = [start + [v * PERIOD * (i + 1), 0, 0, 0, 0, 0] for i in range(200)]
    _, intended, _ = run(system, context, [start] * standing + moving)
    F = intended[:, 0]
    assert not intended[:, 1:].any() and np.all(F >= 0) and np.all(F <= op.max_force)
    # Standing: the push rises from the first push at force_gain * the speed wanted, and saturates.
    rising = F[n : standing + n + 1]
    assert rising[0] == pytest.approx(op.first_force + PERIOD * op.force_gain * op.max_approach_speed)
    assert np.all(np.diff(rising) >= 0) and rising[-1] == op.max_force
    # Once the motion shows (n samples late), it falls, down to zero.
    assert F[standing + n] == op.max_force and F[standing + n + 5] < op.max_force
    falling = F[standing + n :]
    assert np.all(np.diff(falling) <= 0) and falling[-1] == 0.0
    np.testing.assert_array_equal(intended, replay([start] * standing + moving, target, op)[0])


def test_no_push_before_the_start_time(geometry, target):
    system, context = make(config(), target, start_time=0.1)
    _, intended, _ = run(system, context, [geometry.home_pose] * 30)  # samples at 0, 5, ..., 145 ms
    assert not intended[:20].any()
    assert np.all(np.linalg.norm(intended[20:, :3], axis=1) >= STEADY.first_force)
    assert np.all(np.diff(np.linalg.norm(intended[20:, :3], axis=1)) > 0)


# Without anticipation the poses' jumps (huge seen velocities) do not move the let-go point.
PLAIN = dataclasses.replace(STEADY, anticipation=0.0)


def test_lets_go_when_aligned_and_takes_hold_again_beyond_twice_the_tolerance(geometry):
    target = geometry.home_pose
    tol = PLAIN.position_tolerance
    system, context = make(config(PLAIN), target)
    off = target + [3 * tol, 0, 0, 0, 0, 0]
    near = target + [0.5 * tol, 0, 0, 0, 0, 0]
    drift = target + [1.5 * tol, 0, 0, 0, 0, 0]  # beyond the tolerance, within 2x
    away = target + [2.5 * tol, 0, 0, 0, 0, 0]
    poses = [off, near, drift, drift, away, near]
    _, intended, aligned = run(system, context, poses)
    # Pushes, lets go, stays off within 2x the tolerance, takes hold beyond, lets go again.
    np.testing.assert_array_equal(aligned, [0, 1, 1, 1, 0, 1])
    assert intended[0, 0] <= -PLAIN.first_force and intended[4, 0] <= -PLAIN.first_force
    assert not intended[[1, 2, 3, 5]].any()
    np.testing.assert_array_equal(intended, replay(poses, target, PLAIN)[0])
    # Orientation the same way.
    twist = target + [0, 0, 0, 0, 0, 2.5 * PLAIN.orientation_tolerance]
    _, intended, aligned = run(system, context, [twist])
    assert aligned[0] == 0 and intended[0, 3:].any() and not intended[0, :3].any()


def test_lets_go_for_good_with_an_infinite_regrip_factor(geometry):
    target = geometry.home_pose
    system, context = make(config(PLAIN, regrip_factor=math.inf), target)
    far = target + [0.01, 0, 0, 0, 0, 0]
    _, intended, aligned = run(system, context, [far, target, far, far])
    np.testing.assert_array_equal(aligned, [0, 1, 1, 1])
    assert intended[0].any() and not intended[1:].any()


def test_lets_go_early_when_the_platform_is_about_to_reach_the_mark(geometry):
    # Coming in at 1 mm/s with no reaction delay: let go about anticipation * 1 mm/s before the mark,
    # i.e. well outside the tolerance, and do not regrip while it glides in.
    op = STEADY
    target = geometry.home_pose
    speed = 1e-3
    poses = [target - [0.5e-3 - speed * PERIOD * i, 0, 0, 0, 0, 0] for i in range(100)] + [target] * 20
    system, context = make(config(op), target)
    _, intended, aligned = run(system, context, poses)
    first = int(np.argmax(aligned > 0.5))
    assert aligned[first:].all() and not intended[first:].any()
    error_at_release = np.linalg.norm(pose_error(poses[first], target)[0])
    assert op.position_tolerance < error_at_release <= op.anticipation * speed + 1e-9
    np.testing.assert_array_equal(aligned, replay(poses, target, op)[1])


def test_the_aligned_latch_is_the_core_decision(geometry, rng):
    # Poses scattered about the tolerance: the operator lets go at the first one the core calls done.
    target = geometry.home_pose
    system, context = make(config(PLAIN, regrip_factor=math.inf), target)
    scale = np.r_[[PLAIN.position_tolerance] * 3, [PLAIN.orientation_tolerance] * 3]
    poses = target + rng.uniform(-1.2, 1.2, (200, 6)) * scale
    poses[0] = target + 3 * scale
    _, _, aligned = run(system, context, poses)
    expected = replay(poses, target, PLAIN, regrip_factor=math.inf)[1]
    first = int(np.argmax(expected > 0.5))
    assert 0 < first < 200
    np.testing.assert_array_equal(aligned, np.r_[np.zeros(first), np.ones(200 - first)])


def test_tremor_statistics(geometry):
    op = OperatorConfig(reaction_delay=0.0, tremor_force=2.0, tremor_torque=0.5, tremor_time_constant=0.05)
    target = geometry.home_pose
    q = target + [-0.1, 0, 0, 0, 0, 0]  # far and standing: a push along +x rising to max_force, no twist
    system, context = make(config(op), target, seed=11)
    n = 12000
    _, intended, _ = run(system, context, [q] * n)
    tremor = intended - replay([q] * n, target, op)[0]
    a, b = tremor_coefficients(system.config)
    assert a == pytest.approx(math.exp(-5e-3 / 0.05))
    sigma = np.repeat([op.tremor_force, op.tremor_torque], 3) / math.sqrt(3.0)
    np.testing.assert_allclose(b, sigma * math.sqrt(1 - a * a))
    # For AR(1) samples the std is known to sqrt((1 + a^2) / (1 - a^2) / (2 n)) = 2 %, the mean to
    # sigma sqrt((1 + a) / ((1 - a) n)): allow four of each.
    np.testing.assert_allclose(tremor.std(axis=0), sigma, rtol=0.08)
    assert np.all(np.abs(tremor.mean(axis=0)) < 4 * sigma * math.sqrt((1 + a) / (1 - a) / n))
    rms_force = math.sqrt(np.mean(np.sum(tremor[:, :3] ** 2, axis=1)))
    assert rms_force == pytest.approx(op.tremor_force, rel=0.08)
    lag1 = [np.corrcoef(tremor[1:, i], tremor[:-1, i])[0, 1] for i in range(6)]
    np.testing.assert_allclose(lag1, a, atol=0.02)
    # The innovations x_k - a x_(k-1) are white with std b.
    innovation = tremor[1:] - a * tremor[:-1]
    np.testing.assert_allclose(innovation.std(axis=0), b, rtol=0.04)
    assert np.max(np.abs([np.corrcoef(innovation[1:, i], innovation[:-1, i])[0, 1] for i in range(6)])) < 0.05


def test_same_seed_same_push_and_the_generator_lives_in_the_context(geometry, target):
    op = dataclasses.replace(OperatorConfig(), reaction_delay=0.01)
    poses = [geometry.home_pose] * 40

    def pushes(seed):
        system, context = make(config(op), target, seed=seed)
        return run(system, context, poses)[1]

    np.testing.assert_array_equal(pushes(3), pushes(3))
    assert np.max(np.abs(pushes(3) - pushes(4))) > 0.1
    # A cloned Context carries its own generator: both continue alike.
    system, context = make(config(op), target, seed=3)
    run(system, context, poses[:10])
    clone = context.Clone()
    np.testing.assert_array_equal(run(system, context, poses[10:])[1], run(system, clone, poses[10:])[1])


def test_bad_arguments_are_rejected(target):
    with pytest.raises(ValueError, match="whole number of periods"):
        SimulatedOperator(config(dataclasses.replace(STEADY, reaction_delay=0.012)), target, HANDLE)
    with pytest.raises(ValueError, match="whole number of periods"):
        SimulatedOperator(config(dataclasses.replace(STEADY, reaction_delay=-0.005)), target, HANDLE)
    with pytest.raises(ValueError, match="period"):
        SimulatedOperator(config(period=0.0), target, HANDLE)
    with pytest.raises(ValueError, match="tremor_force"):
        SimulatedOperator(config(dataclasses.replace(STEADY, tremor_force=-1.0)), target, HANDLE)
    with pytest.raises(ValueError, match="push_law"):
        SimulatedOperator(config(dataclasses.replace(STEADY, push_law="shove")), target, HANDLE)
    with pytest.raises(ValueError, match="regrip_factor"):
        SimulatedOperator(config(regrip_factor=1.0), target, HANDLE)
    with pytest.raises(ValueError, match="handle_point_P"):
        SimulatedOperator(config(), target, [0.0, 0.0])
    with pytest.raises(ValueError, match="target_pose"):
        SimulatedOperator(config(), target[:5], HANDLE)


def test_on_the_station_the_true_external_wrench_is_the_intended_one():
    """Operator -> real station, the controller holding: the station sees the intended wrench at o1."""
    scenario = load_scenario(overrides="sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0}\n")
    geometry = nominal_geometry(scenario)
    q0 = initial_pose(scenario)
    start = 0.05
    # A push (and the tremor's torque) at a handle off o1: the couple matters.
    op = dataclasses.replace(OperatorConfig(), reaction_delay=0.02, tremor_force=3.0, tremor_torque=1.0)
    target = q0 + [0.02, -0.01, 0.0, 0.0, 0.0, 0.0]

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    operator = builder.AddSystem(SimulatedOperator(SimulatedOperatorConfig(operator=op), target, HANDLE, 5, start))
    controller = builder.AddSystem(AlignmentController(geometry, None, q0))
    builder.Connect(station.GetOutputPort("platform_pose_true"), operator.GetInputPort("platform_pose_true"))
    builder.Connect(operator.GetOutputPort("external_wrench"), station.GetInputPort("external_wrench"))
    builder.Connect(controller.GetOutputPort("limb_length_command"), station.GetInputPort("limb_length_command"))
    logs = {
        name: LogVectorOutput(port, builder, 1e-3)
        for name, port in {
            "true": station.GetOutputPort("external_wrench_true"),
            "pose": station.GetOutputPort("platform_pose_true"),
            "intended": operator.GetOutputPort("intended_wrench"),
        }.items()
    }
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    controller_context = controller.GetMyMutableContextFromRoot(context)
    controller.GetInputPort("intention").FixValue(controller_context, intention_to_vector(IDLE))
    controller.GetInputPort("fk_status").FixValue(controller_context, [1.0, 0, 0, 0, 0])
    controller.GetInputPort("hold").FixValue(controller_context, [1.0])
    Simulator(diagram, context).AdvanceTo(0.15)

    t = logs["true"].FindLog(context).sample_times()
    true, pose, intended = (logs[k].FindLog(context).data().T for k in ("true", "pose", "intended"))
    assert controller.GetOutputPort("controller_status").Eval(controller_context)[CONTROLLER_STATUS_HELD] == 1
    # Held: the platform barely moves under the push.
    assert np.max(np.abs(pose - q0)) < 1e-4
    assert not true[t < start - 1e-9].any() and not intended[t < start - 1e-9].any()
    pushing = t > start + 1e-9
    assert pushing.sum() >= 90
    F = np.linalg.norm(intended[pushing, :3], axis=1)
    # Held, the platform does not move: the push rises from the first push.
    assert np.all(F > op.first_force - 5 * op.tremor_force) and np.all(F < op.max_force + 5 * op.tremor_force)
    # The direction the operator wants (towards the target, in B).
    dp = pose_error(q0, target)[0]
    np.testing.assert_allclose(np.mean(intended[pushing, :3], axis=0) / np.mean(F), dp / np.linalg.norm(dp), atol=0.05)
    # The station's true wrench at o1 in P is the intended wrench at o1 in B, in P, to the
    # platform's motion within one operator sample (the couple is set at the pose read then).
    expected = np.array(
        [
            np.r_[rotation_matrix(q[3:]).T @ w[:3], rotation_matrix(q[3:]).T @ w[3:]]
            for q, w in zip(pose, intended, strict=True)
        ]
    )
    np.testing.assert_allclose(true, expected, atol=1e-4)
    # Without the handle's couple the station would see p_PoQ x F, tens of N·m.
    assert np.min(np.linalg.norm(np.cross(HANDLE, true[pushing, :3]), axis=1)) > 10.0
