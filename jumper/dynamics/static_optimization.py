"""Static optimization of the supporting-leg muscles (Blajer 2013, Eq. 19), vectorized over frames.

Per frame: minimize J(sigma) subject to ``R (A sigma) = tau''`` (hip, knee, ankle) and
``sigma_min <= sigma <= sigma_max``. Eq. 19 writes the equality as ``G tau'' = H sigma`` with
``G = B''^T D (D^T M D)^-1 D^T B''`` and ``H = G R A``; G is symmetric positive definite, so both forms have the
same feasible set (proven numerically in the tests). Stresses are handled in MPa inside the solvers.

Criteria
--------
``"cubic"`` (the paper's, Crowninshield & Brand 1981): sum sigma^3. Solved exactly through its dual: for
multipliers mu the box minimizer is ``sigma_j = clip(sqrt(max(w_j, 0) / 3), lo, hi)`` with ``w = H^T mu``; the
concave dual is maximized by a damped Newton method on all frames at once (3 x 3 systems).
``"squared"``: sum sigma^2, one QP per frame through qpsolvers' ``proxqp`` backend.
``"minmax"``: the smallest peak stress (an LP per frame, HiGHS), then the smallest sum of squares at that peak.

Frames whose torques the muscles cannot produce within the bounds are never clipped silently: they get the status
``"infeasible"``, NaN stresses, and, only if ``reserve_weight`` is given, penalized reserve torques
(cost ``reserve_weight * sum rho^2`` [1/(N m)^2 in MPa^3 units]) that keep them solvable and are reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumper.errors import JumperError

CRITERIA = ("cubic", "squared", "minmax")
TOLERANCE = 1e-11
"""Torque-balance tolerance of the cubic solver, relative to (1 + |tau''|) [N m]."""
MAX_ITERATIONS = 100
BOUND_CURVATURE = 1e-6
"""Relative curvature given to stresses at a bound in the Newton matrix (see :func:`solve_cubic`)."""
WARM_STRIDE = 8
"""Every 8th frame is solved before its neighbours, which start from its multipliers (:func:`solve_cubic_series`)."""
WARM_MIN = 1500
"""Frames from which :func:`solve_cubic_series` warm-starts; shorter series are solved cold in one call, which costs
less there (measured on smooth motion, warm against cold: 31 / 22 us/frame at 200 frames, 17 / 15 at 1000, 13 / 15
at 2000, 9 / 11 at 5000)."""


@dataclass
class StaticOptimizationResult:
    """Per-frame solution of Eq. 19.

    Attributes
    ----------
    sigma : (N, 9) stresses [Pa] (NaN where infeasible without reserves)
    reserve : (N, 3) reserve torques [N m] (zeros unless requested)
    mu : (N, 3) multipliers of the torque equalities [MPa^3 per N m] (cubic only, else NaN)
    status : (N,) str: "ok", "infeasible", "not converged"
    primal_residual : (N,) |H sigma + reserve - tau''|_inf [N m]
    dual_residual : (N,) largest violation of stationarity / bound-multiplier signs [MPa^2] (cubic), else NaN
    iterations : (N,) Newton iterations used (cubic)
    objective : (N,) criterion value in MPa units
    """

    sigma: np.ndarray
    reserve: np.ndarray
    mu: np.ndarray
    status: np.ndarray
    primal_residual: np.ndarray
    dual_residual: np.ndarray
    iterations: np.ndarray
    objective: np.ndarray


def _box_minimizer(w, lo, hi):
    return np.clip(np.sqrt(np.maximum(w, 0.0) / 3.0), lo, hi)


def _solve3(A, r):
    """Solve a batch of symmetric 3 x 3 systems A x = r (Cramer's rule: faster than LAPACK for tiny systems)."""
    a, b_, c = A[:, 0, 0], A[:, 0, 1], A[:, 0, 2]
    d, e, f = A[:, 1, 1], A[:, 1, 2], A[:, 2, 2]
    c00, c01, c02 = d * f - e * e, c * e - b_ * f, b_ * e - c * d
    c11, c12, c22 = a * f - c * c, b_ * c - a * e, a * d - b_ * b_
    det = a * c00 + b_ * c01 + c * c02
    x0 = c00 * r[:, 0] + c01 * r[:, 1] + c02 * r[:, 2]
    x1 = c01 * r[:, 0] + c11 * r[:, 1] + c12 * r[:, 2]
    x2 = c02 * r[:, 0] + c12 * r[:, 1] + c22 * r[:, 2]
    return np.stack((x0, x1, x2), axis=1) / det[:, None]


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
    w = _rmatvec(H, mu)
    s = _box_minimizer(w, lo, hi)
    g = np.sum(s**3 - w * s, axis=1) + np.sum(mu * b, axis=1)
    if c_res is not None:
        g -= np.sum(mu**2, axis=1) / (4 * c_res)
    return g, s


def kkt_residuals(H, b, sigma_mpa, mu, lo, hi, reserve=None):
    """Primal |H sigma + rho - b| [N m] and dual residuals [MPa^2] of the cubic problem, each (N,).

    Stationarity: 3 sigma^2 - H^T mu = z_lo - z_hi with z_lo >= 0 only at the lower bound and z_hi >= 0 only at
    the upper one. The dual residual is the largest violation of these sign conditions.
    """
    r = np.einsum("nkm,nm->nk", H, sigma_mpa) - b
    if reserve is not None:
        r = r + reserve
    primal = np.abs(r).max(axis=1)
    grad = 3 * sigma_mpa**2 - np.einsum("nkm,nk->nm", H, mu)
    span = hi - lo
    at_lo = sigma_mpa <= lo + 1e-12 * span
    at_hi = sigma_mpa >= hi - 1e-12 * span
    viol = np.where(at_lo, np.maximum(-grad, 0.0), np.where(at_hi, np.maximum(grad, 0.0), np.abs(grad)))
    return primal, viol.max(axis=1)


def _feasible(H, b, lo, hi) -> bool:
    from scipy.optimize import linprog

    res = linprog(np.zeros(H.shape[1]), A_eq=H, b_eq=b, bounds=[(lo, hi)] * H.shape[1], method="highs")
    return res.status == 0


def solve_cubic_series(H, b, lo, hi, reserve_weight=None, stride=WARM_STRIDE,
                       min_frames=WARM_MIN) -> StaticOptimizationResult:
    """:func:`solve_cubic` on frames in time order, warm-started from their neighbours (same solutions).

    Every ``stride``-th frame is solved first (recursively, the same way), and each other frame starts Newton from
    the multipliers of the nearest of those, if it solved "ok" and its torques are within 20 % of the frame's (a
    cold start otherwise; when most frames are unlike their neighbour, e.g. random states, all start cold). On
    smooth motion the dual optimum moves little between frames, so most converge in 3 iterations instead of 6-8; each
    frame still meets the same KKT tolerance, so the result agrees with cold starts to that tolerance. Series (and
    coarse levels) shorter than ``min_frames`` are solved cold in one call.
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
    mu0 = np.where((first.status == "ok")[:, None], first.mu, np.nan)[nearest[rest]]
    mu0[unlike] = np.nan
    second = solve_cubic(H[rest], b[rest], lo, hi, reserve_weight, mu0=mu0)
    merged = []
    for a, c in zip(_fields_of(first), _fields_of(second), strict=True):
        out = np.empty((n, *a.shape[1:]), dtype=np.result_type(a.dtype, c.dtype))
        out[coarse], out[rest] = a, c
        merged.append(out)
    return StaticOptimizationResult(*merged)


def _fields_of(result: StaticOptimizationResult) -> tuple:
    """Return the fields of a result in declaration order (no deep copy, unlike ``dataclasses.astuple``)."""
    from dataclasses import fields

    return tuple(getattr(result, f.name) for f in fields(result))


def solve_cubic(H, b, lo, hi, reserve_weight=None, tol=TOLERANCE, max_iter=MAX_ITERATIONS, mu0=None):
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
    """
    n, k, m = H.shape
    c = reserve_weight
    eye = np.eye(k)
    HHt = _gram(H)
    solve = _solve3 if k == 3 else (lambda A, r: np.linalg.solve(A, r[..., None])[..., 0])
    # start: least-norm stresses lifted into the box, then the multipliers that make them stationary
    s0 = np.clip(_rmatvec(H, solve(HHt, b)), lo, hi)
    s0 = np.maximum(s0, lo + 0.05 * (hi - lo))
    mu = solve(HHt, _matvec(H, 3 * s0**2))
    if mu0 is not None:
        warm = np.isfinite(mu0).all(axis=1)
        mu[warm] = mu0[warm]
    g, s = _dual_value(mu, H, b, lo, hi, c)
    iterations = np.zeros(n, dtype=int)
    scale = 1.0 + np.abs(b).max(axis=1)
    certified = np.zeros(n, dtype=bool)
    idx = np.arange(n)
    # the frames still iterating, compacted only when some have finished (no gather while all are running)
    Ha, sa, mua, ba, ga, sc = H, s, mu, b, g, scale
    for _ in range(max_iter):
        rho = mua / (2 * c) if c is not None else 0.0
        grad = ba - _matvec(Ha, sa) - rho
        keep = np.abs(grad).max(axis=1) > tol * sc
        if c is None:
            # Farkas certificate: mu^T b > max over the box of mu^T H sigma proves that no stress can do it
            w = _rmatvec(Ha, mua)
            reach = np.sum(np.maximum(lo * w, hi * w), axis=1)
            proof = keep & (np.sum(mua * ba, axis=1) - reach > 1e-9 * np.abs(mua).max(axis=1) * sc)
            certified[idx[proof]] = True
            keep &= ~proof
        if not keep.any():
            break
        if not keep.all():
            idx, Ha, sa, mua, ba, ga, sc, grad = (x[keep] for x in (idx, Ha, sa, mua, ba, ga, sc, grad))
        free = (sa > lo) & (sa < hi)
        # semismooth Newton: at a bound the box minimizer is flat (derivative 0); where the free stresses do not
        # span the three torques, a small positive curvature on the bounded ones keeps the 3 x 3 system definite,
        # so every step is an ascent direction of the concave dual
        inv = 1.0 / (6.0 * np.maximum(sa, lo))
        hess = _gram(Ha, np.where(free, inv, 0.0))
        if c is not None:
            hess = hess + eye / (2 * c)
        tr = np.trace(hess, axis1=1, axis2=2) / k
        weak = _det(hess) <= 1e-9 * tr**k
        if weak.any():
            hw = Ha[weak]
            hess[weak] += _gram(hw, np.where(free[weak], 0.0, BOUND_CURVATURE * inv[weak]))
        step = solve(hess, grad)
        # backtracking on the concave dual: accept the largest t in 1, 1/2, ... that does not decrease it
        t = np.ones(len(idx))
        mu_new = mua + step
        g_new, s_new = _dual_value(mu_new, Ha, ba, lo, hi, c)
        for _ in range(40):
            bad = g_new < ga - 1e-14 * (1 + np.abs(ga))
            if not bad.any():
                break
            t[bad] *= 0.5
            mu_try = mua[bad] + t[bad, None] * step[bad]
            g_try, s_try = _dual_value(mu_try, Ha[bad], ba[bad], lo, hi, c)
            mu_new[bad], g_new[bad], s_new[bad] = mu_try, g_try, s_try
        mu[idx], g[idx], s[idx] = mu_new, g_new, s_new
        mua, ga, sa = mu_new, g_new, s_new
        iterations[idx] += 1
    reserve = mu / (2 * c) if c is not None else np.zeros((n, k))
    primal, dual = kkt_residuals(H, b, s, mu, lo, hi, reserve if c is not None else None)
    status = np.where(primal <= tol * scale * 10, "ok", "not converged").astype(object)
    status[certified] = "infeasible"
    for f in np.flatnonzero(status == "not converged"):
        if c is None and not _feasible(H[f], b[f], lo, hi):
            status[f] = "infeasible"
    sigma = s.copy()
    sigma[status == "infeasible"] = np.nan
    objective = np.sum(sigma**3, axis=1)
    if c is not None:
        objective = objective + c * np.sum(reserve**2, axis=1)
    return StaticOptimizationResult(sigma * 1e6, reserve, mu, status.astype(str), primal, dual, iterations, objective)


def solve_squared(H, b, lo, hi):
    """Minimize sum sigma^2 per frame with qpsolvers' proxqp backend."""
    import qpsolvers

    n, k, m = H.shape
    sigma = np.full((n, m), np.nan)
    status = np.empty(n, dtype=object)
    P = 2.0 * np.eye(m)
    zero = np.zeros(m)
    for f in range(n):
        x = qpsolvers.solve_qp(P, zero, A=H[f], b=b[f], lb=np.full(m, lo), ub=np.full(m, hi), solver="proxqp",
                               eps_abs=1e-11, eps_rel=0.0)
        if x is None or np.abs(H[f] @ x - b[f]).max() > 1e-6 * (1 + np.abs(b[f]).max()):
            status[f] = "infeasible" if not _feasible(H[f], b[f], lo, hi) else "not converged"
        else:
            sigma[f], status[f] = np.clip(x, lo, hi), "ok"
    return _finish(H, b, sigma, status, np.sum(sigma**2, axis=1))


def solve_minmax(H, b, lo, hi):
    """Smallest peak stress per frame (LP, HiGHS), then the least sum of squares at that peak (QP, proxqp)."""
    import qpsolvers
    from scipy.optimize import linprog

    n, k, m = H.shape
    sigma = np.full((n, m), np.nan)
    status = np.empty(n, dtype=object)
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    A_ub = np.hstack((np.eye(m), -np.ones((m, 1))))
    for f in range(n):
        res = linprog(cost, A_ub=A_ub, b_ub=np.zeros(m), A_eq=np.hstack((H[f], np.zeros((k, 1)))), b_eq=b[f],
                      bounds=[(lo, hi)] * m + [(lo, hi)], method="highs")
        if res.status != 0:
            status[f] = "infeasible" if res.status == 2 else "not converged"
            continue
        peak = res.x[-1] * (1 + 1e-9) + 1e-12
        x = qpsolvers.solve_qp(2.0 * np.eye(m), np.zeros(m), A=H[f], b=b[f], lb=np.full(m, lo),
                               ub=np.full(m, min(peak, hi)), solver="proxqp", eps_abs=1e-11, eps_rel=0.0)
        sigma[f] = res.x[:m] if x is None else np.clip(x, lo, hi)
        status[f] = "ok"
    return _finish(H, b, sigma, status, np.nanmax(sigma, axis=1))


def _finish(H, b, sigma, status, objective):
    n = len(b)
    primal = np.abs(np.einsum("nkm,nm->nk", H, np.nan_to_num(sigma)) - b).max(axis=1)
    nan = np.full(n, np.nan)
    return StaticOptimizationResult(sigma * 1e6, np.zeros((n, 3)), np.full((n, 3), np.nan), status.astype(str),
                                    primal, nan, np.zeros(n, dtype=int), objective)


def static_optimization(moment_arms, torques, areas, stress_min, stress_max, criterion="cubic",
                        reserve_weight=None) -> StaticOptimizationResult:
    """Distribute supporting-leg torques into muscle stresses (Eq. 19).

    Parameters
    ----------
    moment_arms : (N, 3, 9) [m]; torques : (N, 3) tau'' [N m]; areas : (9,) [m^2]; stress bounds [Pa]
    criterion : "cubic" | "squared" | "minmax"
    reserve_weight : penalty on reserve torques (cubic only) or None
    """
    if criterion not in CRITERIA:
        raise JumperError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if reserve_weight is not None and (criterion != "cubic" or not reserve_weight > 0):
        raise JumperError("reserve torques need criterion 'cubic' and a positive reserve_weight")
    H = moment_arms * (np.asarray(areas) * 1e6)[None, None, :]  # N m per MPa
    lo, hi = stress_min / 1e6, stress_max / 1e6
    b = np.asarray(torques, dtype=float)
    if len(b) == 0:
        empty = np.zeros((0, H.shape[2]))
        return StaticOptimizationResult(empty, np.zeros((0, 3)), np.zeros((0, 3)), np.array([], dtype=str),
                                        np.zeros(0), np.zeros(0), np.zeros(0, dtype=int), np.zeros(0))
    if criterion == "cubic":
        return solve_cubic_series(H, b, lo, hi, reserve_weight)
    if criterion == "squared":
        return solve_squared(H, b, lo, hi)
    return solve_minmax(H, b, lo, hi)
