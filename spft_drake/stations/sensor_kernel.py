"""The limb sensors' model for one sample, compiled: the simulated station's 1 kHz hot path.

``sample_legs`` is ``LimbSensorModel.measure`` applied to
``LegReadout.lengths_and_tip_forces(LegReadout.post_step(s))`` (see
``stations.readout``), written as one loop over the six legs and compiled by
numba. It does the same floating-point operations in the same order as those
Python functions (numba keeps IEEE semantics unless told otherwise, and its
``round`` rounds half to even, as Python's does), so it returns the same
doubles; ``tests/test_station.py`` checks them against the general path. In
the simulation it takes about a fifth of the Python loop's time per sample,
and reads the plant's signals and writes the readings in place, with no list
made on the way. Compiled once per machine: numba keeps the machine code in
its cache (``__pycache__`` beside this file, or the user's cache folder; with
neither writable, it compiles in each process, ``compiled``).

The per-leg table (``kernel_table``) holds, per leg, the indices into the
signals ``s = [x; v'; u]`` and the leg's constants, and a last row of the
constants common to all legs.
"""

from __future__ import annotations

import math

import numpy as np

from spft_drake.core.compiled import compiled

# Columns of the per-leg rows of the table: indices into s, then the leg's constants.
T0, T1, T0D, T1D, L, LD, LDD, U, T0DD, T1DD = range(10)  # t0, t1, t0', t1', l, l', l'', actuation, t0'', t1''
LOWER, UPPER, RZ0, RZ1, RZ2, GAIN, OFFSET, ENCODER_OFFSET = range(10, 18)
COLUMNS = 18
# Columns of the table's last row: the constants common to all legs.
ROD_MASS, ROD_BARYCENTER, GRAVITY, MARGIN, STEP, RESOLUTION = range(6)


def sample_legs(s, table, block, row, out) -> bool:
    """Write sample readings into ``out[0:12]`` (six lengths, m; six forces, N); False near a stroke limit.

    Args:
        s: The plant signals ``[x; v'; u]`` of the step the sample reads.
        table: ``kernel_table``'s (7, COLUMNS) array.
        block, row: The sample's noise is ``block[row]``, [encoder (6), load cell (6), common]
            (``SampleNoise.row_in_block``).
        out: At least 12 floats; on False, ``out`` holds a partial result to be overwritten.

    Returns:
        False as soon as a leg is too close to a stroke limit for the net
        actuation to be its axial force (then the general path, which reads
        the reactions, takes the sample).
    """
    noise = block[row]
    common = table[6]
    m, s_rod, g, margin, h, res = (
        common[ROD_MASS],
        common[ROD_BARYCENTER],
        common[GRAVITY],
        common[MARGIN],
        common[STEP],
        common[RESOLUTION],
    )
    for i in range(6):
        leg = table[i]
        ld = s[int(leg[LD])] + h * s[int(leg[LDD])]  # the state after the step (h = 0: it is already)
        l = s[int(leg[L])] + h * ld
        clear = 1e-3 + margin * abs(ld)
        if not (leg[LOWER] + clear < l and l < leg[UPPER] - clear):
            return False
        t0d = s[int(leg[T0D])] + h * s[int(leg[T0DD])]
        t1d = s[int(leg[T1D])] + h * s[int(leg[T1DD])]
        t0 = s[int(leg[T0])] + h * t0d
        t1 = s[int(leg[T1])] + h * t1d
        c1 = math.cos(t1)
        w0 = t0d * c1
        u_z = leg[RZ0] * math.sin(t1) - leg[RZ1] * math.sin(t0) * c1 + leg[RZ2] * math.cos(t0) * c1
        axial_acc = s[int(leg[LDD])] - (l - s_rod) * (w0 * w0 + t1d * t1d)
        encoder = noise[i] + leg[ENCODER_OFFSET] if leg[ENCODER_OFFSET] != 0.0 else noise[i]
        out[i] = res * round((l + encoder) / res) if res else l + encoder
        force = m * (axial_acc + g * u_z) - s[int(leg[U])]
        out[6 + i] = leg[GAIN] * force + leg[OFFSET] + noise[6 + i] + noise[12]
    return True


sample_legs = compiled(sample_legs)


def kernel_table(legs: list[tuple], accelerations: list[tuple], sensors, common: tuple) -> np.ndarray:
    """The (7, COLUMNS) table ``sample_legs`` reads.

    Args:
        legs: ``LegReadout``'s per-leg tuples (indices, limits, vertical row).
        accelerations: Per leg, the indices of t0'' and t1''.
        sensors: The ``LimbSensorModel`` (gain, offset, resolution, encoder offsets).
        common: (rod mass, rod barycenter from the platform, g, margin, step).
    """
    table = np.zeros((7, COLUMNS))
    offsets = sensors.encoder_offsets
    for i, (leg, (t0dd, t1dd)) in enumerate(zip(legs, accelerations, strict=True)):
        a, b, ad, bd, li, ldi, lddi, ui, _, lower, upper, rz0, rz1, rz2 = leg
        table[i, :10] = (a, b, ad, bd, li, ldi, lddi, ui, t0dd, t1dd)
        table[i, 10:] = (lower, upper, rz0, rz1, rz2, sensors.gain[i], sensors.offset[i], offsets[i])
    table[6, :6] = (*common, sensors.resolution)
    return table
