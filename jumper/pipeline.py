"""``jumper.inverse_dynamics``: determinate problem, muscles, static optimization and joint reactions in one call."""

from __future__ import annotations

from contextvars import ContextVar
from dataclasses import fields

import numpy as np

from jumper.dynamics import determinate
from jumper.dynamics.muscle_paths import WRAPPINGS
from jumper.dynamics.static_optimization import CRITERIA
from jumper.dynamics.supporting_leg import analyze_leg
from jumper.errors import JumperError
from jumper.model.kinematics import check_p
from jumper.model.names import LEG_JOINTS, SUPPORTS
from jumper.results import InverseDynamicsSolution

FORMULATIONS = ("projected", "full")
CHUNK = 10_000
"""Frames processed at once: longer inputs are cut into chunks so that working memory stays bounded; 10^4 frames
already amortize the per-call overhead (measured: 5 000 to 50 000 cost the same)."""


PARALLEL_MIN = 4_000
"""From this many frames on, inputs of at most CHUNK frames are still split into one chunk per thread."""
_IN_CHUNK: ContextVar[bool] = ContextVar("jumper_in_chunk", default=False)  # set while a chunk is being solved


def chunk_size(n: int) -> int:
    """Frames per chunk for N frames (N: one call).

    CHUNK for inputs longer than that; one chunk per thread from PARALLEL_MIN frames on when there are several
    threads; always N inside a chunk (chunks are never cut again).
    """
    if _IN_CHUNK.get():
        return n
    if n > CHUNK:
        return CHUNK
    threads = worker_count()
    if threads > 1 and n >= PARALLEL_MIN:
        return -(-n // threads)
    return n


def worker_count() -> int:
    """Threads that solve chunks side by side: ``JUMPER_THREADS``, default the machine's cores (at most 4).

    Measured on 2 cores (docs/benchmarks.md): 40-42 against 49-53 us/frame for one thread on 6*10^4 frames.
    """
    import os

    text = os.environ.get("JUMPER_THREADS", str(min(os.cpu_count() or 1, 4)))
    try:
        count = int(text)
    except ValueError:
        raise JumperError(f"JUMPER_THREADS must be a whole number of threads, got {text!r}") from None
    if not 1 <= count <= 64:
        raise JumperError(f"JUMPER_THREADS must be between 1 and 64, got {count}")
    return count


def support_codes(support, n: int) -> np.ndarray:
    """Per-frame support codes (N,) (0 flight, 1 right, 2 left) from a label or a length-N sequence of labels.

    Vectorized (one comparison per label kind), since every chunk of a long input checks its labels again.
    """
    if isinstance(support, str):
        labels = np.full(n, support, dtype=object)
    else:
        try:
            labels = support if isinstance(support, np.ndarray) else np.array(list(support), dtype=object)
        except TypeError:
            raise JumperError(f"support must be a label or a sequence of labels, got {support!r}") from None
        if labels.ndim != 1:
            raise JumperError(f"support must be a label or a sequence of labels, got an array of shape {labels.shape}")
        if len(labels) != n:
            raise JumperError(f"support has {len(labels)} labels for {n} frames")
    codes = np.full(n, -1)
    for code, label in enumerate(SUPPORTS):
        codes[labels == label] = code
    if np.any(codes < 0):
        k = int(np.argmax(codes < 0))
        label = labels[k].item() if isinstance(labels[k], np.generic) else labels[k]  # np.str_ -> str in the text
        raise JumperError(f"frame {k}: unknown support label {label!r} (expected one of {SUPPORTS})")
    return codes


def inverse_dynamics(model, p, p_ddot, support, *, formulation="projected", muscles=True, criterion="cubic",
                     wrapping="always", reserve_weight=None, time=None, synthetic=False) -> InverseDynamicsSolution:
    """Inverse dynamics of the jumper for N frames (design section 3).

    Parameters
    ----------
    model : JumperModel
    p, p_ddot : array, shape (N, 42) or (42,)
        Absolute coordinates [m, rad] and their second derivatives [m/s^2, rad/s^2], segment order.
    support : str or sequence of str
        "right", "left" or "flight", for all frames or per frame.
    formulation : "projected" (Eq. 15, default) or "full" (Eq. 13, also fills ``rigid_reactions``)
    muscles : bool
        Run the muscle analysis (Eqs. 18-20) on supporting frames when the model has a muscle file.
    criterion : "cubic" (Eq. 19, sum sigma^3), "squared" or "minmax"
    wrapping : "always" (literal reading of the paper) or "conditional"
    reserve_weight : float, optional
        Add penalized reserve torques so that frames beyond the muscles' capacity stay solvable (reported).
    time : array (N,), optional
        Sample times [s], carried into the results.
    synthetic : bool
        Mark the results as coming from a synthetic motion (written into every output).

    Returns
    -------
    InverseDynamicsSolution
    """
    p = check_p(p, "p")
    p_ddot = check_p(p_ddot, "p_ddot")
    if p.shape != p_ddot.shape:
        raise JumperError(f"p has {p.shape[0]} frames but p_ddot has {p_ddot.shape[0]}")
    if formulation not in FORMULATIONS:
        raise JumperError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
    if criterion not in CRITERIA:
        raise JumperError(f"criterion must be one of {CRITERIA}, got {criterion!r}")
    if wrapping not in WRAPPINGS[:2]:
        raise JumperError(f"wrapping must be 'always' or 'conditional', got {wrapping!r}")
    n = p.shape[0]
    codes = support_codes(support, n)
    size = chunk_size(n)
    if size < n:
        parts = ((s, min(s + size, n), p[s : s + size], p_ddot[s : s + size]) for s in range(0, n, size))
        return inverse_dynamics_chunks(model, n, parts, np.array(SUPPORTS)[codes], time=time, formulation=formulation,
                                       muscles=muscles, criterion=criterion, wrapping=wrapping,
                                       reserve_weight=reserve_weight, synthetic=synthetic)
    det = determinate.projected(model, p, p_ddot, codes) if formulation == "projected" else \
        determinate.full(model, p, p_ddot, codes)

    n_mus = len(model.muscles.muscles) if model.muscles is not None else 9
    forces = np.full((n, n_mus), np.nan)
    stresses = np.full((n, n_mus), np.nan)
    arms = np.full((n, 3, n_mus), np.nan)
    reactions = np.full((n, 6), np.nan)
    reserve = np.full((n, 3), np.nan) if reserve_weight is not None else None
    optimality = np.full((n, 2), np.nan)
    status = np.where(codes == 0, "flight", "ok").astype(object)
    do_muscles = muscles and model.muscles is not None
    if not do_muscles:
        status[codes != 0] = "no muscle model" if model.muscles is None else "muscles off"
    F_seg = det.segment_forces
    for side, code in (("right", 1), ("left", 2)):
        rows = np.flatnonzero(codes == code)
        if rows.size == 0:
            continue
        if not do_muscles:
            continue
        leg = analyze_leg(model, side, det.joint_positions[rows], det.theta[rows],
                          det.joint_torques[rows][:, list(LEG_JOINTS[side])], F_seg[rows],
                          det.ground_reaction[rows, :2], criterion, wrapping, reserve_weight)
        so = leg.optimization
        arms[rows] = leg.geometry.moment_arms
        stresses[rows] = so.sigma
        forces[rows] = leg.forces
        status[rows] = so.status
        optimality[rows] = np.column_stack((so.primal_residual, so.dual_residual))
        if reserve is not None:
            reserve[rows] = so.reserve
        reactions[rows] = leg.reactions
    return InverseDynamicsSolution(
        model=model,
        # one width for every label, so chunks joined into the first one's array are never truncated
        support=np.array(SUPPORTS)[codes].astype(f"U{max(map(len, SUPPORTS))}"),
        ground_reaction=det.ground_reaction,
        residual=det.residual,
        joint_torques=det.joint_torques,
        muscle_forces=forces,
        moment_arms=arms,
        joint_reactions=reactions,
        status=status,  # object array of str: no width to truncate a longer status written later
        contact_point=det.contact_point,
        q=det.q,
        constraint_violation=det.constraint_violation,
        time=None if time is None else np.asarray(time, dtype=float),
        rigid_reactions=det.rigid_reactions,
        muscle_stresses=stresses,
        reserve_torques=reserve,
        optimality=optimality,
        formulation=formulation,
        synthetic=synthetic,
    )


def inverse_dynamics_chunks(model, n: int, chunks, support, *, time=None, workers: int | None = None,
                            **options) -> InverseDynamicsSolution:
    """:func:`inverse_dynamics` of N frames given chunk by chunk, into preallocated results.

    ``chunks`` yields (start, stop, p[start:stop], p_ddot[start:stop]) covering 0..N in order (e.g.
    :func:`jumper.recordings.filtering.butterworth_chunks`). Every frame is independent, so the result equals one
    call on the whole arrays; ``workers`` threads (default :func:`worker_count`) solve chunks side by side with at
    most ``workers`` chunks in flight.
    """
    import sys
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    labels = np.array(SUPPORTS, dtype=object)[support_codes(support, n)]
    workers = workers or worker_count()
    joined: dict = {}
    done = 0

    def solve(start, stop, p_part, p_ddot_part):
        token = _IN_CHUNK.set(True)  # in this thread: solve the chunk whole
        try:
            return start, stop, inverse_dynamics(model, p_part, p_ddot_part, labels[start:stop],
                                                 time=None if time is None else np.asarray(time)[start:stop],
                                                 **options)
        except JumperError as exc:  # frame numbers in the message count from the chunk's first frame
            raise JumperError(f"chunk of frames {start}-{stop - 1} (frame numbers below count from {start}): "
                              f"{exc}") from None
        finally:
            _IN_CHUNK.reset(token)

    def store(start, stop, part):
        for f in fields(InverseDynamicsSolution):
            value = getattr(part, f.name)
            if isinstance(value, np.ndarray):
                if start == 0:
                    joined[f.name] = np.empty((n, *value.shape[1:]), dtype=value.dtype)
                joined[f.name][start:stop] = value
            elif start == 0 and f.name != "extra":
                joined[f.name] = value
        if sys.stderr.isatty():  # a progress line on long inputs, only for a person watching
            print(f"\rjumper: frames {stop}/{n}", end="" if stop < n else "\n", file=sys.stderr, flush=True)

    def in_order(chunks):
        nonlocal done
        for start, stop, p_part, p_ddot_part in chunks:
            if start != done:
                raise JumperError(f"chunks must cover the frames in order: expected frame {done}, got {start}")
            done = stop
            yield start, stop, p_part, p_ddot_part

    if workers == 1:
        for chunk in in_order(chunks):
            store(*solve(*chunk))
    else:
        with ThreadPoolExecutor(workers) as pool:
            pending: deque = deque()
            for chunk in in_order(chunks):
                pending.append(pool.submit(solve, *chunk))
                if len(pending) >= workers:
                    store(*pending.popleft().result())
            while pending:
                store(*pending.popleft().result())
    if done != n:
        raise JumperError(f"chunks covered {done} of {n} frames")
    return InverseDynamicsSolution(**joined)
