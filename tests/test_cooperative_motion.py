"""The cooperative motion (issue 36): one set-point for every platform, the shrunk box, the internal-wrench loop.

Checked by the geometry itself (each platform's fixture lands on the
component's attachment point), by sampling the shrunk box against every
platform's own, and by the loop's integrator against its gains.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from spft_drake.core.cooperative import (
    estimate_cooperative,
    leader_workspace,
    platform_setpoints,
    pose_matrix,
    pose_vector,
    resultant,
)
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.stations.cooperative_scenario import cooperative_layout, load_cooperative_scenario
from spft_drake.systems.cooperative_commander import CooperativeCommander, InternalWrenchLoopConfig
from spft_drake.systems.cooperative_wrench import CooperativeWrenchSystem

CELL = load_cooperative_scenario()
LAYOUT = cooperative_layout(CELL)
GEOMETRIES = [m.nominal for m in CELL.machines]
HOME = GEOMETRIES[0].home_pose


def _attachment_in_world(k, q):
    return (LAYOUT.X_WB[k] @ pose_matrix(q) @ LAYOUT.X_PF[k])[:3, 3]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_platform_puts_its_fixture_where_the_component_is(seed):
    rng = np.random.default_rng(seed)
    q0 = HOME + rng.uniform(-1, 1, 6) * [0.03, 0.02, 0.02, 0.006, 0.006, 0.05]
    X_WC = LAYOUT.component_pose(pose_matrix(q0))
    setpoints = platform_setpoints(LAYOUT, X_WC)
    np.testing.assert_allclose(setpoints[0], q0, atol=1e-12)
    for k, c in enumerate(LAYOUT.attachments):
        np.testing.assert_allclose(_attachment_in_world(k, setpoints[k]), X_WC[:3, :3] @ c + X_WC[:3, 3], atol=1e-12)
    np.testing.assert_allclose(pose_vector(pose_matrix(q0)), q0, atol=1e-14)


def test_the_first_platforms_box_keeps_every_platform_in_its_own():
    half = leader_workspace(LAYOUT, [g.home_pose for g in GEOMETRIES], [g.workspace.half_widths for g in GEOMETRIES])
    own = GEOMETRIES[0].workspace.half_widths
    assert np.all(half <= own + 1e-15)
    # Turning the 2.5 m component about a vertical axis moves the far platform sideways: yaw is the tight one.
    assert half[3] < 0.2 * own[3] and half[5] == pytest.approx(own[5] * 0.8, rel=1e-6)
    rng = np.random.default_rng(4)
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    for offsets in (corners, rng.uniform(-1, 1, (200, 6))):
        for u in offsets:
            setpoints = platform_setpoints(LAYOUT, LAYOUT.component_pose(pose_matrix(HOME + u * half)))
            for g, q in zip(GEOMETRIES, setpoints, strict=True):
                assert g.in_workspace(q), (u, q - g.home_pose)

    # And the box is not needlessly small: at twice its size some corner takes a platform out.
    def inside(u):
        setpoints = platform_setpoints(LAYOUT, LAYOUT.component_pose(pose_matrix(HOME + u * half)))
        return all(g.in_workspace(q) for g, q in zip(GEOMETRIES, setpoints, strict=True))

    assert not all(inside(2 * u) for u in corners)


def _commander(config):
    commander = CooperativeCommander(LAYOUT, list(CELL.names), GEOMETRIES, HOME, 0.005, 5, config)
    context = commander.CreateDefaultContext()
    commander.GetInputPort("pose_setpoint").FixValue(context, HOME)
    return commander, context


def test_the_internal_wrench_loop_moves_each_fixture_along_its_internal_wrench_at_its_gains():
    config = InternalWrenchLoopConfig(force_gain=2e-7, moment_gain=3e-6, max_offset=1e-3, max_angle=2e-3)
    commander, context = _commander(config)
    internal = np.array([80.0, -20.0, 5.0, 3.0, -9.0, 1.0, -80.0, 20.0, -5.0, -3.0, 9.0, -1.0])
    commander.GetInputPort("internal_wrench").FixValue(context, internal)
    start = [commander.GetOutputPort(f"{n}.limb_length_command").Eval(context).copy() for n in CELL.names]
    simulator = Simulator(commander, context)
    simulator.AdvanceTo(0.0451)  # ten ticks: 0, 5, ..., 45 ms
    corrections = commander.GetOutputPort("corrections").Eval(context).reshape(2, 6)
    expected = 10 * 0.005 * np.hstack([2e-7 * internal.reshape(2, 6)[:, :3], 3e-6 * internal.reshape(2, 6)[:, 3:]])
    np.testing.assert_allclose(corrections, expected, rtol=1e-12)
    # The commands are the lengths that put each fixture there.
    setpoints = platform_setpoints(LAYOUT, LAYOUT.component_pose(pose_matrix(HOME)), corrections)
    for k, name in enumerate(CELL.names):
        command = commander.GetOutputPort(f"{name}.limb_length_command").Eval(context)
        np.testing.assert_allclose(command, inverse_kinematics(GEOMETRIES[k], setpoints[k]), atol=1e-12)
        assert np.abs(command - start[k]).max() > 1e-7
    # Capped: a huge squeeze moves a fixture no further than max_offset.
    commander.GetInputPort("internal_wrench").FixValue(context, internal * 1e6)
    simulator.AdvanceTo(0.0501)
    corrections = commander.GetOutputPort("corrections").Eval(context).reshape(2, 6)
    assert np.linalg.norm(corrections[:, :3], axis=1).max() == pytest.approx(1e-3, rel=1e-9)
    assert np.linalg.norm(corrections[:, 3:], axis=1).max() == pytest.approx(2e-3, rel=1e-9)


def test_the_loop_off_leaves_the_fixtures_where_the_layout_puts_them():
    commander, context = _commander(InternalWrenchLoopConfig(enabled=False))
    commander.GetInputPort("internal_wrench").FixValue(context, np.full(12, 500.0))
    Simulator(commander, context).AdvanceTo(0.0201)
    assert not commander.GetOutputPort("corrections").Eval(context).any()


def test_the_loop_holds_its_corrections_through_a_protective_stop():
    """Stopped, every platform holds: the loop does not act on an internal estimate a fault may have spoilt."""
    from spft_drake.systems.alignment_controller import CONTROLLER_STATUS_PROTECTIVE_STOP, CONTROLLER_STATUS_SIZE

    commander, context = _commander(InternalWrenchLoopConfig())
    commander.GetInputPort("internal_wrench").FixValue(context, np.full(12, 50.0))
    status = np.zeros(CONTROLLER_STATUS_SIZE)
    commander.GetInputPort("controller_status").FixValue(context, status)
    simulator = Simulator(commander, context)
    simulator.AdvanceTo(0.0201)
    held = commander.GetOutputPort("corrections").Eval(context).copy()
    assert np.abs(held).max() > 0
    status[CONTROLLER_STATUS_PROTECTIVE_STOP] = 1.0
    commander.GetInputPort("controller_status").FixValue(context, status)
    simulator.AdvanceTo(0.0401)
    np.testing.assert_array_equal(commander.GetOutputPort("corrections").Eval(context), held)


def test_the_cooperative_wrench_system_reports_the_push_for_the_first_platforms_intention():
    rng = np.random.default_rng(7)
    point = np.array([1.2, 0.0, 0.4])
    system = CooperativeWrenchSystem(LAYOUT, list(CELL.names), GEOMETRIES, point, [(4.9, 1.7), (4.9, 1.7)])
    context = system.CreateDefaultContext()
    poses = [HOME + rng.uniform(-1e-3, 1e-3, 6) for _ in CELL.names]
    wrenches = [rng.uniform(-200, 200, 6) for _ in CELL.names]
    for name, q, w in zip(CELL.names, poses, wrenches, strict=True):
        system.GetInputPort(f"{name}.X_BP").FixValue(context, q)
        system.GetInputPort(f"{name}.external_wrench").FixValue(context, w)
    estimate = estimate_cooperative(LAYOUT, [pose_matrix(q) for q in poses], wrenches, point)
    np.testing.assert_allclose(system.GetOutputPort("push").Eval(context), estimate.push, atol=1e-9)
    assert np.all(system.GetOutputPort("push_std").Eval(context) > 0)
    # The leader's wrench at its o1, moved back to the operator point, is the push (in P0 there, C here).
    leader = system.GetOutputPort("leader_wrench").Eval(context)
    X_P0C = np.linalg.inv(LAYOUT.X_WB[0] @ pose_matrix(poses[0])) @ estimate.X_WC
    p = X_P0C[:3, :3] @ point + X_P0C[:3, 3]
    at_point = resultant([leader], [np.zeros(3)], p)
    R = X_P0C[:3, :3]
    np.testing.assert_allclose(np.concatenate([R.T @ at_point[:3], R.T @ at_point[3:]]), estimate.push, atol=1e-9)
    np.testing.assert_allclose(
        system.GetOutputPort("component_pose").Eval(context), pose_vector(estimate.X_WC), atol=1e-12
    )
    builder = DiagramBuilder()
    builder.AddSystem(system)
    builder.Build()  # a well-formed system (no algebraic loop of its own)


def test_the_pair_reports_the_first_fault_and_is_armed_only_when_every_monitor_is():
    from spft_drake.core.fault_monitor import (
        FAULT_STATUS_ARMED,
        FAULT_STATUS_CAUSE,
        FAULT_STATUS_DETECTED,
        FAULT_STATUS_FAULTED,
        FAULT_STATUS_SIZE,
        FAULT_STATUS_TIME,
    )
    from spft_drake.systems.pair_safety import FirstFault, first_fault

    def status(armed, faulted=False, cause=0, detected=np.nan):
        s = np.zeros(FAULT_STATUS_SIZE)
        s[[FAULT_STATUS_ARMED, FAULT_STATUS_FAULTED, FAULT_STATUS_CAUSE, FAULT_STATUS_DETECTED]] = (
            float(armed),
            float(faulted),
            cause,
            detected,
        )
        return s

    combined, k = first_fault([status(True), status(False)])
    assert k == 0 and combined[FAULT_STATUS_ARMED] == 0.0 and combined[FAULT_STATUS_FAULTED] == 0.0
    assert first_fault([status(True), status(True)])[0][FAULT_STATUS_ARMED] == 1.0
    combined, k = first_fault([status(True), status(True, True, 8, 1.21)])
    assert k == 2 and combined[FAULT_STATUS_CAUSE] == 8
    combined, k = first_fault([status(True, True, 3, 1.30), status(True, True, 8, 1.21)])
    assert k == 2 and combined[FAULT_STATUS_CAUSE] == 8  # the one latched first
    # Latched by the same check: the one whose sample showed it first, and of one sample a machine's own stop
    # last (on machines one's fault makes the other hold: its monitor sees its stop in the same sample).
    later, first = status(True, True, 13, 1.605), status(True, True, 15, 1.605)
    later[FAULT_STATUS_TIME], first[FAULT_STATUS_TIME] = 1.603, 1.601
    assert first_fault([later, first])[1] == 2 and first_fault([first, later])[1] == 1
    held = status(True, True, 16, 1.605)  # station_machine_stop
    held[FAULT_STATUS_TIME] = first[FAULT_STATUS_TIME]
    assert first_fault([held, first])[1] == 2 and first_fault([first, held])[1] == 1
    system = FirstFault(["left", "right"])
    context = system.CreateDefaultContext()
    system.GetInputPort("left.fault_status").FixValue(context, status(True, True, 3, 1.30))
    system.GetInputPort("right.fault_status").FixValue(context, status(True))
    assert system.GetOutputPort("faulted_platform").Eval(context)[0] == 1.0
    assert system.GetOutputPort("fault_status").Eval(context)[FAULT_STATUS_CAUSE] == 3


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("controller: {period: 0.005, command_period: 0.003}\n", "controller.command_period"),
        (
            "estimator: {forward_kinematics: {sample_period: 0.005, offset: 0.006}}\n",
            "estimator.forward_kinematics.offset",
        ),
        (
            "operator: {behaviour: {period: 0.005, operator: {reaction_delay: 0.0123}}}\n",
            "operator.behaviour.operator.reaction_delay",
        ),
        ("cell:\n  platforms:\n    - {name: Left}\n    - {name: right}\n", "cell.platforms[0].name"),
        (
            "cell:\n  platforms:\n    - {name: left}\n"
            "    - {name: right, base_pose: [1.25, 0, 0, 0, 0, 0], station: {faults: [{kind: shove, magnitude: 100}]}}\n",
            "cell.platforms[1].station.faults[0].kind",
        ),
        ("target_pose_offset: [0, 0, 0, 0.05, 0, 0]\n", "target_pose_offset"),
        ("hardware: true\n", "drivers"),  # on machines, one driver per platform
        # Five samples a solve, but only four are taken before the first (4 ms at 1 kHz).
        (
            "estimator: {forward_kinematics: {sample_period: 0.005, offset: 0.004, force_samples: 5}}\n",
            "estimator.forward_kinematics.force_samples",
        ),
    ],
)
def test_a_bad_cooperative_run_names_the_field(override, field):
    from spft_drake.cooperative.scenario import load_cooperative_run
    from spft_drake.errors import SpftInputError

    with pytest.raises(SpftInputError) as raised:
        load_cooperative_run(overrides=override)
    assert raised.value.field == field


def test_turning_moves_no_platform_faster_than_the_law_moves_the_pivot(tmp_path, plate_cell):
    """The angular limits are capped at the translational ones over the farthest platform's distance from the
    pivot: a single platform's 2 deg/s would swing the far platform of the shipped cell at 99 mm/s."""
    from spft_drake.cooperative.scenario import load_cooperative_run

    fast = "controller: {admittance: {max_angular_speed: 0.0349, max_angular_acceleration: 0.0873}}\n"
    (tmp_path / "plate_run.yaml").write_text(plate_cell + fast)
    for run in (load_cooperative_run(overrides=fast), load_cooperative_run(tmp_path / "plate_run.yaml")):
        a = run.scenario.controller.admittance
        X_WC = run.layout.component_pose(pose_matrix(run.start_setpoints[0]))
        pivot = X_WC[:3, :3] @ run.pivot + X_WC[:3, 3]
        reach = max(
            np.linalg.norm((run.layout.X_WB[k] @ pose_matrix(q))[:3, 3] - pivot)
            for k, q in enumerate(run.start_setpoints)
        )
        assert a.max_angular_speed == pytest.approx(a.max_speed / reach, rel=1e-9)
        assert a.max_angular_acceleration == pytest.approx(a.max_acceleration / reach, rel=1e-9)
    # A limit already below the cap is kept.
    slow = load_cooperative_run(overrides="controller: {admittance: {max_angular_speed: 0.001}}\n")
    assert slow.scenario.controller.admittance.max_angular_speed == 0.001
