"""The pieces of the committed SYNTHETIC triple jump: each contact and flight built from the solver's nodes.

:class:`Builder` adds the motion piece by piece, in time order; what each piece holds and why is the docstring of
:mod:`jumper.synthesis.committed`, which drives it (push-off correction, swinging-leg clearance) and samples it.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from jumper.errors import JumperError
from jumper.model.kinematics import angular_momentum, centre_of_mass, hinge_angles, rotate
from jumper.model.loading import GRAVITY
from jumper.model.names import LEG_JOINTS, LEG_SEGMENTS
from jumper.synthesis import curves
from jumper.synthesis.clearance import LegBending, clear_feet
from jumper.synthesis.curves import bump, bumped, cone_reaction, quintic, range_safe, reference, triple
from jumper.synthesis.limits import MU
from jumper.synthesis.motion import flight_evaluator, landing_bump, landing_grid, momentum_rate, stance_state
from jumper.synthesis.nodes import Nodes
from jumper.synthesis.phases import Mode
from jumper.synthesis.range_keeping import checked_hinges, keep_ranges
from jumper.synthesis.switches import _point, _point_xy, still_velocity, zero_force_acceleration


def _foot_angle(model, side, x):
    """Return the foot's absolute angle (or rate, acceleration) from q (or v, a) rows (N, 16)."""
    foot = LEG_SEGMENTS[side][2]
    return x[:, 2] + hinge_angles(model, x) @ model.path_to[foot, 1:]


class Builder:
    """Builds the motion piece by piece, in time order (:mod:`jumper.synthesis.committed`'s docstring)."""

    def __init__(self, model, nodes: Nodes, push_off=None, bending=None, match_take_off=False, keep_ranges=False):
        self.model, self.nodes = model, nodes
        self.match_take_off = match_take_off  # the solver's take-off angular momentum by the flat share
        self.keep_ranges = keep_ranges  # hinge curves bent back into their ranges between the nodes
        self.push_off = {} if push_off is None else dict(push_off)  # TOn -> curves.reshaped_shift coefficients
        self.bending = {} if bending is None else dict(bending)  # TOn -> the swinging leg's LegBending terms
        self.phi = hinge_angles(model, nodes.q)
        self.corrections: dict = {k: {} for k in ("touch_down_rates", "switch_accelerations", "flight_bumps",
            "flight_times", "landings", "clearance_bending", "take_off_com_shift_mm", "take_off_shift_cone_share",
            "push_off", "trunk_change_deg", "take_off_match", "range_bending")}
        self.pieces: list = []  # (t0, t1, evaluate, mode, side)
        self.events: dict = {}

    def contact_nodes(self, i):
        """First and last node of the contact whose heel sub-phase is sub-phase i, and its side."""
        subs = self.nodes.subphases
        return subs[i][3], subs[i + 2][4], subs[i][2]

    def reference_switch(self, first, last, k, side, point, q, v):
        """Return a reference acceleration at node k of the contact first..last for the state (q, v).

        Hinges and foot angle from not-a-knot cubic splines through the nodes; the root so the ``point`` is still.
        """
        n, model = self.nodes, self.model
        tn = n.t[first:last + 1]
        a = np.zeros(16)
        a[model.hinge_v_index] = reference(tn, self.phi[first:last + 1])(n.t[k], 2) * model.hinge_sign
        foot = _foot_angle(model, side, n.q[first:last + 1])
        sub = [s for s in n.subphases if s[3] <= k <= s[4] and s[1] in (Mode.HEEL, Mode.BALL)][0]
        k0, k1 = sub[3], sub[4]
        a_foot = float(reference(n.t[k0:k1 + 1], foot[k0 - first:k1 - first + 1])(n.t[k], 2))
        a[2] = a_foot - self.phi_path(side, a)
        a[:2] -= _point(model, side, point, q, v, a)[2]
        return a

    def phi_path(self, side, x):
        """Sum of the hinge entries of x (16,) from the head to the ``side`` foot."""
        return float(hinge_angles(self.model, x[None])[0] @ self.model.path_to[LEG_SEGMENTS[side][2], 1:])

    def contact(self, i, offset, td_state):
        """Add the three pieces of the contact starting at sub-phase i, from the touch-down state; return the TO state.

        The centre of mass follows m c_ddot = R + m g, R the node reaction in its cone (:func:`jumper.synthesis.
        curves.cone_reaction`) from the touch-down state, plus the shift to the solver's take-off position and the
        push-off correction (:func:`jumper.synthesis.curves.reshaped_shift`); the foot angle and the hinges other
        than the stance hip, knee and ankle are quintic splines through the nodes; those three follow from the
        centre of mass (:func:`jumper.synthesis.motion.stance_state`). The lower trunk's angle makes the angular momentum about
        the centre of mass L(t) = L_td + int (x_C - c_x) R_y + c_y R_x dt, with x_C the heel's, the toe's or, in
        the flat sub-phase, between them by the solver's toe share N_toe / (N_heel + N_toe) (PCHIP, in [0, 1]) plus
        d :func:`jumper.synthesis.curves.bump` over it, d the height that gives the solver's angular momentum at
        the take-off node (with ``match_take_off``: the built contact's differed by up to 1.1 kg m^2/s, which turned
        the rate-bounded solution's step flight 2 deg off its landing angle, more than a bump within the ranges can
        turn back):
        its rate is (L - L|rate 0) / (dL / d rate) (L is affine in it), found by Picard iteration on a grid of 16
        points per interval (to 1e-12 rad), its acceleration from dL/dt (affine in it too) at every sample.
        """
        model, n = self.model, self.nodes
        first, last, side = self.contact_nodes(i)
        number = 1 + sum(1 for s in n.subphases[:i] if s[1] == Mode.HEEL)
        q_td, v_td, a_td = td_state
        tn = n.t[first:last + 1] + offset
        t_td = tn[0]
        force, weight = cone_reaction(tn, *(n.reaction[first:last + 1, :2].T / model.mass), MU)
        velocity, position = force.antiderivative(1), force.antiderivative(2)
        c0, cd0, _ = (x[0] for x in centre_of_mass(model, q_td[None], v_td[None], a_td[None]))
        g = np.array([0.0, -GRAVITY])

        def free(t):
            dt = (t - t_td)[:, None]
            return (c0 + cd0 * dt + 0.5 * g * dt**2 + position(t) - position(t_td) - velocity(t_td) * dt,
                    cd0 + g * dt + velocity(t) - velocity(t_td), g + force(t))

        # the solver's take-off centre of mass (relative to the heel's anchor), reached by a shift D carried by the
        # cone's weight (curves.reshaped_shift) with the push-off correction, if any
        heel_node = _point(model, side, "heel", n.q[first], np.zeros(16), np.zeros(16))[0]
        anchor = _point(model, side, "heel", q_td, v_td, a_td)[0]
        target = anchor + centre_of_mass(model, n.q[last][None])[0] - heel_node
        D = target - free(tn[-1:])[0][0]
        self.corrections["take_off_com_shift_mm"][f"TO{number}"] = [float(x * 1e3) for x in D]

        coefficients = self.push_off.get(f"TO{number}")
        shift, b = curves.reshaped_shift(weight, t_td, tn[-1], D, coefficients)
        self.corrections["take_off_shift_cone_share"][f"TO{number}"] = curves.cone_share(b, MU)  # <= 1 suffices
        if coefficients is not None:
            self.corrections["push_off"][f"TO{number}"] = [float(x) for x in coefficients]
        def com(t):
            return tuple(x + y for x, y in zip(free(t), shift(t), strict=True))

        def reaction_room(t):
            """Return mu R_y -+ R_x, the uncorrected peak of R_y less R_y, and R less the uncorrected R, on t [BW]."""
            unshifted = curves.reshaped_shift(weight, t_td, tn[-1], D)[0]
            peak = float((force(t)[:, 1] + unshifted(t)[2][:, 1]).max())
            R = force(t) + shift(t)[2]
            room = np.concatenate([MU * R[:, 1] - R[:, 0], MU * R[:, 1] + R[:, 0], peak - R[:, 1]]) / GRAVITY
            return room, (shift(t)[2] - unshifted(t)[2]).ravel() / GRAVITY

        self.reaction_room = reaction_room

        def trunk_of(x):
            return x[:, 2] + hinge_angles(model, x)[:, :3].sum(1)

        ends_td = [hinge_angles(model, x[None])[0] for x in (v_td, a_td)]
        ref = reference(tn, self.phi[first:last + 1])
        ends_to = [ref(tn[-1], 1), ref(tn[-1], 2)]
        values = self.phi[first:last + 1].copy()
        values[0] = hinge_angles(model, q_td[None])[0]
        phi = LegBending(quintic(tn, values, ends_td, ends_to), tn, self.bending.get(f"TO{number}", ()))
        if self.keep_ranges:  # after the swinging leg's clearance bending; the hinges the stance does not set
            phi, self.corrections["range_bending"][f"contact {number}"] = keep_ranges(
                model, phi, [j for j in checked_hinges(model) if j not in LEG_JOINTS[side]])
        trunk_nodes = trunk_of(n.q[first:last + 1])
        trunk_nodes[0] = trunk_of(q_td[None])[0]
        trunk_ref = reference(tn, trunk_nodes)
        trunk_guess = quintic(tn, trunk_nodes, [float(trunk_of(x[None])[0]) for x in (v_td, a_td)],
                              (float(trunk_ref(tn[-1], 1)), float(trunk_ref(tn[-1], 2))))
        foot_td = [float(_foot_angle(model, side, x[None])[0]) for x in (q_td, v_td, a_td)]
        self.corrections["landings"][f"TD{number}"] = {"heel_height_mm": float(anchor[1] * 1e3)}
        # the foot: angle curves per sub-phase, the pinned points, and where the ground's force acts (x_C)
        subs = n.subphases[i:i + 3]
        bounds = [n.t[k0] + offset for _, _, _, k0, _ in subs] + [tn[-1]]
        heel_sub, flat_sub, ball_sub = subs
        k0, k1 = heel_sub[3], heel_sub[4]
        values = _foot_angle(model, side, n.q[k0:k1 + 1])
        values[0] = foot_td[0]
        heel_spline = quintic(n.t[k0:k1 + 1] + offset, values, foot_td[1:], (0.0, 0.0))
        flat_angle = float(values[-1])
        toe_anchor = anchor + rotate(np.array([flat_angle]), model.toe_xy[side] - model.heel_xy[side])[0]
        k0, k1 = ball_sub[3], ball_sub[4]
        values = _foot_angle(model, side, n.q[k0:k1 + 1])
        values[0] = flat_angle
        tk = n.t[k0:k1 + 1] + offset
        end = reference(tk, values)
        ball_spline = quintic(tk, values, (0.0, 0.0), (float(end(tk[-1], 1)), float(end(tk[-1], 2))))
        k0, k1 = flat_sub[3], flat_sub[4]
        F = n.forces[k0:k1 + 1]
        share = np.clip(np.where(F[:, 1] + F[:, 2] > 0, F[:, 2] / np.maximum(F[:, 1] + F[:, 2], 1e-300), 0.0), 0, 1)
        share[0], share[-1] = 0.0, 1.0  # the toe arrives unloaded, the heel leaves unloaded
        toe_share = PchipInterpolator(n.t[k0:k1 + 1] + offset, share)

        def which(t):
            return np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, 2)

        height = 0.0  # of the take-off match's share bump (set below; cop_x reads the latest)

        def cop_x(t):
            w = which(t)
            flat_t = np.clip(t, bounds[1], bounds[2])
            share_t = np.clip(toe_share(flat_t) + height * bump(flat_t, bounds[1], bounds[2]), 0.0, 1.0)
            flat_x = anchor[0] + share_t * (toe_anchor[0] - anchor[0])
            return np.where(w == 0, anchor[0], np.where(w == 1, flat_x, toe_anchor[0]))

        def frames(t, th):
            """(q, v, a) at t for the lower-trunk angle triple th; heel, flat or ball per time."""
            w = which(t)
            out = [np.empty((len(t), 16)) for _ in range(3)]
            for k, spline in enumerate((heel_spline, None, ball_spline)):
                rows = w == k
                if not rows.any():
                    continue
                tr = t[rows]
                z = np.zeros((len(tr), 2))
                foot = (triple(spline, tr) if spline is not None else
                        (np.full(len(tr), flat_angle), np.zeros(len(tr)), np.zeros(len(tr))))
                point = (anchor if k < 2 else toe_anchor, "heel" if k < 2 else "toe")
                res = stance_state(model, side, (np.tile(point[0], (len(tr), 1)), z, z), foot,
                                   tuple(x[rows] for x in th), com(tr), triple(phi, tr),
                                   point_xy=_point_xy(model, side, point[1]))
                for o, x in zip(out, res, strict=True):
                    o[rows] = x
            return out

        # the angular momentum about the centre of mass: L_dot = (x_C - c_x) R_y + c_y R_x, the moment of the
        # force at the centre of pressure; its integral from the touch-down sets the lower trunk's rate
        grid = np.unique(np.r_[np.linspace(tn[0], tn[-1], 16 * (last - first) + 1), bounds])
        c_grid, _, cdd_grid = com(grid)
        R_grid = model.mass * (cdd_grid - g)  # the reaction the centre of mass's path needs (shift included)
        L_td = float(angular_momentum(model, q_td[None], v_td[None])[0])
        L_target = None

        def trunk_rate(t, theta):
            zero = np.zeros(len(t))
            q0, v0, _ = frames(t, (theta, zero, zero))
            _, v1, _ = frames(t, (theta, zero + 1.0, zero))
            L0, L1 = angular_momentum(model, q0, v0), angular_momentum(model, q0, v1)
            return (L_td + L_target(t) - L_target(tn[0]) - L0) / (L1 - L0)

        def settle(theta):
            nonlocal L_target
            gamma = (cop_x(grid) - c_grid[:, 0]) * R_grid[:, 1] + c_grid[:, 1] * R_grid[:, 0]
            L_target = CubicSpline(grid, gamma).antiderivative()
            for _ in range(40):
                rate = trunk_rate(grid, theta)
                new = trunk_nodes[0] + CubicSpline(grid, rate).antiderivative()(grid)
                step = float(np.abs(new - theta).max())
                theta = new
                if step < 1e-12:
                    return theta
            raise JumperError(f"committed motion: contact {number}: the lower trunk's angle did not settle ({step:.1e})")

        theta = settle(trunk_guess(grid))
        if self.match_take_off:
            # the solver's take-off angular momentum, by the flat sub-phase's toe share (module text): L is linear
            # in the bump's height d, L_to(d) = L_to(0) + d int bump (x_toe - x_heel) R_y dt (the share unclipped)
            L_solver = float(angular_momentum(model, n.q[last][None], n.v[last][None])[0])
            lever = (toe_anchor[0] - anchor[0]) * R_grid[:, 1]
            per_share = CubicSpline(grid, bump(grid, bounds[1], bounds[2]) * lever).integrate(grid[0], grid[-1])
            L_to = L_td + float(L_target(tn[-1]) - L_target(tn[0]))
            height = (L_solver - L_to) / per_share
            theta = settle(theta)
            self.corrections["take_off_match"][f"TO{number}"] = {
                "share_bump": float(height), "momentum_change": float(L_solver - L_to),
                "momentum_left": float(L_td + L_target(tn[-1]) - L_target(tn[0]) - L_solver)}
        trunk = CubicSpline(grid, theta)
        self.corrections["trunk_change_deg"][f"TO{number}"] = float(np.degrees(theta[-1] - trunk_nodes[-1]))

        def evaluate(t):
            th = trunk(t)
            thd = trunk_rate(t, th)
            zero = np.zeros(len(t))
            q0, v0, a0 = frames(t, (th, thd, zero))
            _, _, a1 = frames(t, (th, thd, zero + 1.0))
            c, _, cdd = com(t)
            R = model.mass * (cdd - g)
            want = (cop_x(t) - c[:, 0]) * R[:, 1] + c[:, 1] * R[:, 0]
            Ld0, Ld1 = momentum_rate(model, q0, v0, a0), momentum_rate(model, q0, v0, a1)
            return frames(t, (th, thd, (want - Ld0) / (Ld1 - Ld0)))

        for k, (_, mode, _, _, _) in enumerate(subs):
            self.events[{Mode.HEEL: "TD", Mode.FLAT: "FLAT", Mode.BALL: "BALL"}[mode] + str(number)] = float(bounds[k])
            self.pieces.append((bounds[k], bounds[k + 1], evaluate, mode, side))
        state = tuple(x[0] for x in evaluate(np.array([tn[-1]])))
        self.events[f"TO{number}"] = float(n.t[last] + offset)
        return state

    def still_landing(self, i, q, momentum):
        """(v, a) at the touch-down of contact sub-phase i for configuration q and root momentum (3,)."""
        model, n = self.model, self.nodes
        first, last, side = self.contact_nodes(i)
        k = first
        v, change = still_velocity(model, q, n.v[k], side, "heel", momentum)
        number = 1 + sum(1 for s in n.subphases[:i] if s[1] == Mode.HEEL)
        self.corrections["touch_down_rates"][f"TD{number}"] = [float(x) for x in change]
        a_ref = self.reference_switch(first, last, k, side, "heel", q, v)
        a, change = zero_force_acceleration(model, q, v, a_ref, side, "heel")
        self.corrections["switch_accelerations"][f"TD{number}"] = [float(x) for x in change]
        return v, a

    def ranged(self, name):
        """Return the ``keep`` of a flight's :func:`clear_feet` (None without ``keep_ranges``); reports per round."""
        if not self.keep_ranges:
            return None

        def keep(phi):
            phi, report = keep_ranges(self.model, phi)
            self.corrections["range_bending"].setdefault(name, []).append(report)
            return phi
        return keep

    def flight(self, i, offset, start):
        """Add the flight of sub-phase i from ``start`` (q, v, a) at its first node; return (TD state, new offset).

        Between contacts the flight's time makes the heel of the next contact land; for the approach, ``start`` is
        the touch-down state and the flight is integrated backwards.
        """
        model, n = self.model, self.nodes
        name, _, _, first, last = n.subphases[i]
        tn = n.t[first:last + 1] + offset
        values = self.phi[first:last + 1].copy()
        ref = reference(tn, values)
        q0, v0, a0 = start
        if i > 0:  # from the take-off state: the contact's stance hinges are not the node's
            values[0] = hinge_angles(model, q0[None])[0]
        rates = hinge_angles(model, v0[None])[0], hinge_angles(model, a0[None])[0]
        if i in (0, len(n.subphases) - 1):  # the approach (backwards from the first touch-down), the last flight
            ends = (ref(tn[0], 1), rates[0]) if i == 0 else (rates[0], ref(tn[-1], 1))
            t0 = tn[-1] if i == 0 else tn[0]
            phi, _, self.corrections["clearance_bending"][name] = clear_feet(
                model, LegBending(range_safe(tn, values, *ends, model), tn, free=(i == 0, i > 0)),
                lambda p, c: flight_evaluator(model, t0, (q0, v0), p, tn), keep=self.ranged(name))
            self.pieces.append((tn[0], tn[-1], flight_evaluator(model, t0, (q0, v0), phi, tn), Mode.FLIGHT, None))
            return None, offset
        # the landing posture: the node's hinges and root angle; the heel on the runway at the flight's end
        side = n.subphases[i + 1][2]
        q_node = n.q[last].copy()
        c0, cd0, _ = (x[0] for x in centre_of_mass(model, q0[None], v0[None], np.zeros((1, 16))))
        com_rel = centre_of_mass(model, q_node[None])[0] - q_node[:2]
        heel_rel = _point(model, side, "heel", q_node, np.zeros(16), np.zeros(16))[0] - q_node[:2]
        drop = c0[1] - (com_rel[1] - heel_rel[1])  # the centre of mass falls to the height it has at heel strike
        disc = cd0[1] ** 2 + 2 * GRAVITY * drop
        if disc <= 0:
            raise JumperError(f"committed motion: after the {name} take-off the heel cannot reach the runway")
        T = (cd0[1] + np.sqrt(disc)) / GRAVITY
        T_nodes = tn[-1] - tn[0]
        times = tn[0] + (tn - tn[0]) * T / T_nodes
        self.corrections["flight_times"][name] = {"solver_s": float(T_nodes), "committed_s": float(T)}
        c_td = c0 + cd0 * T + 0.5 * np.array([0.0, -GRAVITY]) * T**2
        cd_td = cd0 + np.array([0.0, -GRAVITY]) * T
        q_td = q_node.copy()
        q_td[:2] = c_td - com_rel
        L0 = float(angular_momentum(model, q0[None], v0[None])[0])
        r = c_td - q_td[:2]
        momentum = np.array([model.mass * cd_td[0], model.mass * cd_td[1],
                             L0 + model.mass * (r[0] * cd_td[1] - r[1] * cd_td[0])])
        v_td, a_td = self.still_landing(i + 1, q_td, momentum)
        phi, c, self.corrections["clearance_bending"][name] = clear_feet(
            model, LegBending(range_safe(times, values, rates[0], hinge_angles(model, v_td[None])[0], model), times),
            lambda p, c: flight_evaluator(model, times[0], (q0, v0), bumped(p, times[0], times[-1], c), times),
            lambda p: landing_bump(model, times, (q0, v0), p, q_td[2], name), keep=self.ranged(name))
        self.corrections["flight_bumps"][name] = [float(x) for x in c]
        phi_of_t = bumped(phi, times[0], times[-1], c)
        evaluate = flight_evaluator(model, times[0], (q0, v0), phi_of_t, times)
        self.pieces.append((times[0], times[-1], evaluate, Mode.FLIGHT, None))
        end = tuple(x[-1] for x in evaluate(landing_grid(times)))
        return end, offset + (T - T_nodes)
