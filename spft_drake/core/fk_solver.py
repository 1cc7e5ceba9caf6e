"""The forward-kinematics solver behind ``kinematics.forward_kinematics`` (single and batch).

Newton's method on the length residual, tuned for speed: a kept Jacobian
inverse for warm-started single samples, structure-of-arrays elimination for
batches, and a polynomial fit of the inverse map for cold starts. The
statuses, the tolerance and the derivation of the pose-error bound are in
``spft_drake.core.kinematics``.
"""

from __future__ import annotations

import itertools
import math
import struct

import numpy as np

from spft_drake.core.fk_result import (
    LENGTH_TOLERANCE,
    MAX_ITERATIONS,
    MAX_STEP_ROTATION,
    MAX_STEP_TRANSLATION,
    FkBatchResult,
    FkResult,
    FkStatus,
    _clip_step,
)
from spft_drake.core.geometry import PlatformGeometry

# Below this step norm neither limit can bind (the smaller limit, squared).
_FREE_STEP_SQUARED = min(MAX_STEP_TRANSLATION, MAX_STEP_ROTATION) ** 2
# The batch solver eliminates without pivoting, in a leg order that LU with
# partial pivoting picks at the home pose; over 1.5x the workspace its pivots
# stay within 0.6-1.4x their home values. A pivot below this fraction of its
# home value sends that sample to LAPACK instead.
_PIVOT_FLOOR = 0.05
# Degree of the polynomial map (l - l_home) -> q - q_home fitted over the
# workspace for cold starts: degree 3 (84 terms) leaves ~1e-5 (max 2e-4) of
# pose error, so one or two Newton steps finish, against 3-4 from the
# linearised guess (2e-3, max 1.3e-2).
_GUESS_DEGREE = 3
_GUESS_FIT_SAMPLES = 1500
_GUESS_SEED = 20261214
_SOLVER_CACHE_SIZE = 16
# A start further than this (m or rad) from home is garbage, treated as none
# (its squares would overflow long before it could converge).
_START_LIMIT = 1e3
_BATCH_CHUNK = 2048
# OpenBLAS runs a matrix product on two threads once M*N*K exceeds 4 x 65536;
# on this 2-core machine, when other work holds one core, the second thread
# waits for it and the batch gets ~3x slower (measured: 4.4 against 1.4 us per
# sample). Batch products stay below that size (a chunk of 2048 columns is).
_BLAS_SINGLE_THREAD_MNK = 4 * 65536
# Single samples keep their Jacobian inverse while the next chord step is
# predicted to land within sqrt(_KEEP_JACOBIAN) x tolerance (see _newton): a
# Jacobian costs ~8 us, a chord step ~5; 3 measured best on a noisy 1 kHz log
# (the time per sample is flat within 10 % for 1 to 30).
_KEEP_JACOBIAN = 3.0
_NAN_JACOBIAN = np.full(36, math.nan)
#: Length of ``FkSolver.solve_warm``'s evaluation: pose, L, l, frame, Jacobian inverse.
WARM_EVALUATION_SIZE = 78


_OK, _NO_CONVERGENCE, _STROKE, _NONFINITE, _OUTSIDE = range(5)
_STATUS = (FkStatus.OK, FkStatus.NO_CONVERGENCE, FkStatus.STROKE, FkStatus.NONFINITE, FkStatus.OUTSIDE_WORKSPACE)
_STATUS_OBJECTS = np.array(_STATUS, dtype=object)
_NAN_POSE = (math.nan,) * 6


_LAPACK = None


def _load_lapack():
    """(dgetrf, dgetri), imported on first use: scipy.linalg takes ~0.25 s to import."""
    global _LAPACK
    from scipy.linalg.lapack import dgetrf, dgetri

    _LAPACK = (dgetrf, dgetri)
    return _LAPACK


class FkTrack:
    """A solved pose and what FK evaluated there: the warm start for the next sample.

    Attributes:
        pose: The pose (6,), m and rad.
        leg_vectors: L_i = R A_i + M - B_i in B, (6, 3), at ``pose``.
        leg_lengths: ||L_i||, (6,), at ``pose``.
        rotation: R, (3, 3), at ``pose``.
    """

    __slots__ = ("pose", "leg_vectors", "leg_lengths", "rotation", "_frame", "_jinv")

    def __init__(self, pose, evaluation, jacobian_inverse):
        L, l, T = evaluation
        self.pose = pose
        self.leg_vectors = L
        self.leg_lengths = l
        self.rotation = T[:3].T
        self._frame = T
        # dl/dq^-1 at a pose near ``pose`` (not at it): the chord Jacobian.
        self._jinv = jacobian_inverse


def _monomial_plan(degree: int):
    """Index pairs that build all monomials of 6 variables, degree by degree.

    Monomials of degree d are those of degree d-1 times one variable whose
    index is no smaller than the last factor's (combinations with replacement).
    """
    plan, previous = [], [(i,) for i in range(6)]
    for d in range(2, degree + 1):
        combos = list(itertools.combinations_with_replacement(range(6), d))
        plan.append((np.array([previous.index(c[:-1]) for c in combos]), np.array([c[-1] for c in combos])))
        previous = combos
    return plan


def _monomials(u, plan):
    """[u; u_i u_j; ...] along axis 0 for u of shape (6,) or (6, m)."""
    parts, last = [u], u
    for previous, variable in plan:
        last = last[previous] * u[variable]
        parts.append(last)
    return np.concatenate(parts)


class FkSolver:
    """Forward kinematics for one platform, with everything precomputed.

    Single samples use Newton's method with a Jacobian inverse that is kept
    while it still contracts fast (a chord step costs one 6x6 product instead
    of a Jacobian and a solve); batches use structure-of-arrays Newton with an
    unpivoted elimination on all samples at once. Both stop on the same
    length-residual test, so the Jacobian only ever affects speed, never the
    pose returned.

    The solver copies the numbers it needs from the geometry; build a new one
    if those change.
    """

    def __init__(self, geometry: PlatformGeometry):
        A = np.array(geometry.A, dtype=float)
        B = np.array(geometry.B, dtype=float)
        self._A, self._B = A, B
        self._Ah = np.ascontiguousarray(np.hstack([A, np.ones((6, 1))]))  # L + B = [A 1] [R^T; M^T]
        self._BT3 = B.T[:, :, None].copy()  # (3, 6, 1) for structure-of-arrays work
        self._home = np.array(geometry.home_pose, dtype=float)
        self._home_list = self._home.tolist()
        lo, hi = geometry.pose_bounds()
        # Same floats as PlatformGeometry.in_workspace(q) with its default tolerance.
        self._lo = (lo - 1e-12).tolist()
        self._hi = (hi + 1e-12).tolist()
        self._lo_col = np.array(self._lo)[:, None]
        self._hi_col = np.array(self._hi)[:, None]
        self._half = np.array(geometry.workspace.half_widths, dtype=float)
        self._lmin = float(geometry.stroke.min_length)
        self._lmax = float(geometry.stroke.max_length)
        # (d x n)_a = sum_jk eps_ajk d_j n_k: a 9x3 map applied to the outer product d n^T.
        eps = np.zeros((3, 3, 3))
        for a, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            eps[j, k, a], eps[k, j, a] = 1.0, -1.0
        self._eps = eps.reshape(9, 3)
        self._ones3 = np.ones(3)
        L, l, T = self._evaluate(self._home)
        self._l_home = l
        J_home = self._scaled_jacobian(self._home, L, T) / l[:, None]
        self._J_home_inv = np.linalg.inv(J_home)
        # Static pivoting for the batch: the row order LU with partial pivoting
        # picks at home (scipy-free: the same greedy choice, column by column).
        order, M = [], J_home.copy()
        for k in range(6):
            rest = [i for i in range(6) if i not in order]
            p = max(rest, key=lambda i: abs(M[i, k]))
            order.append(p)
            for i in rest:
                if i != p:
                    M[i, k:] -= M[i, k] / M[p, k] * M[p, k:]
        self._perm = np.array(order)
        self._home_pivots = np.abs(np.array([M[order[k], k] for k in range(6)]))
        self._guess_model = None

    # -- evaluation ---------------------------------------------------------

    def _evaluate(self, q):
        """L (6, 3), l (6,) and T = [R^T; M^T] (4, 3) at one pose q (6,)."""
        # Plain floats and few, small numpy calls: at this size each numpy
        # call costs ~0.3-1 us whatever it does.
        x, y, z, a, b, c = q.tolist()
        ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
        # Same products, in the same order, as rotation_matrix().
        T = np.array(
            (
                ca * cb, sa * cb, -sb,
                ca * sb * sc - sa * cc, sa * sb * sc + ca * cc, cb * sc,
                ca * sb * cc + sa * sc, sa * sb * cc - ca * sc, cb * cc,
                x, y, z,
            )
        ).reshape(4, 3)  # fmt: skip
        L = np.dot(self._Ah, T)
        L -= self._B
        return L, np.sqrt((L * L).dot(self._ones3)), T

    def _scaled_jacobian(self, q, L, T):
        """diag(l) dl/dq at q: rows [L_i, ((B_i - M) x L_i)^T E], no division by l."""
        a, b = q.tolist()[3:5]
        ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
        # R A_i x n_i = (B_i - M) x n_i because L_i x n_i = 0; the cross
        # product is the Levi-Civita map applied to the outer product, with the
        # Euler-rate map E folded in.
        d = self._B - T[3]
        dL = (d[:, :, None] * L[:, None, :]).reshape(6, 9)
        E = np.array((0.0, -sa, ca * cb, 0.0, ca, sa * cb, 1.0, 0.0, -sb)).reshape(3, 3)
        return np.concatenate((L, dL.dot(self._eps.dot(E))), axis=1)

    def _jacobian_inverse(self, q, L, l, T):
        """(dl/dq)^-1 at q, or None when singular."""
        # LAPACK directly: np.linalg.inv spends 4 of its 5.5 us on checks.
        getrf, getri = _LAPACK or _load_lapack()
        lu, piv, info = getrf(self._scaled_jacobian(q, L, T))
        if info != 0:
            return None
        inverse, info = getri(lu, piv)
        # J = diag(1/l) K, so J^-1 = K^-1 diag(l).
        return inverse * l if info == 0 else None

    def evaluate(self, poses):
        """Leg vectors, leg lengths and rotations at n poses, structure of arrays.

        Args:
            poses: (n, 6).

        Returns:
            (L, l, R): L (3, 6, n) with ``L[c, i]`` component c of leg i in B,
            l (6, n), R (3, 3, n) with ``R[j, k]`` the (j, k) entry per pose.
        """
        return self._evaluate_batch(np.ascontiguousarray(np.asarray(poses, dtype=float).T))

    def _evaluate_batch(self, q):
        x, y, z, a, b, c = q
        ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
        casb, sasb = ca * sb, sa * sb
        R = np.empty((3, 3, q.shape[1]))
        R[0, 0] = ca * cb
        R[0, 1] = casb * sc - sa * cc
        R[0, 2] = casb * cc + sa * sc
        R[1, 0] = sa * cb
        R[1, 1] = sasb * sc + ca * cc
        R[1, 2] = sasb * cc - ca * sc
        R[2, 0] = -sb
        R[2, 1] = cb * sc
        R[2, 2] = cb * cc
        # A (6, 3) times each row of R (3, n): L[c] = A R[c] + M_c - B_c.
        L = np.matmul(self._A, R)
        L += q[:3, None, :]
        L -= self._BT3
        return L, np.sqrt(np.einsum("cin,cin->in", L, L)), R

    # -- starts -------------------------------------------------------------

    def _guess(self, lengths):
        """Start for Newton from lengths: (6,) -> (6,), or (6, m) -> (6, m)."""
        if self._guess_model is None:
            self._guess_model = self._fit_guess()
        return self._apply_guess(self._guess_model, lengths)

    def _apply_guess(self, model, lengths):
        scale, offset, coefficients, plan = model
        if lengths.ndim == 1:
            return coefficients @ _monomials((lengths - self._l_home) * scale, plan) + offset
        monomials = _monomials((lengths - self._l_home[:, None]) * scale[:, None], plan)
        q = np.empty_like(lengths)
        width = max(1, _BLAS_SINGLE_THREAD_MNK // coefficients.size)
        for j in range(0, q.shape[1], width):
            np.matmul(coefficients, monomials[:, j : j + width], out=q[:, j : j + width])
        return q + offset[:, None]

    def _fit_guess(self):
        """Least-squares polynomial q(l) over the workspace box (seeded, so deterministic).

        Falls back to the linearised guess if the polynomial does worse on a
        validation set (it should not: the fit includes the linear terms).
        """
        rng = np.random.default_rng(_GUESS_SEED)
        corners = self._home + self._half * np.array(list(itertools.product((-1.0, 1.0), repeat=6)))

        def lengths_at(q):
            return self._evaluate_batch(np.ascontiguousarray(q.T))[1]

        fit_q = np.vstack([self._home + rng.uniform(-self._half, self._half, (_GUESS_FIT_SAMPLES, 6)), corners])
        check_q = np.vstack([self._home + rng.uniform(-self._half, self._half, (500, 6)), corners])
        fit_l, check_l = lengths_at(fit_q), lengths_at(check_q)
        span = np.max(np.abs(fit_l - self._l_home[:, None]), axis=1)
        scale = 1.0 / np.where(span > 0, span, 1.0)
        plan = _monomial_plan(_GUESS_DEGREE)
        X = _monomials((fit_l - self._l_home[:, None]) * scale[:, None], plan)
        X = np.vstack([np.ones(X.shape[1]), X])
        solution, *_ = np.linalg.lstsq(X.T, fit_q - self._home, rcond=None)
        poly = (scale, self._home + solution[0], np.ascontiguousarray(solution[1:].T), plan)
        linear = (scale, self._home, self._J_home_inv / scale, [])

        def error(model):
            return np.max(np.abs(self._apply_guess(model, check_l) - check_q.T))

        return poly if error(poly) <= error(linear) else linear

    # -- single sample ------------------------------------------------------

    def _precheck_one(self, lengths) -> int:
        values = lengths.tolist()
        # A NaN slips through min/max comparisons but not through the sum.
        total = sum(values)
        if self._lmin <= min(values) and max(values) <= self._lmax and total == total:
            return _OK
        return _STROKE if all(math.isfinite(v) for v in values) else _NONFINITE

    def _newton(self, target, q, evaluation, jinv, tolerance, max_iterations):
        """Newton iteration that keeps a Jacobian inverse while it contracts fast.

        Returns:
            (code, q, evaluation at q, jinv, iterations, residual).
        """
        L, l, T = evaluation
        r = l - target
        rr = float(r.dot(r))
        # ||r||_2^2 <= 6 ||r||_inf^2: above this the max test cannot pass.
        bound = 6.0 * tolerance * tolerance
        keep_limit = _KEEP_JACOBIAN * tolerance * tolerance
        fresh = False
        iteration = 0
        while True:
            if rr <= bound:
                residual = max(map(abs, r.tolist()))
                if residual <= tolerance:
                    return _OK, q, (L, l, T), jinv, iteration, residual
            if iteration == max_iterations or not math.isfinite(rr):
                break
            if jinv is None:
                jinv = self._jacobian_inverse(q, L, l, T)
                if jinv is None:
                    break
                fresh = True
            dq = jinv.dot(r)
            if dq.dot(dq) > _FREE_STEP_SQUARED:
                dq = _clip_step(dq)
            q_new = q - dq
            L_new, l_new, T_new = self._evaluate(q_new)
            r_new = l_new - target
            rr_new = float(r_new.dot(r_new))
            iteration += 1
            if not fresh and not rr_new < rr:
                # The kept Jacobian no longer contracts: redo the step from q
                # with a fresh one (plain Newton from here on).
                jinv = None
                continue
            # Another step with this Jacobian would shrink the residual by about
            # the same ratio ||r_new|| / ||r||: keep it while that is predicted
            # to land near the tolerance, ||r_new||^2 / ||r|| <~ tol; otherwise a
            # fresh Jacobian (quadratic convergence) is cheaper than the extra
            # chord steps.
            if rr_new * rr_new > keep_limit * rr:
                jinv = None
            fresh = False
            q, L, l, T, r, rr = q_new, L_new, l_new, T_new, r_new, rr_new
        residual = max(map(abs, r.tolist())) if math.isfinite(rr) else math.nan
        return _NO_CONVERGENCE, q, (L, l, T), None, iteration, residual

    def _usable_start(self, q) -> bool:
        # NaN fails the comparison too.
        return all(abs(v - h) <= _START_LIMIT for v, h in zip(q.tolist(), self._home_list, strict=True))

    def _status(self, q) -> int:
        for v, lo, hi in zip(q.tolist(), self._lo, self._hi, strict=True):
            if not lo <= v <= hi:
                return _OUTSIDE
        return _OK

    def _finish(self, code, q, iteration, residual) -> FkResult:
        if code == _OK:
            return FkResult(q.copy(), _STATUS[self._status(q)], iteration, residual)
        return FkResult(np.array(_NAN_POSE), _STATUS[code], iteration, residual)

    def solve(
        self, lengths, q0=None, *, tolerance: float = LENGTH_TOLERANCE, max_iterations: int = MAX_ITERATIONS
    ) -> FkResult:
        """Pose from six limb lengths; see ``forward_kinematics``."""
        lengths = np.asarray(lengths, dtype=float)
        if lengths.shape != (6,):
            raise ValueError(f"lengths must have shape (6,), got {lengths.shape}")
        code = self._precheck_one(lengths)
        if code != _OK:
            return FkResult(np.array(_NAN_POSE), _STATUS[code], 0, math.nan)
        q = None if q0 is None else np.array(q0, dtype=float)
        if q is None or q.shape != (6,) or not self._usable_start(q):
            q = self._guess(lengths)
        code, q, _, _, iteration, residual = self._newton(
            lengths, q, self._evaluate(q), None, tolerance, max_iterations
        )
        return self._finish(code, q, iteration, residual)

    def solve_warm(self, lengths, q0, evaluation, *, tolerance: float, max_iterations: int):
        """``solve_tracked`` for a sampled system, its track kept as one flat array (a state vector).

        The same computation as ``solve_tracked`` (bit for bit: Newton from
        the last pose, keeping the last solve's Jacobian inverse while it
        contracts), with the track as ``evaluation`` = [q0 (6), L (18), l (6),
        frame (12), Jacobian inverse (36, NaN when none is kept)], what the
        solve that found q0 returned; and no FkResult is built.

        Args:
            lengths: Measured limb lengths, a (6,) float array, m.
            q0: The start (6,).
            evaluation: q0's evaluation (``WARM_EVALUATION_SIZE``,), or None
                (cold: evaluate here, a fresh Jacobian).
            tolerance: Accepted max ``|l(q) - lengths|``, m.
            max_iterations: Newton iteration limit.

        Returns:
            (status, pose, its evaluation (``WARM_EVALUATION_SIZE``,),
            iterations, residual); pose and evaluation are None unless the
            status is OK or OUTSIDE_WORKSPACE.
        """
        code = self._precheck_one(lengths)
        if code != _OK:
            return _STATUS[code], None, None, 0, math.nan
        q = np.array(q0, dtype=float)
        jinv = None
        if evaluation is None:
            if not self._usable_start(q):
                q = self._guess(lengths)
            evaluation = self._evaluate(q)
        else:
            if evaluation[42] == evaluation[42]:  # not NaN: a kept Jacobian inverse
                jinv = evaluation[42:78].reshape(6, 6)
            evaluation = (evaluation[6:24].reshape(6, 3), evaluation[24:30], evaluation[30:42].reshape(4, 3))
        code, q, evaluation, jinv, iteration, residual = self._newton(
            lengths, q, evaluation, jinv, tolerance, max_iterations
        )
        if code != _OK:
            return _STATUS[code], None, None, iteration, residual
        L, l, T = evaluation
        kept = _NAN_JACOBIAN if jinv is None else jinv.ravel()
        return (
            _STATUS[self._status(q)],
            q,
            np.concatenate((q, L.ravel(), l, T.ravel(), kept)),
            iteration,
            residual,
        )

    def solve_tracked(
        self,
        lengths,
        track: FkTrack | None,
        *,
        tolerance: float = LENGTH_TOLERANCE,
        max_iterations: int = MAX_ITERATIONS,
    ) -> tuple[FkResult, FkTrack | None]:
        """FK warm-started from the previous solution, reusing its evaluation and Jacobian.

        Args:
            lengths: Measured limb lengths (6,), m.
            track: What the previous successful call returned; None for a
                cold start.
            tolerance: Accepted max ``|l(q) - lengths|``, m.
            max_iterations: Newton iteration limit.

        Returns:
            (result, track): the FkResult, and the new track when a pose was
            found (status OK or OUTSIDE_WORKSPACE), else None, in which case
            keep the old one: a failed sample must not move the warm start.
        """
        lengths = np.asarray(lengths, dtype=float)
        if lengths.shape != (6,):
            raise ValueError(f"lengths must have shape (6,), got {lengths.shape}")
        code = self._precheck_one(lengths)
        if code != _OK:
            return FkResult(np.array(_NAN_POSE), _STATUS[code], 0, math.nan), None
        if track is None:
            q = self._guess(lengths)
            evaluation, jinv = self._evaluate(q), None
        else:
            q, jinv = track.pose, track._jinv
            evaluation = (track.leg_vectors, track.leg_lengths, track._frame)
        code, q, evaluation, jinv, iteration, residual = self._newton(
            lengths, q, evaluation, jinv, tolerance, max_iterations
        )
        result = self._finish(code, q, iteration, residual)
        return result, (FkTrack(q, evaluation, jinv) if code == _OK else None)

    # -- batch --------------------------------------------------------------

    def solve_batch(
        self, lengths, q0=None, *, tolerance: float = LENGTH_TOLERANCE, max_iterations: int = MAX_ITERATIONS
    ) -> FkBatchResult:
        """Poses from n sets of limb lengths; see ``forward_kinematics_batch``."""
        lengths = np.asarray(lengths, dtype=float)
        if lengths.ndim != 2 or lengths.shape[1] != 6:
            raise ValueError(f"lengths must have shape (n, 6), got {lengths.shape}")
        n = lengths.shape[0]
        codes = np.full(n, _NO_CONVERGENCE, dtype=np.int8)
        poses = np.full((n, 6), np.nan)
        iterations = np.zeros(n, dtype=int)
        residual = np.full(n, np.nan)
        finite = np.all(np.isfinite(lengths), axis=1)
        inside = np.all((lengths >= self._lmin) & (lengths <= self._lmax), axis=1)
        codes[~finite] = _NONFINITE
        codes[finite & ~inside] = _STROKE
        starts = None if q0 is None else np.broadcast_to(np.asarray(q0, dtype=float), (n, 6))
        solvable = np.flatnonzero(finite & inside)
        # Non-finite values are expected along a failing sample's path and are
        # caught by the residual test; they must not raise as warnings.
        with np.errstate(all="ignore"):
            # Chunks keep the (6, m) temporaries in cache: ~1.5x faster than
            # one pass over 10^4 samples or more.
            for first in range(0, solvable.size, _BATCH_CHUNK):
                active = solvable[first : first + _BATCH_CHUNK]
                target = np.ascontiguousarray(lengths[active].T)
                if starts is None:
                    q = self._guess(target)
                else:
                    q = np.array(starts[active].T)
                    bad = ~np.all(np.abs(q - self._home[:, None]) <= _START_LIMIT, axis=0)
                    if np.any(bad):
                        q[:, bad] = self._guess(target[:, bad])
                self._newton_batch(target, q, active, tolerance, max_iterations, codes, poses, iterations, residual)
        return FkBatchResult(poses, _STATUS_OBJECTS[codes], iterations, residual)

    def _newton_batch(self, target, q, active, tolerance, max_iterations, codes, poses, iterations, residual):
        """Newton on the columns of q (6, m), writing finished samples into the outputs.

        Like the single-sample solver, a column keeps its factorised Jacobian
        while the next chord step is predicted to finish; columns leave the
        arrays as soon as they converge or fail.
        """
        keep_limit = math.sqrt(_KEEP_JACOBIAN) * tolerance
        lu = res_prev = None
        for iteration in range(max_iterations + 1):
            L, l, R = self._evaluate_batch(q)
            r = l - target
            res = np.abs(r).max(axis=0)
            done = res <= tolerance
            last = iteration == max_iterations
            if last or done.any():
                idx = active[done]
                q_done = q[:, done]
                poses[idx] = q_done.T
                residual[idx] = res[done]
                iterations[idx] = iteration
                inside = np.all((q_done >= self._lo_col) & (q_done <= self._hi_col), axis=0)
                codes[idx] = np.where(inside, _OK, _OUTSIDE)
                keep = ~done
                if last:
                    residual[active[keep]] = res[keep]
                    iterations[active[keep]] = iteration
                    return
                if not keep.any():
                    return
                active, q, target, L, l, R, r, res, res_prev, lu = _take(
                    keep, active, q, target, L, l, R, r, res, res_prev, lu
                )
            if lu is None:
                dq, stepped, lu = self._factor_step(q, L, l, R, r)
            else:
                # Chord steps for all columns (cheaper than gathering the ones
                # that keep their factorisation), then fresh Jacobians where
                # the predicted next residual res^2 / res_prev (the last step's
                # contraction again) misses the tolerance, which includes every
                # column whose residual did not shrink.
                M, inv_pivot, weak = lu
                y = r[self._perm]
                for k in range(5):
                    y[k + 1 :] -= M[k + 1 :, k] * y[k]
                dq = _back_substitute(M, inv_pivot, y)
                stepped = np.ones(q.shape[1], dtype=bool)
                f = np.flatnonzero((res * res > keep_limit * res_prev) | weak)
                if f.size:
                    dq[:, f], stepped[f], lu_f = self._factor_step(q[:, f], L[:, :, f], l[:, f], R[:, :, f], r[:, f])
                    for stored, new in zip(lu, lu_f, strict=True):
                        stored[..., f] = new
            if not stepped.all():
                # Non-finite or singular: stop iterating these samples.
                stop = ~stepped
                residual[active[stop]] = res[stop]
                iterations[active[stop]] = iteration
                active, q, target, res, dq, lu = _take(stepped, active, q, target, res, dq, lu)
                if not active.size:
                    return
            res_prev = res
            if np.abs(dq).max() > min(MAX_STEP_TRANSLATION, MAX_STEP_ROTATION):
                dq /= np.maximum(
                    1.0,
                    np.maximum(
                        np.abs(dq[:3]).max(axis=0) / MAX_STEP_TRANSLATION,
                        np.abs(dq[3:]).max(axis=0) / MAX_STEP_ROTATION,
                    ),
                )
            q = q - dq

    def _factor_step(self, q, L, l, R, r):
        """Jacobians, their factorisation and the Newton steps J^-1 r, for every column.

        Returns:
            (dq (6, m), stepped (m,), (M, inv_pivot, weak)): M (6, 7, m) holds
            the unit-lower multipliers below the diagonal and U above it, with
            the leg rows in ``self._perm`` order; ``weak`` marks columns that
            went to LAPACK, whose M is not a factorisation.
        """
        m = q.shape[1]
        n = L / l
        d = self._BT3 - q[:3, None, :]
        c0 = d[1] * n[2] - d[2] * n[1]
        c1 = d[2] * n[0] - d[0] * n[2]
        c2 = d[0] * n[1] - d[1] * n[0]
        # Rotation columns: (R A_i x n_i)^T E, E = angular_velocity_map (R[2, 0] = -sin(beta)).
        ca, sa, cb, sb = np.cos(q[3]), np.sin(q[3]), np.cos(q[4]), -R[2, 0]
        columns = (n[0], n[1], n[2], c2, ca * c1 - sa * c0, cb * (ca * c0 + sa * c1) - sb * c2)
        perm = self._perm
        M = np.empty((6, 7, m))
        for k, column in enumerate(columns):
            M[:, k] = column[perm]
        M[:, 6] = r[perm]
        # Gaussian elimination without pivoting, all columns at once; the
        # right-hand side rides along as column 6.
        inv_pivot = np.empty((6, m))
        good = np.all(np.isfinite(M), axis=(0, 1))
        for k in range(6):
            pivot = M[k, k]
            good &= np.abs(pivot) >= _PIVOT_FLOOR * self._home_pivots[k]
            inv_pivot[k] = 1.0 / pivot
            if k < 5:
                M[k + 1 :, k] *= inv_pivot[k]
                M[k + 1 :, k + 1 :] -= M[k + 1 :, k, None] * M[k, None, k + 1 :]
        dq = _back_substitute(M, inv_pivot, M[:, 6])
        stepped = good.copy()
        weak = ~good
        if weak.any():
            # Small pivots (far from home) or non-finite entries: LAPACK with
            # partial pivoting, one sample at a time.
            for k in np.flatnonzero(weak):
                J = np.column_stack([column[:, k] for column in columns])
                if np.all(np.isfinite(J)) and np.all(np.isfinite(r[:, k])):
                    try:
                        dq[:, k] = np.linalg.solve(J, r[:, k])
                        stepped[k] = np.all(np.isfinite(dq[:, k]))
                    except np.linalg.LinAlgError:
                        pass
        return dq, stepped, (M, inv_pivot, weak)


def _back_substitute(M, inv_pivot, y):
    """Solve U x = y column-wise, U the upper triangle of M[:, :6] (diagonal given inverted)."""
    x = np.empty_like(y)
    x[5] = y[5] * inv_pivot[5]
    for k in range(4, -1, -1):
        x[k] = (y[k] - np.einsum("jn,jn->n", M[k, k + 1 : 6], x[k + 1 :])) * inv_pivot[k]
    return x


def _take(mask, *arrays):
    """Keep the columns (last axis) selected by mask; tuples are taken element-wise, None stays None."""
    out = []
    for a in arrays:
        if a is None:
            out.append(None)
        elif isinstance(a, tuple):
            out.append(tuple(x[..., mask] for x in a))
        else:
            out.append(a[..., mask])
    return out


_solvers: dict[bytes, FkSolver] = {}


def _geometry_key(geometry: PlatformGeometry) -> bytes:
    ws = geometry.workspace
    return b"".join(
        (
            np.asarray(geometry.A, dtype=float).tobytes(),
            np.asarray(geometry.B, dtype=float).tobytes(),
            np.asarray(ws.translation, dtype=float).tobytes(),
            np.asarray(ws.rotation, dtype=float).tobytes(),
            struct.pack("3d", geometry.nominal_height, geometry.stroke.min_length, geometry.stroke.max_length),
        )
    )


def fk_solver(geometry: PlatformGeometry) -> FkSolver:
    """The FkSolver for a geometry, from a small cache keyed by its numbers.

    Keyed by value, not identity, so a geometry changed in place (or an equal
    copy) gets the solver that matches its current numbers.
    """
    key = _geometry_key(geometry)
    solver = _solvers.get(key)
    if solver is None:
        if len(_solvers) >= _SOLVER_CACHE_SIZE:
            del _solvers[next(iter(_solvers))]
        solver = _solvers[key] = FkSolver(geometry)
    return solver
