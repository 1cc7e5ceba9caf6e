"""The pure intention logic (core.intention.recognise_intention): thresholds, hysteresis, switching."""

import math

import numpy as np
import pytest

from spft_drake.core.intention import IntentionThresholds, Motion, recognise_intention

THRESHOLDS = IntentionThresholds()  # 60 N, 25 N·m, release at 0.8


def _w(force=(0.0, 0.0, 0.0), torque=(0.0, 0.0, 0.0)):
    return np.concatenate([np.asarray(force, dtype=float), np.asarray(torque, dtype=float)])


def _along(v, magnitude):
    v = np.asarray(v, dtype=float)
    return magnitude * v / np.linalg.norm(v)


def test_paper_defaults():
    assert (THRESHOLDS.force, THRESHOLDS.torque, THRESHOLDS.release_fraction) == (60.0, 25.0, 0.8)


@pytest.mark.parametrize("previous", [Motion.IDLE, Motion.TRANSLATE, Motion.ROTATE])
def test_below_thresholds_is_idle(previous):
    r = recognise_intention(_w(_along([1, 2, -1], 40.0), _along([0, 1, 1], 15.0)), previous)
    assert r.motion is Motion.IDLE
    np.testing.assert_array_equal(r.direction, np.zeros(3))
    assert r.magnitude == 0.0 and r.excess == 0.0


def test_translate_above_force_threshold():
    F = _along([3.0, -4.0, 12.0], 72.5)
    r = recognise_intention(_w(F, [1.0, 0.0, 0.0]))
    assert r.motion is Motion.TRANSLATE
    np.testing.assert_allclose(r.direction, F / 72.5, atol=1e-15)
    assert r.magnitude == pytest.approx(72.5, abs=1e-12)
    assert r.excess == pytest.approx(12.5, abs=1e-12)


def test_rotate_above_torque_threshold():
    M = _along([0.0, -1.0, 1.0], 31.0)
    r = recognise_intention(_w([5.0, 0.0, 0.0], M))
    assert r.motion is Motion.ROTATE
    np.testing.assert_allclose(r.direction, M / 31.0, atol=1e-15)
    assert r.magnitude == pytest.approx(31.0, abs=1e-12)
    assert r.excess == pytest.approx(6.0, abs=1e-12)


def test_start_threshold_is_strict():
    assert recognise_intention(_w([60.0, 0, 0])).motion is Motion.IDLE
    assert recognise_intention(_w([60.001, 0, 0])).motion is Motion.TRANSLATE
    assert recognise_intention(_w(torque=[0, 0, 25.0])).motion is Motion.IDLE
    assert recognise_intention(_w(torque=[0, 0, 25.001])).motion is Motion.ROTATE


def test_hysteresis_band():
    F_band = _w([0, 50.0, 0])  # between release (48 N) and start (60 N)
    assert recognise_intention(F_band, Motion.IDLE).motion is Motion.IDLE
    held = recognise_intention(F_band, Motion.TRANSLATE)
    assert held.motion is Motion.TRANSLATE
    assert held.magnitude == 50.0 and held.excess == 0.0  # a fading push slows to a stop
    np.testing.assert_array_equal(held.direction, [0, 1.0, 0])
    # The release boundary itself still holds; just below it releases.
    assert recognise_intention(_w([0, 48.0, 0]), Motion.TRANSLATE).motion is Motion.TRANSLATE
    assert recognise_intention(_w([0, 47.9, 0]), Motion.TRANSLATE).motion is Motion.IDLE
    M_band = _w(torque=[21.0, 0, 0])  # release at 20 N·m
    assert recognise_intention(M_band, Motion.IDLE).motion is Motion.IDLE
    assert recognise_intention(M_band, Motion.ROTATE).motion is Motion.ROTATE
    assert recognise_intention(_w(torque=[19.9, 0, 0]), Motion.ROTATE).motion is Motion.IDLE


def test_both_above_the_larger_relative_excess_wins():
    assert recognise_intention(_w([90.0, 0, 0], [0, 30.0, 0])).motion is Motion.TRANSLATE  # 1.5 vs 1.2
    assert recognise_intention(_w([66.0, 0, 0], [0, 40.0, 0])).motion is Motion.ROTATE  # 1.1 vs 1.6
    assert recognise_intention(_w([72.0, 0, 0], [0, 30.0, 0])).motion is Motion.TRANSLATE  # tie: translate


def test_switching_needs_the_hysteresis_margin():
    # Translating at 70 N (1.167): rotation takes over only above 1.167 / 0.8 = 1.458, i.e. 36.46 N·m.
    F = [70.0, 0, 0]
    assert recognise_intention(_w(F, [0, 0, 36.0]), Motion.TRANSLATE).motion is Motion.TRANSLATE
    assert recognise_intention(_w(F, [0, 0, 37.0]), Motion.TRANSLATE).motion is Motion.ROTATE
    # From idle the same wrench rotates: no margin to start.
    assert recognise_intention(_w(F, [0, 0, 36.0]), Motion.IDLE).motion is Motion.ROTATE
    # Rotating at 30 N·m (1.2): translation takes over only above 1.2 / 0.8 = 1.5, i.e. 90 N.
    M = [0, 30.0, 0]
    assert recognise_intention(_w([89.0, 0, 0], M), Motion.ROTATE).motion is Motion.ROTATE
    assert recognise_intention(_w([91.0, 0, 0], M), Motion.ROTATE).motion is Motion.TRANSLATE
    # A released force hands over to a torque above its own threshold.
    assert recognise_intention(_w([40.0, 0, 0], M), Motion.TRANSLATE).motion is Motion.ROTATE


def test_custom_thresholds_and_int_previous():
    t = IntentionThresholds(force=10.0, torque=2.0, release_fraction=1.0)
    r = recognise_intention(_w([0, 0, -12.0]), 0, t)
    assert r.motion is Motion.TRANSLATE and r.excess == pytest.approx(2.0)
    np.testing.assert_array_equal(r.direction, [0, 0, -1.0])
    # release_fraction 1: no band.
    assert recognise_intention(_w([0, 0, -9.99]), int(Motion.TRANSLATE), t).motion is Motion.IDLE


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("index", [0, 5])
@pytest.mark.parametrize("previous", [Motion.IDLE, Motion.TRANSLATE, Motion.ROTATE])
def test_non_finite_wrench_is_idle(bad, index, previous):
    w = _w([100.0, 0, 0], [0, 0, 50.0])
    w[index] = bad
    r = recognise_intention(w, previous)
    assert r.motion is Motion.IDLE
    np.testing.assert_array_equal(r.direction, np.zeros(3))
    assert r.magnitude == 0.0 and r.excess == 0.0


def test_bad_wrench_shape_raises():
    with pytest.raises(ValueError, match="shape"):
        recognise_intention(np.zeros(5))
    with pytest.raises(ValueError, match="shape"):
        recognise_intention(np.zeros((2, 6)))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"force": 0.0},
        {"force": -60.0},
        {"force": math.nan},
        {"force": math.inf},
        {"torque": 0.0},
        {"torque": math.nan},
        {"release_fraction": 0.0},
        {"release_fraction": 1.2},
        {"release_fraction": math.nan},
    ],
)
def test_bad_thresholds_raise(kwargs):
    with pytest.raises(ValueError, match="IntentionThresholds"):
        IntentionThresholds(**kwargs)


def test_the_idle_direction_is_three_zeros_nobody_can_write_into():
    # Every idle result shares one array: it must be the zero direction and refuse writes.
    from spft_drake.core.intention import IDLE, _frozen_zeros

    for z in (IDLE.direction, _frozen_zeros()):
        assert z.shape == (3,) and z.dtype == float and not z.any()
        with pytest.raises(ValueError):
            z[0] = 1.0
    idle = recognise_intention([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert idle.direction is IDLE.direction


def test_the_boundaries_fall_where_the_docstring_puts_them():
    th = IntentionThresholds()  # 60 N, 25 N·m, release at 0.8
    # A motion starts strictly above its threshold, and a held one lasts down to the release level itself.
    assert recognise_intention([60.0, 0, 0, 0, 0, 0]).motion is Motion.IDLE
    assert recognise_intention([0, 0, 0, 25.0, 0, 0]).motion is Motion.IDLE
    assert recognise_intention([0, 0, 0, 0, 0, 20.0], Motion.ROTATE, th).motion is Motion.ROTATE
    assert recognise_intention([48.0, 0, 0, 0, 0, 0], Motion.TRANSLATE, th).motion is Motion.TRANSLATE
    # Switching needs the other to lead by the hysteresis factor strictly: a tie keeps the motion held.
    assert 96.0 / 60.0 == 0.8 * (50.0 / 25.0) and 0.8 * (150.0 / 60.0) == 50.0 / 25.0  # exact ties in floats
    tie = [96.0, 0, 0, 0, 50.0, 0]  # |F| / 60 = 0.8 x |M| / 25
    assert recognise_intention(tie, Motion.TRANSLATE, th).motion is Motion.TRANSLATE
    tie = [0, 0, 150.0, 0, 0, 50.0]  # |M| / 25 = 0.8 x |F| / 60
    assert recognise_intention(tie, Motion.ROTATE, th).motion is Motion.ROTATE
    # In the hysteresis band the motion is held with no excess: the platform slows to a stop.
    band = recognise_intention([0, 0, 0, 0, 22.0, 0], Motion.ROTATE, th)
    assert band.motion is Motion.ROTATE and band.excess == 0.0 and band.magnitude == 22.0
    # Any positive threshold is a threshold, below one newton too.
    assert IntentionThresholds(force=0.5, torque=0.2).force == 0.5
