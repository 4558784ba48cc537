"""Base points (joint centres and segment tips) to the paper's absolute coordinates p (Sect. 4.2).

Each segment is defined by two base points: its proximal joint (the head: the head top T) and a distal point
whose location in the link frame the model gives (the next joint on the chain, the hand tip, the foot's P). The
segment angle is that of the proximal-to-distal line (corrected for a distal point off the xi axis); when the
measured distance differs from the model's, the centre-of-mass location xi_C is scaled by their ratio (eta_C is
not scaled), as the paper does.
"""

from __future__ import annotations

import numpy as np

from jumper.errors import JumperError
from jumper.model.kinematics import joint_and_com_positions, point_position, segment_angles
from jumper.model.names import ARM_SEGMENTS, JOINT_NAMES, LEG_SEGMENTS, N_SEGMENTS
from jumper.model.vocabulary import SIDES

BASE_POINTS: tuple[str, ...] = (
    "head_top", "neck", "thorax", "lumbar", "right_shoulder", "right_elbow", "right_hand", "left_shoulder",
    "left_elbow", "left_hand", "right_hip", "right_knee", "right_ankle", "right_ball", "left_hip", "left_knee",
    "left_ankle", "left_ball",
)
"""The 18 base points: 13 joints (both hips) and the tips T, hands and balls of the feet (the points P)."""

# segment -> (proximal base point(s), distal base point(s)); a tuple means the midpoint of the points
SEGMENT_POINTS: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...] = (
    (("head_top",), ("neck",)),
    (("neck",), ("thorax",)),
    (("thorax",), ("lumbar",)),
    (("lumbar",), ("right_hip", "left_hip")),
    (("right_shoulder",), ("right_elbow",)),
    (("right_elbow",), ("right_hand",)),
    (("left_shoulder",), ("left_elbow",)),
    (("left_elbow",), ("left_hand",)),
    (("right_hip",), ("right_knee",)),
    (("right_knee",), ("right_ankle",)),
    (("right_ankle",), ("right_ball",)),
    (("left_hip",), ("left_knee",)),
    (("left_knee",), ("left_ankle",)),
    (("left_ankle",), ("left_ball",)),
)


def distal_points(model) -> np.ndarray:
    """Location (14, 2) [m] of each segment's distal base point in its link frame."""
    out = np.zeros((N_SEGMENTS, 2))
    chain = {0: 1, 1: 2, 2: 3, 3: 8, 4: 5, 6: 7, 8: 9, 9: 10, 11: 12, 12: 13}
    for i, child in chain.items():
        out[i] = model.joint_xy[child]
    for side in SIDES:
        i = ARM_SEGMENTS[side][1]
        if not np.all(np.isfinite(model.hand_xy[side])):
            raise JumperError(f"{model.urdf_path}: no '{side}_hand_tip' link: cannot place the hand base point")
        out[i] = model.hand_xy[side]
    for side in SIDES:
        out[LEG_SEGMENTS[side][2]] = model.contact_xy[side]
    return out


def base_points_to_p(model, points: dict[str, np.ndarray], scale_com: bool = True,
                     first_frame: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Absolute coordinates p (N, 42) from base-point trajectories {name: (N, 2)} [m].

    Returns p and the measured/model length ratio (N, 14) of every segment. ``first_frame`` is the frame number
    of the first row, used in error messages (a window of a longer record).
    """
    missing = [n for n in BASE_POINTS if n not in points]
    if missing:
        raise JumperError(f"base points missing: {', '.join(missing)}")
    n = len(points["head_top"])
    distal = distal_points(model)
    model_len = np.linalg.norm(distal, axis=1)
    offset = np.arctan2(distal[:, 1], distal[:, 0])
    a = np.stack([_base_point(points, prox) for prox, _ in SEGMENT_POINTS], axis=1)  # (N, 14, 2)
    d = np.stack([_base_point(points, dist) for _, dist in SEGMENT_POINTS], axis=1) - a
    length = np.linalg.norm(d, axis=2)
    short = length < 1e-6
    if np.any(short):
        i = int(np.argmax(short.any(axis=0)))
        raise JumperError(f"frame {first_frame + int(np.argmax(short[:, i]))}: base points of segment "
                          f"{model.segment_names[i]} coincide")
    theta = np.unwrap(np.arctan2(d[:, :, 1], d[:, :, 0]) - offset, axis=0)
    ratio = length / model_len
    s = ratio if scale_com else np.ones((n, N_SEGMENTS))
    cx, cy = model.com_xy[:, 0] * s, model.com_xy[:, 1]
    c, sn = np.cos(theta), np.sin(theta)
    p = np.empty((n, 3 * N_SEGMENTS))
    p[:, 0::3] = a[:, :, 0] + c * cx - sn * cy
    p[:, 1::3] = a[:, :, 1] + sn * cx + c * cy
    p[:, 2::3] = theta
    return p, ratio


def _base_point(points: dict[str, np.ndarray], names: tuple[str, ...]) -> np.ndarray:
    """One base point (N, 2) [m], or the midpoint of several (the hips' for the lumbar segment's distal end)."""
    if len(names) == 1:
        return np.asarray(points[names[0]], float)
    return np.mean([np.asarray(points[k], float) for k in names], axis=0)


def p_to_base_points(model, q: np.ndarray) -> dict[str, np.ndarray]:
    """Base-point trajectories {name: (N, 2)} [m] of a configuration q (N, 16): the inverse of the above."""
    theta = segment_angles(model, q)
    O, _ = joint_and_com_positions(model, q[:, :2], theta)
    distal = distal_points(model)
    pts = {"head_top": O[:, 0]}
    for j, name in enumerate(JOINT_NAMES):  # hinge j is the proximal joint of segment j + 1
        pts[name] = O[:, j + 1]
    for side in SIDES:
        hand, foot = ARM_SEGMENTS[side][1], LEG_SEGMENTS[side][2]
        pts[f"{side}_hand"] = point_position(model, O, theta, hand, distal[hand])
        pts[f"{side}_ball"] = point_position(model, O, theta, foot, distal[foot])
        if np.all(np.isfinite(model.heel_xy[side])):
            pts[f"{side}_heel"] = point_position(model, O, theta, foot, model.heel_xy[side])
            pts[f"{side}_toe"] = point_position(model, O, theta, foot, model.toe_xy[side])
    return {k: pts[k] for k in list(BASE_POINTS) + [k for k in pts if k not in BASE_POINTS]}
