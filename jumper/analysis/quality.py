"""The quality report of one recording's analysis: what went in, how consistent the result is, what to distrust.

Per trial (:class:`QualityReport`, built by :func:`quality_report`):

* **provenance**: the marker, force, mapping and model files with their SHA-256, the subject's mass and height and
  where they came from (:class:`Subject`), the cut-off, smoothing and torque mode, the versions of jumper,
  Pinocchio and numpy;
* **residuals** per phase (contact: a plate loaded; flight: no plate loaded between two loaded frames): mean and
  peak of the residual force |r_F| [% BW] and moment |r_M| [N m] about the lumbar joint, where r is what the
  markers' kinematics need beyond the plates (:func:`jumper.dynamics.measured.measured_dynamics`), whatever mode the
  torques came from. Hicks et al. (2015, J Biomech Eng 137:020905, "Is my model good enough?") recommend peak
  residual forces below 5 % of the peak external force and RMS residual moments below 1 % of the centre of mass
  height times the peak external force; both are checked;
* **implied mass** from the plates: impulse-momentum over the loaded span, m = int F_y dt / (v_b - v_a + g T)
  (:mod:`jumper.analysis.validation`), and the whole-body balance, the mass that makes the residual
  F_plates - m (a_C - g) smallest over the plates' span (contact and flight frames): m = sum F.(a_C - g) /
  sum |a_C - g|^2. Either one more than 5 % from the model's mass is a warning. Flight frames add the free-fall
  check: the centre of mass must fall at g there, whatever the mass;
* **hinge opening**: the largest gap between a joint as its parent and as its child segment place it (the fit of
  p, Sect. 4.2 of Blajer 2013), with the joint, frame and advice; beyond 20 mm (the 2 cm that Hicks et al. 2015
  accept for bony-landmark marker errors) it is a warning;
* **flags**: frames per support and per status (:class:`~jumper.model.vocabulary.Status`).

The first and last :data:`jumper.analysis.validation.EDGE` seconds are left out of the residual and mass figures
(end effects of the zero-phase filter; those frames are still analysed).
"""

from __future__ import annotations

import hashlib
import math
import platform
from dataclasses import asdict, dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pinocchio as pin

from jumper.analysis.quality_figures import hinge_openings, implied_masses, opening_advice, phase_residual
from jumper.analysis.validation import EDGE
from jumper.model.kinematics import centre_of_mass
from jumper.model.loading import GRAVITY
from jumper.model.names import JOINT_NAMES
from jumper.model.vocabulary import Status, Support

HICKS_FORCE = 0.05
"""Peak residual force / peak external force recommended at most (Hicks et al. 2015)."""
HICKS_MOMENT = 0.01
"""RMS residual moment / (centre-of-mass height x peak external force) recommended at most (Hicks et al. 2015)."""
MASS_TOLERANCE = 0.05
"""Relative difference between an implied mass and the model's beyond which the report warns."""
OPENING_LIMIT = 0.02
"""Hinge opening [m] beyond which the report warns (Hicks et al. 2015: bony-landmark marker errors < 2 cm)."""


def file_digest(path) -> str:
    """SHA-256 (64 hex digits) of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def versions() -> dict:
    """Versions of jumper (``"source"`` when never installed), Pinocchio, numpy and Python."""
    try:
        jumper_version = version("jumper")
    except PackageNotFoundError:
        jumper_version = "source"
    return {"jumper": jumper_version, "pinocchio": pin.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


@dataclass
class Subject:
    """The model an analysis ran on and where its mass and height came from.

    Attributes
    ----------
    mass : float
        Model mass [kg] (the sum of its links').
    height : float or None
        Standing height [m] when given (a model file does not state one).
    source : str
        Where they came from, e.g. "--mass/--height, de Leva (1996) scaling (male)", "model file".
    model_file : str
        The URDF (or a note when it was scaled in a temporary folder and not kept).
    sha256 : str
        SHA-256 of the URDF text.
    muscles_file, muscles_sha256 : str
        The muscle file beside it and its SHA-256 ('' without one).
    """

    mass: float
    height: float | None
    source: str
    model_file: str
    sha256: str
    muscles_file: str = ""
    muscles_sha256: str = ""

    @classmethod
    def of_model(cls, model, source: str = "model file", height: float | None = None) -> Subject:
        """Return the subject of a loaded model: its file, hash and mass; ``source`` and ``height`` as given.

        Parameters
        ----------
        model : JumperModel
            The loaded model (its ``urdf_path`` must still exist).
        source : str
            Where the model came from.
        height : float, optional
            Standing height [m] when known.
        """
        muscles = model.urdf_path.with_name(model.urdf_path.stem + "_muscles.toml")
        return cls(float(model.mass), height, source, str(model.urdf_path), file_digest(model.urdf_path),
                   str(muscles) if muscles.is_file() else "", file_digest(muscles) if muscles.is_file() else "")


@dataclass
class Check:
    """One verdict of the report: a figure against its limit."""

    name: str
    value: float
    limit: float
    passed: bool
    text: str


@dataclass
class QualityReport:
    """Quality of one trial's analysis (module docstring). Forces in body weights (BW) where marked ``_bw``.

    Attributes
    ----------
    trial : str
        The marker file's stem.
    inputs : dict
        Role ("markers", "forces", "mapping") -> {"path", "sha256"}.
    subject : Subject
        The model and the origin of its mass and height.
    settings : dict
        cutoff [Hz], smoothing, torques_from, residual place.
    versions : dict
        Of jumper, Pinocchio, numpy, Python.
    frames : int
        Frames analysed.
    rate : float
        Marker rate [Hz].
    residual : dict
        Phase ("contact", "flight") -> {"frames", "force_mean_bw", "force_peak_bw", "moment_mean", "moment_peak",
        "moment_rms"} [BW, N m]; frames 0 and NaN figures where the phase is absent or not measured.
    peak_external_force : float
        Largest |total plate force| [N] (NaN without plates).
    com_height : float
        Mean centre-of-mass height [m] over the trial (for the moment threshold).
    implied_mass : dict
        "impulse_momentum", "whole_body" [kg] (NaN without plates) and "model" [kg].
    free_fall : float
        Mean vertical centre-of-mass acceleration [m/s^2] in the flight frames (NaN without any).
    hinge : dict
        The largest opening: "opening_mm", "joint", "frame", "time", "advice".
    support_counts, status_counts : dict
        Frames per support label and per status label.
    plates_match : dict
        The :func:`jumper.analysis.consistency.plates_match` figures (lag [s], correlation, checked, reason).
    notes : list of str
        What the readers and the analysis did (cut frames, filled gaps, estimated points, ...).
    """

    trial: str
    inputs: dict
    subject: Subject
    settings: dict
    versions: dict
    frames: int
    rate: float
    residual: dict
    peak_external_force: float
    com_height: float
    implied_mass: dict
    free_fall: float
    hinge: dict
    support_counts: dict
    status_counts: dict
    plates_match: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def check(self) -> list[Check]:
        """Return the report's verdicts, recomputed from its figures.

        Residual force and moment (Hicks et al. 2015), each implied mass against the model's, the largest hinge
        opening. Figures that are NaN (not measured) give no verdict.
        """
        out = []
        G = self.subject.mass * GRAVITY
        peak = self.peak_external_force
        if np.isfinite(peak) and peak > 0:
            worst = max((ph["force_peak_bw"] for ph in self.residual.values() if ph["frames"]), default=float("nan"))
            if np.isfinite(worst):
                ratio = worst * G / peak
                out.append(Check("residual_force", ratio, HICKS_FORCE, ratio <= HICKS_FORCE,
                                 f"peak residual force {worst:.3f} BW = {100 * ratio:.1f} % of the peak external "
                                 f"force ({peak / G:.2f} BW); Hicks et al. (2015) recommend <= "
                                 f"{100 * HICKS_FORCE:.0f} %"))
            rms = max((ph["moment_rms"] for ph in self.residual.values() if ph["frames"]), default=float("nan"))
            if np.isfinite(rms) and np.isfinite(self.com_height):
                ratio = rms / (self.com_height * peak)
                out.append(Check("residual_moment", ratio, HICKS_MOMENT, ratio <= HICKS_MOMENT,
                                 f"RMS residual moment {rms:.1f} N m = {100 * ratio:.2f} % of COM height x peak "
                                 f"external force ({self.com_height:.2f} m x {peak:.0f} N); Hicks et al. (2015) "
                                 f"recommend <= {100 * HICKS_MOMENT:.0f} %"))
        for name, value in self.implied_mass.items():
            if name == "model" or not np.isfinite(value):
                continue
            ratio = value / self.subject.mass - 1.0
            out.append(Check(f"implied_mass_{name}", ratio, MASS_TOLERANCE, abs(ratio) <= MASS_TOLERANCE,
                             f"mass implied by the plates ({name.replace('_', '-')}) {value:.1f} kg vs the model's "
                             f"{self.subject.mass:.1f} kg ({100 * ratio:+.1f} %; warn beyond "
                             f"{100 * MASS_TOLERANCE:.0f} %)"))
        opening = self.hinge.get("opening_mm", float("nan"))
        if np.isfinite(opening):
            out.append(Check("hinge_opening", opening / 1e3, OPENING_LIMIT, opening / 1e3 <= OPENING_LIMIT,
                             f"largest hinge opening {opening:.1f} mm at the {self.hinge['joint']} (frame "
                             f"{self.hinge['frame']}); {self.hinge['advice']}"))
        return out

    @property
    def warnings(self) -> list[str]:
        """The texts of the failed checks."""
        return [c.text for c in self.check() if not c.passed]

    def to_dict(self) -> dict:
        """JSON-ready content (NaN as None), with the checks and warnings: the layout of ``summary.json``."""
        out = asdict(self)
        out["checks"] = [asdict(c) for c in self.check()]
        out["warnings"] = self.warnings
        return _json_ready(out)

    def lines(self) -> list[str]:
        """Return the report as text lines (the quality part of ``summary.txt``)."""
        s = self.subject
        height = f"{s.height:.3f} m" if s.height is not None else "not stated"
        lines = [f"model: {s.model_file} (sha256 {s.sha256[:16]}...)",
                 f"subject: {s.mass:.2f} kg, height {height} ({s.source})"]
        for role, info in self.inputs.items():
            lines.append(f"{role}: {info['path']} (sha256 {info['sha256'][:16]}...)")
        lines.append("settings: " + ", ".join(f"{k} {v}" for k, v in self.settings.items()))
        lines.append("versions: " + ", ".join(f"{k} {v}" for k, v in self.versions.items()))
        for phase, r in self.residual.items():
            if r["frames"]:
                lines.append(f"residual in {phase} ({r['frames']} frames): force mean {100 * r['force_mean_bw']:.1f} "
                             f"% BW, peak {100 * r['force_peak_bw']:.1f} % BW; moment about the lumbar joint mean "
                             f"{r['moment_mean']:.1f} N m, peak {r['moment_peak']:.1f} N m")
            else:
                lines.append(f"residual in {phase}: {r.get('note', 'no frames')}")
        im = self.implied_mass
        lines.append(f"implied mass: impulse-momentum {im['impulse_momentum']:.1f} kg, whole-body balance "
                     f"{im['whole_body']:.1f} kg, model {im['model']:.1f} kg")
        if np.isfinite(self.free_fall):
            lines.append(f"free fall: mean vertical COM acceleration in flight {self.free_fall:.2f} m/s^2 "
                         f"(g = {GRAVITY})")
        if self.plates_match.get("checked"):
            lines.append(f"plates vs markers: best lag {1e3 * self.plates_match['lag']:.0f} ms, r = "
                         f"{self.plates_match['correlation']:.3f}")
        lines.append(f"frames by status: {self.status_counts}")
        lines.extend(f"warning: {w}" for w in self.warnings)
        return lines


COM_BLOCK = 50_000
"""Frames per block of the mean centre-of-mass height (:func:`com_height_sum`): bounded memory, and the same
blocks wherever the sum is taken, so the mean is the same to the last bit."""


def com_height_sum(model, C) -> float:
    """Sum over a block of frames of the centre-of-mass height y_G = sum_i m_i C_i,y / m [m] from C (n, 14, 2) [m].

    The arithmetic of :func:`jumper.model.kinematics.centre_of_mass` (the same C from q, the same reductions), so
    the figure is the same whether C was computed for it or by another pass over the frames.

    Parameters
    ----------
    model : JumperModel
        Gives the segment masses m_i [kg].
    C : array (n, 14, 2)
        Segment centres of mass [m] of the block's frames.
    """
    return float(((C * model.masses[:, None]).sum(1) / model.masses.sum())[:, 1].sum())


def _mean_com_height(model, q, block: int = COM_BLOCK) -> float:
    """Mean height [m] of the centre of mass over the frames of q (N, 16), in blocks of frames (bounded memory)."""
    if len(q) == 0:
        return float("nan")
    total = sum(float(centre_of_mass(model, q[k : k + block])[:, 1].sum()) for k in range(0, len(q), block))
    return total / len(q)


def quality_report(analysis_inputs: dict, sol, model, subject: Subject, *, residual, contact, flight,
                   plates_force=None, kinematic_force=None, com_velocity=None, raw_p_worst=None,
                   plates_match=None, notes=(), com_height=None) -> QualityReport:
    """Build the :class:`QualityReport` of an analysis (called by :func:`jumper.analysis.recording.analyze_recording`).

    Parameters
    ----------
    analysis_inputs : dict
        "trial" (name), "files" {role: path or None}, "settings" {name: value}.
    sol : InverseDynamicsSolution
        The solution (time, support, status, q, constraint_violation).
    model : JumperModel
        Its model.
    subject : Subject
        Where the model came from.
    residual : array (N, 3)
        What the kinematics need beyond the plates: force [N], moment about the lumbar joint [N m].
    contact, flight : array (N,) of bool
        The frames of each phase (plates loaded; measured flight), end effects already excluded.
    plates_force : array (N, 2), optional
        Total plate force [N]; without it the contact residual is zero by construction (computed ground reaction).
    kinematic_force : array (N, 2), optional
        m (a_C - g) [N] (with plates).
    com_velocity : array (N,), optional
        Vertical centre-of-mass velocity [m/s] (with plates).
    raw_p_worst : array (42,), optional
        p of the frame with the largest opening, to name its joint.
    plates_match : PlatesMatch, optional
        The plates-vs-markers check.
    notes : iterable of str
        Notes of the readers and the analysis.
    com_height : float, optional
        Mean centre-of-mass height [m] over the frames when the caller has it (sums of :func:`com_height_sum` over
        blocks of :data:`COM_BLOCK` frames, in order, divided by N); computed from ``sol.q`` otherwise.
    """
    t = sol.time if sol.time is not None else np.arange(sol.n_frames, dtype=float)
    G = model.mass * GRAVITY
    phases = {"contact": phase_residual(residual, contact, G), "flight": phase_residual(residual, flight, G)}
    if plates_force is None:
        phases["contact"] = {**phase_residual(residual, np.zeros(len(t), bool), G),
                             "note": "not measured (no plates): the computed ground reaction makes it zero"}
    inner = (t >= t[0] + EDGE) & (t <= t[-1] - EDGE)
    span = np.zeros(len(t), dtype=bool)
    if plates_force is not None:
        loaded = np.flatnonzero(contact)
        if loaded.size:
            span[loaded[0] : loaded[-1] + 1] = True
        masses = implied_masses(t, plates_force, kinematic_force, com_velocity, model.mass, span & inner)
        peak = float(np.linalg.norm(plates_force, axis=1).max())
    else:
        masses = {"impulse_momentum": float("nan"), "whole_body": float("nan"), "model": float(model.mass)}
        peak = float(np.nanmax(np.linalg.norm(sol.ground_reaction[:, :2], axis=1), initial=0.0))
    free_fall = float("nan")
    if kinematic_force is not None and flight.any():
        free_fall = float((kinematic_force[flight, 1] / model.mass - GRAVITY).mean())
    com_height = _mean_com_height(model, sol.q) if com_height is None else float(com_height)
    hinge: dict = {"opening_mm": float("nan"), "joint": "", "frame": -1, "time": float("nan"), "advice": ""}
    if sol.n_frames and np.isfinite(sol.constraint_violation).any():
        k = int(np.nanargmax(sol.constraint_violation))
        joint = int(np.argmax(hinge_openings(model, raw_p_worst)[0])) if raw_p_worst is not None else -1
        hinge = {"opening_mm": float(sol.constraint_violation[k] * 1e3),
                 "joint": JOINT_NAMES[joint] if joint >= 0 else "unknown", "frame": k, "time": float(t[k]),
                 "advice": opening_advice(model, joint) if joint >= 0 else ""}
    files = {role: {"path": str(path), "sha256": file_digest(path)}
             for role, path in analysis_inputs["files"].items() if path is not None}
    match = {} if plates_match is None else asdict(plates_match)
    return QualityReport(
        trial=analysis_inputs["trial"], inputs=files, subject=subject, settings=dict(analysis_inputs["settings"]),
        versions=versions(), frames=int(sol.n_frames),
        rate=float(1.0 / np.diff(t).mean()) if len(t) > 1 else float("nan"), residual=phases,
        peak_external_force=peak if plates_force is not None else float("nan"), com_height=com_height,
        implied_mass=masses, free_fall=free_fall, hinge=hinge,
        support_counts={s.label: int((sol.support == s).sum()) for s in Support},
        status_counts={s.label: int((sol.status == s).sum()) for s in Status if (sol.status == s).any()},
        plates_match=match, notes=list(notes))


def _json_ready(value):
    """NaN and inf as None, numpy scalars as Python numbers, recursively (json.dumps then writes valid JSON)."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
