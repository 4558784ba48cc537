"""The analysis of one recording: markers (and plates, if any) -> support schedule -> solution and quality report.

Torques (``torques_from``):

* ``"kinematics"`` (default, the paper's): single-support frames get the determinate solution (ground reaction
  computed from the kinematics, Eq. 15); double-support frames with plates get the measured-force mode; without
  plates double support is indeterminate (``Status.INDETERMINATE``, results NaN);
* ``"plates"`` (needs a force file): every contact frame gets the measured-force mode, the ground reaction of each
  loaded foot taken from its plates (what OpenSim's inverse dynamics does).

The measured-force mode (:func:`jumper.dynamics.measured.measured_dynamics`) computes the leg torques bottom-up
from each loaded foot's measured wrench, the upper body's top-down from head and hands, and puts the residual
wrench on the pelvis: ``extra["residual_pelvis"]`` (N, 3), force [N] and moment about the lumbar joint [N m]
(``residual`` keeps the same wrench with its moment about T). Flight frames take the residual on the pelvis too.

Muscles of each loaded leg (both legs in double support), from that leg's torques and its foot's measured force.
The contract fields (``muscle_forces``, ``moment_arms``, ``joint_reactions``, ...) hold one leg per frame, named in
``extra["muscle_leg"]`` (Support.RIGHT / LEFT, FLIGHT where none): the supporting leg, in double support the one
whose plate carries more vertical force; the other leg of a double-support frame is kept in ``extra["other_leg"]``
({name: (N, ...)} of :data:`LEG_FIELDS`, NaN elsewhere; only when such frames were solved), each leg's status in
``muscle_status_<side>`` (N,) (FLIGHT where it carries no load). :func:`leg_values` builds one leg's arrays on
demand: no per-leg copy of the contract is kept (~0.7 GB at 10^6 frames). In measured frames ``ground_reaction`` is
the sum of the loaded feet's measured wrenches with its moment about that leg's P (``contact_point``),
``extra["measured_feet"]`` keeps each foot's {side: (N, 3)}, ``extra["kinematic_force"]`` (N, 2) [N] is m (a_C - g),
the force the motion needs, and ``status`` is the worst of the loaded legs' (OK only if every loaded leg's muscles
were solved). Files are written by :mod:`jumper.output`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from jumper.analysis.consistency import check_force_times, check_marker_rate, plates_match, refuse_mismatch
from jumper.analysis.coordinates import analyze_points, coordinates_from_points
from jumper.analysis.pipeline import inverse_dynamics
from jumper.analysis.quality import COM_BLOCK, QualityReport, Subject, com_height_sum, quality_report
from jumper.analysis.solution import InverseDynamicsSolution
from jumper.analysis.validation import EDGE
from jumper.dynamics.contact import GroundContact
from jumper.dynamics.determinate import segment_loads
from jumper.dynamics.measured import RESIDUAL_PLACE, contact_points, measured_dynamics, residual_on_pelvis
from jumper.dynamics.supporting_leg import analyze_leg
from jumper.errors import JumperError
from jumper.model.kinematics import cross
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import CODE_DTYPE, SIDES, Status, Support, support_codes
from jumper.recordings.base_points import base_points_to_p
from jumper.recordings.contacts import support_from_kinematics
from jumper.recordings.plates import assign_feet, foot_wrenches, resample, sides_by_label
from jumper.recordings.readers import read_forces, read_markers
from jumper.recordings.trial import load_points

TORQUES_FROM = ("kinematics", "plates")
"""Where the contact frames' torques come from: the determinate solution (the paper's) or the plates."""
_WORST_FIRST = (Status.INFEASIBLE, Status.NOT_CONVERGED, Status.NO_MUSCLE_MODEL, Status.MUSCLES_OFF)


@dataclass
class RecordingAnalysis:
    """A recording's solution and what the report says about it.

    Attributes
    ----------
    solution : InverseDynamicsSolution
        Every frame of the recording.
    input_path : pathlib.Path
        The marker (or base-point) file.
    schedule : (N,) int8 Support codes as found (plates, feet kinematics or the file), double support included
    schedule_source : str
        "plates", "feet kinematics" or "file".
    estimated_points : list of str
        Base points the mapping estimated (flagged).
    synthetic : bool
        The input says it is synthetic.
    torques_from : str
        A name of :data:`TORQUES_FROM`.
    quality : QualityReport or None
        The trial's quality report (:mod:`jumper.analysis.quality`).
    points : dict or None
        The recorded base points {name: (N, 2)} [m] the solution was computed from (drawn by the viewer).
    defaults : list of str
        Which accuracy steps ran and why (static scaling, smoothing, calibration: :mod:`jumper.analysis.defaults`).
    cross_validated : dict or None
        With flight calibration: each flight's residual predicted by a fit that left it out
        (:class:`jumper.analysis.defaults.PreparedModel`).
    workers : int
        Workers the analysis was asked for; with more, a long record's files are written by two processes.
    """

    solution: InverseDynamicsSolution
    input_path: Path
    schedule: np.ndarray
    schedule_source: str
    estimated_points: list = field(default_factory=list)
    synthetic: bool = False
    torques_from: str = "kinematics"
    quality: QualityReport | None = None
    points: dict | None = None
    defaults: list = field(default_factory=list)
    cross_validated: dict | None = None
    workers: int = 1

    def summary_lines(self) -> list[str]:
        """Return the plain-text summary of the run (summary.txt), one line per fact."""
        sol = self.solution
        t = sol.time if sol.time is not None else np.arange(sol.n_frames, dtype=float)
        counts: dict[str, int | str] = {s.label: int((self.schedule == s).sum()) for s in Support}
        counts["source"] = self.schedule_source
        unsolved = int(np.isin(sol.status, (Status.INFEASIBLE, Status.NOT_CONVERGED)).sum())
        lines = [f"input: {self.input_path}" + (" (SYNTHETIC)" if self.synthetic else ""),
                 f"frames: {len(t)} at {1 / np.diff(t).mean():.1f} Hz; support: {counts}",
                 f"torques from: {self.torques_from}; residual wrench {RESIDUAL_PLACE}",
                 f"estimated base points (flagged): {', '.join(self.estimated_points) or 'none'}",
                 f"largest hinge opening (joint-constraint violation): {sol.constraint_violation.max() * 1e3:.1f} mm",
                 f"muscle frames not solved: {unsolved}"]
        lines += [f"defaults: {line}" for line in self.defaults]
        if self.cross_validated is not None:
            lines.append("cross-validated flight residual [BW], prior -> calibrated, each flight from a fit without it: "
                         + ", ".join(f"frames {a}-{b} {x:.3f} -> {y:.3f}" for a, b, x, y in
                                     self.cross_validated["flights"]))
        return lines + (self.quality.lines() if self.quality is not None else [])


def analyze_recording(model, markers_path, mapping_path=None, forces_path=None, cutoff=10.0, reserve_weight=None,
                      smoothing="butterworth", *, torques_from="kinematics", subject=None, check_forces=True,
                      recorded=None, **options) -> RecordingAnalysis:
    """``jumper analyze``: a recording with or without plates -> :class:`RecordingAnalysis` (module docstring).

    Parameters
    ----------
    model : JumperModel
        The subject's model.
    markers_path : path
        Markers (.trc, .c3d) or a base-point .csv (which carries its own support column).
    mapping_path : path, optional
        Marker mapping TOML; needed for .trc / .c3d.
    forces_path : path, optional
        Plates (.mot, .sto, .c3d); without them the support comes from the feet's kinematics. A base-point CSV's
        plates must be in its axes (X forward, Y up).
    cutoff : float
        Butterworth cut-off [Hz].
    reserve_weight : float, optional
        Penalized reserve torques in the static optimization.
    smoothing : str
        A name of :data:`jumper.analysis.coordinates.SMOOTHINGS`.
    torques_from : str
        A name of :data:`TORQUES_FROM`; "plates" needs ``forces_path``.
    subject : Subject, optional
        Where the model came from, for the quality report (default: the model file itself).
    check_forces : bool
        Refuse plates whose force does not line up with the markers (:func:`jumper.analysis.consistency.plates_match`).
    recorded : MarkerData, optional
        ``markers_path`` already read by :func:`~jumper.recordings.readers.read_markers` (read here when None).
    **options
        Options of :func:`~jumper.analysis.pipeline.inverse_dynamics` (criterion, wrapping, formulation, workers).
    """
    if torques_from not in TORQUES_FROM:
        raise JumperError(f"torques_from must be one of {TORQUES_FROM}, got {torques_from!r}")
    markers_path = Path(markers_path)
    recorded = read_markers(markers_path) if recorded is None else recorded
    synthetic, estimated, lateral, axes, schedule, source = False, [], None, ("X", "Y"), None, "file"
    mapping, filled = None, None  # a base-point CSV has neither a mapping nor filled marker gaps
    if recorded.has_base_points:  # a base-point CSV: sagittal points and, optionally, the support column
        t, points, notes = recorded.time, recorded.points, list(recorded.notes)
        synthetic = "SYNTHETIC" in recorded.comment
        schedule = None if recorded.support is None else support_codes(recorded.support, len(t))
    elif mapping_path is None:
        raise JumperError(f"{markers_path}: --mapping is needed for a {markers_path.suffix} recording")
    else:
        data, points, estimated, mapping, lateral = load_points(model, markers_path, mapping_path, recorded)
        check_marker_rate(markers_path, data.time, recorded.rate)
        t, axes, notes, filled = data.time, mapping["axes"], list(data.notes), data.filled
    files = {"markers": markers_path, "forces": forces_path, "mapping": mapping_path}
    settings = {"cutoff_hz": cutoff, "smoothing": smoothing, "torques_from": torques_from,
                "residual": RESIDUAL_PLACE, **{k: v for k, v in options.items() if k in ("criterion", "wrapping",
                                                                                             "formulation")}}
    inputs = {"trial": markers_path.stem, "files": files, "settings": settings}
    subject = Subject.of_model(model) if subject is None else subject
    if forces_path is None:
        if torques_from == "plates":
            raise JumperError(f"{markers_path}: torques from the plates need a force file (--forces)")
        if schedule is None:
            schedule, source = support_from_kinematics(t, points), "feet kinematics"
        sol = analyze_points(model, t, points, schedule, cutoff, smoothing, synthetic=synthetic, file=markers_path,
                             reserve_weight=reserve_weight, **options)
        sol.joint_torques, residual, com_height = _on_pelvis(model, sol)
        _legs_from_contract(sol, np.zeros(sol.n_frames, dtype=bool))
        sol.extra["residual_pelvis"] = residual
        sol.extra["kinematic_force"] = sol.ground_reaction[:, :2] + sol.residual[:, :2]
        if filled is not None:
            sol.extra["gap_filled"] = filled
        worst = int(np.nanargmax(sol.constraint_violation)) if sol.n_frames else 0
        raw_worst, _ = base_points_to_p(model, {k: np.asarray(v)[worst : worst + 1] for k, v in points.items()})
        inner = _inner(t)
        quality = quality_report(inputs, sol, model, subject, residual=residual, contact=np.zeros(len(t), bool),
                                 flight=(schedule == Support.FLIGHT) & inner, raw_p_worst=raw_worst[0], notes=notes,
                                 com_height=com_height)
        return RecordingAnalysis(sol, markers_path, schedule, source, estimated, synthetic, torques_from, quality,
                                 points, workers=options.get("workers", 1))
    t_f, raw_plates = read_forces(forces_path, axes)
    check_force_times(forces_path, t_f, t)
    plates = resample(raw_plates, t_f, t)
    if schedule is not None:
        notes.append("support from the plates (the file's support column is not used)")
    schedule, owners = assign_feet(plates, points, lateral=lateral,
                                   sides=sides_by_label(plates, mapping, forces_path))
    p, p_ddot = coordinates_from_points(model, t, points, cutoff, smoothing, file=markers_path)
    wrenches = foot_wrenches(plates, owners, contact_points(model, p))
    md = measured_dynamics(model, p, p_ddot, wrenches)
    total = np.add.reduce([pl["force"] for pl in plates])
    loaded = schedule != Support.FLIGHT
    match = plates_match(t, total[:, 1], md.kinematic_force[:, 1], model.weight, loaded)
    if check_forces:
        refuse_mismatch(forces_path, match)
    elif not match.ok:
        notes.append(f"plates vs markers NOT consistent (lag {match.lag * 1e3:.0f} ms, r {match.correlation:.3f}); "
                     f"accepted because the check was turned off")
    sol, com_height = _solve_with_plates(model, p, p_ddot, t, schedule, wrenches, md, torques_from, synthetic,
                                         reserve_weight, options)
    if filled is not None:
        sol.extra["gap_filled"] = filled
    notes.extend(_unmeasured_support(t, loaded, md.kinematic_force[:, 1], model.weight))
    inner = _inner(t)
    span = np.zeros(len(t), dtype=bool)
    if loaded.any():
        span[np.flatnonzero(loaded)[0] : np.flatnonzero(loaded)[-1] + 1] = True
    com_y = (p[:, 1::3] * model.masses).sum(axis=1) / model.mass
    worst = int(np.nanargmax(sol.constraint_violation))
    quality = quality_report(inputs, sol, model, subject, residual=md.residual, contact=loaded & inner,
                             flight=span & ~loaded & inner, plates_force=total, kinematic_force=md.kinematic_force,
                             com_velocity=np.gradient(com_y, t), raw_p_worst=p[worst], plates_match=match,
                             notes=notes, com_height=com_height)
    return RecordingAnalysis(sol, markers_path, schedule, "plates", estimated, synthetic, torques_from, quality, points,
                             workers=options.get("workers", 1))


def _unmeasured_support(t, loaded, kinematic_force_y, weight) -> list[str]:
    """Return notes on the unloaded frames before the first and after the last loaded one that hold the body.

    Those frames are labelled flight (no plate carries them), but if the markers' m (a_C,y + g) averages more than
    half the body weight there, something off the plates (a box, the runway) holds the body: their residual is
    that support's force, and they are left out of the flight statistics (the flight phase is between plates).
    """
    idx = np.flatnonzero(loaded)
    if idx.size == 0:
        return []
    out = []
    for a, b, where in ((0, idx[0], "before the first"), (idx[-1] + 1, len(t), "after the last")):
        if b - a > 0 and kinematic_force_y[a:b].mean() > 0.5 * weight:
            out.append(f"frames {a}-{b - 1} ({t[a]:.3f}-{t[b - 1]:.3f} s), {where} loaded plate frame, carry no plate "
                       f"load yet average {kinematic_force_y[a:b].mean() / weight:.2f} BW of kinematic support: "
                       f"an uninstrumented support (a box?); labelled flight, left out of the flight statistics")
    return out


def _inner(t) -> np.ndarray:
    """Frames (N,) more than EDGE seconds from either end of the record (the statistics' frames)."""
    return (t >= t[0] + EDGE) & (t <= t[-1] - EDGE)


def _solve_with_plates(model, p, p_ddot, t, schedule, wrenches, md, torques_from, synthetic, reserve_weight,
                       options) -> tuple[InverseDynamicsSolution, float]:
    """Solve with plates (the paper's mode where it applies, else measured forces); the mean COM height [m]."""
    measured = schedule != Support.FLIGHT if torques_from == "plates" else schedule == Support.DOUBLE
    sol = inverse_dynamics(model, p, p_ddot, np.where(measured, Support.FLIGHT, schedule).astype(CODE_DTYPE),
                           time=t, synthetic=synthetic, reserve_weight=reserve_weight, **options)
    rows = measured | (schedule == Support.FLIGHT)  # flight frames: the residual on the pelvis too
    sol.joint_torques[rows] = md.joint_torques[rows]
    sol.residual[rows] = md.residual_head[rows]
    sol.support[:] = schedule
    if sol.rigid_reactions is not None:
        sol.rigid_reactions[measured] = np.nan  # solved for flight codes: not this frame's
    _legs_from_contract(sol, measured)
    _measured_legs(model, sol, p_ddot, measured, schedule, wrenches, reserve_weight, options)
    _, sol.extra["residual_pelvis"], com_height = _on_pelvis(model, sol)
    sol.extra["kinematic_force"] = md.kinematic_force
    sol.extra["measured_feet"] = wrenches
    return sol, com_height


LEG_FIELDS = ("muscle_forces", "moment_arms", "joint_reactions")
"""The per-leg arrays of :func:`leg_values`, named as the contract fields they come from."""


def leg_values(sol, side: str, name: str, columns=slice(None)) -> np.ndarray:
    """One leg's muscle forces, moment arms or joint reactions over every frame, built on demand (module docstring).

    The contract's rows where ``extra["muscle_leg"]`` is ``side``, ``extra["other_leg"]``'s in double support
    where the other leg holds the contract, NaN elsewhere; bit for bit, read-only: a view of the contract where
    the leg holds it in every frame, a broadcast NaN where in none (no memory per frame).

    Parameters
    ----------
    sol : InverseDynamicsSolution
        From :func:`analyze_recording` (it carries ``extra["muscle_leg"]``).
    side : str
        "right" or "left".
    name : str
        A name of :data:`LEG_FIELDS`: "muscle_forces" (N, M) [N], "moment_arms" (N, 3, M) [m] or
        "joint_reactions" (N, 6) [N].
    columns : int, slice or index array
        Columns of axis 1 to return (default all; an int gives an (N,) array), without building the others.
    """
    if side not in SIDES or name not in LEG_FIELDS or "muscle_leg" not in sol.extra:
        raise JumperError(f"leg_values: side one of {SIDES} and name one of {LEG_FIELDS} of a recording's analysis "
                          f"(extra['muscle_leg']), got {side!r} and {name!r}")
    leg = sol.extra["muscle_leg"]
    contract = getattr(sol, name)[:, columns]
    mine = leg == Support.of_side(side)
    other = sol.extra.get("other_leg")
    theirs = np.zeros(len(leg), dtype=bool) if other is None else (
        (sol.support == Support.DOUBLE) & (leg == Support.of_side(SIDES[1 - SIDES.index(side)])))
    if mine.all() or not (mine.any() or theirs.any()):  # the whole contract, or nothing: no copy
        values = contract.view() if mine.all() else np.broadcast_to(np.float64(np.nan), contract.shape)
    else:
        values = np.full(contract.shape, np.nan)
        values[mine] = contract[mine]
        if other is not None:
            values[theirs] = other[name][:, columns][theirs]
    values.flags.writeable = False
    return values


def _on_pelvis(model, sol) -> tuple[np.ndarray, np.ndarray, float]:
    """Return torques (N, 13) [N m] and residual (N, 3) moved to the pelvis, and the mean centre-of-mass height [m].

    :func:`~jumper.dynamics.measured.residual_on_pelvis` and :func:`~jumper.analysis.quality.com_height_sum` in
    one pass over q, O and C recomputed per block of :data:`~jumper.analysis.quality.COM_BLOCK` frames (whole,
    ~0.56 GB at 10^6 frames): per-frame formulas and the quality report's blocks, so the same numbers, bit for bit.
    """
    n = sol.n_frames
    tau, residual, height = np.empty((n, sol.joint_torques.shape[1])), np.empty((n, 3)), 0.0
    for a in range(0, n, COM_BLOCK):
        rows = slice(a, min(a + COM_BLOCK, n))
        O, _, C = sol.segment_positions(rows)
        tau[rows], residual[rows] = residual_on_pelvis(model, sol.joint_torques[rows], sol.residual[rows], O)
        height += com_height_sum(model, C)
    return tau, residual, height / n if n else float("nan")


def _legs_from_contract(sol, measured) -> None:
    """Set the contract's leg per frame and each leg's status (the contract's where determinate, else FLIGHT)."""
    sol.extra["muscle_leg"] = np.where(np.isin(sol.support, (Support.RIGHT, Support.LEFT)), sol.support,
                                       Support.FLIGHT).astype(CODE_DTYPE)
    for side in SIDES:
        status = sol.extra[f"muscle_status_{side}"] = np.full(sol.n_frames, Status.FLIGHT, dtype=CODE_DTYPE)
        rows = (sol.support == Support.of_side(side)) & ~measured
        status[rows] = sol.status[rows]


def _measured_legs(model, sol, p_ddot, measured, schedule, wrenches, reserve_weight, options) -> None:
    """Muscles of each loaded leg in the ``measured`` frames, from the measured-force torques and plates (in place).

    Each loaded leg gets its own static optimization and joint reactions; the contract takes the leg carrying more
    vertical force, ``extra["other_leg"]`` the other of a double-support frame; ``status`` the loaded legs' worst.
    """
    rows_all = np.flatnonzero(measured)
    if rows_all.size == 0:
        return
    O, theta = sol.configuration()
    F_seg, _ = segment_loads(model, p_ddot)
    solve = options.get("muscles", True) and model.muscles is not None
    off = Status.NO_MUSCLE_MODEL if model.muscles is None else Status.MUSCLES_OFF
    right_more = wrenches["right"][:, 1] >= wrenches["left"][:, 1]
    leg_of = np.where(schedule == Support.DOUBLE, np.where(right_more, Support.RIGHT, Support.LEFT), schedule)
    if solve and (schedule[rows_all] == Support.DOUBLE).any():
        sol.extra["other_leg"] = {name: np.full(getattr(sol, name).shape, np.nan) for name in LEG_FIELDS}
    for side in SIDES:
        rows = np.flatnonzero(measured & np.isin(schedule, (Support.of_side(side), Support.DOUBLE)))
        if rows.size == 0:
            continue
        if not solve:
            sol.extra[f"muscle_status_{side}"][rows] = off
            for name in LEG_FIELDS:  # the contract of a leg not solved: NaN
                getattr(sol, name)[rows[leg_of[rows] == Support.of_side(side)]] = np.nan
            continue
        leg = analyze_leg(model, side, O[rows], theta[rows], sol.joint_torques[rows][:, list(LEG_JOINTS[side])],
                          F_seg[rows], wrenches[side][rows, :2], options.get("criterion", "cubic"),
                          options.get("wrapping", "always"), reserve_weight)
        held = leg_of[rows] == Support.of_side(side)  # this leg holds the contract in these rows
        for name, value in zip(LEG_FIELDS, (leg.forces, leg.geometry.moment_arms, leg.reactions), strict=True):
            getattr(sol, name)[rows[held]] = value[held]
            if not held.all():
                sol.extra["other_leg"][name][rows[~held]] = value[~held]
        sol.extra[f"muscle_status_{side}"][rows] = leg.optimization.status
        so = leg.optimization
        for name, value in (("reserve", so.reserve), ("optimality", np.column_stack((so.primal_residual,
                                                                                       so.dual_residual)))):
            if value is not None:
                store = sol.extra.setdefault(f"{name}_{side}", np.full((sol.n_frames, *np.shape(value)[1:]), np.nan))
                store[rows] = value
    sol.extra["muscle_leg"][rows_all] = leg_of[rows_all]
    total = wrenches["right"] + wrenches["left"]
    for side in SIDES:
        rows = rows_all[leg_of[rows_all] == Support.of_side(side)]
        if sol.muscle_stresses is not None and model.muscles is not None:
            sol.muscle_stresses[rows] = sol.muscle_forces[rows] / model.muscles.areas
        if sol.optimality is not None and f"optimality_{side}" in sol.extra:
            sol.optimality[rows] = sol.extra[f"optimality_{side}"][rows]
        if sol.reserve_torques is not None and f"reserve_{side}" in sol.extra:
            sol.reserve_torques[rows] = sol.extra[f"reserve_{side}"][rows]
        P = _foot_point(model, O[rows], theta[rows], side)
        other = wrenches[SIDES[1 - SIDES.index(side)]]
        moved = other[rows, 2] + cross(_foot_point(model, O[rows], theta[rows], SIDES[1 - SIDES.index(side)]) - P,
                                       other[rows, :2])
        sol.ground_reaction[rows] = np.column_stack((total[rows, :2], wrenches[side][rows, 2] + moved))
        sol.contact_point[rows] = P
    status = np.full(rows_all.size, Status.OK, dtype=CODE_DTYPE)
    for code in reversed(_WORST_FIRST):  # the worst status of the loaded legs wins
        for side in SIDES:
            status[sol.extra[f"muscle_status_{side}"][rows_all] == code] = code
    sol.status[rows_all] = status


def _foot_point(model, O, theta, side) -> np.ndarray:
    """World position (N, 2) [m] of the ``side`` foot's P."""
    return GroundContact(model).point(side, O, theta)
