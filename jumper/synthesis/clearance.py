"""Runway clearance of the feet between a committed flight's nodes: a least bending of a leg's hinge curves.

The same bending keeps the swinging foot over the runway in a contact (:func:`jumper.synthesis.committed.
_swing_clearance`: only the swinging leg, ``sides``; its quintic curves through the contact's nodes dipped 7.4 mm
during the hop's contact and 13.6 mm during the step's).

The solver (:mod:`jumper.synthesis.ocp`) keeps every foot point on or above the runway at its nodes, but its
flight intervals are up to 51 ms long, and the committed flight (:func:`jumper.synthesis.curves.range_safe` hinge
curves from the rebuilt take-off rates, the base re-integrated and turned to the landing angle) passes under it: the
hop's take-off toe leaves from rest at y = 0, reaches the next node near y = 0 and dips to -26 mm between; the
swinging left toe reaches -17.5 mm at an interior node where the solver had it 10 mm up.

When a foot point of a leg is below :data:`LOW` on the flight's grid (:data:`PER_INTERVAL` times per interval and the
interior nodes; a free end too), that leg's hip, knee and ankle curves get

    sum_j d_j h_j(t) + sum_k e_k b_k(t)

h_j the hat of node j (1 there; the smoothstep s^3 (10 - 15 s + 6 s^2) up from and down to the neighbouring nodes,
s an interval's normalised time), for the interior nodes and a free end (the approach's start, the last flight's
end), and b_k = 64 s^3 (1 - s)^3 the bump of interval k (peak 1 at s = 1/2). Every column is C2 with zero
acceleration at every node, and value and rate vanish at a kept end: the take-off and touch-down states, their
accelerations and the continuity at the switches are kept, and no node gets a new acceleration step.

(d, e) is the least bending, the integral of the squared hinge accelerations it adds (so it spreads over the
flight rather than jerking the leg near its ends), such that

* every grid point of that foot ends at least min(|y|, :data:`TARGET`) above the runway: a point at -26 mm is
  lifted to +0.5 mm, one at +0.2 mm may not sink, one at +0.3 m may sink to +0.5 mm (continuous in y, so the
  bending moves continuously with the curves it starts from);
* the three joints stay in their ranges (:data:`jumper.synthesis.ranges.RANGES`), or go no further out than
  they were;

linearised with the base held (a QP, qpsolvers' proxqp, rows scaled to their largest entry); the flight's root
angle is then integrated afresh and the landing bump re-solved (:func:`clear_feet`), and this repeats up to
:data:`ROUNDS` times. On the committed hop flight (2026-12-25): the take-off toe -25.9 -> above, the swinging left
toe -17.5 -> above, with 5.2 / 13.6 deg the largest changes; the approach's heel -12.7 mm and the step's take-off
toe -9.0 mm likewise, by 1.1 / 0.8 deg.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from jumper.errors import JumperError
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SIDES
from jumper.synthesis.contact_checks import foot_landmarks
from jumper.synthesis.ranges import RANGES, anatomical_angles

LOW = 0.0
"""Height [m] below which a foot point on the grid asks for a bending (the runway)."""
TARGET = 0.5e-3
"""Height [m] the bending lifts the foot's low grid points to: half the checks' 1 mm tolerance, so that points
between the grid's times stay above the runway too."""
PER_INTERVAL = 16
"""Grid steps per node interval at which the feet are checked."""
ROUNDS = 4
"""Most rounds of bending (each followed by the flight's re-integration)."""
STEP = 1e-6
"""Finite-difference step [rad] of the points' heights in the leg's hinges (their Jacobian with the base held)."""


def basis(times, t, free=(False, False)):
    """Values, rates and accelerations (3, M, K) of the hats h_j and bumps b_k (module docstring) at t (M,).

    ``times`` (N,) are the node times; the columns are the hats of the interior nodes (and of a ``free`` first or
    last node: the approach's start, the last flight's end), then the N - 1 bumps. Every column is C2 and has zero
    acceleration at every node.
    """
    t = np.asarray(t, dtype=float)
    nodes = [j for j in range(len(times)) if 0 < j < len(times) - 1 or free[j > 0]]
    out = np.zeros((3, len(t), len(nodes) + len(times) - 1))
    for k in range(len(times) - 1):
        h = times[k + 1] - times[k]
        s = (t - times[k]) / h
        inside = (s >= 0.0) & ((s < 1.0) | (k == len(times) - 2) & (s <= 1.0))  # [t_k, t_k+1), the last closed
        s = np.clip(s, 0.0, 1.0)
        bump = (64 * s**3 * (1 - s) ** 3, 192 * s**2 * (1 - s) ** 2 * (1 - 2 * s) / h,
                384 * s * (1 - s) * (5 * s * s - 5 * s + 1) / h**2)
        rise = (s**3 * (10 - 15 * s + 6 * s * s), 30 * s**2 * (1 - s) ** 2 / h,
                60 * s * (1 - s) * (1 - 2 * s) / h**2)  # the hat of node k + 1 on its way up
        for nu in range(3):
            out[nu, inside, len(nodes) + k] = bump[nu][inside]
            if k + 1 in nodes:
                out[nu, inside, nodes.index(k + 1)] += rise[nu][inside]
            if k in nodes:  # the hat of node k on its way down: 1 - rise
                out[nu, inside, nodes.index(k)] += (1.0 - rise[0][inside]) if nu == 0 else -rise[nu][inside]
    return out


class LegBending:
    """The spline interface phi(t, nu) of ``base`` (13 hinges) plus a bending of the legs (module docstring).

    ``terms`` is a list of (key, coefficients) on the basis of the node ``times``: key a side, coefficients (K, 3)
    on that leg's hip, knee and ankle; or key a hinge index (paper order), coefficients (K, 1) on that hinge alone
    (:mod:`jumper.synthesis.range_keeping`).
    """

    def __init__(self, base, times, terms=(), free=(False, False)):
        self.base, self.times, self.terms, self.free = base, np.asarray(times, dtype=float), list(terms), free

    def add(self, side, coefficients):
        """Return a new LegBending with ``coefficients`` (K, 3) [rad] more on the ``side`` leg's hip, knee, ankle."""
        return LegBending(self.base, self.times, [*self.terms, (side, np.asarray(coefficients, dtype=float))],
                          self.free)

    def __call__(self, t, nu=0):
        """Return the ``nu``-th derivative (0-2) of the 13 hinge curves at t (M,): (M, 13)."""
        t = np.asarray(t, dtype=float)
        out = np.array(self.base(t, nu), dtype=float)
        if self.terms:
            B = basis(self.times, t, self.free)[nu]
            for key, C in self.terms:
                columns = list(LEG_JOINTS[key]) if key in SIDES else [int(key)]
                out[:, columns] += np.einsum("mk,kj->mj", B, C)  # no threaded BLAS sums
        return out

    def derivative(self):
        """Not provided: the attribute marks the spline interface (:func:`jumper.synthesis.motion.flight_evaluator`)."""
        raise NotImplementedError


def heights(model, q, side):
    """Heights [m] (N, 3) of the ``side`` foot's heel, P and toe for q (N, 16)."""
    marks = foot_landmarks(model, q, side)
    return np.stack([marks[p][:, 1] for p in ("heel", "P", "toe")], axis=1)


def grid(times, free=(False, False), per_interval=PER_INTERVAL) -> np.ndarray:
    """Return the check grid: node times (N,) and ``per_interval`` - 1 times inside each interval; ends if free."""
    s = (np.arange(per_interval) / per_interval)[None, :]
    t = np.r_[(times[:-1, None] + s * np.diff(times)[:, None]).ravel(), times[-1]]
    return t[(0 if free[0] else 1):(len(t) if free[1] else -1)]


def acceleration_gram(times, free=(False, False)) -> np.ndarray:
    """Return int b_i'' b_j'' dt over the basis columns (K, K), scaled to its largest entry (the bending's cost)."""
    fine = np.linspace(times[0], times[-1], 64 * (len(times) - 1) + 1)
    acc = basis(times, fine, free)[2]
    gram = np.einsum("mi,m,mj->ij", acc, np.gradient(fine), acc)  # trapezoidal weights; no threaded BLAS sums
    return gram / np.abs(gram).max()


def least_bending(model, times, t, q, side, free=(False, False)) -> np.ndarray:
    """Least coefficients (K, 3) [rad] on the ``side`` leg lifting its foot at q (M, 16), times t (M,) (docstring)."""
    y = heights(model, q, side)
    B = basis(times, t, free)[0]
    K = B.shape[1]
    A = np.zeros((y.size, 3 * K))
    for j, column in enumerate(LEG_JOINTS[side]):
        dq = q.copy()
        dq[:, model.hinge_v_index[column]] += STEP * model.hinge_sign[column]
        dy = (heights(model, dq, side) - y) / STEP  # (M, 3) per radian of this hinge
        A[:, j::3] = (dy[:, :, None] * B[:, None, :]).reshape(y.size, K)
    y = y.ravel()
    need = np.minimum(np.abs(y - LOW), TARGET) + LOW  # continuous in y: a point at -d is lifted to +min(d, TARGET)
    P = np.kron(acceleration_gram(times, free), np.eye(3))
    rows_G, rows_h = [-A], [y - need]
    angles = anatomical_angles(model, q)
    for j, joint in enumerate(("hip", "knee", "ankle")):  # the ranges: kept, or no further out than before
        a = angles[f"{side}_{joint}"]
        lo, hi = (np.minimum(RANGES[joint][0], a), np.maximum(RANGES[joint][1], a))
        rows = np.zeros((len(a), 3 * K))
        rows[:, j::3] = B * (-1.0 if joint == "knee" else 1.0) * np.degrees(1.0)  # d angle / d coefficient [deg/rad]
        rows_G += [rows, -rows]
        rows_h += [hi - a, a - lo]
    G, h = np.vstack(rows_G), np.concatenate(rows_h)
    scale = np.maximum(np.abs(G).max(1), 1e-300)  # rows in metres and degrees: each divided by its largest entry
    x = qpsolvers.solve_qp(P, np.zeros(3 * K), G=G / scale[:, None], h=h / scale, solver="proxqp", eps_abs=1e-12,
                           eps_rel=0.0, max_iter=100_000)
    if x is None:
        raise JumperError(f"committed motion: no bending of the {side} leg lifts its foot over the runway")
    return x.reshape(K, 3)


def lift_feet(model, evaluate, phi: LegBending, sides=SIDES) -> tuple[LegBending, dict]:
    """One round: bend each leg of ``sides`` whose foot dips below :data:`LOW` on the grid.

    ``evaluate`` is the piece's t -> (q, v, a); returns the curves with the new bending and, per side bent, its
    lowest point before [mm] and largest change [deg] (empty when every foot is clear).
    """
    t = grid(phi.times, phi.free)
    q = evaluate(t)[0]
    report = {}
    for side in sides:
        low = float(heights(model, q, side).min())
        if low < LOW:
            C = least_bending(model, phi.times, t, q, side, phi.free)
            phi = phi.add(side, C)
            report[side] = {"lowest_mm": low * 1e3, "largest_deg": float(np.degrees(np.abs(C).max()))}
    return phi, report


def clear_feet(model, phi: LegBending, flight_of, turn=None, sides=SIDES, keep=None):
    """Bend ``phi`` in rounds of :func:`lift_feet` until every foot of ``sides`` is clear (at most :data:`ROUNDS`).

    ``flight_of(phi, c)`` returns the piece's evaluator t -> (q, v, a) for the curves phi and landing bump c (a
    flight's; or a contact's, whose swinging leg alone is bent); ``turn(phi)`` the landing bump
    (:func:`jumper.synthesis.curves.bumped`) that lands phi's flight at the node's root angle, re-solved after each
    bending (None: a flight with a free end, or a contact: no bump); ``keep(phi)`` the curves bent back into their
    ranges (:func:`jumper.synthesis.range_keeping.keep_ranges`), applied first and after each bending, before the
    bump (None: not applied). Returns (phi, c, the rounds' reports).
    """
    phi = phi if keep is None else keep(phi)
    c = None if turn is None else turn(phi)
    reports = []
    for _ in range(ROUNDS):
        phi, added = lift_feet(model, flight_of(phi, c), phi, sides)
        reports.append(added)
        if not added:
            break
        phi = phi if keep is None else keep(phi)
        if turn is not None:
            c = turn(phi)
    return phi, c, reports
