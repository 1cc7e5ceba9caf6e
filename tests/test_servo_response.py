"""The load on its legs' servos (``core.servo_response``, ``systems.servo_motion``).

Checked against ``core.platform_modes`` for one platform, against the
statics of the commands for two, against the continuous model for the
discrete step, and against Drake's multibody plant: the cooperative
station's component driven at 14 Hz moves as the model says, not as its
commands do.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from spft_drake.core.cooperative import platform_setpoints, pose_matrix
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.platform_modes import platform_modes
from spft_drake.core.servo_response import CarryingPlatform, pose_from_motion, servo_response
from spft_drake.systems.servo_motion import SERVO_MOTION_SIZE, servo_motion


@pytest.fixture(scope="module")
def run():
    from spft_drake.cooperative.scenario import load_cooperative_run

    return load_cooperative_run()


def _commands(run, leader_poses) -> np.ndarray:
    """Every platform's leg commands (readings) that put the component where the first platform's pose puts it."""
    rows = []
    for q in leader_poses:
        X_WC = run.layout.component_pose(pose_matrix(q))
        poses = platform_setpoints(run.layout, X_WC)
        rows.append(
            np.concatenate(
                [g.readings_from_lengths(inverse_kinematics(g, p)) for g, p in zip(run.geometries, poses, strict=True)]
            )
        )
    return np.array(rows)


def test_one_platform_is_the_platform_modes_model(geometry, rng):
    q = geometry.sample_workspace(1, rng)[0]
    inertia = np.diag([8.0, 9.0, 12.0])
    barycenter = np.array([0.01, -0.02, 0.2])
    platform = CarryingPlatform(geometry, q, np.eye(4), 150.0, barycenter, inertia, 2e7, 4e4, 0.3)
    model = servo_response([platform])
    modes = platform_modes(geometry, q, 150.0, barycenter, inertia, 2e7, 4e4, own_inertia=0.3)
    np.testing.assert_allclose(model.M, modes.M, rtol=1e-12)
    np.testing.assert_allclose(model.K, modes.K, rtol=1e-12)
    np.testing.assert_allclose(model.natural_frequencies(), modes.natural_frequencies()[0], rtol=1e-9)
    # The legs' part the cells carry is the swing: what is left of M less the rods' axial part and the rigid body.
    assert np.all(np.linalg.eigvalsh(model.M_legs) > -1e-9) and 0 < np.trace(model.M_legs) < np.trace(model.M)


def test_at_rest_the_cell_stands_where_its_commands_put_it(run, rng):
    """Statics: K x = B (l_c - l_0) for the commands of a displaced component is that displacement."""
    model = run.servo_response()
    q0 = run.start_setpoints[0]
    np.testing.assert_allclose(_commands(run, [q0])[0], model.l_0, atol=1e-12)
    for _ in range(4):
        dq = rng.uniform(-1, 1, 6) * np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4])
        x = np.linalg.solve(model.K, model.B @ (_commands(run, [q0 + dq])[0] - model.l_0))
        np.testing.assert_allclose(pose_from_motion(q0) @ x, dq, atol=2e-3 * np.abs(dq).max())


def test_the_discrete_step_follows_the_continuous_model(run):
    """The backward-Euler step at 1 ms: its steady response to a command sine at 5 Hz matches
    ``(K + s C + s^2 M)^-1 K`` to the step's own damping (a few per cent at that frequency)."""
    model = run.servo_response()
    h, f = 1e-3, 5.0
    A, B = model.discrete(h)
    z = np.exp(2j * np.pi * f * h)
    direction = np.zeros(len(model.l_0))
    direction[:6] = 1e-6
    u = model.B @ direction
    continuous = np.linalg.solve(model.K + 2j * np.pi * f * model.C - (2 * np.pi * f) ** 2 * model.M, u)
    discrete = np.linalg.solve(z * np.eye(12) - A, z * B @ direction)[:6]
    assert np.linalg.norm(discrete - continuous) < 0.03 * np.linalg.norm(continuous)
    # At rest for constant commands (the static response): the state settles there.
    state = np.zeros(12)
    for _ in range(3000):
        state = A @ state + B @ direction
    np.testing.assert_allclose(state[:6], np.linalg.solve(model.K, u), rtol=1e-6, atol=1e-15)


@pytest.mark.sim
def test_the_plant_moves_as_the_model_not_as_its_commands(run):
    """Drake's plant, every platform commanded so that the component sways 14 Hz sideways: the first
    platform's true sway matches the model's (amplitude and phase within 3 %: 0.1 % here), and is a fifth more than the
    commanded one (the component rings on the legs at 28-39 Hz)."""
    from spft_drake.stations.cooperative_station import MakeCooperativeStation

    q0 = run.start_setpoints[0]
    f, acceleration, h = 14.0, 0.05, 1e-3
    w = 2 * np.pi * f
    times = np.arange(0.0, 0.6, h)
    ramp = np.clip(times / 0.1, 0.0, 1.0)
    poses = np.tile(q0, (len(times), 1))
    poses[:, 1] += ramp * acceleration / w**2 * np.sin(w * times)
    commands = _commands(run, poses)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeCooperativeStation(run.cell))
    source = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, commands.T)))
    model = builder.AddSystem(servo_motion(run.servo_response(), q0, h))
    builder.Connect(source.get_output_port(), model.get_input_port())
    split = builder.AddSystem(Demultiplexer([6] * len(run.names)))
    builder.Connect(source.get_output_port(), split.get_input_port())
    for k, name in enumerate(run.names):
        builder.Connect(split.get_output_port(k), station.GetInputPort(f"{name}.limb_length_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.GetInputPort("external_wrench").FixValue(station.GetMyMutableContextFromRoot(context), np.zeros(9))
    true_port = station.GetOutputPort(f"{run.names[0]}.platform_pose_true")
    assert model.get_output_port().size() == SERVO_MOTION_SIZE
    rows, seen = [], np.arange(0.3, 0.6, h) + h / 2
    for t in seen:
        simulator.AdvanceTo(t)
        rows.append(
            (
                true_port.Eval(station.GetMyContextFromRoot(context))[1],
                model.get_output_port().Eval(model.GetMyContextFromRoot(context))[1],
            )
        )
    rows = np.array(rows)
    basis = np.column_stack([np.sin(w * seen), np.cos(w * seen), np.ones_like(seen)])

    def phasor(x):
        a, b, _ = np.linalg.lstsq(basis, x, rcond=None)[0]
        return complex(a, b)

    true, modelled = phasor(rows[:, 0]), phasor(rows[:, 1])
    commanded = phasor(q0[1] + acceleration / w**2 * np.sin(w * seen))
    assert abs(true / modelled - 1.0) < 0.03
    assert abs(true) > 1.15 * abs(commanded)  # 1.20 here


def test_the_motion_is_given_delay_steps_back(run, rng):
    """The rates, accelerations and legs' wrench of ``delay_steps = 2`` are those of 0, two steps later; the
    pose is the model's own (at rest: the pose it was taken about)."""
    response, q0 = run.servo_response(), run.start_setpoints[0]
    systems = [servo_motion(response, q0, 1e-3, d) for d in (0, 2)]
    commands = response.l_0 + rng.normal(0.0, 2e-6, (40, len(response.l_0)))
    outputs = []
    for system in systems:
        x = np.zeros(system.num_states())
        rows = []
        for u in commands:
            x = system.A() @ x + system.B() @ u + system.f0()
            rows.append(system.C() @ x + system.y0())
        outputs.append(np.array(rows))
    now, late = outputs
    np.testing.assert_allclose(late[2:, 6:], now[:-2, 6:], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(late[:, :6], now[:, :6], rtol=1e-12, atol=1e-15)
    assert np.abs(now[:, 12:18]).max() > 1e-3  # the commands do shake the model
    with pytest.raises(ValueError, match="delay_steps"):
        servo_motion(response, q0, 1e-3, -1)
