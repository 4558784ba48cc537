"""Measured-force mode: joint torques from the kinematics and measured ground reactions (any support, double too).

With the feet's measured wrenches lambda_f = (R_x, R_y, M_P) at their points P, the projected equations (Eq. 10)
give tau = Q_hinge - sum_f J_Pf,hinge^T lambda_f, and what the base rows leave over,
Q_base - sum_f J_Pf,base^T lambda_f, is the residual wrench at T (what OpenSim reports as residual forces).
"""

from __future__ import annotations

import numpy as np

from jumper.dynamics.determinate import generalized_forces, segment_loads
from jumper.model.kinematics import cross, joint_and_com_positions, point_position, q_from_p, segment_angles
from jumper.model.names import LEG_SEGMENTS


def contact_points(model, p) -> dict:
    """World positions (N, 2) of both points P for the configurations fitted to p (N, 42)."""
    q, _ = q_from_p(model, p)
    theta = segment_angles(model, q)
    O, _ = joint_and_com_positions(model, q[:, :2], theta)
    return {s: point_position(model, O, theta, LEG_SEGMENTS[s][2], model.contact_xy[s]) for s in ("right", "left")}


def measured_force_dynamics(model, p, p_ddot, feet: dict) -> tuple[np.ndarray, np.ndarray]:
    """Joint torques (N, 13) [N m] and the base residual (N, 3) [N, N m about T] given feet wrenches (N, 3)."""
    q, _ = q_from_p(model, p)
    theta = segment_angles(model, q)
    O, C = joint_and_com_positions(model, q[:, :2], theta)
    F, N = segment_loads(model, p_ddot)
    Q = generalized_forces(model, O, C, F, N)
    tau = Q[:, 3:].copy()
    residual = Q[:, :3].copy()
    for side, lam in feet.items():
        foot = LEG_SEGMENTS[side][2]
        P = point_position(model, O, theta, foot, model.contact_xy[side])
        R, M_P = lam[:, :2], lam[:, 2]
        residual[:, :2] -= R
        residual[:, 2] -= cross(P - O[:, 0], R) + M_P
        arm = cross(P[:, None, :] - O[:, 1:], R[:, None, :]) + M_P[:, None]
        tau -= model.path_to[foot, 1:][None, :] * arm
    return tau, residual
