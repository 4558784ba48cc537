"""Curves of a committed motion through a solver's nodes: splines, reference rates, bumps, the reaction in its cone.

The push-off correction of a contact (:func:`least_push_off`): the reaction reshaped so that the stance knee and
ankle keep their signs.

Why: the solver holds tau_knee >= 0 and tau_ankle <= 0 (+Z) only at its nodes (:mod:`jumper.synthesis.
plausibility`), and there partly through the odd-even mode of its trapezoidal accelerations (the neck's and the
root's node accelerations zig-zag by +-500 rad/s^2). The smooth motion through the same nodes
(:mod:`jumper.synthesis.committed`) has the same reaction and configurations within 1 deg, yet its knee torque
flexes by up to 56 / 61 N m (step / jump; 1 kHz grid from 5 ms after flat foot), mostly in the ball sub-phase: with
the reaction and the pressure centre (the toe) fixed, the knee torque is the reaction's moment about the knee, and
the free hinges move the knee too little to change it (a 0.05 rad bump on any of them: <= 2 N m; on the foot angle
10-15 N m, but lowering the heel leaves the stretched leg out of reach). The lever is the reaction itself.

The correction adds to the centre of mass's acceleration

    d_ddot(t) = w(t) sum_(j=0..DEGREE) b_j s^j,   s = (t - t_td) / (t_to - t_td),   b_j (2,) [m/s^2 / (m/s^2)]

with w = R_y (mu^2 - rho^2) / m the friction cone's weight (:func:`jumper.synthesis.curves.cone_reaction`): zero
where the reaction is unloaded or on the cone, so the touch-down and take-off (R = 0) keep their zero force. b_0, b_1
follow from d_dot(t_to) = 0 and d(t_to) = 0 (the take-off state is kept), b_2..b_DEGREE (``coefficients``) are free.
They give the least change of the reaction (sum of squares of m d_ddot on a 10 kHz grid of the contact [BW]) with

* knee extension and ankle plantar-flexion torques of the motion's ground truth >= MARGIN on a 1 kHz grid from
  5 ms after the toe's landing to 5 ms before the take-off (:data:`WINDOW`; closer to the take-off w and so the
  correction vanish);
* the reaction inside the friction cone, mu R_y -+ R_x >= 0, and R_y no higher than the uncorrected contact's
  peak, on the 10 kHz grid (so the peak checks and the filter's loss of the peak move little);

found by sequential linearization: torques from the built contact (:func:`jumper.synthesis.truth.ground_truth`),
their Jacobian by forward differences of STEP (the reaction's rows are linear: exact), the quadratic problem by
qpsolvers' proxqp with its rows scaled (:func:`_least_change`), at most ITERATIONS times. The angular momentum
follows the reshaped reaction (its moment at the pressure centre), so only the lower trunk's angle at take-off
changes (reported: <= 3.0 deg).
"""

from __future__ import annotations

import numpy as np
import qpsolvers
from scipy.interpolate import CubicHermiteSpline, CubicSpline, PchipInterpolator, PPoly, make_interp_spline

from jumper.errors import JumperError
from jumper.model.names import LEG_JOINTS
from jumper.synthesis.ranges import RANGES, anatomical_angles


def quintic(t, y, start, end):
    """Quintic interpolating spline through (t, y) with (rate, acceleration) prescribed at both ends."""
    return make_interp_spline(t, y, k=5, bc_type=([(1, start[0]), (2, start[1])], [(1, end[0]), (2, end[1])]))


def clamped(t, y, start, end):
    """Cubic interpolating spline through (t, y) with the rates prescribed at both ends (C2 inside, C1 at the ends).

    Used in flights: the solver's swing limbs move fast between widely spaced nodes, and a quintic spline through
    them with accelerations prescribed at both ends overshoots the joint ranges by up to 60 deg. An acceleration
    step of a hinge at a switch changes the torques there, not the ground reaction: in contact the centre of mass
    follows the reaction, in flight the ballistic path.
    """
    return CubicSpline(t, y, bc_type=((1, start), (1, end)))


def triple(spline, t):
    """Return value, rate and acceleration of ``spline`` at t."""
    return spline(t), spline(t, 1), spline(t, 2)


def reference(t, y):
    """Not-a-knot cubic spline through (t, y): reference rates and accelerations."""
    return CubicSpline(t, y, bc_type="not-a-knot") if len(t) > 2 else CubicSpline(t, y, bc_type="natural")


def bump(t, t0, t1) -> np.ndarray:
    """Return the bump 64 s^3 (1 - s)^3 on t (M,), s = (t - t0) / (t1 - t0) clipped to [0, 1].

    1 at s = 1/2; zero with its first two derivatives at t0 and t1 and outside them.
    """
    s = np.clip((np.asarray(t, dtype=float) - t0) / (t1 - t0), 0.0, 1.0)
    return 64 * s**3 * (1 - s) ** 3


def bumped(phi, t0, t1, c):
    """phi_of_t plus the bump c 64 s^3 (1 - s)^3 (:func:`bump`), s = (t - t0) / (t1 - t0)."""
    T = t1 - t0

    def phi_of_t(t):
        x, xd, xdd = triple(phi, t)
        s = np.clip((np.asarray(t, dtype=float) - t0) / T, 0.0, 1.0)[:, None]
        b = bump(t, t0, t1)[:, None]
        bd = 192 * s**2 * (1 - s) ** 2 * (1 - 2 * s) / T
        bdd = 384 * s * (1 - s) * (5 * s * s - 5 * s + 1) / T**2
        return x + b * c, xd + bd * c, xdd + bdd * c

    return phi_of_t




def _times_ramp(pp, t0, T):
    """PPoly of pp(t) s with s = (t - t0) / T (one degree more; exact)."""
    c, x = pp.c, pp.x
    a = ((x[:-1] - t0) / T).reshape((1, -1) + (1,) * (c.ndim - 2))
    out = np.zeros((c.shape[0] + 1,) + c.shape[1:])
    out[:-1] += c / T
    out[1:] += c * a
    return PPoly(out, x)


def product(a, b):
    """PPoly of a(t) b(t) for two scalar PPolys on the same breakpoints (degrees add; exact)."""
    out = np.zeros((a.c.shape[0] + b.c.shape[0] - 1, a.c.shape[1]))
    for i in range(a.c.shape[0]):
        out[i:i + b.c.shape[0]] += a.c[i] * b.c
    return PPoly(out, a.x)


def cone_reaction(t, R_x, R_y, mu):
    """Return the node reaction interpolated inside the friction cone: (force PPoly (R_x, R_y), weight PPoly).

    R_y by a monotone cubic (PCHIP: >= 0 between non-negative nodes), the ratio rho = R_x / R_y by another, its node
    values clipped to [-mu, mu] (where R_y <= 1e-9 max R_y, the nearest loaded node's), and R_x = rho R_y: PCHIP does
    not overshoot its nodes, so |R_x| <= mu R_y at every instant (interpolating R_x and R_y apart needed up to 0.84
    just before the step's take-off). The weight w = R_y (mu^2 - rho^2) >= 0 vanishes where the reaction is on the
    cone or unloaded: a change of the reaction by w (p_x, p_y) keeps it inside whenever |p_x| + mu |p_y| <= 1 / (2 mu)
    (:func:`reshaped_shift`, :func:`cone_share`).

    Parameters
    ----------
    t : array (n,)
        Node times [s].
    R_x, R_y : array (n,)
        Node reaction [N], R_y >= 0.
    mu : float
        Friction coefficient.
    """
    loaded = R_y > 1e-9 * max(float(np.max(R_y)), 1e-300)
    if not loaded.any():
        zero = PchipInterpolator(t, np.zeros((len(t), 2)))
        return zero, PchipInterpolator(t, np.zeros(len(t)))
    rho = np.where(loaded, R_x / np.where(loaded, R_y, 1.0), np.nan)
    near = np.flatnonzero(loaded)
    rho = rho[near[np.abs(np.arange(len(t))[:, None] - near[None]).argmin(1)]]
    vertical = PchipInterpolator(t, np.maximum(R_y, 0.0))
    ratio = PchipInterpolator(t, np.clip(rho, -mu, mu))
    horizontal = product(ratio, vertical)
    c = np.zeros((horizontal.c.shape[0], horizontal.c.shape[1], 2))
    c[..., 0] = horizontal.c
    c[-vertical.c.shape[0]:, :, 1] = vertical.c
    cone = product(ratio, ratio)
    cone.c *= -1.0
    cone.c[-1] += mu * mu
    return PPoly(c, t), product(vertical, cone)


def monotone(t, y, start, end):
    """C1 cubic Hermite curve through (t, y) with PCHIP's node slopes and the rates prescribed at both ends.

    PCHIP's slopes do not overshoot (each interior interval stays between its two node values, so nodes held on a
    range bound are not passed between them); only the two end intervals, whose end rates are prescribed, may. The
    first interval is the clamped cubic's (its slope at the second node is the clamped spline's): a take-off foot
    leaves the ground as it does on the C2 curve. The accelerations step at the interior nodes (C1).
    """
    slopes = PchipInterpolator(t, y).derivative()(t)
    slopes[0], slopes[-1] = start, end
    if len(t) > 2:  # the first interval is the clamped cubic's (the take-off foot leaves the ground as it did)
        slopes[1] = clamped(t, y, start, end)(t[1], 1)
    return CubicHermiteSpline(t, y, slopes)


HINGE_OF = {side: {"hip": h, "knee": k, "ankle": a, "shoulder": 3 + 2 * (side == "left"),
                   "elbow": 4 + 2 * (side == "left")} for side, (h, k, a) in LEG_JOINTS.items()}
"""Hinge column (paper order, jumper.model.names.JOINT_NAMES) of each joint of jumper.synthesis.ranges."""


def range_excess(model, phi) -> np.ndarray:
    """How far [deg] each of the 13 hinges of phi (N, 13) leaves its range (jumper.synthesis.ranges), 0 inside."""
    q = np.zeros((len(phi), 16))
    q[:, model.hinge_v_index] = phi * model.hinge_sign
    out = np.zeros(13)
    for name, x in anatomical_angles(model, q).items():
        side, joint = name.split("_", 1)
        lo, hi = RANGES[joint]
        out[HINGE_OF[side][joint]] = max(0.0, lo - float(x.min()), float(x.max()) - hi)
    return out


def range_safe(t, y, start, end, model):
    """Per hinge, the clamped cubic through (t, y) (C2 inside) unless it leaves the range further than the nodes do.

    :func:`range_excess` tells how far [deg] each hinge of ``model`` leaves its range. A hinge whose clamped curve,
    sampled 16 times per interval, exceeds its nodes' excess by more than 0.1 deg gets the
    :func:`monotone` curve instead (C1: no overshoot between nodes). Returns an object with the spline interface
    phi(t, nu) over all 13 hinges.
    """
    smooth, safe = clamped(t, y, start, end), monotone(t, y, start, end)
    dense = np.linspace(t[0], t[-1], 16 * (len(t) - 1) + 1)
    worse = range_excess(model, smooth(dense)) > range_excess(model, np.asarray(y)) + 0.1
    return _Columns(smooth, safe, worse)


class _Columns:
    """Two splines of the same columns: ``b``'s where ``use_b`` (bool per column), else ``a``'s."""

    def __init__(self, a, b, use_b):
        self.a, self.b, self.use_b = a, b, np.asarray(use_b, dtype=bool)

    def __call__(self, t, nu=0):
        return np.where(self.use_b, self.b(t, nu), self.a(t, nu))

    def derivative(self):  # marks the spline interface (jumper.synthesis.motion.flight_evaluator)
        raise NotImplementedError


DEGREE = 5
"""Highest power of s in the correction (b_2..b_5 free: 8 coefficients)."""
MARGIN = 15.0
"""Torque [N m] the knee extension and ankle plantar flexion keep on the grid: a choice, 5-7 % of the contacts' peak
knee torques, so that frames between the grid's points keep the sign too (the checks count the 100 Hz frames)."""
WINDOW = (0.005, 0.005)
"""Time [s] after the flat sub-phase's start and before the take-off left out of the grid (the heel-loaded instant
and the unloading, where the correction has no authority)."""
RATE = 1000.0
"""Grid rate [Hz] of the torque constraints."""
STEP = 0.5
"""Forward-difference step of the coefficients [1]."""
ITERATIONS = 3
"""Most linearizations (the first one settles the committed contacts: torques within 1 N m of the linear model)."""
SETTLED = 1e-6
"""Relative change of the coefficients between two linearizations at which a soft correction counts as settled."""
SOFT_REGULARIZATION = 1e-6
"""Weight of the correction's size (H scaled to 1) against the squared torque shortfalls [N m^2] in the soft
problem: small, so the least shortfall comes first and the size only picks among equal shortfalls."""
FEASIBLE = 1e-6
"""How far the push-off QP's solution may leave a linearized constraint, in units of that row's largest |J| entry
(per unit coefficient) [1]: 1e-6 of a coefficient."""


def reshaped_shift(load, t0, t1, shift, coefficients=None):
    """Return t -> (d, d_dot, d_ddot) (each (N, 2)) and b (DEGREE + 1, 2): the take-off shift plus the correction.

    d_ddot = w(t) sum_j b_j s^j, s = (t - t0) / (t1 - t0), with d and d_dot zero at t0. With ``coefficients`` None
    (or zero) b_2.. = 0 and b_0, b_1 make d_dot(t1) = 0 and d(t1) = ``shift``: per axis int w (b_0 + b_1 s) dt = 0
    and int (t1 - t) w (b_0 + b_1 s) dt = shift, the take-off shift alone; otherwise b_2..b_DEGREE are
    ``coefficients`` (2 (DEGREE - 1),) in (j, axis) order and b_0, b_1 solve the same two conditions per axis.

    Parameters
    ----------
    load : scipy.interpolate.PPoly
        The weight w(t) over [t0, t1] [m/s^2].
    t0, t1 : float
        Touch-down and take-off [s].
    shift : array (2,)
        Position change at t1 [m].
    coefficients : array (2 (DEGREE - 1),), optional
        The free coefficients [1].
    """
    T = t1 - t0
    parts = [load]
    for _ in range(DEGREE):
        parts.append(_times_ramp(parts[-1], t0, T))
    first = [p.antiderivative(1) for p in parts]
    second = [p.antiderivative(2) for p in parts]

    def terms(t):
        t = np.asarray(t, dtype=float)
        acc = np.stack([p(t) for p in parts], axis=-1)
        vel = np.stack([f(t) - f(t0) for f in first], axis=-1)
        pos = np.stack([s(t) - s(t0) - f(t0) * (t - t0) for s, f in zip(second, first, strict=True)], axis=-1)
        return pos, vel, acc

    pos, vel, _ = terms(np.array([t1]))
    b = np.zeros((DEGREE + 1, 2))
    if coefficients is not None:
        b[2:] = np.asarray(coefficients, dtype=float).reshape(DEGREE - 1, 2)
    rhs = np.stack([-vel[0, 2:] @ b[2:], np.asarray(shift, dtype=float) - pos[0, 2:] @ b[2:]])
    b[:2] = np.linalg.solve(np.stack([vel[0, :2], pos[0, :2]]), rhs)

    def evaluate(t):
        return tuple(x @ b for x in terms(t))

    return evaluate, b


def cone_share(b, mu) -> float:
    """Return 2 mu max_s (|p_x(s)| + mu |p_y(s)|) on 201 points of [0, 1]: <= 1 keeps the reaction in the cone."""
    s = np.linspace(0.0, 1.0, 201)
    p = (s[:, None] ** np.arange(len(b))) @ b
    return float(2 * mu * (np.abs(p[:, 0]) + mu * np.abs(p[:, 1])).max())


def least_push_off(torques, name):
    """Return the coefficients (2 (DEGREE - 1),) of the least correction with both torques >= MARGIN, or None.

    ``torques(coefficients)`` returns (knee extension, ankle plantar flexion) [N m], each (n,) on the grid, further
    margins kept >= 0 (the friction cone's, mu R_y -+ R_x, and the peak's, the uncorrected peak of R_y less R_y
    [BW]) and the correction of the reaction [BW] on a grid, whose sum of squares is minimized (it is linear in
    the coefficients). None when the uncorrected torques already keep MARGIN. Where no correction keeps MARGIN on
    the whole grid (a reaction that zig-zags between the solver's nodes moves the knee torque faster than the
    degree-DEGREE correction can), the torque rows become soft: the correction with the least sum of squared
    shortfalls [N m] within the hard cone and peak rows (:func:`_least_change`), settled over the linearizations.
    Raises ``JumperError`` naming the contact ``name`` if even that has no solution.
    """
    n = 2 * (DEGREE - 1)
    c = np.zeros(n)

    def margins(x):
        knee, ankle, room, change = torques(x)
        return np.concatenate([knee - MARGIN, ankle - MARGIN, room]), change, min(knee.min(), ankle.min()), \
            len(knee) + len(ankle)

    g, now, worst, soft = margins(c)
    if worst >= MARGIN:
        return None
    for _ in range(ITERATIONS):
        columns = [margins(c + STEP * e) for e in np.eye(n)]
        J = np.stack([(m - g) / STEP for m, _, _, _ in columns], 1)
        A = np.stack([(change - now) / STEP for _, change, _, _ in columns], 1)  # linear: exact, change(0) = 0
        new, message = _least_change(g - J @ c, J, A.T @ A)
        if new is None:
            new, message = _least_change(g - J @ c, J, A.T @ A, soft)
            if new is None:
                raise JumperError(f"committed motion: {name}: no push-off correction keeps the torque signs nor "
                                  f"brings them closer ({message})")
        settled = float(np.abs(new - c).max()) <= SETTLED * (1.0 + float(np.abs(new).max()))
        c = new
        g, now, worst, _ = margins(c)
        if worst >= MARGIN - 1.0 or settled:
            return c
    raise JumperError(f"committed motion: {name}: the push-off correction did not settle (torque {worst:.1f} N m, "
                      f"{MARGIN:g} asked)")


def _least_change(g, J, H, soft=0):
    """Minimize x' H x subject to g + J x >= 0: (x, "") or (None, why).

    qpsolvers' proxqp with H scaled to 1 and each row divided by its largest |J| entry (the rows mix N m and BW,
    and rows at the cone's edge have Jacobians ~1e-12 of the others; SLSQP's line search gave up on such
    problems, and its answer moved with the last bits of the touch-down state), accepted if it keeps
    g + J x >= -:data:`FEASIBLE` in those row units. The problem is convex with H positive definite: its solution
    is unique and moves continuously with g and J. Rows with J = 0 are left out if g >= -FEASIBLE there (scaled,
    a round-off of -4.5e-17 BW would read as infeasible by 1e283).

    With ``soft`` > 0 the first ``soft`` rows (the torques, [N m]) may fall short by slacks s >= 0: minimize
    sum s^2 + :data:`SOFT_REGULARIZATION` x' H x (H scaled to 1), the least shortfall first.
    """
    fixed = np.abs(J).max(1) == 0.0  # rows no coefficient moves (the cone's where unloaded): kept if they hold
    fixed[:soft] = False
    if (g[fixed] < -FEASIBLE).any():
        return None, "a row no coefficient moves is violated"
    g, J = g[~fixed], J[~fixed]
    scale = np.maximum(np.abs(J).max(1), 1e-300)
    if soft:  # a torque row's slack enters it with coefficient 1 [N m per N m]
        scale[:soft] = np.maximum(scale[:soft], 1.0)
    m = J.shape[1]
    P = H / np.abs(H).max()
    G, h = -J / scale[:, None], g / scale
    if soft:
        P = np.block([[SOFT_REGULARIZATION * P, np.zeros((m, soft))], [np.zeros((soft, m)), np.eye(soft)]])
        slack = np.zeros((len(g), soft))
        slack[:soft] = -np.eye(soft) / scale[:soft, None]  # g + J x + s >= 0 on the torque rows, in N m
        G = np.hstack([G, slack])
    lb = None if not soft else np.r_[np.full(m, -np.inf), np.zeros(soft)]
    x = qpsolvers.solve_qp(P, np.zeros(P.shape[0]), G=G, h=h, lb=lb, solver="proxqp", eps_abs=1e-11, eps_rel=0.0,
                           max_iter=100_000)
    if x is not None and float(((g + J @ x[:m] + np.r_[x[m:], np.zeros(len(g) - soft)]) / scale).min()) >= -FEASIBLE:
        return x[:m], ""
    return None, "proxqp: " + ("no solution" if x is None else "infeasible")
