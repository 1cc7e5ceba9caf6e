"""Default load-cell noise, derived from the paper's repeatability (docs/method.md, section What the paper measured).

Known-load experiment (paper 4.1), home pose, 1000 repeats: R_FM = +-3 x 13.668 N
on the force magnitude and R_M = +-3 x (3.2556, 3.305, 3.7427) N·m on the
torques, about 3.3 N·m. The estimate is W = G f; with load-cell noise
f = f_true + sigma n + sigma_c n_c 1 (n: six independent standard normals,
n_c one common-mode draw), the wrench covariance is

    Cov(W) = sigma^2 G G^T + sigma_c^2 (G 1)(G 1)^T.

At the home pose of the reference platform G 1 = [0, 0, 5.143, 0, 0, 0]: the
legs' symmetric layout sends common-mode noise into F_z only. The known load
is F = [0, 0, -150] N, so the force magnitude scatters with F_z, and

    S_M  = sigma sqrt((G G^T)_MxMx)          (mean of the Mx and My entries)
    S_FM = sqrt(sigma^2 (G G^T)_FzFz + sigma_c^2 (G 1)_z^2).

Solve the first for sigma (torques set it), then the second for sigma_c.
With (G G^T) diagonal (0.796, 0.796, 4.409, 0.446, 0.446, 0.318) this gives
sigma = 4.94 N and sigma_c = 1.73 N; M_z then scatters 2.79 N·m (paper 3.74).
Independent noise alone cannot give both the paper's force and torque
figures (it would give S_FM = 10.4 N at S_M = 3.3 N·m): a common-mode part,
such as a shared excitation or ADC reference, is what closes the gap.
Encoder quantisation adds nothing at a fixed pose (the readings do not
change), so encoder noise defaults to zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.wrench import screw_matrix

#: Paper 4.1: sample standard deviation of the force magnitude, N.
PAPER_FORCE_MAGNITUDE_STD = 13.668
#: The torque standard deviation the issue asks for (paper: 3.26 / 3.31 / 3.74 N·m).
PAPER_TORQUE_STD = 3.3


@dataclass(frozen=True)
class LoadCellNoise:
    """Independent (per cell) and common-mode standard deviations, N."""

    independent: float
    common: float


def derive_load_cell_noise(
    geometry: PlatformGeometry,
    *,
    force_magnitude_std: float = PAPER_FORCE_MAGNITUDE_STD,
    torque_std: float = PAPER_TORQUE_STD,
    q=None,
) -> LoadCellNoise:
    """Closed form of the module docstring, at pose q (home by default)."""
    G = screw_matrix(geometry, geometry.home_pose if q is None else q)
    GG = G @ G.T
    sigma = torque_std / math.sqrt(0.5 * (GG[3, 3] + GG[4, 4]))
    G1z = float(np.sum(G[2]))
    rest = force_magnitude_std**2 - sigma**2 * GG[2, 2]
    if rest < 0:
        raise ValueError("independent noise alone already exceeds the force target")
    return LoadCellNoise(independent=sigma, common=math.sqrt(rest) / abs(G1z))


def wrench_std(geometry: PlatformGeometry, noise: LoadCellNoise, q=None) -> np.ndarray:
    """Standard deviation of each component of G f under that noise, (6,)."""
    G = screw_matrix(geometry, geometry.home_pose if q is None else q)
    G1 = G @ np.ones(6)
    cov = noise.independent**2 * G @ G.T + noise.common**2 * np.outer(G1, G1)
    return np.sqrt(np.diag(cov))


if __name__ == "__main__":
    from spft_drake.core.geometry import load_platform

    g = load_platform()
    n = derive_load_cell_noise(g)
    print(f"load_cell_noise_std: {n.independent:.4f} N, load_cell_common_noise_std: {n.common:.4f} N")
    print("wrench std [N, N, N, N·m, N·m, N·m]:", np.round(wrench_std(g, n), 3))
