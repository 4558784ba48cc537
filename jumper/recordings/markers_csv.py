"""Plain-CSV base-point trajectories: ``time, <point>_x, <point>_y, ...[, support]`` in metres and seconds.

A first line starting with ``#`` is a comment (the synthetic generator writes ``# SYNTHETIC ...`` there, and the
label travels into every result). Times must be finite and increasing and coordinates finite: a base-point file
has no gap filling, so a NaN is refused naming its line and column. Column names are unique, support labels one
of ``flight``, ``right``, ``left``, ``double`` as written (a blank or ``Right`` is refused naming its line), and
the points must span a person's size (:func:`jumper.recordings.marker_data.check_body_size`).
"""

from __future__ import annotations

import csv
import io
from itertools import islice, repeat
from operator import itemgetter
from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.model.vocabulary import SUPPORT_LABELS
from jumper.recordings.marker_data import MarkerData, check_body_size
from jumper.recordings.text import check_head, check_time, decode_error, unique_columns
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
        with path.open("rb") as raw, io.TextIOWrapper(raw, encoding="utf-8-sig") as fh:  # one open for both reads
            check_head(path, raw.read(4096), "marker file")
            raw.seek(0)
            first = fh.readline()
            comment = first[1:].strip() if first.startswith("#") else ""
            header = next(csv.reader([fh.readline() if first.startswith("#") else first]), None) or [""]
            if header[0] != "time":
                raise JumperError(f"{path}: first column must be 'time', got {header[0]!r}")
            has_support = header[-1] == "support"
            unique_columns(path, header, 2 if first.startswith("#") else 1)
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
    except UnicodeDecodeError:
        raise decode_error(path, "marker file") from None
    if not blocks:
        raise JumperError(f"{path}: no data rows")
    arr = np.concatenate(blocks) if len(blocks) > 1 else blocks[0]
    del blocks
    data_line = 3 if first.startswith("#") else 2
    t = arr[:, 0]
    check_time(path, t, data_line, "1 (time)")
    bad = ~np.isfinite(arr[:, 1:])
    if bad.any():
        row, col = np.unravel_index(int(np.argmax(bad)), bad.shape)
        raise JumperError(f"{path}: line {data_line + row}, column {col + 2} ({header[col + 1]}): "
                          f"{arr[row, col + 1]} (base points must be numbers: this file has no gap filling)")
    if len(t) < 2:
        raise JumperError(f"{path}: one frame (line {data_line}): a recording needs at least 2 (the default filter "
                          "more than 9)")
    if has_support and not set(support) <= set(SUPPORT_LABELS):
        k = next(k for k, label in enumerate(support) if label not in SUPPORT_LABELS)
        raise JumperError(f"{path}: line {data_line + k}, column {len(header)} (support): unknown support label "
                          f"{support[k]!r} (one of {', '.join(SUPPORT_LABELS)}, as written)")
    # the dtype numpy would infer (the longest label), given: inferring it costs ~0.1 us per row
    labels = np.array(support, dtype=f"<U{max(map(len, set(support)), default=1)}") if has_support else None
    points = {coords[2 * i][:-2]: arr[:, 1 + 2 * i : 3 + 2 * i] for i in range(len(coords) // 2)}
    return t, points, labels, comment


def read_base_points(path) -> MarkerData:
    """Read a base-point CSV as :class:`MarkerData`: ``points`` {name: (N, 2)} [m], ``support``, ``comment``."""
    path = Path(path)
    t, points, support, comment = read_markers_csv(path)
    check_body_size(str(path), points, t)
    rate = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else float("nan")
    notes = [f"{path.name}: {len(t)} frames at {rate:.6g} Hz, {len(points)} base points (sagittal, m)"]
    return MarkerData(path, t, {}, rate, notes, points=points, support=support, comment=comment)


BLOCK = 50_000
"""Lines parsed at once by :func:`read_markers_csv`."""


def _check_block(path, block, first_line, n_fields, n_numeric, blocks, support, has_support) -> None:
    """Parse one block of data lines into ``blocks`` (and labels into ``support``), naming the first bad line.

    With a support column each line is split at its last comma first (numbers, label). Field counts are checked per
    line only when the block could hold a bad one: numpy's parser, given no column selection, refuses a line whose
    count differs from the first line's, and the parsed block must be one row of ``n_numeric`` numbers per line (it
    skips blank lines); a line short of its label ends in a number, which is no label. Together these leave no line
    with another count, so a good block costs no loop per line.
    """
    numbers = block
    if has_support:
        parts = list(map(str.rpartition, block, repeat(",")))
        numbers = list(map(itemgetter(0), parts))
        labels = list(map(str.strip, map(itemgetter(2), parts)))
    try:  # numpy's C parser; the loop below only names a bad line
        arr = np.loadtxt(numbers, delimiter=",", ndmin=2)
    except ValueError:
        _check_counts(path, block, first_line, n_fields)
        for k, line in enumerate(block):
            row = line.rstrip("\n").split(",")
            try:
                [float(x) for x in row[:n_numeric]]
            except ValueError:
                raise JumperError(f"{path}: line {first_line + k}: not a number in {row!r}") from None
        raise
    if arr.shape != (len(block), n_numeric) or (has_support and not set(labels) <= set(SUPPORT_LABELS)):
        _check_counts(path, block, first_line, n_fields)
    blocks.append(arr)
    if has_support:
        support.extend(labels)


def _check_counts(path, block, first_line, n_fields) -> None:
    """Raise naming the first line of ``block`` whose field count is not ``n_fields``."""
    counts = list(map(str.count, block, repeat(",")))
    if counts.count(n_fields - 1) != len(counts):
        k = next(k for k, c in enumerate(counts) if c != n_fields - 1)
        raise JumperError(f"{path}: line {first_line + k} has {counts[k] + 1} fields, expected {n_fields}")
