"""Is a platform file a usable machine? Reach, conditioning, leg clearance and joint angles over its workspace.

``check_platform`` evaluates a ``PlatformGeometry`` at the 64 corners of its
workspace box, the home pose and a seeded uniform sample of the interior
(all at once, as (n, 6) batches) and reports, each with the pose where it is
worst:

- the limb length range the workspace needs against the stroke;
- the smallest singular value of dl/dq (how near the workspace comes to a
  singularity, where forward kinematics loses accuracy);
- the largest cond(G) (how much the wrench estimate amplifies load-cell error);
- the smallest distance between two legs' axes (segment B_i -> A_i against
  segment B_j -> A_j) against the legs' diameter;
- the largest angle of a universal joint (at the base) and of a ball joint (at
  the platform) from its direction at the home pose. The multibody model
  (``spft_drake.multibody.sdf_model.leg_rotations``) puts each universal
  joint's frame z along its leg at the home pose, so the first is the joint's
  deflection from its centred position.

Each failed criterion names the platform-file field to change and the
accepted range. No Drake import.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from spft_drake.core.geometry import PlatformGeometry
from spft_drake.core.kinematics import leg_vectors, length_jacobian
from spft_drake.core.wrench import screw_matrix

#: Floor on the smallest singular value of dl/dq (m per m and m per rad, the
#: columns as they are). Forward kinematics turns a length error r into a pose
#: error of at most sqrt(6) ``|r|_inf`` / sigma_min (spft_drake.core.kinematics),
#: so at 0.05 the 0.05 mm encoder resolution becomes up to 2.4 mm (or mrad) of
#: pose error, 50 times the resolution: near a singularity. The reference
#: platform has 0.52 (ten times the floor).
SIGMA_MIN_FLOOR = 0.05
#: Ceiling on cond(G) (eq. 12): the wrench estimate's relative error can be up
#: to cond(G) times the limb forces' relative error, and the gravity model is
#: fitted through G. The reference platform stays at 3.5-4.13; above 50 a
#: 0.1 % load-cell error may become 5 % of the wrench.
COND_G_CEILING = 50.0
#: Largest deflection of a universal joint from its centred (home) direction,
#: deg. Cardan joints are commonly rated for 30-45 deg of working angle, and
#: the multibody model's universal joint (x then y) locks at 90 deg.
U_JOINT_ANGLE_LIMIT_DEG = 40.0
#: Two legs must stay apart by more than this many leg diameters, axis to axis:
#: the legs are modelled as cylinders of the multibody data's
#: ``leg.cylinder_radius`` (the thicker part) along the whole axis, so less
#: than one diameter means they touch somewhere in the workspace.
LEG_CLEARANCE_DIAMETERS = 1.0

#: Leg pairs (i < j), 0-based, in the order of ``pose_figures``' leg distances.
PAIRS = np.array(list(itertools.combinations(range(6), 2)))


def workspace_poses(geometry: PlatformGeometry, n_interior: int, seed: int) -> np.ndarray:
    """The poses checked: the 64 corners of the workspace box, the home pose, then n_interior uniform samples.

    Shape (64 + 1 + n_interior, 6); the samples come from ``np.random.default_rng(seed)``.
    """
    home = geometry.home_pose
    half = geometry.workspace.half_widths
    corners = home + np.array(list(itertools.product((-1.0, 1.0), repeat=6))) * half
    interior = geometry.sample_workspace(int(n_interior), np.random.default_rng(seed))
    return np.vstack([corners, home[None, :], interior])


def segment_distances(p1, q1, p2, q2):
    """Shortest distance between segments p1-q1 and p2-q2, batched over leading axes.

    Returns (distance, s, t): the closest points are p1 + s (q1 - p1) and
    p2 + t (q2 - p2), s and t in [0, 1] (Ericson, Real-Time Collision
    Detection, 5.1.9). Segments must have non-zero length.
    """
    d1, d2 = q1 - p1, q2 - p2
    r = p1 - p2
    a = np.einsum("...k,...k->...", d1, d1)
    e = np.einsum("...k,...k->...", d2, d2)
    f = np.einsum("...k,...k->...", d2, r)
    c = np.einsum("...k,...k->...", d1, r)
    b = np.einsum("...k,...k->...", d1, d2)
    denom = a * e - b * b
    parallel = denom <= 1e-12 * a * e
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(parallel, 0.0, np.clip((b * f - c * e) / np.where(parallel, 1.0, denom), 0.0, 1.0))
        t = (b * s + f) / e
        s = np.where(t < 0.0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1.0, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    gap = (p1 + s[..., None] * d1) - (p2 + t[..., None] * d2)
    return np.sqrt(np.einsum("...k,...k->...", gap, gap)), s, t


def _angles_between(u, v):
    """Angle (rad) between unit vectors along the last axis, accurate near 0."""
    cross = np.cross(u, v)
    return np.arctan2(np.sqrt(np.einsum("...k,...k->...", cross, cross)), np.einsum("...k,...k->...", u, v))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def format_pose(geometry: PlatformGeometry, q) -> str:
    """A pose as its offset from home: translation in mm, angles in deg."""
    return _format_offset(np.asarray(q, dtype=float) - geometry.home_pose)


def _format_offset(dq) -> str:
    t = ", ".join(f"{v * 1e3:+.1f}" for v in dq[:3])
    a = ", ".join(f"{math.degrees(v):+.2f}" for v in dq[3:])
    return f"[{t}] mm, [{a}] deg from home"


@dataclass(frozen=True)
class CheckFailure:
    """One failed criterion: the platform-file field to change and why, with the accepted range."""

    field: str
    message: str

    def line(self, path: str) -> str:
        """``FILE: field 'X': message``."""
        return f"{path}: field '{self.field}': {self.message}"


@dataclass(frozen=True)
class PlatformCheck:
    """The figures of ``check_platform``; every pose is absolute, SI units (rad), in B.

    Attributes:
        name, source: The platform's name and file.
        leg_radius: Leg radius the clearance is judged against, m.
        n_poses, n_interior, seed: Poses checked (64 corners + home + n_interior samples) and the samples' seed.
        limb_range: Shortest and longest limb length needed over the poses, m.
        limb_range_legs: The legs (1-based) that need them.
        limb_range_poses: The poses where they are needed.
        stroke: The stroke limits, m.
        poses_outside_stroke: How many poses need a length outside the stroke.
        tightest_stroke_margin: min over poses and legs of the distance to the nearer stroke limit, m
            (negative: outside), and ``tightest_stroke_pose`` where.
        sigma_min: Smallest singular value of dl/dq, and ``sigma_min_pose``.
        cond_max: Largest cond(G), and ``cond_max_pose``.
        leg_distance_min: Smallest axis-to-axis distance between two legs, m; ``leg_distance_legs``
            (1-based), ``leg_distance_pose``, and ``leg_distance_end``: where along the legs ("platform" or
            "base": near that end; "middle"; "crossing": the axes meet inside both legs).
        u_joint_angle_max_deg: Largest universal-joint deflection from home, deg; ``u_joint_leg``, ``u_joint_pose``.
        ball_joint_angle_max_deg: Largest ball-joint angle (leg direction in P against home), deg, reported
            with no limit; ``ball_joint_leg``, ``ball_joint_pose``.
        failures: The failed criteria (empty: passed).
    """

    name: str
    source: str
    leg_radius: float
    n_poses: int
    n_interior: int
    seed: int
    limb_range: tuple[float, float]
    limb_range_legs: tuple[int, int]
    limb_range_poses: tuple[np.ndarray, np.ndarray]
    stroke: tuple[float, float]
    poses_outside_stroke: int
    tightest_stroke_margin: float
    tightest_stroke_pose: np.ndarray
    sigma_min: float
    sigma_min_pose: np.ndarray
    cond_max: float
    cond_max_pose: np.ndarray
    leg_distance_min: float
    leg_distance_legs: tuple[int, int]
    leg_distance_pose: np.ndarray
    leg_distance_end: str
    u_joint_angle_max_deg: float
    u_joint_leg: int
    u_joint_pose: np.ndarray
    ball_joint_angle_max_deg: float
    ball_joint_leg: int
    ball_joint_pose: np.ndarray
    failures: tuple[CheckFailure, ...]
    home_pose: np.ndarray

    @property
    def passed(self) -> bool:
        """True when every criterion holds."""
        return not self.failures

    @property
    def leg_diameter(self) -> float:
        return 2.0 * self.leg_radius

    def _pose(self, q) -> str:
        return _format_offset(np.asarray(q, dtype=float) - self.home_pose)

    def summary_line(self) -> str:
        """One line: verdict and the headline figures."""
        lo, hi = self.limb_range
        fields = ", ".join(dict.fromkeys(f.field for f in self.failures))
        verdict = "passed" if self.passed else f"FAILED ({fields})"
        return (
            f"check {verdict}: limbs {lo:.4f}-{hi:.4f} m in stroke {self.stroke[0]:g}-{self.stroke[1]:g} m,"
            f" sigma_min(dl/dq) {self.sigma_min:.3f}, cond(G) <= {self.cond_max:.2f},"
            f" leg clearance {self.leg_distance_min * 1e3:.1f} mm vs {self.leg_diameter * 1e3:.1f} mm diameter,"
            f" U-joint <= {self.u_joint_angle_max_deg:.1f} deg"
        )

    def lines(self) -> list[str]:
        """The report as text lines."""
        lo, hi = self.limb_range
        smin, smax = self.stroke
        stroke_ok = self.poses_outside_stroke == 0
        sig_ok = self.sigma_min > SIGMA_MIN_FLOOR
        cond_ok = self.cond_max < COND_G_CEILING
        dist_ok = self.leg_distance_min > LEG_CLEARANCE_DIAMETERS * self.leg_diameter
        u_ok = self.u_joint_angle_max_deg < U_JOINT_ANGLE_LIMIT_DEG

        def ok(flag):
            return "ok" if flag else "FAIL"

        i, j = self.leg_distance_legs
        out = [
            f"{self.name} ({self.source}): {'PASSED' if self.passed else 'FAILED'}; {self.n_poses} poses"
            f" (64 workspace corners, home, {self.n_interior} interior samples, seed {self.seed})",
            f"  limb lengths      {lo:.4f} .. {hi:.4f} m needed (legs {self.limb_range_legs[0]}"
            f" / {self.limb_range_legs[1]}); stroke {smin:g} .. {smax:g} m:"
            f" {ok(stroke_ok)}; {self.poses_outside_stroke} poses outside;"
            f" tightest margin {self.tightest_stroke_margin * 1e3:+.1f} mm at {self._pose(self.tightest_stroke_pose)}",
            f"  sigma_min(dl/dq)  {self.sigma_min:.4f} (floor {SIGMA_MIN_FLOOR:g}): {ok(sig_ok)};"
            f" at {self._pose(self.sigma_min_pose)}",
            f"  cond(G)           max {self.cond_max:.3f} (ceiling {COND_G_CEILING:g}): {ok(cond_ok)};"
            f" at {self._pose(self.cond_max_pose)}",
            f"  leg clearance     {self.leg_distance_min * 1e3:.1f} mm axis to axis, legs {i} and {j}"
            f" {_where_text(self.leg_distance_end)} (leg diameter {self.leg_diameter * 1e3:.1f} mm): {ok(dist_ok)};"
            f" at {self._pose(self.leg_distance_pose)}",
            f"  U-joint angle     max {self.u_joint_angle_max_deg:.2f} deg, leg {self.u_joint_leg}"
            f" (limit {U_JOINT_ANGLE_LIMIT_DEG:g} deg): {ok(u_ok)}; at {self._pose(self.u_joint_pose)}",
            f"  ball-joint angle  max {self.ball_joint_angle_max_deg:.2f} deg, leg {self.ball_joint_leg}"
            f" (reported, no limit); at {self._pose(self.ball_joint_pose)}",
        ]
        for f in self.failures:
            out.append(f"  FAIL {f.field}: {f.message}")
        return out

    def to_dict(self) -> dict:
        """A JSON-ready report (SI units, angles of poses in rad; figures named with their units)."""

        def pose(q):
            return {"pose": np.asarray(q).tolist(), "offset_from_home": (np.asarray(q) - self.home_pose).tolist()}

        return {
            "name": self.name,
            "source": self.source,
            "passed": self.passed,
            "poses_checked": {"total": self.n_poses, "corners": 64, "home": 1, "interior": self.n_interior},
            "seed": self.seed,
            "pose_order": ["x", "y", "z", "alpha", "beta", "gamma"],
            "limb_lengths": {
                "needed_min": self.limb_range[0],
                "needed_max": self.limb_range[1],
                "needed_min_leg": self.limb_range_legs[0],
                "needed_max_leg": self.limb_range_legs[1],
                "needed_min_at": pose(self.limb_range_poses[0]),
                "needed_max_at": pose(self.limb_range_poses[1]),
                "stroke_min": self.stroke[0],
                "stroke_max": self.stroke[1],
                "poses_outside_stroke": self.poses_outside_stroke,
                "tightest_margin": self.tightest_stroke_margin,
                "tightest_at": pose(self.tightest_stroke_pose),
            },
            "sigma_min_length_jacobian": {
                "min": self.sigma_min,
                "floor": SIGMA_MIN_FLOOR,
                "at": pose(self.sigma_min_pose),
            },
            "cond_G": {"max": self.cond_max, "ceiling": COND_G_CEILING, "at": pose(self.cond_max_pose)},
            "leg_clearance": {
                "min_axis_distance": self.leg_distance_min,
                "leg_radius": self.leg_radius,
                "leg_diameter": self.leg_diameter,
                "required_above": LEG_CLEARANCE_DIAMETERS * self.leg_diameter,
                "legs": list(self.leg_distance_legs),
                "nearer_end": self.leg_distance_end,
                "at": pose(self.leg_distance_pose),
            },
            "u_joint_angle_deg": {
                "max": self.u_joint_angle_max_deg,
                "limit": U_JOINT_ANGLE_LIMIT_DEG,
                "leg": self.u_joint_leg,
                "at": pose(self.u_joint_pose),
            },
            "ball_joint_angle_deg": {
                "max": self.ball_joint_angle_max_deg,
                "limit": None,
                "leg": self.ball_joint_leg,
                "at": pose(self.ball_joint_pose),
            },
            "failures": [{"field": f.field, "message": f.message} for f in self.failures],
            "units": "SI (m, rad); *_deg in degrees",
        }


def _u_joint_angles(geometry: PlatformGeometry, L):
    """Universal-joint angles (rad), (n, 6): leg direction in B against its home direction."""
    home = _unit(geometry.A + geometry.home_pose[:3] - geometry.B)
    return _angles_between(_unit(L), home)


def pose_figures(geometry: PlatformGeometry, q) -> dict[str, np.ndarray]:
    """Per-pose figures of a batch of poses q (n, 6); every leg must have a non-zero length.

    Returns arrays over the poses: ``lengths`` (n, 6), ``sigma_min`` (n,) of dl/dq, ``cond`` (n,) of G,
    ``leg_distance`` (n, 15) axis-to-axis over the leg pairs ``PAIRS`` with the closest points' segment
    parameters ``s`` and ``t`` (0 at the base joint, 1 at the platform joint), ``u_joint`` and
    ``ball_joint`` (n, 6) angles from home, rad.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    L, _, R = leg_vectors(geometry, q)
    sv_J = np.linalg.svd(length_jacobian(geometry, q), compute_uv=False)
    sv_G = np.linalg.svd(screw_matrix(geometry, q), compute_uv=False)
    with np.errstate(divide="ignore"):
        cond = sv_G[:, 0] / sv_G[:, -1]
    tips = geometry.B + L  # A_i in B
    i, j = PAIRS[:, 0], PAIRS[:, 1]
    dist, s, t = segment_distances(geometry.B[i], tips[:, i], geometry.B[j], tips[:, j])
    home = _unit(geometry.A + geometry.home_pose[:3] - geometry.B)  # home leg directions, in B and in P
    n = _unit(L)
    S = np.einsum("nki,nlk->nli", R, n)  # leg directions in P: R^T n_i
    return {
        "lengths": np.linalg.norm(L, axis=-1),
        "sigma_min": sv_J[:, -1],
        "cond": cond,
        "leg_distance": dist,
        "s": s,
        "t": t,
        "u_joint": _angles_between(n, home),
        "ball_joint": _angles_between(S, home),
    }


def _where_text(end: str) -> str:
    return {"middle": "in the middle", "crossing": "crossing each other"}.get(end, f"near the {end}")


#: Two leg axes closer than this (m) with both closest points inside the legs cross each other.
_CROSSING_DISTANCE = 1e-3


def _where_along(s: float, t: float, distance: float) -> str:
    """Where two legs come closest: "crossing" (axes meet inside both legs), "base" or "platform" (both
    closest points in that third of their legs) or "middle"."""
    if distance < _CROSSING_DISTANCE and 0.02 < s < 0.98 and 0.02 < t < 0.98:
        return "crossing"
    if s > 2 / 3 and t > 2 / 3:
        return "platform"
    if s < 1 / 3 and t < 1 / 3:
        return "base"
    return "middle"


def _workspace_part(geometry: PlatformGeometry, metric) -> str:
    """Which workspace field drives a figure: metric(pose_figures) -> badness, over the corners of each part alone."""
    home = geometry.home_pose
    half = geometry.workspace.half_widths
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    zeros = np.zeros((8, 3))
    translation = pose_figures(geometry, home + np.hstack([signs, zeros]) * half)
    rotation = pose_figures(geometry, home + np.hstack([zeros, signs]) * half)
    return "workspace.translation" if metric(translation) >= metric(rotation) else "workspace.rotation_deg"


def check_platform(
    geometry: PlatformGeometry, *, leg_radius: float, n_interior: int = 2000, seed: int = 0
) -> PlatformCheck:
    """Check a platform over its workspace (see the module docstring for what and why).

    Args:
        geometry: The platform (``load_platform``).
        leg_radius: Radius of the legs, m (the multibody data's ``leg.cylinder_radius``).
        n_interior: Uniform samples of the workspace box besides its corners and the home pose.
        seed: Seed of those samples.

    Returns:
        The figures and the failed criteria.
    """
    if not (isinstance(leg_radius, (int, float)) and math.isfinite(leg_radius) and leg_radius > 0):
        raise ValueError(f"leg_radius must be a positive number of metres, got {leg_radius!r}")
    if int(n_interior) < 0:
        raise ValueError(f"n_interior must be >= 0, got {n_interior!r}")
    q = workspace_poses(geometry, n_interior, seed)
    L, _, _ = leg_vectors(geometry, q)
    lengths = np.linalg.norm(L, axis=-1)
    smin, smax = geometry.stroke.min_length, geometry.stroke.max_length
    # A zero-length leg has no direction: such a pose fails the stroke (min_length > 0) and is
    # left out of the other figures.
    valid = np.all(lengths > 1e-9, axis=1)
    qv = q[valid]

    k_lo, k_hi = (
        np.unravel_index(np.argmin(lengths), lengths.shape),
        np.unravel_index(np.argmax(lengths), lengths.shape),
    )
    margin = np.minimum(lengths - smin, smax - lengths).min(axis=1)
    outside = int(np.count_nonzero(margin < 0))
    k_margin = int(np.argmin(margin))

    pf = pose_figures(geometry, qv)
    k_sig = int(np.argmin(pf["sigma_min"]))
    k_cond = int(np.argmax(pf["cond"]))
    dist = pf["leg_distance"]
    k_d, k_pair = np.unravel_index(np.argmin(dist), dist.shape)
    nearer_end = _where_along(pf["s"][k_d, k_pair], pf["t"][k_d, k_pair], dist[k_d, k_pair])
    i, j = PAIRS[:, 0], PAIRS[:, 1]
    u_ang, b_ang = pf["u_joint"], pf["ball_joint"]
    k_u, leg_u = np.unravel_index(np.argmax(u_ang), u_ang.shape)
    k_b, leg_b = np.unravel_index(np.argmax(b_ang), b_ang.shape)

    figures = dict(
        limb_range=(float(lengths[k_lo]), float(lengths[k_hi])),
        limb_range_legs=(int(k_lo[1]) + 1, int(k_hi[1]) + 1),
        limb_range_poses=(q[k_lo[0]].copy(), q[k_hi[0]].copy()),
        stroke=(smin, smax),
        poses_outside_stroke=outside,
        tightest_stroke_margin=float(margin[k_margin]),
        tightest_stroke_pose=q[k_margin].copy(),
        sigma_min=float(pf["sigma_min"][k_sig]),
        sigma_min_pose=qv[k_sig].copy(),
        cond_max=float(pf["cond"][k_cond]),
        cond_max_pose=qv[k_cond].copy(),
        leg_distance_min=float(dist[k_d, k_pair]),
        leg_distance_legs=(int(i[k_pair]) + 1, int(j[k_pair]) + 1),
        leg_distance_pose=qv[k_d].copy(),
        leg_distance_end=nearer_end,
        u_joint_angle_max_deg=math.degrees(float(u_ang[k_u, leg_u])),
        u_joint_leg=int(leg_u) + 1,
        u_joint_pose=qv[k_u].copy(),
        ball_joint_angle_max_deg=math.degrees(float(b_ang[k_b, leg_b])),
        ball_joint_leg=int(leg_b) + 1,
        ball_joint_pose=qv[k_b].copy(),
    )
    failures = _failures(geometry, figures, leg_radius)
    return PlatformCheck(
        name=geometry.name,
        source=geometry.source,
        leg_radius=float(leg_radius),
        n_poses=int(q.shape[0]),
        n_interior=int(n_interior),
        seed=int(seed),
        failures=tuple(failures),
        home_pose=geometry.home_pose,
        **figures,
    )


def _failures(geometry: PlatformGeometry, f: dict, leg_radius: float) -> list[CheckFailure]:
    """The failed criteria, each naming the field to change.

    A criterion that already fails at the home pose names the joint layout
    (``platform_joints`` / ``base_joints``); one that only fails away from
    home names the part of the workspace (translation or rotation, whichever
    alone makes the figure worse at its corners) that takes the platform there.
    """
    home = pose_figures(geometry, geometry.home_pose)
    found = [
        *_stroke_failures(geometry, f),
        _sigma_failure(geometry, f, home),
        _cond_failure(geometry, f, home),
        _clearance_failure(geometry, f, home, leg_radius),
        _u_joint_failure(geometry, f),
    ]
    return [failure for failure in found if failure is not None]


def _layout_hint(at_home: bool) -> str:
    """What to change for a conditioning criterion: the joint layout when home already fails, else the workspace."""
    return " (spread the joints: platform_joints, base_joints)" if at_home else " (a smaller workspace)"


def _stroke_failures(geometry: PlatformGeometry, f: dict) -> list[CheckFailure]:
    """The stroke criteria: the longest and shortest limb lengths needed, and the travel between them."""
    out = []
    lo, hi = f["limb_range"]
    smin, smax = f["stroke"]
    leg_lo, leg_hi = f["limb_range_legs"]
    if hi > smax:
        out.append(
            CheckFailure(
                "stroke.max_length",
                f"the workspace needs limb lengths up to {hi:.4f} m (leg {leg_hi} at"
                f" {format_pose(geometry, f['limb_range_poses'][1])}), above the stroke's {smax:g} m;"
                f" accepted: stroke.max_length >= {hi:.4f} m, or a smaller workspace",
            )
        )
    if lo < smin:
        out.append(
            CheckFailure(
                "stroke.min_length",
                f"the workspace needs limb lengths down to {lo:.4f} m (leg {leg_lo} at"
                f" {format_pose(geometry, f['limb_range_poses'][0])}), below the stroke's {smin:g} m;"
                f" accepted: stroke.min_length <= {lo:.4f} m, or a smaller workspace",
            )
        )
    if hi - lo > smax - smin:
        part = _workspace_part(geometry, lambda pf: float(pf["lengths"].max() - pf["lengths"].min()))
        out.append(
            CheckFailure(
                part,
                f"the workspace needs a limb travel of {hi - lo:.4f} m and the stroke gives {smax - smin:.4f} m,"
                f" wherever its limits are placed; accepted: a workspace needing at most {smax - smin:.4f} m of"
                f" travel (the {part.split('.')[1].split('_')[0]} half-widths drive it), or a longer stroke",
            )
        )
    return out


def _sigma_failure(geometry: PlatformGeometry, f: dict, home: dict) -> CheckFailure | None:
    """The singularity criterion: the smallest singular value of dl/dq against its floor."""
    if f["sigma_min"] > SIGMA_MIN_FLOOR:
        return None
    at_home = not home["sigma_min"][0] > SIGMA_MIN_FLOOR
    field = "platform_joints" if at_home else _workspace_part(geometry, lambda pf: -float(pf["sigma_min"].min()))
    return CheckFailure(
        field,
        f"the smallest singular value of dl/dq is {f['sigma_min']:.4f} at"
        f" {format_pose(geometry, f['sigma_min_pose'])} ({home['sigma_min'][0]:.4f} at home): near a"
        f" singularity; accepted: above {SIGMA_MIN_FLOOR:g} everywhere in the workspace" + _layout_hint(at_home),
    )


def _cond_failure(geometry: PlatformGeometry, f: dict, home: dict) -> CheckFailure | None:
    """The conditioning criterion: the largest cond(G) against its ceiling."""
    if f["cond_max"] < COND_G_CEILING:
        return None
    at_home = not home["cond"][0] < COND_G_CEILING
    field = "platform_joints" if at_home else _workspace_part(geometry, lambda pf: float(pf["cond"].max()))
    return CheckFailure(
        field,
        f"cond(G) reaches {f['cond_max']:.2f} at {format_pose(geometry, f['cond_max_pose'])}"
        f" ({home['cond'][0]:.2f} at home); accepted: below {COND_G_CEILING:g} everywhere in the"
        " workspace" + _layout_hint(at_home),
    )


def _clearance_failure(geometry: PlatformGeometry, f: dict, home: dict, leg_radius: float) -> CheckFailure | None:
    """The leg clearance criterion: the smallest axis-to-axis distance between two legs against their diameter."""
    need = LEG_CLEARANCE_DIAMETERS * 2.0 * leg_radius
    if f["leg_distance_min"] > need:
        return None
    i, j = f["leg_distance_legs"]
    end = f["leg_distance_end"]
    home_min = float(home["leg_distance"].min())
    at_home = not home_min > need
    if at_home and end in ("middle", "crossing"):
        field = "platform_joints"
        fix = (
            "the legs cross between their joints: check which platform joint each base joint goes to, the order"
            " of platform_joints against base_joints"
        )
    elif at_home:
        field = "platform_joints" if end == "platform" else "base_joints"
        fix = f"spread the {end} joint pairs, or thinner legs"
    else:
        field = _workspace_part(geometry, lambda pf: -float(pf["leg_distance"].min()))
        fix = "a smaller workspace, or thinner legs"
    return CheckFailure(
        field,
        f"legs {i} and {j} come within {f['leg_distance_min'] * 1e3:.1f} mm of each other, axis to axis,"
        f" {_where_text(end)} at {format_pose(geometry, f['leg_distance_pose'])} ({home_min * 1e3:.1f} mm at"
        f" home), and the legs are {2e3 * leg_radius:.1f} mm thick (leg.cylinder_radius {leg_radius:g} m);"
        f" accepted: more than {need * 1e3:.1f} mm everywhere in the workspace ({fix})",
    )


def _u_joint_failure(geometry: PlatformGeometry, f: dict) -> CheckFailure | None:
    """The universal-joint criterion: its largest deflection from home against its limit."""
    if f["u_joint_angle_max_deg"] < U_JOINT_ANGLE_LIMIT_DEG:
        return None
    return CheckFailure(
        _workspace_part(geometry, lambda pf: float(pf["u_joint"].max())),
        f"the universal joint of leg {f['u_joint_leg']} turns {f['u_joint_angle_max_deg']:.2f} deg from its"
        f" home direction at {format_pose(geometry, f['u_joint_pose'])}; accepted: below"
        f" {U_JOINT_ANGLE_LIMIT_DEG:g} deg everywhere in the workspace (a smaller workspace, or a greater"
        f" nominal_height)",
    )
