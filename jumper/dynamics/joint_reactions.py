"""Supporting-leg joint reactions from the open-constraint directions (Blajer 2013, Sect. 3.4, Eq. 20).

With z'' the relative X/Y translations at the hip, knee and ankle of the supporting leg (``E''`` of Eq. 5,
:func:`jumper.dynamics.paper_matrices.E_matrix`), Eq. 20 reads
``lambda'' = E''^T [f_g + A_r lambda_r + B_tau' tau' + B_sigma'' sigma - M p_ddot]``. Each column of ``E''``
translates the subtree beyond one joint, so row by row: the force of the proximal segment on the distal one at a
joint equals the inertial-minus-gravity force of the subtree beyond it, minus the ground reaction if the
supporting foot is in it, minus the muscle forces acting on it (hinge torques have no force rows).
"""

from __future__ import annotations

import numpy as np

from jumper.model.names import LEG_JOINTS


def leg_joint_reactions(model, side, F, ground_force, muscle_segment_forces=None) -> np.ndarray:
    """Eq. 20: reactions (N, 6) [N] at hip x, y, knee x, y, ankle x, y of the ``side`` leg.

    Parameters
    ----------
    F : (N, 14, 2) inertial-minus-gravity forces m_i (a_Ci - g) [N]
    ground_force : (N, 2) R_x, R_y on the supporting foot [N] (that foot is in every subtree of its leg)
    muscle_segment_forces : (N, 14, 2) net muscle force on each segment [N], or None (rigid reactions lambda*)
    """
    out = np.empty((F.shape[0], 6))
    for k, j in enumerate(LEG_JOINTS[side]):
        sub = model.subtree[j + 1]
        total = sub @ F - ground_force
        if muscle_segment_forces is not None:
            total -= sub @ muscle_segment_forces
        out[:, 2 * k : 2 * k + 2] = total
    return out
