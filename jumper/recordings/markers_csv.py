"""Plain-CSV base-point trajectories: ``time, <point>_x, <point>_y, ...[, support]`` in metres and seconds.

A first line starting with ``#`` is a comment (the synthetic generator writes ``# SYNTHETIC ...`` there, and the
label travels into every result).
"""

from __future__ import annotations

import csv
from itertools import islice
from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.recordings.writers import write_rows


def write_markers_csv(path, t, points: dict, support=None, comment: str | None = None) -> Path:
    """Write base points {name: (N, 2)} [m] at times t (N,) [s], with an optional support column.

    Times with 6 decimals, coordinates with 7 (0.1 um), lines ended by LF.
    """
    path = Path(path)
    names = list(points)
    columns = [np.asarray(t, dtype=float)] + [np.asarray(points[n], dtype=float)[:, c] for n in names for c in (0, 1)]
    formats = ["%.6f"] + ["%.7f"] * (2 * len(names))
    if support is not None:
        columns.append(np.asarray(support, dtype=str))
        formats.append("%s")
    with path.open("w", newline="", encoding="utf-8") as fh:
        if comment:
            fh.write(f"# {comment}\n")
        header = ["time"] + [f"{n}_{c}" for n in names for c in ("x", "y")] + (["support"] if support is not None else [])
        fh.write(",".join(header) + "\n")
        write_rows(fh, columns, ",", formats)
    return path


def read_markers_csv(path) -> tuple[np.ndarray, dict, np.ndarray | None, str]:
    """Read a base-point CSV: (t (N,), points {name: (N, 2)}, support (N,) or None, comment).

    The file is read in blocks of lines: each block's field counts are checked, its support labels collected and
    its numbers parsed by numpy's C parser, so the whole text is never held (10^6 rows cost only their arrays).
    """
    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh:
            first = fh.readline()
            comment = first[1:].strip() if first.startswith("#") else ""
            header = next(csv.reader([fh.readline() if first.startswith("#") else first]), None) or [""]
            if header[0] != "time":
                raise JumperError(f"{path}: first column must be 'time', got {header[0]!r}")
            has_support = header[-1] == "support"
            coords = header[1:-1] if has_support else header[1:]
            if len(coords) % 2 or any(not (a.endswith("_x") and b.endswith("_y") and a[:-2] == b[:-2])
                                      for a, b in zip(coords[::2], coords[1::2], strict=True)):
                raise JumperError(f"{path}: columns must come in <point>_x, <point>_y pairs")
            n_numeric = len(header) - 1 if has_support else len(header)
            first_line = 3 if first.startswith("#") else 2
            blocks: list[np.ndarray] = []
            support: list[str] = []
            while block := list(islice(fh, BLOCK)):
                _check_block(path, block, first_line, len(header), n_numeric, blocks, support, has_support)
                first_line += len(block)
    except OSError as exc:
        raise JumperError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise JumperError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    if not blocks:
        raise JumperError(f"{path}: no data rows")
    arr = np.concatenate(blocks) if len(blocks) > 1 else blocks[0]
    del blocks
    t = arr[:, 0]
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise JumperError(f"{path}: time does not increase at row {k + 1}")
    points = {coords[2 * i][:-2]: arr[:, 1 + 2 * i : 3 + 2 * i] for i in range(len(coords) // 2)}
    return t, points, (np.array(support) if has_support else None), comment


BLOCK = 50_000
"""Lines parsed at once by :func:`read_markers_csv`."""


def _check_block(path, block, first_line, n_fields, n_numeric, blocks, support, has_support) -> None:
    """Parse one block of data lines into ``blocks`` (and labels into ``support``), naming the first bad line."""
    counts = [line.count(",") for line in block]
    if any(c != n_fields - 1 for c in counts):
        k = next(k for k, c in enumerate(counts) if c != n_fields - 1)
        raise JumperError(f"{path}: line {first_line + k} has {counts[k] + 1} fields, expected {n_fields}")
    try:  # numpy's C parser; the loop below only names a bad line
        blocks.append(np.loadtxt(block, delimiter=",", usecols=range(n_numeric), ndmin=2))
    except ValueError:
        for k, line in enumerate(block):
            row = line.rstrip("\n").split(",")
            try:
                [float(x) for x in row[:n_numeric]]
            except ValueError:
                raise JumperError(f"{path}: line {first_line + k}: not a number in {row!r}") from None
        raise
    if has_support:
        support.extend(line[line.rfind(",") + 1 :].strip() for line in block)
