"""The measurement driver against closed-form statics, its timing and seeding, and the gravity override."""

import dataclasses
import math

import numpy as np
import pytest

from spft_drake.core.wrench import leg_wrench
from spft_drake.experiments.measure import estimate_samples, measure_poses, planned_time, pose_means
from spft_drake.experiments.scenario import MotionConfig
from spft_drake.experiments.statics import unloaded_reading
from spft_drake.stations import MakeStewartStation, load_scenario
from spft_drake.stations.stewart_station import nominal_geometry, station_plant

FAST = MotionConfig(max_speed=0.1, max_angular_speed=0.3, settle_time=0.1)
SAMPLES = 60


@pytest.fixture(scope="module")
def run():
    """Two poses on the default station at g = 10: home, and tilted and shifted."""
    scenario = load_scenario(overrides="gravity: 10.0")
    geometry = nominal_geometry(scenario)
    poses = np.array([geometry.home_pose, geometry.home_pose + [0.02, -0.01, 0.01, 0.03, -0.05, 0.04]])
    return scenario, geometry, poses, measure_poses(scenario, poses, SAMPLES, motion=FAST, noise_seed=7)


def test_samples_and_timing(run):
    scenario, _, poses, samples = run
    dt = 1.0 / scenario.sensors.sample_rate
    assert len(samples) == 2 and samples.noise_seed == 7
    for lengths, forces, t in zip(samples.lengths, samples.forces, samples.times, strict=True):
        assert lengths.shape == forces.shape == (SAMPLES, 6)
        # One reading per sample period, consecutive.
        np.testing.assert_allclose(np.diff(t), dt, rtol=0, atol=1e-9)
    # The window starts settle_time after the move ends, and the run ends with the last window.
    assert samples.times[1][0] - samples.times[0][-1] >= FAST.settle_time
    assert samples.simulated_time == pytest.approx(planned_time(scenario, poses, SAMPLES, FAST), abs=1e-9)


def test_reaches_the_poses(run):
    _, geometry, poses, samples = run
    means = pose_means(geometry, samples)
    # The PD sags by ~20 um under the load, the encoders quantise at 50 um.
    np.testing.assert_allclose(means.poses[:, :3], poses[:, :3], atol=1e-4)
    np.testing.assert_allclose(means.poses[:, 3:], poses[:, 3:], atol=3e-4)
    np.testing.assert_allclose(samples.true_poses[:, :3], poses[:, :3], atol=1e-4)


def test_raw_wrench_matches_statics(run):
    """Mean G f equals the closed-form statics (rigid weight + legs' lateral forces) at g = 10, within noise."""
    scenario, geometry, poses, samples = run
    expected = unloaded_reading(scenario, poses)
    for j in range(len(samples)):
        q, raw = estimate_samples(geometry, samples.lengths[j], samples.forces[j])
        se = raw.std(axis=0, ddof=1) / math.sqrt(raw.shape[0])
        np.testing.assert_array_less(np.abs(raw.mean(axis=0) - expected[j]), 5 * se + 0.05)
    # At g = 9.81 the weight would be 2 % less: far outside that noise.
    w_10 = -expected[0, 2]
    assert abs(w_10 * (1 - 9.81 / 10.0)) > 10 * samples.forces[0].std() / math.sqrt(SAMPLES)
    # G f of the mean forces is the same linear map.
    means = pose_means(geometry, samples)
    np.testing.assert_allclose(means.wrenches, leg_wrench(geometry, means.poses, means.forces), rtol=1e-12)


def test_seeded():
    scenario = load_scenario()
    geometry = nominal_geometry(scenario)
    q = geometry.home_pose[None, :]
    motion = MotionConfig(settle_time=0.01)
    a = measure_poses(scenario, q, 5, motion=motion, noise_seed=3)
    b = measure_poses(scenario, q, 5, motion=motion, noise_seed=3)
    c = measure_poses(scenario, q, 5, motion=motion, noise_seed=4)
    np.testing.assert_array_equal(a.forces[0], b.forces[0])
    assert not np.allclose(a.forces[0], c.forces[0])


def test_rejects_poses_outside_the_workspace():
    scenario = load_scenario()
    geometry = nominal_geometry(scenario)
    with pytest.raises(ValueError, match="outside the workspace"):
        measure_poses(scenario, geometry.home_pose + [0.2, 0, 0, 0, 0, 0], 5)
    with pytest.raises(ValueError, match="at least one sample"):
        measure_poses(scenario, geometry.home_pose, 0)


def test_gravity_override_reaches_plant_and_model():
    scenario = load_scenario()
    assert scenario.gravity is None and nominal_geometry(scenario).gravity == 9.81
    heavy = dataclasses.replace(scenario, gravity=12.0)
    assert nominal_geometry(heavy).gravity == 12.0
    plant = station_plant(MakeStewartStation(heavy))
    np.testing.assert_array_equal(plant.gravity_field().gravity_vector(), [0.0, 0.0, -12.0])
    # Refused when the scenario is loaded (spft_drake.schema), naming the field.
    with pytest.raises(ValueError, match="gravity"):
        load_scenario(overrides="gravity: -1.0")
