"""Synthetic 1 kHz sensor streams of a healthy servo, and the fault monitor's limits for them (test helpers).

A healthy stream: each leg's command ramps at its own speed, the leg follows
it ``lag`` samples late and sags by ``f / kp``, the encoder quantises that to
0.05 mm and the load cell adds noise.
"""

import math

import numpy as np

from spft_drake.core.fault_monitor import SAMPLE_SIZE, FaultMonitorConfig, monitor_limits

KP, KD, DT, RES = 2.0e7, 4.0e4, 1e-3, 5e-5


def limits_for(
    geometry,
    *,
    check_period=5 * DT,
    resolution=RES,
    encoder_noise=0.0,
    load_cell_noise=30.0,
    hardware=False,
    torque_point=(0, 0, 0),
    **config,
):
    """The monitor's limits for the streams here (``config``: FaultMonitorConfig fields)."""
    return monitor_limits(
        FaultMonitorConfig(**config),
        geometry,
        sample_period=DT,
        check_period=check_period,
        resolution=resolution,
        encoder_noise=encoder_noise,
        speeds=[(0.02, math.radians(2.0)), (0.04, 0.1)],
        force_threshold=60.0,
        torque_threshold=25.0,
        leg_stiffness=KP,
        leg_damping=KD,
        hardware=hardware,
        load_cell_noise=load_cell_noise,
        torque_point=torque_point,
    )


def healthy_stream(n=600, seed=0, lag=3, speeds=None):
    """(n, 18) samples: lengths, forces, commands of a healthy machine moving at up to 70 mm/s per leg."""
    rng = np.random.default_rng(seed)
    speeds = np.array([0.07, -0.05, 0.02, 0.0, -0.003, 0.011]) if speeds is None else np.asarray(speeds)
    j = np.arange(n + lag)[:, None]
    commands = 0.8 + speeds * DT * j
    forces = -400.0 + 30.0 * rng.standard_normal((n + lag, 6))
    true = commands[:n] + forces[lag:] / KP
    lengths = RES * np.round(true / RES)
    return np.hstack([lengths, forces[lag:], commands[lag:]])


def check_both(checker, samples, memory, **kwargs):
    """``checker.check(samples, memory, **kwargs)``, and the same batch through ``check_window``.

    ``check_window`` (the compiled per-sample checks, on the window newest first as the system reads
    it) must find the same and keep the same memory, double for double.
    """
    window = np.asarray(samples, dtype=float).reshape(-1, SAMPLE_SIZE)[::-1].ravel()
    compiled, compiled_memory = checker.check_window(window, memory, **kwargs)
    finding, memory = checker.check(list(samples), memory, **kwargs)
    assert repr(compiled) == repr(finding), (compiled, finding)
    assert np.array_equal(compiled_memory, memory, equal_nan=True)
    return finding, memory


def run(checker, stream, batch=5, **kwargs):
    """Every finding, as (sample index, Finding), checking ``batch`` samples at a time (``check_both``)."""
    memory = checker.initial_memory()
    found = []
    for start in range(0, len(stream), batch):
        block = stream[start : start + batch]
        finding, memory = check_both(checker, block.ravel().tolist(), memory, **kwargs)
        if finding is not None:
            found.append((start + max(finding.sample, 0), finding))
    return found
