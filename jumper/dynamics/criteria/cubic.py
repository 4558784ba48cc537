"""The paper's criterion (Eq. 19 with Crowninshield & Brand 1981): minimize sum sigma^3, solved through its dual.

For multipliers mu (k,) of the torque equalities ``H sigma = b`` the Lagrangian's minimizer over the box is
``sigma_j = clip(sqrt(max(w_j, 0) / 3), lo, hi)`` with ``w = H^T mu``. The concave dual
``g(mu) = sum(sigma^3 - w sigma) + mu^T b`` is maximized by a damped semismooth Newton method on all frames at
once (3 x 3 systems), which gives the primal optimum to the KKT tolerance. Frames whose torques no stress in the box
can produce are certified (Farkas) or confirmed by an LP and flagged ``Status.INFEASIBLE`` with NaN stresses, unless
reserve torques rho (cost ``c sum rho^2``, ``rho = mu / (2 c)``) keep them solvable.

All quantities here are in the solvers' units (:mod:`jumper.dynamics.criteria.problem`): H [N m / MPa], b [N m],
lo, hi, sigma [MPa]; the results' stresses come out in [Pa].
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from jumper.dynamics.criteria.problem import StaticOptimizationProblem
from jumper.dynamics.criteria.solution import StaticOptimizationResult, _feasible, new_status
from jumper.model.vocabulary import Status

TOLERANCE = 1e-11
"""Torque-balance tolerance of the cubic solver, relative to (1 + |tau''|) [N m]."""
MAX_ITERATIONS = 100
BOUND_CURVATURE = 1e-6
"""Relative curvature given to stresses at a bound in the Newton matrix (see :func:`solve_cubic`)."""
COMPACT = 0.75
"""The rows still iterating are gathered into smaller arrays once they are fewer than this fraction of the rows."""
WARM_STRIDE = 8
"""Every 8th frame is solved before its neighbours, which start from its multipliers (:func:`solve_cubic_series`)."""
WARM_MIN = 1500
"""Frames from which :func:`solve_cubic_series` warm-starts; shorter series are solved cold in one call, which costs
less there (the crossover is measured in docs/benchmarks.md)."""


def solve(problem: StaticOptimizationProblem) -> StaticOptimizationResult:
    """Minimize sum sigma^3 [MPa^3] for every frame of ``problem`` (frames in time order: warm-started series)."""
    return solve_cubic_series(problem.H, problem.b, problem.lo, problem.hi, problem.reserve_weight)


def _box_minimizer(w, lo, hi):
    """clip(sqrt(max(w, 0) / 3), lo, hi) in one buffer (np.clip's value, less overhead)."""
    s = np.maximum(w, 0.0)
    s /= 3.0
    np.sqrt(s, out=s)
    np.maximum(s, lo, out=s)
    return np.minimum(s, hi, out=s)


# numpy's reductions over a short last axis cost ~10 us per call, then more per row than the arithmetic: written out.
# A maximum is exact in any order; numpy adds fewer than 8 floats in order and 9 as eight partial sums joined pairwise
# plus the ninth (its pairwise summation, numpy/_core/src/umath/loops_utils.h.src), so these sums are its bits.
def _max_last(x):
    """x.max(axis=-1), written out for a last axis of 3."""
    if x.shape[-1] != 3:
        return x.max(axis=-1)
    return np.maximum(np.maximum(x[..., 0], x[..., 1]), x[..., 2])


SUM_ROWS = 500
"""Rows from which a sum over 9 terms is written out (below, numpy's one call costs less than the adds)."""


def _sum_last(x):
    """x.sum(axis=-1), written out in numpy's order for a last axis of 3, or of 9 over many rows."""
    n = x.shape[-1]
    if n == 3 or (n == 9 and x.size >= SUM_ROWS * 9):
        c = [x[..., j] for j in range(n)]
        return c[0] + c[1] + c[2] if n == 3 else ((c[0] + c[1]) + (c[2] + c[3])) + ((c[4] + c[5]) + (c[6] + c[7])) + c[8]
    return x.sum(axis=-1)


# The batched products below are einsums over explicit index pairs: numpy's stacked matmul and linalg.det on
# (N, 3, 9) and (N, 3, 3) stacks run 2-3x slower and hold the interpreter lock, so threads could not overlap them.
def _matvec(H, x):
    return np.einsum("nkm,nm->nk", H, x)


def _rmatvec(H, y):
    return np.einsum("nk,nkm->nm", y, H)


def _gram(H, w=None):
    """H diag(w) H^T for every frame (N, k, k): the k (k + 1) / 2 distinct entries, mirrored."""
    n, k, _ = H.shape
    Hw = H if w is None else H * w[:, None, :]
    out = np.empty((n, k, k))
    for i in range(k):
        for j in range(i, k):
            out[:, i, j] = out[:, j, i] = np.einsum("nm,nm->n", Hw[:, i], H[:, j])
    return out


def _det(A):
    """Return the determinants of symmetric matrices (N, k, k): the 3 x 3 cofactor expansion, else LAPACK."""
    if A.shape[1] != 3:
        return np.linalg.det(A)
    a, b_, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 1], A[:, 1, 2], A[:, 2, 2]
    return a * (d * f - e * e) + b_ * (c * e - b_ * f) + c * (b_ * e - c * d)


def _dual_value(mu, H, b, lo, hi, c_res):
    g, s, _, _ = _dual_terms(mu, H, b, lo, hi, c_res)
    return g, s


def _dual_terms(mu, H, b, lo, hi, c_res, w=None):
    """Dual value g (N,), box minimizer sigma (N, m) and the terms the solver reuses: w = H^T mu (N, m), mu^T b (N,).

    ``g(mu) = sum(sigma^3 - w sigma) + mu^T b (- |mu|^2 / (4 c) with reserves)``; every row is computed on its own
    (no arithmetic mixes frames), so a frame gets the same bits in any batch. Leading axes may be stacked
    (mu (..., N, k), b broadcasting to it) when ``w`` (..., N, m) is given.
    """
    if w is None:
        w = _rmatvec(H, mu)
    s = _box_minimizer(w, lo, hi)
    mb = _sum_last(mu * b)
    cube = s * s
    cube *= s
    cube -= w * s
    g = _sum_last(cube) + mb
    if c_res is not None:
        g -= _sum_last(mu**2) / (4 * c_res)
    return g, s, w, mb


_HALVES = np.ldexp(1.0, -np.arange(1, 65))
"""t = 1/2, 1/4, ... 2^-64: the backtracking's step fractions, exact."""
STACK_BELOW = 64
"""Frames below which :func:`_backtrack` stacks H for one einsum, not one per halving (the same bits either way)."""
BACKTRACK_ROWS = 1 << 16
"""Rows evaluated at once by :func:`_backtrack`: halvings x frames, so its (rows, m) work arrays stay < ~5 MB each."""


def _backtrack(mu, step, g, H, b, lo, hi, c_res, halvings=40):
    """Halve the Newton steps of frames whose full step decreased the dual; returns their accepted (mu, g, sigma).

    Each frame takes t = 1/2, 1/4, ... (at most ``halvings``) until g(mu + t step) >= g(mu) - 1e-14 (1 + |g(mu)|).
    """
    return _backtrack_terms(mu, step, g, H, b, lo, hi, c_res, halvings)[:3]


def _backtrack_terms(mu, step, g, H, b, lo, hi, c_res, halvings=40, block=8):
    """:func:`_backtrack`, also returning w = H^T mu (N, m) and mu^T b (N,) of the accepted points.

    The halvings (t = 2^-h exactly) are evaluated ``block`` at a time for the frames still looking, and each takes the
    first t that passes (none after ``halvings``: the last). Rows are independent in :func:`_dual_terms`, so every
    frame gets the bits it would get halved alone, one t after the other.
    """
    n, k = mu.shape
    floor = g - 1e-14 * (1 + np.abs(g))
    out: list | None = None  # made once a block leaves frames still looking
    rows = np.arange(n)
    done = 0
    while rows.size and done < halvings:
        size = max(1, min(block, halvings - done, BACKTRACK_ROWS // rows.size))
        t = _HALVES[done : done + size] if done + size <= 64 else np.ldexp(1.0, -np.arange(done + 1, done + size + 1))
        first = rows.size == n  # mu, step, H, b as given: no gathered copies
        mu_r, step_r, H_rows, b_r = (mu, step, H, b) if first else (mu[rows], step[rows], H[rows], b[rows])
        mu_try = mu_r[None] + t[:, None, None] * step_r[None]  # (size, frames, k)
        if rows.size < STACK_BELOW:  # few frames: one einsum on H stacked once per halving
            stacked = np.broadcast_to(H_rows, (size, *H_rows.shape)).reshape(-1, k, H.shape[2])
            w = _rmatvec(stacked, mu_try.reshape(-1, k)).reshape(size, rows.size, H.shape[2])
        else:  # many: one einsum per halving, without copying H
            w = np.empty((size, rows.size, H.shape[2]))
            for h in range(size):
                np.einsum("nk,nkm->nm", mu_try[h], H_rows, out=w[h])
        terms = [mu_try, *_dual_terms(mu_try, None, b_r, lo, hi, c_res, w=w)]
        passed = ~(terms[1] < (floor if first else floor[rows]))
        found = passed.any(axis=0)
        pick = np.where(found, np.argmax(passed, axis=0), size - 1)
        picked = [x[pick, np.arange(rows.size)] for x in terms]
        if first and (found.all() or done + size >= halvings):  # one block settled every frame: its picks
            return tuple(picked)
        if out is None:
            out = [np.empty((n, *x.shape[1:])) for x in picked]
        for dest, x in zip(out, picked, strict=True):
            dest[rows] = x
        rows = rows[~found]
        done += size
    if out is None:  # no frame
        return mu.copy(), g.copy(), np.empty((0, H.shape[2])), np.empty((0, H.shape[2])), np.empty(0)
    return tuple(out)


def _pairs(k: int) -> tuple[list, list, list]:
    """Rows i, j of the k (k + 1) / 2 pairs i <= j in row-major order, and the positions of the diagonal ones."""
    i, j = np.triu_indices(k)
    return list(i), list(j), [p for p in range(len(i)) if i[p] == j[p]]


_PAIRS3 = _pairs(3)


def _pair_products(H):
    """H_i * H_j (N, p, m) for the p = k (k + 1) / 2 pairs i <= j of rows of H (N, k, m), row-major order."""
    i, j, _ = _PAIRS3 if H.shape[1] == 3 else _pairs(H.shape[1])
    out = np.empty((H.shape[0], len(i), H.shape[2]))
    for p, (a, b) in enumerate(zip(i, j, strict=True)):
        np.multiply(H[:, a], H[:, b], out=out[:, p])  # row pairs of H, without gathering copies of it
    return out


def _curvature(P, w):
    """Return the pairs i <= j of H diag(w) H^T (N, p), sum_m (H_im H_jm) w_m, from :func:`_pair_products` P."""
    return np.einsum("npm,nm->np", P, w)


# Cramer's rule on the pairs h = (a, b, c, d, e, f) of [[a, b, c], [b, d, e], [c, e, f]], all six cofactors at once:
# cofactor q = h[_LEFT[q]] h[_RIGHT[q]] - h[_LEFT[q + 6]] h[_RIGHT[q + 6]] (c00 = d f - e e, c01 = c e - b f, c02 = b e - c d,
# c11 = a f - c c, c12 = b c - a e, c22 = a d - b b); _ADJ lays them out as the symmetric adjugate, row by row
_LEFT, _RIGHT = np.array([3, 2, 1, 0, 1, 0, 4, 1, 2, 2, 0, 1]), np.array([5, 4, 4, 5, 2, 3, 4, 5, 3, 2, 4, 1])
_ADJ = np.array([0, 1, 2, 1, 3, 4, 2, 4, 5])


def _factor(h, k):
    """Return what solving needs and the determinants (N,) of the symmetric matrices whose pairs i <= j are h (N, p).

    k = 3: the adjugate (N, 3, 3) by cofactors (Cramer's rule, faster than LAPACK for tiny systems; the determinant
    a c00 + b c01 + c c02 is :func:`_det`'s arithmetic); else the full matrices for LAPACK.
    """
    if k != 3:
        full = np.empty((len(h), k, k))
        i, j = np.triu_indices(k)
        full[:, i, j] = full[:, j, i] = h
        return full, np.linalg.det(full)
    products = h[:, _LEFT] * h[:, _RIGHT]
    cof = products[:, :6] - products[:, 6:]
    det = h[:, 0] * cof[:, 0]  # (a c00 + b c01) + c c02
    det += h[:, 1] * cof[:, 1]
    det += h[:, 2] * cof[:, 2]
    return cof[:, _ADJ].reshape(-1, 3, 3), det


def _solve_factored(factors, det, r):
    """Solve A x = r (N, k) for the matrices of :func:`_factor` (``factors``, ``det``); returns x (N, k).

    k = 3: x_i = (sum_j adj_ij r_j) / det, the sum in order j = 0, 1, 2.
    """
    if r.shape[1] != 3:
        return np.linalg.solve(factors, r[..., None])[..., 0]
    x = factors[:, :, 0] * r[:, 0, None]  # row by row, (adj_i0 r0 + adj_i1 r1) + adj_i2 r2
    x += factors[:, :, 1] * r[:, 1, None]
    x += factors[:, :, 2] * r[:, 2, None]
    x /= det[:, None]
    return x


def kkt_residuals(H, b, sigma_mpa, mu, lo, hi, reserve=None):
    """Primal |H sigma + rho - b| [N m] and dual residuals [MPa^2] of the cubic problem, each (N,).

    Stationarity: 3 sigma^2 - H^T mu = z_lo - z_hi with z_lo >= 0 only at the lower bound and z_hi >= 0 only at
    the upper one. The dual residual is the largest violation of these sign conditions.
    """
    r = np.einsum("nkm,nm->nk", H, sigma_mpa) - b
    r = r + reserve if reserve is not None else r
    primal = _max_last(np.abs(r))
    grad = 3 * sigma_mpa**2 - np.einsum("nkm,nk->nm", H, mu)
    span = hi - lo
    at_lo = sigma_mpa <= lo + 1e-12 * span
    at_hi = sigma_mpa >= hi - 1e-12 * span
    viol = np.where(at_lo, np.maximum(-grad, 0.0), np.where(at_hi, np.maximum(grad, 0.0), np.abs(grad)))
    return primal, viol.max(axis=1)


def solve_cubic_series(H, b, lo, hi, reserve_weight=None, stride=WARM_STRIDE,
                       min_frames=WARM_MIN) -> StaticOptimizationResult:
    """:func:`solve_cubic` on frames in time order, warm-started from their neighbours (same solutions).

    Every ``stride``-th frame is solved first (recursively, the same way), and each other frame starts Newton from
    the multipliers of the nearest of those if it solved OK and its torques are within 20 % of the frame's (else, or
    when most frames are unlike their neighbour, cold). On smooth motion most then converge in 3 iterations instead
    of 6-8, to the same KKT tolerance. Series (and coarse levels) shorter than ``min_frames`` are solved cold at once.
    """
    n = len(b)
    if n < max(min_frames, 4 * stride):
        return solve_cubic(H, b, lo, hi, reserve_weight)
    coarse = np.arange(0, n, stride)
    nearest = np.minimum(np.rint(np.arange(n) / stride).astype(int), len(coarse) - 1)
    rest = np.ones(n, dtype=bool)
    rest[coarse] = False
    b_near = b[coarse][nearest[rest]]
    unlike = np.abs(b[rest] - b_near).max(axis=1) > 0.2 * (1.0 + np.abs(b_near).max(axis=1))
    if unlike.mean() > 0.5:  # not a smooth series (e.g. random states): one cold solve costs less
        return solve_cubic(H, b, lo, hi, reserve_weight)
    first = solve_cubic_series(H[coarse], b[coarse], lo, hi, reserve_weight, stride, min_frames)
    mu0 = np.where((first.status == Status.OK)[:, None], first.mu, np.nan)[nearest[rest]]
    mu0[unlike] = np.nan
    second = solve_cubic(H[rest], b[rest], lo, hi, reserve_weight, mu0=mu0)
    merged = []
    for f in fields(first):  # no deep copy, unlike dataclasses.astuple
        a, c = getattr(first, f.name), getattr(second, f.name)
        out = np.empty((n, *a.shape[1:]), dtype=np.result_type(a.dtype, c.dtype))
        out[coarse], out[rest] = a, c
        merged.append(out)
    return StaticOptimizationResult(*merged)


def solve_cubic(H, b, lo, hi, reserve_weight=None, tol=TOLERANCE, max_iter=MAX_ITERATIONS,
                mu0=None) -> StaticOptimizationResult:
    """Minimize sum sigma^3 [MPa^3] subject to H sigma (+ rho) = b, lo <= sigma <= hi, for every frame.

    Parameters
    ----------
    H : (N, 3, 9) moment arms times areas [N m / MPa]; b : (N, 3) torques [N m]; lo, hi : bounds [MPa]
    reserve_weight : float or None
        Penalty c on reserve torques (cost c sum rho^2); None: no reserves, infeasible frames flagged.
    tol : float
        Torque-balance tolerance relative to 1 + |b| [N m].
    max_iter : int
        Newton iterations at most.
    mu0 : (N, 3) or None
        Starting multipliers (rows with NaN start cold, from the lifted least-norm stresses).

    Returns
    -------
    StaticOptimizationResult
        sigma [Pa], status Status codes (OK, INFEASIBLE, NOT_CONVERGED), mu [MPa^3 / (N m)].
    """
    n, k, m = H.shape
    c = reserve_weight
    P = _pair_products(H)  # the curvature H diag(w) H^T is then one product per iteration
    diagonal = (_PAIRS3 if k == 3 else _pairs(k))[2]
    # start: least-norm stresses lifted into the box, then the multipliers that make them stationary
    factors, det = _factor(P.sum(axis=2), k)
    s0 = np.minimum(np.maximum(_rmatvec(H, _solve_factored(factors, det, b)), lo), hi)  # np.clip's value
    s0 = np.maximum(s0, lo + 0.05 * (hi - lo))
    mu = _solve_factored(factors, det, _matvec(H, 3 * s0**2))
    if mu0 is not None:
        warm = np.isfinite(mu0).all(axis=1)
        mu[warm] = mu0[warm]
    g, s, w, mb = _dual_terms(mu, H, b, lo, hi, c)
    iterations = np.full(n, max_iter)
    scale = 1.0 + _max_last(np.abs(b))
    certified = np.zeros(n, dtype=bool)
    idx = np.arange(n)
    # the frames still iterating (compacted once enough have left); a frame's results are written out as it leaves
    active = [idx, H, P, s, mu, b, g, w, mb, scale]
    alive = np.ones(n, dtype=bool)  # rows of the active arrays still iterating; the others stay put until compacted
    every = True  # whether all active rows are alive
    for it in range(max_iter):
        idx, Ha, Pa, sa, mua, ba, ga, wa, mba, sc = active
        grad = ba - _matvec(Ha, sa)
        if c is not None:
            grad -= mua / (2 * c)
        keep = _max_last(np.abs(grad)) > tol * sc
        if not every:
            keep &= alive
        if c is None:
            # Farkas certificate: mu^T b > max over the box of mu^T H sigma proves that no stress can do it
            reach = _sum_last(np.maximum(lo * wa, hi * wa))
            proof = keep & (mba - reach > 1e-9 * _max_last(np.abs(mua)) * sc)
            if proof.any():
                certified[idx[proof]] = True
                keep ^= proof  # proof is within keep: keep & ~proof
        gone = ~keep if every else alive & ~keep
        left = gone.any()
        if left:
            s[idx[gone]], mu[idx[gone]], iterations[idx[gone]] = sa[gone], mua[gone], it
        if not keep.any():
            break
        if left:
            alive, every = keep, False
            if keep.sum() < COMPACT * len(keep):  # gather the rows still iterating once enough have left
                active = [x[keep] for x in active]
                idx, Ha, Pa, sa, mua, ba, ga, wa, mba, sc = active
                grad, alive, every = grad[keep], alive[keep], True
        free = (sa > lo) & (sa < hi)
        # semismooth Newton: at a bound the box minimizer is flat (derivative 0); where the free stresses do not
        # span the three torques, a small positive curvature on the bounded ones keeps the 3 x 3 system definite,
        # so every step is an ascent direction of the concave dual
        inv = 1.0 / (6.0 * np.maximum(sa, lo))
        hess = _curvature(Pa, np.where(free, inv, 0.0))
        if c is not None:
            hess[:, diagonal] += 1.0 / (2 * c)
        tr = (hess[:, 0] + hess[:, 3] + hess[:, 5] if k == 3 else hess[:, diagonal].sum(axis=1)) / k  # (a + d) + f
        factors, det = _factor(hess, k)
        weak = det <= 1e-9 * tr**k
        if weak.any():
            hess[weak] += _curvature(Pa[weak], np.where(free[weak], 0.0, BOUND_CURVATURE * inv[weak]))
            factors, det = _factor(hess, k)
        step = _solve_factored(factors, det, grad)
        if not every:
            step[~alive] = 0.0  # rows that have left keep their point (and pass the test below: no backtracking)
        # backtracking on the concave dual: accept the largest t in 1, 1/2, ... that does not decrease it
        mu_new = mua + step
        new = list(_dual_terms(mu_new, Ha, ba, lo, hi, c))
        bad = np.flatnonzero(new[0] < ga - 1e-14 * (1 + np.abs(ga)))
        if bad.size:
            mu_new[bad], *rest = _backtrack_terms(mua[bad], step[bad], ga[bad], Ha[bad], ba[bad], lo, hi, c)
            for x, y in zip(new, rest, strict=True):
                x[bad] = y
        active = [idx, Ha, Pa, new[1], mu_new, ba, new[0], new[2], new[3], sc]
    else:
        s[active[0]], mu[active[0]] = active[3], active[4]
    reserve = mu / (2 * c) if c is not None else np.zeros((n, k))
    primal, dual = kkt_residuals(H, b, s, mu, lo, hi, reserve if c is not None else None)
    status = new_status(n)
    status[~(primal <= tol * scale * 10)] = Status.NOT_CONVERGED  # NaN residuals too
    status[certified] = Status.INFEASIBLE
    for f in np.flatnonzero(status == Status.NOT_CONVERGED):
        if c is None and not _feasible(H[f], b[f], lo, hi):
            status[f] = Status.INFEASIBLE
    sigma = np.where((status == Status.INFEASIBLE)[:, None], np.nan, s)
    objective = np.sum(sigma**3, axis=1)
    if c is not None:
        objective = objective + c * np.sum(reserve**2, axis=1)
    return StaticOptimizationResult.from_solver(sigma, reserve, mu, status, primal, dual, iterations, objective)


