"""GravityCompensationSystem alone: eq. 13 against the core; the model held in the Context."""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

import spft_drake.systems.gravity_compensation as gravity_compensation
from spft_drake.core.gravity import GravityModel, save_calibration
from spft_drake.errors import SpftInputError
from spft_drake.systems.gravity_compensation import (
    GRAVITY_MODEL_UPDATE_SIZE,
    GravityCompensationConfig,
    GravityCompensationSystem,
    gravity_model_to_vector,
    gravity_model_update_vector,
)

MODEL = GravityModel(weight=1912.09, barycenter=np.array([0.012, -0.021, 0.153]))


def _fix(system, context, raw, q):
    system.GetInputPort("raw_wrench").FixValue(context, raw)
    system.GetInputPort("X_BP").FixValue(context, q)


def _external(system, context):
    return system.GetOutputPort("external_wrench").Eval(context)


def _sample(system, context):
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def test_ports_and_default_model():
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    assert system.get_name() == "gravity_compensation"
    assert [system.get_input_port(i).get_name() for i in range(3)] == ["raw_wrench", "X_BP", "gravity_model_update"]
    assert system.GetInputPort("gravity_model_update").size() == GRAVITY_MODEL_UPDATE_SIZE == 13
    np.testing.assert_array_equal(system.GetOutputPort("gravity_model").Eval(context), gravity_model_to_vector(MODEL))
    model = system.get_gravity_model(context)
    assert model.weight == MODEL.weight
    np.testing.assert_array_equal(model.barycenter, MODEL.barycenter)
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.1


def test_matches_core(geometry, rng):
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    for q in geometry.sample_workspace(20, rng):
        raw = rng.normal(0.0, 500.0, 6)
        _fix(system, context, raw, q)
        np.testing.assert_allclose(_external(system, context), MODEL.compensate(q, raw), rtol=0, atol=1e-12)


def test_unloaded_level_platform_reads_zero(geometry):
    """Level platform: S_G = -z, so gravity is w [0, 0, -1, -C_y, C_x, 0] (closed form)."""
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    w, (cx, cy, _) = MODEL.weight, MODEL.barycenter
    q = geometry.home_pose + np.array([0.02, -0.03, 0.01, 0.04, 0.0, 0.0])  # yaw and translation keep it level
    _fix(system, context, w * np.array([0, 0, -1.0, -cy, cx, 0]), q)
    np.testing.assert_allclose(_external(system, context), np.zeros(6), atol=1e-12)
    load = np.array([10.0, -5.0, 30.0, 1.0, 2.0, -3.0])
    _fix(system, context, w * np.array([0, 0, -1.0, -cy, cx, 0]) + load, q)
    np.testing.assert_allclose(_external(system, context), load, atol=1e-12)


def test_from_calibration_file(tmp_path):
    path = tmp_path / "calibration.yaml"
    save_calibration(path, MODEL)
    system = GravityCompensationSystem(path)
    context = system.CreateDefaultContext()
    np.testing.assert_array_equal(system.GetOutputPort("gravity_model").Eval(context), gravity_model_to_vector(MODEL))
    system = GravityCompensationSystem(str(path))
    assert system.get_gravity_model(system.CreateDefaultContext()).weight == MODEL.weight
    (tmp_path / "bad.yaml").write_text("weight: -3\nbarycenter: [0, 0, 0]\n")
    with pytest.raises(SpftInputError, match="weight"):
        GravityCompensationSystem(tmp_path / "bad.yaml")


def test_context_holds_its_own_calibration(geometry):
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    q = geometry.home_pose + np.array([0, 0, 0, 0.02, 0.05, -0.04])
    raw = np.array([1.0, 2.0, -1900.0, 30.0, 20.0, 1.0])
    _fix(system, context, raw, q)
    before = _external(system, context).copy()
    other = GravityModel(weight=800.0, barycenter=np.array([0.0, 0.01, 0.1]))
    system.set_gravity_model(context, other)
    np.testing.assert_allclose(_external(system, context), other.compensate(q, raw), atol=1e-12)
    assert system.get_gravity_model(context).weight == 800.0
    # Another context keeps the constructor's model.
    fresh = system.CreateDefaultContext()
    _fix(system, fresh, raw, q)
    np.testing.assert_array_equal(_external(system, fresh), before)
    with pytest.raises(ValueError):
        system.set_gravity_model(context, GravityModel(weight=0.0, barycenter=np.zeros(3)))


def test_model_update_input_is_latched_only_when_valid(geometry):
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    model_port = system.GetOutputPort("gravity_model")
    default = gravity_model_to_vector(MODEL)
    _sample(system, context)  # unconnected: no change
    np.testing.assert_array_equal(model_port.Eval(context), default)
    update = system.GetInputPort("gravity_model_update")
    update.FixValue(context, gravity_model_update_vector(None))
    _sample(system, context)
    np.testing.assert_array_equal(model_port.Eval(context), default)
    extended_terms = [14.0, 39.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # p_c, p_r, offsets
    bad_updates = (
        [1.0, -5.0, 0, 0, 0] + [0.0] * 8,  # w <= 0
        [1.0, 900.0, math.nan, 0, 0] + [0.0] * 8,  # not finite
        [0.4, 900.0, 0, 0, 0] + [0.0] * 8,  # not valid
        [1.0, 900.0, 0, 0, 0] + extended_terms,  # extended, but this system has no geometry
    )
    for bad in bad_updates:
        update.FixValue(context, bad)
        _sample(system, context)
        np.testing.assert_array_equal(model_port.Eval(context), default)
    new = GravityModel(weight=773.16, barycenter=np.array([0.001, 0.002, 0.05]))
    update.FixValue(context, gravity_model_update_vector(new))
    # Not before the periodic update ...
    np.testing.assert_array_equal(model_port.Eval(context), default)
    _sample(system, context)
    np.testing.assert_array_equal(model_port.Eval(context), gravity_model_to_vector(new))
    q = geometry.home_pose + np.array([0, 0, 0, 0.01, -0.03, 0.02])
    raw = np.array([5.0, 0.0, -780.0, -2.0, 1.0, 0.5])
    _fix(system, context, raw, q)
    np.testing.assert_allclose(_external(system, context), new.compensate(q, raw), atol=1e-12)
    # ... and kept once the input goes invalid again.
    update.FixValue(context, gravity_model_update_vector(None))
    _sample(system, context)
    np.testing.assert_array_equal(model_port.Eval(context), gravity_model_to_vector(new))


def test_recomputes_only_when_inputs_or_model_change(geometry, monkeypatch):
    calls = []
    real = gravity_compensation.model_wrench

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(gravity_compensation, "model_wrench", counting)
    system = GravityCompensationSystem(MODEL)
    context = system.CreateDefaultContext()
    _fix(system, context, np.ones(6), geometry.home_pose)
    _external(system, context)
    context.SetTime(3.0)
    _external(system, context)
    assert len(calls) == 1
    system.set_gravity_model(context, GravityModel(weight=10.0, barycenter=np.zeros(3)))
    _external(system, context)
    assert len(calls) == 2


def test_bad_model_and_config():
    with pytest.raises(ValueError):
        GravityCompensationSystem(GravityModel(weight=-1.0, barycenter=np.zeros(3)))
    with pytest.raises(ValueError):
        GravityCompensationSystem(GravityModel(weight=1.0, barycenter=np.array([0.0, math.inf, 0.0])))
    with pytest.raises(ValueError):
        GravityCompensationSystem(GravityModel(weight=1.0, barycenter=np.zeros(3), model="other"))
    with pytest.raises(ValueError):
        GravityCompensationSystem(MODEL, GravityCompensationConfig(model_update_period=0.0))
    config = yaml_load_typed(schema=GravityCompensationConfig, data="model_update_period: 0.5\n")
    assert GravityCompensationSystem(MODEL, config).GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.5
