"""The committed triple jump as package data (``jumper/data/triple_jump``): written once by a script, read at run time.

Files (every one labelled SYNTHETIC; nothing is optimized or integrated at run time):

* ``ocp_nodes.json``: the predictive simulation's solution (:func:`jumper.synthesis.ocp.to_json`), the SHA-256 of
  the URDF it was solved for and where it came from (to rebuild the motion, e.g. for a perturbed subject);
* ``motion_<rate>hz.csv`` (100 and 200 Hz): time [s], support, sub-phase (flight/heel/flat/ball), q, v, a (16 each,
  Pinocchio's order, 17 significant digits) of :func:`jumper.synthesis.committed.committed_motion`;
* ``truth_<rate>hz.csv``: its ground truth from Pinocchio's RNEA (:func:`jumper.synthesis.truth.ground_truth`):
  R_x, R_y [N] and M_P [N m] at P, the heel and ball (toe landmark) normal forces [N] that put the centre of
  pressure x_C = x_P + (M_P - y_P R_x) / R_y where it is (lever rule between the two landmarks), and the 13 +Z
  hinge torques [N m];
* ``markers_<rate>hz.csv``: the base points in the recording format (:mod:`jumper.recordings.markers_csv`, 0.1 um),
  so ``jumper analyze`` reads them like any recording;
* ``triple_jump.json``: label, URDF hash, events and sub-phase times [s], the construction's corrections, the
  solver's statistics and sub-phase durations.
"""

from __future__ import annotations

import hashlib
import json
from importlib import resources
from pathlib import Path

import numpy as np

from jumper.errors import JumperError
from jumper.model.vocabulary import Support, labels
from jumper.recordings.base_points import p_to_base_points
from jumper.recordings.writers import write_text
from jumper.synthesis.committed import committed_motion
from jumper.synthesis.contact_checks import foot_landmarks
from jumper.synthesis.nodes import Nodes, nodes_from_json
from jumper.synthesis.phases import Mode
from jumper.synthesis.reaction import centre_of_pressure
from jumper.synthesis.truth import ground_truth

LABEL = "SYNTHETIC triple jump (jumper.synthesis predictive simulation) - not a measurement"
FILE_NAME = "ocp_nodes.json"
RATES = (100, 200)
"""Sampling rates [Hz] of the committed motion's files."""
SUBPHASES = {int(m): m.name.lower() for m in Mode}
"""Sub-phase codes (:class:`~jumper.synthesis.phases.Mode`) and their labels in the files."""


def urdf_sha256(model) -> str:
    """SHA-256 (hex) of the bytes of ``model``'s URDF file."""
    return hashlib.sha256(Path(model.urdf_path).read_bytes()).hexdigest()


def data_dir() -> Path:
    """Return the package-data folder of the committed motion, ``jumper/data/triple_jump``."""
    return Path(str(resources.files("jumper") / "data" / "triple_jump"))


def write_nodes(solution: dict, model, source: str, out_dir=None, options=None) -> Path:
    """Write ``solution`` (an OCP JSON dict) as ``ocp_nodes.json`` with its label, URDF hash, source and options.

    The construction ``options`` are those a rebuild must use (:func:`construction`).

    Parameters
    ----------
    solution : dict
        :func:`jumper.synthesis.ocp.to_json`'s dict (checked by :func:`nodes_from_json`).
    model : JumperModel
        The model it was solved for.
    source : str
        Where the solution came from (file, command), for the record.
    out_dir : path, optional
        Folder (default: :func:`data_dir`).
    options : dict, optional
        Keywords of :func:`jumper.synthesis.committed.committed_motion` (:data:`CONSTRUCTION_OPTIONS`; default all
        off).
    """
    nodes_from_json(solution, source)
    doc = {"label": LABEL, "urdf_sha256": urdf_sha256(model), "urdf_name": Path(model.urdf_path).name,
           "source": source, "construction": construction({"construction": options or {}}), "solution": solution}
    out = Path(out_dir) if out_dir is not None else data_dir()
    out.mkdir(parents=True, exist_ok=True)
    return write_text(out / FILE_NAME, json.dumps(doc) + "\n")


CONSTRUCTION_OPTIONS = ("match_take_off", "keep_ranges")
"""The keywords of :func:`jumper.synthesis.committed.committed_motion` a record keeps (all off by default)."""


def construction(record: dict) -> dict:
    """Return the construction options a committed record was built with, as keywords of ``committed_motion``.

    A record without them (written before 2026-12-25, session 12) was built with the defaults.
    """
    options = record.get("construction", {})
    return {key: bool(options.get(key, False)) for key in CONSTRUCTION_OPTIONS}


def read_nodes(model, path=None, same_model: bool = True) -> tuple[Nodes, dict]:
    """Nodes of the committed motion and the file's record (label, hash, source, construction) for its ``model``.

    Parameters
    ----------
    model : JumperModel
        The jumper to analyse; its URDF must be the one the nodes were solved for (same SHA-256).
    path : path, optional
        The file (default: the package data's ``ocp_nodes.json``).
    same_model : bool
        Refuse a model whose URDF is not the one the nodes were solved for (False: :func:`rebuild`).

    Raises
    ------
    JumperError
        If the file is absent, not labelled SYNTHETIC, or solved for another URDF.
    """
    path = Path(path) if path is not None else data_dir() / FILE_NAME
    if not path.is_file():
        raise JumperError(f"{path}: no committed triple jump (write one with scripts/commit_triple_jump.py)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise JumperError(f"{path}: not JSON ({exc.msg}, line {exc.lineno})") from None
    if not str(doc.get("label", "")).startswith("SYNTHETIC"):
        raise JumperError(f"{path}: key 'label' must start with SYNTHETIC")
    ours = urdf_sha256(model)
    if same_model and doc.get("urdf_sha256") != ours:
        raise JumperError(f"{path}: solved for URDF sha256 {doc.get('urdf_sha256')} ({doc.get('urdf_name')}), but "
                          f"{model.urdf_path} has sha256 {ours}; for another model run `jumper synthesize --model`")
    record = {k: doc[k] for k in ("label", "urdf_sha256", "urdf_name", "source")}
    record["construction"] = construction(doc)  # what a rebuild must use (before 2026-12-25, session 13: absent)
    return nodes_from_json(doc["solution"], str(path)), record


def heel_and_ball(model, q, support, reaction) -> np.ndarray:
    """Heel and ball normal forces (N, 2) [N] by the lever rule from the centre of pressure; zero in flight.

    N_ball = R_y (x_C - x_heel) / (x_ball - x_heel), N_heel = R_y - N_ball, with the ball at the toe landmark
    (:mod:`jumper.synthesis.phases`); outside the foot one of them is negative (the checks report it).
    """
    out = np.zeros((len(q), 2))
    x_c = centre_of_pressure(model, q, support, reaction)
    for side in ("right", "left"):
        rows = (np.asarray(support) == Support.of_side(side)) & np.isfinite(x_c)
        if rows.any():
            marks = foot_landmarks(model, q[rows], side)
            share = (x_c[rows] - marks["heel"][:, 0]) / (marks["toe"][:, 0] - marks["heel"][:, 0])
            out[rows, 1] = reaction[rows, 1] * share
            out[rows, 0] = reaction[rows, 1] - out[rows, 1]
    return out


def _csv(header, columns, comment) -> str:
    lines = [f"# {comment}", ",".join(header)]
    for row in zip(*columns, strict=True):
        lines.append(",".join(x if isinstance(x, str) else repr(float(x)) for x in row))
    return "\n".join(lines) + "\n"


def write_committed(model, solution: dict, source: str, out_dir=None, match_take_off=False,
                    keep_ranges=False) -> dict:
    """Build the committed motion of ``solution`` at 100 and 200 Hz and write every file (module docstring).

    Parameters
    ----------
    model : JumperModel
        The model it was solved for.
    solution : dict
        :func:`jumper.synthesis.ocp.to_json`'s dict.
    source : str
        Where the solution came from.
    out_dir : path, optional
        Folder (default: :func:`data_dir`).
    match_take_off, keep_ranges : bool
        The construction's options (:func:`jumper.synthesis.committed.committed_motion`), kept in the record's
        ``construction`` so that a rebuild uses them too (:func:`construction`).

    Returns
    -------
    dict
        The record written to ``triple_jump.json``.
    """
    out = Path(out_dir) if out_dir is not None else data_dir()
    nodes = nodes_from_json(solution, source)
    names = list(model.joint_names)
    record: dict = {"label": LABEL, "urdf_sha256": urdf_sha256(model), "urdf_name": Path(model.urdf_path).name,
                    "source": source, "durations": nodes.durations, "solver": nodes.stats, "rates": {},
                    "construction": construction({"construction": {"match_take_off": match_take_off,
                                                                   "keep_ranges": keep_ranges}})}
    texts = {}
    for rate in RATES:
        m = committed_motion(model, nodes, float(rate), **construction(record))
        lam, tau = ground_truth(model, m.q, m.v, m.a, m.support)
        forces = heel_and_ball(model, m.q, m.support, lam)
        comment = f"{LABEL}; {rate} Hz; URDF sha256 {record['urdf_sha256']}"
        head = ["time", "support", "subphase"] + [f"{k}{i}" for k in "qva" for i in range(16)]
        cols: list = [m.t, labels(m.support, Support), [SUBPHASES[int(c)] for c in m.subphase]]
        cols += [x[:, i] for x in (m.q, m.v, m.a) for i in range(16)]
        texts[f"motion_{rate}hz.csv"] = _csv(head, cols, comment)
        head = ["time", "R_x", "R_y", "M_P", "N_heel", "N_ball"] + [f"tau_{n}" for n in names]
        cols = [m.t, *lam.T, *forces.T, *tau.T]
        texts[f"truth_{rate}hz.csv"] = _csv(head, cols, comment)
        pts = p_to_base_points(model, m.q)
        head = ["time"] + [f"{k}_{c}" for k in pts for c in "xy"] + ["support"]
        cols = [[f"{x:.6f}" for x in m.t]] + [[f"{x:.7f}" for x in pts[k][:, c]] for k in pts for c in (0, 1)]
        cols.append(list(labels(m.support, Support)))
        texts[f"markers_{rate}hz.csv"] = _csv(head, cols, comment)
        record["rates"][str(rate)] = {"frames": len(m.t)}
        record.update(events=m.events, corrections=m.corrections)
    out.mkdir(parents=True, exist_ok=True)
    write_nodes(solution, model, source, out, record["construction"])
    for name, text in texts.items():
        write_text(out / name, text)
    write_text(out / "triple_jump.json", json.dumps(record, indent=1) + "\n")
    return record


def _read_csv(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    if not lines or not lines[0].startswith("# SYNTHETIC"):
        raise JumperError(f"{path}: line 1 must be the SYNTHETIC label")
    header = lines[1].split(",")
    rows = [line.split(",") for line in lines[2:]]
    for k, row in enumerate(rows, start=3):
        if len(row) != len(header):
            raise JumperError(f"{path}, line {k}: {len(row)} fields, the header has {len(header)}")
    return header, rows


def load_committed(model, rate: float, folder=None) -> dict:
    """Return the committed motion at ``rate`` (100 or 200 Hz) for ``model`` (its URDF's SHA-256 must match).

    Returns a dict: t (N,), q, v, a (N, 16), support and subphase codes (N,), truth_ground_reaction (N, 3),
    truth_heel_ball (N, 2), truth_torques (N, 13), events, record (``triple_jump.json``).

    Parameters
    ----------
    model : JumperModel
        The jumper.
    rate : float
        100 or 200 [Hz].
    folder : path, optional
        Default: :func:`data_dir`.
    """
    folder = Path(folder) if folder is not None else data_dir()
    if float(rate) not in (float(r) for r in RATES):
        raise JumperError(f"the committed triple jump is sampled at {' and '.join(map(str, RATES))} Hz, not {rate!r}")
    path = folder / "triple_jump.json"
    if not path.is_file():
        raise JumperError(f"{path}: no committed triple jump (write one with scripts/commit_triple_jump.py)")
    record = json.loads(path.read_text(encoding="utf-8"))
    ours = urdf_sha256(model)
    if record.get("urdf_sha256") != ours:
        raise JumperError(f"{path}: the committed motion is for URDF sha256 {record.get('urdf_sha256')} "
                          f"({record.get('urdf_name')}), but {model.urdf_path} has sha256 {ours}; for another "
                          "model run `jumper synthesize --model`")
    header, rows = _read_csv(folder / f"motion_{int(rate)}hz.csv")
    data = np.array([[float(x) for x in r[3:]] for r in rows])
    codes = {v: k for k, v in SUBPHASES.items()}
    out: dict = {"t": np.array([float(r[0]) for r in rows]), "q": data[:, 0:16], "v": data[:, 16:32], "a": data[:, 32:48],
                 "support": np.array([int(Support[r[1].upper()]) for r in rows], dtype=np.int8),
                 "subphase": np.array([codes[r[2]] for r in rows], dtype=np.int8)}
    _, rows = _read_csv(folder / f"truth_{int(rate)}hz.csv")
    truth = np.array([[float(x) for x in r] for r in rows])
    if len(truth) != len(out["t"]) or np.abs(truth[:, 0] - out["t"]).max() > 1e-12:
        raise JumperError(f"{folder}: truth_{int(rate)}hz.csv and motion_{int(rate)}hz.csv have different times")
    out.update(truth_ground_reaction=truth[:, 1:4], truth_heel_ball=truth[:, 4:6], truth_torques=truth[:, 6:19],
               events=dict(record["events"]), record=record)
    return out


def rebuild(model, rate: float) -> dict:
    """Return the committed nodes rebuilt for another subject of the same kinematic tree, as :func:`load_committed` returns.

    The flights are re-integrated with ``model``'s inertia (ballistic for it) and its ground truth comes from its
    own RNEA, but the nodes were solved for the committed subject: the contacts' physics (centre of pressure,
    friction, muscles) is not checked for ``model``, and the contacts follow the committed reaction, so a subject
    whose centre of mass sits elsewhere in the node postures may not reach it: :class:`JumperError` from
    :func:`jumper.synthesis.motion.stance_state` (measured: tests/test_calibration.py's subject perturbed by 0.6 bound
    widths fails in the jump's contact). The analysed jump is :func:`load_committed`'s.

    Parameters
    ----------
    model : JumperModel
        Any jumper of the bundled tree (e.g. a perturbed subject).
    rate : float
        Sampling rate [Hz].
    """
    nodes, record = read_nodes(model, same_model=False)
    m = committed_motion(model, nodes, float(rate), **construction(record))
    lam, tau = ground_truth(model, m.q, m.v, m.a, m.support)
    return {"t": m.t, "q": m.q, "v": m.v, "a": m.a, "support": m.support, "subphase": m.subphase,
            "truth_ground_reaction": lam, "truth_heel_ball": heel_and_ball(model, m.q, m.support, lam),
            "truth_torques": tau, "events": m.events, "record": record}
