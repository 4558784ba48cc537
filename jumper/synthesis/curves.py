"""Curves of a committed motion through a solver's nodes: splines, reference rates, bumps, the reaction in its cone."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline, PchipInterpolator, PPoly, make_interp_spline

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


def bumped(phi, t0, t1, c):
    """phi_of_t plus the bump c 64 s^3 (1 - s)^3, s = (t - t0) / (t1 - t0)."""
    T = t1 - t0

    def phi_of_t(t):
        x, xd, xdd = triple(phi, t)
        s = np.clip((np.asarray(t, dtype=float) - t0) / T, 0.0, 1.0)[:, None]
        b = 64 * s**3 * (1 - s) ** 3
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
    (:func:`load_shaped_shift`).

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


def load_shaped_shift(load, t0, t1, shift, mu):
    """Return (t -> (d, d_dot, d_ddot), each (N, 2), cone share): a shift of the centre of mass carried by ``load``.

    d_ddot(t) = w(t) (alpha + beta s), s = (t - t0) / (t1 - t0), w = ``load`` (a scalar PPoly >= 0 [m/s^2]);
    d and d_dot are zero at t0, d_dot(t1) = 0 and d(t1) = ``shift`` (2,) [m]: per axis int w (alpha + beta s) dt = 0
    and int (t1 - t) w (alpha + beta s) dt = shift, two linear equations. With w from :func:`cone_reaction` the
    reaction changes by m w (alpha + beta s): nothing where it is on the friction cone or unloaded, and it stays
    inside the cone where the share 2 mu max_s (|alpha_x + beta_x s| + mu |alpha_y + beta_y s|) <= 1.

    Parameters
    ----------
    load : scipy.interpolate.PPoly
        The weight w(t) over [t0, t1] [m/s^2].
    t0, t1 : float
        Touch-down and take-off [s].
    shift : array (2,)
        Position change at t1 [m].
    mu : float
        Friction coefficient of the cone (for the share).
    """
    T = t1 - t0
    parts = [load, _times_ramp(load, t0, T)]
    first = [p.antiderivative(1) for p in parts]
    second = [p.antiderivative(2) for p in parts]

    def terms(t):
        t = np.asarray(t, dtype=float)
        acc = np.stack([p(t) for p in parts], axis=-1)
        vel = np.stack([f(t) - f(t0) for f in first], axis=-1)
        pos = np.stack([s(t) - s(t0) - f(t0) * (t - t0) for s, f in zip(second, first, strict=True)], axis=-1)
        return pos, vel, acc

    pos, vel, _ = terms(np.array([t1]))
    coef = np.linalg.solve(np.stack([vel[0], pos[0]]), np.stack([np.zeros(2), np.asarray(shift, dtype=float)]))

    def evaluate(t):
        return tuple(x @ coef for x in terms(t))

    share = 2 * mu * max(float(abs(coef[0, 0] + coef[1, 0] * x) + mu * abs(coef[0, 1] + coef[1, 1] * x)) for x in (0, 1))
    return evaluate, share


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
