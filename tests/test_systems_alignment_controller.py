"""AlignmentController alone: the core's motion law, its limits, holding, and the IK command."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.core.admittance import AdmittanceConfig, admittance_step
from spft_drake.core.geometry import StrokeLimits
from spft_drake.core.intention import IDLE, Intention, Motion
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.stations import is_simulation_only
from spft_drake.systems.alignment_controller import (
    CONTROLLER_STATUS_HELD,
    CONTROLLER_STATUS_HOLDING_FOR_FK,
    CONTROLLER_STATUS_MOVING,
    CONTROLLER_STATUS_SIZE,
    CONTROLLER_STATUS_SPEED_LIMITED,
    CONTROLLER_STATUS_STROKE_LIMIT,
    CONTROLLER_STATUS_WORKSPACE_LIMIT,
    AlignmentController,
    AlignmentControllerConfig,
)
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID
from spft_drake.systems.intention_recognition import intention_to_vector

pytestmark = pytest.mark.sim

DT = 1e-3
ADMITTANCE = AdmittanceConfig()
FK_VALID = np.array([1.0, 0.0, 2.0, 1e-12, 0.0])
FK_FAILED = np.array([0.0, 2.0, 25.0, 1e-3, 3.0])
assert FK_VALID[FK_STATUS_VALID] == 1.0 and FK_FAILED[FK_STATUS_VALID] == 0.0


def push(direction, excess, motion=Motion.TRANSLATE):
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    threshold = 60.0 if motion is Motion.TRANSLATE else 25.0
    return Intention(motion, d, threshold + excess, excess)


def make(geometry, initial_pose=None, **admittance):
    config = AlignmentControllerConfig(admittance=dataclasses.replace(ADMITTANCE, **admittance))
    system = AlignmentController(geometry, config, initial_pose)
    context = system.CreateDefaultContext()
    system.GetInputPort("fk_status").FixValue(context, FK_VALID)
    return system, context


def step(system, context, intention, fk_status=None, hold=None):
    """One sample with these inputs; returns (pose_setpoint, limb_length_command, controller_status)."""
    system.GetInputPort("intention").FixValue(context, intention_to_vector(intention))
    if fk_status is not None:
        system.GetInputPort("fk_status").FixValue(context, fk_status)
    if hold is not None:
        system.GetInputPort("hold").FixValue(context, [hold])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return outputs(system, context)


def outputs(system, context):
    return tuple(
        system.GetOutputPort(name).Eval(context).copy()
        for name in ("pose_setpoint", "limb_length_command", "controller_status")
    )


def run(system, context, intentions, **inputs):
    poses, commands, statuses = zip(*[step(system, context, i, **inputs) for i in intentions], strict=True)
    return np.array(poses), np.array(commands), np.array(statuses)


def speeds(geometry, poses, q0):
    """Translational set-point speed per sample, from the poses (a closed form, not the state)."""
    return np.linalg.norm(np.diff(np.vstack([q0, poses])[:, :3], axis=0), axis=1) / DT


def test_ports_and_initial_outputs(geometry):
    q0 = geometry.home_pose + [0.01, -0.02, 0.005, 0.01, 0.0, -0.02]
    system, context = make(geometry, q0)
    assert system.get_name() == "alignment_controller"
    inputs = {system.get_input_port(i).get_name(): system.get_input_port(i).size() for i in range(3)}
    assert inputs == {"intention": 6, "fk_status": FK_STATUS_SIZE, "hold": 1}
    names = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    assert names == ["limb_length_command", "pose_setpoint", "controller_status", "limb_length_step", "pivot"]
    assert system.GetOutputPort("controller_status").size() == CONTROLLER_STATUS_SIZE
    # A controller reads only the port contract's derived signals.
    assert not any(is_simulation_only(name) for name in inputs)
    for i in range(system.num_input_ports()):
        for o in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, o)
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == DT
    pose, command, status = outputs(system, context)
    np.testing.assert_array_equal(pose, q0)
    np.testing.assert_array_equal(command, inverse_kinematics(geometry, q0))
    np.testing.assert_array_equal(status, np.zeros(CONTROLLER_STATUS_SIZE))
    np.testing.assert_array_equal(system.GetOutputPort("limb_length_step").Eval(context), np.zeros(6))


def test_follows_the_core_motion_law_and_commands_its_ik(geometry, rng):
    system, context = make(geometry)
    intentions = (
        [push([1.0, 0.5, 0.0], 20.0)] * 300
        + [IDLE] * 200
        + [push([0.0, 0.2, 1.0], 15.0, Motion.ROTATE)] * 300
        + [push(rng.normal(size=3), rng.uniform(0, 100), Motion(int(rng.integers(1, 3)))) for _ in range(200)]
        + [IDLE] * 600
    )
    q, v = geometry.home_pose, np.zeros(6)
    for intention in intentions:
        q, v, flags = admittance_step(geometry, q, v, intention, DT, ADMITTANCE)
        pose, command, status = step(system, context, intention)
        np.testing.assert_array_equal(pose, q)
        np.testing.assert_array_equal(command, inverse_kinematics(geometry, pose))
        np.testing.assert_array_equal(status[1:4], flags.as_vector())
        assert status[CONTROLLER_STATUS_MOVING] == float(np.any(v != 0))
    # It did move, then stopped and held.
    assert np.linalg.norm(q - geometry.home_pose) > 1e-3 and not np.any(v)


def test_speed_and_acceleration_are_bounded(geometry):
    system, context = make(geometry)
    q0 = geometry.home_pose
    poses, _, statuses = run(system, context, [push([1.0, 1.0, 0.0], 1e4)] * 1500)
    speed = speeds(geometry, poses, q0)
    assert speed.max() <= ADMITTANCE.max_speed * (1 + 1e-9)
    assert speed[-1] == pytest.approx(ADMITTANCE.max_speed, rel=1e-9)
    assert np.all(np.diff(np.r_[0.0, speed]) / DT <= ADMITTANCE.max_acceleration * (1 + 1e-6))
    # Reaching full speed takes max_speed / max_acceleration.
    ramp = int(np.argmax(speed >= ADMITTANCE.max_speed * (1 - 1e-9)))
    assert ramp == pytest.approx(ADMITTANCE.max_speed / ADMITTANCE.max_acceleration / DT, abs=1)
    assert np.all(statuses[:, CONTROLLER_STATUS_SPEED_LIMITED] == 1)
    # Along the push in B (at zero tilt P's axes are B's).
    direction = (poses[-1] - q0)[:3]
    np.testing.assert_allclose(direction / np.linalg.norm(direction), [math.sqrt(0.5), math.sqrt(0.5), 0], atol=1e-12)


def test_angular_speed_and_acceleration_are_bounded(geometry):
    system, context = make(geometry)
    poses, _, statuses = run(system, context, [push([0, 0, 1.0], 1e4, Motion.ROTATE)] * 1500)
    yaw_rate = np.diff(np.r_[geometry.home_pose[3], poses[:, 3]]) / DT  # pure yaw: alpha' = omega_z
    assert yaw_rate.max() <= ADMITTANCE.max_angular_speed * (1 + 1e-9)
    assert yaw_rate[-1] == pytest.approx(ADMITTANCE.max_angular_speed, rel=1e-9)
    assert np.all(np.diff(np.r_[0.0, yaw_rate]) / DT <= ADMITTANCE.max_angular_acceleration * (1 + 1e-6))
    np.testing.assert_array_equal(poses[:, [0, 1, 2, 4, 5]], np.tile(geometry.home_pose[[0, 1, 2, 4, 5]], (1500, 1)))
    assert np.all(statuses[:, CONTROLLER_STATUS_SPEED_LIMITED] == 1)


def test_speed_grows_with_the_excess(geometry):
    for excess in (8.0, 32.0):
        system, context = make(geometry)
        poses, _, statuses = run(system, context, [push([0, 1.0, 0], excess)] * 800)
        assert speeds(geometry, poses, geometry.home_pose)[-1] == pytest.approx(
            ADMITTANCE.translation_gain * excess, rel=1e-9
        )
        assert not statuses[:, CONTROLLER_STATUS_SPEED_LIMITED].any()


def test_the_push_direction_is_taken_in_p(geometry):
    q0 = geometry.home_pose + [0, 0, 0, math.radians(4.0), math.radians(-2.0), 0]
    system, context = make(geometry, q0)
    poses, _, _ = run(system, context, [push([1.0, 0, 0], 20.0)] * 400)
    moved = poses[-1, :3] - q0[:3]
    np.testing.assert_allclose(moved / np.linalg.norm(moved), rotation_matrix(q0[3:]) @ [1.0, 0, 0], atol=1e-12)


def test_the_workspace_is_never_left(geometry):
    system, context = make(geometry)
    lo, hi = geometry.pose_bounds()
    poses, commands, statuses = run(system, context, [push([1.0, 0, -1.0], 1e4)] * 5000)
    assert np.all(poses >= lo) and np.all(poses <= hi)
    assert poses[-1, 0] == hi[0] and poses[-1, 2] == lo[2]
    assert statuses[-1, CONTROLLER_STATUS_WORKSPACE_LIMIT] == 1 and statuses[-1, CONTROLLER_STATUS_MOVING] == 0
    np.testing.assert_array_equal(commands, inverse_kinematics(geometry, poses))
    # Pushing back leaves the wall.
    back, _, statuses = run(system, context, [push([-1.0, 0, 0], 40.0)] * 100)
    assert back[-1, 0] < hi[0] and statuses[-1, CONTROLLER_STATUS_WORKSPACE_LIMIT] == 0


def test_the_strokes_are_never_left(geometry):
    # A stroke tighter than the workspace needs: the stroke must stop the push.
    home = inverse_kinematics(geometry, geometry.home_pose)
    tight = dataclasses.replace(geometry, stroke=StrokeLimits(home.min() - 0.02, home.max() + 0.02))
    system, context = make(tight)
    poses, commands, statuses = run(system, context, [push([1.0, 0.3, 0.0], 1e4)] * 3000)
    assert commands.max() <= tight.stroke.max_length - ADMITTANCE.stroke_margin
    assert commands.min() >= tight.stroke.min_length + ADMITTANCE.stroke_margin
    assert statuses[-1, CONTROLLER_STATUS_STROKE_LIMIT] == 1
    assert tight.in_workspace(poses).all() and not np.any(statuses[:, CONTROLLER_STATUS_WORKSPACE_LIMIT])
    np.testing.assert_array_equal(commands, inverse_kinematics(tight, poses))


def _brakes_then_holds(poses, q0, moving):
    """The set-point decelerates within the acceleration limit, stops and stays put."""
    speed = np.linalg.norm(np.diff(np.vstack([q0, poses])[:, :3], axis=0), axis=1) / DT
    assert np.all(np.diff(speed) <= 1e-9)  # never speeds up
    assert np.all(-np.diff(speed) / DT <= ADMITTANCE.max_acceleration * (1 + 1e-6))
    stop = int(np.argmax(moving == 0))
    assert moving[stop] == 0 and not moving[stop:].any()
    np.testing.assert_array_equal(poses[stop:], np.tile(poses[stop], (len(poses) - stop, 1)))
    return stop


def test_letting_go_stops_smoothly_and_holds(geometry):
    system, context = make(geometry)
    moving_poses, _, _ = run(system, context, [push([0, 1.0, 0], 40.0)] * 400)
    speed = ADMITTANCE.translation_gain * 40.0
    poses, _, statuses = run(system, context, [IDLE] * 600)
    stop = _brakes_then_holds(poses, moving_poses[-1], statuses[:, CONTROLLER_STATUS_MOVING])
    assert stop == pytest.approx(speed / ADMITTANCE.max_acceleration / DT, abs=1)


@pytest.mark.parametrize("why", ["fk_invalid", "hold"])
def test_holds_while_fk_is_invalid_or_held(geometry, why):
    system, context = make(geometry)
    p = push([1.0, 0, 0], 1e4)
    moving_poses, _, _ = run(system, context, [p] * 500)
    inputs = {"fk_status": FK_FAILED} if why == "fk_invalid" else {"hold": 1.0}
    flag = CONTROLLER_STATUS_HOLDING_FOR_FK if why == "fk_invalid" else CONTROLLER_STATUS_HELD
    # Still pushed, but the push is ignored.
    poses, _, statuses = run(system, context, [p] * 1000, **inputs)
    _brakes_then_holds(poses, moving_poses[-1], statuses[:, CONTROLLER_STATUS_MOVING])
    assert np.all(statuses[:, flag] == 1)
    other = CONTROLLER_STATUS_HELD if flag == CONTROLLER_STATUS_HOLDING_FOR_FK else CONTROLLER_STATUS_HOLDING_FOR_FK
    assert not statuses[:, other].any()
    # Released, it moves again.
    release = {"fk_status": FK_VALID} if why == "fk_invalid" else {"hold": 0.0}
    again, _, statuses = run(system, context, [p] * 50, **release)
    assert again[-1, 0] > poses[-1, 0] and statuses[-1, CONTROLLER_STATUS_MOVING] == 1
    assert statuses[-1, flag] == 0


def test_hold_threshold_and_unconnected_hold(geometry):
    p = push([1.0, 0, 0], 20.0)
    system, context = make(geometry)
    poses, _, statuses = run(system, context, [p] * 10)  # hold never given a value: not held
    assert poses[-1, 0] > geometry.home_pose[0] and not statuses[:, CONTROLLER_STATUS_HELD].any()
    system, context = make(geometry)
    poses, _, _ = run(system, context, [p] * 10, hold=0.5)  # > 0.5 holds; 0.5 does not
    assert poses[-1, 0] > geometry.home_pose[0]
    system, context = make(geometry)
    poses, _, statuses = run(system, context, [p] * 10, hold=0.51)
    np.testing.assert_array_equal(poses, np.tile(geometry.home_pose, (10, 1)))
    assert np.all(statuses[:, CONTROLLER_STATUS_HELD] == 1)


def test_a_held_controller_needs_no_intention(geometry):
    system, context = make(geometry)
    system.GetInputPort("hold").FixValue(context, [1.0])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))  # intention never given
    assert system.GetOutputPort("controller_status").Eval(context)[CONTROLLER_STATUS_HELD] == 1


def test_a_garbled_intention_moves_nothing(geometry):
    system, context = make(geometry)
    for bad in ([np.nan, 1, 0, 0, 70, 10], [1, np.nan, 0, 0, 70, 10], [7, 1, 0, 0, 70, 10], [1, 1, 0, 0, 70, np.inf]):
        system.GetInputPort("intention").FixValue(context, bad)
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        np.testing.assert_array_equal(system.GetOutputPort("pose_setpoint").Eval(context), geometry.home_pose)


def test_runs_at_its_period_in_a_simulator(geometry):
    system, context = make(geometry)
    system.GetInputPort("intention").FixValue(context, intention_to_vector(push([0, 0, 1.0], 20.0)))
    Simulator(system, context).AdvanceTo(0.1)
    # Samples at t = 0, 1, ..., 99 ms (the one at 100 ms belongs to the next step): 100 steps of the core law.
    q, v = geometry.home_pose, np.zeros(6)
    for _ in range(100):
        q, v, _ = admittance_step(geometry, q, v, push([0, 0, 1.0], 20.0), DT, ADMITTANCE)
    np.testing.assert_allclose(system.GetOutputPort("pose_setpoint").Eval(context), q, atol=1e-15)


def test_bad_arguments_are_rejected(geometry):
    lo, hi = geometry.pose_bounds()
    with pytest.raises(ValueError, match="inside the workspace"):
        AlignmentController(geometry, None, hi + [0.001, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="inside the workspace"):
        AlignmentController(geometry, None, [0.0] * 5)
    with pytest.raises(ValueError, match="period"):
        AlignmentController(geometry, AlignmentControllerConfig(period=0.0))
    with pytest.raises(ValueError, match="whole number of command periods"):
        AlignmentController(geometry, AlignmentControllerConfig(period=0.0045, command_period=0.001))
    with pytest.raises(ValueError, match="command_period"):
        AlignmentController(geometry, AlignmentControllerConfig(command_period=math.nan))
    # The corner itself is fine.
    AlignmentController(geometry, None, lo)


def _controller_and_ramp(geometry, period, command_period):
    """The controller at ``period`` feeding a command ramp at ``command_period``, in one diagram."""
    builder = DiagramBuilder()
    config = AlignmentControllerConfig(admittance=ADMITTANCE, period=period, command_period=command_period)
    controller = builder.AddSystem(AlignmentController(geometry, config))
    ramp = builder.AddSystem(command_ramp(inverse_kinematics(geometry, geometry.home_pose), command_period))
    builder.Connect(controller.GetOutputPort("limb_length_step"), ramp.get_input_port())
    builder.ExportInput(controller.GetInputPort("intention"), "intention")
    builder.ExportInput(controller.GetInputPort("fk_status"), "fk_status")
    builder.ExportOutput(controller.GetOutputPort("limb_length_command"), "controller_command")
    builder.ExportOutput(ramp.get_output_port(), "ramp_command")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("fk_status").FixValue(context, FK_VALID)
    return diagram, context


def test_the_ramp_spreads_each_command_change_evenly_and_lands_on_it(geometry):
    period, command_period = 5e-3, 1e-3
    diagram, context = _controller_and_ramp(geometry, period, command_period)
    simulator = Simulator(diagram, context)
    pushes = [push([1.0, 0.5, 0.2], 40.0)] * 30 + [IDLE] * 200  # speed up, then stop and hold
    ramp, commands = [], []
    for k, intention in enumerate(pushes):
        diagram.GetInputPort("intention").FixValue(context, intention_to_vector(intention))
        for j in range(5):
            # On the 1 ms grid as Drake computes it (k * 5e-3 + 5e-3 can be 1 ulp past it).
            simulator.AdvanceTo((5 * k + j + 1) * command_period)
            ramp.append(diagram.GetOutputPort("ramp_command").Eval(context).copy())
        commands.append(diagram.GetOutputPort("controller_command").Eval(context).copy())
    ramp, commands = np.array(ramp), np.array(commands)
    # After the update at t_k the controller commands c_k; the ramp is there one
    # command period after the next update, t_(k+1) + 1 ms, i.e. sample 5 (k + 1) of ramp.
    np.testing.assert_allclose(ramp[5:-5:5], commands[:-2], rtol=0, atol=1e-14)
    # In between it moves in equal steps (first differences constant within each update).
    steps = np.diff(ramp, axis=0)
    for k in range(1, len(pushes) - 2):
        block = steps[5 * k : 5 * k + 5]
        np.testing.assert_allclose(block, np.broadcast_to(block[0], block.shape), rtol=0, atol=1e-15)
    assert np.abs(steps).max() > 1e-6  # it did move
    # Let go: the command holds, on the controller's last command.
    np.testing.assert_array_equal(steps[-50:], 0.0)
    np.testing.assert_allclose(ramp[-1], commands[-1], rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        commands[-1],
        inverse_kinematics(
            geometry,
            diagram.GetSubsystemByName("alignment_controller")
            .GetOutputPort("pose_setpoint")
            .Eval(diagram.GetSubsystemByName("alignment_controller").GetMyContextFromRoot(context)),
        ),
        rtol=0,
        atol=0,
    )
