"""Muscle paths of the supporting leg with wrapping on joint-centred circles (Blajer 2013, Sect. 2.3, Tables 2-3).

A path runs from the origin O to the insertion I, straight or tangent-arc-tangent around the circle of its
support (centre K at the joint, radius r, passed on the muscle's anatomical side). Two readings of the paper:

``wrapping="always"`` (default; docs/method.md)
    The paper's "a certain moment arm ... is reached irrespective of the relative configuration": the path always
    runs tangent-arc-tangent on its side, so the moment arm about K is r in every posture.
``wrapping="conditional"``
    The support acts only while the straight line O-I would pass closer than r to K on the muscle's side.

A frictionless support carried by a segment is equivalent to applying the tension at the tangent points along the
tangent lines. The path is therefore a chain of straight spans between points fixed in segments; each span pulls
its two end segments towards each other with the muscle force F. From these end forces follow

* ``B_sigma`` (N, 42, 9): generalized forces in p per unit stress sigma [N/Pa, N m/Pa] (Eq. 3), and
* ``moment_arms`` (N, 3, 9) [m]: hinge torques (+Z, parent on child) per newton of force at the hip, knee and
  ankle, so that tau'' = moment_arms @ F. They equal -d(length)/d(hinge angle) (tendon excursion).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from jumper.errors import JumperError
from jumper.model.kinematics import cross
from jumper.model.names import LEG_JOINTS, N_SEGMENTS, NP

WRAPPINGS = ("always", "conditional", "none")


@dataclass
class MuscleGeometry:
    """Muscle paths of one leg over N frames.

    Attributes
    ----------
    lengths : (N, 9) path lengths [m]
    moment_arms : (N, 3, 9) hip, knee, ankle moment arms [m] (+Z)
    ends : list of 9 lists of (segment, point (N, 2), unit (N, 2)): where each span end pulls, and which way
    wrapped : (N, 9) bool, whether the support is in contact
    """

    lengths: np.ndarray
    moment_arms: np.ndarray
    ends: list
    wrapped: np.ndarray

    @property
    def points(self) -> list:
        """The path polylines (for drawing): 9 arrays (N, k, 2), origin, tangent points, insertion [m].

        Built on demand from the span ends. In a frame where a wrapping muscle runs straight its tangent points
        stand at the insertion and the origin, so the polyline retraces the straight line (it draws the same).
        """
        return [np.stack([X for _, X, _ in ends], axis=1) for ends in self.ends]

    def B_sigma(self, model, C: np.ndarray, areas: np.ndarray) -> np.ndarray:
        """B_sigma'' (N, 42, 9): generalized force in p of each muscle per unit stress [N/Pa] (Eq. 3).

        ``C`` (N, 14, 2) are the centres of mass the attachments are referred to.
        """
        n = self.lengths.shape[0]
        B = np.zeros((n, NP, len(self.ends)))
        for m, ends in enumerate(self.ends):
            for seg, X, u in ends:
                B[:, 3 * seg, m] += u[:, 0] * areas[m]
                B[:, 3 * seg + 1, m] += u[:, 1] * areas[m]
                B[:, 3 * seg + 2, m] += cross(X - C[:, seg], u) * areas[m]
        return B

    def segment_forces(self, forces: np.ndarray) -> np.ndarray:
        """Net muscle force on every segment (N, 14, 2) [N] for muscle forces (N, 9) [N]."""
        out = np.zeros((forces.shape[0], N_SEGMENTS, 2))
        for m, ends in enumerate(self.ends):
            for seg, _, u in ends:
                out[:, seg] += forces[:, m, None] * u
        return out


def join_geometries(parts: list) -> MuscleGeometry:
    """Return the muscle geometry of consecutive blocks of frames as one (every array concatenated over frames)."""
    if len(parts) == 1:
        return parts[0]
    ends = [[(seg, np.concatenate([p.ends[m][e][1] for p in parts]), np.concatenate([p.ends[m][e][2] for p in parts]))
             for e, (seg, _, _) in enumerate(first)] for m, first in enumerate(parts[0].ends)]
    return MuscleGeometry(np.concatenate([p.lengths for p in parts]), np.concatenate([p.moment_arms for p in parts]),
                          ends, np.concatenate([p.wrapped for p in parts]))


def _tangent(K, r, A, s, arriving: bool):
    """Tangent point on the circle (K, r) from the external point A, for a path turning with sense s.

    ``arriving``: the path goes A -> T (then around); otherwise it leaves T -> A. Points are given and returned as
    pairs of x and y arrays of one shape (...) [m] (contiguous arrays, one value per frame and circle); ``r`` and
    ``s`` are scalars or arrays broadcasting to it. Returns (Tx, Ty, angle of T about K [rad]).

    With d = A - K at angle phi and cos(beta) = r / |d|, the two tangent points lie at angles phi +- beta about K,
    and cross(T - K, T - A) = r |d| sin(+-beta): the path arriving at T turns with sense s for phi + s beta, the
    one leaving T for phi - s beta. (A point on or inside the circle gives beta = 0: T at angle phi.)
    """
    (kx, ky), (ax, ay) = K, A
    dx, dy = ax - kx, ay - ky
    beta = np.arccos(np.minimum(np.maximum(r / np.sqrt(dx * dx + dy * dy), -1.0), 1.0))  # np.clip's value
    ang = np.arctan2(dy, dx) + (s if arriving else -s) * beta
    return kx + r * np.cos(ang), ky + r * np.sin(ang), ang


_TABLES: dict = {}
"""(id of a muscle set, side, wrapping) -> (weak reference to the set, its table): :func:`_muscle_table` is built once
per (immutable) muscle set, side and wrapping; entries whose set is gone are replaced, and dropped once there are 64."""


def _muscle_table(model, side: str, wrapping: str) -> dict:
    """Per-muscle indices and numbers of the ``side`` leg as arrays: attachments (9,), wrapping muscles (k,).

    Cached per muscle set (a frozen :class:`~jumper.model.muscle_set.MuscleSet`), side and wrapping; the arrays are
    read-only.
    """
    key = (id(model.muscles), side, wrapping)
    cached = _TABLES.get(key)
    if cached is not None and cached[0]() is model.muscles:
        return cached[1]
    table = _build_table(model, side, wrapping)
    for arr in table.values():
        arr.setflags(write=False)
    if len(_TABLES) >= 64:  # forget the tables of sets that are gone (many models in one process)
        for old, (ref, _) in list(_TABLES.items()):
            if ref() is None:
                _TABLES.pop(old, None)
    _TABLES[key] = (weakref.ref(model.muscles), table)
    return table


def _build_table(model, side: str, wrapping: str) -> dict:
    """Build the arrays of :func:`_muscle_table`, with ``used``: the segments carrying a point or a circle."""
    muscles = model.muscles.muscles
    hip, knee, ankle = LEG_JOINTS[side]
    joint_child = {"hip": hip + 1, "knee": knee + 1, "ankle": ankle + 1}
    wraps = [m for m, mus in enumerate(muscles) if mus.wrap is not None and wrapping != "none"]
    used = {mus.origin.segment(side) for mus in muscles} | {mus.insertion.segment(side) for mus in muscles}
    used |= {muscles[m].wrap.segment(side) for m in wraps}
    return {
        "used": np.array(sorted(used), dtype=int),
        "origin": np.array([mus.origin.segment(side) for mus in muscles]),
        "insertion": np.array([mus.insertion.segment(side) for mus in muscles]),
        "origin_xy": np.array([mus.origin.xy for mus in muscles], dtype=float),
        "insertion_xy": np.array([mus.insertion.xy for mus in muscles], dtype=float),
        "wraps": np.array(wraps, dtype=int),
        "carrier": np.array([muscles[m].wrap.segment(side) for m in wraps], dtype=int),
        "centre_joint": np.array([joint_child[muscles[m].wrap.joint] for m in wraps], dtype=int),
        "centre_xy": np.array([(muscles[m].wrap.center_xi, 0.0) for m in wraps], dtype=float).reshape(-1, 2),
        "radius": np.array([muscles[m].wrap.radius for m in wraps], dtype=float),
        "winding": np.array([muscles[m].wrap.winding for m in wraps], dtype=float),
    }


def _refuse_inside(muscles, table, inside_origin, inside_insertion, first_frame: int = 0) -> None:
    """Raise for the first muscle (origin before insertion) with a point inside a circle its segment does not carry.

    Frames are named from ``first_frame`` (the number of the arrays' first row).
    """
    hit = inside_origin.any(axis=0), inside_insertion.any(axis=0)  # per circle, in any frame
    for k, m in enumerate(table["wraps"]):
        for label, inside, seg, anywhere in (("origin", inside_origin, table["origin"][m], hit[0][k]),
                                             ("insertion", inside_insertion, table["insertion"][m], hit[1][k])):
            if anywhere and seg != table["carrier"][k]:
                mus = muscles[m]
                frame = first_frame + int(np.argmax(inside[:, k]))
                raise JumperError(f"frame {frame}: {mus.key} ({mus.name}) {label} lies inside its wrapping circle on a "
                                  "segment that does not carry the support")


def _norm(x, y):
    """|(x, y)| elementwise, as ``np.linalg.norm(..., axis=-1)`` computes it for pairs (sqrt(x x + y y))."""
    return np.sqrt(x * x + y * y)


def leg_muscle_geometry(model, O, theta, side: str, wrapping: str = "always", first_frame: int = 0) -> MuscleGeometry:
    """Paths, lengths, moment arms and span-end forces of the muscles of the ``side`` leg.

    All muscles at once, with x and y in separate (N, 9) arrays (origins A, insertions B) and the wrapping muscles'
    circles side by side (N, k), so that a call costs no loop over muscles and every operation runs on contiguous
    memory; the same formulas as one muscle at a time, equal to round-off.

    Parameters
    ----------
    model : JumperModel with ``muscles``
    O : (N, 14, 2) joint positions [m]; theta : (N, 14) segment angles [rad]
    side : "right" or "left"
    wrapping : "always" | "conditional" | "none" (straight lines, for comparison only)
    first_frame : int
        The number of the first row, named in errors (a block of a longer series).
    """
    if model.muscles is None:
        raise JumperError(f"{model.urdf_path}: no muscle file (<stem>_muscles.toml); muscle analysis unavailable")
    if wrapping not in WRAPPINGS:
        raise JumperError(f"wrapping must be one of {WRAPPINGS}, got {wrapping!r}")
    n = O.shape[0]
    muscles = model.muscles.muscles
    tab = _muscle_table(model, side, wrapping)
    so, si = tab["origin"], tab["insertion"]
    Ox, Oy = np.ascontiguousarray(O[..., 0]), np.ascontiguousarray(O[..., 1])
    used = tab["used"]  # cos, sin of the segments that carry points only
    cos, sin = np.zeros(theta.shape), np.zeros(theta.shape)
    cos[:, used], sin[:, used] = np.cos(theta[:, used]), np.sin(theta[:, used])

    def fixed(seg, xy, base=None):
        """World x, y (N, len(seg)) of points xy (len(seg), 2) fixed in segments ``seg`` (at ``base``'s joints)."""
        c, s_ = cos[:, seg], sin[:, seg]
        b = seg if base is None else base
        return Ox[:, b] + (c * xy[:, 0] - s_ * xy[:, 1]), Oy[:, b] + (s_ * xy[:, 0] + c * xy[:, 1])

    ax, ay = fixed(so, tab["origin_xy"])
    bx, by = fixed(si, tab["insertion_xy"])
    dx, dy = bx - ax, by - ay
    L_straight = _norm(dx, dy)
    ux, uy = dx / L_straight, dy / L_straight
    lengths = L_straight.copy()
    wrapped = np.zeros((n, len(muscles)), dtype=bool)
    # direction of the origin's and the insertion's span end (straight: u and -u; wrapping: u1 and -u2 below)
    uox, uoy, uix, uiy = ux.copy(), uy.copy(), -ux, -uy
    w, sw, r, s = tab["wraps"], tab["carrier"], tab["radius"], tab["winding"]
    supports = []
    if w.size:
        awx, awy, bwx, bwy = ax[:, w], ay[:, w], bx[:, w], by[:, w]
        kx, ky = fixed(sw, tab["centre_xy"], base=tab["centre_joint"])
        # a point inside the circle is possible only on the segment carrying the support (gluteus: its insertion
        # lies 36 mm from the hip centre, inside the 60 mm circle); the path then leaves the circle at the radial
        # projection of that point, and the tension acts at the tangent point
        in1 = _norm(awx - kx, awy - ky) <= r
        in2 = _norm(bwx - kx, bwy - ky) <= r
        _refuse_inside(muscles, tab, in1, in2, first_frame)
        tangents = []
        for px, py, inside, arriving in ((awx, awy, in1, True), (bwx, bwy, in2, False)):
            tx, ty, ang = _tangent((kx, ky), r, (px, py), s, arriving=arriving)
            if inside.any():
                d = _norm(px - kx, py - ky)
                rx, ry = (px - kx) / d, (py - ky) / d
                tx, ty = np.where(inside, kx + r * rx, tx), np.where(inside, ky + r * ry, ty)
                ang = np.where(inside, np.arctan2(ry, rx), ang)
            tangents.append((tx, ty, ang))
        (t1x, t1y, a1), (t2x, t2y, a2) = tangents
        arc = np.mod(s * (a2 - a1), 2 * np.pi)
        L_wrap = _norm(t1x - awx, t1y - awy) + r * arc + _norm(bwx - t2x, bwy - t2y)
        if wrapping == "always":
            use = np.ones((n, w.size), dtype=bool)
        else:
            # signed distance of the straight line, + = counter-clockwise
            h = ((awx - kx) * (bwy - awy) - (awy - ky) * (bwx - awx)) / L_straight[:, w]
            use = (s * h < r) | in1 | in2
        wrapped[:, w] = use
        lengths[:, w] = np.where(use, L_wrap, L_straight[:, w])
        # spans O -> T1 and T2 -> I; tangent points belong to the support's segment. Straight frames: the same
        # formulas with T1 = I and T2 = O, and the support's ends weighted out (u1 = u2 = u there)
        p1x, p1y = np.where(use, t1x, bwx), np.where(use, t1y, bwy)
        p2x, p2y = np.where(use, t2x, awx), np.where(use, t2y, awy)
        d1, d2 = _norm(p1x - awx, p1y - awy), _norm(bwx - p2x, bwy - p2y)
        u1x, u1y, u2x, u2y = (p1x - awx) / d1, (p1y - awy) / d1, (bwx - p2x) / d2, (bwy - p2y) / d2
        wgt = use.astype(float)
        uox[:, w], uoy[:, w], uix[:, w], uiy[:, w] = u1x, u1y, -u2x, -u2y
        supports = [(p1x, p1y, -u1x * wgt, -u1y * wgt), (p2x, p2y, u2x * wgt, u2y * wgt)]
    arms = _moment_arms(model, side, Ox, Oy, tab, (ax, ay, uox, uoy), supports, (bx, by, uix, uiy))
    pair = lambda x, y: np.stack((x, y), axis=-1)  # noqa: E731  (N, k) x and y -> (N, k, 2)
    origin, origin_u, insertion, insertion_u = pair(ax, ay), pair(uox, uoy), pair(bx, by), pair(uix, uiy)
    ends_of_supports = [(pair(x, y), pair(vx, vy)) for x, y, vx, vy in supports]
    column = {int(m): k for k, m in enumerate(w)}
    all_ends: list = []
    for m in range(len(muscles)):
        first, last = (int(so[m]), origin[:, m], origin_u[:, m]), (int(si[m]), insertion[:, m], insertion_u[:, m])
        if m in column:
            k = column[m]
            middle = [(int(sw[k]), X[:, k], U[:, k]) for X, U in ends_of_supports]
            all_ends.append([first, *middle, last])
        else:
            all_ends.append([first, last])
    return MuscleGeometry(lengths, arms, all_ends, wrapped)


def _moment_arms(model, side: str, Ox, Oy, tab: dict, origin: tuple, supports: list, insertion: tuple) -> np.ndarray:
    """Hip, knee, ankle moment arms (N, 3, 9) [m]: per joint, the moments about it of the span ends beyond it.

    Each end (x, y, ux, uy) as (N, 9) arrays (origins, insertions) or (N, k) (the wrapping muscles' two support
    ends); a muscle's arm is the sum of its ends' moments in path order (origin, supports, insertion), the ends on
    the near side of the joint left out. The three joints side by side: (N, 3, k) per kind of end.
    """
    w = tab["wraps"]
    children = [j + 1 for j in LEG_JOINTS[side]]
    cx, cy, beyond = Ox[:, children, None], Oy[:, children, None], model.subtree[children] != 0  # (N, 3, 1), (3, 14)
    arms = _end_moment(origin, cx, cy, beyond[:, tab["origin"]])
    for end in supports:
        arms[:, :, w] += _end_moment(end, cx, cy, beyond[:, tab["carrier"]])
    arms += _end_moment(insertion, cx, cy, beyond[:, tab["insertion"]])
    return arms


def _end_moment(end: tuple, cx, cy, counted) -> np.ndarray:
    """Moments (N, 3, k) about joints (cx, cy) (N, 3, 1) of unit pulls at points, 0 where not ``counted`` (3, k).

    ``end = (x, y, ux, uy)``, each (N, k): the points [m] and the unit directions of the pulls.
    """
    x, y, vx, vy = (v[:, None, :] for v in end)
    return np.where(counted, (x - cx) * vy - (y - cy) * vx, 0.0)
