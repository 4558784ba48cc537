"""``jumper.inverse_dynamics``: determinate problem, muscles, static optimization and joint reactions in one call."""

from __future__ import annotations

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
CHUNK = 50_000
"""Frames processed at once: longer inputs are cut into chunks so that working memory stays bounded."""


def support_codes(support, n: int) -> np.ndarray:
    """Per-frame support codes (N,) (0 flight, 1 right, 2 left) from a label or a length-N sequence of labels."""
    if isinstance(support, str):
        labels = [support] * n
    else:
        try:
            labels = list(support)
        except TypeError:
            raise JumperError(f"support must be a label or a sequence of labels, got {support!r}") from None
        if len(labels) != n:
            raise JumperError(f"support has {len(labels)} labels for {n} frames")
    codes = np.empty(n, dtype=int)
    for k, label in enumerate(labels):
        if label not in SUPPORTS:
            raise JumperError(f"frame {k}: unknown support label {label!r} (expected one of {SUPPORTS})")
        codes[k] = SUPPORTS.index(label)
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
    if n > CHUNK:
        return _chunked(model, p, p_ddot, codes, time, formulation=formulation, muscles=muscles, criterion=criterion,
                        wrapping=wrapping, reserve_weight=reserve_weight, synthetic=synthetic)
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
        support=np.array(SUPPORTS, dtype=object)[codes].astype(str),
        ground_reaction=det.ground_reaction,
        residual=det.residual,
        joint_torques=det.joint_torques,
        muscle_forces=forces,
        moment_arms=arms,
        joint_reactions=reactions,
        status=status.astype("U48"),  # room for the longest status text (no silent truncation)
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
        extra={"joint_positions": det.joint_positions, "theta": det.theta, "Q": det.Q},
    )


def _chunked(model, p, p_ddot, codes, time, **options) -> InverseDynamicsSolution:
    """Run :func:`inverse_dynamics` chunk by chunk (every frame is independent) into preallocated results."""
    import sys
    from dataclasses import fields

    labels = np.array(SUPPORTS, dtype=object)[codes]
    n = len(p)
    joined: dict = {}
    for start in range(0, n, CHUNK):
        if sys.stderr.isatty():  # a progress line on long inputs, only for a person watching
            print(f"\rjumper: frames {start}/{n}", end="", file=sys.stderr, flush=True)
        stop = min(start + CHUNK, n)
        part = inverse_dynamics(model, p[start:stop], p_ddot[start:stop], list(labels[start:stop]),
                                time=None if time is None else np.asarray(time)[start:stop], **options)
        for f in fields(InverseDynamicsSolution):
            value = getattr(part, f.name)
            if isinstance(value, np.ndarray):
                if start == 0:
                    joined[f.name] = np.empty((n, *value.shape[1:]), dtype=value.dtype)
                joined[f.name][start:stop] = value
            elif f.name == "extra":
                for key, arr in value.items():
                    if start == 0:
                        joined.setdefault("extra", {})[key] = np.empty((n, *arr.shape[1:]), dtype=arr.dtype)
                    joined["extra"][key][start:stop] = arr
            elif start == 0:
                joined[f.name] = value
        del part
    if sys.stderr.isatty():
        print(f"\rjumper: frames {n}/{n}", file=sys.stderr)
    return InverseDynamicsSolution(**joined)
