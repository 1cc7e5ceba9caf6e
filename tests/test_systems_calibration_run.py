"""CalibrationRun: the calibration sequence against the core, failure reporting, and one run on the station."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.core.calibration_poses import calibration_poses, move_duration, predicted_standard_errors
from spft_drake.core.gravity import GravityModel, identify_gravity, load_calibration
from spft_drake.core.kinematics import forward_kinematics, inverse_kinematics
from spft_drake.core.wrench import limb_forces_for_wrench, screw_matrix
from spft_drake.multibody.leg_statics import gravity_wrench, leg_weight_wrench
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.stewart_station import initial_pose, nominal_geometry, rigid_system_mass
from spft_drake.systems.calibration_run import (
    CALIBRATION_PROGRESS_PHASE,
    CALIBRATION_PROGRESS_POSE,
    CALIBRATION_PROGRESS_SIZE,
    CALIBRATION_PROGRESS_STATUS,
    PHASE_AVERAGE,
    PHASE_DONE,
    PHASE_MOVE,
    PHASE_RETURN,
    PHASE_SETTLE,
    PHASE_START,
    STATUS_FAILED_IDENTIFICATION,
    STATUS_FAILED_MEASUREMENT,
    STATUS_IDENTIFIED,
    STATUS_RUNNING,
    CalibrationRun,
    CalibrationRunConfig,
)
from spft_drake.systems.gravity_compensation import (
    GRAVITY_MODEL_UPDATE_SIZE,
    GravityCompensationSystem,
    gravity_model_update_vector,
)

pytestmark = pytest.mark.sim

MODEL = GravityModel(weight=1912.09, barycenter=np.array([0.021, -0.012, 0.197]))
# Short windows and fast moves: the sequence, not the physics, is under test.
FAST = CalibrationRunConfig(settle_time=0.01, average_time=0.02, max_speed=0.2, max_angular_speed=0.8)


def _progress(system, context):
    return system.GetOutputPort("calibration_progress").Eval(context)


def _ideal_readings(geometry, q, model=MODEL):
    """What a perfect, unloaded station reads at pose q: IK lengths and the forces reacting the gravity model."""
    return inverse_kinematics(geometry, q), limb_forces_for_wrench(geometry, q, model.wrench(q))


def test_ports_and_default_outputs(geometry):
    start = geometry.home_pose + [0.01, 0, 0, 0, 0, 0]
    system = CalibrationRun(geometry, FAST, calibration_poses(geometry, 6), initial_pose=start)
    assert system.get_name() == "calibration_run"
    inputs = [system.get_input_port(i) for i in range(system.num_input_ports())]
    outputs = [system.get_output_port(i) for i in range(system.num_output_ports())]
    assert [(p.get_name(), p.size()) for p in inputs] == [("limb_lengths_measured", 6), ("limb_forces_measured", 6)]
    assert [(p.get_name(), p.size()) for p in outputs] == [
        ("limb_length_command", 6),
        ("gravity_model_update", GRAVITY_MODEL_UPDATE_SIZE),
        ("calibration_active", 1),
        ("calibration_progress", CALIBRATION_PROGRESS_SIZE),
        ("X_BP_setpoint", 6),
    ]
    context = system.CreateDefaultContext()
    # Before any measurement: hold the initial pose, not yet valid, active.
    np.testing.assert_allclose(
        system.GetOutputPort("limb_length_command").Eval(context),
        inverse_kinematics(geometry, start),
        rtol=0,
        atol=1e-15,
    )
    np.testing.assert_array_equal(
        system.GetOutputPort("gravity_model_update").Eval(context), np.zeros(GRAVITY_MODEL_UPDATE_SIZE)
    )
    assert system.GetOutputPort("calibration_active").Eval(context)[0] == 1.0
    assert _progress(system, context)[CALIBRATION_PROGRESS_PHASE] == PHASE_START
    assert not system.is_done(context) and system.status(context) == STATUS_RUNNING
    # No input feeds an output directly (all outputs are state): the station loop has no algebraic loop.
    assert not any(system.HasDirectFeedthrough(i, j) for i in range(2) for j in range(5))
    np.testing.assert_array_equal(system.poses, calibration_poses(geometry, 6))
    np.testing.assert_array_equal(system.final_pose, geometry.home_pose)
    with pytest.raises(RuntimeError, match="not taken all poses"):
        system.get_identification(context)


def test_python_loop_with_core_readings_identifies_exactly(geometry):
    """Each period: FixValue the ideal readings at the set-point, take the discrete update."""
    poses = calibration_poses(geometry, 6)
    final = geometry.home_pose + [0.0, 0.0, 0.01, 0.0, 0.0, 0.0]
    system = CalibrationRun(geometry, FAST, poses, final_pose=final)
    context = system.CreateDefaultContext()
    lengths_in, forces_in = system.GetInputPort("limb_lengths_measured"), system.GetInputPort("limb_forces_measured")
    setpoint, command = system.GetOutputPort("X_BP_setpoint"), system.GetOutputPort("limb_length_command")
    period = FAST.period
    phases, setpoints, commands, averaged = [], [], [], []
    for k in range(20000):
        context.SetTime(k * period)
        lengths, forces = _ideal_readings(geometry, setpoint.Eval(context))
        lengths_in.FixValue(context, lengths)
        forces_in.FixValue(context, forces)
        phase = int(_progress(system, context)[CALIBRATION_PROGRESS_PHASE])
        if phase == PHASE_AVERAGE:
            averaged.append((int(_progress(system, context)[CALIBRATION_PROGRESS_POSE]), setpoint.Eval(context).copy()))
        phases.append(phase)
        setpoints.append(setpoint.Eval(context).copy())
        commands.append(command.Eval(context).copy())
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        if system.is_done(context):
            break
    assert system.is_done(context), phases[-1]
    # The sequence: start, then move / settle / average per pose, return, done.
    changes = [p for j, p in enumerate(phases) if j == 0 or p != phases[j - 1]]
    assert changes == [PHASE_START] + [PHASE_MOVE, PHASE_SETTLE, PHASE_AVERAGE] * 6 + [PHASE_RETURN]
    # Averaging only at rest at each pose, for the configured number of samples.
    for j in range(6):
        at_pose = [q for i, q in averaged if i == j]
        assert len(at_pose) == FAST.average_samples
        np.testing.assert_array_equal(np.array(at_pose), np.tile(poses[j], (len(at_pose), 1)))
    np.testing.assert_allclose(setpoint.Eval(context), final, atol=0)
    # Set-points are interpolations between workspace poses: all inside. The command is their IK.
    assert np.all(geometry.in_workspace(np.array(setpoints)))
    np.testing.assert_allclose(commands, inverse_kinematics(geometry, np.array(setpoints)), rtol=0, atol=1e-15)
    # Exact identification: the readings are the model's.
    update = system.GetOutputPort("gravity_model_update").Eval(context)
    assert update[0] == 1.0
    assert update[1] == pytest.approx(MODEL.weight, rel=1e-10)
    np.testing.assert_allclose(update[2:5], MODEL.barycenter, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(update[5:], 0.0)  # the paper's model: no legs, no offsets
    assert system.GetOutputPort("calibration_active").Eval(context)[0] == 0.0
    np.testing.assert_array_equal(_progress(system, context), [6, PHASE_DONE, STATUS_IDENTIFIED])
    # The full identification, recomputed from the means in the Context, is the latched one.
    ident = system.get_identification(context)
    assert ident.n_poses == 6 and ident.model.weight == update[1]
    np.testing.assert_array_equal(ident.model.barycenter, update[2:5])
    data = system.get_calibration_data(context)
    np.testing.assert_array_equal(data.samples, np.full(6, FAST.average_samples))
    np.testing.assert_allclose(data.poses, poses, atol=1e-9)


class _IdealStation(LeafSystem):
    """Test harness: a perfect unloaded station that reads, one period late, IK and G^-1 w [S_G; C x S_G]."""

    def __init__(self, geometry, model, q0):
        super().__init__()
        self._geometry, self._model = geometry, model
        self._command = self.DeclareVectorInputPort("limb_length_command", 6)
        lengths, forces = _ideal_readings(geometry, q0, model)
        self._readings = self.DeclareDiscreteState(BasicVector(np.concatenate([lengths, forces, q0])))
        self.DeclarePeriodicDiscreteUpdateEvent(1e-3, 0.0, self._Sample)
        self.DeclareStateOutputPort("readings", self._readings)
        self.set_name("ideal_station")

    def _Sample(self, context, discrete_state):
        lengths = self._command.Eval(context)
        q = forward_kinematics(self._geometry, lengths, context.get_discrete_state(self._readings).value()[12:]).pose
        _, forces = _ideal_readings(self._geometry, q, self._model)
        discrete_state.set_value(self._readings, np.concatenate([lengths, forces, q]))


def _ideal_diagram(geometry, config, poses, start):
    from pydrake.systems.primitives import Demultiplexer

    builder = DiagramBuilder()
    station = builder.AddSystem(_IdealStation(geometry, MODEL, start))
    readings = builder.AddNamedSystem("readings", Demultiplexer([6, 6, 6]))
    calibration = builder.AddSystem(CalibrationRun(geometry, config, poses, initial_pose=start))
    wrong = GravityModel(weight=1000.0, barycenter=np.zeros(3))
    compensation = builder.AddSystem(GravityCompensationSystem(wrong))
    builder.Connect(station.GetOutputPort("readings"), readings.get_input_port())
    builder.Connect(readings.get_output_port(0), calibration.GetInputPort("limb_lengths_measured"))
    builder.Connect(readings.get_output_port(1), calibration.GetInputPort("limb_forces_measured"))
    builder.Connect(calibration.GetOutputPort("limb_length_command"), station.GetInputPort("limb_length_command"))
    builder.Connect(
        calibration.GetOutputPort("gravity_model_update"), compensation.GetInputPort("gravity_model_update")
    )
    # The compensation's other inputs are not under test here.
    for name in ("raw_wrench", "X_BP"):
        builder.ExportInput(compensation.GetInputPort(name), name)
    setpoint_log = LogVectorOutput(calibration.GetOutputPort("X_BP_setpoint"), builder, config.period)
    progress_log = LogVectorOutput(calibration.GetOutputPort("calibration_progress"), builder, config.period)
    active_log = LogVectorOutput(calibration.GetOutputPort("calibration_active"), builder, config.period)
    diagram = builder.Build()
    return diagram, calibration, compensation, (setpoint_log, progress_log, active_log)


def test_closed_loop_with_ideal_station_moves_within_bounds_and_updates_compensation(geometry, tmp_path):
    config = CalibrationRunConfig(settle_time=0.02, average_time=0.02, max_speed=0.05, max_angular_speed=0.2)
    start = geometry.home_pose + [-0.02, 0.01, 0.0, 0.0, math.radians(1.0), 0.0]
    poses = calibration_poses(geometry, 4)
    diagram, calibration, compensation, logs = _ideal_diagram(geometry, config, poses, start)
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("raw_wrench").FixValue(context, np.zeros(6))
    diagram.GetInputPort("X_BP").FixValue(context, geometry.home_pose)
    path = [start, *poses, geometry.home_pose]
    moves = sum(
        move_duration(a, b, config.max_speed, config.max_angular_speed)
        for a, b in zip(path[:-1], path[1:], strict=True)
    )
    expected_end = moves + len(poses) * (config.settle_time + config.average_time)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(expected_end - 0.05)
    calibration_context = calibration.GetMyContextFromRoot(context)
    assert not calibration.is_done(calibration_context)
    simulator.AdvanceTo(expected_end + 0.05 + 0.2)
    assert calibration.is_done(calibration_context)

    setpoint, progress, active = (log.FindLog(context) for log in logs)
    t, q = setpoint.sample_times(), setpoint.data().T
    dt = np.diff(t)
    v = np.linalg.norm(np.diff(q[:, :3], axis=0), axis=1) / dt
    assert v.max() <= config.max_speed * 1.001 and v.max() > 0.9 * config.max_speed
    # Angle rates bound the angular speed to within sqrt(1 + sin 5 deg) here.
    w = np.linalg.norm(np.diff(q[:, 3:], axis=0), axis=1) / dt
    assert w.max() <= config.max_angular_speed * 1.001
    assert np.all(geometry.in_workspace(q))
    # Active until the platform is back at the final pose, then 0 for good.
    a = active.data()[0]
    done = np.flatnonzero(a == 0.0)
    assert done.size and np.all(a[done[0] :] == 0.0) and np.all(a[: done[0]] == 1.0)
    np.testing.assert_allclose(q[done[0]], geometry.home_pose, atol=0)
    assert np.all(progress.data()[CALIBRATION_PROGRESS_STATUS][: done[0]] != STATUS_FAILED_IDENTIFICATION)

    # Exact model (one period of lag does not matter at rest), and the
    # compensation has taken it in place of its default.
    ident = calibration.get_identification(calibration_context)
    assert ident.model.weight == pytest.approx(MODEL.weight, rel=1e-10)
    np.testing.assert_allclose(ident.model.barycenter, MODEL.barycenter, atol=1e-11)
    in_force = compensation.get_gravity_model(compensation.GetMyContextFromRoot(context))
    assert in_force.weight == ident.model.weight
    np.testing.assert_array_equal(in_force.barycenter, ident.model.barycenter)

    # The calibration file: written atomically, read back by the core.
    path = tmp_path / "calibration.yaml"
    written = calibration.save_calibration(calibration_context, path)
    loaded = load_calibration(path)
    assert loaded.weight == written.model.weight
    np.testing.assert_array_equal(loaded.barycenter, written.model.barycenter)
    assert [p.name for p in tmp_path.iterdir()] == ["calibration.yaml"]


def _run_alone(system, lengths, forces, seconds):
    context = system.CreateDefaultContext()
    system.GetInputPort("limb_lengths_measured").FixValue(context, lengths)
    system.GetInputPort("limb_forces_measured").FixValue(context, forces)
    Simulator(system, context).AdvanceTo(seconds)
    return context


def test_a_platform_that_does_not_move_fails_identification_without_crashing(geometry, tmp_path):
    # The readings never change (a station that ignores the command): every
    # pose measures the same wrench, which no barycenter explains.
    system = CalibrationRun(geometry, FAST, calibration_poses(geometry, 6))
    lengths, forces = _ideal_readings(geometry, geometry.home_pose)
    context = _run_alone(system, lengths, forces, 8.0)
    assert system.is_done(context)
    assert system.status(context) == STATUS_FAILED_IDENTIFICATION
    np.testing.assert_array_equal(
        system.GetOutputPort("gravity_model_update").Eval(context), np.zeros(GRAVITY_MODEL_UPDATE_SIZE)
    )
    assert system.GetOutputPort("calibration_active").Eval(context)[0] == 0.0
    np.testing.assert_array_equal(_progress(system, context), [6, PHASE_DONE, STATUS_FAILED_IDENTIFICATION])
    with pytest.raises(ValueError, match="barycenter"):
        system.get_identification(context)
    # Nothing is written, and an existing file is left as it was.
    path = tmp_path / "calibration.yaml"
    path.write_text("old\n")
    with pytest.raises(ValueError):
        system.save_calibration(context, path)
    assert path.read_text() == "old\n" and len(list(tmp_path.iterdir())) == 1


def test_non_finite_forces_are_reported_as_a_measurement_failure(geometry):
    system = CalibrationRun(geometry, FAST, calibration_poses(geometry, 3))
    lengths, forces = _ideal_readings(geometry, geometry.home_pose)
    context = _run_alone(system, lengths, np.full(6, np.nan), 5.0)
    assert system.is_done(context) and system.status(context) == STATUS_FAILED_MEASUREMENT
    assert system.GetOutputPort("gravity_model_update").Eval(context)[0] == 0.0
    np.testing.assert_array_equal(system.get_calibration_data(context).samples, [np.nan] * 3)
    with pytest.raises(RuntimeError, match="no usable measurement"):
        system.get_identification(context)


def test_lengths_no_pose_produces_keep_it_waiting_at_the_initial_pose(geometry):
    start = geometry.home_pose + [0.0, 0.02, 0.0, 0.0, 0.0, 0.0]
    system = CalibrationRun(geometry, FAST, calibration_poses(geometry, 3), initial_pose=start)
    context = _run_alone(system, np.zeros(6), np.zeros(6), 0.1)
    assert system.phase(context) == PHASE_START
    assert system.GetOutputPort("calibration_active").Eval(context)[0] == 1.0
    np.testing.assert_allclose(
        system.GetOutputPort("limb_length_command").Eval(context),
        inverse_kinematics(geometry, start),
        rtol=0,
        atol=1e-15,
    )


def test_contexts_are_independent(geometry):
    system = CalibrationRun(geometry, FAST, calibration_poses(geometry, 3))
    lengths, forces = _ideal_readings(geometry, geometry.home_pose)
    ran = _run_alone(system, lengths, forces, 0.3)
    fresh = system.CreateDefaultContext()
    assert system.phase(ran) != PHASE_START and system.phase(fresh) == PHASE_START
    clone = ran.Clone()
    np.testing.assert_array_equal(
        system.GetOutputPort("X_BP_setpoint").Eval(clone), system.GetOutputPort("X_BP_setpoint").Eval(ran)
    )


def test_rejects_bad_construction(geometry):
    poses = calibration_poses(geometry, 6)
    with pytest.raises(ValueError, match="settle_time"):
        CalibrationRunConfig(settle_time=-1.0)
    with pytest.raises(ValueError, match="max_speed"):
        CalibrationRunConfig(max_speed=0.0)
    with pytest.raises(ValueError, match="at least 3"):
        CalibrationRun(geometry, FAST, poses[:2])
    outside = poses.copy()
    outside[2, 0] = geometry.home_pose[0] + 0.06
    with pytest.raises(ValueError, match="outside the workspace"):
        CalibrationRun(geometry, FAST, outside)
    with pytest.raises(ValueError, match="outside the workspace"):
        CalibrationRun(geometry, FAST, poses, final_pose=geometry.home_pose + [0, 0, 0.2, 0, 0, 0])
    # Defaults: the paper's 18 poses, returning home.
    system = CalibrationRun(geometry)
    assert system.poses.shape == (18, 6) and system.config.average_samples == 200
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 1e-3


# --------------------------------------------------------------------------- the station


def test_calibration_on_the_simulated_station_recovers_weight_and_barycenter(tmp_path):
    """Six poses on the station with fixtures and its default (paper-sized) noise.

    What the run should find: the paper's model has no legs, so G f also
    carries the legs' weight (``leg_weight_wrench``, about 90 N at home) and
    the identified w, C absorb its least-squares projection. Two checks:
    (1) the run's data, less the legs' weight, gives the rigid system's true
    w and C (masses from the data files); (2) the run's own result matches
    the identification of noise-free data (gravity + legs' weight, at the
    same poses). Tolerances: 4 standard errors predicted from the load-cell
    noise for these poses and sample counts, plus, in (2), 1 N and 0.1 mm
    for how the data's noise changes the identification's weighting of the
    legs' unmodelled residual (measured: 0.3 N, 0.03 mm).
    """
    scenario = load_scenario(overrides="fixtures: true\n")
    geometry = nominal_geometry(scenario)
    config = CalibrationRunConfig(settle_time=0.1, average_time=0.2, max_speed=0.1, max_angular_speed=0.3)
    poses = calibration_poses(geometry, 6)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    calibration = builder.AddSystem(CalibrationRun(geometry, config, poses, initial_pose=initial_pose(scenario)))
    for name in ("limb_lengths_measured", "limb_forces_measured"):
        builder.Connect(station.GetOutputPort(name), calibration.GetInputPort(name))
    builder.Connect(calibration.GetOutputPort("limb_length_command"), station.GetInputPort("limb_length_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = calibration.GetMyContextFromRoot(simulator.get_context())
    t = 0.0
    while not calibration.is_done(context) and t < 20.0:
        t += 0.5
        simulator.AdvanceTo(t)
    assert calibration.is_done(context) and calibration.status(context) == STATUS_IDENTIFIED
    # It went where it was sent (the PD sags about 25 um under the 1912 N load).
    q_true = station.GetOutputPort("platform_pose_true").Eval(station.GetMyContextFromRoot(simulator.get_context()))
    np.testing.assert_allclose(q_true, geometry.home_pose, atol=5e-5)

    data = calibration.get_calibration_data(context)
    ident = calibration.get_identification(context)
    np.testing.assert_allclose(data.poses, poses, atol=1e-4)  # tracking error and 0.05 mm encoder quanta
    mass, C = rigid_system_mass(scenario)
    truth = GravityModel(weight=mass * geometry.gravity, barycenter=C)
    sensors = scenario.sensors
    G = screw_matrix(geometry, data.poses)
    G1 = G.sum(axis=-1)
    wrench_cov = sensors.load_cell_noise_std**2 * G @ np.swapaxes(G, 1, 2)
    wrench_cov += sensors.load_cell_common_noise_std**2 * np.einsum("ni,nj->nij", G1, G1)
    expected = predicted_standard_errors(data.poses, truth, wrench_cov / data.samples[:, None, None])
    # About 0.4 N on w, 0.05 mm on C_x, C_y, 0.5 mm on C_z.
    assert expected.weight_std < 1.0 and np.all(expected.barycenter_std < [1e-4, 1e-4, 1e-3])

    # (1) Less the legs' weight: the rigid system itself.
    rigid = identify_gravity(data.poses, data.wrenches - leg_weight_wrench(geometry, data.poses))
    assert abs(rigid.model.weight - truth.weight) < 4 * expected.weight_std, (rigid.model.weight, truth.weight)
    assert np.all(np.abs(rigid.model.barycenter - C) < 4 * expected.barycenter_std), (rigid.model.barycenter, C)
    # Its residuals are the noise's; the run's own fit (no legs in the model) leaves a misfit well above it.
    noise = np.sqrt(np.mean(np.diagonal(wrench_cov / data.samples[:, None, None], axis1=1, axis2=2), axis=0))
    noise_force, noise_torque = np.sqrt(np.mean(noise[:3] ** 2)), np.sqrt(np.mean(noise[3:] ** 2))
    assert rigid.residual_rms_force < 2 * noise_force and rigid.residual_rms_torque < 2 * noise_torque
    assert ident.residual_rms_force > 3 * noise_force

    # (2) The run's result: the reference the legs' weight biases it to.
    noise_free = [gravity_wrench(mass, C, q, geometry.gravity) for q in data.poses]
    reference = identify_gravity(data.poses, np.array(noise_free) + leg_weight_wrench(geometry, data.poses))
    assert abs(ident.model.weight - reference.model.weight) < 4 * expected.weight_std + 1.0
    assert np.all(np.abs(ident.model.barycenter - reference.model.barycenter) < 4 * expected.barycenter_std + 1e-4)
    update = calibration.GetOutputPort("gravity_model_update").Eval(context)
    np.testing.assert_array_equal(update, gravity_model_update_vector(ident.model))
    np.testing.assert_array_equal(update[:5], np.concatenate([[1.0, ident.model.weight], ident.model.barycenter]))
    # The bias itself, for the record: the legs add about 90 N and move C_z up by a few mm.
    assert 80.0 < ident.model.weight - truth.weight < 105.0
    assert 1e-3 < ident.model.barycenter[2] - C[2] < 1e-2
    calibration.save_calibration(context, tmp_path / "calibration.yaml")
    assert load_calibration(tmp_path / "calibration.yaml").weight == ident.model.weight
