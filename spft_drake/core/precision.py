"""Spatial precision of a six-dimensional F/T measurement (the paper's section 3).

From n repeated measurements ``W_j = [F_j; M_j]`` of one expected wrench
``W_c = [F_c; M_c]``:

- A_FD: angle between the mean force F̄ and F_c (rad). Eq. 17 writes it as
  the distance between the two unit directions, which is this angle's chord
  (they agree to theta^3/24).
- A_FM = ``|F̄|`` - ``|F_c|`` (eq. 18).
- A_MX, A_MY, A_MZ = M̄ - M_c (eq. 20).
- theta_dj: angle between F_j and F̄; R_FD = mean(theta_d) + 3 S_FD (eq. 22),
  reported as its two parts and their sum. The paper's section 3 defines it
  in words as the cone's half apex angle, which is what this measures.
- R_FM = ±3 S_FM with S_FM the deviation of ``|F_j|`` about ``|F̄|`` (eq. 23-24).
- R_MX.. = ±3 S_M.. (eq. 25). All standard deviations use n - 1.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class PrecisionReport:
    """The section-3 figures, SI units (rad, N, N·m)."""

    n: int
    A_FD: float
    A_FM: float
    A_MX: float
    A_MY: float
    A_MZ: float
    R_FD_mean: float
    S_FD: float
    S_FM: float
    S_MX: float
    S_MY: float
    S_MZ: float
    mean_wrench: tuple[float, ...]
    expected_wrench: tuple[float, ...]

    @property
    def R_FD(self) -> float:
        """mean(theta_d) + 3 S_FD, rad."""
        return self.R_FD_mean + 3.0 * self.S_FD

    @property
    def R_FM(self) -> float:
        """Half-width 3 S_FM of the force-magnitude spread, N."""
        return 3.0 * self.S_FM

    @property
    def R_M(self) -> tuple[float, float, float]:
        """Half-widths 3 S_M of the torque spreads, N·m."""
        return (3.0 * self.S_MX, 3.0 * self.S_MY, 3.0 * self.S_MZ)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["R_FD"] = self.R_FD
        d["R_FM"] = self.R_FM
        d["R_MX"], d["R_MY"], d["R_MZ"] = self.R_M
        d["units"] = {"angles": "rad", "forces": "N", "torques": "N*m"}
        return d

    def table_lines(self, *, paper_units: bool = False) -> list[str]:
        """The accuracy and repeatability tables (paper units: N·mm torques)."""
        k, tu = (1e3, "N·mm") if paper_units else (1.0, "N·m")
        return [
            "accuracy",
            f"  A_FD  {self.A_FD:12.5f} rad",
            f"  A_FM  {self.A_FM:12.4f} N",
            f"  A_MX  {self.A_MX * k:12.4f} {tu}",
            f"  A_MY  {self.A_MY * k:12.4f} {tu}",
            f"  A_MZ  {self.A_MZ * k:12.4f} {tu}",
            "repeatability",
            f"  R_FD  {self.R_FD_mean:.5f} + 3 x {self.S_FD:.5f} rad",
            f"  R_FM  +- 3 x {self.S_FM:.4f} N",
            f"  R_MX  +- 3 x {self.S_MX * k:.4f} {tu}",
            f"  R_MY  +- 3 x {self.S_MY * k:.4f} {tu}",
            f"  R_MZ  +- 3 x {self.S_MZ * k:.4f} {tu}",
        ]


def _angle(u, v) -> np.ndarray:
    """Angle between vectors (rows), robust near 0 and pi; NaN for a zero vector."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    cross = np.linalg.norm(np.cross(u, v), axis=-1)
    dot = np.einsum("...i,...i->...", u, v)
    zero = (np.linalg.norm(u, axis=-1) == 0) | (np.linalg.norm(v, axis=-1) == 0)
    return np.where(zero, np.nan, np.arctan2(cross, dot))


def precision(measurements, expected) -> PrecisionReport:
    """Accuracy and repeatability of n measurements of one expected wrench.

    Args:
        measurements: Wrenches [Fx, Fy, Fz, Mx, My, Mz], shape (n, 6), n >= 2.
        expected: The expected wrench, shape (6,).

    Returns:
        The section-3 figures. Direction figures are NaN when the expected
        or mean force is zero (a direction is then undefined).
    """
    W = np.asarray(measurements, dtype=float)
    Wc = np.asarray(expected, dtype=float)
    if W.ndim != 2 or W.shape[1] != 6 or W.shape[0] < 2:
        raise ValueError(f"measurements must be (n, 6) with n >= 2, got {W.shape}")
    if Wc.shape != (6,):
        raise ValueError(f"expected must be (6,), got {Wc.shape}")
    if not (np.all(np.isfinite(W)) and np.all(np.isfinite(Wc))):
        raise ValueError("measurements and expected wrench must be finite")
    n = W.shape[0]
    F, M = W[:, :3], W[:, 3:]
    Fbar, Mbar = F.mean(axis=0), M.mean(axis=0)
    Fc, Mc = Wc[:3], Wc[3:]
    theta = _angle(F, Fbar)
    mag_dev = np.linalg.norm(F, axis=1) - np.linalg.norm(Fbar)
    S_M = M.std(axis=0, ddof=1)
    return PrecisionReport(
        n=n,
        A_FD=float(_angle(Fbar, Fc)),
        A_FM=float(np.linalg.norm(Fbar) - np.linalg.norm(Fc)),
        A_MX=float(Mbar[0] - Mc[0]),
        A_MY=float(Mbar[1] - Mc[1]),
        A_MZ=float(Mbar[2] - Mc[2]),
        R_FD_mean=float(np.mean(theta)),
        S_FD=float(np.std(theta, ddof=1)),
        S_FM=float(math.sqrt(np.sum(mag_dev**2) / (n - 1))),
        S_MX=float(S_M[0]),
        S_MY=float(S_M[1]),
        S_MZ=float(S_M[2]),
        mean_wrench=tuple(float(v) for v in np.concatenate([Fbar, Mbar])),
        expected_wrench=tuple(float(v) for v in Wc),
    )
