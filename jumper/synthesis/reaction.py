"""The stance foot's heel and toe forces reduced to the paper's ground reaction (R_x, R_y, M_P) at P (numpy).

Blajer 2013 Sect. 2 and design section 8: the ground's forces on the foot are replaced by one force at P and a
moment about P. With the normal forces N_heel, N_toe at the heel and toe landmarks and the friction R_x acting at
the point ``a`` (the heel while it is pinned, else the toe)::

    R_x = R_x,    R_y = N_heel + N_toe
    M_P = (x_heel - x_P) N_heel + (x_toe - x_P) N_toe - (y_a - y_P) R_x                  [N m]

The loaded points lie on the runway (y = 0 to the solver's tolerance), so this is the design's
M_P = (x_C - x_P) R_y + y_P R_x with the centre of pressure x_C = (x_heel N_heel + x_toe N_toe) / R_y.
"""

from __future__ import annotations

import numpy as np

from jumper.dynamics.contact import GroundContact
from jumper.errors import JumperError
from jumper.model.vocabulary import SIDES, Support
from jumper.synthesis.contact_checks import foot_landmarks


def reduce_to_p(model, q: np.ndarray, support: np.ndarray, forces: np.ndarray, heel_pinned: np.ndarray) -> np.ndarray:
    """Ground reaction at P, (N, 3): R_x, R_y [N], M_P [N m]; zero on flight nodes.

    Parameters
    ----------
    model : JumperModel
    q : (N, 16) configurations
    support : (N,) Support codes: the stance foot of each node (FLIGHT: no force)
    forces : (N, 3) R_x, N_heel, N_toe [N]
    heel_pinned : (N,) bool, True where the friction acts at the heel (else at the toe)
    """
    q, forces = np.atleast_2d(q), np.atleast_2d(forces)
    if forces.shape != (len(q), 3) or len(support) != len(q) or len(heel_pinned) != len(q):
        raise JumperError(f"reduce_to_p: q {q.shape}, support {np.shape(support)}, forces {forces.shape} and "
                          f"heel_pinned {np.shape(heel_pinned)} must describe the same nodes")
    out = np.zeros((len(q), 3))
    for side in SIDES:
        rows = np.asarray(support) == Support.of_side(side)
        if not rows.any():
            continue
        marks = foot_landmarks(model, q[rows], side)
        P, heel, toe = marks["P"], marks["heel"], marks["toe"]
        R_x, N_h, N_t = forces[rows].T
        y_a = np.where(np.asarray(heel_pinned)[rows], heel[:, 1], toe[:, 1])
        out[rows, 0] = R_x
        out[rows, 1] = N_h + N_t
        out[rows, 2] = (heel[:, 0] - P[:, 0]) * N_h + (toe[:, 0] - P[:, 0]) * N_t - (y_a - P[:, 1]) * R_x
    return out


def centre_of_pressure(model, q: np.ndarray, support: np.ndarray, reaction: np.ndarray) -> np.ndarray:
    """x_C (N,) [m] where the reaction (R_x, R_y, M_P) at P meets the runway (y = 0); NaN where R_y <= 0.

    x_C = x_P + (M_P - y_P R_x) / R_y (the design's reduction solved for x_C).
    """
    out = np.full(len(q), np.nan)
    for side in SIDES:
        rows = (np.asarray(support) == Support.of_side(side)) & (reaction[:, 1] > 0)
        if rows.any():
            P = foot_landmarks(model, np.atleast_2d(q)[rows], side)["P"]
            out[rows] = GroundContact.centre_of_pressure(P, reaction[rows])
    return out
