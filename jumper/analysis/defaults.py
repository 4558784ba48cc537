"""The model ``jumper analyze`` runs on: which accuracy steps of issue 15 are on by default, and applying them.

Each step is switchable, and the rule is measured, not assumed (docs/validation.md, ``scripts/validate.py``: the
shared trials with plates, each figure cross-validated or on frames the step never saw):

* **static scaling** (:data:`STATIC_SCALING`, on): when the mapping names a static trial and the subject is given
  by mass (no ``--model``), every segment length comes from that trial
  (:func:`jumper.recordings.static_scaling.scale_from_static`) instead of de Leva by height. It changes no
  ground-reaction figure: the one shared mapping with a static trial (the treadmill run) measured 0.127 / 0.065 /
  0.209 BW (stance vertical, horizontal, flight) either way, because the whole-body force needs only the mass
  fractions (de Leva's in both) and the centres of mass relative to the markers (xi_C is rescaled to the measured
  segment lengths, :func:`jumper.recordings.base_points.base_points_to_p`). What it changes is what the force does
  not see: the moments of inertia and the muscle geometry, which follow the subject's lengths. Not worse on the
  measured data, closer to the subject: on.
* **flight-phase calibration** (:data:`CALIBRATION`, off): fit masses and centres of mass to the trial's own
  flights (at least :data:`MIN_FLIGHTS`). Of the shared trials only the sprint and the treadmill run have two
  flights (each drop jump has one). Leave-one-phase-out there, the held-out flights improve (mean 0.293 -> 0.170
  BW: sprint 0.378 -> 0.224, run 0.209 -> 0.117) but the held-out stances, what the analysis is for without
  plates, get worse on the sprint (vertical 0.284 -> 0.308, horizontal 0.230 -> 0.293 BW) and the mean horizontal
  RMSE rises 0.147 -> 0.179 BW (the run: vertical 0.127 -> 0.087, horizontal 0.065 -> 0.066). Worse on measured
  data: off. On (``--calibrate``), the summary reports each flight's residual predicted by a fit that left that
  flight out.
* **smoothing**: the paper's 10 Hz Butterworth stays (docs/smoothing.md: the lowest mean stance vertical RMSE).

``--paper`` is the paper's settings: de Leva by height, 10 Hz, no calibration.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumper.analysis.calibration import calibrate
from jumper.analysis.calibration_cv import cross_validate
from jumper.analysis.calibration_trials import load_calibration_trial
from jumper.analysis.quality import Subject
from jumper.analysis.subject_model import subject_model
from jumper.errors import JumperError
from jumper.model.deleva import write_scaled_muscles
from jumper.model.loading import JumperModel, load_model
from jumper.model.urdf_writer import write_urdf
from jumper.recordings.mapping import read_mapping
from jumper.recordings.static_scaling import scale_from_static
from jumper.recordings.writers import write_text

STATIC_SCALING = True
"""Static scaling is on by default where the mapping names a static trial (module docstring's measurement)."""
CALIBRATION = False
"""Flight-phase calibration is off by default (module docstring's measurement)."""
MIN_FLIGHTS = 2
"""Flights a trial needs before its flight-phase calibration is run (one flight has nothing to cross-validate on)."""
PAPER = {"static_scaling": False, "calibration": False, "cutoff": 10.0, "smoothing": "butterworth"}
"""The paper's settings (``--paper``): de Leva by height, the 10 Hz Butterworth, no calibration."""


@dataclass
class PreparedModel:
    """The model an analysis runs on and what was done to get it.

    Attributes
    ----------
    model : JumperModel
    subject : Subject
        Its provenance for the quality report.
    applied : list of str
        One line per step: applied or not, and why (the summary's "defaults" lines).
    cross_validated : dict or None
        With calibration: {"flights": [(first frame, last frame, before, after) per flight [BW]], "before", "after":
        mean |F| over the held-out flights [BW]}, each flight predicted by a fit that left it (and 0.05 s around it)
        out.
    files : list of pathlib.Path
        Model files written into the output folder.
    """

    model: JumperModel
    subject: Subject
    applied: list = field(default_factory=list)
    cross_validated: dict | None = None
    files: list = field(default_factory=list)


def static_trial(markers_path, mapping_path) -> Path | None:
    """Return the static trial the mapping names (beside the markers), or None.

    Parameters
    ----------
    markers_path : path
        The recording (a static trial is looked for in its folder).
    mapping_path : path or None
        The marker mapping.
    """
    if mapping_path is None or Path(markers_path).suffix.lower() == ".csv":
        return None
    name = read_mapping(mapping_path).get("static")
    return None if not name else Path(markers_path).parent / name


def static_scaled(markers_path, mapping_path, mass, sex, folder) -> PreparedModel:
    """Scale from the mapping's static trial: write ``subject.urdf`` (and its muscles) into ``folder``.

    Parameters
    ----------
    markers_path, mapping_path : path
        The recording and its mapping (which names the static trial).
    mass : float
        Body mass [kg].
    sex : str
        "male" or "female".
    folder : pathlib.Path
        The output folder.
    """
    static = static_trial(markers_path, mapping_path)
    if static is None:
        raise JumperError(f"{mapping_path}: names no static trial ([static] file = ...)")
    scaled = scale_from_static(static, mapping_path, float(mass), sex)
    path = write_urdf(scaled, Path(folder) / "subject.urdf")
    muscles = write_scaled_muscles(scaled, path)
    jm = load_model(path)
    subject = Subject.of_model(jm, static_source(static, mass))
    return PreparedModel(jm, subject, [static_scaling_applied(static)], files=[path] + ([muscles] if muscles else []))


def static_source(static: Path, mass) -> str:
    """Return where a statically scaled subject's body came from (the quality report's subject line)."""
    return f"static scaling from {static.name} (jumper model scale --static), {mass:g} kg"


def static_scaling_applied(static: Path) -> str:
    """Return the summary line of a static scaling applied from the trial ``static``."""
    return f"static scaling: applied, segment lengths from {static.name}"


def flight_calibrated(prepared: PreparedModel, markers_path, mapping_path, forces_path, cutoff, folder,
                      smoothing="butterworth", record=True) -> PreparedModel:
    """Calibrate ``prepared.model`` on the trial's flights; cross-validate; write it as ``subject.urdf``.

    The calibrated model replaces ``subject.urdf`` and its ``subject_muscles.toml`` (the same muscle geometry: no
    length changes) in ``folder``; ``subject_anthropometry.toml``, the record of the fit, is written when ``record``.
    A trial with fewer than :data:`MIN_FLIGHTS` flights keeps its model (said in ``applied``).

    Parameters
    ----------
    prepared : PreparedModel
        The model so far.
    markers_path, mapping_path, forces_path : path
        The recording, its mapping and plates (None: flights from the feet's kinematics).
    cutoff : float
        Butterworth cut-off [Hz].
    folder : pathlib.Path
        The output folder.
    smoothing : str
        A linear smoothing (the calibration's regressor needs one).
    record : bool
        Keep the calibration's record (``subject_anthropometry.toml``) in ``folder``.
    """
    if isinstance(cutoff, str) or smoothing != "butterworth":
        prepared.applied.append("flight calibration: not applied (it needs a fixed Butterworth cut-off)")
        return prepared
    trial = load_calibration_trial(prepared.model, markers_path, mapping_path, forces_path, cutoff=cutoff)
    flights = [frames for kind, frames in trial.phases() if kind == "flight"]
    if len(flights) < MIN_FLIGHTS:
        prepared.applied.append(f"flight calibration: not applied ({len(flights)} flight(s) in the trial, "
                                f"{MIN_FLIGHTS} needed)")
        return prepared
    cal = calibrate(prepared.model, [trial])
    cv = cross_validate(prepared.model, [trial])
    per = []
    for h in cv.held_out:
        if h.kind != "flight":
            continue
        before, after = (float(np.linalg.norm(x[:, :2], axis=1).mean() / prepared.model.weight)
                         for x in (h.before, h.after))
        per.append((int(h.frames[0]), int(h.frames[-1]), before, after))
    path = Path(folder) / "subject.urdf"
    files = []
    with tempfile.TemporaryDirectory(prefix="jumper-calibrated-") as scratch:
        for written in cal.write(Path(scratch) / path.name, prepared.model):
            if record or not written.name.endswith("_anthropometry.toml"):
                files.append(write_text(path.parent / written.name, written.read_text(encoding="utf-8")))
    jm = load_model(path)
    summary = cv.summary()[trial.name]
    text = (f"flight calibration: applied ({len(flights)} flights, {trial.source}); cross-validated mean flight "
            f"residual {summary['before']['flight']:.3f} -> {summary['after']['flight']:.3f} BW (each flight from a fit "
            f"that left it out)")
    subject = Subject.of_model(jm, f"{prepared.subject.source}; then calibrated on the trial's flights")
    return PreparedModel(jm, subject, prepared.applied + [text],
                         {"flights": per, "before": summary["before"]["flight"], "after": summary["after"]["flight"]},
                         prepared.files + files)


def settings(*, paper=False, static_scaling=None, calibration=None, cutoff=10.0, smoothing="butterworth") -> dict:
    """Return the steps to run, {"static_scaling", "calibration", "cutoff", "smoothing"}; None takes the default.

    Parameters
    ----------
    paper : bool
        The paper's settings (:data:`PAPER`); a cut-off, smoothing or calibration that contradicts them is refused.
    static_scaling : bool or None
        Segment lengths from the mapping's static trial (None: :data:`STATIC_SCALING`).
    calibration : bool or None
        Flight-phase calibration (None: :data:`CALIBRATION`).
    cutoff : float or str
        Butterworth cut-off [Hz] or "auto".
    smoothing : str
        A name of :data:`jumper.analysis.coordinates.SMOOTHINGS`.
    """
    if paper:
        clash = [flag for flag, bad in (("--calibrate", calibration), ("--cutoff", cutoff != PAPER["cutoff"]),
                                         ("--smoothing", smoothing != PAPER["smoothing"])) if bad]
        if clash:
            raise JumperError(f"--paper fixes the paper's settings (de Leva by height, 10 Hz Butterworth, no "
                              f"calibration): drop {', '.join(clash)}")
        return dict(PAPER)
    return {"static_scaling": STATIC_SCALING if static_scaling is None else bool(static_scaling),
            "calibration": CALIBRATION if calibration is None else bool(calibration),
            "cutoff": cutoff, "smoothing": smoothing}


def prepare_model(markers_path, mapping_path, forces_path, steps: dict, folder, *, mass=None, height=None,
                  sex="male", model=None, synthetic=False, kept=True, paper=False, calibration_asked=None,
                  record=True) -> PreparedModel:
    """Return the model to analyse a recording with, every step of ``steps`` applied or declined with its reason.

    Parameters
    ----------
    markers_path, mapping_path, forces_path : path or None
        The recording, its mapping and plates.
    steps : dict
        From :func:`settings`.
    folder : pathlib.Path
        Where model files are written (the output folder, or a temporary one when ``kept`` is False).
    mass, height : float or None
        Subject mass [kg] and height [m].
    sex : str
        "male" or "female".
    model : path, JumperModel or None
        The subject's own model.
    synthetic : bool
        The input is a SYNTHETIC base-point file.
    kept : bool
        False when ``folder`` is temporary.
    paper : bool
        The steps are the paper's (named as the reason).
    calibration_asked : bool or None
        What the caller asked for the calibration (None: the default; names the reason when it is off).
    record : bool
        Keep the calibration's record (``subject_anthropometry.toml``).
    """
    static = static_trial(markers_path, mapping_path)
    declined = static_scaling_declined(static, steps, model is not None, mass is not None, paper)
    if declined is None:
        prepared = static_scaled(markers_path, mapping_path, mass, sex, folder)
    else:
        jm, subject = subject_model(Path(markers_path), mass, height, sex, model, Path(folder), kept=kept,
                                    synthetic=synthetic)
        prepared = PreparedModel(jm, subject, [declined])
    if not steps["calibration"]:
        prepared.applied.append(calibration_declined(paper, calibration_asked))
    elif mapping_path is None:
        prepared.applied.append("flight calibration: not applied (it reads markers through a --mapping)")
    else:
        prepared = flight_calibrated(prepared, markers_path, mapping_path, forces_path, steps["cutoff"], folder,
                                     steps["smoothing"], record=record)
    prepared.applied.append(smoothing_line(steps))
    return prepared


def static_scaling_declined(static, steps: dict, model_given: bool, mass_given: bool, paper: bool = False):
    """Return the summary line of a static scaling not applied, with its reason; None when it applies.

    Parameters
    ----------
    static : pathlib.Path or None
        The mapping's static trial (:func:`static_trial`).
    steps : dict
        From :func:`settings`.
    model_given, mass_given : bool
        The subject's own model was given; a mass was given.
    paper : bool
        The steps are the paper's.
    """
    if static is not None and steps["static_scaling"] and not model_given and mass_given:
        return None
    reason = ("the mapping names no static trial" if static is None else
              ("--paper" if paper else "--no-static-scaling") if not steps["static_scaling"]
              else "--model given" if model_given else "no --mass")
    return f"static scaling: not applied ({reason})"


def calibration_declined(paper: bool = False, calibration_asked=None) -> str:
    """Return the summary line of a flight calibration not run, with its reason (``paper``, or what was asked)."""
    reason = ("--paper" if paper else "--no-calibration" if calibration_asked is False else
              "off by default: it made the held-out stances worse on the shared trials (docs/validation.md); "
              "--calibrate turns it on")
    return f"flight calibration: not applied ({reason})"


def smoothing_line(steps: dict) -> str:
    """Return the summary line of the smoothing ``steps`` (from :func:`settings`) ask for, naming the paper's."""
    is_paper = steps["cutoff"] == PAPER["cutoff"] and steps["smoothing"] == PAPER["smoothing"]
    return f"smoothing: {steps['smoothing']}, cut-off {steps['cutoff']} Hz" + (" (the paper's)" if is_paper else "")
