"""The dynamic compensation system: alone against the core, its set-point register's timing, and on the station.

The station test drives the simulated station through the alignment
controller (a scripted intention: accelerate to the speed limit, cruise,
stop; then the same in rotation) with no external load and noiseless load
cells, and compares the compensated external wrench with the truth (zero)
with and without the dynamic compensation. The gravity model is the
station's exact static one (extended model at the true leg masses), so what
is left is what the motion adds.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from spft_drake.alignment.resolved_run import load_alignment_scenario, resolve_run
from spft_drake.core.gravity import GravityModel
from spft_drake.core.gravity_extended import true_leg_parameters
from spft_drake.core.inertia import motion_wrench, setpoint_motion
from spft_drake.stations.stewart_station import MakeStewartStation, nominal_geometry, station_plant
from spft_drake.systems.alignment_controller import AlignmentController
from spft_drake.systems.command_ramp import command_ramp
from spft_drake.systems.dynamic_compensation import (
    DYNAMIC_STATUS_ACTIVE,
    DynamicCompensationConfig,
    DynamicCompensationSystem,
    add_dynamic_compensation,
    history_length,
    setpoint_history,
)
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID, ForwardKinematicsSystem
from spft_drake.systems.gravity_compensation import (
    GRAVITY_MODEL_SIZE,
    GravityCompensationSystem,
    gravity_model_to_vector,
)
from spft_drake.systems.intention_recognition import INTENTION_SIZE
from spft_drake.systems.wrench_estimation import WrenchEstimationSystem

PERIOD = 0.005
INERTIA = np.array([[19.6, -0.46, -2.2], [-0.46, 24.8, -1.5], [-2.2, -1.5, 18.8]])


def _config(**kw) -> DynamicCompensationConfig:
    return DynamicCompensationConfig(rotational_inertia=INERTIA.ravel().tolist(), leg_own_inertia=0.34, **kw)


def _history(rng, n, t0):
    """n set-point samples of a smooth random motion near home, newest first, and the register's layout."""
    home = np.array([0.0, 0.0, 0.7, 0.0, 0.0, 0.0])
    t = t0 - PERIOD * np.arange(n)
    a, b, c = rng.normal(size=(3, 6)) * np.r_[0.01, 0.01, 0.01, 0.02, 0.02, 0.02]
    samples = home + a + np.outer(t - t0, b) + np.outer((t - t0) ** 2, c) * 5.0
    return samples, np.r_[samples.ravel(), t0]


def test_system_matches_the_core(geometry, rng):
    config = _config()
    n = history_length(config, PERIOD)
    system = DynamicCompensationSystem(geometry, config, PERIOD, n)
    context = system.CreateDefaultContext()
    model = resolve_run(load_alignment_scenario()).nominal_gravity_model
    model_vector = gravity_model_to_vector(model)
    wrench_in = rng.normal(size=6) * 50.0
    system.GetInputPort("external_wrench").FixValue(context, wrench_in)
    system.GetInputPort("gravity_model").FixValue(context, model_vector)
    for t0, age in ((1.0, 0.0), (1.0, 0.002), (2.345, PERIOD)):
        samples, history = _history(rng, n, t0)
        system.GetInputPort("setpoint_history").FixValue(context, history)
        context.SetTime(t0 + age)
        q, qd, qdd = setpoint_motion(samples, PERIOD, config.delay - age)
        system.GetInputPort("X_BP").FixValue(context, q + 2e-5)  # the machine follows, a little behind
        expected = motion_wrench(
            model.weight / geometry.gravity,
            model.barycenter,
            INERTIA,
            q,
            qd,
            qdd,
            geometry=geometry,
            leg_own_inertia=0.34,
        )
        inertial = system.GetOutputPort("inertial_wrench").Eval(context)
        np.testing.assert_allclose(inertial, expected, rtol=1e-9)  # the age t - t0 is rounded
        assert np.linalg.norm(expected[:3]) > 1.0  # a real motion, not a trivial zero
        np.testing.assert_allclose(system.GetOutputPort("external_wrench").Eval(context), wrench_in - expected)
        status = system.GetOutputPort("dynamic_compensation_status").Eval(context)
        assert status[DYNAMIC_STATUS_ACTIVE] == 1.0
        np.testing.assert_allclose(status[1], np.sqrt(3) * 2e-5, rtol=1e-6)
    # A set-point at rest: nothing to compensate.
    system.GetInputPort("setpoint_history").FixValue(context, np.r_[np.tile(samples[0], n), t0])
    system.GetInputPort("X_BP").FixValue(context, samples[0])
    np.testing.assert_array_equal(system.GetOutputPort("inertial_wrench").Eval(context), np.zeros(6))
    np.testing.assert_array_equal(system.GetOutputPort("external_wrench").Eval(context), wrench_in)
    system.GetInputPort("setpoint_history").FixValue(context, history)
    system.GetInputPort("X_BP").FixValue(context, q + 2e-5)
    # Legs off: the rigid system alone.
    no_legs = DynamicCompensationSystem(geometry, _config(legs=False), PERIOD, n)
    ctx = no_legs.CreateDefaultContext()
    for name in ("external_wrench", "gravity_model", "setpoint_history", "X_BP"):
        no_legs.GetInputPort(name).FixValue(ctx, system.GetInputPort(name).Eval(context))
    ctx.SetTime(context.get_time())
    np.testing.assert_allclose(
        no_legs.GetOutputPort("inertial_wrench").Eval(ctx),
        motion_wrench(model.weight / geometry.gravity, model.barycenter, INERTIA, q, qd, qdd),
        rtol=1e-9,
    )


def test_a_modelled_motion_is_compensated_as_it_is_given(geometry, rng):
    """``servo_model``: the ``motion`` input [q; q'; q''] (the servo model's, already delayed) is the motion,
    with no set-point history and no delay of its own; at rest, nothing."""
    config = _config(servo_model=True, delay=0.002)
    system = DynamicCompensationSystem(geometry, config, PERIOD, history_length(config, PERIOD))
    assert system.HasInputPort("motion") and not system.HasInputPort("setpoint_history")
    context = system.CreateDefaultContext()
    model = resolve_run(load_alignment_scenario()).nominal_gravity_model
    wrench_in = rng.normal(size=6) * 50.0
    system.GetInputPort("external_wrench").FixValue(context, wrench_in)
    system.GetInputPort("gravity_model").FixValue(context, gravity_model_to_vector(model))
    q = np.array([0.004, -0.002, 0.705, 0.01, -0.004, 0.002])
    qd, qdd = rng.normal(size=(2, 6)) * np.r_[0.01, 0.01, 0.01, 0.02, 0.02, 0.02]
    system.GetInputPort("motion").FixValue(context, np.concatenate([q, qd, qdd]))
    system.GetInputPort("X_BP").FixValue(context, q + 1e-5)
    context.SetTime(3.21)
    expected = motion_wrench(
        model.weight / geometry.gravity, model.barycenter, INERTIA, q, qd, qdd, geometry=geometry, leg_own_inertia=0.34
    )
    np.testing.assert_allclose(system.GetOutputPort("inertial_wrench").Eval(context), expected, rtol=1e-9)
    np.testing.assert_allclose(system.GetOutputPort("external_wrench").Eval(context), wrench_in - expected)
    system.GetInputPort("motion").FixValue(context, np.concatenate([q, np.zeros(12)]))
    np.testing.assert_array_equal(system.GetOutputPort("external_wrench").Eval(context), wrench_in)


def test_no_compensation_where_the_platform_does_not_follow_its_setpoint(geometry, rng):
    # E.g. the calibration run drives the legs while the controller holds its set-point.
    config = _config()
    n = history_length(config, PERIOD)
    system = DynamicCompensationSystem(geometry, config, PERIOD, n)
    context = system.CreateDefaultContext()
    samples, history = _history(rng, n, 0.5)
    wrench_in = rng.normal(size=6)
    system.GetInputPort("external_wrench").FixValue(context, wrench_in)
    system.GetInputPort("gravity_model").FixValue(context, np.r_[1950.0, 0.07, 0.05, 0.3, np.zeros(8)])
    system.GetInputPort("setpoint_history").FixValue(context, history)
    context.SetTime(0.5)
    q, _, _ = setpoint_motion(samples, PERIOD, config.delay)
    for offset in (np.r_[0.0, 2e-3, 0, 0, 0, 0], np.r_[0, 0, 0, 0, 0, -5e-3]):
        system.GetInputPort("X_BP").FixValue(context, q + offset)
        np.testing.assert_array_equal(system.GetOutputPort("inertial_wrench").Eval(context), np.zeros(6))
        np.testing.assert_array_equal(system.GetOutputPort("external_wrench").Eval(context), wrench_in)
        assert system.GetOutputPort("dynamic_compensation_status").Eval(context)[DYNAMIC_STATUS_ACTIVE] == 0.0


def test_config_validation(geometry):
    for bad in (
        {"delay": -0.001},
        {"delay": float("nan")},
        {"rotational_inertia": [1.0] * 8},
        {"rotational_inertia": [1, 0.5, 0, 0, 1, 0, 0, 0, 1]},  # not symmetric
        {"rotational_inertia": [1, 0, 0, 0, 1, 0, 0, 0, 3]},  # principal moments break the triangle inequality
        {"rotational_inertia": [-1, 0, 0, 0, 1, 0, 0, 0, 1]},
        {"leg_own_inertia": -0.1},
        {"tracking_tolerance": 0.0},
    ):
        with pytest.raises(ValueError):
            DynamicCompensationConfig(**bad).validate()
    DynamicCompensationConfig(rotational_inertia=INERTIA.ravel().tolist()).validate()
    with pytest.raises(ValueError):  # too few samples for the delay
        DynamicCompensationSystem(geometry, _config(delay=0.02), PERIOD, 4)


def _controller_rig(geometry, config, intention):
    """Alignment controller (FK valid, a fixed intention) feeding a set-point register."""
    builder = DiagramBuilder()
    controller = builder.AddSystem(AlignmentController(geometry, config))
    fk_status = np.zeros(FK_STATUS_SIZE)
    fk_status[FK_STATUS_VALID] = 1.0
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(fk_status)).get_output_port(), controller.GetInputPort("fk_status")
    )
    builder.Connect(
        builder.AddSystem(ConstantVectorSource(intention)).get_output_port(), controller.GetInputPort("intention")
    )
    initial = controller.GetOutputPort("pose_setpoint").Eval(controller.CreateDefaultContext())
    register = builder.AddSystem(setpoint_history(initial, config.period, 5))
    builder.Connect(controller.GetOutputPort("pose_setpoint"), register.get_input_port())
    return builder.Build(), controller, register


def test_setpoint_history_dates_its_samples(geometry):
    scenario = load_alignment_scenario()
    intention = np.zeros(INTENTION_SIZE)
    intention[:6] = [1, 0.6, -0.8, 0.0, 200.0, 140.0]  # translate, speed-limited
    diagram, controller, register = _controller_rig(geometry, scenario.controller, intention)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    seen = {}  # time a set-point was computed -> the set-point
    for k in range(1, 16):
        for t in ((k - 0.5) * PERIOD, k * PERIOD):
            simulator.AdvanceTo(t)
            newest = controller.GetOutputPort("pose_setpoint").Eval(controller.GetMyContextFromRoot(context))
            y = register.get_output_port().Eval(register.GetMyContextFromRoot(context))
            np.testing.assert_array_equal(y[:6], newest)
            # Mid-period the newest was computed at the last update; at an
            # update instant, before the updates, at the one before.
            t0 = y[-1]
            assert t0 == pytest.approx((k - 1) * PERIOD, abs=1e-12)
            seen.setdefault(round(t0 / PERIOD), newest.copy())
            for i in range(1, 5):
                j = round(t0 / PERIOD) - i
                if j in seen:
                    np.testing.assert_array_equal(y[6 * i : 6 * i + 6], seen[j])
    moved = np.linalg.norm(seen[14][:3] - seen[0][:3])
    assert moved > 1e-5  # the set-point did move


def _inertia_from_plant(station, context, geometry):
    """Mass, barycenter (in P) and I_C (in P) of everything welded to the platform, from the station's plant."""
    plant = station_plant(station)
    plant_context = plant.GetMyContextFromRoot(context)
    platform = plant.GetBodyByName("platform")
    bodies = [b.index() for b in plant.GetBodiesWeldedTo(platform)]
    M = plant.CalcSpatialInertia(plant_context, platform.body_frame(), bodies)
    com = M.get_com()
    return M.get_mass(), com, M.Shift(com).CalcRotationalInertia().CopyToFullMatrix3()


def test_scripted_motion_on_the_station(geometry):
    scenario = load_alignment_scenario()
    # The demo's motion law and rates (diagrams/alignment.yaml), pinned: the figures below depend on them.
    scenario.controller.period, scenario.controller.command_period = PERIOD, 0.001
    law = scenario.controller.admittance
    law.max_speed, law.max_angular_speed = 0.02, 0.0349
    law.max_acceleration, law.max_angular_acceleration = 0.05, 0.0873
    station_config = scenario.station
    station_config.sensors.load_cell_noise_std = 0.0
    station_config.sensors.load_cell_common_noise_std = 0.0
    geometry = nominal_geometry(station_config)
    nominal = resolve_run(scenario).nominal_gravity_model
    exact_static = GravityModel(
        weight=nominal.weight,
        barycenter=nominal.barycenter,
        model="extended",
        leg_parameters=true_leg_parameters(geometry),
        load_cell_offsets=np.zeros(6),
        geometry=geometry,
    )

    builder = DiagramBuilder()
    station = builder.AddSystem(MakeStewartStation(station_config))
    fk = builder.AddSystem(ForwardKinematicsSystem(geometry, scenario.estimator.forward_kinematics))
    wrench = builder.AddSystem(WrenchEstimationSystem(geometry))
    gravity = builder.AddSystem(GravityCompensationSystem(exact_static, geometry=geometry))
    controller = builder.AddSystem(AlignmentController(geometry, scenario.controller))
    ramp = builder.AddSystem(
        command_ramp(
            controller.GetOutputPort("limb_length_command").Eval(controller.CreateDefaultContext()),
            scenario.controller.command_period,
        )
    )
    builder.Connect(controller.GetOutputPort("limb_length_step"), ramp.get_input_port())
    builder.Connect(ramp.get_output_port(), station.GetInputPort("limb_length_command"))
    builder.Connect(station.GetOutputPort("limb_lengths_measured"), fk.GetInputPort("limb_lengths_measured"))
    builder.Connect(fk.GetOutputPort("X_BP"), wrench.GetInputPort("X_BP"))
    builder.Connect(station.GetOutputPort("limb_forces_measured"), wrench.GetInputPort("limb_forces_measured"))
    builder.Connect(wrench.GetOutputPort("raw_wrench"), gravity.GetInputPort("raw_wrench"))
    builder.Connect(fk.GetOutputPort("X_BP"), gravity.GetInputPort("X_BP"))
    builder.Connect(fk.GetOutputPort("fk_status"), controller.GetInputPort("fk_status"))
    builder.ExportInput(controller.GetInputPort("intention"), "intention")

    # The CAD estimate is exact here: the plant's own composite inertia.
    probe = station.CreateDefaultContext()
    mass, barycenter, inertia = _inertia_from_plant(station, probe, geometry)
    np.testing.assert_allclose([mass * geometry.gravity, *barycenter], [nominal.weight, *nominal.barycenter])
    config = DynamicCompensationConfig(rotational_inertia=inertia.ravel().tolist(), leg_own_inertia=0.3408)
    compensated = add_dynamic_compensation(builder, gravity, controller, fk, geometry, config)
    dynamic = builder.GetSubsystemByName("dynamic_compensation")
    # The same, rigid system only, from the same register.
    rigid_only = builder.AddSystem(
        DynamicCompensationSystem(
            geometry, dataclasses.replace(config, legs=False), PERIOD, history_length(config, PERIOD)
        )
    )
    rigid_only.set_name("rigid_only")
    for name in ("external_wrench", "gravity_model"):
        builder.Connect(gravity.GetOutputPort(name), rigid_only.GetInputPort(name))
    builder.Connect(fk.GetOutputPort("X_BP"), rigid_only.GetInputPort("X_BP"))
    builder.Connect(
        builder.GetSubsystemByName("setpoint_history").get_output_port(), rigid_only.GetInputPort("setpoint_history")
    )
    # At the intention's samples, which is where the estimate is used.
    logs = {
        "truth": LogVectorOutput(station.GetOutputPort("external_wrench_true"), builder, PERIOD),
        "gravity_only": LogVectorOutput(gravity.GetOutputPort("external_wrench"), builder, PERIOD),
        "dynamic": LogVectorOutput(compensated, builder, PERIOD),
        "rigid_only": LogVectorOutput(rigid_only.GetOutputPort("external_wrench"), builder, PERIOD),
        "status": LogVectorOutput(dynamic.GetOutputPort("dynamic_compensation_status"), builder, PERIOD),
    }
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    intention = diagram.GetInputPort("intention")
    translate = np.array([1, 0.6, -0.8, 0.0, 200.0, 140.0])  # beyond the speed limit: accelerates at the limit
    rotate = np.array([2, 0.3, 0.5, 0.8, 100.0, 75.0])
    rotate[1:4] /= np.linalg.norm(rotate[1:4])
    idle = np.zeros(INTENTION_SIZE)
    intention.FixValue(context, idle)
    simulator.Initialize()
    t = 0.0
    for duration, value in ((0.1, idle), (0.6, translate), (0.5, idle), (0.5, rotate), (0.55, idle)):
        intention.FixValue(context, value)
        t += duration
        simulator.AdvanceTo(t)

    data = {name: log.FindLog(context).data().T for name, log in logs.items()}
    times = logs["truth"].FindLog(context).sample_times()
    keep = times >= 0.05
    truth = data["truth"][keep]
    np.testing.assert_array_equal(truth, 0.0)  # no load: all of the estimate is error

    def error(name):
        e = data[name][keep] - truth
        return np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)

    f_static, m_static = error("gravity_only")
    f_dynamic, m_dynamic = error("dynamic")
    f_rigid, _ = error("rigid_only")

    def rms(x):
        return float(np.sqrt(np.mean(x**2)))

    assert np.all(data["status"][keep][:, DYNAMIC_STATUS_ACTIVE] == 1.0)
    # The effect is there: ~m a = 10 N at the acceleration limit, more with the legs and the servo's overshoot.
    assert f_static.max() > 9.0, f_static.max()
    # Measured (12 ms delay): force rms 7.1 -> 0.57 N, peak 14.5 -> 3.6 N; torque rms 2.4 -> 0.22 N·m.
    assert rms(f_dynamic) < 0.2 * rms(f_static), (rms(f_dynamic), rms(f_static))
    assert f_dynamic.max() < 0.4 * f_static.max() and f_dynamic.max() < 5.0, (f_dynamic.max(), f_static.max())
    assert rms(m_dynamic) < 0.25 * rms(m_static), (rms(m_dynamic), rms(m_static))
    # The legs' term is worth having: without it 1.06 N rms is left.
    assert rms(f_dynamic) < 0.8 * rms(f_rigid), (rms(f_dynamic), rms(f_rigid))


def test_disabled_adds_nothing(geometry):
    scenario = load_alignment_scenario()
    builder = DiagramBuilder()
    gravity = builder.AddSystem(GravityCompensationSystem(resolve_run(scenario).nominal_gravity_model))
    controller = builder.AddSystem(AlignmentController(geometry, scenario.controller))
    fk = builder.AddSystem(ForwardKinematicsSystem(geometry))
    before = len(builder.GetSystems())
    port = add_dynamic_compensation(builder, gravity, controller, fk, geometry, _config(enabled=False))
    assert port is gravity.GetOutputPort("external_wrench")
    assert len(builder.GetSystems()) == before
    port = add_dynamic_compensation(builder, gravity, controller, fk, geometry, _config())
    assert port.get_system().get_name() == "dynamic_compensation"
    assert port.size() == 6 and GRAVITY_MODEL_SIZE >= 4
