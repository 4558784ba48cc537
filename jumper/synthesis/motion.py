"""Kinematics of the two kinds of phases of a synthetic motion, vectorized over times.

Contact: the point P of the supporting foot is fixed on the ground; the hinge angles and the foot's absolute angle
are prescribed, so every segment follows (q, v, a exactly, P_dot = P_ddot = 0).
Flight: the hinge angles are prescribed; the centre of mass follows the parabola of its take-off state and the
angular momentum about it keeps its take-off value: theta_1_dot = (L0 - L_hinges) / I_c is integrated by
Gauss-Legendre quadrature (10 nodes per sample interval: exact to round-off for these smooth integrands), and
theta_1_ddot follows from dL/dt = 0.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from jumper.errors import JumperError
from jumper.model.kinematics import (
    angular_momentum,
    centre_of_mass,
    cross,
    p_from_q,
    point_kinematics,
    q_from_angles,
    rigid_velocity_acceleration,
)
from jumper.model.loading import GRAVITY
from jumper.model.names import LEG_SEGMENTS
from jumper.synthesis.curves import bump, bumped, triple
from jumper.synthesis.limits import joint_bounds

G_VEC = np.array([0.0, -GRAVITY])


def _root_from_angles(model, theta1, phi):
    return q_from_angles(model, np.zeros((len(phi), 2)), theta1, phi)


def contact_state(model, side, P, theta_foot, phi, point_xy=None):
    """(q, v, a) (each (N, 16)) with a point of the ``side`` foot following ``P`` on the ground.

    ``P`` is a (position, velocity, acceleration) triple of (N, 2) arrays (a planted foot: velocity and
    acceleration zero); ``theta_foot`` and ``phi`` are (value, rate, acceleration) triples of the foot's absolute
    angle (N,) and of the hinge angles (N, 13) about +Z in paper order; ``point_xy`` (2,) [m] is the point in the
    foot's frame (default: the contact point P, ``model.contact_xy[side]``; the heel or toe landmark for a foot
    pinned there).
    """
    foot = LEG_SEGMENTS[side][2]
    path = model.path_to[foot, 1:]  # hinges between the head and the foot
    th, thd, thdd = theta_foot
    ph, phd, phdd = phi
    q = _root_from_angles(model, th - ph @ path, ph)
    v = _root_from_angles(model, thd - phd @ path, phd)
    a = _root_from_angles(model, thdd - phdd @ path, phdd)
    xy = model.contact_xy[side] if point_xy is None else point_xy
    pos, vel, acc = point_kinematics(model, q, v, a, foot, xy)
    P_pos, P_vel, P_acc = P
    q[:, :2] = P_pos - pos
    v[:, :2] = P_vel - vel
    # the translation of T adds no centripetal term, so the acceleration of P shifts by a_T exactly
    a[:, :2] = P_acc - acc
    return q, v, a


def angular_momentum_terms(model, q, v_hinge):
    """L about the centre of mass split as L = I_c theta_1_dot + L_h: returns (I_c, L_h), each (N,)."""
    n = len(q)
    v_unit = np.zeros((n, 16))
    v_unit[:, 2] = 1.0
    return angular_momentum(model, q, v_unit), angular_momentum(model, q, v_hinge)


def momentum_rate(model, q, v, a):
    """dL/dt about the centre of mass (N,) [N m] (the external moment about the COM the motion needs)."""
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    m = model.masses
    C = np.stack((p[:, 0::3], p[:, 1::3]), axis=-1)
    A = np.stack((p_ddot[:, 0::3], p_ddot[:, 1::3]), axis=-1)
    c = (C * m[:, None]).sum(1) / m.sum()
    return (m * cross(C - c[:, None], A)).sum(1) + (model.inertias * p_ddot[:, 2::3]).sum(1)


_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


def flight_state(model, t0, state0, times, phi_of_t):
    """(q, v, a) at ``times`` (N,) of a flight starting at ``t0`` in ``state0`` = (q0, v0) (each (16,)).

    ``phi_of_t(t)`` returns the hinge (value, rate, acceleration), each (len(t), 13).
    """
    q0, v0 = (np.asarray(x, dtype=float)[None] for x in state0)
    c0, cd0, _ = centre_of_mass(model, q0, v0, np.zeros_like(v0))
    c0, cd0 = c0[0], cd0[0]

    L0 = angular_momentum(model, q0, v0)[0]
    times = np.asarray(times, dtype=float)

    def theta1_dot(t):
        ph, phd, _ = phi_of_t(t)
        q = _root_from_angles(model, np.zeros(len(t)), ph)
        v = _root_from_angles(model, np.zeros(len(t)), phd)
        inertia, L_h = angular_momentum_terms(model, q, v)
        return (L0 - L_h) / inertia

    # theta_1 by composite Gauss-Legendre quadrature over [t0, t_1], [t_1, t_2], ... (times sorted)
    order = np.argsort(np.abs(times - t0))  # outward from t0: works forwards and backwards in time
    ts = times[order]
    edges = np.r_[t0, ts]
    lo, hi = edges[:-1], edges[1:]
    half, mid = (hi - lo) / 2, (hi + lo) / 2
    nodes = (mid[:, None] + half[:, None] * _GL_X[None, :]).ravel()
    vals = theta1_dot(nodes).reshape(len(ts), -1)
    increments = (vals * _GL_W[None, :]).sum(1) * half
    theta1 = np.empty_like(times)
    theta1[order] = q0[0, 2] + np.cumsum(increments)

    ph, phd, phdd = phi_of_t(times)
    n = len(times)
    q = _root_from_angles(model, theta1, ph)
    inertia, L_h = angular_momentum_terms(model, q, _root_from_angles(model, np.zeros(n), phd))
    v = _root_from_angles(model, (L0 - L_h) / inertia, phd)
    a = _root_from_angles(model, np.zeros(n), phdd)
    a[:, 2] = -momentum_rate(model, q, v, a) / inertia  # dL/dt = 0, linear in theta_1_ddot
    dt = times - t0
    c = c0 + cd0 * dt[:, None] + 0.5 * G_VEC * dt[:, None] ** 2
    cd = cd0 + G_VEC * dt[:, None]
    com_rel, vel_rel, acc_rel = centre_of_mass(model, q, v, a)  # with T = 0, v_T = 0, a_T = 0
    q[:, :2] = c - com_rel
    v[:, :2] = cd - vel_rel
    a[:, :2] = G_VEC - acc_rel
    return q, v, a


QUADRATURE_GAP = 0.01
"""Longest step [s] between the times at which a flight is evaluated (its root angle is integrated between them by
Gauss-Legendre quadrature, :func:`jumper.synthesis.motion.flight_state`): wider gaps get evenly spaced interior
times, so a few sparse times come out as accurate as the 100 Hz files (which have no wider gap)."""


def flight_evaluator(model, t0, state, phi, knots=()):
    """Return the evaluator t -> (q, v, a) of a flight from ``state`` (q, v) at t0; ``phi`` a spline or a phi_of_t function.

    The root angle is integrated between consecutive evaluation times (:func:`flight_state`), so the evaluator
    adds the curve's ``knots`` [s] (where its acceleration may step: Gauss-Legendre converges slowly across a kink)
    and fills gaps wider than :data:`QUADRATURE_GAP`, and returns the requested times only.
    """
    phi_of_t = phi if not hasattr(phi, "derivative") else (lambda s: triple(phi, s))
    knots = np.asarray(knots, dtype=float)

    def evaluate(t):
        t = np.asarray(t, dtype=float)
        lo, hi = min(t0, float(t.min())), max(t0, float(t.max()))
        ordered = np.unique(np.r_[t0, t, knots[(knots > lo) & (knots < hi)]])
        fill = [np.linspace(a, b, int(np.ceil((b - a) / QUADRATURE_GAP)) + 1)[1:-1]
                for a, b in zip(ordered[:-1], ordered[1:], strict=True) if b - a > QUADRATURE_GAP + 1e-9]
        times = np.unique(np.concatenate([ordered, *fill]))
        rows = np.searchsorted(times, t)
        return tuple(x[rows] for x in flight_state(model, t0, state, times, phi_of_t))

    return evaluate


def stance_state(model, side, P, theta_foot, theta_trunk, com, phi, iterations=30, point_xy=None):
    """(q, v, a) of a contact in which P, the foot and trunk angles and the centre of mass are all prescribed.

    The stance hip, knee and ankle angles are the unknowns: the hip closes the angle chain
    (theta_foot - theta_trunk = ankle + knee + hip) and the knee and ankle put the centre of mass on ``com``
    (Newton on the 2 x 2 system, frame by frame, vectorized). Rates and accelerations follow exactly from the
    linear relations c_dot = J u_dot + c_dot|u_dot=0 and c_ddot = J u_ddot + c_ddot|u_ddot=0. All inputs are
    (value, rate, acceleration) triples: P and com (N, 2), angles (N,), phi (N, 13) (stance entries: first guess);
    ``point_xy`` as in :func:`contact_state` (the foot's point that follows ``P``).

    Raises ``JumperError`` if the centre of mass is out of the leg's reach.
    """
    hip, knee, ankle = LEG_JOINTS_INDEX[side]
    n = len(theta_foot[0])
    ph = [np.array(x, dtype=float) for x in phi]

    def close_hip(level):
        ph[level][:, hip] = theta_foot[level] - theta_trunk[level] - ph[level][:, knee] - ph[level][:, ankle]

    def com_of():
        q, v, a = contact_state(model, side, P, theta_foot, tuple(ph), point_xy)
        return q, v, a, centre_of_mass(model, q, v, a)

    def jacobian():
        cols = []
        saved = ph[1].copy()
        for j in (knee, ankle):
            ph[1] = np.zeros_like(saved)
            ph[1][:, j] = 1.0
            ph[1][:, hip] = -1.0
            q, v, a = contact_state(model, side, (P[0], np.zeros_like(P[1]), np.zeros_like(P[2])),
                                    (theta_foot[0], np.zeros(n), np.zeros(n)), tuple(ph), point_xy)
            cols.append(centre_of_mass(model, q, v, a)[1])
        ph[1] = saved
        return np.stack(cols, axis=-1)  # (N, 2, 2)

    for _ in range(iterations):
        close_hip(0)
        c = com_of()[3][0]
        r = com[0] - c
        if np.abs(r).max() < 1e-13:
            break
        du = np.linalg.solve(jacobian(), r[..., None])[..., 0]
        du *= np.minimum(1.0, 0.2 / np.maximum(np.abs(du).max(axis=1, keepdims=True), 1e-300))  # damped
        ph[0][:, knee] += du[:, 0]
        ph[0][:, ankle] += du[:, 1]
    else:
        raise JumperError(f"synthesis: the centre of mass is out of reach of the {side} stance leg")
    close_hip(0)
    J = jacobian()
    for level in (1, 2):
        ph[level][:, knee] = 0.0
        ph[level][:, ankle] = 0.0
        close_hip(level)
        q, v, a, (c, cv, ca) = com_of()
        target = com[level] - (cv if level == 1 else ca)
        du = np.linalg.solve(J, target[..., None])[..., 0]
        ph[level][:, knee], ph[level][:, ankle] = du[:, 0], du[:, 1]
        close_hip(level)
    return contact_state(model, side, P, theta_foot, tuple(ph), point_xy)


LEG_JOINTS_INDEX = {"right": (7, 8, 9), "left": (10, 11, 12)}


BUMP_INSIDE = np.radians(0.25)
"""Margin [rad] inside each hinge's range that the landing bump keeps (frames between the grid's times)."""


def landing_grid(times) -> np.ndarray:
    """Return the times (32 per node interval, without the first) on which a flight's landing angle is integrated.

    :func:`landing_bump` lands the flight on this grid, so the touch-down state is evaluated on it too.
    """
    return np.linspace(times[0], times[-1], 32 * (len(times) - 1) + 1)[1:]


def bump_bounds(model, times, phi, t) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (13,), (13,) [rad] on the landing bump's c that keep phi + c b(s) in the hinges' ranges on t (M,).

    The ranges are :func:`jumper.synthesis.limits.joint_bounds` less :data:`BUMP_INSIDE` on each side; where phi is
    already outside, no further out. b = 64 s^3 (1 - s)^3 >= 0, so each hinge's rows are a box on c_j: the lower
    bound max_t (min(lo, phi) - phi) / b <= 0, the upper min_t (max(hi, phi) - phi) / b >= 0.
    """
    lo, hi = joint_bounds(model)
    lo, hi = lo + BUMP_INSIDE, hi - BUMP_INSIDE
    b = bump(t, times[0], times[-1])
    x = np.asarray(phi(t), dtype=float)
    rows = b > 0
    low = ((np.minimum(lo, x) - x)[rows] / b[rows, None]).max(0, initial=-np.inf)
    up = ((np.maximum(hi, x) - x)[rows] / b[rows, None]).min(0, initial=np.inf)
    return low, up


SOFT_NORM = 1e-6
"""Weight of |c|^2 against the squared excess beyond the box in :func:`bump_step`'s fallback."""


def bump_step(g, rhs, low, up) -> np.ndarray:
    """Return the least c (n,) with g c = rhs within the box [low, up]; where none is, the least excess beyond it.

    The fallback minimizes |e|^2 + SOFT_NORM |c|^2 with low - e <= c <= up + e, e >= 0, g c = rhs: the hinges
    the box still lets move take the step first, and the rest is spread so that the squared excess is least (the
    minimum-norm step c = rhs g / |g|^2 used before ignored the box altogether). Both by qpsolvers' proxqp.
    """
    n = len(g)
    A, b = np.asarray(g, dtype=float)[None], np.array([float(rhs)])
    boxed = qpsolvers.solve_qp(np.eye(n), np.zeros(n), A=A, b=b, lb=low, ub=up, solver="proxqp", eps_abs=1e-12,
                               eps_rel=0.0, max_iter=10_000)
    if boxed is not None and abs(A[0] @ boxed - b[0]) <= 1e-9 * (1 + abs(b[0])):
        return boxed
    eye, zero = np.eye(n), np.zeros((n, n))
    rows = [np.hstack([eye, -eye])[np.isfinite(up)], np.hstack([-eye, -eye])[np.isfinite(low)]]
    limits = np.concatenate([up[np.isfinite(up)], -low[np.isfinite(low)]])
    P = np.diag(np.r_[np.full(n, SOFT_NORM), np.ones(n)])
    x = qpsolvers.solve_qp(P, np.zeros(2 * n), G=np.vstack(rows), h=limits, A=np.hstack([A, zero[:1]]), b=b,
                           lb=np.r_[np.full(n, -np.inf), np.zeros(n)], solver="proxqp", eps_abs=1e-12, eps_rel=0.0,
                           max_iter=10_000)
    if x is None:
        return rhs * A[0] / (A[0] @ A[0])
    return x[:n]


def landing_bump(model, times, start, phi, theta_td, name):
    """Return the bump c (13,) on phi (:func:`jumper.synthesis.curves.bumped`) landing the flight at theta_td.

    Newton steps on the root angle at the touch-down, each the least |c| (2-norm) meeting its linearization within
    :func:`bump_bounds` (qpsolvers' proxqp; 13 variables, one equality), so the bump takes no hinge out of its range
    (the minimum-norm step alone put the 2026-12-25 rebuild's knees 7 deg past theirs); where the bounds leave no
    solution, the least excess beyond them (:func:`bump_step`).
    """
    grid = landing_grid(times)
    low, up = bump_bounds(model, times, phi, grid)

    def end_theta(c):
        return flight_state(model, times[0], start, grid, bumped(phi, times[0], times[-1], c))[0][-1, 2]

    c = np.zeros(13)
    for _ in range(30):
        res = end_theta(c) - theta_td
        if abs(res) < 1e-12:
            return c
        g = np.array([(end_theta(c + 1e-4 * e) - end_theta(c - 1e-4 * e)) / 2e-4 for e in np.eye(13)])
        c = bump_step(g, g @ c - res, low, up)
    raise JumperError(f"committed motion: the {name} flight's root angle misses the touch-down by {res:.2e} rad")
