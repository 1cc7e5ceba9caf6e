"""The operator point and the pivot: the wrench judged where the hand is, the component turned where asked.

Checked against things that do not share this code: Drake's own ``SpatialForce.Shift``
for moving a wrench, the pivot's place in B computed from the poses, and, on the
simulated station, pushes applied at a point of the component through the plant.
"""

import base64
import math
import re

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.systems.analysis import Simulator

from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.core.admittance import AdmittanceConfig, AdmittanceStepper
from spft_drake.core.fault_monitor import FAULT_CODES, FaultChecker, FaultMonitorConfig, monitor_limits
from spft_drake.core.intention import Motion
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.operator_model import pose_error
from spft_drake.core.wrench import wrench_about_point, wrench_of_force_at_point
from spft_drake.systems.alignment_controller import AlignmentController, AlignmentControllerConfig
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID
from spft_drake.systems.intention_recognition import (
    INTENTION_DIRECTION,
    INTENTION_MOTION,
    IntentionRecognitionConfig,
    IntentionRecognitionSystem,
)


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _angle_deg(a, b):
    return math.degrees(math.acos(np.clip(np.dot(_unit(a), _unit(b)), -1.0, 1.0)))


def test_the_wrench_moves_to_a_point_as_drake_shifts_a_spatial_force(rng):
    for _ in range(20):
        w, p = rng.normal(size=6) * 50, rng.normal(size=3)
        shifted = SpatialForce(tau=w[3:], f=w[:3]).Shift(p)
        expected = np.concatenate([shifted.translational(), shifted.rotational()])
        np.testing.assert_allclose(wrench_about_point(w, p), expected, atol=1e-12)
    batch, p = rng.normal(size=(7, 6)), rng.normal(size=3)
    np.testing.assert_array_equal(wrench_about_point(batch, p)[3], wrench_about_point(batch[3], p))
    # A force through p has no moment about p.
    F = rng.normal(size=3)
    np.testing.assert_allclose(wrench_about_point(wrench_of_force_at_point(F, p), p)[3:], 0.0, atol=1e-12)


def _intentions(system, wrenches):
    context = system.CreateDefaultContext()
    port = system.GetInputPort("external_wrench")
    out = []
    for w in wrenches:
        port.FixValue(context, w)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        out.append(system.GetOutputPort("intention").Eval(context).copy())
    return np.array(out)


def test_at_o1_the_intention_is_the_papers_bit_for_bit(rng):
    config = IntentionRecognitionConfig(debounce_time=0.003, filter_time_constant=0.01)
    # Pushes held for 40 samples each, with noise on top.
    held = np.repeat(rng.normal(size=(10, 6)) * [80, 80, 80, 30, 30, 30], 40, axis=0)
    wrenches = held + rng.normal(size=held.shape) * 5.0
    paper = _intentions(IntentionRecognitionSystem(config), wrenches)
    at_o1 = _intentions(IntentionRecognitionSystem(config, operator_point=[0.0, 0.0, 0.0]), wrenches)
    np.testing.assert_array_equal(at_o1, paper)
    assert set(paper[:, INTENTION_MOTION]) == {0.0, 1.0, 2.0}


def test_a_push_through_the_operator_point_reads_as_a_translation_and_a_couple_as_a_rotation(rng):
    config = IntentionRecognitionConfig(debounce_time=0.0)
    for _ in range(30):
        p = rng.uniform(-0.8, 0.8, size=3)
        at_p = IntentionRecognitionSystem(config, operator_point=p)
        F = _unit(rng.normal(size=3)) * rng.uniform(70, 200)
        push = wrench_of_force_at_point(F, p)  # [F; p x F] at o1
        seen = _intentions(at_p, [push])[0]
        assert seen[INTENTION_MOTION] == Motion.TRANSLATE
        np.testing.assert_allclose(seen[INTENTION_DIRECTION], _unit(F), atol=1e-12)
        couple = _unit(rng.normal(size=3)) * rng.uniform(30, 80)
        seen = _intentions(at_p, [np.r_[0.0, 0.0, 0.0, couple]])[0]
        assert seen[INTENTION_MOTION] == Motion.ROTATE
        np.testing.assert_allclose(seen[INTENTION_DIRECTION], _unit(couple), atol=1e-12)
    # The defect it removes: 100 N sideways at the handle reads at o1 as a rotation.
    handle = np.array([0.4, 0.0, 0.35])
    sideways = wrench_of_force_at_point([0.0, 100.0, 0.0], handle)
    assert _intentions(IntentionRecognitionSystem(config), [sideways])[0][INTENTION_MOTION] == Motion.ROTATE
    judged = _intentions(IntentionRecognitionSystem(config, operator_point=handle), [sideways])[0]
    assert judged[INTENTION_MOTION] == Motion.TRANSLATE


def _pivot_in_B(q, c):
    return q[:3] + rotation_matrix(q[3:]) @ c


def _angle_between(q0, q1):
    return float(np.linalg.norm(pose_error(q0, q1)[1]))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_law_turns_about_the_pivot_and_translates_it_along_the_push(geometry, seed):
    rng = np.random.default_rng(seed)
    dt, config = 0.005, AdmittanceConfig()
    stepper = AdmittanceStepper(geometry, dt, config)
    lo, hi = geometry.pose_bounds()
    for _ in range(4):
        c = rng.uniform(-0.5, 0.5, size=3)
        q0 = geometry.home_pose + 0.2 * (rng.uniform(lo, hi) - geometry.home_pose)
        q, v = q0.copy(), [0.0] * 6
        axis = _unit(rng.normal(size=3))
        for _ in range(200):  # 1 s: up to speed, at the cap
            q, v, flags, _ = stepper.step(q, v, int(Motion.ROTATE), axis.tolist(), 30.0, c.tolist())
            assert not flags[1] and not flags[2]
        turned = math.degrees(_angle_between(q0, q))
        assert turned > 1.5
        drift = np.linalg.norm(_pivot_in_B(q, c) - _pivot_in_B(q0, c))
        assert drift / turned < 1e-5  # m per degree: the set-point keeps the pivot where it was
        # The angular speed stayed within its cap, and the axis is the push's (in P, turned to B).
        assert np.linalg.norm(v[3:]) <= config.max_angular_speed * (1 + 1e-12)
        assert _angle_deg(v[3:], rotation_matrix(q[3:]) @ axis) < 1e-4
        # A translation moves the pivot along the push (turned to B), at most at the speed cap, and turns nothing.
        q1, v = q.copy(), [0.0] * 6
        for _ in range(100):
            q, v, _, _ = stepper.step(q, v, int(Motion.ROTATE), axis.tolist(), 0.0, c.tolist())  # brake to rest
        q1 = q.copy()
        push = _unit(rng.normal(size=3))
        for _ in range(200):
            q, v, _, _ = stepper.step(q, v, int(Motion.TRANSLATE), push.tolist(), 60.0, c.tolist())
        moved = _pivot_in_B(q, c) - _pivot_in_B(q1, c)
        assert _angle_deg(moved, rotation_matrix(q1[3:]) @ push) < 1e-4
        assert _angle_between(q1, q) < 1e-12
        assert np.linalg.norm(v[:3]) <= config.max_speed * (1 + 1e-12)


def test_with_no_pivot_or_o1_the_law_is_the_papers_bit_for_bit(geometry, rng):
    stepper = AdmittanceStepper(geometry, 0.005, AdmittanceConfig())
    controller = AlignmentController(geometry, AlignmentControllerConfig(period=0.005, command_period=0.001))
    at_o1 = AlignmentController(
        geometry, AlignmentControllerConfig(period=0.005, command_period=0.001), pivot=[0.0, 0.0, 0.0]
    )
    q, v = geometry.home_pose.copy(), [0.0] * 6
    contexts = [(s, s.CreateDefaultContext()) for s in (controller, at_o1)]
    for system, context in contexts:
        status = np.zeros(FK_STATUS_SIZE)
        status[FK_STATUS_VALID] = 1.0
        system.GetInputPort("fk_status").FixValue(context, status)
    for k in range(200):
        motion = (k // 40) % 3
        d = _unit(rng.normal(size=3))
        intention = np.array([motion, *d, 100.0, 30.0 if motion else 0.0])
        q, v, _, _ = stepper.step(q, v, motion, d.tolist() if motion else None, intention[5])
        for system, context in contexts:
            system.GetInputPort("intention").FixValue(context, intention)
            context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
            np.testing.assert_array_equal(system.GetOutputPort("pose_setpoint").Eval(context), q)


def test_the_pivot_changes_only_at_rest(geometry):
    controller = AlignmentController(
        geometry, AlignmentControllerConfig(period=0.005, command_period=0.001), pivot=[0.4, 0.0, 0.35]
    )
    context = controller.CreateDefaultContext()
    status = np.zeros(FK_STATUS_SIZE)
    status[FK_STATUS_VALID] = 1.0
    controller.GetInputPort("fk_status").FixValue(context, status)
    controller.GetInputPort("pivot_request").FixValue(context, [0.4, 0.0, 0.35])

    def update(intention):
        controller.GetInputPort("intention").FixValue(context, intention)
        context.SetDiscreteState(controller.EvalUniquePeriodicDiscreteUpdate(context))
        return controller.GetOutputPort("pivot").Eval(context).copy()

    turn = np.array([2.0, 0.0, 0.0, 1.0, 30.0, 5.0])
    idle = np.zeros(6)
    for _ in range(20):
        update(turn)
    controller.GetInputPort("pivot_request").FixValue(context, [0.0, 0.0, 0.0])
    for _ in range(5):  # still turning, then braking: the turn keeps its pivot
        np.testing.assert_array_equal(update(turn), [0.4, 0.0, 0.35])
    pivots = [update(idle) for _ in range(100)]
    np.testing.assert_array_equal(pivots[0], [0.4, 0.0, 0.35])
    np.testing.assert_array_equal(pivots[-1], [0.0, 0.0, 0.0])  # taken once at rest
    controller.GetInputPort("pivot_request").FixValue(context, [math.nan, 0.0, 0.0])
    np.testing.assert_array_equal(update(idle), [0.0, 0.0, 0.0])  # a garbled request is ignored


def test_the_torque_limit_is_judged_at_the_operator_point(geometry):
    handle = (0.4, 0.0, 0.35)
    kw = dict(
        sample_period=1e-3,
        check_period=5e-3,
        resolution=5e-5,
        encoder_noise=0.0,
        speeds=[(0.02, 0.035, 0.53)],
        force_threshold=60.0,
        torque_threshold=25.0,
        leg_stiffness=2e7,
    )
    at_handle = FaultChecker(monitor_limits(FaultMonitorConfig(), geometry, torque_point=handle, **kw), geometry)
    at_o1 = FaultChecker(monitor_limits(FaultMonitorConfig(), geometry, **kw), geometry)
    # 230 N sideways at a handle 1 m off o1 (under the 240 N force limit): 230 N m about o1.
    far = (0.6, 0.0, 0.8)
    far_checker = FaultChecker(monitor_limits(FaultMonitorConfig(), geometry, torque_point=far, **kw), geometry)
    push = wrench_of_force_at_point([0.0, 230.0, 0.0], far)

    def cause(checker, wrench):
        finding, _ = checker.check([], checker.initial_memory(), wrench=wrench)
        return None if finding is None else finding.cause

    assert cause(far_checker, push) is None
    assert cause(at_o1, push) == FAULT_CODES["torque_overforce"]
    twist = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 110.0])  # a couple beyond 100 N m is one wherever it is judged
    assert cause(at_handle, twist) == cause(at_o1, twist) == FAULT_CODES["torque_overforce"]
    assert cause(at_handle, wrench_of_force_at_point([250.0, 0, 0], handle)) == FAULT_CODES["wrench_overforce"]


def test_the_scenario_names_its_points():
    scenario = load_alignment_scenario()
    handle = np.array(scenario.operator.handle_point)
    np.testing.assert_array_equal(resolve_run(scenario).operator_point, handle)
    np.testing.assert_array_equal(resolve_run(scenario).pivot, handle)
    pivots = resolve_run(scenario).pivots
    assert list(pivots) == ["handle", "component", "o1"]
    set_apart = load_alignment_scenario(overrides="operator_point: [0.1, 0.2, 0.3]\npivot: [0.0, 0.0, 0.5]")
    np.testing.assert_array_equal(resolve_run(set_apart).operator_point, [0.1, 0.2, 0.3])
    assert list(resolve_run(set_apart).pivots) == ["scenario", "handle", "component", "o1"]
    at_o1 = load_alignment_scenario(overrides="pivot: [0, 0, 0]")
    assert list(resolve_run(at_o1).pivots)[0] == "o1"


def test_meshcat_draws_the_operator_point_and_the_pivot_live_and_in_the_replay():
    from pydrake.geometry import Meshcat
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from spft_drake.visualization.meshcat_points import MARKERS_PATH, add_operator_frame_markers

    meshcat = Meshcat()
    builder = DiagramBuilder()
    pose = builder.AddSystem(ConstantVectorSource([0.01, 0.02, 0.9, 0.1, 0.0, 0.0]))
    pivot = builder.AddSystem(ConstantVectorSource([0.1, 0.0, 0.3]))
    add_operator_frame_markers(builder, meshcat, pose.get_output_port(), pivot.get_output_port(), [0.4, 0.0, 0.35])
    diagram = builder.Build()
    meshcat.StartRecording()
    Simulator(diagram).AdvanceTo(0.1)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    assert meshcat.HasPath(f"{MARKERS_PATH}/operator_point") and meshcat.HasPath(f"{MARKERS_PATH}/pivot")
    # The replay's commands are base64 msgpack: the markers are set up and animated there.
    chunks = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', meshcat.StaticHtml())
    commands = b"\n".join(base64.b64decode(c) for c in chunks)
    assert b"set_animation" in commands and commands.count(f"{MARKERS_PATH}/pivot".encode()) >= 2
