"""MakeStewartStation: port contract, G f against gravity + external wrench, noise, as-built errors."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, PortDataType
from pydrake.systems.primitives import LogVectorOutput

from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix
from spft_drake.core.wrench import leg_wrench, screw_matrix, wrench_of_force_at_point
from spft_drake.errors import SpftInputError
from spft_drake.multibody import sdf_model
from spft_drake.multibody.external_wrench import ExternalWrenchApplier
from spft_drake.multibody.leg_statics import gravity_wrench, leg_weight_wrench
from spft_drake.stations import (
    SIMULATION_ONLY_INPUT_PORTS,
    SIMULATION_ONLY_OUTPUT_PORTS,
    STATION_INPUT_PORTS,
    STATION_OUTPUT_PORTS,
    MakeStewartStation,
    is_simulation_only,
    load_scenario,
)
from spft_drake.stations.limb_sensors import LimbSensorModel
from spft_drake.stations.noise_budget import (
    PAPER_FORCE_MAGNITUDE_STD,
    PAPER_TORQUE_STD,
    LoadCellNoise,
    derive_load_cell_noise,
)
from spft_drake.stations.stewart_station import (
    as_built_geometry,
    as_built_sensor_config,
    initial_pose,
    nominal_geometry,
    rigid_system_mass,
    set_station_pose,
    station_plant,
)

pytestmark = pytest.mark.sim

QUIET = "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0}\n"
# Paper 4.1: 15 kg hung at this point of P, g = 10 m/s^2.
KNOWN_LOAD_POINT = np.array([0.302874, -0.175192, 0.08964])
KNOWN_LOAD_FORCE = np.array([0.0, 0.0, -150.0])


@pytest.fixture(scope="module")
def quiet_scenario():
    return load_scenario(overrides=QUIET)


@pytest.fixture(scope="module")
def quiet_station(quiet_scenario):
    return MakeStewartStation(quiet_scenario)


def _hold(station, scenario, q, external=None, seconds=0.25):
    context = station.CreateDefaultContext()
    set_station_pose(station, context, scenario, q)
    station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(nominal_geometry(scenario), q))
    if external is not None:
        station.GetInputPort("external_wrench").FixValue(context, external)
    Simulator(station, context).AdvanceTo(seconds)
    return context


def test_port_contract(quiet_station):
    station = quiet_station
    assert station.get_name() == "stewart_station"
    inputs = {station.get_input_port(i).get_name(): station.get_input_port(i) for i in range(station.num_input_ports())}
    outputs = {
        station.get_output_port(i).get_name(): station.get_output_port(i) for i in range(station.num_output_ports())
    }
    # Exactly the hardware contract plus the documented simulation-only ports.
    assert set(inputs) == set(STATION_INPUT_PORTS) | set(SIMULATION_ONLY_INPUT_PORTS)
    assert set(outputs) == set(STATION_OUTPUT_PORTS) | set(SIMULATION_ONLY_OUTPUT_PORTS)
    assert STATION_INPUT_PORTS == {"limb_length_command": 6}
    assert STATION_OUTPUT_PORTS == {"limb_lengths_measured": 6, "limb_forces_measured": 6, "station_status": 7}
    for table, ports in (
        (STATION_INPUT_PORTS | SIMULATION_ONLY_INPUT_PORTS, inputs),
        (STATION_OUTPUT_PORTS | SIMULATION_ONLY_OUTPUT_PORTS, outputs),
    ):
        for name, size in table.items():
            if size is None:  # model-dependent size or abstract
                continue
            else:
                assert ports[name].get_data_type() == PortDataType.kVectorValued and ports[name].size() == size
    assert outputs["query_object"].get_data_type() == PortDataType.kAbstractValued
    for name in list(STATION_INPUT_PORTS) + list(STATION_OUTPUT_PORTS):
        assert not is_simulation_only(name)
    for name in list(SIMULATION_ONLY_INPUT_PORTS) + list(SIMULATION_ONLY_OUTPUT_PORTS):
        assert is_simulation_only(name)
    # Every subsystem is named (logs and GraphViz read like the design).
    names = [s.get_name() for s in station.GetSystems()]
    assert {"plant", "plant_signals", "stewart_plant_io", "limb_readings_split"} <= set(names)
    assert all(n and not n.startswith("drake/") for n in names), names


def test_station_rejects_a_plant_without_constraints():
    # Refused when the scenario is loaded, naming the field and what it accepts.
    with pytest.raises(SpftInputError, match="one of sap") as e:
        load_scenario(overrides="plant_config: {discrete_contact_approximation: tamsi}")
    assert e.value.field == "plant_config.discrete_contact_approximation"
    # And by the builder itself, for a scenario made in code.
    scenario = load_scenario()
    scenario.plant_config.discrete_contact_approximation = "tamsi"
    with pytest.raises(ValueError, match="SAP"):
        MakeStewartStation(scenario)


CASES = {
    # name: (scenario overrides, pose offset, external force in B, point in P, couple in B)
    "bare_home_push": ("", [0, 0, 0, 0, 0, 0], [40.0, -25.0, -60.0], [0.3, 0.1, 0.05], [0.0, 0.0, 0.0]),
    "fixtures_tilted": (
        "fixtures: true\n",
        [0.03, -0.04, 0.02, np.radians(4), np.radians(-3), np.radians(5)],
        [-30.0, 20.0, 10.0],
        [-0.2, 0.25, 0.3],
        [5.0, -8.0, 12.0],
    ),
    "off_axis_payload": (
        "fixtures: true\npayloads: [off_axis_component]\n",
        [-0.04, 0.02, -0.03, np.radians(-5), np.radians(2), np.radians(-4)],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
    ),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def held(request):
    overrides, offset, force, point, couple = CASES[request.param]
    scenario = load_scenario(overrides=QUIET + overrides)
    station = MakeStewartStation(scenario)
    geometry = nominal_geometry(scenario)
    q = geometry.home_pose + np.asarray(offset)
    external = np.concatenate([force, couple, point])
    context = _hold(station, scenario, q, external)
    q_true = station.GetOutputPort("platform_pose_true").Eval(context)
    f = station.GetOutputPort("limb_forces_measured").Eval(context)
    mass, C = rigid_system_mass(scenario)
    # Expected load on the platform, independent of Drake: gravity of the rigid
    # system (YAML masses) and the external force moved to o1, in P.
    R = rotation_matrix(q_true[3:])
    W_ext = wrench_of_force_at_point(R.T @ force, point) + np.concatenate([[0, 0, 0], R.T @ np.asarray(couple)])
    W_expected = gravity_wrench(mass, C, q_true, geometry.gravity) + W_ext
    return request.param, station, context, geometry, q_true, f, W_ext, W_expected


def test_true_external_wrench_output(held):
    _, station, context, _, _, _, W_ext, _ = held
    np.testing.assert_allclose(station.GetOutputPort("external_wrench_true").Eval(context), W_ext, atol=1e-9)


def test_gf_matches_gravity_plus_external_once_leg_weight_is_accounted_for(held):
    name, _, _, geometry, q, f, _, W_expected = held
    error = leg_wrench(geometry, q, f) - leg_weight_wrench(geometry, q) - W_expected
    # Issue 3 asks for well under 0.1 N.
    assert np.max(np.abs(error[:3])) < 5e-3, (name, error)
    assert np.max(np.abs(error[3:])) < 5e-3, (name, error)


def test_gf_without_leg_weight_correction_is_off_by_the_legs_weight(held):
    # Not a bug: the paper's model ignores the legs (10 kg cylinder + 4 kg rod
    # each), and the rod-tip load cells see only the axial part of what the
    # legs lean on the platform. At the home pose G f overstates the weight by
    # 90.7 N (about 1.5 x the 60 N intention threshold); this test documents it.
    name, _, _, geometry, q, f, _, W_expected = held
    error = leg_wrench(geometry, q, f) - W_expected
    np.testing.assert_allclose(error, leg_weight_wrench(geometry, q), atol=5e-3)
    # 85-100 N over these poses: pose-dependent, like the paper's systematic error.
    assert 80.0 < np.linalg.norm(error[:3]) < 105.0, (name, error)
    if name == "bare_home_push":
        assert error[2] == pytest.approx(-90.74, abs=0.05)


def test_actuator_force_would_be_further_off(quiet_scenario, quiet_station):
    geometry = nominal_geometry(quiet_scenario)
    context = _hold(quiet_station, quiet_scenario, geometry.home_pose)
    f_act = quiet_station.GetOutputPort("actuator_forces_true").Eval(context)
    W = gravity_wrench(*rigid_system_mass(quiet_scenario), geometry.home_pose, geometry.gravity)
    # Six rods' axial weight on top of the lateral leg term: about 264 N (docs/drake.md, section The plant, says 258 N).
    assert 250.0 < -(leg_wrench(geometry, geometry.home_pose, f_act) - W)[2] < 275.0


def test_as_built_joint_errors_move_the_simulated_joints():
    scenario = load_scenario(overrides=QUIET + "as_built: {joint_centre_std: 2.0e-4, seed: 7}")
    nominal, built = nominal_geometry(scenario), as_built_geometry(scenario)
    d = np.concatenate([built.A - nominal.A, built.B - nominal.B]).ravel()
    assert 1e-4 < d.std() < 3e-4
    station = MakeStewartStation(scenario)
    context = _hold(station, scenario, nominal.home_pose, seconds=0.05)
    q = station.GetOutputPort("platform_pose_true").Eval(context)
    lengths = station.GetOutputPort("limb_lengths_true").Eval(context)
    np.testing.assert_allclose(lengths, inverse_kinematics(built, q), atol=1e-9)
    assert np.max(np.abs(lengths - inverse_kinematics(nominal, q))) > 5e-5
    # Same seed, same machine.
    np.testing.assert_array_equal(as_built_geometry(scenario).A, built.A)


def test_as_built_load_cell_draws_are_seeded():
    base = "as_built: {load_cell_offset_std: 2.0, load_cell_gain_std: 0.01, seed: 3}"
    a = as_built_sensor_config(load_scenario(overrides=base))
    b = as_built_sensor_config(load_scenario(overrides=base))
    assert a.load_cell_offset == b.load_cell_offset and a.load_cell_gain_error == b.load_cell_gain_error
    assert np.std(a.load_cell_offset) > 0.3 and np.std(a.load_cell_gain_error) > 1e-3
    zero = as_built_sensor_config(load_scenario())
    assert zero.load_cell_offset == [0.0] * 6 and zero.load_cell_gain_error == [0.0] * 6


def test_default_noise_figures_follow_the_written_derivation():
    scenario = load_scenario()
    geometry = nominal_geometry(scenario)
    derived = derive_load_cell_noise(geometry)
    assert scenario.sensors.load_cell_noise_std == pytest.approx(derived.independent, rel=1e-3)
    assert scenario.sensors.load_cell_common_noise_std == pytest.approx(derived.common, rel=1e-3)
    # Monte Carlo with the numeric core, independent of the closed form.
    rng = np.random.default_rng(0)
    n = 40000
    noise = LoadCellNoise(scenario.sensors.load_cell_noise_std, scenario.sensors.load_cell_common_noise_std)
    df = noise.independent * rng.standard_normal((n, 6)) + noise.common * rng.standard_normal((n, 1))
    G = screw_matrix(geometry, geometry.home_pose)
    W = wrench_of_force_at_point(KNOWN_LOAD_FORCE, KNOWN_LOAD_POINT) + df @ G.T
    assert np.std(np.linalg.norm(W[:, :3], axis=1), ddof=1) == pytest.approx(PAPER_FORCE_MAGNITUDE_STD, rel=0.02)
    np.testing.assert_allclose(np.std(W[:, 3:5], axis=0, ddof=1), PAPER_TORQUE_STD, rtol=0.02)


def test_known_load_experiment_shows_the_papers_repeatability():
    # Paper 4.1 in simulation: default sensor noise, 15 kg at the paper's point
    # (as an external force, g = 10 as in the paper), 1000 samples at 1 kHz.
    scenario = load_scenario()
    geometry = nominal_geometry(scenario)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    log = LogVectorOutput(station.GetOutputPort("limb_forces_measured"), builder, 1e-3)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station_context = station.GetMyMutableContextFromRoot(context)
    q = geometry.home_pose
    station.GetInputPort("limb_length_command").FixValue(station_context, inverse_kinematics(geometry, q))
    station.GetInputPort("external_wrench").FixValue(
        station_context, np.concatenate([KNOWN_LOAD_FORCE, [0, 0, 0], KNOWN_LOAD_POINT])
    )
    Simulator(diagram, context).AdvanceTo(1.2)
    times, f = log.FindLog(context).sample_times(), log.FindLog(context).data().T
    f = f[times > 0.2]
    q_true = station.GetOutputPort("platform_pose_true").Eval(station_context)
    W = leg_wrench(geometry, q_true, f) - leg_weight_wrench(geometry, q_true)
    W -= gravity_wrench(*rigid_system_mass(scenario), q_true, geometry.gravity)
    F = np.linalg.norm(W[:, :3], axis=1)
    assert f.shape[0] >= 999
    # Repeatability: S_FM about 13.7 N and S_M about 3.3 N·m (sampling error ~2.2 % at n = 1000).
    assert np.std(F, ddof=1) == pytest.approx(PAPER_FORCE_MAGNITUDE_STD, rel=0.08)
    np.testing.assert_allclose(np.std(W[:, 3:5], axis=0, ddof=1), PAPER_TORQUE_STD, rtol=0.08)
    # Accuracy: the mean is the known load (paper: [0, 0, -150 N, 26.2788, 45.4311, 0 N·m]).
    assert np.mean(F) == pytest.approx(150.0, abs=4 * 13.7 / np.sqrt(f.shape[0]))
    np.testing.assert_allclose(np.mean(W[:, 3:], axis=0), [26.2788, 45.4311, 0.0], atol=4 * 3.3 / np.sqrt(f.shape[0]))


def test_same_seed_same_readings():
    scenario = load_scenario()
    runs = []
    for _ in range(2):
        station = MakeStewartStation(scenario)
        context = _hold(station, scenario, nominal_geometry(scenario).home_pose, seconds=0.02)
        runs.append(station.GetOutputPort("limb_forces_measured").Eval(context).copy())
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize("sampled", [False, True])
def test_sampled_readings_are_the_truth_readout_in_motion_and_against_an_end_stop(sampled):
    # The sensors compute the rod-tip force in their own sample event, the truth
    # port when it is read: both from the net actuation away from the stroke
    # limits, from the reactions near them. Noise-free and unquantised, the
    # sample of the step to x_k must equal the truth at x_k. (With the station's
    # unsampled plant, whose reactions are the step it will take, a leg near its
    # limit reads in its truth the step the next sample will read.)
    scenario = load_scenario(
        overrides="sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_resolution: 0.0}\n"
        f"plant_config: {{use_sampled_output_ports: {str(sampled).lower()}}}"
    )
    geometry = nominal_geometry(scenario)
    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(scenario))
    names = ("limb_lengths_measured", "limb_forces_measured", "limb_lengths_true", "limb_forces_true")
    logs = {n: LogVectorOutput(station.GetOutputPort(n), builder, 1e-3) for n in names}
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station_context = station.GetMyMutableContextFromRoot(context)
    q = geometry.home_pose + np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0])
    set_station_pose(station, context, scenario, q)
    command = inverse_kinematics(geometry, q)
    command[0] = geometry.stroke.max_length + 0.2  # leg 1 runs into its end stop
    station.GetInputPort("limb_length_command").FixValue(station_context, command)
    station.GetInputPort("external_wrench").FixValue(station_context, [30.0, -20.0, -50.0, 0, 0, 0, 0.2, 0.1, 0.05])
    Simulator(diagram, context).AdvanceTo(0.3)
    data = {n: log.FindLog(context).data().T for n, log in logs.items()}
    lengths = data["limb_lengths_true"]
    assert np.max(lengths[:, 0]) > geometry.stroke.max_length - 1e-5  # at the stop
    assert np.max(np.abs(np.diff(lengths[:, 0]))) > 1e-3  # and moving fast on the way there
    # Sample and truth at each 1 ms log read the same plant outputs. (At t = 0
    # the plant has not stepped and its sampled outputs are zero: the forces
    # read then are the resting statics, so the comparison starts at 1 ms.)
    np.testing.assert_array_equal(data["limb_lengths_measured"], lengths)
    measured, truth = data["limb_forces_measured"], data["limb_forces_true"]
    np.testing.assert_array_equal(measured[1:, 1:], truth[1:, 1:])  # legs 2-6, clear of their limits
    if sampled:
        np.testing.assert_array_equal(measured[1:, 0], truth[1:, 0])
        return
    same = measured[1:-1, 0] == truth[1:-1, 0]
    next_sample = measured[2:, 0] == truth[1:-1, 0]
    assert np.all(same | next_sample)
    assert np.sum(~same) > 250  # leg 1 sat at its limit (or came at it fast) for a quarter of a second
    # The step ahead only where the readout's clearance (1 mm plus ten steps at the leg's speed) is short.
    speed = np.abs(np.gradient(lengths[:, 0], 1e-3))[1:-1]
    far = lengths[1:-1, 0] < geometry.stroke.max_length - (2e-3 + 20e-3 * speed)
    assert far.sum() >= 10 and np.all(same[far])


@pytest.mark.parametrize("resolution", [5e-5, 0.0])
def test_the_per_sample_fast_path_gives_the_same_doubles_as_the_general_one(resolution):
    # StewartPlantIO samples through LegReadout.make_sampler (the compiled kernel); it must be
    # exactly LimbSensorModel.measure applied to LegReadout.lengths_and_tip_forces.
    scenario = load_scenario(
        overrides="fixtures: true\n"
        f"sensors: {{encoder_resolution: {resolution}, encoder_noise_std: 2.0e-5, seed: 4,"
        " load_cell_offset: [1.0, -2.0, 0.5, 0.0, 3.0, -0.25], load_cell_gain_error: [0.01, 0, 0, 0.05, 0, -0.1]}\n"
    )
    station = MakeStewartStation(scenario)
    io = station.GetSubsystemByName("stewart_plant_io")
    sensors = LimbSensorModel(io.sensor_config)
    sampler = io.legs.make_sampler(sensors)
    geometry = nominal_geometry(scenario)
    context = station.CreateDefaultContext()
    q = geometry.home_pose + np.array([0.02, -0.01, 0.03, 0.05, -0.04, 0.03])
    station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(geometry, q))
    simulator = Simulator(station, context)
    for k, t in enumerate((0.003, 0.02, 0.05)):  # in motion towards q
        simulator.AdvanceTo(t)
        signals = io.GetInputPort("plant_signals").Eval(io.GetMyContextFromRoot(context))
        fast = np.full(12, np.nan)
        assert sampler(signals, 1000 + k, fast)
        s = signals.tolist()
        assert fast.tolist() == sensors.measure(1000 + k, *io.legs.lengths_and_tip_forces(io.legs.post_step(s)))


def test_standalone_external_wrench_applier():
    # For other plants; the station folds the same conversion into StewartPlantIO.
    station = MakeStewartStation(load_scenario(overrides=QUIET))
    platform = station_plant(station).GetBodyByName(sdf_model.PLATFORM_BODY)
    applier = ExternalWrenchApplier(platform)
    context = applier.CreateDefaultContext()
    w = np.array([30.0, -20.0, 10.0, 5.0, -8.0, 12.0, -0.2, 0.25, 0.3])
    q = np.array([0.01, -0.02, 0.75, 0.05, -0.03, 0.04])
    applier.GetInputPort("platform_pose").FixValue(context, q)
    (none,) = applier.GetOutputPort("applied_spatial_forces").Eval(context)
    assert none.body_index == platform.index() and np.all(none.F_Bq_W.get_coeffs() == 0)
    applier.GetInputPort("external_wrench").FixValue(context, w)
    (force,) = applier.GetOutputPort("applied_spatial_forces").Eval(context)
    np.testing.assert_array_equal(force.p_BoBq_B, w[6:9])
    np.testing.assert_array_equal(force.F_Bq_W.translational(), w[0:3])
    np.testing.assert_array_equal(force.F_Bq_W.rotational(), w[3:6])
    R = rotation_matrix(q[3:])
    expected = wrench_of_force_at_point(R.T @ w[0:3], w[6:9]) + np.concatenate([[0, 0, 0], R.T @ w[3:6]])
    np.testing.assert_allclose(applier.GetOutputPort("external_wrench_true").Eval(context), expected, atol=1e-12)


def test_the_station_starts_at_rest_under_its_load():
    # The platform starts pre-sagged by the PD's static deflection, and the
    # load cells read the resting load from the first instant: no start-up
    # transient for an estimator to mistake for a push.
    scenario = load_scenario(
        overrides="payloads: [off_axis_component]\n"
        "sensors: {load_cell_noise_std: 0.0, load_cell_common_noise_std: 0.0, encoder_resolution: 0.0}"
    )
    station = MakeStewartStation(scenario)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    geometry = nominal_geometry(scenario)
    station.GetInputPort("limb_length_command").FixValue(context, inverse_kinematics(geometry, initial_pose(scenario)))
    simulator.Initialize()
    f0 = station.GetOutputPort("limb_forces_measured").Eval(context).copy()
    q0 = station.GetOutputPort("platform_pose_true").Eval(context).copy()
    simulator.AdvanceTo(0.05)
    f1 = station.GetOutputPort("limb_forces_measured").Eval(context)
    q1 = station.GetOutputPort("platform_pose_true").Eval(context)
    assert np.all(f0 < 0)
    np.testing.assert_allclose(f0, f1, rtol=0, atol=0.5)
    np.testing.assert_allclose(q0, q1, rtol=0, atol=1e-6)
    # And the sag is what the PD's stiffness predicts: tens of micrometres below the command.
    assert 5e-6 < initial_pose(scenario)[2] - q0[2] < 1e-4


def test_a_kernel_compiles_without_a_writable_cache():
    # core.compiled, which the sensor kernel and the fault checks use: numba refuses cache=True where no
    # folder for the cache can be written (a read-only install and home); the kernel is then compiled in
    # each process instead of failing the import.
    from spft_drake.core.compiled import compiled

    asked = []

    def njit(function=None, **options):  # numba.njit's two forms: njit(f) and njit(**options)(f)
        asked.append(options)
        if function is not None:
            return lambda *args: ("compiled", function(*args))

        def decorate(f):
            raise RuntimeError("cannot cache function 'f': no locator available for file 'f.py'")

        return decorate

    kernel = compiled(lambda x: 2 * x, njit=njit)
    assert asked == [{"cache": True}, {}]
    assert kernel(3) == ("compiled", 6)
