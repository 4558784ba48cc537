"""Determinate inverse dynamics: ground reaction and all 13 hinge torques (Blajer 2013, Sects. 3.1-3.2).

Projected formulation (Eq. 15, the default). The generalized forces ``Q = D^T (M p_ddot - f_g)`` in Pinocchio's
coordinates are, row by row, the base force, the moment about T and, for each hinge, the moment about it of the
inertial-minus-gravity forces of the subtree beyond it. Since ``D^T A_r = J_P^T`` and ``D^T B_tau = [0; I]``,
``Q = J_P^T lambda_r + [0; tau]``: the three base rows give lambda_r = (R_x, R_y, M_P) and the hinge rows
``tau = Q_hinge - J_P,hinge^T lambda_r``. ``Q`` is evaluated from p_ddot as given (the paper's way, valid for
measured p that violate the joint constraints slightly); :func:`generalized_forces_rnea` gives the same ``Q`` with
Pinocchio's RNEA, and for consistent (q, v, a) ``Q = rnea(q, v, a)``.

Full formulation (Eq. 13): ``[lambda_r; tau; lambda*] = W^-1 (M p_ddot - f_g)`` with the 42 x 42 ``W`` of Eq. 12,
which also yields the rigid joint reactions lambda* (muscle forces not included) of all 13 hinges.

Torques here are about +Z, parent on child, paper order (``model.joint_names``); the base residual is the external
wrench at T that the motion would need (force [N], moment about T [N m]). How the ground's wrench enters (P, J_P,
the split per support code of :class:`~jumper.model.vocabulary.Support`) is the contact model's:
:class:`jumper.dynamics.contact.GroundContact`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin

from jumper.dynamics.contact import GroundContact
from jumper.dynamics.paper_matrices import W_matrix, gravity_force, mass_matrix
from jumper.model.kinematics import cross, fit_configuration, joint_and_com_positions, q_from_p, segment_angles
from jumper.model.loading import GRAVITY
from jumper.model.names import LEG_SEGMENTS, N_HINGES, N_SEGMENTS
from jumper.model.vocabulary import SIDES, Support


@dataclass
class Determinate:
    """Arrays of the determinate solution (N frames).

    Attributes
    ----------
    ground_reaction : (N, 3) R_x, R_y [N], M_P [N m] (zero in flight)
    residual : (N, 3) external wrench at T still needed: force [N], moment about T [N m]
    joint_torques : (N, 13) [N m], +Z, parent on child
    Q : (N, 16) generalized forces D^T (M p_ddot - f_g): base (F_x, F_y, moment about T) then hinges, paper order
    contact_point : (N, 2) world position of P of the supporting foot [m] (NaN in flight)
    joint_positions, com_positions : (N, 14, 2) [m], of the fitted configuration
    theta : (N, 14) [rad]
    q : (N, 16) Pinocchio configuration fitted to p
    constraint_violation : (N,) [m]
    rigid_reactions : (N, 13, 2) lambda* of Eq. 13 [N] (force of parent on child) or None
    segment_forces : (N, 14, 2) m_i (a_Ci - g) [N], the loads Q was built from (the joint reactions reuse them)
    indeterminate : (N,) bool, double-support frames (ground reaction, residual and leg torques NaN) or None
    """

    ground_reaction: np.ndarray
    residual: np.ndarray
    joint_torques: np.ndarray
    Q: np.ndarray
    contact_point: np.ndarray
    joint_positions: np.ndarray
    com_positions: np.ndarray
    theta: np.ndarray
    q: np.ndarray
    constraint_violation: np.ndarray
    segment_forces: np.ndarray
    rigid_reactions: np.ndarray | None = None
    indeterminate: np.ndarray | None = None


def join(parts: list[Determinate]) -> Determinate:
    """Return the determinate solution of consecutive blocks of frames as one (each array concatenated over frames).

    A block may carry ``indeterminate=None`` (no double support): it counts as all False once another block has the
    array.
    """
    if len(parts) == 1:
        return parts[0]
    joined: dict[str, np.ndarray | None] = {}
    for f in fields(Determinate):
        values = [getattr(x, f.name) for x in parts]
        if all(v is None for v in values):
            joined[f.name] = None
        else:
            joined[f.name] = np.concatenate([np.zeros(len(x.q), dtype=bool) if v is None and f.name == "indeterminate"
                                             else v for x, v in zip(parts, values, strict=True)])
    return Determinate(**joined)  # type: ignore[arg-type]  # the optional fields take None


def segment_loads(model, p_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertial-minus-gravity loads of each segment: F_i = m_i (a_Ci - g) (N, 14, 2) [N], N_i = J_i theta_ddot_i (N, 14)."""
    a = np.stack((p_ddot[:, 0::3], p_ddot[:, 1::3]), axis=-1)
    a[:, :, 1] += GRAVITY
    return model.masses[None, :, None] * a, model.inertias * p_ddot[:, 2::3]


def subtree_sums(model, x: np.ndarray) -> np.ndarray:
    """Return y with y[:, k] = sum of x[:, i] over segment k and the segments beyond it: ``model.subtree`` @ x.

    x (N, 14, ...). Summed from the feet and hands up to the head, one elementwise addition per segment, so each
    frame's sums do not depend on the other frames: a matrix product's kernel blocks rows by the array's length
    (OpenBLAS on AMD EPYC gave the last bit of a frame differently in a 37-frame and a 240-frame call).
    """
    y = np.array(x, dtype=float, copy=True)
    for k in range(y.shape[1] - 1, 0, -1):
        y[:, model.parent[k]] += y[:, k]
    return y


def generalized_forces(model, O, C, F, N) -> np.ndarray:
    """Q = D^T (M p_ddot - f_g) (N, 16): base force, moment about T, then hinge moments in paper order (+Z).

    Parameters
    ----------
    O, C : (N, 14, 2) joint and centre-of-mass positions [m]; F (N, 14, 2) [N] and N (N, 14) [N m] from
        :func:`segment_loads`.
    """
    moment_origin = cross(C, F) + N  # moment of each segment's load about the world origin
    SF = subtree_sums(model, F)  # model.subtree @ F, summed up the tree
    Sm = subtree_sums(model, moment_origin)
    Q = np.empty((len(F), 3 + N_HINGES))
    Q[:, 0:2] = SF[:, 0]
    Q[:, 2:] = Sm - cross(O, SF)  # moment about each segment's proximal joint (T for the head)
    return Q


def solve_support(model, Q, O, theta, codes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split Q (N, 16) into lambda_r, tau and the base residual by the per-frame codes (N,) of :class:`Support`.

    Eq. 15 of Blajer 2013 through :meth:`GroundContact.solve`: lambda_r from the base rows, tau = Q_hinge -
    J_P,hinge^T lambda_r; flight leaves Q's base rows as the residual; double support is NaN (indeterminate).
    O (N, 14, 2) [m] and theta (N, 14) [rad] are the fitted configuration.

    Returns ground_reaction (N, 3), joint_torques (N, 13), residual (N, 3), contact_point (N, 2).
    """
    split = GroundContact(model).solve(Q, O, theta, codes)
    return split.ground_reaction, split.joint_torques, split.residual, split.contact_point


def projected(model, p, p_ddot, codes) -> Determinate:
    """Eq. 15 of Blajer 2013, vectorized over frames: p, p_ddot (N, 42); codes (N,) of :class:`Support`."""
    q, violation, O, C = fit_configuration(model, p)
    theta = segment_angles(model, q)
    F, Nz = segment_loads(model, p_ddot)
    Q = generalized_forces(model, O, C, F, Nz)
    s = GroundContact(model).solve(Q, O, theta, codes)
    return Determinate(s.ground_reaction, s.residual, s.joint_torques, Q, s.contact_point, O, C, theta, q, violation,
                       F, indeterminate=s.indeterminate)


def full(model, p, p_ddot, codes) -> Determinate:
    """Eq. 13 of Blajer 2013: one 42 x 42 solve per frame, also giving the rigid joint reactions lambda*.

    codes (N,) of :class:`Support`. Double-support frames are indeterminate: they take the torques of
    :func:`projected` (NaN on the leg hinges), and NaN for lambda_r, the residual and the rigid reactions of every
    hinge with a foot beyond it.
    """
    base = projected(model, p, p_ddot, codes)
    double = base.indeterminate if base.indeterminate is not None else np.zeros(len(p), dtype=bool)
    flight = np.asarray(codes) == Support.FLIGHT
    M, f_g = mass_matrix(model), gravity_force(model)
    solvable = np.where(double, Support.FLIGHT, codes)  # W of double support does not exist: masked below
    W = np.stack([W_matrix(model, p[k], Support(int(c))) for k, c in enumerate(solvable)])
    rhs = p_ddot @ M - f_g
    x = np.linalg.solve(W, rhs[..., None])[..., 0]
    lam = np.where(flight[:, None], 0.0, x[:, :3])
    residual = np.where(flight[:, None], x[:, :3], 0.0)
    tau = x[:, 3 : 3 + N_HINGES]
    reactions = x[:, 3 + N_HINGES :].reshape(-1, N_HINGES, 2)
    if double.any():
        lam[double] = residual[double] = np.nan
        tau[double] = base.joint_torques[double]
        feet = [LEG_SEGMENTS[side][2] for side in SIDES]
        reactions[np.ix_(double, model.subtree[1:, feet].any(axis=1))] = np.nan
    return Determinate(
        lam, residual, tau, base.Q, base.contact_point, base.joint_positions,
        base.com_positions, base.theta, base.q, base.constraint_violation, base.segment_forces,
        rigid_reactions=reactions, indeterminate=double,
    )


def generalized_forces_rnea(model, p, p_ddot) -> np.ndarray:
    """Q = D^T (M p_ddot - f_g) from Pinocchio: ``rnea(q, 0, 0, fext)`` with the inertial loads as external forces.

    With v = a = 0, ``rnea`` returns g(q) - sum_i J_i^T f_i = -D^T f_g + D^T M p_ddot when f_i = -(m_i a_i, J_i
    theta_ddot_i) acts at C_i. Returned in the layout of :func:`generalized_forces` (hinges in paper order, +Z).
    """
    pm = model.pin_model
    data = pm.createData()
    q, _ = q_from_p(model, p, tolerance=None)
    theta = segment_angles(model, q)
    O, C = joint_and_com_positions(model, q[:, :2], theta)
    F, Nz = segment_loads(model, p_ddot)
    F_inertial = F.copy()
    F_inertial[:, :, 1] -= model.masses * GRAVITY  # m a only: rnea adds gravity itself
    joint_of = [pm.frames[pm.getFrameId(n)].parentJoint for n in model.segment_names]
    out = np.empty((len(p), 3 + N_HINGES))
    zero = np.zeros(pm.nv)
    for k in range(len(p)):
        fext = pin.StdVec_Force()
        for _ in range(pm.njoints):
            fext.append(pin.Force.Zero())
        for i in range(N_SEGMENTS):
            c, s = np.cos(theta[k, i]), np.sin(theta[k, i])
            f_world = -F_inertial[k, i]
            moment = cross(C[k, i] - O[k, i], f_world) - Nz[k, i]
            f_local = np.array([c * f_world[0] + s * f_world[1], -s * f_world[0] + c * f_world[1], 0.0])
            fext[joint_of[i]] = pin.Force(f_local, np.array([0.0, 0.0, moment]))
        tau = pin.rnea(pm, data, q[k], zero, zero, fext)
        out[k, :3] = tau[:3]
        out[k, 3:] = tau[model.hinge_v_index] * model.hinge_sign
    return out
