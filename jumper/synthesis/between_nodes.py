"""Joint ranges and runway clearance between the collocation nodes, at each interval's Hermite midpoint.

The trapezoidal rule of :mod:`jumper.synthesis.ocp` constrains the motion at its nodes only. A hinge can then sit
on its range bound at two nodes with rates of opposite signs (the rule's odd-even mode in v: v_k + v_k+1 is what
it fixes), and a swing foot can touch the runway at two nodes and pass under it between them: the motion committed
from the nodes (:mod:`jumper.synthesis.committed`), whose curves pass through the node values with those rates,
then leaves the range and dips under the runway (the committed solution of 2026-12-15: its own Hermite
interpolant leaves the ranges by up to 48 deg and puts the swinging feet 13.9 mm under the runway).

The cubic Hermite interpolant of an interval of length h through (q_k, v_k) and (q_k+1, v_k+1) has at its
midpoint::

    q_m = (q_k + q_k+1) / 2 + h / 8 (v_k - v_k+1)

(the cubic through both ends' values and rates, evaluated at s = 1/2). For two nodes on a bound b with rates -V
and +V it gives q_m = b - h V / 4: the parabola's extreme lies at the midpoint, so one point per interval bounds
the overshoot of the symmetric mode. :func:`midpoint_constraints` imposes at q_m

* every hinge within the joint ranges the nodes obey (:func:`jumper.synthesis.limits.joint_bounds`);
* the heel, P and toe of every foot that is not the stance foot of either end node on or above the runway
  (y >= 0): the swing foot and, in flight, both feet.

Not checked at the midpoints: the stance foot (pinned at its nodes; the committed motion holds its pinned point
exactly and turns the foot about it by its own curves), including its points that are not pinned (the toe in the
heel sub-phase, heel and P in the ball one, checked at the nodes only), and so also the landing foot in the last
flight interval before its touch-down and the take-off foot in the first one after its take-off (in the
single-contact solve those two midpoints have the foot 0.4 and 8.0 mm up).
"""

from __future__ import annotations

import numpy as np

from jumper.model.vocabulary import SIDES


def hermite_midpoint(q0, v0, q1, v1, h):
    """Return the midpoint (s = 1/2) of the cubic Hermite interpolant through (q0, v0), (q1, v1) over h [s]."""
    return (q0 + q1) / 2 + h / 8 * (v0 - v1)


def midpoint_constraints(cons, feet, schedule, Q, V, h, ranges) -> None:
    """Add the ranges and the runway clearance at every interval's Hermite midpoint (module docstring).

    Parameters
    ----------
    cons : jumper.synthesis.contact_modes.Constraints
        Where the constraints go (labels "joint ranges (midpoints)", "runway clearance (midpoints)").
    feet : dict
        :func:`jumper.synthesis.contact_modes.foot_functions` (per side: landmark positions of q).
    schedule : jumper.synthesis.phases.Schedule
    Q, V : casadi MX (16, N)
        Node configurations and rates (Pinocchio's order).
    h : list of casadi MX (N - 1)
        Interval lengths [s].
    ranges : list of (index in q, lower, upper)
        The joint bounds in q's coordinates [rad] (the nodes' own).
    """
    index = np.array([i for i, _, _ in ranges])
    lower = np.array([lo for _, lo, _ in ranges])
    upper = np.array([hi for _, _, hi in ranges])
    for k in range(schedule.n_nodes - 1):
        qm = hermite_midpoint(Q[:, k], V[:, k], Q[:, k + 1], V[:, k + 1], h[k])
        cons.between("joint ranges (midpoints)", lower, qm[index.tolist()], upper)
        stance = {schedule.node_side(k), schedule.node_side(k + 1)}
        for side in SIDES:
            if side in stance:
                continue
            for name in ("heel", "P", "toe"):
                cons.between("runway clearance (midpoints)", 0.0, feet[side].pos[name](qm)[1], None)
