"""The committed SYNTHETIC triple jump: a predictive simulation's collocation nodes turned into an exact C1 motion.

The optimal-control problem (:mod:`jumper.synthesis.ocp`) gives q, v, a at its nodes, from a trapezoidal rule: its
configurations are smooth, but its node accelerations carry an odd-even mode (+-500 rad/s^2 on the ankle: the rule
fixes only a_k + a_k+1) and its pinned points are still only on average (v_k + v_k+1 = 0: a toe moves at up to
0.2 m/s at a take-off node). This module keeps the nodes' configurations and rebuilds everything else so that the
contact and flight laws hold exactly at every instant:

* curves: quintic splines (C4) through the node values of the 13 hinge angles phi (+Z, paper order) per contact,
  end rates and accelerations prescribed; in the flights cubics with the end rates prescribed (:func:`jumper.
  synthesis.curves.range_safe`), so q and v are continuous across every switch and the hinge accelerations step
  there and at the monotone flight curves' nodes (up to 1.7e4 rad/s^2 on the swinging ankle, whose solver nodes
  zig-zag by +-3e4 rad/s^2); the foot's absolute angle likewise in the heel and ball sub-phases (rate and
  acceleration zero where they meet the flat one), constant in the flat one;
* contacts: the pinned point (the heel in the heel and flat sub-phases, the toe landmark in the ball one) stays
  exactly where it arrived; the centre of mass follows the solver's reaction, interpolated inside the friction
  cone (:func:`jumper.synthesis.curves.cone_reaction`), and the angular momentum its moment with the force at the
  heel, the toe, or between them (:meth:`jumper.synthesis.pieces.Builder.contact`); the root follows
  (:func:`jumper.synthesis.motion.stance_state`); where the truth's stance knee or ankle torque leaves its sign,
  the least push-off correction of the reaction restores it (:func:`jumper.synthesis.curves.least_push_off`);
  where the swinging foot dips under the runway, that leg is bent clear (:func:`_swing_clearance`), before the
  push-off correction and again after it;
* flights: re-integrated by :func:`jumper.synthesis.motion.flight_state` from the take-off (backwards from the first
  touch-down for the approach), so the centre of mass is exactly on its parabola and the angular momentum about it
  exactly constant. The flight's duration is the one at which the heel, in the node's landing posture, reaches the
  runway; a bump c_j 64 s^3 (1 - s)^3 on the hinges (s the flight's normalized time; zero with its first two
  derivatives at both ends), c (13,) the least Newton step that keeps every hinge in its range
  (:func:`jumper.synthesis.motion.landing_bump`), turns the body to the node's landing angle; a
  foot that dips under the runway between nodes has its leg bent clear (:func:`jumper.synthesis.clearance.clear_feet`);
* switches: at a touch-down the landing leg's hip, knee and ankle rates are changed by the least amount (2-norm)
  that stops the heel under the flight's momentum, and at every touch-down and take-off their accelerations by the
  least amount that makes the free body's acceleration of the arriving or leaving point zero (RNEA's root rows
  zero, J a + J_dot v = 0): the ground force is then zero at the switch and continuous across it. Reference rates
  and accelerations come from not-a-knot cubic splines through the nodes, never from the node accelerations.

Every change is reported in :attr:`CommittedMotion.corrections`. The ground truth of the motion comes from
Pinocchio's RNEA (:func:`jumper.synthesis.truth.ground_truth`); the files are :mod:`jumper.synthesis.committed_files`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from jumper.errors import JumperError
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SIDES
from jumper.synthesis import curves
from jumper.synthesis.clearance import LegBending, clear_feet
from jumper.synthesis.nodes import CommittedMotion, Nodes, sample_pieces
from jumper.synthesis.phases import Mode
from jumper.synthesis.pieces import Builder
from jumper.synthesis.truth import ground_truth


def committed_motion(model, nodes: Nodes, rate: float, times=None, match_take_off=False,
                     keep_ranges=False) -> CommittedMotion:
    """Return the exact C1 motion of ``nodes`` for ``model`` sampled at ``rate`` [Hz] (module docstring).

    Parameters
    ----------
    model : JumperModel
        The jumper the nodes were solved for (or one of the same kinematic tree: the flights are re-integrated
        with its inertia).
    nodes : Nodes
        From :func:`jumper.synthesis.nodes.nodes_from_json`.
    rate : float
        Sampling rate [Hz].
    times : array (N,), optional
        Increasing times [s] to sample instead of the rate's grid (e.g. either side of each switch, to check that
        the pieces meet; a piece starts at its switch).
    match_take_off : bool
        Give each contact the solver's take-off angular momentum by the flat sub-phase's pressure-centre share
        (:meth:`jumper.synthesis.pieces.Builder.contact`). Off by default, as the 2026-12-15 solution was built
        (with it its swinging foot dips 7.9 mm under the runway); the rate-bounded solutions need it (without it
        their step flight lands 2 deg off, more than a bump within the ranges turns), and the bundled
        force-curvature-3 motion is built with it.
    keep_ranges : bool
        Bend the hinge curves that leave their ranges between the nodes back in (:mod:`jumper.synthesis.
        range_keeping`). Off by default, as the 2026-12-15 solution was built (its whips into its touch-downs no
        bending within the switch states can undo); the bundled force-curvature-3 motion is built with it.
    """
    if not rate > 0:
        raise JumperError(f"committed motion: rate must be > 0 Hz, got {rate!r}")
    if times is not None and (np.ndim(times) != 1 or np.any(np.diff(times) <= 0)):
        raise JumperError("committed motion: times must be one increasing array")
    b = build_pieces(model, nodes, match_take_off, keep_ranges)
    t_end = b.pieces[-1][1]
    t = (float(nodes.t[0]) + np.arange(0.0, t_end - nodes.t[0] + 1e-9, 1.0 / rate) if times is None
         else np.asarray(times, dtype=float))
    q, v, a, support, subphase = sample_pieces(b, t)
    events = {"START": float(nodes.t[0]), **b.events, "END": float(t_end)}
    return CommittedMotion(t, q, v, a, support, subphase, dict(sorted(events.items(), key=lambda e: e[1])),
                           float(rate), b.corrections)


def build_pieces(model, nodes: Nodes, match_take_off=False, keep_ranges=False) -> Builder:
    """Build every piece of the motion of ``nodes`` in time order (``.pieces``: t0, t1, evaluator, mode, side)."""
    subs = nodes.subphases
    if subs[0][1] != Mode.FLIGHT or subs[-1][1] != Mode.FLIGHT or len(subs) % 4 != 1:
        raise JumperError("committed motion: expected flight, (heel, flat, ball, flight) per contact")
    b = Builder(model, nodes, match_take_off=match_take_off, keep_ranges=keep_ranges)
    # the first touch-down: the node's configuration and momentum
    first = subs[1][3]
    pm = model.pin_model
    M = pin.crba(pm, pm.createData(), nodes.q[first])
    M = np.triu(M) + np.triu(M, 1).T
    v_td, a_td = b.still_landing(1, nodes.q[first], M[:3] @ nodes.v[first])
    td = (nodes.q[first].copy(), v_td, a_td)
    b.flight(0, 0.0, td)
    offset = 0.0
    for i in range(1, len(subs) - 1, 4):
        number = f"TO{1 + (i - 1) // 4}"
        b.bending[number] = _swing_clearance(b, i, offset, td, number, None, ())
        push = curves.least_push_off(
            lambda c, i=i, o=offset, s=td, n=number: _stance_signs(b, i, o, s, n, c, b.bending[n]),
            f"contact {number[2:]}")
        b.push_off[number] = push  # None: the contact's truth keeps its torque signs uncorrected
        b.bending[number] = _swing_clearance(b, i, offset, td, number, push, b.bending[number])  # after the push-off
        to = b.contact(i, offset, td)
        td, offset = b.flight(i + 3, offset, to)
    return b


def _swing_clearance(b, i, offset, td, number, push, terms):
    """Return the swinging leg's bending terms that keep its foot over the runway in the contact of sub-phase i.

    The contact is built afresh from the touch-down state ``td`` with the push-off ``push`` for each round of
    :func:`jumper.synthesis.clearance.clear_feet`, from the bending ``terms`` already found; the rounds' reports go
    to ``b.corrections["clearance_bending"]`` (a second call, after the push-off, adds its own).
    """
    first, last, side = b.contact_nodes(i)
    swing = [s for s in SIDES if s != side]

    def contact_of(phi, _):
        return _scratch_contact(b, i, offset, td, number, push, phi.terms).pieces[-1][2]

    # the contact builds its own base curves: this LegBending carries the bending only
    phi, _, report = clear_feet(b.model, LegBending(None, b.nodes.t[first:last + 1] + offset, terms), contact_of,
                                sides=swing)
    b.corrections["clearance_bending"].setdefault(f"contact {number[2:]}", []).extend(report)
    return phi.terms


def _scratch_contact(b, i, offset, td, number, push, bending) -> Builder:
    """Return a builder holding only the contact of sub-phase i, built from ``td`` with this push-off and bending."""
    scratch = Builder(b.model, b.nodes, {number: push}, {number: bending}, b.match_take_off, b.keep_ranges)
    scratch.contact(i, offset, td)
    return scratch


def _stance_signs(b, i, offset, td, number, coefficients, bending):
    """:func:`jumper.synthesis.curves.least_push_off`'s torques, margins and change for one contact built afresh."""
    model, nodes = b.model, b.nodes
    scratch = _scratch_contact(b, i, offset, td, number, coefficients, bending)
    flat, to = scratch.events["FLAT" + number[2:]], scratch.events[number]
    t = np.arange(flat + curves.WINDOW[0], to - curves.WINDOW[1], 1.0 / curves.RATE)
    q, v, a, support, _ = sample_pieces(scratch, t)
    tau = ground_truth(model, q, v, a, support)[1]
    _, knee, ankle = (int(j) for j in LEG_JOINTS[nodes.subphases[i][2]])
    whole = np.arange(scratch.events["TD" + number[2:]], to, 0.1 / curves.RATE)  # R is cheap: 10 kHz
    return (tau[:, knee], -tau[:, ankle], *scratch.reaction_room(whole))
