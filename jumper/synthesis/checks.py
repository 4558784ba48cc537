"""The physical checks of the committed SYNTHETIC triple jump (issue 13's "Must show" list), as data.

Each check is a dict: ``check`` (what), ``figure`` (the panel it shows on), ``value`` (the worst case, as text),
``limit`` (as text) and ``passed``; an analysis check also carries ``at_10hz``, its value through the paper's
10 Hz filter, when that analysis is given. The kinematic ones (drift, runway, ranges, contact times) and the flights'
residual are computed on the exact motion; those of the forces (centre of pressure, friction, R_y, torque signs)
on the ground truth (the motion's own physics) and on the analysis of its markers (the public pipeline: filter,
Eq. 21, Eq. 15, static optimization), static optimization and the peaks on the analysis; the true peaks are
checked against 3-6 BW and the analysed ones against the true.

Which analysis passes or fails: the markers are noise-free (0.1 um rounding), so the pass/fail analysis runs at
the cut-off :func:`check_cutoff` chooses by a stated rule - the lowest one on a 5 Hz grid from the paper's 10 Hz
whose response, applied to the true vertical reaction itself, keeps every contact's peak within half the
2 % recovery budget - not at the paper's 10 Hz, which is meant for film noise. The zero-phase 2nd-order
Butterworth has |H(f)| = 1 / (1 + (f / f_c)^4) (forward and backward); filtering is linear and commutes with
Eq. 21's differences, so the reaction of the filtered markers is, to the kinematics' non-linearity, the filtered
reaction (:func:`filter_peak_losses`: 10.1 / 11.3 % off the step's and jump's peaks at 10 Hz, against 10.4 /
11.5 % through the whole pipeline). A half-sine of 0.15 / 0.18 / 0.21 s loses 2.0 / 0.6 / 0.2 % of its peak at
10 Hz; the committed step and jump lose ten times more because they rise from 0.4 to 5 body weights in 25 ms.

Limits and why:

* pinned points drift <= 1 mm (:data:`TOLERANCE`): a pinned point is a rigid contact;
* no foot point (heel, P, toe of either foot) below the runway by more than 1 mm;
* the centre of pressure x_C = x_P + (M_P - y_P R_x) / R_y between the heel and toe landmarks in every loaded frame
  (:mod:`jumper.synthesis.contact_checks`). Loaded, here and below, is the true vertical reaction above 0.1 BW, so
  the ratio means something, for the truth and the analysis alike, as a lab takes the contact from its force plate
  and not from the kinematics (until 2026-12-25, session 13, the analysis's centre of pressure and friction were
  judged on its own loaded frames: the filtered reaction's 0.1-0.8 BW at the touch-down instant, where the truth
  is 0, put a pressure centre 279 mm behind the heel into the count);
* friction needed |R_x| / R_y <= 0.8 (:data:`jumper.synthesis.limits.MU`) in the loaded frames;
* R_y >= 0 in contact (to 1e-6 body weights: round-off of RNEA on forces of a few body weights);
* joints within :data:`jumper.synthesis.ranges.RANGES`;
* flights ballistic: the whole-body residual (the root rows of RNEA) <= 1e-6 body weights on the exact motion;
* contact times within 0.15-0.21 s (the paper's 0.18 / 0.21 / 0.18 s, Blajer 2013 Sect. 4.4, less 0.03 s);
* the peak vertical ground reaction of each contact within 3-6 BW (the paper 3.54 / 4.62 / 5.14; Ramey & Williams
  1985 active peaks 3.3-5 BW);
* knee extension (+tau_knee) and ankle plantar flexion (-tau_ankle; the signs of jumper.output.conventions) positive
  in >= 90 % of each contact's loaded frames (Blajer 2013 Sect. 4.4: extensor / plantar-flexor throughout contact).
  At the touch-down and take-off instants the reaction is zero and the stance leg's torques only move its own
  segments (the ankle's decelerates the foot's rotation, a dorsiflexor torque as at heel strike in running), which
  says nothing of the stance pattern. At 100 Hz the
  committed contacts have no frame between 0.01 and 0.11 BW, so any threshold of 10-80 N counts the same frames;
* static optimization feasible without reserves in >= 95 % of the contact frames;
* the analysis of noise-free markers gives each contact's true peak vertical reaction back within 2 %.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from jumper.dynamics.contact import GroundContact
from jumper.errors import JumperError
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SIDES, Status, Support
from jumper.recordings.filtering import butterworth
from jumper.synthesis.contact_checks import COP_ROUNDOFF, contacts, foot_landmarks
from jumper.synthesis.limits import MU
from jumper.synthesis.phases import Mode
from jumper.synthesis.ranges import range_violations

TOLERANCE = 1e-3
"""Drift of a pinned point and depth under the runway [m] that count as a failure (1 mm)."""
LOADED = 0.1
"""Vertical reaction [body weights] above which a contact frame counts as loaded."""
CONTACT_TIME = (0.15, 0.21)
TIME_TOLERANCE = 1e-6
"""How far [s] a contact time may pass its window: the solver holds the window (its contact-time bounds, sums of
sub-phase durations) to IPOPT's constraint tolerance, 1e-6 (:class:`jumper.synthesis.ocp.Settings`), not closer;
a 1 us miss is 1/10^4 of a 100 Hz frame."""
PEAK = (3.0, 6.0)
SIGN_SHARE = 0.90
FEASIBLE_SHARE = 0.95
PEAK_RECOVERY = 0.02
PAPER_CUTOFF = 10.0
"""The paper's Butterworth cut-off [Hz] (Blajer 2013 Sect. 4.2): the analysis the summary compares with the paper."""
CUTOFF_STEP = 5.0
"""Grid [Hz] on which :func:`check_cutoff` searches, from :data:`PAPER_CUTOFF` up to 0.8 of the Nyquist frequency."""
FILTER_BUDGET = PEAK_RECOVERY / 2
"""Share of a true peak the filter's response alone may take (or add): half of the 2 % recovery budget, the other
half left to Eq. 21's differences and the kinematics."""


def _check(name, figure, value, limit, passed) -> dict:
    return {"check": name, "figure": figure, "value": value, "limit": limit, "passed": bool(passed)}


def flight_residual(model, q, v, a) -> np.ndarray:
    """Largest |root row| of Pinocchio's RNEA per frame (N,) [N, N m]: the external wrench a free body would need."""
    pm = model.pin_model
    data = pm.createData()
    return np.array([np.abs(pin.rnea(pm, data, q[k], v[k], a[k])[:3]).max() for k in range(len(q))])


def _contact_runs(data) -> list[tuple[int, int]]:
    """Return the (first, stop) frame of each contact run, in time order."""
    return [(a, b) for _, a, b in contacts(data["support"])]


def filter_peak_losses(data, cutoff: float) -> list[float]:
    """Share of each contact's true peak R_y that the zero-phase Butterworth at ``cutoff`` [Hz] takes off.

    1 - max(H * R_y) / max(R_y) over each contact's frames, H the filter of
    :func:`jumper.recordings.filtering.butterworth` applied to the true vertical reaction sampled at the data's
    rate (negative: an overshoot). The data's frames must be evenly spaced.

    Parameters
    ----------
    data : dict
        From :func:`jumper.synthesis.run.synthesize` (t, support, truth_ground_reaction).
    cutoff : float
        Cut-off [Hz].
    """
    t = np.asarray(data["t"], dtype=float)
    rate = (len(t) - 1) / (t[-1] - t[0])
    R_y = data["truth_ground_reaction"][:, 1]
    smooth = butterworth(R_y, rate, cutoff)
    return [float(1.0 - smooth[a:b].max() / R_y[a:b].max()) for a, b in _contact_runs(data)]


def check_cutoff(data) -> float:
    """Return the cut-off [Hz] of the pass/fail analysis of noise-free markers (module docstring's rule).

    The lowest f_c = 10, 15, 20, ... Hz (:data:`CUTOFF_STEP`, below 0.8 of the Nyquist frequency) at which
    |:func:`filter_peak_losses`| <= :data:`FILTER_BUDGET` for every contact; where none is, the grid's cut-off
    with the least largest loss (:func:`cutoff_rule_met` tells which; the "true peaks given back" check then
    shows what it costs). Measured on the committed jump: 20 Hz for its 100 Hz markers; none for its 200 Hz
    ones, whose step reaction has a 5 ms rise of 0.4 BW before its flat-to-ball switch (the node forces 3.75,
    4.05, 3.64 BW) that the 100 Hz frames miss: the filter takes 1.3 % off it even at 75 Hz, which is chosen.

    Parameters
    ----------
    data : dict
        From :func:`jumper.synthesis.run.synthesize`.

    Raises
    ------
    JumperError
        If the grid is empty (a record sampled at 25 Hz or slower).
    """
    t = np.asarray(data["t"], dtype=float)
    nyquist = 0.5 * (len(t) - 1) / (t[-1] - t[0])
    grid = np.arange(PAPER_CUTOFF, 0.8 * nyquist, CUTOFF_STEP)
    if not len(grid):
        raise JumperError(f"no cut-off below {0.8 * nyquist:g} Hz to search from the paper's {PAPER_CUTOFF:g} Hz: "
                          "sample the motion faster")
    worst = []
    for cutoff in grid:
        worst.append(max(abs(x) for x in filter_peak_losses(data, float(cutoff))))
        if worst[-1] <= FILTER_BUDGET:
            return float(cutoff)
    return float(grid[int(np.argmin(worst))])


def cutoff_rule_met(data, cutoff: float) -> bool:
    """Whether ``cutoff`` [Hz] keeps every contact's true peak within :data:`FILTER_BUDGET` (:func:`check_cutoff`)."""
    return max(abs(x) for x in filter_peak_losses(data, float(cutoff))) <= FILTER_BUDGET


def _share(passed) -> float:
    """Share of True in ``passed``; 0 for none (a contact without a loaded frame fails its sign check)."""
    return float(passed.mean()) if len(passed) else 0.0


def _force_checks(model, data, reaction, torques, source) -> list[dict]:
    """Centre of pressure, friction, R_y >= 0 and torque signs of ``reaction`` (N, 3) and ``torques`` (N, 13)."""
    q, support, G = data["q"], data["support"], model.weight
    off, loaded_frames, worst, ratio = 0, 0, 0.0, 0.0
    shares = []
    for side, a, b in contacts(support):
        marks = foot_landmarks(model, q[a:b], side)
        R_x, R_y, M_P = reaction[a:b].T
        loaded = data["truth_ground_reaction"][a:b, 1] > LOADED * G  # the force plate's contact (docstring)
        positive = R_y > 0.0  # an analysed R_y <= 0 in a loaded frame: centre of pressure and friction undefined
        x_c = GroundContact.centre_of_pressure(marks["P"], reaction[a:b])  # NaN where R_y <= 0
        outside = np.where(positive, np.maximum(marks["heel"][:, 0] - x_c, x_c - marks["toe"][:, 0]), np.inf)
        off += int((loaded & (outside > COP_ROUNDOFF)).sum())
        loaded_frames += int(loaded.sum())
        worst = max(worst, float(outside[loaded].max(initial=0.0)))
        need = np.where(positive, np.abs(R_x) / np.where(positive, R_y, 1.0), np.inf)
        ratio = max(ratio, float(need[loaded].max(initial=0.0)))
        _, knee, ankle = LEG_JOINTS[side]
        shares.append((_share(torques[a:b, knee][loaded] > 0), _share(-torques[a:b, ankle][loaded] > 0)))
    in_contact = support != Support.FLIGHT
    low = float(reaction[in_contact, 1].min() / G) if in_contact.any() else 0.0
    return [
        _check(f"centre of pressure on the foot (loaded frames, {source})", "R panel",
               f"{off} of {loaded_frames} frames off, up to {max(worst, 0.0) * 1e3:.1f} mm", "0 frames", off == 0),
        _check(f"friction needed |R_x| / R_y ({source})", "R panel", f"{ratio:.2f}", f"<= {MU}", ratio <= MU + 1e-9),
        _check(f"R_y >= 0 in contact ({source})", "R panel", f"{low:.2e} BW", ">= 0", low >= -1e-6),
        _check(f"knee extension / ankle plantar flexion torque positive ({source})", "torque panel",
               ", ".join(f"{k:.0%} / {p:.0%}" for k, p in shares),
               f">= {SIGN_SHARE:.0%} of each contact's loaded frames",
               all(min(s) >= SIGN_SHARE for s in shares)),
    ]


def _analysis_checks(model, data, solution, source) -> list[dict]:
    """Return the force checks of an analysis, its static optimization and its peaks against the true ones."""
    out = _force_checks(model, data, solution.ground_reaction, solution.joint_torques, source)
    status = solution.status[data["support"] != Support.FLIGHT]
    share = float((status == Status.OK).mean()) if len(status) else 1.0
    out.append(_check(f"static optimization feasible without reserves ({source})", "muscle and joint-reaction panels",
                      f"{share:.0%} of {len(status)} contact frames", f">= {FEASIBLE_SHARE:.0%}",
                      share >= FEASIBLE_SHARE))
    truth = data["truth_ground_reaction"]
    errors = [abs(float(solution.ground_reaction[a:b, 1].max() - truth[a:b, 1].max())) / float(truth[a:b, 1].max())
              for a, b in _contact_runs(data)]
    out.append(_check(f"true peaks given back ({source})", "R panel", " / ".join(f"{e:.1%}" for e in errors),
                      f"<= {PEAK_RECOVERY:.0%} of each peak", all(e <= PEAK_RECOVERY for e in errors)))
    return out


def contact_time_check(events) -> dict:
    """Check the contact times TO_n - TD_n [s] of ``events`` (TD1..TO3), within :data:`CONTACT_TIME`."""
    times = [events[f"TO{n}"] - events[f"TD{n}"] for n in (1, 2, 3)]
    return _check("contact times", "panels (contact bands)", " / ".join(f"{x:.3f}" for x in times) + " s",
                  f"{CONTACT_TIME[0]}-{CONTACT_TIME[1]} s",
                  all(CONTACT_TIME[0] - TIME_TOLERANCE <= x <= CONTACT_TIME[1] + TIME_TOLERANCE for x in times))


def motion_checks(model, data, solution=None, cutoff=None, paper=None) -> list[dict]:
    """Return the checks of the module docstring for a :func:`jumper.synthesis.run.synthesize` dict.

    Parameters
    ----------
    model : JumperModel
        The jumper.
    data : dict
        From :func:`jumper.synthesis.run.synthesize` (needs t, q, v, a, support, subphase, truth_*).
    solution : InverseDynamicsSolution, optional
        The pass/fail analysis of the markers, without reserves (without it the analysis checks are left out).
    cutoff : float, optional
        Its cut-off [Hz], named in the checks (default: :func:`check_cutoff`'s, the one it should have).
    paper : InverseDynamicsSolution, optional
        The analysis at the paper's 10 Hz, without reserves: its value of every analysis check goes into
        ``at_10hz`` (the comparison with the paper; not pass/fail).
    """
    t, q, support, sub = data["t"], data["q"], data["support"], data["subphase"]
    G = model.weight
    truth = data["truth_ground_reaction"]
    runs = contacts(support)
    out = []
    drift = 0.0
    for side, a, b in runs:
        marks = foot_landmarks(model, q[a:b], side)
        for point, modes in (("heel", (Mode.HEEL, Mode.FLAT)), ("toe", (Mode.FLAT, Mode.BALL))):
            rows = np.isin(sub[a:b], [int(m) for m in modes])
            if rows.sum() > 1:
                drift = max(drift, float(np.ptp(marks[point][rows], axis=0).max()))
    out.append(_check("pinned points drift", "panels (contact bands)", f"{drift * 1e3:.1e} mm", "<= 1 mm",
                      drift <= TOLERANCE))
    lowest = min(float(foot_landmarks(model, q, s)[p][:, 1].min()) for s in SIDES for p in ("heel", "P", "toe"))
    out.append(_check("no foot point below the runway", "playback", f"{lowest * 1e3:.2f} mm", ">= -1 mm",
                      lowest >= -TOLERANCE))
    ranges = range_violations(model, q, t)
    out.append(_check("joints within range", "summary", "; ".join(ranges) or "all within", "ranges.RANGES",
                      not ranges))
    flying = support == Support.FLIGHT
    residual = float(flight_residual(model, q[flying], data["v"][flying], data["a"][flying]).max(initial=0.0)) / G
    out.append(_check("flights ballistic (whole-body residual, exact motion)", "R panel", f"{residual:.1e} BW",
                      "<= 1e-6 BW", residual <= 1e-6))
    out.append(contact_time_check(data["events"]))
    peaks = [float(truth[a:b, 1].max() / G) for _, a, b in runs]
    out.append(_check("peak vertical reaction per contact (truth)", "R panel", " / ".join(f"{x:.2f}" for x in peaks)
                      + " BW", f"{PEAK[0]}-{PEAK[1]} BW", all(PEAK[0] <= x <= PEAK[1] for x in peaks)))
    out += _force_checks(model, data, truth, data["truth_torques"], "truth")
    if solution is not None:
        cutoff = check_cutoff(data) if cutoff is None else float(cutoff)
        checks = _analysis_checks(model, data, solution, f"analysis at {cutoff:g} Hz")
        if paper is not None:
            for check, at_10hz in zip(checks, _analysis_checks(model, data, paper, "analysis"), strict=True):
                check["at_10hz"] = at_10hz["value"]
        out += checks
    return out
