"""What noise alone leaves after gravity compensation: the floor the issue-6 ratios are measured against.

A compensated pose mean has two random parts, whatever the model:

- the noise of the pose's own mean. With the load cells' independent noise
  ``s`` and common-mode noise ``s_c``, one sample's ``G f`` scatters with
  ``Sigma(q) = s^2 G G^T + s_c^2 (G 1)(G 1)^T`` (``stations/noise_budget.py``),
  and the mean of N samples with ``Sigma(q) / N``;
- the calibration's error: the identified parameters x scatter with the
  least-squares covariance ``(A^T W A)^-1 A^T W Sigma_cal W A (A^T W A)^-1``
  (the sandwich of ``core.calibration_poses.predicted_standard_errors``, here
  for either model's design), and the predicted unloaded wrench at pose q
  with ``D(q) cov_x D(q)^T``. It is common to every pose compensated.

The worst pose of a sweep is a maximum over many poses of this noise, so it
sits well above the typical error: ``noise_only_worst`` draws both parts
(Monte Carlo, seeded) and gives the distribution of that maximum, i.e. what
an exact model would show with this noise. Encoder noise is not included (it
is zero in ``diagrams/station.yaml``; quantisation does not change at rest).
"""

import numpy as np

from spft_drake.core import gravity_extended
from spft_drake.core.gravity import design_matrix, gravity_direction
from spft_drake.core.wrench import screw_matrix


def wrench_covariance(geometry, sensors, poses) -> np.ndarray:
    """Covariance of one sample's ``G f`` at each pose from the load cells' noise, (n, 6, 6)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    G = screw_matrix(geometry, poses)
    G1 = G.sum(axis=2)
    s, s_c = sensors.load_cell_noise_std, sensors.load_cell_common_noise_std
    return s**2 * G @ np.swapaxes(G, 1, 2) + s_c**2 * np.einsum("ni,nj->nij", G1, G1)


def mean_noise(geometry, sensors, poses, samples: int) -> dict:
    """Noise of a ``samples``-sample pose mean at each pose: RMS force-error magnitude (N), torque stds (N·m)."""
    cov = wrench_covariance(geometry, sensors, poses) / max(int(samples), 1)
    diag = np.diagonal(cov, axis1=1, axis2=2)
    return {"force": np.sqrt(diag[:, :3].sum(axis=1)), "torque": np.sqrt(diag[:, 3:])}


def model_design(model: str, geometry, poses) -> np.ndarray:
    """The model's unloaded wrench per parameter at each pose, (n, 6, k) (k = 4 paper, 12 extended)."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    paper = design_matrix(gravity_direction(poses))
    return paper if model == "paper" else gravity_extended.design_matrix(geometry, poses, paper)


def calibration_covariance(model: str, geometry, sensors, calibration_poses, samples_per_pose: int) -> np.ndarray:
    """Predicted covariance of the identified parameters from the sensor figures, (k, k)."""
    A = model_design(model, geometry, calibration_poses)
    cov = wrench_covariance(geometry, sensors, calibration_poses) / max(int(samples_per_pose), 1)
    # Per-component weights as identify_gravity's (1 / each component's scatter over the poses).
    sigma = np.sqrt(np.mean(np.diagonal(cov, axis1=1, axis2=2), axis=0))
    weights = 1.0 / np.maximum(sigma, 1e-12) ** 2
    AtW = np.swapaxes(A, 1, 2) * weights
    bread = np.linalg.pinv(np.einsum("nij,njk->ik", AtW, A))
    meat = np.einsum("nij,njk,nlk->il", AtW, cov, AtW)
    return bread @ meat @ bread


def _sqrt_psd(cov: np.ndarray) -> np.ndarray:
    values, vectors = np.linalg.eigh(0.5 * (cov + np.swapaxes(cov, -1, -2)))
    return vectors * np.sqrt(np.clip(values, 0.0, None))[..., None, :]


def noise_only_worst(
    model: str,
    geometry,
    sensors,
    calibration_poses,
    samples_per_pose: int,
    poses,
    samples: int,
    *,
    draws: int,
    rng: np.random.Generator,
) -> dict:
    """What an exact model of this kind would show at ``poses`` with this noise (Monte Carlo).

    Args:
        model: "paper" or "extended" (its calibration's error differs).
        geometry, sensors: The platform model and the load cells' figures.
        calibration_poses, samples_per_pose: The calibration.
        poses, samples: The evaluated poses and the samples averaged at each.
        draws: Monte Carlo draws.
        rng: The seeded generator.

    Returns:
        Per pose the RMS force-error magnitude and torque stds (pose noise and
        calibration together, N and N·m); the calibration's part alone; the
        median and 90th percentile of the worst pose's |F error| and largest
        torque component over the poses, and all the drawn worsts (sorted arrays).
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    cov_x = calibration_covariance(model, geometry, sensors, calibration_poses, samples_per_pose)
    D = model_design(model, geometry, poses)  # (m, 6, k)
    pred = np.einsum("mik,kl,mjl->mij", D, cov_x, D)
    pose_cov = wrench_covariance(geometry, sensors, poses) / max(int(samples), 1)
    total = np.diagonal(pred + pose_cov, axis1=1, axis2=2)
    pred_diag = np.diagonal(pred, axis1=1, axis2=2)
    dx = rng.standard_normal((draws, cov_x.shape[0])) @ _sqrt_psd(cov_x).T
    nu = np.einsum("mij,dmj->dmi", _sqrt_psd(pose_cov), rng.standard_normal((draws, poses.shape[0], 6)))
    err = nu - np.einsum("mik,dk->dmi", D, dx)
    worst_force = np.linalg.norm(err[..., :3], axis=2).max(axis=1)
    worst_torque = np.abs(err[..., 3:]).max(axis=(1, 2))
    return {
        "per_pose_force_rms": np.sqrt(total[:, :3].sum(axis=1)),
        "per_pose_torque_std": np.sqrt(total[:, 3:]),
        "calibration_force_std": np.sqrt(pred_diag[:, :3].sum(axis=1)),
        "calibration_torque_std": np.sqrt(pred_diag[:, 3:]),
        "worst_force_median": float(np.median(worst_force)),
        "worst_force_p90": float(np.quantile(worst_force, 0.9)),
        "worst_torque_median": float(np.median(worst_torque)),
        "worst_torque_p90": float(np.quantile(worst_torque, 0.9)),
        "draws": int(draws),
        "worst_force_draws": np.sort(worst_force),
        "worst_torque_draws": np.sort(worst_torque),
    }
