"""``jumper.inverse_dynamics``: determinate problem, muscles, static optimization and joint reactions in one call.

Per frame (Blajer 2013 Sect. 3): the formulation (Eq. 15 projected, or Eq. 13 full) gives the ground reaction and
the 13 hinge torques; in single-support frames the supporting leg's torques are distributed into its muscles
(Eq. 19) and its joint reactions follow (Eq. 20). Frames are independent: long inputs are solved chunk by chunk
(:mod:`jumper.analysis.chunks`) into preallocated results.
"""

from __future__ import annotations

from dataclasses import fields
from numbers import Real

import numpy as np

from jumper.analysis.chunks import Progress, blocks, check_workers, chunk_size, run_chunks
from jumper.analysis.solution import InverseDynamicsSolution
from jumper.dynamics import determinate
from jumper.dynamics.muscle_paths import WRAPPINGS
from jumper.dynamics.static_optimization import CRITERIA
from jumper.dynamics.supporting_leg import analyze_leg
from jumper.errors import JumperError
from jumper.model.kinematics import check_p
from jumper.model.loading import JumperModel
from jumper.model.names import LEG_JOINTS, N_MUSCLES
from jumper.model.vocabulary import CODE_DTYPE, SIDES, Status, Support, support_codes

FORMULATIONS = {"projected": determinate.projected, "full": determinate.full}
"""Name -> function of the determinate problem: Eq. 15 (projected, default) or Eq. 13 (full, with lambda*)."""


def check_options(formulation, criterion, wrapping) -> None:
    """Raise :class:`JumperError` naming the accepted values of an unknown option.

    Parameters
    ----------
    formulation, criterion, wrapping : str
        Names to look up in :data:`FORMULATIONS`, ``CRITERIA`` and ``WRAPPINGS``.
    """
    for name, value, known in (("formulation", formulation, tuple(FORMULATIONS)),
                               ("criterion", criterion, tuple(CRITERIA)),
                               ("wrapping", wrapping, WRAPPINGS[:2])):
        if value not in known:
            raise JumperError(f"{name} must be one of {known}, got {value!r}")


def check_arguments(model, n: int, reserve_weight, time) -> np.ndarray | None:
    """Check the arguments of :func:`inverse_dynamics` that are not coordinates; return the times as floats.

    Parameters
    ----------
    model : JumperModel
        Must be a loaded model (a path is refused: load it with :func:`jumper.load_model` first).
    n : int
        Number of frames N.
    reserve_weight : float or None
        Must be a real, finite number > 0 [MPa^3 / (N m)^2], or None.
    time : array (N,) or None
        Sample times [s]: N finite real numbers.

    Returns
    -------
    ndarray (N,) or None
        ``time`` as floats.
    """
    if not isinstance(model, JumperModel):
        raise JumperError(f"model must be a JumperModel (load it with jumper.load_model), got {type(model).__name__} "
                          f"({model!r})")
    if reserve_weight is not None:
        if not isinstance(reserve_weight, Real) or isinstance(reserve_weight, bool):
            raise JumperError(f"reserve_weight must be a number [MPa^3 / (N m)^2] or None, got "
                              f"{type(reserve_weight).__name__} ({reserve_weight!r})")
        weight = float(reserve_weight)
        if not (np.isfinite(weight) and weight > 0):
            raise JumperError(f"reserve_weight must be a number > 0 and finite [MPa^3 / (N m)^2], got {reserve_weight!r}")
    if time is None:
        return None
    t = np.asarray(time)
    if t.dtype.kind not in "iuf" or t.ndim != 1:
        raise JumperError(f"time must be a 1-D array of real sample times [s], got dtype {t.dtype} and shape {t.shape}")
    if len(t) != n:
        raise JumperError(f"time has {len(t)} samples for {n} frames")
    t = t.astype(float)
    bad = ~np.isfinite(t)
    if bad.any():
        raise JumperError(f"time is not finite at frame {int(np.argmax(bad))} ({t[bad][0]!r})")
    return t


def inverse_dynamics(model, p, p_ddot, support, *, formulation="projected", muscles=True, criterion="cubic",
                     wrapping="always", reserve_weight=None, time=None, synthetic=False, workers=1,
                     progress: Progress | None = None) -> InverseDynamicsSolution:
    """Inverse dynamics of the jumper for N frames (the public contract, docs/architecture.md).

    Parameters
    ----------
    model : JumperModel
        The loaded model (:func:`jumper.load_model`).
    p, p_ddot : array, shape (N, 42) or (42,)
        Absolute coordinates [m, rad] and their second derivatives [m/s^2, rad/s^2], segment order.
    support : str, Support, or sequence of them
        "right", "left", "flight" or "double" (or :class:`~jumper.model.vocabulary.Support` codes), for all frames
        or per frame. Double support without measured forces is indeterminate: its frames are flagged
        ``Status.INDETERMINATE`` and their results are NaN.
    formulation : str
        A name of :data:`FORMULATIONS`: "projected" (Eq. 15, default) or "full" (Eq. 13, also fills
        ``rigid_reactions``).
    muscles : bool
        Run the muscle analysis (Eqs. 18-20) on supporting frames when the model has a muscle file.
    criterion : str
        A name of :data:`jumper.dynamics.static_optimization.CRITERIA`: "cubic" (the paper's sum sigma^3), ...
    wrapping : str
        "always" (literal reading of the paper) or "conditional".
    reserve_weight : float, optional
        Add penalized reserve torques so that frames beyond the muscles' capacity stay solvable (reported).
    time : array (N,), optional
        Sample times [s], carried into the results.
    synthetic : bool
        Mark the results as coming from a synthetic motion (written into every output).
    workers : int
        Threads solving chunks of long inputs side by side (default 1: no thread is started).
    progress : callable, optional
        ``progress(frames_done, frames_total)`` after each chunk.

    Returns
    -------
    InverseDynamicsSolution
    """
    p = check_p(p, "p")
    p_ddot = check_p(p_ddot, "p_ddot")
    if p.shape != p_ddot.shape:
        raise JumperError(f"p has {p.shape[0]} frames but p_ddot has {p_ddot.shape[0]}")
    check_options(formulation, criterion, wrapping)
    n = p.shape[0]
    time = check_arguments(model, n, reserve_weight, time)
    codes = support_codes(support, n)
    options = dict(formulation=formulation, muscles=muscles, criterion=criterion, wrapping=wrapping,
                   reserve_weight=reserve_weight, synthetic=synthetic)
    size = chunk_size(n, check_workers(workers))
    if size < n:
        parts = ((s, min(s + size, n), p[s : s + size], p_ddot[s : s + size]) for s in range(0, n, size))
        return inverse_dynamics_chunks(model, n, parts, codes, time=time, workers=workers, progress=progress,
                                       **options)
    return solve_frames(model, p, p_ddot, codes, time=time, **options)


def solve_frames(model, p, p_ddot, codes, *, formulation="projected", muscles=True, criterion="cubic",
                 wrapping="always", reserve_weight=None, time=None, synthetic=False) -> InverseDynamicsSolution:
    """Solve the inverse dynamics of checked inputs in one piece: p, p_ddot (N, 42), codes (N,) of Support.

    Parameters are those of :func:`inverse_dynamics` (``codes`` already converted by
    :func:`~jumper.model.vocabulary.support_codes`).
    """
    n = p.shape[0]
    # per-frame stages block by block (cache-sized, the same bits as one pass); double support comes back NaN, flagged
    # indeterminate
    det = determinate.join([FORMULATIONS[formulation](model, p[a:b], p_ddot[a:b], codes[a:b]) for a, b in blocks(n)])
    n_mus = len(model.muscles.muscles) if model.muscles is not None else N_MUSCLES
    widths = {"forces": (n_mus,), "stresses": (n_mus,), "arms": (3, n_mus), "reactions": (6,), "optimality": (2,)}
    if reserve_weight is not None:
        widths["reserve"] = (3,)
    out: dict[str, np.ndarray] = {}  # (N, ...) results, NaN where no leg was solved
    status = np.full(n, Status.OK, dtype=CODE_DTYPE)
    status[codes == Support.FLIGHT] = Status.FLIGHT
    do_muscles = muscles and model.muscles is not None
    if not do_muscles:
        status[(codes == Support.RIGHT) | (codes == Support.LEFT)] = \
            Status.NO_MUSCLE_MODEL if model.muscles is None else Status.MUSCLES_OFF
    for side in SIDES if do_muscles else ():
        rows = np.flatnonzero(codes == Support.of_side(side))
        if rows.size == 0:
            continue
        sel = slice(None) if rows.size == n else rows  # every frame on this leg: views, not gathered copies
        leg = analyze_leg(model, side, det.joint_positions[sel], det.theta[sel],
                          det.joint_torques[sel][:, list(LEG_JOINTS[side])], det.segment_forces[sel],
                          det.ground_reaction[sel, :2], criterion, wrapping, reserve_weight, blocks(rows.size))
        so = leg.optimization
        status[sel] = so.status
        values = {"forces": leg.forces, "stresses": so.sigma, "arms": leg.geometry.moment_arms,
                  "reactions": leg.reactions, "optimality": np.column_stack((so.primal_residual, so.dual_residual))}
        if reserve_weight is not None:
            values["reserve"] = so.reserve
        if rows.size == n:  # the one leg of every frame: its arrays are the results
            out.update(values)
            continue
        for name, value in values.items():
            if name not in out:
                out[name] = np.full((n, *widths[name]), np.nan)
            out[name][rows] = value
    for name, width in widths.items():
        if name not in out:
            out[name] = np.full((n, *width), np.nan)
    if det.indeterminate is not None:
        status[det.indeterminate] = Status.INDETERMINATE
    return InverseDynamicsSolution(
        model=model, support=codes.astype(CODE_DTYPE), ground_reaction=det.ground_reaction, residual=det.residual,
        joint_torques=det.joint_torques, muscle_forces=out["forces"], moment_arms=out["arms"],
        joint_reactions=out["reactions"],
        status=status, contact_point=det.contact_point, q=det.q, constraint_violation=det.constraint_violation,
        time=None if time is None else np.asarray(time, dtype=float), rigid_reactions=det.rigid_reactions,
        muscle_stresses=out["stresses"], reserve_torques=out.get("reserve"), optimality=out["optimality"],
        formulation=formulation,
        synthetic=synthetic,
    )


def inverse_dynamics_chunks(model, n: int, chunks, support, *, time=None, workers: int = 1,
                            progress: Progress | None = None, **options) -> InverseDynamicsSolution:
    """:func:`inverse_dynamics` of N frames given chunk by chunk, into preallocated results.

    Parameters
    ----------
    model : JumperModel
        The loaded model.
    n : int
        Number of frames N.
    chunks : iterable
        Yields (start, stop, p[start:stop], p_ddot[start:stop]) covering 0..N in order (e.g.
        :func:`jumper.recordings.filtering.butterworth_chunks`).
    support : str, Support, or sequence of them
        As in :func:`inverse_dynamics`, for all N frames.
    time : array (N,), optional
        Sample times [s].
    workers : int
        Threads solving chunks side by side (default 1).
    progress : callable, optional
        ``progress(frames_done, n)`` after each chunk.
    **options
        The keyword options of :func:`inverse_dynamics` (formulation, muscles, criterion, ...).
    """
    t = check_arguments(model, n, options.get("reserve_weight"), time)
    codes = support_codes(support, n)
    check_options(options.get("formulation", "projected"), options.get("criterion", "cubic"),
                  options.get("wrapping", "always"))
    joined: dict = {}

    def solve(start, stop, p_part, p_ddot_part):
        return solve_frames(model, check_p(p_part, "p"), check_p(p_ddot_part, "p_ddot"), codes[start:stop],
                            time=None if t is None else t[start:stop], **options)

    def store(start, stop, part):
        for f in fields(InverseDynamicsSolution):
            value = getattr(part, f.name)
            if isinstance(value, np.ndarray):
                if start == 0:
                    joined[f.name] = np.empty((n, *value.shape[1:]), dtype=value.dtype)
                joined[f.name][start:stop] = value
            elif start == 0 and f.name != "extra":
                joined[f.name] = value

    run_chunks(n, chunks, solve, store, workers, progress)
    return InverseDynamicsSolution(**joined)
