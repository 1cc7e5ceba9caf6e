"""Per-sample cost of the offline chain (FK + G f + gravity compensation).

Ours (``spft_drake.core.chain``) against a straightforward baseline that solves
FK with ``scipy.optimize.least_squares`` and then applies the same chain the
plain way (``wrench.leg_wrench`` and ``GravityModel.compensate``), side by side:

    single, warm   one sample at a time through a 1 kHz log, each warm-started
                   from the previous pose (OfflineEstimator.estimate)
    single, cold   one sample with no previous pose
    batch          the whole log at once (estimate_batch; the baseline loops)

The log: a slow motion across the whole workspace (each coordinate a sinusoid
of 0.05-0.2 Hz over 80 % of its half-width, up to ~50 mm/s and ~4 deg/s),
limb lengths with 15 um of Gaussian noise (about the quantisation noise of
the paper's 0.05 mm resolution) and forces that react gravity plus a slowly
varying operator push, with 1 N of noise. Seeded, so every run sees the same
data. This is a measurement, not a test: it asserts nothing about time.

Run: ``.venv/bin/python benchmarks/bench_offline_chain.py`` (about 15 s).
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import platform
import time

import numpy as np

from spft_drake.core.chain import OfflineEstimator, estimate_batch
from spft_drake.core.geometry import load_platform
from spft_drake.core.gravity import GravityModel
from spft_drake.core.kinematics import (
    FkStatus,
    forward_kinematics,
    forward_kinematics_least_squares,
    inverse_kinematics,
)
from spft_drake.core.wrench import leg_wrench, limb_forces_for_wrench, wrench_of_force_at_point

RATE_HZ = 1000.0
LENGTH_NOISE_M = 15e-6
FORCE_NOISE_N = 1.0


def make_log(geometry, n: int, rng: np.random.Generator):
    """A seeded 1 kHz log: (true poses, lengths, forces, gravity model)."""
    t = np.arange(n) / RATE_HZ
    freq = rng.uniform(0.05, 0.2, size=6)
    phase = rng.uniform(0.0, 2.0 * math.pi, size=6)
    q = geometry.home_pose + 0.8 * geometry.workspace.half_widths * np.sin(2.0 * math.pi * freq * t[:, None] + phase)
    # The moving rigid system is platform + fixtures (the model file's masses).
    masses = (geometry.platform, geometry.fixtures)
    total = sum(b.mass for b in masses)
    model = GravityModel(weight=total * geometry.gravity, barycenter=sum(b.mass * b.barycenter for b in masses) / total)
    # Operator push: ~80 N wandering in direction, at a point 0.3 m above o1.
    push = 80.0 * np.column_stack([np.sin(0.7 * t), np.cos(0.5 * t), 0.3 * np.sin(0.3 * t)])
    external = wrench_of_force_at_point(push, np.array([0.0, 0.0, 0.3]))
    forces = limb_forces_for_wrench(geometry, q, external + model.wrench(q))
    forces += rng.normal(0.0, FORCE_NOISE_N, size=forces.shape)
    lengths = inverse_kinematics(geometry, q) + rng.normal(0.0, LENGTH_NOISE_M, size=(n, 6))
    return q, lengths, forces, model


def baseline_single(geometry, model, lengths, forces, q0):
    """The straightforward chain for one sample: least-squares FK, then G f and compensation."""
    fk = forward_kinematics_least_squares(geometry, lengths, q0)
    if fk.status not in (FkStatus.OK, FkStatus.OUTSIDE_WORKSPACE):
        return fk, np.full(6, np.nan)
    return fk, model.compensate(fk.pose, leg_wrench(geometry, fk.pose, forces))


def baseline_batch(geometry, model, lengths, forces):
    """The straightforward batch: least-squares FK per sample, then vectorised G f and compensation."""
    poses = np.array([forward_kinematics_least_squares(geometry, row).pose for row in lengths])
    return poses, model.compensate(poses, leg_wrench(geometry, poses, forces))


def best_of(repeats: int, fn) -> float:
    """Smallest wall time of ``repeats`` runs of fn() (s); the GC is paused while timing."""
    best = math.inf
    for _ in range(repeats):
        gc.collect()
        gc.disable()
        try:
            start = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - start)
        finally:
            gc.enable()
    return best


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=10_000, help="log length for our chain (1 kHz)")
    parser.add_argument("--baseline-samples", type=int, default=1_000, help="samples timed for the baseline")
    parser.add_argument("--seed", type=int, default=20261214)
    args = parser.parse_args(argv)

    geometry = load_platform()
    rng = np.random.default_rng(args.seed)
    n, nb = args.samples, min(args.baseline_samples, args.samples)
    q_true, lengths, forces, model = make_log(geometry, n, rng)
    cold_idx = rng.choice(n, size=min(2_000, n), replace=False)
    nc = min(cold_idx.size, nb)

    # Ours. One untimed pass first: it builds the cached solver and its
    # cold-start fit (once per process and platform: ~0.2 s, mostly importing
    # scipy.linalg).
    estimate_batch(geometry, lengths[:10], forces[:10], model)
    estimator = OfflineEstimator(geometry, model)

    def ours_warm():
        estimator.reset()
        for k in range(n):
            estimator.estimate(lengths[k], forces[k])

    def ours_cold():
        for k in cold_idx:
            estimator.reset()
            estimator.estimate(lengths[k], forces[k])

    def ours_fk_warm():
        q = None
        for k in range(n):
            q = forward_kinematics(geometry, lengths[k], q).pose

    t_warm = best_of(3, ours_warm) / n
    t_cold = best_of(3, ours_cold) / cold_idx.size
    t_batch = best_of(5, lambda: estimate_batch(geometry, lengths, forces, model)) / n
    t_fk_warm = best_of(3, ours_fk_warm) / n

    # What ours computed, for the agreement check below.
    estimator.reset()
    ours_single = [estimator.estimate(lengths[k], forces[k]) for k in range(nb)]
    ours_batch = estimate_batch(geometry, lengths, forces, model)

    # Baseline, on the first nb samples (it is slow).
    base_out = []

    def base_warm():
        q = None
        base_out.clear()
        for k in range(nb):
            fk, W = baseline_single(geometry, model, lengths[k], forces[k], q)
            q = fk.pose if fk.ok or fk.status is FkStatus.OUTSIDE_WORKSPACE else q
            base_out.append((fk, W))

    def base_cold():
        for k in cold_idx[:nc]:
            baseline_single(geometry, model, lengths[k], forces[k], None)

    b_warm = best_of(3, base_warm) / nb
    b_cold = best_of(3, base_cold) / nc
    b_batch = best_of(3, lambda: baseline_batch(geometry, model, lengths[:nb], forces[:nb])) / nb
    base_poses, base_wrenches = baseline_batch(geometry, model, lengths[:nb], forces[:nb])

    print(f"offline chain: FK + G f + gravity compensation, {n} samples at 1 kHz")
    # Other work on the machine inflates every figure: the load says how much.
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"  {platform.machine()}, {os.cpu_count()} cores, load average {load} (at the end of the run)")
    print(f"  lengths noise {LENGTH_NOISE_M * 1e6:.0f} um, forces noise {FORCE_NOISE_N:.0f} N, seed {args.seed}")
    print(f"  baseline timed on {nb} samples (cold: {nc}); ours on {n} (cold: {cold_idx.size})")
    print()
    print(f"  {'us per sample':<16}{'ours':>10}{'least_squares':>16}{'ratio':>9}   target")
    rows = (
        ("single, warm", t_warm, b_warm, "< 40 us"),
        ("single, cold", t_cold, b_cold, ""),
        ("batch", t_batch, b_batch, "< 3 us"),
    )
    for name, ours, base, target in rows:
        print(f"  {name:<16}{ours * 1e6:>10.2f}{base * 1e6:>16.1f}{base / ours:>8.0f}x   {target}")
    print(f"  {'FK alone, warm':<16}{t_fk_warm * 1e6:>10.2f}   (forward_kinematics from the previous pose)")
    print()

    single_poses = np.array([fk.pose for fk, _ in ours_single])
    single_w = np.array([W for _, W in ours_single])
    base_single_poses = np.array([fk.pose for fk, _ in base_out])
    base_single_w = np.array([W for _, W in base_out])
    iterations = np.array([fk.iterations for fk, _ in ours_single])
    print("  agreement (max abs difference; m and rad / N and N m):")
    print(
        f"    single vs batch (ours)        pose {np.nanmax(np.abs(single_poses - ours_batch.poses[:nb])):.1e}"
        f"   wrench {np.nanmax(np.abs(single_w - ours_batch.wrenches[:nb])):.1e}"
    )
    print(
        f"    ours vs least_squares, single pose {np.nanmax(np.abs(single_poses - base_single_poses)):.1e}"
        f"   wrench {np.nanmax(np.abs(single_w - base_single_w)):.1e}"
    )
    print(
        f"    ours vs least_squares, batch  pose {np.nanmax(np.abs(ours_batch.poses[:nb] - base_poses)):.1e}"
        f"   wrench {np.nanmax(np.abs(ours_batch.wrenches[:nb] - base_wrenches)):.1e}"
    )
    err = np.abs(ours_batch.poses - q_true)
    print(
        f"  ok {np.count_nonzero(ours_batch.ok)}/{n}; pose noise from the lengths noise: max "
        f"{err[:, :3].max() * 1e3:.3f} mm, {np.degrees(err[:, 3:].max()):.4f} deg"
    )
    counts = np.bincount(iterations)
    print(f"  warm Newton steps per sample (first {nb}): " + ", ".join(f"{k}: {c}" for k, c in enumerate(counts) if c))


if __name__ == "__main__":
    main()
