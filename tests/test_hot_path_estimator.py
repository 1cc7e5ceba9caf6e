"""The estimator's per-sample float paths give the same doubles as the array functions beside them."""

import dataclasses
import math

import numpy as np
import pytest

import spft_drake.core.wrench as wrench
from spft_drake.core.gravity import model_wrench, model_wrench_one, weight_wrench, weight_wrench_one
from spft_drake.core.gravity_extended import extended_wrench
from spft_drake.core.intention import IntentionThresholds, Motion, decide_one, recognise_intention


def _fresh_directions(geometry, q):
    wrench._LAST_DIRECTIONS.clear()
    return wrench.leg_directions_one(geometry, q)


def test_the_kept_leg_directions_are_those_of_a_fresh_computation(geometry, rng):
    other = dataclasses.replace(geometry, A=np.asarray(geometry.A) + 0.01)
    for q in geometry.sample_workspace(6, rng):
        fresh = _fresh_directions(geometry, q)
        assert wrench.leg_directions_one(geometry, q.tolist()) is fresh  # the same pose: kept
        assert wrench.leg_directions_one(other, q) == _fresh_directions(other, q) != fresh  # another geometry
    # A pose that differs only in the sign of a zero is another pose.
    q = np.array(geometry.home_pose, dtype=float)
    q[3:] = 0.0
    wrench.leg_directions_one(geometry, q)
    q[3:] = -0.0
    assert wrench.leg_directions_one(geometry, q) == _fresh_directions(geometry, q)


def test_each_geometry_keeps_its_own_last_directions_and_screw_matrix_one_is_screw_matrix(geometry, rng):
    # A cell's platforms ask in turn: each keeps its answer.
    other = dataclasses.replace(geometry, A=np.asarray(geometry.A) + 0.01)
    q, p = geometry.sample_workspace(2, rng)
    mine, theirs = wrench.leg_directions_one(geometry, q), wrench.leg_directions_one(other, p)
    assert wrench.leg_directions_one(geometry, q) is mine and wrench.leg_directions_one(other, p) is theirs
    for pose in geometry.sample_workspace(6, rng):
        np.testing.assert_allclose(
            wrench.screw_matrix_one(geometry, pose), wrench.screw_matrix(geometry, pose), rtol=0, atol=1e-12
        )


def test_leg_wrench_one_is_leg_wrench_of_one_sample(geometry, rng):
    for q in geometry.sample_workspace(8, rng):
        f = rng.uniform(-2000.0, 500.0, 6)
        one = wrench.leg_wrench_one(geometry, q, f.tolist())
        np.testing.assert_array_equal(one, wrench.leg_wrench(geometry, q, f))
        np.testing.assert_allclose(one, wrench.screw_matrix(geometry, q) @ f, rtol=0, atol=1e-9)


@pytest.mark.parametrize("extended", [False, True])
def test_model_wrench_one_is_model_wrench_of_one_pose(geometry, rng, extended):
    legs, offsets = (rng.normal(0, 5, 2).tolist(), rng.normal(0, 20, 6).tolist()) if extended else (None, None)
    barycenter = [0.01, -0.02, 0.15]
    poses = geometry.sample_workspace(8, rng)
    batch = model_wrench(900.0, barycenter, poses, geometry=geometry, leg_parameters=legs, offsets=offsets)
    for q, row in zip(poses, batch, strict=True):
        one = model_wrench_one(900.0, barycenter, q.tolist(), geometry, legs, offsets)
        np.testing.assert_array_equal(
            one, model_wrench(900.0, barycenter, q, geometry=geometry, leg_parameters=legs, offsets=offsets)
        )
        np.testing.assert_allclose(one, row, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(
            weight_wrench_one(900.0, barycenter, q.tolist()), weight_wrench(900.0, barycenter, q)
        )
        if extended:
            expected = weight_wrench(900.0, barycenter, q) + extended_wrench(geometry, q, legs, offsets)
            np.testing.assert_array_equal(one, expected)


def test_decide_one_is_recognise_intention(rng):
    thresholds = IntentionThresholds()
    for _ in range(400):
        w = np.concatenate([rng.normal(0, 50, 3), rng.normal(0, 20, 3)])
        for previous in Motion:
            expected = recognise_intention(w, previous, thresholds)
            got = decide_one(
                w.tolist(), int(previous), thresholds.force, thresholds.torque, thresholds.release_fraction
            )
            if expected.motion is Motion.IDLE:
                assert got is None
                continue
            part = w[:3] if expected.motion is Motion.TRANSLATE else w[3:]
            assert got == (int(expected.motion), *expected.direction.tolist(), expected.magnitude, expected.excess)
            assert got[4] == float(np.linalg.norm(part))  # the same doubles as numpy's norm
            np.testing.assert_array_equal(got[1:4], part / np.linalg.norm(part))


def test_recognise_intention_still_checks_its_arguments():
    with pytest.raises(ValueError):
        recognise_intention(np.zeros(5))
    assert recognise_intention([math.nan, 0, 0, 0, 0, 0], Motion.TRANSLATE).motion is Motion.IDLE
    with pytest.raises(ValueError):
        recognise_intention([100.0, 0, 0, 0, 0, 0], 7)


def test_the_kept_gravity_prediction_follows_pose_and_model_across_contexts(geometry, rng):
    from spft_drake.core.gravity import GravityModel
    from spft_drake.systems.gravity_compensation import GravityCompensationSystem

    model = GravityModel(weight=900.0, barycenter=np.array([0.01, -0.02, 0.15]))
    other = GravityModel(weight=850.0, barycenter=np.array([0.0, 0.01, 0.1]))
    system = GravityCompensationSystem(model)
    contexts = [system.CreateDefaultContext() for _ in range(2)]
    system.set_gravity_model(contexts[1], other)
    raw = rng.normal(0, 50, 6)
    poses = geometry.sample_workspace(3, rng)
    for q in [poses[0], poses[0], poses[1], poses[0], poses[2], poses[2]]:
        for context, used in zip(contexts, (model, other), strict=True):
            system.GetInputPort("raw_wrench").FixValue(context, raw)
            system.GetInputPort("X_BP").FixValue(context, q)
            expected = raw - model_wrench(used.weight, used.barycenter, q)
            np.testing.assert_array_equal(system.GetOutputPort("external_wrench").Eval(context), expected)
