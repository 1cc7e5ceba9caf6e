"""The alignment controller's admittance law (core, no Drake)."""

import dataclasses

import numpy as np
import pytest

from spft_drake.core.admittance import AdmittanceConfig, admittance_step
from spft_drake.core.geometry import StrokeLimits
from spft_drake.core.intention import IDLE, Intention, Motion
from spft_drake.core.kinematics import inverse_kinematics, rotation_matrix

DT = 1e-3
CONFIG = AdmittanceConfig()


def push_x(excess):
    return Intention(Motion.TRANSLATE, np.array([1.0, 0, 0]), 60.0 + excess, excess)


def run(geometry, q, intentions, config=CONFIG):
    v = np.zeros(6)
    poses, vels, flags = [], [], []
    for intention in intentions:
        q, v, f = admittance_step(geometry, q, v, intention, DT, config)
        poses.append(q)
        vels.append(v)
        flags.append(f)
    return np.array(poses), np.array(vels), flags


def test_idle_never_moves(geometry):
    poses, vels, _ = run(geometry, geometry.home_pose, [IDLE] * 200)
    assert np.all(poses == geometry.home_pose) and np.all(vels == 0)


def test_speed_follows_the_excess_within_the_acceleration_limit(geometry):
    excess = 20.0  # N beyond the threshold
    poses, vels, _ = run(geometry, geometry.home_pose, [push_x(excess)] * 1000)
    speed = vels[:, 0]
    assert speed[-1] == pytest.approx(CONFIG.translation_gain * excess)
    accel = np.diff(np.r_[0.0, speed]) / DT
    assert accel.max() <= CONFIG.max_acceleration * (1 + 1e-9)
    # Only x moves, and the pose integrates the velocity.
    assert np.all(poses[:, 1:] == geometry.home_pose[1:])
    assert poses[-1, 0] - geometry.home_pose[0] == pytest.approx(np.sum(speed) * DT)


def test_speed_is_bounded(geometry):
    _, vels, flags = run(geometry, geometry.home_pose, [push_x(1e4)] * 2000)
    assert np.linalg.norm(vels[:, :3], axis=1).max() <= CONFIG.max_speed * (1 + 1e-12)
    assert flags[-1].speed


def test_letting_go_stops_smoothly_and_holds(geometry):
    intentions = [push_x(40.0)] * 500 + [IDLE] * 1000
    poses, vels, _ = run(geometry, geometry.home_pose, intentions)
    v_release = vels[499, 0]
    decel = -np.diff(vels[499:, 0]) / DT
    assert decel.max() <= CONFIG.max_acceleration * (1 + 1e-9)
    stop = 499 + int(np.argmax(vels[499:, 0] == 0))
    assert vels[stop, 0] == 0 and stop - 499 <= np.ceil(v_release / (CONFIG.max_acceleration * DT)) + 1
    assert np.all(poses[stop:] == poses[stop])


def test_direction_is_taken_in_the_platform_frame(geometry):
    q = geometry.home_pose.copy()
    q[3] = np.radians(4.0)  # yawed: P's x axis is rotated in B
    poses, vels, _ = run(geometry, q, [push_x(40.0)] * 300)
    expected_dir = rotation_matrix(q[3:]) @ [1.0, 0, 0]
    np.testing.assert_allclose(vels[-1, :3] / np.linalg.norm(vels[-1, :3]), expected_dir, atol=1e-12)


def test_rotation_about_the_torque(geometry):
    intention = Intention(Motion.ROTATE, np.array([0, 0, 1.0]), 35.0, 10.0)
    poses, vels, _ = run(geometry, geometry.home_pose, [intention] * 1000)
    assert vels[-1, 5] == pytest.approx(CONFIG.rotation_gain * 10.0)
    assert poses[-1, 3] > 0 and np.all(poses[:, :3] == geometry.home_pose[:3])


def test_workspace_is_never_left(geometry):
    poses, _, flags = run(geometry, geometry.home_pose, [push_x(1e4)] * 6000)
    lo, hi = geometry.pose_bounds()
    assert np.all(poses >= lo) and np.all(poses <= hi)
    assert poses[-1, 0] == hi[0] and flags[-1].workspace


def test_strokes_are_never_left(geometry):
    # A stroke tighter than the workspace needs: the stroke must stop the push.
    home_lengths = inverse_kinematics(geometry, geometry.home_pose)
    tight = dataclasses.replace(geometry, stroke=StrokeLimits(home_lengths.min() - 0.02, home_lengths.max() + 0.02))
    poses, _, flags = run(tight, tight.home_pose, [push_x(1e4)] * 6000)
    lengths = inverse_kinematics(tight, poses)
    assert lengths.max() <= tight.stroke.max_length - CONFIG.stroke_margin
    assert lengths.min() >= tight.stroke.min_length + CONFIG.stroke_margin
    assert flags[-1].stroke
    # Pushing back the other way moves it again.
    back = Intention(Motion.TRANSLATE, np.array([-1.0, 0, 0]), 100.0, 40.0)
    poses2, _, _ = run(tight, poses[-1], [back] * 200)
    assert poses2[-1, 0] < poses[-1, 0]


def test_bad_config_rejected():
    with pytest.raises(ValueError, match="max_speed"):
        AdmittanceConfig(max_speed=-1.0)
