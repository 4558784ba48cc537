"""Contact geometry of a motion: where the supporting foot and its ground reaction stop being physical.

Three checks per contact (a run of frames with the same supporting foot), reported rather than enforced:

* the heel below the runway: the heel landmark's height y_heel < -1 mm (the foot rotated toe-up about P);
* a point on the runway sliding: the horizontal travel of the heel and of the toe landmark over the frames in
  which that point is on the runway (|y| <= 1 mm; a foot rolls heel -> flat -> ball, but a point that touches the
  runway does not slide), and the friction coefficient |R_x| / R_y the ground would need while it moves under load;
* the centre of pressure off the foot: the ground reaction reduced to P (R_x, R_y, M_P; Blajer 2013 Sect. 2)
  acts on the runway at x_COP = x_P + (M_P - y_P R_x) / R_y, which must lie between the heel and the toe
  landmarks' horizontal positions, to :data:`COP_ROUNDOFF` (checked where R_y > 0.1 body weights, so that the ratio
  means something). Until 2026-12-25 (session 13) the report left out y_P R_x, which is not zero once the heel
  lifts and P with it, and had no round-off tolerance: it put the committed jump's true pressure centre, which
  sits on the toe landmark through the ball sub-phases, off the foot in 18 of 48 loaded frames.
"""

from __future__ import annotations

import numpy as np

from jumper.dynamics.contact import GroundContact
from jumper.model.kinematics import joint_and_com_positions, point_position, segment_angles
from jumper.model.names import LEG_SEGMENTS
from jumper.model.vocabulary import SIDES, Support, support_codes
from jumper.recordings.contacts import intervals

HEEL_TOLERANCE = 1e-3
"""Heel depth [m] below which the heel counts as under the runway (1 mm: well above round-off)."""
COP_ROUNDOFF = 1e-6
"""How far [m] the centre of pressure may pass the heel or toe landmark: 1 um, round-off of M_P / R_y for a pressure
centre that sits on the pinned landmark (M_P ~ 10^3 N m carries ~1e-13 N m; R_y > 0.1 BW = 75 N)."""
SLIDE_STEP = 1e-6
"""Travel of P between two frames [m] above which P counts as moving (1 um: well above round-off)."""


def contacts(support: np.ndarray) -> list[tuple[str, int, int]]:
    """Return the runs (side, first frame, stop frame) of consecutive frames on the same supporting foot.

    Parameters
    ----------
    support : (N,)
        Support codes or labels (:func:`~jumper.model.vocabulary.support_codes`).
    """
    codes = support_codes(support, len(support))
    runs = [(side, int(a), int(b)) for side in SIDES for a, b in intervals(codes == Support.of_side(side))]
    return sorted(runs, key=lambda run: run[1])


def foot_landmarks(model, q: np.ndarray, side: str) -> dict[str, np.ndarray]:
    """World positions (N, 2) [m] of the ``side`` foot's P, heel and toe landmarks for q (N, 16)."""
    theta = segment_angles(model, q)
    O, _ = joint_and_com_positions(model, q[:, :2], theta)
    foot = LEG_SEGMENTS[side][2]
    return {name: point_position(model, O, theta, foot, xy)
            for name, xy in (("P", model.contact_xy[side]), ("heel", model.heel_xy[side]),
                             ("toe", model.toe_xy[side]))}


def contact_report(model, q: np.ndarray, support, ground_reaction: np.ndarray | None = None,
                   t: np.ndarray | None = None) -> list[str]:
    """One line per contact and failed check (see the module docstring); an empty list when all hold.

    Parameters
    ----------
    q : (N, 16) configurations; support : (N,) Support codes or labels
    ground_reaction : (N, 3) R_x, R_y [N], M_P [N m] at P, optional (the COP check needs it)
    t : (N,) times [s], optional (lines then give times instead of frames)
    """
    lines = []
    q = np.atleast_2d(q)
    for n, (side, a, b) in enumerate(contacts(support), start=1):
        where = (lambda k: f"t = {t[k]:.3f} s") if t is not None else (lambda k: f"frame {k}")
        marks = foot_landmarks(model, q[a:b], side)
        label = f"contact {n} ({side}, {where(a)} to {where(b - 1)})"
        heel_y = marks["heel"][:, 1]
        below = heel_y < -HEEL_TOLERANCE
        if below.any():
            k = int(np.argmin(heel_y))
            lines.append(f"{label}: heel {-heel_y[k] * 1e3:.0f} mm below the runway at {where(a + k)} "
                         f"({int(below.sum())} of {b - a} frames)")
        if ground_reaction is not None:
            R_x, R_y, M_P = ground_reaction[a:b].T
            loaded = R_y > 0.1 * model.weight
        for point in ("heel", "toe"):
            on = np.abs(marks[point][:, 1]) <= HEEL_TOLERANCE
            if on.sum() < 2:
                continue
            x = marks[point][on, 0]
            slide = float(np.ptp(x))
            if slide <= HEEL_TOLERANCE:
                continue
            text = f"{label}: the {point} slides {slide * 1e3:.0f} mm along the runway while on it"
            if ground_reaction is not None:
                step = np.abs(np.diff(x)) > SLIDE_STEP
                held = loaded[on] & (np.r_[step, False] | np.r_[False, step])  # loaded while it moves
                if held.any():
                    ratio = np.max(np.abs(R_x[on][held]) / R_y[on][held])
                    text += f" (a friction coefficient |R_x| / R_y of up to {ratio:.2f} while it moves)"
            lines.append(text)
        if ground_reaction is not None:
            # x_COP - x_P [m] (GroundContact.centre_of_pressure: NaN where R_y <= 0, never a loaded frame)
            offset = GroundContact.centre_of_pressure(marks["P"], ground_reaction[a:b]) - marks["P"][:, 0]
            back = marks["heel"][:, 0] - marks["P"][:, 0]
            front = marks["toe"][:, 0] - marks["P"][:, 0]
            off = loaded & ((offset < np.minimum(back, front) - COP_ROUNDOFF)
                            | (offset > np.maximum(back, front) + COP_ROUNDOFF))
            if off.any():
                lines.append(f"{label}: centre of pressure off the foot in {int(off.sum())} of {int(loaded.sum())} "
                             f"loaded frames (x_COP - x_P from {offset[loaded].min():.2f} to "
                             f"{offset[loaded].max():.2f} m; the foot spans {back.min():.2f} to {front.max():.2f} m)")
    return lines
