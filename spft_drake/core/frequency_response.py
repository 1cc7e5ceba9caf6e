"""Frequency response by sine correlation over whole periods, and what is read off it (numpy only).

``sine_phasor`` projects a sampled signal on ``e^{-j 2 pi f t}`` over a window
of whole periods: its complex amplitude at f, the mean and any other
frequency's whole periods falling out. The ratio of two phasors is the gain
and phase of one signal against the other; ``phasor_noise`` says how far the
noise left in the window moves that ratio. ``first_crossing`` finds, on a
sweep, the first frequency where a gain leaves a band (log-interpolated);
``fitted_delay`` the pure delay that the phase at low frequency shows.
"""

from __future__ import annotations

import math

import numpy as np


def sweep_frequencies(low: float, high: float, per_decade: int) -> np.ndarray:
    """A logarithmic sweep: ``per_decade`` points a decade from ``low`` up to ``high`` (both in, Hz)."""
    if not (0 < low < high) or per_decade < 1:
        raise ValueError(f"need 0 < low < high and per_decade >= 1, got {low!r}, {high!r}, {per_decade!r}")
    n = int(math.floor(per_decade * math.log10(high / low) + 1e-9))
    f = low * 10.0 ** (np.arange(n + 1) / per_decade)
    return f if math.isclose(f[-1], high, rel_tol=1e-9) else np.append(f, high)


def window_periods(frequency: float, periods: int, min_window: float) -> int:
    """Whole periods in the window at ``frequency``: at least ``periods``, and at least ``min_window`` seconds."""
    return max(int(periods), int(math.ceil(frequency * min_window - 1e-9)))


def sine_phasor(t, y, frequency: float) -> tuple[np.ndarray, np.ndarray]:
    """The complex amplitude of each column of ``y`` at ``frequency`` Hz, and the residual's standard deviation.

    ``y(t) ~ c + Re(Z e^{j w t})``: ``Z = 2 mean((y - mean y) e^{-j w t})`` over the
    samples given (whole periods, evenly sampled, for the mean and the other
    frequencies to drop out exactly). The residual is what is left after ``c``
    and the sine.

    Args:
        t: Sample times (n,), s.
        y: Samples (n,) or (n, k).

    Returns:
        (Z (k,) complex, residual standard deviation (k,)).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    y2 = y[:, None] if y.ndim == 1 else y
    e = np.exp(-2j * np.pi * frequency * t)[:, None]
    centred = y2 - y2.mean(axis=0)
    Z = 2.0 * np.mean(centred * e, axis=0)
    fit = (Z[None, :] * np.conj(e)).real
    residual = np.std(centred - fit, axis=0)
    return (Z[0], residual[0]) if y.ndim == 1 else (Z, residual)


def phasor_noise(residual_std, samples: int, amplitude) -> np.ndarray:
    """Standard deviation of a ratio's gain (relative) and phase (rad) from white noise of ``residual_std``.

    Each quadrature of ``Z`` has the variance ``2 sigma^2 / n``; over the
    reference's amplitude that is the gain's relative and the phase's (radian) spread.
    """
    return np.sqrt(2.0 / max(int(samples), 1)) * np.asarray(residual_std, dtype=float) / np.asarray(amplitude)


def first_crossing(
    frequencies, gains, *, below: float | None = None, band: float | None = None, margin=0.0
) -> float | None:
    """The first frequency where a gain falls below ``below``, or leaves ``1 +- band``; None if it never does.

    ``margin`` (a number or one per point, e.g. twice the gain's noise spread): the gain must pass the
    level by more than this, so that noise alone does not make a crossing. Interpolated between the
    last sweep point inside and the first outside, linearly in the gain against log-frequency. A
    first point already outside gives that point's frequency.
    """
    f = np.asarray(frequencies, dtype=float)
    g = np.asarray(gains, dtype=float)
    if (below is None) == (band is None):
        raise ValueError("give one of below, band")
    excess = ((below - g) if below is not None else (np.abs(g - 1.0) - band)) - np.asarray(margin, dtype=float)
    outside = np.flatnonzero(excess > 0)
    if outside.size == 0:
        return None
    k = int(outside[0])
    if k == 0:
        return float(f[0])
    e0, e1 = float(excess[k - 1]), float(excess[k])
    x0, x1 = math.log(f[k - 1]), math.log(f[k])
    return float(math.exp(x0 + (x1 - x0) * (-e0) / (e1 - e0)))


def fitted_delay(frequencies, phases_rad, weights=None) -> float:
    """The pure delay (s) whose phase ``-2 pi f tau`` fits the phases best (least squares, weighted)."""
    f = np.asarray(frequencies, dtype=float)
    p = np.asarray(phases_rad, dtype=float)
    w = np.ones_like(f) if weights is None else np.asarray(weights, dtype=float)
    x = -2 * np.pi * f
    return float(np.sum(w * x * p) / np.sum(w * x * x))


def log_peak(frequencies, gains) -> tuple[float, float]:
    """(frequency, gain) of the sweep's largest gain, refined by a parabola through it and its neighbours in log f."""
    f = np.asarray(frequencies, dtype=float)
    g = np.asarray(gains, dtype=float)
    k = int(np.argmax(g))
    if k == 0 or k == f.size - 1:
        return float(f[k]), float(g[k])
    x = np.log(f[k - 1 : k + 2])
    a, b, c = np.polyfit(x, g[k - 1 : k + 2], 2)
    if a >= 0:
        return float(f[k]), float(g[k])
    x_peak = float(np.clip(-b / (2 * a), x[0], x[2]))
    return float(math.exp(x_peak)), float(a * x_peak**2 + b * x_peak + c)
