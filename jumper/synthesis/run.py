"""The triple-jump analysis end to end on the SYNTHETIC jump: markers -> filter -> dynamics -> figures per phase.

The jump is the committed predictive simulation (:mod:`jumper.synthesis.committed`, read from package data by
:mod:`jumper.synthesis.committed_files`: no optimization at run time). Returns data only;
:mod:`jumper.output.triple_jump` writes the files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumper.analysis.coordinates import analyze_points
from jumper.analysis.solution import InverseDynamicsSolution
from jumper.errors import JumperError
from jumper.model.vocabulary import Status
from jumper.synthesis.checks import PAPER_CUTOFF, check_cutoff, cutoff_rule_met, filter_peak_losses, motion_checks
from jumper.synthesis.committed_files import RATES, load_committed
from jumper.synthesis.contact_checks import contact_report
from jumper.synthesis.ranges import range_violations
from jumper.synthesis.truth import synthetic_markers

PHASES = {"hop": ("TD1", "TO1", 1), "step": ("TD2", "TO2", 2), "jump": ("TD3", "TO3", 3)}
PAPER = {  # Blajer et al. (2013) Sect. 4.4
    "hop": {"vertical_bw": 3.54, "resultant_bw": 3.55, "contact_s": 0.18},
    "step": {"vertical_bw": 4.62, "resultant_bw": 4.68, "contact_s": 0.21},
    "jump": {"vertical_bw": 5.14, "resultant_bw": 5.23, "contact_s": 0.18, "knee_reaction_bw": 18.0},
}
MARGIN = 0.10  # s of flight kept before and after each contact


def synthesize(model, rate=100.0, noise_mm=0.0, seed=0):
    """Return the committed synthetic triple jump: dict with t, q, v, a, support, subphase, points, truth, events.

    Truth: ``truth_ground_reaction`` (N, 3) R_x, R_y [N], M_P [N m] at P, ``truth_heel_ball`` (N, 2) [N],
    ``truth_torques`` (N, 13) [N m, +Z]; ``subphase`` (N,) :class:`~jumper.synthesis.phases.Mode` codes; ``record``
    the committed file's record (solver statistics, sub-phase durations, corrections).

    Parameters
    ----------
    model : JumperModel
        The jumper; its URDF must be the one the motion was committed for (the paper's subject).
    rate : float
        Marker rate [Hz]: 100 or 200.
    noise_mm : float
        Standard deviation of the marker noise [mm].
    seed : int
        Seed of the noise.
    """
    if float(rate) not in (float(r) for r in RATES):
        raise JumperError(f"rate {rate!r} Hz: the committed triple jump is sampled at "
                          f"{' and '.join(str(r) for r in RATES)} Hz")
    if noise_mm < 0:
        raise JumperError(f"marker noise must be >= 0 mm, got {noise_mm!r}")
    data = load_committed(model, rate)
    data["points"] = synthetic_markers(model, data["q"], noise_mm, seed)
    return data


def analyze_synthetic(model, data, cutoff=10.0, **options):
    """Analyze the synthetic markers with the known support schedule.

    Parameters
    ----------
    model : JumperModel
        The jumper.
    data : dict
        From :func:`synthesize`.
    cutoff : float
        Butterworth cut-off [Hz].
    **options
        Options of :func:`jumper.analysis.pipeline.inverse_dynamics`.
    """
    return analyze_points(model, data["t"], data["points"], data["support"], cutoff=cutoff, synthetic=True, **options)


def phase_window(data, name):
    """Frame mask of a phase: its contact and MARGIN seconds of flight on each side.

    Parameters
    ----------
    data : dict
        From :func:`synthesize`.
    name : str
        "hop", "step" or "jump".
    """
    if name not in PHASES:
        raise JumperError(f"unknown phase {name!r} (expected one of {', '.join(PHASES)})")
    td, to, _ = PHASES[name]
    ev, t = data["events"], data["t"]
    return (t >= ev[td] - MARGIN) & (t <= ev[to] + MARGIN)


def _peak(x) -> float:
    """Largest finite value, NaN if there is none (no warning)."""
    x = np.asarray(x, dtype=float)
    return float(np.max(x[np.isfinite(x)])) if np.isfinite(x).any() else float("nan")


def summarize(sol, data, name):
    """Our peaks beside the paper's for one phase (body weights, seconds).

    Parameters
    ----------
    sol : InverseDynamicsSolution
        The analysis of the whole jump.
    data : dict
        From :func:`synthesize`.
    name : str
        "hop", "step" or "jump".
    """
    td, to, _ = PHASES[name]
    ev, t = data["events"], data["t"]
    contact = (t >= ev[td]) & (t < ev[to])
    G = sol.body_weight
    R = sol.ground_reaction[contact, :2] / G
    truth = data["truth_ground_reaction"][contact, :2] / G
    keys = sol.model.muscles.keys
    knee = np.linalg.norm(sol.joint_reactions[contact, 2:4], axis=1) / G
    hip = np.linalg.norm(sol.joint_reactions[contact, 0:2], axis=1) / G
    ankle = np.linalg.norm(sol.joint_reactions[contact, 4:6], axis=1) / G
    out = {
        "phase": name,
        "contact_s": float(ev[to] - ev[td]),
        "peak_vertical_bw": float(R[:, 1].max()),
        "peak_resultant_bw": float(np.linalg.norm(R, axis=1).max()),
        "peak_horizontal_bw": float(np.abs(R[:, 0]).max()),
        "true_peak_vertical_bw": float(truth[:, 1].max()),
        "subphase_s": {kind: float(ev[f"{b}{n}"] - ev[f"{a}{n}"])
                       for kind, (a, b) in (("heel", ("TD", "FLAT")), ("flat", ("FLAT", "BALL")), ("ball", ("BALL", "TO")))
                       for n in [PHASES[name][2]]},
        "peak_vastus_bw": _peak(sol.muscle_forces[contact, keys.index("m2")]) / G,
        "peak_soleus_bw": _peak(sol.muscle_forces[contact, keys.index("m5")]) / G,
        "peak_gluteus_bw": _peak(sol.muscle_forces[contact, keys.index("m9")]) / G,
        "peak_hip_reaction_bw": _peak(hip),
        "peak_knee_reaction_bw": _peak(knee),
        "peak_ankle_reaction_bw": _peak(ankle),
        "flagged_frames": int(np.sum(sol.status[contact] != Status.OK)),
        "paper": PAPER[name],
    }
    if sol.reserve_torques is not None:  # how much torque the nine muscles could not give [N m], +Z
        rho = np.nan_to_num(sol.reserve_torques[contact])
        out["peak_reserve_nm"] = [float(x) for x in np.abs(rho).max(axis=0)] if len(rho) else [0.0, 0.0, 0.0]
        out["reserve_frames"] = int((np.abs(rho).max(axis=1) > 1.0).sum()) if len(rho) else 0
    return out


@dataclass
class TripleJumpRun:
    """The synthetic triple jump analysed: its data, the solution, per-phase summaries and the motion's checks.

    Attributes
    ----------
    data : dict
        From :func:`synthesize`.
    solution : InverseDynamicsSolution
        Every frame of the jump.
    phases : tuple of str
        The phases reported.
    summaries : list of dict
        :func:`summarize` of each phase.
    range_lines, contact_lines : list of str
        Joint angles outside the anatomical ranges; contact geometry (heel, slide, centre of pressure).
    checks : list of dict
        :func:`jumper.synthesis.checks.motion_checks` of the motion, of its analysis at ``settings["check_cutoff"]``
        (pass / fail) and at the paper's 10 Hz (``at_10hz``), both without reserves.
    settings : dict
        rate [Hz], noise_mm, seed, cutoff [Hz] (of ``solution``), check_cutoff [Hz] (of the checks:
        :func:`jumper.synthesis.checks.check_cutoff`), check_cutoff_rule_met (whether it keeps the true peaks within
        the filter's budget or is only the closest), filter_peak_loss_10hz (the share of each contact's true
        peak the 10 Hz filter's response alone takes: :func:`jumper.synthesis.checks.filter_peak_losses`).
    """

    data: dict
    solution: InverseDynamicsSolution
    phases: tuple
    summaries: list
    range_lines: list
    contact_lines: list
    checks: list
    settings: dict


def run_triple_jump(model, phases=("hop", "step", "jump"), rate=100.0, noise_mm=0.0, seed=0, cutoff=10.0,
                    reserve_weight=None, **options) -> TripleJumpRun:
    """Load the committed jump, analyse its markers, summarize every phase and check the motion.

    Parameters
    ----------
    model : JumperModel
        The jumper.
    phases : tuple of str
        Phases to summarize ("hop", "step", "jump").
    rate, noise_mm, seed
        As in :func:`synthesize`.
    cutoff : float
        Butterworth cut-off [Hz] of the analysis the files and panels show (default: the paper's 10 Hz). The
        checks run their own analyses, at :func:`jumper.synthesis.checks.check_cutoff`'s and at 10 Hz.
    reserve_weight : float, optional
        Penalty c of reserve torques in the static optimization (cost sum sigma^3 [MPa^3] + c sum rho^2
        [N m]^2); None (default) flags the frames the muscles cannot carry instead.
    **options
        Options of :func:`jumper.analysis.pipeline.inverse_dynamics` (criterion, wrapping, workers, ...).
    """
    for name in phases:
        if name not in PHASES:
            raise JumperError(f"unknown phase {name!r} (expected one of {', '.join(PHASES)})")
    data = synthesize(model, rate, noise_mm, seed)
    sol = analyze_synthetic(model, data, cutoff, reserve_weight=reserve_weight, **options)
    summaries = [summarize(sol, data, name) for name in phases]
    ranges = range_violations(model, data["q"], data["t"])
    contacts = contact_report(model, data["q"], data["support"], data["truth_ground_reaction"], data["t"])
    fc = check_cutoff(data)
    plain = reserve_weight is None

    def without_reserves(at):
        return sol if plain and at == cutoff else analyze_synthetic(model, data, at, **options)

    checks = motion_checks(model, data, without_reserves(fc), fc, without_reserves(PAPER_CUTOFF))
    settings = {"rate": rate, "noise_mm": noise_mm, "seed": seed, "cutoff": cutoff, "check_cutoff": fc,
                "check_cutoff_rule_met": cutoff_rule_met(data, fc),
                "filter_peak_loss_10hz": filter_peak_losses(data, PAPER_CUTOFF)}
    return TripleJumpRun(data, sol, tuple(phases), summaries, ranges, contacts, checks, settings)
