"""``core.platform_modes`` and ``core.frequency_response``: each against something it does not compute from."""

import math

import numpy as np
import pytest

from spft_drake import MODELS_DIR
from spft_drake.core.frequency_response import (
    first_crossing,
    fitted_delay,
    log_peak,
    phasor_noise,
    sine_phasor,
    sweep_frequencies,
    window_periods,
)
from spft_drake.core.geometry import load_platform
from spft_drake.core.inertia import leg_inertial_wrench
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.core.platform_modes import leg_mass_matrices, leg_stiffness, platform_modes, skew, spatial_inertia


@pytest.fixture(scope="module")
def geometry():
    return load_platform(MODELS_DIR / "reference_platform.yaml")


def _pose(geometry):
    return geometry.home_pose + np.array([0.01, -0.02, 0.005, 0.03, -0.02, 0.01])


def test_the_stiffness_is_that_of_six_springs_on_the_legs_lengths(geometry):
    # Energy of the springs, 1/2 sum k dl^2, with dl from the joints moved rigidly (finite differences).
    q = _pose(geometry)
    k = np.array([1.0, 2.0, 3.0, 1.5, 2.5, 0.5]) * 1e7
    K, _ = leg_stiffness(geometry, q, k)
    R, p = rotation_matrix(q[3:]), q[:3]

    def lengths(x):
        A = geometry.A + x[:3] + np.cross(x[3:], geometry.A)
        return np.linalg.norm(p + A @ R.T - geometry.B, axis=1)

    h = 1e-6
    J = np.array([(lengths(h * e) - lengths(-h * e)) / (2 * h) for e in np.eye(6)]).T
    np.testing.assert_allclose(K, J.T @ np.diag(k) @ J, rtol=1e-6, atol=1e-3 * np.max(np.abs(K)) * 1e-6)


def test_the_spatial_inertia_gives_the_kinetic_energy_of_point_masses():
    rng = np.random.default_rng(0)
    m, r = rng.uniform(1, 5, 7), rng.normal(size=(7, 3))
    mass = m.sum()
    c = (m[:, None] * r).sum(axis=0) / mass
    d = r - c
    I_C = sum(mi * (di @ di * np.eye(3) - np.outer(di, di)) for mi, di in zip(m, d, strict=True))
    M = spatial_inertia(mass, c, I_C)
    for _ in range(5):
        v, w = rng.normal(size=3), rng.normal(size=3)
        energy = 0.5 * sum(mi * np.sum((v + np.cross(w, ri)) ** 2) for mi, ri in zip(m, r, strict=True))
        x = np.concatenate([v, w])
        assert 0.5 * x @ M @ x == pytest.approx(energy, rel=1e-12)


def test_the_legs_swing_mass_is_the_compensations_leg_wrench(geometry):
    # core.inertia's d'Alembert load of the legs for an acceleration from rest is -M_swing times it.
    q = _pose(geometry)
    _, swing = leg_mass_matrices(geometry, q, own_inertia=0.02)
    qdd = np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0])  # a translation: the twist rate is R^T qdd
    R = rotation_matrix(q[3:])
    twist_rate = np.concatenate([R.T @ qdd[:3], np.zeros(3)])
    expected = leg_inertial_wrench(geometry, q, np.zeros(6), qdd, own_inertia=0.02)
    np.testing.assert_allclose(-swing @ twist_rate, expected, rtol=1e-9, atol=1e-12)


def test_one_mass_on_vertical_springs_has_the_closed_form_frequency_and_response(geometry):
    # Legs' masses off, barycentre at o1: the vertical mode of a symmetric platform at home is
    # sqrt(sum k S_z^2 / m); well below it the estimate is the push, well above it nothing (no rod mass).
    q = geometry.home_pose
    mass, k = 200.0, 2e7
    model = platform_modes(geometry, q, mass, np.zeros(3), np.eye(3) * 5.0, k, legs=False)
    K, _ = leg_stiffness(geometry, q, k)
    f, phi = model.natural_frequencies()
    vertical = int(np.argmax(np.abs(phi[2])))
    assert abs(phi[2, vertical]) / np.linalg.norm(phi[:, vertical]) > 0.999
    assert f[vertical] == pytest.approx(math.sqrt(K[2, 2] / mass) / (2 * math.pi), rel=1e-9)
    np.testing.assert_allclose(model.response(0.01), np.eye(6), atol=1e-6)
    assert abs(model.response(50 * f[-1])[2, 2]) < 1e-3
    # Damping proportional to stiffness: zeta = w c / 2 k.
    damped = platform_modes(geometry, q, mass, np.zeros(3), np.eye(3) * 5.0, k, 4e4, legs=False)
    np.testing.assert_allclose(damped.damping_ratios(), 2 * math.pi * f * 4e4 / (2 * k), rtol=1e-9)


def test_the_response_at_a_point_is_the_wrench_moved_there(geometry):
    model = platform_modes(geometry, geometry.home_pose, 150.0, [0.1, 0.0, 0.3], np.eye(3) * 8.0, 2e7, 4e4)
    p = np.array([0.4, 0.0, 0.35])
    T = np.eye(6)
    T[3:, :3] = skew(p)
    W_Q = np.array([1.0, 2.0, -1.0, 0.5, 0.2, -0.3])
    H = model.response(30.0)
    out_o1 = H @ (T @ W_Q)
    np.testing.assert_allclose(model.response(30.0, p) @ W_Q, np.linalg.solve(T, out_o1), rtol=1e-12)


def test_the_time_step_damps_the_peak_and_vanishes_with_it(geometry):
    model = platform_modes(geometry, geometry.home_pose, 200.0, [0.07, 0.05, 0.3], np.eye(3) * 10.0, 2e7, 4e4)
    f = np.geomspace(10, 200, 200)
    continuous = max(abs(model.response(x)[0, 0]) for x in f)
    stepped = max(abs(model.response(x, time_step=1e-3)[0, 0]) for x in f)
    assert stepped < continuous
    H = model.response(40.0)
    np.testing.assert_allclose(model.response(40.0, time_step=1e-7), H, rtol=0, atol=1e-4 * np.max(np.abs(H)))


def test_the_sine_phasor_recovers_a_sine_among_a_mean_another_sine_and_noise():
    rng = np.random.default_rng(3)
    f, rate, periods = 7.0, 1000.0, 14
    t = np.arange(int(periods / f * rate)) / rate
    noise = 0.5
    y = 3.0 + 2.0 * np.cos(2 * np.pi * f * t - 0.4) + 1.0 * np.sin(2 * np.pi * 21.0 * t) + rng.normal(0, noise, t.size)
    z, residual = sine_phasor(t, y, f)
    assert abs(z) == pytest.approx(2.0, abs=4 * phasor_noise(noise, t.size, 1.0))
    assert np.angle(z) == pytest.approx(-0.4, abs=4 * phasor_noise(noise, t.size, 2.0))
    # What is left: the noise and the other sine (rms 1 / sqrt 2).
    assert residual == pytest.approx(math.sqrt(noise**2 + 0.5), rel=0.05)


def test_the_phasor_noise_is_the_spread_over_seeds():
    f, rate, n = 5.0, 1000.0, 1000
    t = np.arange(n) / rate
    rng = np.random.default_rng(8)
    gains = [abs(sine_phasor(t, np.cos(2 * np.pi * f * t) + rng.normal(0, 0.3, n), f)[0]) for _ in range(400)]
    assert np.std(gains) == pytest.approx(phasor_noise(0.3, n, 1.0), rel=0.15)


def test_crossings_peak_and_delay_on_closed_forms():
    fc = 40.0
    f = sweep_frequencies(0.1, 1000.0, 20)
    gain = 1 / np.sqrt(1 + (f / fc) ** 2)  # a first-order low-pass: -3 dB at fc, 10 % at fc sqrt(1/0.81 - 1)
    assert first_crossing(f, gain, below=10 ** (-3 / 20)) == pytest.approx(fc, rel=0.01)
    assert first_crossing(f, gain, band=0.1) == pytest.approx(fc * math.sqrt(1 / 0.81 - 1), rel=0.01)
    assert first_crossing(f, np.ones_like(f), band=0.1) is None
    zeta, fn = 0.2, 50.0
    r = f / fn
    resonant = 1 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)  # peaks at fn sqrt(1 - 2 zeta^2)
    peak_f, peak_g = log_peak(f, resonant)
    assert peak_f == pytest.approx(fn * math.sqrt(1 - 2 * zeta**2), rel=0.01)
    assert peak_g == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta**2)), rel=0.01)
    low = f[f < 3]
    assert fitted_delay(low, -2 * np.pi * low * 0.0023) == pytest.approx(0.0023, rel=1e-12)


def test_the_sweep_and_the_windows():
    np.testing.assert_allclose(sweep_frequencies(1.0, 100.0, 1), [1.0, 10.0, 100.0])
    np.testing.assert_allclose(sweep_frequencies(1.0, 50.0, 1), [1.0, 10.0, 50.0])
    assert window_periods(0.2, 2, 1.5) == 2 and window_periods(200.0, 2, 1.5) == 300
    with pytest.raises(ValueError):
        sweep_frequencies(10.0, 1.0, 5)
