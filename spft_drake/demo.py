"""``spft demo``: the paper's known-load experiment (section 4.1), simulated on the core.

A 15 kg mass hangs at a known point of P with the platform at its home pose,
in a g = 10 m/s^2 world (the paper's figures). The limb forces that load and
the platform's own weight produce are computed exactly (``G^-1 W``), seeded
noise is added to lengths and forces, a gravity model is identified from
unloaded poses spread over the workspace, and the chain FK + G f +
compensation runs on every noisy repeat. The result compares the mean
estimate with the expected wrench and gives the section-3 precision table.

The platform (geometry, platform mass and barycenter) comes from the model
file; the load and g are the paper's experiment; the noise figures are
demo-only (see below).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from spft_drake.core.chain import estimate_batch
from spft_drake.core.geometry import REFERENCE_PLATFORM, load_platform
from spft_drake.core.gravity import GravityModel, gravity_direction, identify_gravity
from spft_drake.core.kinematics import inverse_kinematics
from spft_drake.core.precision import PrecisionReport, precision
from spft_drake.core.wrench import limb_forces_for_wrench, wrench_of_force_at_point

# The paper's known-load case (section 4.1): 15 kg at this point of P, g = 10.
PAPER_LOAD_MASS = 15.0
PAPER_LOAD_POINT = (0.302874, -0.175192, 0.08964)
PAPER_GRAVITY = 10.0

# Demo-only noise figures (1 sigma, white, independent per limb). They are
# not the sensor's: the real figures come from scenario files. The length
# noise is about the quantisation of the paper's 0.05 mm resolution; the
# force noise is a plausible cheap load cell.
DEMO_LENGTH_NOISE = 1.5e-5  # m
DEMO_FORCE_NOISE = 5.0  # N
DEMO_SEED = 20160401

COMPONENTS = (("Fx", "N"), ("Fy", "N"), ("Fz", "N"), ("Mx", "N·m"), ("My", "N·m"), ("Mz", "N·m"))


def run_demo(
    *,
    model: Path | str = REFERENCE_PLATFORM,
    seed: int = DEMO_SEED,
    repeats: int = 1000,
    calibration_poses: int = 18,
    samples_per_calibration_pose: int = 50,
    length_noise: float = DEMO_LENGTH_NOISE,
    force_noise: float = DEMO_FORCE_NOISE,
    gravity: float = PAPER_GRAVITY,
    load_mass: float = PAPER_LOAD_MASS,
    load_point=PAPER_LOAD_POINT,
) -> dict:
    """Simulate the known-load experiment and return its numbers.

    Args:
        model: Platform model file; its platform mass and barycenter make
            the moving rigid system's weight.
        seed: Seed of the noise and of the calibration poses.
        repeats: Noisy repeats of the loaded measurement.
        calibration_poses: Unloaded poses, uniform over the workspace box.
        samples_per_calibration_pose: Noisy samples averaged at each of them.
        length_noise: Limb length noise, 1 sigma, m (demo-only).
        force_noise: Limb force noise, 1 sigma, N (demo-only).
        gravity: g of the experiment, m/s^2.
        load_mass: The hung mass, kg.
        load_point: Where it hangs, in P, m.

    Returns:
        A JSON-ready dict (SI units): the truth, the identified gravity model,
        expected and mean estimated wrench, and the precision report.
    """
    start = time.perf_counter()
    geometry = load_platform(model)
    rng = np.random.default_rng(seed)
    truth = GravityModel(weight=geometry.platform.mass * gravity, barycenter=geometry.platform.barycenter)

    # Calibration: unloaded poses, averaged samples, FK + G f of the means
    # (the same procedure as `spft calibrate`).
    q_cal = geometry.sample_workspace(calibration_poses, rng)
    f_cal = limb_forces_for_wrench(geometry, q_cal, truth.wrench(q_cal))
    shape = (calibration_poses, samples_per_calibration_pose, 6)
    l_noisy = inverse_kinematics(geometry, q_cal)[:, None, :] + rng.normal(0.0, length_noise, shape)
    f_noisy = f_cal[:, None, :] + rng.normal(0.0, force_noise, shape)
    cal = estimate_batch(geometry, l_noisy.mean(axis=1), f_noisy.mean(axis=1))
    identification = identify_gravity(cal.poses, cal.wrenches)

    # The known load at the home pose.
    q = geometry.home_pose
    load_force_P = load_mass * gravity * gravity_direction(q)
    expected = wrench_of_force_at_point(load_force_P, np.asarray(load_point, dtype=float))
    f_true = limb_forces_for_wrench(geometry, q, expected + truth.wrench(q))
    lengths = inverse_kinematics(geometry, q) + rng.normal(0.0, length_noise, (repeats, 6))
    forces = f_true + rng.normal(0.0, force_noise, (repeats, 6))
    result = estimate_batch(geometry, lengths, forces, identification.model)
    ok = result.ok
    W = result.wrenches[ok]
    report = precision(W, expected)
    return {
        "model": geometry.name,
        "seed": seed,
        "gravity": gravity,
        "noise": {"length": length_noise, "force": force_noise, "note": "demo-only figures, 1 sigma"},
        "load": {"mass": load_mass, "point": list(map(float, load_point)), "pose": q.tolist()},
        "true_gravity_model": {"weight": truth.weight, "barycenter": truth.barycenter.tolist()},
        "identification": identification.to_dict(),
        "calibration_samples_per_pose": samples_per_calibration_pose,
        "repeats": repeats,
        "n_ok": int(np.count_nonzero(ok)),
        "limb_forces": f_true.tolist(),
        "expected_wrench": expected.tolist(),
        "mean_wrench": W.mean(axis=0).tolist(),
        "precision": report.to_dict(),
        "seconds": time.perf_counter() - start,
    }


def format_demo(result: dict) -> list[str]:
    """The demo's report as lines of text."""
    load = result["load"]
    p_mm = ", ".join(f"{v * 1e3:g}" for v in load["point"])
    ident = result["identification"]
    se = ident["identification"]["standard_errors"]
    true = result["true_gravity_model"]
    lines = [
        f"spft demo: {result['model']}, known load {load['mass']:g} kg at [{p_mm}] mm in P,"
        f" home pose, g = {result['gravity']:g} m/s^2 (paper, section 4.1)",
        f"noise (demo-only figures, 1 sigma): limb length {result['noise']['length'] * 1e3:g} mm,"
        f" limb force {result['noise']['force']:g} N; seed {result['seed']}",
        "",
        f"gravity model identified from {ident['identification']['n_poses']} unloaded poses"
        f" x {result['calibration_samples_per_pose']} samples:",
        f"  {'':8}{'true':>12}{'identified':>14}{'std err':>12}",
        f"  {'w   N':8}{true['weight']:12.3f}{ident['weight']:14.3f}{se['weight']:12.3g}",
    ]
    for k, axis in enumerate("xyz"):
        lines.append(
            f"  {'C_' + axis + ' mm':8}{true['barycenter'][k] * 1e3:12.3f}{ident['barycenter'][k] * 1e3:14.3f}"
            f"{se['barycenter'][k] * 1e3:12.3g}"
        )
    lines += [
        "",
        f"known load, {result['repeats']} noisy repeats ({result['n_ok']} ok), FK + G f + compensation:",
        f"  {'':10}{'expected':>12}{'estimated':>12}{'difference':>12}",
    ]
    for (name, unit), e, m in zip(COMPONENTS, result["expected_wrench"], result["mean_wrench"], strict=True):
        # + 0.0 prints a computed -0.0 as 0.0.
        lines.append(f"  {name + ' ' + unit:10}{e + 0.0:12.4f}{m + 0.0:12.4f}{m - e + 0.0:12.4f}")
    fields = {f.name for f in dataclasses.fields(PrecisionReport)}
    report = PrecisionReport(**{k: v for k, v in result["precision"].items() if k in fields})
    lines += ["", "precision (paper section 3, SI units):"]
    lines += ["  " + line for line in report.table_lines()]
    lines += ["", f"({result['seconds']:.2f} s)"]
    return lines


def print_demo(result: dict, file=None) -> None:
    """Print ``format_demo`` (to stdout by default)."""
    print("\n".join(format_demo(result)), file=file)
