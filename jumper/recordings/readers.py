"""Readers for motion-capture files: OpenSim ``.trc`` (markers), ``.mot`` / ``.sto`` (tables), C3D (``ezc3d``).

All return SI units (metres, newtons) and say what they converted; malformed files raise
:class:`jumper.JumperError` naming the file and the line or field. The sagittal projection is explicit:
``axes=(forward, up)`` picks two of the lab axes (OpenSim files: X forward, Y up; the Dorn C3D: Y forward, Z up).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumper.errors import JumperError

_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
_AXES = {"X": 0, "Y": 1, "Z": 2}


@dataclass
class MarkerData:
    """Marker trajectories: times (N,) [s], {label: (N, 3)} [m], rate [Hz], and what the reader did."""

    path: Path
    time: np.ndarray
    markers: dict
    rate: float
    notes: list = field(default_factory=list)
    events: list = field(default_factory=list)

    def detect_axes(self) -> tuple[str, str]:
        """Guess the (forward, up) lab axes and report them in ``notes``.

        Up separates the highest and lowest markers most on average; forward is the remaining axis along which the
        markers travel (or spread) most.
        """
        xyz = np.stack([v for v in self.markers.values()], axis=1)  # (N, M, 3)
        mean = np.nanmean(xyz, axis=0)  # (M, 3)
        spread = np.nanmax(mean, axis=0) - np.nanmin(mean, axis=0)
        up = int(np.argmax(spread))
        travel = np.nanmean(np.abs(xyz[-1] - xyz[0]), axis=0) + 0.1 * spread
        travel[up] = -np.inf
        forward = int(np.argmax(travel))
        axes = ("XYZ"[forward], "XYZ"[up])
        self.notes.append(f"detected lab axes: forward {axes[0]}, up {axes[1]}")
        return axes

    def sagittal(self, axes=("X", "Y")) -> dict:
        """{label: (N, 2)} projected on (forward, up) lab axes, e.g. ("X", "Y") or ("Y", "Z")."""
        try:
            i, j = (_AXES[a.upper().lstrip("-")] for a in axes)
        except KeyError:
            raise JumperError(f"axes must name two of X, Y, Z (optionally with '-'), got {axes!r}") from None
        si, sj = (-1.0 if a.startswith("-") else 1.0 for a in axes)
        return {k: np.column_stack((si * v[:, i], sj * v[:, j])) for k, v in self.markers.items()}

    def lateral(self, axes=("X", "Y")) -> dict:
        """{label: (N, 2)} with the lab axis normal to the sagittal plane in column 0 (for telling feet apart)."""
        i, j = (_AXES[a.upper().lstrip("-")] for a in axes)
        k = 3 - i - j
        return {name: np.column_stack((v[:, k], np.zeros(len(v)))) for name, v in self.markers.items()}

    def keep(self, labels) -> None:
        """Keep only ``labels`` and cut leading / trailing frames where any of them is missing (noted)."""
        missing = [k for k in labels if k not in self.markers]
        if missing:
            raise JumperError(f"{self.path}: markers {', '.join(sorted(missing))} are not in the recording")
        self.markers = {k: self.markers[k] for k in labels}
        ok = np.all([np.isfinite(v).all(axis=1) for v in self.markers.values()], axis=0)
        if not ok.any():
            raise JumperError(f"{self.path}: no frame has all the mapped markers")
        first, last = int(np.argmax(ok)), len(ok) - int(np.argmax(ok[::-1]))
        if first > 0:
            self.notes.append(f"cut frames 0-{first - 1}: mapped markers missing there")
        if last < len(ok):
            self.notes.append(f"cut frames {last}-{len(ok) - 1}: mapped markers missing there")
        self.time = self.time[first:last]
        self.markers = {k: v[first:last] for k, v in self.markers.items()}

    def fill_gaps(self, max_gap: int = 10) -> dict:
        """Fill marker gaps of at most ``max_gap`` frames (cubic); returns {label: filled frame mask}.

        Longer gaps raise :class:`JumperError` naming the marker and frames. Markers that are missing in every
        frame are dropped (a mapping that needs them then says so).
        """
        from jumper.recordings.filtering import fill_gaps

        filled = {}
        for name in list(self.markers):
            x = self.markers[name]
            if np.isnan(x).all():
                del self.markers[name]
                continue
            self.markers[name], filled[name] = fill_gaps(x, max_gap, f"{self.path.name}: marker {name}")
        n = sum(int(f.any()) for f in filled.values())
        if n:
            self.notes.append(f"filled short gaps in {n} markers (flagged per frame)")
        return filled


def read_trc(path) -> MarkerData:
    """OpenSim/OrthoTrak ``.trc``: header lines 1-5, then Frame#, Time and X, Y, Z per marker."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise JumperError(f"{path}: cannot read ({exc.strerror})") from None
    if len(lines) < 6 or not lines[0].startswith("PathFileType"):
        raise JumperError(f"{path}: not a .trc file (no PathFileType header)")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    header = dict(zip(keys, values, strict=False))
    try:
        rate = float(header["DataRate"])
        n_markers = int(header["NumMarkers"])
        units = header["Units"].strip()
    except (KeyError, ValueError):
        raise JumperError(f"{path}: line 3 lacks DataRate / NumMarkers / Units") from None
    if units not in _UNITS:
        raise JumperError(f"{path}: unknown units {units!r} (expected one of {list(_UNITS)})")
    names = [n for n in lines[3].split("\t")[2:] if n.strip()]
    if len(names) != n_markers:
        raise JumperError(f"{path}: header says {n_markers} markers, line 4 names {len(names)}")
    rows = []
    for number, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        fields = line.split("\t")
        if len(fields) < 2 + 3 * n_markers:
            raise JumperError(f"{path}: line {number} has {len(fields)} fields, expected {2 + 3 * n_markers}"
                              " (truncated file?)")
        try:
            rows.append([float(x) if x.strip() else np.nan for x in fields[1 : 2 + 3 * n_markers]])
        except ValueError:
            raise JumperError(f"{path}: line {number}: not a number") from None
    data = np.array(rows)
    scale = _UNITS[units]
    markers = {name: data[:, 1 + 3 * k : 4 + 3 * k] * scale for k, name in enumerate(names)}
    notes = [f"{path.name}: {len(data)} frames at {rate:g} Hz, {n_markers} markers, units {units} -> m"]
    return MarkerData(path, data[:, 0], markers, rate, notes)


def read_mot(path) -> tuple[np.ndarray, dict]:
    """OpenSim ``.mot`` / ``.sto`` table: (time (N,), {column: (N,)}) as in the file (N, m, N m)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise JumperError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        end = next(k for k, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise JumperError(f"{path}: no 'endheader' line: not an OpenSim table") from None
    header = lines[end + 1].split()
    if not header or header[0].lower() != "time":
        raise JumperError(f"{path}: line {end + 2}: first column must be 'time'")
    rows = []
    for number, line in enumerate(lines[end + 2 :], start=end + 3):
        if not line.strip():
            continue
        fields = line.split()
        if len(fields) != len(header):
            raise JumperError(f"{path}: line {number} has {len(fields)} fields, expected {len(header)}")
        try:
            rows.append([float(x) for x in fields])
        except ValueError:
            raise JumperError(f"{path}: line {number}: not a number") from None
    data = np.array(rows)
    return data[:, 0], {name: data[:, k] for k, name in enumerate(header) if k > 0}


def read_c3d(path) -> MarkerData:
    """C3D markers through ``ezc3d`` (units from POINT:UNITS)."""
    import ezc3d

    path = Path(path)
    if not path.is_file():
        raise JumperError(f"{path}: file not found")
    try:
        c = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises bare RuntimeErrors
        raise JumperError(f"{path}: unreadable C3D ({exc})") from None
    units = c["parameters"]["POINT"]["UNITS"]["value"][0].strip()
    if units not in _UNITS:
        raise JumperError(f"{path}: unknown POINT:UNITS {units!r}")
    rate = float(c["header"]["points"]["frame_rate"])
    labels = c["parameters"]["POINT"]["LABELS"]["value"]
    pts = c["data"]["points"]  # (4, n_markers, N)
    first = c["header"]["points"]["first_frame"]
    n = pts.shape[2]
    markers = {lab: pts[:3, k, :].T * _UNITS[units] for k, lab in enumerate(labels)}
    time = (first + np.arange(n)) / rate
    notes = [f"{path.name}: {n} frames at {rate:g} Hz, {len(labels)} markers, units {units} -> m"]
    events = []
    ev = c["parameters"].get("EVENT", {})
    if "TIMES" in ev and "LABELS" in ev:
        times = np.asarray(ev["TIMES"]["value"], dtype=float)
        times = times[1] + 60.0 * times[0] if times.ndim == 2 else times  # C3D stores (minutes, seconds)
        contexts = ev.get("CONTEXTS", {}).get("value", [""] * len(times))
        events = [(str(ctx).strip(), str(lab).strip(), float(tm) - time[0])
                  for ctx, lab, tm in zip(contexts, ev["LABELS"]["value"], times, strict=False)]
        notes.append(f"{len(events)} events (times from the first frame)")
    return MarkerData(path, time, markers, rate, notes, events)


def read_c3d_plates(path, axes=("Y", "Z")) -> tuple[np.ndarray, list[dict]]:
    """Force plates of a C3D file through ``ezc3d`` (corners, origin and calibration applied by ezc3d).

    Returns the analog times (N,) [s] and per plate {"name", "force" (N, 2) [N], "cop" (N, 2) [m], "moment" (N,),
    "cop_lateral" (N,)} in the (forward, up) lab axes. The plates' free moment is about the vertical axis, so the
    sagittal moment at the centre of pressure is zero.
    """
    import ezc3d

    path = Path(path)
    if not path.is_file():
        raise JumperError(f"{path}: file not found")
    try:
        c = ezc3d.c3d(str(path), extract_forceplat_data=True)
    except Exception as exc:  # ezc3d raises bare RuntimeErrors
        raise JumperError(f"{path}: unreadable C3D ({exc})") from None
    platforms = c["data"].get("platform", [])
    if not platforms:
        raise JumperError(f"{path}: no force platform in the file")
    i, j = (_AXES[a] for a in axes)
    k = 3 - i - j
    rate = float(c["header"]["analogs"]["frame_rate"])
    first = c["header"]["points"]["first_frame"] / float(c["header"]["points"]["frame_rate"])
    plates = []
    for n, p in enumerate(platforms, start=1):
        scale = _UNITS.get(p["unit_position"].strip(), None)
        if scale is None:
            raise JumperError(f"{path}: plate {n}: unknown position unit {p['unit_position']!r}")
        F, cop = p["force"], np.nan_to_num(p["center_of_pressure"]) * scale
        plates.append({"name": str(n), "force": np.column_stack((F[i], F[j])), "cop": np.column_stack((cop[i], cop[j])),
                       "moment": np.zeros(F.shape[1]), "cop_lateral": cop[k]})
    time = first + np.arange(platforms[0]["force"].shape[1]) / rate
    return time, plates


def read_markers(path) -> MarkerData:
    """Dispatch on the suffix: .trc, .c3d."""
    suffix = Path(path).suffix.lower()
    if suffix == ".trc":
        return read_trc(path)
    if suffix == ".c3d":
        return read_c3d(path)
    raise JumperError(f"{path}: unknown marker file type {suffix!r} (expected .trc or .c3d)")
