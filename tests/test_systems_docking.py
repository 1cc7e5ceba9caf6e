"""DockingSystem: the law sampled in a diagram, its request, its hold, and the window of samples."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from spft_drake.core.docking import DockingConfig, DockingGeometry, docking_step, initial_state
from spft_drake.core.fault_monitor import SAMPLE_SIZE
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.wrench import leg_wrench
from spft_drake.multibody.mating import load_mating_fixture
from spft_drake.stations.machine import load_scenario, resolve_machine
from spft_drake.systems.docking import (
    TWIST_REQUEST_ACTIVE,
    TWIST_REQUEST_CENTRE,
    TWIST_REQUEST_TWIST,
    DockingSystem,
)
from spft_drake.systems.forward_kinematics import FK_STATUS_SIZE, FK_STATUS_VALID

PERIOD = 0.005


@pytest.fixture(scope="module")
def platform():
    return resolve_machine(load_scenario()).nominal


@pytest.fixture(scope="module")
def geometry():
    return DockingGeometry.of(load_mating_fixture(), [0.4, 0.0, 0.35])


def wrench_of(push, g, contact=(0.0, 25.0, 0.0)):
    F = push * g.axis
    c = np.asarray(contact, dtype=float)
    return np.concatenate([F + c, np.cross(g.handle, F) + np.cross(g.centre, c)])


def build(platform, geometry, wrench, pose, *, hold=None, valid=True, samples=None, sampled=None):
    builder = DiagramBuilder()
    window = 5 if samples is not None else 0
    system = builder.AddSystem(DockingSystem(DockingConfig(), geometry, PERIOD, platform=platform, window=window))

    def feed(name, value):
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(source.get_output_port(), system.GetInputPort(name))

    feed("external_wrench", wrench)
    feed("X_BP", pose)
    status = np.zeros(FK_STATUS_SIZE)
    status[FK_STATUS_VALID] = float(valid)
    feed("fk_status", status)
    if hold is not None:
        feed("hold", [hold])
    if samples is not None:
        feed("limb_samples", samples)
        feed("limb_forces_sampled", sampled)
    diagram = builder.Build()
    return diagram, system


def run(diagram, system, t):
    simulator = Simulator(diagram)
    simulator.AdvanceTo(t)
    context = system.GetMyContextFromRoot(simulator.get_context())
    return system.GetOutputPort("twist_request").Eval(context), system.GetOutputPort("docking_status").Eval(context)


def test_the_request_is_the_law_stepped_each_period(platform, geometry):
    pose = platform.home_pose + np.array([0.0, 0.0, 0.0, 0.01, 0.0, -0.02])
    wrench = wrench_of(80.0, geometry)
    diagram, system = build(platform, geometry, wrench, pose)
    request, status = run(diagram, system, 1.0)
    s = initial_state()
    steps = round(1.0 / PERIOD) + 1  # t = 0, 0.005, ..., 1.0
    for _ in range(steps - 1):
        s, _, expected_status = docking_step(s, wrench, pose, geometry, DockingConfig(), PERIOD)
    _, twist, _ = docking_step(s, wrench, pose, geometry, DockingConfig(), PERIOD)
    assert request[TWIST_REQUEST_ACTIVE] == 1.0
    np.testing.assert_allclose(request[TWIST_REQUEST_TWIST], twist, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(request[TWIST_REQUEST_CENTRE], geometry.centre)
    np.testing.assert_allclose(status, expected_status, rtol=1e-9, atol=1e-12)
    # The pose gives the frame: the centre's velocity is R times the law's in P.
    assert np.linalg.norm(request[TWIST_REQUEST_TWIST][:3]) > 0
    R = rotation_matrix(pose[3:])
    assert R.T @ request[TWIST_REQUEST_TWIST][:3] @ geometry.axis > 0


def test_held_it_asks_nothing_and_with_fk_invalid_it_asks_for_rest(platform, geometry):
    wrench = wrench_of(80.0, geometry)
    diagram, system = build(platform, geometry, wrench, platform.home_pose, hold=1.0)
    request, status = run(diagram, system, 0.5)
    np.testing.assert_array_equal(request, np.zeros(10))
    np.testing.assert_array_equal(status, np.zeros_like(status))
    diagram, system = build(platform, geometry, wrench, platform.home_pose, valid=False)
    request, _ = run(diagram, system, 0.5)
    assert request[TWIST_REQUEST_ACTIVE] == 1.0
    np.testing.assert_array_equal(request[TWIST_REQUEST_TWIST], np.zeros(6))


def test_with_the_window_it_reads_the_wrench_of_the_mean_forces(platform, geometry):
    pose = platform.home_pose
    wrench = wrench_of(80.0, geometry)
    rng = np.random.default_rng(3)
    samples = np.zeros((5, SAMPLE_SIZE))
    samples[:, 6:12] = -400.0 + 20.0 * rng.standard_normal((5, 6))
    sampled = samples[1, 6:12]
    diagram, system = build(platform, geometry, wrench, pose, samples=samples.ravel(), sampled=sampled)
    request, status = run(diagram, system, 0.2)
    shifted = wrench + leg_wrench(platform, pose, samples[:, 6:12].mean(axis=0) - sampled)
    plain, _ = build(platform, geometry, shifted, pose)
    expected, expected_status = run(plain, _, 0.2)
    np.testing.assert_allclose(request, expected, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(status, expected_status, rtol=1e-9, atol=1e-12)
