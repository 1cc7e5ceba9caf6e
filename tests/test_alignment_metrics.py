"""The alignment summary's wrench-error figures: the low-pass against its closed form, noise against bias."""

import math

import numpy as np

from spft_drake.alignment.metrics import low_pass, wrench_error_figures


def test_low_pass_of_a_step_is_the_first_order_response():
    t = np.arange(0.0, 1.0, 0.005)
    x = np.ones((t.size, 6))
    x[0] = 0.0
    y = low_pass(t, x, 0.1)
    # Exact discretisation: after the first sample, y = 1 - exp(-(t - t_0) / tau) at every sample.
    np.testing.assert_allclose(y[1:, 0], 1.0 - np.exp(-t[1:] / 0.1), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(low_pass(t, x, 0.0), x)


def test_low_passed_error_keeps_the_bias_and_averages_the_noise_down(rng):
    t = np.arange(0.0, 20.0, 0.005)
    truth = np.zeros((t.size, 6))
    truth[:, 0] = 50.0 * np.sin(t)
    bias = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    noise = rng.normal(0.0, 10.0, truth.shape)
    figures = wrench_error_figures(t, truth + bias + noise, truth, 0.1)
    # Per sample: noise-dominated (|F| of three 10 N components, rms ~ sqrt(3) 10).
    assert 15.0 < figures["force_rms_N"] < 20.0 and figures["force_peak_N"] > 35.0
    # Low-passed at 0.1 s over 5 ms samples: noise down by sqrt(dt / (2 tau)) ~ 0.16, the bias stays.
    low = figures["low_passed"]
    expected_rms = math.sqrt(3.0**2 + 3 * (10.0 * math.sqrt(0.005 / 0.2)) ** 2)
    assert abs(low["force_rms_N"] - expected_rms) < 0.15 * expected_rms
    assert low["force_peak_N"] < 15.0 < figures["force_peak_N"] / 2
    assert figures["low_pass_time_constant_s"] == 0.1
