"""One trial of a batch as data: its model (loaded once per process), its analysis, its figures and fingerprint.

Running many trials on Dask and writing their files is :mod:`jumper.output.batch` (files are written above the
analysis layer); this module holds what that needs below it, and the results it returns (:class:`TrialResult`,
:class:`BatchResult`), which check themselves.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from jumper.analysis.defaults import (
    calibration_declined,
    settings,
    smoothing_line,
    static_scaling_applied,
    static_scaling_declined,
    static_source,
    static_trial,
)
from jumper.analysis.manifest import Trial
from jumper.analysis.quality import Subject
from jumper.analysis.recording import RecordingAnalysis, analyze_recording
from jumper.analysis.solution import InverseDynamicsSolution
from jumper.model.loading import JumperModel, load_model
from jumper.model.muscle_set import find_muscle_file
from jumper.model.vocabulary import Status, Support
from jumper.recordings.mapping import read_mapping

PACKAGE = Path(__file__).resolve().parents[1]
"""The jumper package folder, whose sources :func:`code_digest` fingerprints."""


@functools.lru_cache(maxsize=16)
def _load(path: str, size: int, mtime_ns: int) -> JumperModel:
    return load_model(path)


def trial_model(path) -> JumperModel:
    """Load the model URDF ``path`` once per process: later calls with the same unchanged file return that model.

    Parameters
    ----------
    path : str or pathlib.Path
        A conforming URDF; a change of its size or modification time (or its muscle file's) loads it again.
    """
    path = Path(path).resolve()
    muscles = find_muscle_file(path)
    stats = [path.stat()] + ([muscles.stat()] if muscles else [])
    return _load(str(path), sum(s.st_size for s in stats), max(s.st_mtime_ns for s in stats))


def analyze_trial(trial: Trial, model_path) -> RecordingAnalysis:
    """Analyse one manifest trial (:func:`~jumper.analysis.recording.analyze_recording`) on its model.

    Parameters
    ----------
    trial : Trial
        From :func:`jumper.analysis.manifest.read_manifest`.
    model_path : str or pathlib.Path
        The trial's URDF (its own ``model``, or the scaled subject the batch wrote).
    """
    options = dict(trial.options)
    cutoff, smoothing, reserve = options.pop("cutoff"), options.pop("smoothing"), options.pop("reserve_weight")
    model = trial_model(model_path)
    subject, applied = trial_subject(trial, model)
    analysis = analyze_recording(model, trial.markers, trial.mapping, trial.forces, cutoff, reserve_weight=reserve,
                                 smoothing=smoothing, subject=subject, **options)
    analysis.defaults = applied
    return analysis


def trial_subject(trial: Trial, model: JumperModel) -> tuple[Subject, list[str]]:
    """Who a trial's subject is and the default steps applied or declined, as ``jumper analyze`` states them.

    The batch scales one model per body (:func:`jumper.output.batch.scaled_models`, the rule of
    :func:`jumper.analysis.defaults.prepare_model`); the flight calibration stays off (its default) and the
    smoothing is the trial's.

    Parameters
    ----------
    trial : Trial
        From :func:`jumper.analysis.manifest.read_manifest`.
    model : JumperModel
        The model the trial runs on.
    """
    steps = settings(cutoff=trial.options["cutoff"], smoothing=trial.options["smoothing"])
    static = static_trial(trial.markers, trial.mapping)
    declined = static_scaling_declined(static, steps, trial.model is not None, trial.mass is not None)
    if declined is None:
        assert static is not None  # static_scaling_declined applies the scaling only with a static trial
        subject, first = Subject.of_model(model, static_source(static, trial.mass)), static_scaling_applied(static)
    elif trial.model is not None:
        subject, first = Subject.of_model(model, "the model file's links (the manifest's model)"), declined
    else:
        subject, first = Subject.of_model(model, f"mass/height of the manifest, de Leva (1996) scaling "
                                                 f"({trial.sex})", trial.height), declined
    return subject, [first, calibration_declined(), smoothing_line(steps)]


def inputs(trial: Trial, model_path) -> list[list]:
    """Every file the trial's results depend on, as [role, path, size, mtime_ns] (size and time None if absent).

    Parameters
    ----------
    trial : Trial
        The trial.
    model_path : str or pathlib.Path
        Its URDF; the muscle file beside it and the mapping's static trial are listed too.
    """
    model_path = Path(model_path).resolve()
    files = {"markers": trial.markers, "forces": trial.forces, "mapping": trial.mapping, "model": model_path,
             "muscles": model_path.with_name(model_path.stem + "_muscles.toml")}
    if trial.mapping is not None:
        static = read_mapping(trial.mapping).get("static")
        if static:
            files["static"] = trial.markers.parent / static
    out = []
    for role, path in files.items():
        if path is None:
            continue
        stat = path.stat() if path.is_file() else None
        out.append([role, str(path), stat.st_size if stat else None, stat.st_mtime_ns if stat else None])
    return out


def code_digest() -> str:
    """SHA-256 (hex, 16 digits) of jumper's version and of every ``.py`` file of the package: a new code, new results."""
    try:
        text = version("jumper")
    except PackageNotFoundError:  # a source tree that was never installed
        text = "source"
    digest = hashlib.sha256(text.encode())
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def solution_digest(sol: InverseDynamicsSolution) -> str:
    """SHA-256 (hex, 16 digits) of the bytes of every per-frame array of a solution: equal digests, equal results."""
    digest = hashlib.sha256()
    arrays = [(name, value) for name, value in vars(sol).items() if isinstance(value, np.ndarray)]
    for name, value in sorted(arrays, key=lambda item: item[0]):
        digest.update(name.encode() + b"\0" + np.ascontiguousarray(value).tobytes())
    return digest.hexdigest()[:16]


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if len(x) else float("nan")


def trial_figures(analysis: RecordingAnalysis) -> dict:
    """Return the summary figures of one analysis: one row of the batch's table (``trials.csv``).

    Keys: frames, rate [Hz], the frames of each support (flight, right, left, double) and its source, the frames of
    each unsolved status and ``flagged`` (all frames not OK or FLIGHT), estimated base points, the largest hinge
    opening [mm], the self-checks of :meth:`InverseDynamicsSolution.check` (contact base residual [N], muscle
    torque balance [N m]), the RMS residual force |(R_x, R_y)| [N] of the flight and of the double-support frames
    (what the motion would still need from outside: 0 for consistent data), synthetic, and ``digest``
    (:func:`solution_digest`).

    Parameters
    ----------
    analysis : RecordingAnalysis
        The trial's analysis.
    """
    sol = analysis.solution
    t = sol.time if sol.time is not None else np.arange(sol.n_frames, dtype=float)
    figures: dict = {"frames": sol.n_frames, "rate_hz": float(1 / np.diff(t).mean()) if len(t) > 1 else float("nan")}
    figures.update({s.label: int((sol.support == s).sum()) for s in Support})
    figures["support_source"] = analysis.schedule_source
    unsolved = [s for s in Status if not s.solved]
    figures.update({s.label.split(":")[0].replace(" ", "_"): int((sol.status == s).sum()) for s in unsolved})
    figures["flagged"] = int((~sol.solved()).sum())
    figures["estimated_points"] = len(analysis.estimated_points)
    figures["hinge_opening_mm"] = float(sol.constraint_violation.max() * 1e3) if sol.n_frames else float("nan")
    check = sol.check()
    figures["contact_base_residual_n"] = check["contact_base_residual"]
    figures["muscle_torque_balance_nm"] = check["muscle_torque_balance"]
    force = np.hypot(sol.residual[:, 0], sol.residual[:, 1])
    figures["flight_residual_rms_n"] = _rms(force[sol.support == Support.FLIGHT])
    figures["double_residual_rms_n"] = _rms(force[sol.support == Support.DOUBLE])
    figures["synthetic"] = bool(analysis.synthetic)
    figures["digest"] = solution_digest(sol)
    return figures


@dataclass
class TrialResult:
    """What became of one trial.

    Attributes
    ----------
    name, subject : str
    status : str
        "ok" or "failed".
    reused : bool
        The outputs of an earlier run were complete and up to date: nothing was computed.
    error : str
        Why it failed ("" when ok).
    seconds : float
        Wall time of the analysis and its files [s] (of the run that made them, when reused).
    figures : dict
        :func:`trial_figures` (empty when failed).
    folder : pathlib.Path
        Its output folder.
    """

    name: str
    subject: str
    status: str
    reused: bool = False
    error: str = ""
    seconds: float = float("nan")
    figures: dict = field(default_factory=dict)
    folder: Path = Path()

    @property
    def ok(self) -> bool:
        """True when the trial's outputs are complete."""
        return self.status == "ok"


@dataclass
class BatchResult:
    """Every trial of a batch and the files of the whole batch.

    Attributes
    ----------
    trials : list of TrialResult
        In manifest order.
    out_dir : pathlib.Path
    table : pathlib.Path
        ``trials.csv``: one row per trial.
    group_curves : pathlib.Path or None
        ``group_curves.csv`` (None when no trial has a complete contact).
    figures : list of pathlib.Path
        The group-curve figures, one per subject.
    """

    trials: list[TrialResult]
    out_dir: Path
    table: Path
    group_curves: Path | None = None
    figures: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every trial's outputs are complete."""
        return all(t.ok for t in self.trials)

    def failed(self) -> dict[str, str]:
        """Failed trials: name -> error text."""
        return {t.name: t.error for t in self.trials if not t.ok}

    def check(self) -> dict:
        """Return the counts of the trials (``trials``, ``ran``, ``reused``, ``failed``) and ``ok``; raises nothing."""
        return {"trials": len(self.trials), "ran": sum(not t.reused for t in self.trials if t.ok),
                "reused": sum(t.reused for t in self.trials), "failed": len(self.failed()), "ok": self.ok}
