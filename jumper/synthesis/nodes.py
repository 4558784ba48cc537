"""A predictive simulation's nodes read from its JSON, and the sampled form of the motion committed from them.

The JSON is :func:`jumper.synthesis.ocp.to_json`'s; :mod:`jumper.synthesis.committed` builds the motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from jumper.errors import JumperError
from jumper.model.vocabulary import CODE_DTYPE, Support
from jumper.synthesis.phases import Mode

REQUIRED = ("t", "q", "v", "a", "reaction", "forces", "support", "mode", "durations", "stats")
"""Keys of an OCP solution JSON (:func:`jumper.synthesis.ocp.to_json`) this module reads."""
@dataclass
class Nodes:
    """An OCP solution's nodes: times, states, codes, the reaction at P, sub-phases and solver statistics.

    t (N,) [s]; q, v, a (N, 16); support and mode codes (N,); reaction (N, 3) R_x, R_y [N], M_P [N m].

    ``subphases`` lists (name, mode, side or None, first node, last node); neighbours share their switch node.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    support: np.ndarray
    mode: np.ndarray
    reaction: np.ndarray
    forces: np.ndarray
    subphases: list
    durations: dict
    stats: dict


def nodes_from_json(doc: dict, where: str = "solution") -> Nodes:
    """Read the nodes of an OCP solution (:func:`jumper.synthesis.ocp.to_json`'s dict).

    Parameters
    ----------
    doc : dict
        The parsed JSON.
    where : str
        The file's name, for error messages.
    """
    missing = [k for k in REQUIRED if k not in doc]
    if missing:
        raise JumperError(f"{where}: missing key(s) {', '.join(missing)} (an OCP solution from ocp.to_json)")
    t = np.asarray(doc["t"], dtype=float)
    q, v, a, reaction, forces = (np.asarray(doc[k], dtype=float) for k in ("q", "v", "a", "reaction", "forces"))
    n = len(t)
    for key, x, width in (("q", q, 16), ("v", v, 16), ("a", a, 16), ("reaction", reaction, 3),
                             ("forces", forces, 3)):
        if x.shape != (n, width) or not np.isfinite(x).all():
            raise JumperError(f"{where}: key {key!r} must be {n} finite rows of {width}, got shape {x.shape}")
    if n < 2 or np.any(np.diff(t) <= 0):
        raise JumperError(f"{where}: key 't' must increase (node {int(np.argmin(np.diff(t))) + 1})")
    support = np.asarray(doc["support"], dtype=CODE_DTYPE)
    mode = np.asarray(doc["mode"], dtype=np.int8)
    if support.shape != (n,) or mode.shape != (n,):
        raise JumperError(f"{where}: keys 'support' and 'mode' need {n} entries")
    names = list(doc["durations"])
    runs = [0] + [k for k in range(1, n) if mode[k] != mode[k - 1]]
    if len(runs) != len(names):
        raise JumperError(f"{where}: {len(runs)} runs of key 'mode' but {len(names)} sub-phases in 'durations'")
    ends = runs[1:] + [n - 1]
    subphases = []
    for name, first, last in zip(names, runs, ends, strict=True):
        m = Mode(int(mode[first]))
        side = None if m == Mode.FLIGHT else Support(int(support[min(first + 1, last)])).sides[0]
        subphases.append((name, m, side, first, last))
    return Nodes(t, q, v, a, support, mode, reaction, forces, subphases, dict(doc["durations"]), dict(doc["stats"]))


@dataclass
class CommittedMotion:
    """The exact motion sampled at ``rate``: t (N,) [s], q, v, a (N, 16), support and sub-phase (Mode) codes (N,).

    ``events``: times [s] of START, TDn (heel strike), FLATn (toe down), BALLn (heel off), TOn and END;
    ``corrections``: what the construction changed at the nodes (module docstring).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    support: np.ndarray
    subphase: np.ndarray
    events: dict
    rate: float
    corrections: dict = field(default_factory=dict)


def sample_pieces(b, t):
    """q, v, a (N, 16), support and sub-phase codes (N,) at increasing times t (N,) [s] of built pieces.

    ``b.pieces`` lists (t0, t1, evaluate, mode, side) in time order (:func:`jumper.synthesis.committed.build_pieces`).
    """
    q, v, a = (np.empty((len(t), 16)) for _ in range(3))
    support = np.full(len(t), Support.FLIGHT, dtype=CODE_DTYPE)
    subphase = np.zeros(len(t), dtype=np.int8)
    for n, (t0, t1, evaluate, mode, side) in enumerate(b.pieces):
        lo = -np.inf if n == 0 else t0
        rows = (t >= lo) & ((t <= t1 + 1e-12) if n == len(b.pieces) - 1 else (t < t1))
        if not rows.any():
            continue
        q[rows], v[rows], a[rows] = evaluate(t[rows])
        subphase[rows] = int(mode)
        if side is not None:
            support[rows] = Support.of_side(side)
    return q, v, a, support, subphase
