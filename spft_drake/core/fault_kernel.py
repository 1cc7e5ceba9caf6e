"""The fault monitor's per-sample checks, compiled: one 200 Hz call checks its five 1 kHz samples.

``check_window`` is ``FaultChecker._check_samples`` (``core.fault_monitor``)
written over arrays and compiled by numba: the same checks, in the same
order, with the same floating-point operations (numba keeps IEEE semantics
unless told otherwise), so it finds the same first cause, limb, value and
sample and leaves the same memory. It reads the sample window as the
system's input port gives it (newest sample first) and updates the memory
array in place. ``tests/fault_streams.py`` runs every stream of the fault
monitor's tests through both and asserts they agree, double for double.
"""

import math

import numpy as np

from spft_drake.core.compiled import compiled

#: One sample of the window: six lengths (m), six forces (N), six commanded lengths (m).
SAMPLE_SIZE = 18
# The memory's layout (``core.fault_monitor``): last lengths, last forces, the reading each limb
# last tracked at, each cell's repeats, then the [command, force] pairs the tracking check needs.
PREV_L, PREV_F, REF_L, FLAT, CMDS = 0, 6, 12, 18, 24
# The limits' places in the array ``pack_limits`` makes.
RATE, STEP, COMPLIANCE, SATURATION, FORCE_MAX, FLAT_SAMPLES, BASE_TOLERANCE = range(7)


def pack_limits(*, rate, step, compliance, saturation, force_max, flat_samples, base_tolerance) -> np.ndarray:
    """The limits ``check_window`` reads, as one array (m, N, m/N, N, N, samples, m)."""
    limits = np.empty(7)
    limits[RATE], limits[STEP], limits[COMPLIANCE] = rate, step, compliance
    limits[SATURATION], limits[FORCE_MAX] = saturation, force_max
    limits[FLAT_SAMPLES], limits[BASE_TOLERANCE] = flat_samples, base_tolerance
    return limits


def check_window(window, memory, pairs, limits):
    """The per-sample, per-limb checks of one window; returns the first (cause, limb, value, sample).

    Args:
        window: ``n * SAMPLE_SIZE`` floats, the newest sample first.
        memory: The checker's memory (updated in place: its first
            ``CMDS + 12 * pairs`` floats).
        pairs: [command, force] pairs kept (``command_lag + 1``).
        limits: ``pack_limits``' array.

    Returns:
        (cause, limb 1..6, value, index of the sample, oldest first); cause 0: none found.
    """
    rate_limit, step_limit, compliance = limits[RATE], limits[STEP], limits[COMPLIANCE]
    sat, fmax, flat, base_tol = limits[SATURATION], limits[FORCE_MAX], limits[FLAT_SAMPLES], limits[BASE_TOLERANCE]
    n = window.shape[0] // SAMPLE_SIZE
    # [c, f] of the samples before the window, then the window's, oldest first: before sample j,
    # c[j - lag - 1], c[j - lag], f[j - lag] and c[j - lag + 1] sit at 12 j + 0, 12, 18 and 24.
    history = np.empty(12 * (pairs + n))
    history[: 12 * pairs] = memory[CMDS : CMDS + 12 * pairs]
    cause, limb, value, at = 0, 0, math.nan, -1
    for j in range(n):
        s = (n - 1 - j) * SAMPLE_SIZE
        new = 12 * (pairs + j)
        for i in range(6):
            history[new + i] = window[s + 12 + i]
            history[new + 6 + i] = window[s + 6 + i]
        h = 12 * j
        for i in range(6):
            l, f = window[s + i], window[s + 6 + i]
            if not math.isfinite(l):
                if cause == 0:
                    cause, limb, value, at = 1, i + 1, l, j
                continue
            if not math.isfinite(f):
                if cause == 0:
                    cause, limb, value, at = 6, i + 1, f, j
                continue
            if abs(f) >= sat and cause == 0:
                cause, limb, value, at = 7, i + 1, f, j
            prev_f = memory[PREV_F + i]
            if math.isfinite(prev_f) and abs(f - prev_f) > step_limit and cause == 0:
                cause, limb, value, at = 8, i + 1, f - prev_f, j
            if flat:
                repeats = memory[FLAT + i] + 1.0 if f == prev_f else 0.0
                memory[FLAT + i] = repeats
                if repeats >= flat and cause == 0:
                    cause, limb, value, at = 18, i + 1, f, j
            if abs(f) > fmax and cause == 0:
                cause, limb, value, at = 10, i + 1, f, j
            prev_l = memory[PREV_L + i]
            if math.isfinite(prev_l) and abs(l - prev_l) > rate_limit and cause == 0:
                cause, limb, value, at = 2, i + 1, l - prev_l, j
            c0, c1, f1, c2 = history[h + i], history[h + 12 + i], history[h + 18 + i], history[h + 24 + i]
            if math.isfinite(c0) and math.isfinite(c1) and math.isfinite(c2):
                error = l - c1 - f * compliance
                sagging = abs(f - f1) * compliance if math.isfinite(f1) else 0.0
                if abs(error) > base_tol + abs(c2 - c0) + sagging:
                    if cause == 0:
                        cause, limb, value, at = 4 if l == memory[REF_L + i] else 3, i + 1, error, j
                else:
                    memory[REF_L + i] = l
        for i in range(6):
            memory[PREV_L + i] = window[s + i]
            memory[PREV_F + i] = window[s + 6 + i]
    memory[CMDS : CMDS + 12 * pairs] = history[12 * n : 12 * (n + pairs)]
    return cause, limb, value, at


check_window = compiled(check_window)
