"""Plain-CSV base-point trajectories: ``time, <point>_x, <point>_y, ...[, support]`` in metres and seconds.

A first line starting with ``#`` is a comment (the synthetic generator writes ``# SYNTHETIC ...`` there, and the
label travels into every result).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from jumper.errors import JumperError


def write_markers_csv(path, t, points: dict, support=None, comment: str | None = None) -> Path:
    """Write base points {name: (N, 2)} [m] at times t (N,) [s], with an optional support column."""
    path = Path(path)
    names = list(points)
    with path.open("w", newline="", encoding="utf-8") as fh:
        if comment:
            fh.write(f"# {comment}\n")
        w = csv.writer(fh)
        header = ["time"] + [f"{n}_{c}" for n in names for c in ("x", "y")] + (["support"] if support is not None else [])
        w.writerow(header)
        for k in range(len(t)):
            row = [f"{t[k]:.6f}"] + [f"{points[n][k, c]:.7f}" for n in names for c in (0, 1)]
            if support is not None:
                row.append(support[k])
            w.writerow(row)
    return path


def read_markers_csv(path) -> tuple[np.ndarray, dict, np.ndarray | None, str]:
    """Read a base-point CSV: (t (N,), points {name: (N, 2)}, support (N,) or None, comment)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise JumperError(f"{path}: cannot read ({exc.strerror})") from None
    comment = ""
    if lines and lines[0].startswith("#"):
        comment = lines.pop(0)[1:].strip()
    if len(lines) < 2:
        raise JumperError(f"{path}: no data rows")
    header = next(csv.reader(lines[:1]))
    if header[0] != "time":
        raise JumperError(f"{path}: first column must be 'time', got {header[0]!r}")
    has_support = header[-1] == "support"
    coords = header[1:-1] if has_support else header[1:]
    if len(coords) % 2 or any(not (a.endswith("_x") and b.endswith("_y") and a[:-2] == b[:-2])
                              for a, b in zip(coords[::2], coords[1::2], strict=True)):
        raise JumperError(f"{path}: columns must come in <point>_x, <point>_y pairs")
    data = lines[1:]  # the text lines themselves: no per-field Python objects (10^6 rows stay cheap)
    bad = next((k for k, line in enumerate(data, start=2) if line.count(",") != len(header) - 1), None)
    if bad is not None:
        raise JumperError(f"{path}: line {bad} has {data[bad - 2].count(',') + 1} fields, expected {len(header)}")
    n_numeric = len(header) - 1 if has_support else len(header)
    try:  # numpy's C parser; the loop below only names a bad line
        arr = np.loadtxt(data, delimiter=",", usecols=range(n_numeric), ndmin=2)
    except ValueError:
        for line_no, line in enumerate(data, start=2):
            row = line.split(",")
            try:
                [float(x) for x in row[:n_numeric]]
            except ValueError:
                raise JumperError(f"{path}: line {line_no}: not a number in {row!r}") from None
        raise
    support = [line.rsplit(",", 1)[1].strip() for line in data] if has_support else []
    t = arr[:, 0]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise JumperError(f"{path}: time does not increase at row {k + 1}")
    points = {coords[2 * i][:-2]: arr[:, 1 + 2 * i : 3 + 2 * i] for i in range(len(coords) // 2)}
    return t, points, (np.array(support) if has_support else None), comment
