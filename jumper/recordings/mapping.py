"""Marker mappings (TOML): which marker, midpoint of markers, or documented estimate gives each base point.

Format (see ``models/mappings/*.toml``)::

    [axes]                 # the sagittal projection: lab axes pointing forward and up
    forward = "X"
    up = "Y"
    [points]
    neck = { marker = "C7" }
    right_elbow = { midpoint = ["R_elbow_lat", "R_elbow_med"] }
    right_hand = { estimate = "extend", from = "right_elbow", through = ["R_wrist_radius", "R_wrist_ulna"] }
    thorax = { estimate = "trunk" }
    head_top = { estimate = "head_top" }

Estimates (always flagged in the output):

* ``extend``: from a base point through the midpoint of markers, out to the model's distance of that segment's
  distal point (a hand tip from the elbow through the wrist);
* ``trunk``: the thorax and lumbar joints on the line from the neck to the hip midpoint, at the model's fractions
  of that distance;
* ``head_top``: the neck plus the model's head length along the hip-midpoint-to-neck direction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.recordings.base_points import BASE_POINTS, distal_points
from jumper.toml_io import read_toml

MAPPINGS_DIR = Path(__file__).resolve().parents[2] / "models" / "mappings"


def read_mapping(path) -> dict:
    """Read and check a mapping file; returns {"axes": (forward, up), "points": {base point: spec}}."""
    path = Path(path)
    raw = read_toml(path, "mapping")
    axes = raw.get("axes", {})
    points = raw.get("points", {})
    missing = [b for b in BASE_POINTS if b not in points]
    if missing:
        raise JumperError(f"{path}: no rule for base points {', '.join(missing)}")
    for name, spec in points.items():
        if name not in BASE_POINTS:
            raise JumperError(f"{path}: unknown base point {name!r}")
        if not isinstance(spec, dict) or not ({"marker", "midpoint", "estimate"} & set(spec)):
            raise JumperError(f"{path}: point {name!r} needs marker, midpoint or estimate")
        if spec.get("estimate") not in (None, "extend", "trunk", "head_top"):
            raise JumperError(f"{path}: point {name!r}: unknown estimate {spec['estimate']!r}")
    return {"path": path, "axes": (axes.get("forward", "X"), axes.get("up", "Y")), "points": points}


def _marker(markers, label, where):
    if label not in markers:
        raise JumperError(f"{where}: marker {label!r} is not in the recording")
    return markers[label]


def apply_mapping(model, mapping: dict, markers2d: dict) -> tuple[dict, list[str]]:
    """Return base points {name: (N, 2)} from sagittal markers and the list of estimated ones (flagged)."""
    where = str(mapping["path"])
    out: dict[str, np.ndarray] = {}
    estimated = []
    specs = mapping["points"]
    for name, spec in specs.items():
        if "marker" in spec:
            out[name] = _marker(markers2d, spec["marker"], where)
        elif "midpoint" in spec:
            out[name] = np.mean([_marker(markers2d, m, where) for m in spec["midpoint"]], axis=0)
    distal = np.linalg.norm(distal_points(model), axis=1)
    hips = 0.5 * (out.get("right_hip", np.nan) + out.get("left_hip", np.nan))
    for name, spec in specs.items():
        kind = spec.get("estimate")
        if kind is None:
            continue
        estimated.append(name)
        if kind == "extend":
            start = out[spec["from"]]
            through = np.mean([_marker(markers2d, m, where) for m in spec["through"]], axis=0)
            segment = {"right_hand": 5, "left_hand": 7, "right_ball": 10, "left_ball": 13}[name]
            d = through - start
            out[name] = start + d / np.linalg.norm(d, axis=1, keepdims=True) * distal[segment]
        elif kind == "trunk":
            chain = distal[1] + distal[2] + distal[3]
            fraction = distal[1] / chain if name == "thorax" else (distal[1] + distal[2]) / chain
            out[name] = out["neck"] + fraction * (hips - out["neck"])
        elif kind == "head_top":
            d = out["neck"] - hips
            out[name] = out["neck"] + d / np.linalg.norm(d, axis=1, keepdims=True) * distal[0]
    return {b: out[b] for b in BASE_POINTS}, estimated
