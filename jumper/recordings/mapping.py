"""Marker mappings (TOML): which marker, weighted midpoint of markers or documented estimate gives each base point.

The format, a template and every rule are in ``docs/mappings.md``; the bundled mappings are in
:data:`MAPPINGS_DIR`. :func:`read_mapping` checks a file against the format and names the file, the key
(``points.right_hand.from``) and the marker of every mistake; :func:`apply_mapping` turns sagittal markers into
base points and lists the estimated ones (extend, trunk, head_top, bell_hip, cluster, or ``estimated = true``),
which the output flags.
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.model.loading import MODELS_DIR
from jumper.model.vocabulary import SIDES
from jumper.recordings.base_points import BASE_POINTS, SEGMENT_POINTS, distal_points
from jumper.recordings.marker_data import parse_axes
from jumper.recordings.text import read_text

MAPPINGS_DIR = MODELS_DIR / "mappings"  # package data: jumper/models/mappings

KEYS: dict[str, tuple[str, ...]] = {
    "marker": ("marker",),
    "midpoint": ("midpoint", "weights"),
    "extend": ("estimate", "from", "through"),
    "trunk": ("estimate",),
    "head_top": ("estimate",),
    "bell_hip": ("estimate", "asis", "other_asis", "sacrum"),
    "cluster": ("estimate", "cluster", "landmark"),
}
"""Rule kind -> the keys its inline table takes (besides ``estimated``); all are required except ``weights``."""

EXTENDABLE: dict[str, tuple[int, str]] = {
    distal[0]: (segment, proximal[0]) for segment, (proximal, distal) in enumerate(SEGMENT_POINTS) if len(distal) == 1
}
"""Base point -> (segment, proximal base point) for the points an ``extend`` estimate can place."""

APPLIES_TO: dict[str, tuple[str, ...]] = {
    "extend": tuple(EXTENDABLE), "trunk": ("thorax", "lumbar"), "head_top": ("head_top",),
    "bell_hip": ("right_hip", "left_hip"),
}
"""Estimates that only make sense for some base points."""

DIRECT = ("marker", "midpoint", "bell_hip", "cluster")
"""Rules computed from markers alone: the ones extend, trunk and head_top may build on."""

Reference = tuple[tuple[str, ...], np.ndarray]
"""Marker names (k,) and their weights (k,), summing to 1: the point sum_k w_k x_k."""


@dataclass(frozen=True)
class Rule:
    """How one base point is obtained, as checked by :func:`read_mapping`.

    ``refs``: role -> :data:`Reference` ("point" for marker and midpoint rules, "through" for extend, "asis",
    "other_asis", "sacrum" for bell_hip, "landmark" (static trial) for cluster); ``source`` the base point an extend
    starts from; ``cluster`` the markers whose rigid motion carries a static landmark.
    """

    kind: str
    refs: dict = field(default_factory=dict)
    source: str | None = None
    cluster: tuple[str, ...] = ()
    estimated: bool = False


def read_mapping(path) -> dict:
    """Read and check a mapping file.

    Returns {"path": Path, "axes": (forward, up) lab axes, "points": the raw tables, "rules": {base point: Rule},
    "static": the static trial's file name or None, "plates": {"right": labels, "left": labels} or None (the
    force plates fixed to each foot by label; :func:`jumper.recordings.plates.sides_by_label`)}. Any mistake
    raises :class:`jumper.JumperError` naming the file, the key and the marker.
    """
    path = Path(path)
    try:
        raw = tomllib.loads(read_text(path, "mapping"))
    except tomllib.TOMLDecodeError as exc:
        raise JumperError(f"{path}: not valid TOML ({exc})") from None
    except RecursionError:  # tomllib parses nested arrays and tables recursively
        raise JumperError(f"{path}: arrays or tables nested too deeply to read (a mapping needs at most 3 levels)") \
            from None
    _known(path, "", raw, ("axes", "points", "static", "plates"))
    axes = _table(path, raw, "axes", 'forward = "X", up = "Y" (the lab axes pointing forward and up)')
    _known(path, "axes.", axes, ("forward", "up"))
    for key in ("forward", "up"):
        if key not in axes:
            raise JumperError(f"{path}: [axes] needs {key} (one of X, Y, Z, optionally '-X' ...)")
    (i, si), (j, sj) = parse_axes((axes["forward"], axes["up"]), f"{path}: [axes]")
    points = _table(path, raw, "points", "one rule per base point")
    static = None
    if "static" in raw:
        table = _table(path, raw, "static", 'file = "static.trc"')
        _known(path, "static.", table, ("file",))
        static = table.get("file")
        if not isinstance(static, str) or not static.strip():
            raise JumperError(f"{path}: static.file must name the static trial's file, got {static!r}")
    for name in points:
        if name not in BASE_POINTS:
            raise JumperError(f"{path}: points.{name}: unknown base point {name!r}{_guess(name, BASE_POINTS)}")
    missing = [b for b in BASE_POINTS if b not in points]
    if missing:
        raise JumperError(f"{path}: no rule for base points {', '.join(missing)}")
    rules = {name: _rule(path, name, spec) for name, spec in points.items()}
    _check_dependencies(path, rules, static)
    plates = _plates(path, _table(path, raw, "plates", 'right = "FP1", left = "FP2"')) if "plates" in raw else None
    return {"path": path, "axes": (("-" if si < 0 else "") + "XYZ"[i], ("-" if sj < 0 else "") + "XYZ"[j]),
            "points": points, "rules": rules, "static": static, "plates": plates}


def _plates(path, table) -> dict[str, tuple[str, ...]]:
    """Return the ``[plates]`` table: per foot, the plate labels (a string or a list) fixed to it; no label twice."""
    _known(path, "plates.", table, SIDES)
    out: dict[str, tuple[str, ...]] = {}
    seen: dict[str, str] = {}
    for side in SIDES:
        value = table.get(side, [])
        labels = [value] if isinstance(value, str) else value
        if not isinstance(labels, list) or not all(isinstance(x, str) and x.strip() for x in labels):
            raise JumperError(f"{path}: plates.{side} must be a plate label or a list of labels (non-empty "
                              f"strings), got {value!r}")
        for label in labels:
            key = label.strip().lower()
            if key in seen:
                where = "twice" if seen[key] == side else f"for both {seen[key]} and {side}"
                raise JumperError(f"{path}: plates.{side}: plate {label.strip()!r} is listed {where}")
            seen[key] = side
        out[side] = tuple(x.strip() for x in labels)
    if not seen:
        raise JumperError(f"{path}: [plates] lists no plate (right = \"<label>\", left = \"<label>\")")
    return out


def _guess(word, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _known(path, prefix, table, accepted) -> None:
    """Refuse keys of ``table`` not in ``accepted`` (a typo there would otherwise be ignored)."""
    for key in table:
        if key not in accepted:
            listed = ", ".join(accepted)
            raise JumperError(f"{path}: unknown key {prefix}{key}{_guess(key, accepted)}: accepted here: {listed}")


def _table(path, raw, key, hint) -> dict:
    """Return the required table ``[key]`` of the file."""
    if key not in raw:
        raise JumperError(f"{path}: no [{key}] table ({hint})")
    if not isinstance(raw[key], dict):
        raise JumperError(f"{path}: {key} must be a table [{key}], got {raw[key]!r}")
    return raw[key]


def _rule(path, name, spec) -> Rule:
    """Check the rule of base point ``name`` and turn its marker names into references."""
    key = f"points.{name}"
    if not isinstance(spec, dict):
        raise JumperError(f"{path}: {key} must be an inline table such as {{ marker = \"C7\" }}, got {spec!r}")
    heads = [k for k in ("marker", "midpoint", "estimate") if k in spec]
    if len(heads) != 1:
        raise JumperError(f"{path}: {key} needs exactly one of marker, midpoint or estimate, got {heads or 'none'}")
    kind = spec["estimate"] if heads[0] == "estimate" else heads[0]
    if heads[0] == "estimate" and (not isinstance(kind, str) or kind in ("marker", "midpoint") or kind not in KEYS):
        estimates = [k for k in KEYS if k not in ("marker", "midpoint")]
        raise JumperError(f"{path}: {key}.estimate: unknown estimate {kind!r}{_guess(str(kind), estimates)} "
                          f"(one of {', '.join(estimates)})")
    _known(path, f"{key}.", spec, (*KEYS[kind], "estimated"))
    for needed in KEYS[kind]:
        if needed not in spec and needed != "weights":
            raise JumperError(f"{path}: {key}: the {kind} rule needs {needed!r}")
    estimated = spec.get("estimated", False)
    if not isinstance(estimated, bool):
        raise JumperError(f"{path}: {key}.estimated must be true or false, got {estimated!r}")
    if kind in APPLIES_TO and name not in APPLIES_TO[kind]:
        raise JumperError(f"{path}: {key}: the {kind} estimate places {', '.join(APPLIES_TO[kind])}, not {name}")
    refs: dict = {}
    source = None
    cluster: tuple[str, ...] = ()
    if kind == "marker":
        if not isinstance(spec["marker"], str):
            raise JumperError(f"{path}: {key}.marker must be one marker name (a string; several: midpoint = [...]), "
                              f"got {spec['marker']!r}")
        refs["point"] = _reference(path, f"{key}.marker", spec["marker"])
    elif kind == "midpoint":
        if not isinstance(spec["midpoint"], list):
            raise JumperError(f"{path}: {key}.midpoint must be a list of marker names, got {spec['midpoint']!r}")
        refs["point"] = _reference(path, f"{key}.midpoint", spec["midpoint"], spec.get("weights"))
    elif kind == "extend":
        source = spec["from"]
        proximal = EXTENDABLE[name][1]
        if source == name:
            raise JumperError(f"{path}: {key}.from: the point refers to itself (extend from {proximal!r})")
        if source != proximal:
            raise JumperError(f"{path}: {key}.from: extend places {name} from the proximal point of its segment, "
                              f"{proximal!r}, got {source!r}")
        refs["through"] = _reference(path, f"{key}.through", spec["through"])
    elif kind == "bell_hip":
        refs = {k: _reference(path, f"{key}.{k}", spec[k]) for k in ("asis", "other_asis", "sacrum")}
    elif kind == "cluster":
        cluster, _ = _reference(path, f"{key}.cluster", spec["cluster"])
        if not isinstance(spec["cluster"], list) or len(cluster) < 3:
            raise JumperError(f"{path}: {key}.cluster needs a list of at least 3 markers on the segment, "
                              f"got {spec['cluster']!r}")
        refs["landmark"] = _reference(path, f"{key}.landmark", spec["landmark"])
    return Rule(kind, refs, source, cluster, estimated or kind not in ("marker", "midpoint"))


def _reference(path, key, value, weights=None) -> Reference:
    """Marker names and weights from a name, a list of names (their midpoint) or { midpoint = [...], weights = [...] }.

    Weights are numbers >= 0 (one per marker, normalized to sum 1); without them the markers weigh equally.
    """
    if isinstance(value, dict):
        _known(path, f"{key}.", value, ("midpoint", "weights"))
        if "midpoint" not in value:
            raise JumperError(f"{path}: {key} needs midpoint = [marker names]")
        weights, key, value = value.get("weights"), f"{key}.midpoint", value["midpoint"]
    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names:
        raise JumperError(f"{path}: {key} must name markers (a string or a non-empty list), got {value!r}")
    for k, label in enumerate(names):
        if not isinstance(label, str) or not label.strip():
            raise JumperError(f"{path}: {key}: marker names must be non-empty strings, got {label!r}")
        if label.strip() in (n.strip() for n in names[:k]):
            raise JumperError(f"{path}: {key}: marker {label!r} is listed twice")
    names = [n.strip() for n in names]
    if weights is None:
        return tuple(names), np.full(len(names), 1.0 / len(names))
    wkey = key.rsplit(".", 1)[0] + ".weights"
    ok = isinstance(weights, list) and all(isinstance(w, int | float) and not isinstance(w, bool) for w in weights)
    if not ok or len(weights) != len(names):
        raise JumperError(f"{path}: {wkey} must be {len(names)} numbers, one per marker of {key}, got {weights!r}")
    w = np.array(weights, dtype=float)
    if not np.isfinite(w).all() or (w < 0).any() or w.sum() <= 0:
        raise JumperError(f"{path}: {wkey} must be numbers >= 0 with a positive sum, got {weights!r}")
    return tuple(names), w / w.sum()


def _check_dependencies(path, rules, static) -> None:
    """Extend, trunk and head_top build on points computed from markers; cluster needs the static trial."""
    for name, rule in rules.items():
        if rule.kind == "extend" and rules[rule.source].kind not in DIRECT:
            raise JumperError(f"{path}: points.{name}.from: {rule.source} is itself estimated by "
                              f"{rules[rule.source].kind}; extend builds on a point given by {', '.join(DIRECT)}")
        if rule.kind in ("trunk", "head_top"):
            for needed in ("neck", "right_hip", "left_hip"):
                if rules[needed].kind not in DIRECT:
                    raise JumperError(f"{path}: points.{name}: the {rule.kind} estimate needs points.{needed} given by "
                                      f"{', '.join(DIRECT)}, not by {rules[needed].kind}")
        if rule.kind == "cluster" and static is None:
            raise JumperError(f"{path}: points.{name}: a cluster estimate needs the static trial: add [static] with "
                              'file = "<static trial>"')


def used_markers(mapping: dict) -> set[str]:
    """Marker labels a mapping reads from the recording (the static trial's landmarks not included)."""
    used = set()
    for rule in mapping["rules"].values():
        for role, (names, _) in rule.refs.items():
            if role != "landmark":
                used.update(names)
        used.update(rule.cluster)
    return used


def _point(markers, ref: Reference, where: str) -> np.ndarray:
    """Return the weighted point sum_k w_k x_k (N, d) of a reference; a missing marker raises naming ``where``."""
    names, weights = ref
    for label in names:
        if label not in markers:
            raise JumperError(f"{where}: marker {label!r} is not in the recording")
    if len(names) == 1:
        return markers[names[0]]
    return np.add.reduce([w * markers[label] for label, w in zip(names, weights, strict=True)])


def _bell_hip(markers2d, lateral, rule, where):
    if lateral is None:
        raise JumperError(f"{where}: the bell_hip estimate needs the markers' lateral coordinates")
    a, b, s = (_point(markers2d, rule.refs[k], f"{where}.{k}") for k in ("asis", "other_asis", "sacrum"))
    width = np.abs(_point(lateral, rule.refs["asis"], f"{where}.asis")[:, 0]
                   - _point(lateral, rule.refs["other_asis"], f"{where}.other_asis")[:, 0])
    mid = 0.5 * (a + b)
    forward = (mid - s) / np.linalg.norm(mid - s, axis=1, keepdims=True)
    up = np.column_stack((-forward[:, 1], forward[:, 0]))
    return mid + width[:, None] * (-0.19 * forward - 0.30 * up)


def _static_mean(path, key, static3d, label, static) -> np.ndarray:
    """Mean position (3,) of a static-trial marker over the frames where it is seen."""
    if label not in static3d:
        raise JumperError(f"{path}: {key}: marker {label!r} is not in the static trial {static}")
    seen = np.isfinite(static3d[label]).all(axis=1)
    if not seen.any():
        raise JumperError(f"{path}: {key}: marker {label!r} has no frame in the static trial {static}")
    return static3d[label][seen].mean(axis=0)


def cluster_landmarks(mapping: dict, markers3d: dict, static3d: dict) -> dict:
    """3-D positions (N, 3) of the ``cluster`` estimates: static landmarks moved with their marker clusters.

    ``markers3d`` {label: (N, 3)} [m] of the recording, ``static3d`` those of the static trial; the landmark (a
    weighted midpoint of static markers) rides on the least-squares rigid motion (Kabsch) of the cluster.
    """
    path, static = mapping["path"], mapping["static"]
    out = {}
    for name, rule in mapping["rules"].items():
        if rule.kind != "cluster":
            continue
        key = f"points.{name}"
        for label in rule.cluster:
            if label not in markers3d:
                raise JumperError(f"{path}: {key}.cluster: marker {label!r} is not in the recording")
        ref = np.array([_static_mean(path, f"{key}.cluster", static3d, m, static) for m in rule.cluster])  # (k, 3)
        names, weights = rule.refs["landmark"]
        landmark = weights @ np.array([_static_mean(path, f"{key}.landmark", static3d, m, static) for m in names])
        moving = np.stack([markers3d[m] for m in rule.cluster], axis=1)  # (N, k, 3)
        ref_c, mov_c = ref.mean(axis=0), moving.mean(axis=1)
        H = np.einsum("kd,nke->nde", ref - ref_c, moving - mov_c[:, None, :])
        U, _, Vt = np.linalg.svd(H)
        d = np.sign(np.linalg.det(np.einsum("nij,njk->nik", np.swapaxes(Vt, 1, 2), np.swapaxes(U, 1, 2))))
        fix = np.ones((len(d), 3))
        fix[:, 2] = d
        R = np.einsum("nji,nj,nkj->nik", Vt, fix, U)  # R = V diag(1, 1, d) U^T
        out[name] = mov_c + np.einsum("nij,j->ni", R, landmark - ref_c)
    return out


def apply_mapping(model, mapping: dict, markers2d: dict, lateral: dict | None = None) -> tuple[dict, list[str]]:
    """Return base points {name: (N, 2)} [m] from sagittal markers {label: (N, 2)} and the estimated ones (flagged).

    ``lateral`` {label: (N, 2)}, the lateral coordinate in column 0, is needed by bell_hip rules; cluster rules read
    the landmark ``"<point>@cluster"`` that :func:`cluster_landmarks` computed, projected like the markers.
    """
    path = mapping["path"]
    rules = mapping["rules"]
    out: dict[str, np.ndarray] = {}
    for name, rule in rules.items():
        where = f"{path}: points.{name}"
        if rule.kind in ("marker", "midpoint"):
            out[name] = _point(markers2d, rule.refs["point"], f"{where}.{rule.kind}")
        elif rule.kind == "bell_hip":
            out[name] = _bell_hip(markers2d, lateral, rule, where)
        elif rule.kind == "cluster":
            if f"{name}@cluster" not in markers2d:
                raise JumperError(f"{where}: the cluster landmark {name}@cluster is not among the markers (carry it "
                                  "in with cluster_landmarks and the static trial first)")
            out[name] = markers2d[f"{name}@cluster"]
    distal = np.linalg.norm(distal_points(model), axis=1)
    hips = 0.5 * (out["right_hip"] + out["left_hip"])
    for name, rule in rules.items():
        if rule.kind == "extend":
            start = out[rule.source]
            d = _point(markers2d, rule.refs["through"], f"{path}: points.{name}.through") - start
            out[name] = start + d / np.linalg.norm(d, axis=1, keepdims=True) * distal[EXTENDABLE[name][0]]
        elif rule.kind == "trunk":
            chain = distal[1] + distal[2] + distal[3]
            fraction = distal[1] / chain if name == "thorax" else (distal[1] + distal[2]) / chain
            out[name] = out["neck"] + fraction * (hips - out["neck"])
        elif rule.kind == "head_top":
            d = out["neck"] - hips
            out[name] = out["neck"] + d / np.linalg.norm(d, axis=1, keepdims=True) * distal[0]
    return {b: out[b] for b in BASE_POINTS}, [name for name, rule in rules.items() if rule.estimated]
