"""Gravity compensation of the moving rigid system (the paper's eq. 13-16).

Model: ``G f = F_ext + w [S_G; C x S_G]`` with ``S_G = R^T [0, 0, -1]``, the
weight ``w`` (N) and barycenter ``C`` (m, in P) of platform + fixtures +
component. Identification uses unloaded poses (F_ext = 0). Writing
``m = w C`` makes the model linear in ``x = [w, m]``:

    F_j = w S_Gj,        M_j = m x S_Gj = -[S_Gj]x m,

which is the paper's eq. 15 solved jointly with the force equations, by
weighted least squares (force and torque rows weighted by their own residual
scatter). With tilts of a few degrees ``S_G`` stays close to -z, so ``m_z``
(hence ``C_z``) enters only through the small tilt components and is much
less well determined than ``C_x, C_y``; the report shows by how much.

``model="extended"`` adds the legs' weight and the load-cell offsets
(``spft_drake.core.gravity_extended``): eight more linear parameters, fitted
the same way from the same unloaded poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from spft_drake.core import gravity_extended
from spft_drake.core.geometry import PlatformGeometry, read_yaml
from spft_drake.core.kinematics import rotation_matrix
from spft_drake.errors import SpftInputError
from spft_drake.fileio import atomic_write_text

MODEL_KINDS = ("paper", "extended")
#: Least spread (rad, RMS) of the gravity directions in P over the poses for
#: the barycenter to count as determined.
MIN_TILT_SPREAD = 1e-3


def gravity_direction(q) -> np.ndarray:
    """S_G = R^T [0, 0, -1] in P, shape (3,) or (n, 3)."""
    q = np.asarray(q, dtype=float)
    R = rotation_matrix(q[..., 3:])
    return -R[..., 2, :]


def weight_wrench(weight: float, barycenter, q) -> np.ndarray:
    """w [S_G; C x S_G]: a weight w (N) at barycenter C (m, in P) as a wrench at o1 in P, (6,) or (n, 6)."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        return np.array(weight_wrench_one(weight, barycenter, q.tolist()))
    # The closed form of weight_wrench_one on columns (the offline chain runs it on whole logs).
    b, c = q[..., 4], q[..., 5]
    cb = np.cos(b)
    sx, sy, sz = np.sin(b), -cb * np.sin(c), -cb * np.cos(c)
    cx, cy, cz = (float(v) for v in barycenter)
    w = float(weight)
    return w * np.stack([sx, sy, sz, cy * sz - cz * sy, cz * sx - cx * sz, cx * sy - cy * sx], axis=-1)


def weight_wrench_one(weight: float, barycenter, q) -> list[float]:
    """``weight_wrench`` at one pose q (6 floats), on plain floats: the per-sample path of 200 Hz loops."""
    # S_G = -R^T e_z = [sin b, -cos b sin c, -cos b cos c].
    sb, cb, sc, cc = math.sin(q[4]), math.cos(q[4]), math.sin(q[5]), math.cos(q[5])
    sx, sy, sz = sb, -cb * sc, -cb * cc
    cx, cy, cz = barycenter
    w = weight
    return [w * sx, w * sy, w * sz, w * (cy * sz - cz * sy), w * (cz * sx - cx * sz), w * (cx * sy - cy * sx)]


def model_wrench(weight: float, barycenter, q, *, geometry=None, leg_parameters=None, offsets=None) -> np.ndarray:
    """The unloaded ``G f`` a gravity model predicts at pose(s) q, at o1 in P: (6,) or (n, 6).

    The one compensation path: ``GravityModel.wrench`` (the offline chain,
    ``spft estimate``) and ``GravityCompensationSystem`` (the loop, through
    ``model_wrench_one``) both subtract this. ``w [S_G; C x S_G]`` (eq. 13),
    plus the extended model's legs and load-cell offsets
    (``gravity_extended.extended_wrench``) when ``leg_parameters`` or
    ``offsets`` are given and not all zero (then ``geometry`` is needed).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        return np.array(model_wrench_one(weight, barycenter, q.tolist(), geometry, leg_parameters, offsets))
    predicted = weight_wrench(weight, barycenter, q)
    legs, offsets = _extended_terms(leg_parameters, offsets, geometry)
    if legs is not None:
        predicted = predicted + gravity_extended.extended_wrench(geometry, q, legs, offsets)
    return predicted


def model_wrench_one(weight: float, barycenter, q, geometry=None, leg_parameters=None, offsets=None) -> list[float]:
    """``model_wrench`` at one pose q (6 floats), on plain floats: the per-sample path of the loop."""
    predicted = weight_wrench_one(weight, barycenter, q)
    legs, offsets = _extended_terms(leg_parameters, offsets, geometry)
    if legs is None:
        return predicted
    extended = gravity_extended._extended_wrench_one(geometry, q, legs, offsets)
    return [p + e for p, e in zip(predicted, extended, strict=True)]


def _extended_terms(leg_parameters, offsets, geometry):
    """(legs, offsets) of the extended model's terms, or (None, None) when they are all zero."""
    legs = (0.0, 0.0) if leg_parameters is None else leg_parameters
    offsets = (0.0,) * 6 if offsets is None else offsets
    if not (any(legs) or any(offsets)):
        return None, None
    if geometry is None:
        raise ValueError("the extended gravity model's terms need the platform geometry")
    return legs, offsets


@dataclass(frozen=True)
class GravityModel:
    """The gravity model of the moving rigid system: the paper's, or extended.

    Attributes:
        weight: w, N.
        barycenter: C in P, m.
        model: "paper" (eq. 13-16: w and C only) or "extended" (also the
            legs' weight and the load-cell offsets, see ``gravity_extended``).
        leg_parameters: [p_c (N·m), p_r (N)] of the legs; extended only.
        load_cell_offsets: o (6,), N, tension positive; extended only.
        geometry: The platform model the extended terms are computed on
            (needed by "extended", ignored by "paper").
    """

    weight: float
    barycenter: np.ndarray
    model: str = "paper"
    leg_parameters: np.ndarray | None = None
    load_cell_offsets: np.ndarray | None = None
    geometry: PlatformGeometry | None = None

    def __post_init__(self):
        if self.model not in MODEL_KINDS:
            raise ValueError(f"unknown gravity model {self.model!r}; accepted: {', '.join(MODEL_KINDS)}")
        if self.model == "extended":
            if self.geometry is None:
                raise ValueError("an extended gravity model needs the platform geometry")
            legs = np.zeros(2) if self.leg_parameters is None else np.asarray(self.leg_parameters, dtype=float)
            offsets = np.zeros(6) if self.load_cell_offsets is None else np.asarray(self.load_cell_offsets, float)
            if legs.shape != (2,) or offsets.shape != (6,):
                raise ValueError(f"leg_parameters must be (2,) and load_cell_offsets (6,), got {legs} and {offsets}")
            object.__setattr__(self, "leg_parameters", legs)
            object.__setattr__(self, "load_cell_offsets", offsets)

    def wrench(self, q) -> np.ndarray:
        """The unloaded ``G f`` this model predicts at pose(s) q, at o1 in P: (6,) or (n, 6).

        Paper: ``w [S_G; C x S_G]``; extended adds the legs' lateral forces
        and ``G(q) o``.
        """
        if self.model == "paper":
            return model_wrench(self.weight, self.barycenter, q)
        return model_wrench(
            self.weight,
            self.barycenter,
            q,
            geometry=self.geometry,
            leg_parameters=self.leg_parameters,
            offsets=self.load_cell_offsets,
        )

    def compensate(self, q, raw_wrench) -> np.ndarray:
        """F_ext = G f - (the model's unloaded G f) (eq. 13)."""
        return np.asarray(raw_wrench, dtype=float) - self.wrench(q)

    def parameters(self) -> np.ndarray:
        """x = [w, w C, p_c, p_r, o] (12,), zeros for what the paper model lacks."""
        x = np.zeros(gravity_extended.N_PARAMETERS)
        x[0], x[1:4] = self.weight, self.weight * np.asarray(self.barycenter, dtype=float)
        if self.model == "extended":
            x[4:6], x[6:] = self.leg_parameters, self.load_cell_offsets
        return x


@dataclass(frozen=True)
class GravityIdentification:
    """A gravity model with how well the data determined it.

    Attributes:
        model: The identified model.
        n_poses: Number of poses used.
        weight_std: Standard error of w, N.
        barycenter_std: Standard errors of C, m.
        residual_rms_force: RMS force residual over the poses, N.
        residual_rms_torque: RMS torque residual over the poses, N·m.
        condition_number: Of the column-normalised weighted design matrix.
        residuals: Per-pose residual wrenches, shape (n, 6).
        parameter_names: Names of the fitted parameters x (``gravity_extended.PARAMETER_NAMES``, the
            first four for the paper model).
        parameters: x, SI.
        parameter_std: Standard errors of x.
        prediction_std: Largest standard error of the predicted unloaded
            wrench over the calibration poses and the workspace box's corners:
            (force magnitude, N; largest torque component, N·m).
        collinear: Groups of parameters the poses cannot separate (each a
            tuple of names, the nearly dependent direction of the design).
    """

    model: GravityModel
    n_poses: int
    weight_std: float
    barycenter_std: np.ndarray
    residual_rms_force: float
    residual_rms_torque: float
    condition_number: float
    residuals: np.ndarray
    parameter_names: tuple = ()
    parameters: np.ndarray | None = None
    parameter_std: np.ndarray | None = None
    prediction_std: tuple = (math.nan, math.nan)
    collinear: tuple = ()

    def summary_lines(self) -> list[str]:
        """A short human-readable report."""
        C, sC = self.model.barycenter, self.barycenter_std
        lines = [
            f"gravity model ({self.model.model}) from {self.n_poses} poses",
            f"  w   = {self.model.weight:12.3f} N    +- {self.weight_std:.3g} N",
        ]
        for k, axis in enumerate("xyz"):
            lines.append(f"  C_{axis} = {C[k] * 1e3:12.3f} mm   +- {sC[k] * 1e3:.3g} mm")
        if self.model.model == "extended":
            p, sp = self.parameters, self.parameter_std
            lines.append(f"  legs: p_c = {p[4]:.3f} N·m +- {sp[4]:.3g}, p_r = {p[5]:.3f} N +- {sp[5]:.3g}")
            lines.append(
                "  load-cell offsets (N): "
                + ", ".join(f"{v:.2f} +- {e:.2g}" for v, e in zip(p[6:], sp[6:], strict=True))
            )
        weakest = int(np.argmax(sC))
        ratio = sC[weakest] / max(np.min(sC), 1e-300)
        lines.append(
            f"  residual rms: force {self.residual_rms_force:.3g} N, torque {self.residual_rms_torque:.3g} N·m;"
            f" condition {self.condition_number:.3g}"
        )
        lines.append(f"  C_{'xyz'[weakest]} is the least determined ({ratio:.1f}x the error of the best)")
        for group in self.collinear:
            lines.append(
                f"  nearly collinear, not separated by these poses: {', '.join(group)} (lumped: their sum"
                " effect is fitted, each alone is uncertain)"
            )
        force_std, torque_std = self.prediction_std
        if math.isfinite(force_std):
            lines.append(
                f"  predicted unloaded wrench over the workspace: +- {force_std:.3g} N, +- {torque_std:.3g} N·m"
                " (1 sigma, worst pose)"
            )
        return lines

    def to_dict(self) -> dict:
        data = {
            "model": self.model.model,
            "weight": self.model.weight,
            "barycenter": self.model.barycenter.tolist(),
        }
        identification = {
            "n_poses": self.n_poses,
            "standard_errors": {"weight": self.weight_std, "barycenter": self.barycenter_std.tolist()},
            "residual_rms": {"force": self.residual_rms_force, "torque": self.residual_rms_torque},
            "condition_number": self.condition_number,
        }
        if self.model.model == "extended":
            data["leg_parameters"] = self.model.leg_parameters.tolist()
            data["load_cell_offsets"] = self.model.load_cell_offsets.tolist()
            identification["standard_errors"]["leg_parameters"] = self.parameter_std[4:6].tolist()
            identification["standard_errors"]["load_cell_offsets"] = self.parameter_std[6:].tolist()
        if math.isfinite(self.prediction_std[0]):
            identification["prediction_std"] = {"force": self.prediction_std[0], "torque": self.prediction_std[1]}
        if self.collinear:
            identification["collinear"] = [list(group) for group in self.collinear]
        data["identification"] = identification
        return data


def design_matrix(S):
    """Rows of the linear model for x = [w, m_x, m_y, m_z], shape (n, 6, 4)."""
    n = S.shape[0]
    A = np.zeros((n, 6, 4))
    A[:, :3, 0] = S
    # m x S = -S x m = -[S]x m
    sx, sy, sz = S[:, 0], S[:, 1], S[:, 2]
    A[:, 3, 2], A[:, 3, 3] = sz, -sy
    A[:, 4, 1], A[:, 4, 3] = -sz, sx
    A[:, 5, 1], A[:, 5, 2] = sy, -sx
    return A


def _design(model: str, geometry, poses) -> np.ndarray:
    paper = design_matrix(gravity_direction(poses))
    return paper if model == "paper" else gravity_extended.design_matrix(geometry, poses, paper)


#: A singular direction of the scaled design below this fraction of the
#: largest singular value is reported as a collinear group.
COLLINEAR_RATIO = 1e-2


def identify_gravity(poses, wrenches, *, model: str = "paper", geometry=None) -> GravityIdentification:
    """Identify the gravity model from unloaded poses by weighted least squares (eq. 15).

    Args:
        poses: Platform poses, shape (n, 6), with at least two tilts; n >= 3
            (the extended model's 12 parameters then leave 6 degrees of freedom).
        wrenches: Measured G f at those poses (no external load), shape (n, 6).
        model: Which gravity model, one of ``MODEL_KINDS``.
        geometry: The platform model (PlatformGeometry); needed by
            "extended", and used by both to size the prediction error over
            the workspace box.

    Returns:
        The model with standard errors and residuals.

    Raises:
        ValueError: too few poses, non-finite data, or orientations that
            leave the barycenter undetermined.
    """
    poses, wrenches = _checked_data(poses, wrenches, model, geometry)
    n = poses.shape[0]
    k = 4 if model == "paper" else gravity_extended.N_PARAMETERS
    A = _design(model, geometry, poses).reshape(-1, k)
    b = wrenches.reshape(-1)
    # First pass with unit weights to size the residual scatter of each of the
    # six wrench components (their noise differs: through G, Fz is noisier
    # than Fx, Fy), then the fit weighted by them. The floor keeps a
    # noiseless fit well posed.
    x, _, _, _ = _weighted_lstsq(A, b, n, np.ones(6))
    r = (b - A @ x).reshape(n, 6)
    sigma = np.sqrt(np.sum(r**2, axis=0) / max(n - k / 6, 1.0))
    sigma = np.maximum(sigma, 1e-9 * max(1.0, float(np.abs(wrenches).max())))
    x, Aw, bw, scale = _weighted_lstsq(A, b, n, sigma)
    _, singular, Vt = np.linalg.svd(Aw / scale, full_matrices=False)
    cond = float(singular[0] / singular[-1]) if singular[-1] > 0 else math.inf
    if not math.isfinite(cond) or cond > 1e8:
        raise ValueError("the poses do not determine the barycenter: use poses with different tilts")
    w, m = x[0], x[1:4]
    if not w > 0:
        raise ValueError(f"identified weight {w:.6g} N is not positive: is the data unloaded and tension-positive?")
    # Covariance of x from the weighted residual (chi^2 / dof), then the delta
    # method for C = m / w.
    r_w = bw - Aw @ x
    dof = max(6 * n - k, 1)
    s2 = float(r_w @ r_w) / dof
    cov = s2 * np.linalg.inv(Aw.T @ Aw)
    C = m / w
    Jc = np.hstack([-(m / w**2)[:, None], np.eye(3) / w, np.zeros((3, k - 4))])
    cov_C = Jc @ cov @ Jc.T
    names = gravity_extended.PARAMETER_NAMES[:k]
    if model == "paper":
        identified = GravityModel(weight=float(w), barycenter=C)
    else:
        identified = GravityModel(
            weight=float(w),
            barycenter=C,
            model="extended",
            leg_parameters=x[4:6].copy(),
            load_cell_offsets=x[6:].copy(),
            geometry=geometry,
        )
    collinear = tuple(
        tuple(names[j] for j in np.flatnonzero(np.abs(v) > 0.3))
        for s_k, v in zip(singular, Vt, strict=True)
        if s_k < COLLINEAR_RATIO * singular[0]
    )
    prediction_std = _prediction_std(model, geometry, poses, cov)
    residuals = wrenches - identified.wrench(poses)
    return GravityIdentification(
        model=identified,
        n_poses=n,
        weight_std=float(math.sqrt(cov[0, 0])),
        barycenter_std=np.sqrt(np.diag(cov_C)),
        residual_rms_force=float(np.sqrt(np.mean(residuals[:, :3] ** 2))),
        residual_rms_torque=float(np.sqrt(np.mean(residuals[:, 3:] ** 2))),
        condition_number=cond,
        residuals=residuals,
        parameter_names=names,
        parameters=x.copy(),
        parameter_std=np.sqrt(np.diag(cov)),
        prediction_std=prediction_std,
        collinear=collinear,
    )


def _checked_data(poses, wrenches, model: str, geometry) -> tuple[np.ndarray, np.ndarray]:
    """The poses and wrenches as float arrays, once they can identify the model; else ValueError saying why."""
    if model not in MODEL_KINDS:
        raise ValueError(f"unknown gravity model {model!r}; accepted: {', '.join(MODEL_KINDS)}")
    if model == "extended" and geometry is None:
        raise ValueError("the extended gravity model needs the platform geometry")
    poses = np.asarray(poses, dtype=float)
    wrenches = np.asarray(wrenches, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 6 or wrenches.shape != poses.shape:
        raise ValueError(f"poses and wrenches must both be (n, 6), got {poses.shape} and {wrenches.shape}")
    n = poses.shape[0]
    if n < 3:
        raise ValueError(f"need at least 3 poses to identify the {model} gravity model, got {n}")
    if not (np.all(np.isfinite(poses)) and np.all(np.isfinite(wrenches))):
        raise ValueError("poses and wrenches must be finite")
    S = gravity_direction(poses)
    # The barycenter (m = w C) is seen only through how S_G changes between
    # poses: the component of m along a fixed S_G never shows in m x S_G. With
    # too little spread of the gravity directions nothing determines it, and
    # column scaling would hide that from a condition number, so test it here.
    # (Two distinct directions suffice: tilting about one axis determines m.)
    spread = float(np.linalg.svd(S - S.mean(axis=0), compute_uv=False)[0]) / math.sqrt(n)
    if spread < MIN_TILT_SPREAD:
        raise ValueError(
            "the poses do not determine the barycenter: use poses with different tilts"
            f" (their gravity directions spread by {spread:.2g} rad RMS, need {MIN_TILT_SPREAD:g})"
        )
    return poses, wrenches


def _weighted_lstsq(A, b, n: int, sigma):
    """Least squares of A x = b, each pose's six rows weighted by 1 / sigma, columns scaled to unit norm.

    Returns (x, the weighted A, the weighted b, the column scales).
    """
    weights = np.tile(1.0 / sigma, n)
    Aw, bw = A * weights[:, None], b * weights
    scale = np.linalg.norm(Aw, axis=0)
    scale[scale == 0] = 1.0  # an unobservable column; caught by the condition check
    x_s, *_ = np.linalg.lstsq(Aw / scale, bw, rcond=None)
    return x_s / scale, Aw, bw, scale


def _prediction_std(model: str, geometry, poses, cov) -> tuple[float, float]:
    """Largest standard error of the predicted unloaded wrench over the poses and the workspace box's corners.

    (Force magnitude, N; largest torque component, N·m); the corners only when the geometry is known.
    """
    check = poses
    if geometry is not None:
        lo, hi = geometry.pose_bounds()
        corners = np.array([[(lo, hi)[(c >> j) & 1][j] for j in range(6)] for c in range(64)])
        check = np.vstack([poses, corners])
    rows = _design(model, geometry, check)  # (m, 6, k)
    pred_cov = np.einsum("nik,kl,njl->nij", rows, cov, rows)
    force_std = np.sqrt(np.trace(pred_cov[:, :3, :3], axis1=1, axis2=2))
    torque_std = np.sqrt(np.diagonal(pred_cov[:, 3:, 3:], axis1=1, axis2=2))
    return float(force_std.max()), float(torque_std.max())


def save_calibration(path: Path, identification: GravityIdentification | GravityModel) -> None:
    """Write a calibration YAML file (atomically)."""
    if isinstance(identification, GravityModel):
        model = identification
        data = {"model": model.model, "weight": model.weight, "barycenter": model.barycenter.tolist()}
        if model.model == "extended":
            data["leg_parameters"] = model.leg_parameters.tolist()
            data["load_cell_offsets"] = model.load_cell_offsets.tolist()
    else:
        data = identification.to_dict()
    header = (
        "# spft_drake gravity calibration (SI: weight in N, barycenter in m in the platform frame P;"
        " extended: leg_parameters [p_c N·m, p_r N], load_cell_offsets N)\n"
    )
    atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def _numbers(data: dict, key: str, size: int, limit: float, unit: str, path: Path) -> np.ndarray:
    if key not in data:
        raise SpftInputError("missing", path=path, field=key)
    try:
        values = np.array(data[key], dtype=float)
    except (TypeError, ValueError):
        raise SpftInputError(f"expected {size} numbers ({unit}), got {data[key]!r}", path=path, field=key) from None
    if values.shape != (size,) or not np.all(np.isfinite(values)) or np.any(np.abs(values) > limit):
        raise SpftInputError(
            f"expected {size} finite numbers in [-{limit:g}, {limit:g}] {unit}, got {data[key]!r}", path=path, field=key
        )
    return values


def load_calibration(path: Path, geometry: PlatformGeometry | None = None) -> GravityModel:
    """Read a calibration YAML file written by ``save_calibration`` (or by hand).

    Args:
        path: The file.
        geometry: The platform model; needed to read an "extended" model.

    Raises:
        SpftInputError: naming the file and field when it does not parse or a
            value is missing or out of range, or when an extended model is
            read without a geometry.
    """
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise SpftInputError("expected a mapping with 'model', 'weight' and 'barycenter'", path=path)
    model = data.get("model", "paper")
    if model not in MODEL_KINDS:
        raise SpftInputError(f"unknown model {model!r}; accepted: {', '.join(MODEL_KINDS)}", path=path, field="model")
    if "weight" not in data:
        raise SpftInputError("missing", path=path, field="weight")
    w = data["weight"]
    if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or not 0 < w <= 1e7:
        raise SpftInputError(f"{w!r} is outside the accepted range (0, 1e7] N", path=path, field="weight")
    C = _numbers(data, "barycenter", 3, 100.0, "m", path)
    if model == "paper":
        return GravityModel(weight=float(w), barycenter=C, model=model)
    if geometry is None:
        raise SpftInputError("an extended gravity model needs the platform model to be read with", path=path)
    return GravityModel(
        weight=float(w),
        barycenter=C,
        model=model,
        leg_parameters=_numbers(data, "leg_parameters", 2, 1e6, "N·m, N", path),
        load_cell_offsets=_numbers(data, "load_cell_offsets", 6, 1e6, "N", path),
        geometry=geometry,
    )
