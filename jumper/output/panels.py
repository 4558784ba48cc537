"""Figures of the paper's panels (Blajer 2013 Figs. 8-10), written to files.

The figure is built on :class:`matplotlib.figure.Figure` directly: no pyplot, no backend selection, so a call
leaves the caller's backend and pyplot's figure list as they were (``savefig`` renders with the Agg canvas).

One figure per layout is kept per thread and emptied for the next call (:func:`kept_figure`, also used by the group
figures): a new figure's axes and tick marks cost ~40 % of drawing the panels (0.18 -> 0.12 s CPU per figure), and
an emptied figure draws the same PNG, byte for byte, as a new one (tests/test_panels.py).
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SIDES, Status, Support
from jumper.output.conventions import leg_conventions
from jumper.output.envelope import envelope, runs
from jumper.recordings.writers import atomic_open

# label and sign per +Z hinge torque of the leg (hip extension = -tau_hip, knee extension = +tau_knee, ankle plantar
# flexion = -tau_ankle): the one table of jumper.output.conventions, shared with results.csv
ANATOMICAL = tuple((hinge.label, hinge.sign) for hinge in leg_conventions())

_SOLVED = np.array([int(s) for s in Status if s.solved])


def supporting_torques(sol) -> np.ndarray:
    """Supporting-leg hip, knee and ankle torques (N, 3) [N m] with anatomical signs (extension / plantar flexion > 0).

    Parameters
    ----------
    sol : Solution
        Needs ``n_frames``, ``support`` (N,) :class:`~jumper.model.vocabulary.Support` codes and ``joint_torques``
        (N, 13) [N m] of the +Z hinges in paper order.

    Returns
    -------
    ndarray, shape (N, 3)
        NaN in the frames with no single supporting leg (flight, double support).
    """
    out = np.full((sol.n_frames, 3), np.nan)
    for side in SIDES:
        rows = sol.support == Support.of_side(side)
        for k, j in enumerate(LEG_JOINTS[side]):
            out[rows, k] = ANATOMICAL[k][1] * sol.joint_torques[rows, j]
    return out


FLAG_HALF_WIDTH = 0.005
"""Half width [s] of the red band drawn about each flagged frame (so a single frame stays visible)."""
MARGINS = dict(left=0.06, right=0.99, bottom=0.07, top=0.92, wspace=0.16, hspace=0.08)
"""Fixed margins of the panels (figure fractions; ``tight_layout`` costs 0.06-0.11 s per figure)."""


def band_spans(t: np.ndarray, mask: np.ndarray, half_width: float = 0.0) -> np.ndarray:
    """Time spans (R, 2) [s] covering the frames of ``mask``: one per run of frames, overlapping ones merged.

    A run of frames k0..k1 covers [t_k0 - w, t_k1 + w] with w = ``half_width``; spans that then overlap or touch
    are merged, so a band is drawn once whatever the number of flagged frames.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time stamps [s], increasing.
    mask : ndarray, shape (N,)
        The frames to cover.
    half_width : float
        Margin w [s] added on both sides of each run.
    """
    r = runs(mask)
    if len(r) == 0:
        return np.zeros((0, 2))
    lo, hi = t[r[:, 0]] - half_width, t[r[:, 1]] + half_width
    reach = np.maximum.accumulate(hi)
    new = np.r_[True, lo[1:] > reach[:-1]]
    first, last = np.flatnonzero(new), np.r_[np.flatnonzero(new)[1:], len(lo)] - 1
    return np.stack((lo[first], reach[last]), axis=1)


def _shade(a, spans: np.ndarray, **style) -> None:
    """Shade ``spans`` (R, 2) [s] over the full height of axes ``a`` as one collection of rectangles."""
    if len(spans) == 0:
        return
    boxes = np.stack([np.stack((spans[:, i], np.full(len(spans), y)), axis=1)
                      for i, y in ((0, 0.0), (1, 0.0), (1, 1.0), (0, 1.0))], axis=1)
    a.add_collection(PolyCollection(list(boxes), transform=a.get_xaxis_transform(), **style), autolim=False)


_KEPT = threading.local()
"""This thread's kept figures: ``.figures`` maps a layout (size, rows, columns) to its (figure, axes)."""


def kept_figure(size: tuple[float, float], rows: int, columns: int) -> tuple[Figure, np.ndarray]:
    """Return this thread's figure of ``size`` [in] with ``rows`` x ``columns`` axes sharing x, emptied for drawing.

    Made at the first call for its layout, kept for the next ones. Emptied: every line, collection and legend
    removed, the data limits recomputed from nothing (``relim``), the view limits those of a new axes (0 to 1,
    autoscaled by what is drawn next) and the colour cycle restarted, so what is drawn next lays out, autoscales and
    colours as on a new figure; the titles emptied; the axes and their tick objects are kept (a new figure's axes and
    ticks cost ~40 % of drawing it). Axis labels and margins are the caller's to set on every call.

    Parameters
    ----------
    size : tuple of float
        (width, height) [in].
    rows, columns : int
        The grid of axes.

    Returns
    -------
    tuple
        The :class:`~matplotlib.figure.Figure` and its axes, an ndarray of shape (rows, columns).
    """
    figures = _KEPT.__dict__.setdefault("figures", {})
    key = (tuple(size), rows, columns)
    if key not in figures:
        fig = Figure(figsize=size)
        figures[key] = (fig, fig.subplots(rows, columns, sharex=True, squeeze=False))
    fig, axes = figures[key]
    for a in axes.ravel():
        for artist in [*a.lines, *a.collections]:
            artist.remove()
        if a.get_legend() is not None:
            a.get_legend().remove()
        a.set_title("")
        a.relim()
        a.set_ylim(0.0, 1.0, auto=None)  # a new axes' limits, kept by a panel left empty (a model without muscles)
        a.set_prop_cycle(None)
    axes[0, 0].set_xlim(0.0, 1.0, auto=None)  # and the shared time axis's, set once for every axes sharing it
    return fig, axes


SUBPHASE_COLOURS = {1: ("heel", "#f4d6a0"), 2: ("flat", "#cfe3c2"), 3: ("ball", "#c7d7ef")}
"""Shading of the contact sub-phases (:class:`jumper.synthesis.phases.Mode` codes 1-3): label and colour."""


def phase_panels(sol, path, title: str, truth=None, synthetic: bool = False, subphase=None) -> Path:
    """Write the ground reaction, supporting-leg torques, vastus/soleus/gluteus forces and joint reactions vs time.

    Parameters
    ----------
    sol : Solution
        Needs ``time`` (N,) [s], ``body_weight`` G [N], ``ground_reaction`` (N, 3) [N, N, N m], ``joint_torques``
        (N, 13) [N m], ``reserve_torques`` (N, 3) [N m] or None, ``muscle_forces`` (N, 9) [N],
        ``joint_reactions`` (N, 6) [N], ``support`` and ``status`` (N,) codes of
        :class:`~jumper.model.vocabulary.Support` and :class:`~jumper.model.vocabulary.Status`, and ``model``.
    path : str or pathlib.Path
        Image file; its suffix chooses the format (``.png``).
    title : str
        Figure title.
    truth : ndarray, shape (N, 3), optional
        True ground reaction [N] drawn dashed beside the computed one (synthetic motions).
    synthetic : bool
        Prefix the title with "SYNTHETIC motion".
    subphase : ndarray, shape (N,), optional
        Contact sub-phase codes (1 heel, 2 flat, 3 ball; 0 flight) shaded in their colours instead of the grey
        support band (the committed synthetic jump).

    Returns
    -------
    pathlib.Path
        The written file. Grey bands mark the frames in contact, red ones the frames not solved
        (status neither OK nor FLIGHT), each run of frames one band. Records longer than
        ``4 * envelope.BINS`` frames are drawn as their min/max envelope (:func:`jumper.output.envelope.envelope`):
        every sample's value stays inside the drawn lines' extent at its place on the time axis.
    """
    t = np.asarray(sol.time, dtype=float)
    G = sol.body_weight
    fig, ax = kept_figure((11, 7), 2, 2)

    def line(a, y, *style, **kw):
        td, yd = envelope(t, y)
        return a.plot(td, yd, *style, **kw)[0]

    line(ax[0, 0], sol.ground_reaction[:, 1] / G, label="R_y computed")
    line(ax[0, 0], sol.ground_reaction[:, 0] / G, label="R_x computed")
    if truth is not None:
        line(ax[0, 0], truth[:, 1] / G, "k--", lw=0.8, label="R_y true")
        line(ax[0, 0], truth[:, 0] / G, "k:", lw=0.8, label="R_x true")
    ax[0, 0].set_ylabel("R / G")
    tau = supporting_torques(sol)
    for k, (name, sign) in enumerate(ANATOMICAL):
        drawn = line(ax[0, 1], tau[:, k], label=name)
        if sol.reserve_torques is not None and np.abs(np.nan_to_num(sol.reserve_torques[:, k])).max() > 1.0:
            line(ax[0, 1], sign * sol.reserve_torques[:, k], ":", color=drawn.get_color(), label=f"{name} reserve")
    ax[0, 1].set_ylabel("torque [N m]")
    keys = sol.model.muscles.keys if sol.model.muscles is not None else ()
    for key, name in (("m2", "vastus"), ("m5", "soleus"), ("m9", "gluteus")):
        if key in keys:
            line(ax[1, 0], sol.muscle_forces[:, keys.index(key)] / G, label=f"{key} {name}")
    ax[1, 0].set_ylabel("F / G")
    for k, joint in enumerate(("hip", "knee", "ankle")):
        line(ax[1, 1], sol.joint_reactions[:, 2 * k] / G, label=f"{joint} x")
        line(ax[1, 1], sol.joint_reactions[:, 2 * k + 1] / G, "--", label=f"{joint} y")
    ax[1, 1].set_ylabel("joint reaction / G")
    unsolved = band_spans(t, ~np.isin(sol.status, _SOLVED), FLAG_HALF_WIDTH)
    cell = 0.5 * float(np.median(np.diff(t))) if len(t) > 1 else 0.0  # a frame stands for [t - h/2, t + h/2]
    bands: list[tuple[np.ndarray, str, str | None]] = [(band_spans(t, sol.support != Support.FLIGHT, cell), "0.9",
                                                        None)]
    if subphase is not None:  # neighbouring sub-phases meet: no blank strip of one frame between them
        bands = [(band_spans(t, np.asarray(subphase) == code, cell), colour, phase)
                 for code, (phase, colour) in SUBPHASE_COLOURS.items()]
    for a in ax.ravel():
        _shade(a, unsolved, color="red", alpha=0.15, lw=0)
        for spans, colour, phase_name in bands:
            _shade(a, spans, color=colour, zorder=0, lw=0, label=phase_name if a is ax[0, 0] else None)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="upper left")
    for a in ax[1]:
        a.set_xlabel("time [s]")
    label = "SYNTHETIC motion - " if synthetic else ""
    note = "grey: support" if subphase is None else "bands: heel / flat / ball contact"
    fig.suptitle(f"{label}{title} ({note}; red: frames flagged by the muscle optimization)")
    return save_figure(fig, path, dpi=90, margins=MARGINS)


def save_figure(fig: Figure, path, dpi: int, margins: dict | None = None) -> Path:
    """Lay out ``fig`` and write it as a PNG to ``path`` (zlib level 1), atomically; returns the path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (built without pyplot).
    path : path
        The PNG file.
    dpi : int
        Resolution [dots per inch].
    margins : dict, optional
        Fixed ``subplots_adjust`` margins; without them ``tight_layout`` lays the figure out.
    """
    if margins is None:
        fig.tight_layout()
    else:
        fig.subplots_adjust(**margins)
    path = Path(path)
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=dpi, pil_kwargs={"compress_level": 1})  # vs 6: -30 ms, +10 % bytes
    return path
