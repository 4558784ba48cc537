"""Result tables of a solution: results.csv, its sidecar results.json, and the OpenSim storage results.sto.

One layout of an :class:`~jumper.analysis.solution.InverseDynamicsSolution` (:func:`result_table`) feeds all
three. Units are SI, stated per column in the sidecar; joint moments follow the one convention of
:mod:`jumper.output.conventions` (extension positive, ankle plantar flexion); muscles are named from the model's
muscle set (``vastus_force`` ...).

- results.csv: a header line and one line per frame, nothing else (plain ``pandas.read_csv`` and spreadsheets read
  it). Support and status are their text labels, ``synthetic`` and ``solved`` are ``true`` / ``false`` (every
  row of a synthetic run says so), a value not computed in a frame is an empty field.
- results.json: what the CSV cannot say: SYNTHETIC or measured, units and meaning per column, the sign convention,
  the support / status vocabularies (codes and labels), model file, jumper version, and the STO's layout.
- results.sto: OpenSim's ``Storage`` stops reading at the first field it cannot parse, and it parses none of
  nan, NaN, -nan, inf (measured with OpenSim 4.6: 2 of 3 rows read; ``TimeSeriesTable`` reads them). So the STO
  writes numbers only: support and status as codes, flags as 1 / 0, and per group of columns a flag
  ``valid_<group>`` that is 1 where every value of the group is computed; where it is 0 the whole group is
  written as 0. It adds the hinge torques about +Z under OpenSim's inverse-dynamics names ``<coordinate>_moment``
  (coordinates of :func:`jumper.output.conventions.opensim_coordinate_names`) for a column-by-column comparison.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from jumper.analysis.recording import leg_values
from jumper.errors import JumperError
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SIDES, Status, Support, labels
from jumper.output.conventions import HINGES, RULE, anatomical_moments, leg_conventions, muscle_columns, opensim_coordinate_names
from jumper.recordings.writers import atomic_open, number_fields, write_text

SYNTHETIC_NOTE = "SYNTHETIC motion (jumper.synthesis), not a measurement"
LEG_REACTIONS = ("hip_x", "hip_y", "knee_x", "knee_y", "ankle_x", "ankle_y")
FORMAT = "%.9g"
"""printf format of the numbers in both tables: 9 significant digits (relative round-off <= 5e-9)."""
_BLOCK = 10_000  # rows formatted per write


@dataclass(frozen=True)
class Column:
    """One column of the result tables: name, unit, meaning, (N,) values, kind and STO validity group.

    ``kind`` is "number", "support" or "status" (codes, written as labels in the CSV) or "flag" (bool);
    ``group`` names the ``valid_<group>`` flag of the STO for numbers that may be missing (None: never missing).
    """

    name: str
    unit: str
    description: str
    values: np.ndarray
    kind: str = "number"
    group: str | None = None


def _version() -> str:
    try:
        return version("jumper")
    except PackageNotFoundError:
        return "unknown (jumper is not installed)"


def _moment_group(j: int) -> str:
    """STO validity group of hinge j: the upper body, or the leg it belongs to."""
    side = next((s for s, joints in LEG_JOINTS.items() if j in joints), None)
    return "upper_body_moments" if side is None else f"{side}_leg_moments"


def result_table(sol) -> list[Column]:
    """Return the columns of ``results.csv``, in order, with their units and meanings.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution to lay out. Needs ``time`` (N,) [s] or None (then the frame index), ``synthetic``,
        ``support`` / ``status`` codes, ``ground_reaction`` (N, 3), ``residual`` (N, 3), ``joint_torques`` (N, 13)
        about +Z, ``muscle_forces`` (N, M), ``joint_reactions`` (N, 6), ``reserve_torques`` (N, 3) or None and
        ``model`` (its ``muscles`` name the muscle columns).
    """
    n = sol.n_frames
    timed = sol.time is not None
    cols = [Column("time", "s" if timed else "1", "time" if timed else "frame index (the solution has no time stamps)",
                   np.asarray(sol.time, dtype=float) if timed else np.arange(n, dtype=float)),
            Column("synthetic", "1", "true: SYNTHETIC motion (jumper.synthesis), not a measurement",
                   np.full(n, bool(sol.synthetic)), "flag"),
            Column("support", "", "what carries the body (vocabularies.support)", np.asarray(sol.support), "support"),
            Column("status", "", "what was solved in the frame, or why not (vocabularies.status)",
                   np.asarray(sol.status), "status"),
            Column("solved", "1", "true where every requested output was computed (status ok or flight)",
                   np.asarray(sol.solved(), dtype=bool), "flag")]
    where = "on the supporting foot at its contact point P, world axes (X forward, Y up)"
    for k, (name, unit, what) in enumerate((("x", "N", "force X"), ("y", "N", "force Y"),
                                            ("moment", "N m", "moment about +Z at P"))):
        cols.append(Column(f"ground_reaction_{name}", unit, f"ground reaction {what} {where}",
                           sol.ground_reaction[:, k], group="ground_reaction"))
    for k, (name, unit, what) in enumerate((("x", "N", "force X"), ("y", "N", "force Y"),
                                            ("moment", "N m", "moment about +Z at the head top T"))):
        cols.append(Column(f"residual_{name}", unit, f"residual external wrench the motion still needs: {what}",
                           sol.residual[:, k], group="residual"))
    moments = anatomical_moments(sol.joint_torques)
    for j, hinge in enumerate(HINGES):
        what = f"net {hinge.joint.replace('_', ' ')} moment, positive in {hinge.moment} (= {hinge.sign:+g} x the +Z torque)"
        cols.append(Column(hinge.moment_column, "N m", what, moments[:, j], group=_moment_group(j)))
    muscles = getattr(sol.model, "muscles", None)
    names = muscle_columns(muscles)
    if len(names) != sol.muscle_forces.shape[1]:
        where = getattr(muscles, "path", "the paper's muscle set")
        raise JumperError(f"{where}: {len(names)} muscles, the solution has {sol.muscle_forces.shape[1]} muscle forces")
    for k, name in enumerate(names):
        cols.append(Column(name, "N", f"{name[:-6].replace('_', ' ')} force of the leg whose muscles were solved "
                           "(the supporting leg)", sol.muscle_forces[:, k], group="muscles"))
    for k, name in enumerate(LEG_REACTIONS):
        joint, axis = name.split("_")
        cols.append(Column(f"support_{name}_reaction", "N", f"supporting-leg {joint} reaction, world {axis.upper()}, "
                           "of the proximal on the distal segment, muscles included", sol.joint_reactions[:, k],
                           group="joint_reactions"))
    filled = sol.extra.get("gap_filled")  # recordings: frames where a marker gap was filled by interpolation
    if filled is not None:
        cols.append(Column("gap_filled", "1", "true where a mapped marker's gap was filled by cubic interpolation "
                           "(the frame's base points rest partly on interpolated markers)",
                           np.asarray(filled, dtype=bool), "flag"))
    pelvis = sol.extra.get("residual_pelvis")  # recordings: the residual wrench reported on the pelvis
    if pelvis is not None:
        for k, (name, unit, what) in enumerate((("x", "N", "force X"), ("y", "N", "force Y"),
                                                ("moment", "N m", "moment about +Z at the lumbar joint"))):
            cols.append(Column(f"residual_pelvis_{name}", unit, f"residual external wrench on the pelvis: {what}",
                               np.asarray(pelvis)[:, k], group="residual"))
    for side in SIDES if "muscle_leg" in sol.extra else ():  # recordings: each leg's muscles (both in double support)
        for k, name in enumerate(names):
            cols.append(Column(f"{side}_{name}", "N", f"{side} leg's {name[:-6].replace('_', ' ')} force (NaN where "
                               "that leg's muscles were not solved)", leg_values(sol, side, "muscle_forces", k),
                               group=f"{side}_muscles"))
    if sol.reserve_torques is not None:  # only with reserve_weight
        legs = leg_conventions()
        reserve = np.asarray(sol.reserve_torques, dtype=float) * np.array([h.sign for h in legs])
        for k, hinge in enumerate(legs):
            joint = hinge.joint.split("_", 1)[1]
            cols.append(Column(f"support_{joint}_{hinge.moment.replace(' ', '_')}_reserve_moment", "N m",
                               f"supporting-leg {joint} reserve moment, positive in {hinge.moment}", reserve[:, k],
                               group="reserve_moments"))
    return cols


def result_columns(sol) -> dict[str, np.ndarray]:
    """Flat table of a solution: name -> (N,) array, the layout of ``results.csv`` (support and status as codes).

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution to lay out (:func:`result_table`).
    """
    return {c.name: c.values for c in result_table(sol)}


def _quoted(text: str) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="").writerow([text, ""])  # two fields: an empty text is not written as ""
    return buffer.getvalue()[:-1]


def _csv_fields(column: Column, rows: slice, cache: dict) -> list[str]:
    """CSV text of ``rows`` of one column: numbers to 9 digits (empty where NaN), labels quoted, true/false."""
    values = column.values[rows]
    if column.kind == "flag":
        return ["true" if v else "false" for v in values.tolist()]
    if column.kind in ("support", "status"):
        codes = np.unique(values)  # each label quoted once per block
        text = labels(codes, Support if column.kind == "support" else Status).tolist()
        quoted = {code: _quoted(label) for code, label in zip(codes.tolist(), text, strict=True)}
        return [quoted[v] for v in values.tolist()]
    return number_fields(values, FORMAT, cache)


def _sto_table(sol, cols: list[Column]) -> list[Column]:
    """Return the columns of results.sto (module docstring) from the CSV's ``cols``, in the file's order.

    The CSV's columns (support and status as codes), the ``valid_<group>`` flags after the first five (their
    ``values`` empty: the writer computes them a block at a time) and the +Z hinge torques ``<coordinate>_moment``
    last, with NaN where not computed (the writer writes a group as 0 where its flag is 0).
    """
    coordinates = opensim_coordinate_names(sol.model)[3:]  # the hinges' coordinates, paper order
    cols = cols + [Column(f"{name}_moment", "N m", f"{hinge.joint.replace('_', ' ')} torque about +Z of the parent "
                          f"on the child (OpenSim inverse-dynamics sign and name; = {hinge.sign:+g} x "
                          f"{hinge.moment_column})", sol.joint_torques[:, j], group=_moment_group(j))
                   for j, (name, hinge) in enumerate(zip(coordinates, HINGES, strict=True))]
    groups = list(dict.fromkeys(c.group for c in cols if c.group is not None))
    flags = [Column(f"valid_{g}", "1", f"1 where every column of the group '{g}' is computed; 0: the group is "
                    "written as 0", np.zeros(0), "flag", g) for g in groups]
    return cols[:5] + flags + cols[5:]


def _sto_plan(sol, cols: list[Column]) -> list[tuple[str, int | str]]:
    """Return how each column of :func:`_sto_table` gets its text from the CSV's columns ``cols``.

    ("csv", i): CSV column i's text; ("negated", i): that of -column i, a hinge torque whose moment is its negative
    ("-" before x's text, "--" then taken out: printf writes the sign, then the digits of |x|, for 0, -0 and inf
    too); ("code", i): a code or flag as a number; ("valid", group). A non-finite value outside the groups
    (OpenSim's Storage stops reading there) is refused with its frame and column.
    """
    index = {c.name: i for i, c in enumerate(cols)}
    moments = {f"{name}_moment": (index[hinge.moment_column], hinge.sign) for name, hinge in
               zip(opensim_coordinate_names(sol.model)[3:], HINGES, strict=True)}
    plan: list[tuple[str, int | str]] = []
    for c in _sto_table(sol, cols):
        if c.name in index and c.kind != "number":
            plan.append(("code", index[c.name]))
        elif c.name in index:
            if c.group is None and not np.isfinite(np.asarray(c.values, dtype=float)).all():
                k = int(np.argmax(~np.isfinite(np.asarray(c.values, dtype=float))))
                raise JumperError(f"frame {k}: column {c.name!r} is not finite; results.sto cannot hold it")
            plan.append(("csv", index[c.name]))
        elif c.name in moments:
            j, sign = moments[c.name]
            plan.append(("csv" if sign > 0 else "negated", j))  # M = s tau: tau's text is M's, sign toggled if s < 0
        else:
            plan.append(("valid", str(c.group)))
    return plan


def _sto_fields(cols, plan, rows: slice, csv: list[list[str]]) -> list[list[str]]:
    """Return the STO text of ``rows`` from the CSV's text ``csv`` of the same rows, one list per column.

    Numbers reuse the CSV's text (a group written "0" where its flag is 0); codes and flags are %.9g of their
    value (support 1 -> "1", true -> "1").
    """
    valid = {}
    for g in dict.fromkeys(c.group for c in cols if c.group is not None):
        valid[g] = np.all([np.isfinite(np.asarray(c.values[rows], dtype=float)) for c in cols if c.group == g],
                          axis=0)
    out = []
    for how, which in plan:
        if how == "valid":
            out.append(["1" if v else "0" for v in valid[which].tolist()])
            continue
        i = int(which)
        if how == "code":
            values = np.asarray(cols[i].values[rows])
            text = {v: FORMAT % float(v) for v in np.unique(values).tolist()}
            out.append([text[v] for v in values.tolist()])
            continue
        fields = csv[i] if how == "csv" else list(map("-".__add__, csv[i]))  # "--" is taken out of the line later
        group = cols[i].group
        if group is not None and not valid[group].all():  # the group written 0 where its flag is 0
            ok = valid[group]
            fields = [f if v else "0" for f, v in zip(fields, ok.tolist(), strict=True)] if ok.any() else ["0"] * len(ok)
        out.append(fields)
    return out


def _sto_comment(sol) -> str:
    rule = ("not computed: 0 with valid_<group> = 0; moments positive in extension (ankle plantar flexion), "
            "<coordinate>_moment about +Z; SI units (s, N, N m); see results.json")
    return f"{SYNTHETIC_NOTE}; {rule}" if sol.synthetic else rule


def _write_tables(sol, csv_path: Path | None, sto_path: Path | None) -> None:
    """Write results.csv and / or results.sto from one formatting of each number, ``_BLOCK`` rows at a time.

    Each distinct block of numbers is formatted once (:func:`jumper.recordings.writers.number_fields`) for both
    files: the STO's numbers are the CSV's text ("0" where the group is not computed), its torques the moments'.
    """
    cols = result_table(sol)
    plan, names = (_sto_plan(sol, cols), [c.name for c in _sto_table(sol, cols)]) if sto_path is not None else ([], [])
    with contextlib.ExitStack() as files:
        csv_fh = files.enter_context(atomic_open(csv_path, newline="")) if csv_path is not None else None
        sto_fh = files.enter_context(atomic_open(sto_path)) if sto_path is not None else None
        if csv_fh is not None:
            csv_fh.write(",".join(c.name for c in cols) + "\n")
        if sto_fh is not None and sto_path is not None:  # the header of writers.write_storage (version 1)
            sto_fh.write(f"{sto_path.stem}\nversion=1\nnRows={sol.n_frames}\nnColumns={len(names)}\ninDegrees=no\n"
                         f"comment={_sto_comment(sol)}\nendheader\n" + "\t".join(names) + "\n")
        for start in range(0, sol.n_frames, _BLOCK):
            rows, cache = slice(start, min(start + _BLOCK, sol.n_frames)), dict[tuple, list]()
            fields = [_csv_fields(c, rows, cache) if csv_fh is not None or c.kind == "number" else [] for c in cols]
            if csv_fh is not None:
                csv_fh.write("\n".join(map(",".join, zip(*fields, strict=True))) + "\n")
            if sto_fh is not None:  # a negated field "-" + "-x" is x: printf writes the sign, then the digits of |x|
                text = "\n".join(map("\t".join, zip(*_sto_fields(cols, plan, rows, fields), strict=True)))
                sto_fh.write(text.replace("\t--", "\t") + "\n")
    if csv_path is not None:
        write_text(csv_path.with_suffix(".json"), json.dumps(_metadata(sol, cols, csv_path.name,
                                                                       csv_path.with_suffix(".sto").name), indent=2)
                   + "\n")


def write_results_csv(sol, path) -> Path:
    """Write :func:`result_table` to a CSV file and its sidecar ``<stem>.json`` beside it, each atomically.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution to write.
    path : path
        The CSV file: one header line, one line per frame; the sidecar (:func:`write_results_metadata`) says
        whether the motion is synthetic (and so does the ``synthetic`` column of every row).

    Returns
    -------
    pathlib.Path
        The CSV file.
    """
    _write_tables(sol, Path(path), None)
    return Path(path)


def write_results_sto(sol, path) -> Path:
    """Write the results as an OpenSim storage file (.sto, version 1, tab-separated, numbers only), atomically.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution to write.
    path : path
        The .sto file: the CSV's columns with support and status as codes, ``synthetic`` and ``solved`` as 1 / 0,
        the ``valid_<group>`` flags, and the +Z hinge torques ``<coordinate>_moment`` (module docstring). The header
        comment starts with SYNTHETIC for synthetic motions.
    """
    _write_tables(sol, None, Path(path))
    return Path(path)


def write_results_tables(sol, csv_path, sto_path) -> tuple[Path, Path]:
    """Write results.csv (with its sidecar) and results.sto in one pass: each number formatted once for both.

    The files of :func:`write_results_csv` and :func:`write_results_sto`, byte for byte, for about the cost of
    the CSV alone; a value the STO cannot hold is refused before either file is written.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution to write.
    csv_path : path
        The CSV file (its sidecar ``<stem>.json`` goes beside it).
    sto_path : path
        The .sto file.
    """
    _write_tables(sol, Path(csv_path), Path(sto_path))
    return Path(csv_path), Path(sto_path)


def _file_facts(path) -> dict:
    if path is None:
        return {"path": None, "sha256": None}
    path = Path(path)
    digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
    return {"path": str(path), "sha256": digest}


def results_metadata(sol, table: str = "results.csv", storage: str = "results.sto") -> dict:
    """Return the sidecar's content: provenance, vocabularies, sign convention and every column with its unit.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution the tables are written from.
    table : str
        File name of the CSV the sidecar describes.
    storage : str
        File name of the STO written beside it (if any).
    """
    return _metadata(sol, result_table(sol), table, storage)


def _metadata(sol, cols: list[Column], table: str, storage: str) -> dict:
    """:func:`results_metadata` of the columns ``cols`` of :func:`result_table` (built once by the writer)."""
    model = sol.model
    muscles = getattr(model, "muscles", None)
    return {
        "format": "jumper results 1",
        "table": table,
        "synthetic": bool(sol.synthetic),
        "label": SYNTHETIC_NOTE if sol.synthetic else "not synthetic",
        "jumper_version": _version(),
        "model_file": _file_facts(getattr(model, "urdf_path", None)),
        "muscle_file": _file_facts(getattr(muscles, "path", None)),
        "frames": int(sol.n_frames),
        "missing_values": "an empty field in the CSV (not computed in that frame; status says why); in the STO, "
                          "0 with valid_<group> = 0",
        "sign_convention": {
            "rule": RULE,
            "world": "X forward (the subject faces +X), Y up, moments about +Z (to the subject's right)",
            "hinges": [{"joint": h.joint, "positive_angle": h.angle, "positive_moment": h.moment, "sign": h.sign,
                        "column": h.moment_column} for h in HINGES],
        },
        "vocabularies": {
            "support": [{"code": int(s), "label": s.label} for s in Support],
            "status": [{"code": int(s), "label": s.label, "solved": s.solved} for s in Status],
        },
        "columns": [_describe(c) for c in cols],
        "storage": {"file": storage, "columns": [_describe(c, codes=True) for c in _sto_table(sol, cols)]},
    }


def _describe(column: Column, codes: bool = False) -> dict:
    kind = {"number": "number", "flag": "boolean"}.get(column.kind, "code" if codes else "label")
    unit = "1" if kind in ("code", "boolean") and codes else column.unit
    return {"name": column.name, "unit": unit, "type": kind, "description": column.description}


def write_results_metadata(sol, path) -> Path:
    """Write the sidecar JSON (:func:`results_metadata`) of the tables beside it, atomically.

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The solution the tables are written from.
    path : path
        The JSON file, e.g. ``results.json``; it describes ``<stem>.csv`` and ``<stem>.sto`` of the same folder.
    """
    path = Path(path)
    meta = results_metadata(sol, path.with_suffix(".csv").name, path.with_suffix(".sto").name)
    return write_text(path, json.dumps(meta, indent=2) + "\n")
