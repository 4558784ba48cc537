"""Joint ranges between a committed piece's nodes: the least bending of each hinge curve that leaves its range.

The solver (:mod:`jumper.synthesis.ocp`) holds every hinge within :func:`jumper.synthesis.limits.joint_bounds` at
its nodes and the intervals' midpoints only. Where a node sits on a bound, the committed curves through the nodes
(the contacts' quintics, the flights' :func:`jumper.synthesis.curves.range_safe` curves) pass it between them: on
the force-curvature-3 solution of 2026-12-25, by up to 0.4 deg in most pieces, 1.4 deg on a shoulder after the
last take-off and 3.4 deg on the approach's left ankle, 7 joints in all.

A hinge j whose curve phi_j leaves its range [lo, hi] anywhere on the check grid (:data:`PER_INTERVAL` times per
node interval, and a free end) gets

    phi_j + sum_i c_i B_i(t)

on the basis of :func:`jumper.synthesis.clearance.basis` (the hats of the interior nodes and of a free end, and
one 64 s^3 (1 - s)^3 bump per interval: C2, zero acceleration at every node, value and rate zero at a kept end, so
the switches' states are kept), with c the least integral of the squared acceleration it adds, such that on the
grid

* a point outside the range, or inside it by more than :data:`INSIDE`, ends at least :data:`INSIDE` inside;
* a point inside by less than that may not move further out.

One QP per hinge (qpsolvers' proxqp: K variables, two rows per grid point); the other hinges are untouched. Where
the bound cannot be reached (a kept end on a bound with its rate pointing out: the 2026-12-15 solution's whips
into its touch-downs), the QP has no solution and the hinge is left as it was (a least-excess bending there turned
a 0.24 deg excess into a 40 deg bend). Only the joints the checks bound (:data:`jumper.synthesis.ranges.RANGES`)
are bent, and in a contact only those its stance does not set.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from jumper.synthesis.clearance import LegBending, acceleration_gram, basis, grid
from jumper.synthesis.limits import joint_bounds
from jumper.synthesis.ranges import RANGES

PER_INTERVAL = 32
"""Grid steps per node interval on which the ranges are held."""
INSIDE = np.radians(0.02)
"""Margin [rad] inside the range the grid's points are brought to, so that frames between them are inside too: a
curve bows by h^2 |phi''| / 8 between points h apart, 0.01 deg for 10^3 rad/s^2 on a 37 ms interval's 1.2 ms steps
(the committed motion's 100 and 200 Hz frames are all inside)."""


def _one_hinge(B, x, lo, hi, P):
    """Least bending c (K,) keeping x + B c in [lo, hi] on the grid (module docstring); (c, no solution?)."""
    low = np.where(x < lo, lo + INSIDE, np.minimum(x, lo + INSIDE))  # out: brought in; barely in: no further out
    up = np.where(x > hi, hi - INSIDE, np.maximum(x, hi - INSIDE))
    K = B.shape[1]
    # in units of INSIDE: the rows' right-hand sides are O(1-100), not O(1e-4) rad, which proxqp's primal
    # infeasibility test (absolute) took for infeasible on a 0.3 deg excursion of a contact's swinging knee
    G, h = np.vstack([B, -B]), np.r_[up - x, x - low] / INSIDE
    c = qpsolvers.solve_qp(P + 1e-12 * np.eye(K), np.zeros(K), G=G, h=h, solver="proxqp", eps_abs=1e-9,
                           eps_rel=0.0, max_iter=100_000)
    if c is not None and np.all(G @ c <= h + 1e-6):
        return c * INSIDE, False
    return np.zeros(K), True


def checked_hinges(model) -> list[int]:
    """Return the hinges (paper order) of the joints :data:`jumper.synthesis.ranges.RANGES` bounds (no spine)."""
    return [j for j, name in enumerate(model.joint_names) if name.split("_", 1)[-1] in RANGES]


def keep_ranges(model, phi: LegBending, hinges=None) -> tuple[LegBending, dict]:
    """Return ``phi`` with each of ``hinges`` that leaves its range bent back in (module docstring), and a report.

    ``phi`` is a :class:`jumper.synthesis.clearance.LegBending` on its node times (its ``free`` ends are free here
    too); ``hinges`` default to :func:`checked_hinges`. The report gives, per hinge out, {"outside_deg": how far
    it was out, "largest_deg": the largest change, "kept_out": True where no bending reaches the range (it is then
    left as it was)}, keyed by the joint's name.
    """
    lo, hi = joint_bounds(model)
    t = grid(phi.times, phi.free, PER_INTERVAL)
    x = np.asarray(phi(t), dtype=float)
    B = basis(phi.times, t, phi.free)[0]
    P = None
    report = {}
    for j in checked_hinges(model) if hinges is None else hinges:
        outside = float(max(lo[j] - x[:, j].min(), x[:, j].max() - hi[j]))
        if outside <= 0.0:
            continue
        P = acceleration_gram(phi.times, phi.free) if P is None else P
        c, kept_out = _one_hinge(B, x[:, j], lo[j], hi[j], P)
        phi = phi.add(int(j), c[:, None])
        report[model.joint_names[j]] = {"outside_deg": float(np.degrees(outside)),
                                        "largest_deg": float(np.degrees(np.abs(B @ c).max())), "kept_out": kept_out}
    return phi, report
