"""Files of the group curves: contacts per trial, the batch's table and one figure per subject.

Each trial's normalised contacts go to ``contacts.csv``, the batch's statistics to ``group_curves.csv``, and each
subject's mean +- SD across contacts over 0-100 % of stance to a figure.

The numbers are :mod:`jumper.analysis.group_curves`; figures are :class:`matplotlib.figure.Figure` objects (no
pyplot, no backend change), kept per thread and layout for the next figure (:func:`jumper.output.panels.kept_figure`)
and saved atomically, like :mod:`jumper.output.panels`.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from jumper.analysis.group_curves import NAMES, PERCENT, VARIABLES, Contact, GroupCurves
from jumper.errors import JumperError
from jumper.model.vocabulary import Support
from jumper.output.panels import ANATOMICAL, kept_figure, save_figure
from jumper.recordings.writers import atomic_open, write_rows

CONTACT_COLUMNS = ("contact", "support", "first_frame", "last_frame", "start_time", "end_time", "percent", *NAMES)
"""Columns of ``contacts.csv``: one row per contact and stance point, SI units (:data:`VARIABLES`)."""
GROUP_COLUMNS = ("subject", "support", "variable", "unit", "percent", "mean_contacts", "sd_contacts", "n_contacts",
                 "mean_trials", "sd_trials", "n_trials", "contacts", "trials")
"""Columns of ``group_curves.csv``: one row per subject, support, variable and stance point."""
MUSCLES = (("m2", "vastus"), ("m5", "soleus"), ("m9", "gluteus"))
"""The muscles drawn (those of the time panels)."""
WIDTH, HEIGHT = 4.6, 10.0
"""Size [in] of one column of the group figure (one support) and of the figure."""
EDGES = dict(left=1.05, right=0.15, bottom=0.6, top=0.72, column_gap=1.05, row_gap=0.12)
"""Fixed margins [in] of the group figure: room for the tick labels and axis labels (left, and between columns),
the x label (bottom), the column titles and the figure title (top). ``tight_layout`` found 0.93-1.02 / 0.15 /
0.59 / 0.68 in on the shared trials, but laid each figure out by drawing it once more (40 % of its time)."""


def margins(columns: int) -> dict:
    """Return the ``subplots_adjust`` fractions of :data:`EDGES` for a group figure of ``columns`` columns.

    With figure width W = 4.6 C [in], axes width w = (W - left - right - (C - 1) gap) / C and axes height
    h = (H - bottom - top - 3 row_gap) / 4: ``wspace`` = gap / w and ``hspace`` = row_gap / h (matplotlib's spaces
    are fractions of the mean axes width and height).

    Parameters
    ----------
    columns : int
        Supports drawn (>= 1).
    """
    e, width = EDGES, WIDTH * columns
    axes_w = (width - e["left"] - e["right"] - (columns - 1) * e["column_gap"]) / columns
    axes_h = (HEIGHT - e["bottom"] - e["top"] - 3 * e["row_gap"]) / 4
    return dict(left=e["left"] / width, right=1 - e["right"] / width, bottom=e["bottom"] / HEIGHT,
                top=1 - e["top"] / HEIGHT, wspace=e["column_gap"] / axes_w, hspace=e["row_gap"] / axes_h)


def write_contacts(path, time, contacts: list[Contact], curves: np.ndarray) -> Path:
    """Write one trial's normalised contacts (:data:`CONTACT_COLUMNS`) atomically; returns the path.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file.
    time : (N,) [s]
        The record's times (for the start and end of each contact).
    contacts : list of Contact
    curves : (K, 101, V)
        :func:`jumper.analysis.group_curves.contact_curves`.
    """
    path, p = Path(path), len(PERCENT)
    columns = [np.repeat(np.arange(1, len(contacts) + 1), p).astype(float),
               np.repeat(np.array([c.support.label for c in contacts], dtype=object), p),
               *(np.repeat(np.array(v, dtype=float), p) for v in
                 ([c.start for c in contacts], [c.stop - 1 for c in contacts],
                  [time[c.start] for c in contacts], [time[c.stop - 1] for c in contacts])),
               np.tile(PERCENT, len(contacts)), *curves.reshape(-1, len(NAMES)).T]
    with atomic_open(path) as fh:
        fh.write(",".join(CONTACT_COLUMNS) + "\n")
        write_rows(fh, columns, ",", "%.9g")
    return path


def read_contacts(path) -> tuple[list[Contact], np.ndarray]:
    """Read ``contacts.csv`` back: the contacts and their curves (K, 101, V).

    Parameters
    ----------
    path : str or pathlib.Path
        Written by :func:`write_contacts`.
    """
    path = Path(path)
    with path.open(encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows or tuple(rows[0]) != CONTACT_COLUMNS or (len(rows) - 1) % len(PERCENT):
        raise JumperError(f"{path}: not a contacts table of this jumper (columns {', '.join(CONTACT_COLUMNS)}, "
                          f"{len(PERCENT)} rows per contact)")
    body = rows[1:]
    labels = {s.label: s for s in Support}
    contacts = [Contact(int(float(r[2])), int(float(r[3])) + 1, labels[r[1]]) for r in body[:: len(PERCENT)]]
    values = np.array([[float(x) for x in r[7:]] for r in body], dtype=float).reshape(len(contacts), len(PERCENT), -1)
    return contacts, values


def write_group_curves(path, groups: list[GroupCurves]) -> Path:
    """Write ``group_curves.csv`` (:data:`GROUP_COLUMNS`) atomically; returns the path.

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file.
    groups : list of GroupCurves
        :func:`jumper.analysis.group_curves.group_curves`.
    """
    path, p = Path(path), len(PERCENT)
    text: list[list] = [[], [], [], []]
    numbers: list[list] = [[], [], [], [], [], [], [], [], []]
    for g in groups:
        for k, (name, unit) in enumerate(VARIABLES):
            for column, value in zip(text, (g.subject, g.support.label, name, unit), strict=True):
                column.append(np.full(p, value, dtype=object))
            for column, row in zip(numbers, (PERCENT, g.mean_contacts[:, k], g.sd_contacts[:, k],
                                               g.n_contacts[:, k], g.mean_trials[:, k], g.sd_trials[:, k],
                                               g.n_trials[:, k], np.full(p, g.contacts), np.full(p, g.trials)),
                                     strict=True):
                column.append(np.asarray(row, dtype=float))
    columns = [np.concatenate(c) if c else np.zeros(0, dtype=object) for c in text] + \
        [np.concatenate(c) if c else np.zeros(0) for c in numbers]
    with atomic_open(path) as fh:
        fh.write(",".join(GROUP_COLUMNS) + "\n")
        write_rows(fh, columns, ",", ["%s"] * 4 + ["%.9g"] * 9)
    return path


def group_panels(groups: list[GroupCurves], path, title: str, synthetic: bool = False) -> Path:
    """Draw one subject's group curves: mean (line) +- SD across contacts (band) over stance.

    One column per support; rows of ground reaction, supporting-leg torques, vastus/soleus/gluteus forces and joint
    reactions, each row's legend in its first column (the columns draw the same lines in the same colours).

    Parameters
    ----------
    groups : list of GroupCurves
        One subject's (one per support).
    path : str or pathlib.Path
        The PNG file, written atomically.
    title : str
        Figure title.
    synthetic : bool
        Prefix the title with "SYNTHETIC motion".

    Returns
    -------
    pathlib.Path
        The written file. Torques are drawn with anatomical signs (extension, plantar flexion > 0).
    """
    index = {name: k for k, name in enumerate(NAMES)}
    columns = max(len(groups), 1)
    fig, ax = kept_figure((WIDTH * columns, HEIGHT), 4, columns)
    rows = [([("ground_reaction_y", "R_y", 1.0), ("ground_reaction_x", "R_x", 1.0)], "ground reaction [N]"),
            ([(f"{j}_torque", name, sign) for j, (name, sign) in zip(("hip", "knee", "ankle"), ANATOMICAL,
                                                                      strict=True)], "torque [N m]"),
            ([(f"{key}_force", f"{key} {name}", 1.0) for key, name in MUSCLES], "muscle force [N]"),
            ([(f"{j}_{a}_reaction", f"{j} {a}", 1.0) for j in ("hip", "knee", "ankle") for a in "xy"],
             "joint reaction [N]")]
    for column, g in enumerate(groups):
        for row, (lines, unit) in enumerate(rows):
            a = ax[row, column]
            for name, label, sign in lines:
                k = index[name]
                mean, sd = sign * g.mean_contacts[:, k], g.sd_contacts[:, k]
                line = a.plot(PERCENT, mean, label=label)[0]
                a.fill_between(PERCENT, mean - sd, mean + sd, color=line.get_color(), alpha=0.2, lw=0)
            a.set_ylabel(unit)
            if column == 0:  # every column draws the row's lines in the same order and colours: one legend
                a.legend(fontsize=7)
        ax[0, column].set_title(f"{g.support.label} support: {g.contacts} contacts, {g.trials} trial(s)")
        ax[-1, column].set_xlabel("stance [%]")
    label = "SYNTHETIC motion - " if synthetic else ""
    fig.suptitle(f"{label}{title} (mean +- SD across contacts)")
    return save_figure(fig, path, dpi=80, margins=margins(columns))
