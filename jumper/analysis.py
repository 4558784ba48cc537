"""From base-point trajectories to the full inverse-dynamics solution (Blajer 2013 Sect. 4.2 then Sect. 3).

markers -> p (Sect. 4.2, xi_C rescaled) -> zero-phase Butterworth (2nd order, 10 Hz) -> p_ddot by Eq. 21 ->
:func:`jumper.inverse_dynamics` (determinate, muscles, static optimization, joint reactions).
"""

from __future__ import annotations

import numpy as np

from jumper.errors import JumperError
from jumper.recordings.base_points import base_points_to_p
from jumper.recordings.filtering import butterworth, butterworth_chunks, second_difference, smoothing_spline


def sampling_rate(t) -> float:
    """Rate [Hz] of evenly spaced times t (N,) [s]; uneven spacing raises :class:`JumperError`."""
    dt = np.diff(t)
    # evenly spaced up to the rounding of the file's time column (1 ms: 60 Hz files store 0.017, 0.033, ...)
    if np.any(np.abs(dt - dt.mean()) > max(1e-6 * dt.mean(), 1e-3)):
        k = int(np.argmax(np.abs(dt - dt.mean())))
        raise JumperError(f"samples must be evenly spaced in time (resample first): frames {k}-{k + 1} are "
                          f"{dt[k]:.6g} s apart, the mean step is {dt.mean():.6g} s")
    return 1.0 / dt.mean()


def coordinates_from_points(model, t, points, cutoff=10.0, smoothing="butterworth"):
    """Smoothed p (N, 42) and p_ddot (N, 42) from base points {name: (N, 2)} sampled at times t [s]."""
    rate = sampling_rate(t)
    p_raw, _ = base_points_to_p(model, points)
    if smoothing == "butterworth":
        p = butterworth(p_raw, rate, cutoff)
        p_ddot = second_difference(p, 1.0 / rate)
    elif smoothing == "spline":
        p, p_ddot = smoothing_spline(p_raw, t)
    else:
        raise JumperError(f"smoothing must be 'butterworth' or 'spline', got {smoothing!r}")
    return p, p_ddot


def analyze_points(model, t, points, support, cutoff=10.0, smoothing="butterworth", synthetic=False, **options):
    """Run the whole analysis on base points; ``support`` per frame. Returns an InverseDynamicsSolution."""
    import jumper
    from jumper.pipeline import chunk_size, inverse_dynamics_chunks

    size = chunk_size(len(t))
    if smoothing == "butterworth" and size < len(t):  # long records: p, filter and solve window by window
        chunks = butterworth_chunks(_WindowedCoordinates(model, points), sampling_rate(t), cutoff, size)
        return inverse_dynamics_chunks(model, len(t), chunks, support, time=t, synthetic=synthetic, **options)
    p, p_ddot = coordinates_from_points(model, t, points, cutoff, smoothing)
    return jumper.inverse_dynamics(model, p, p_ddot, support, time=t, synthetic=synthetic, **options)


class _WindowedCoordinates:
    """Raw p (N, 42) of base points, computed window by window on slicing (``x[lo:hi]``, windows in order).

    Each window's segment angles are unwrapped on their own, then shifted by the multiple of 2 pi that makes its
    first frame continue the previous window (windows overlap), so the concatenation is the whole-record p.
    Non-finite points are refused up front, naming the point and the frame.
    """

    def __init__(self, model, points):
        self.model, self.points = model, points
        for name, xy in points.items():
            bad = ~np.isfinite(np.asarray(xy, dtype=float)).all(axis=1)
            if bad.any():
                raise JumperError(f"base point {name}: non-finite coordinate at frame {int(np.argmax(bad))}")
        self.previous: tuple[int, np.ndarray] | None = None  # (first frame, angles) of the last window

    def __len__(self):
        return len(next(iter(self.points.values())))

    def __getitem__(self, window: slice) -> np.ndarray:
        lo, hi = window.start, window.stop
        p, _ = base_points_to_p(self.model, {k: v[lo:hi] for k, v in self.points.items()}, first_frame=lo)
        if self.previous is not None:
            first, theta = self.previous
            turns = np.round((theta[lo - first] - p[0, 2::3]) / (2 * np.pi))
            p[:, 2::3] += 2 * np.pi * turns
        self.previous = (lo, p[:, 2::3].copy())
        return p


def analyze_recording(model, markers_path, mapping_path=None, forces_path=None, cutoff=10.0, out_dir=None,
                      reserve_weight=None):
    """``jumper analyze``: a recording with plates -> results.csv, summary.txt and panels.png in ``out_dir``.

    Single-support frames get the determinate solution (ground reaction computed, muscles, joint reactions);
    double-support frames get the measured-force mode (torques from the plates, status "double: measured forces");
    frames without load are flight. Without plates the support schedule comes from the feet's kinematics
    (:mod:`jumper.recordings.contacts`); double support is then indeterminate: flagged, its results NaN.
    """
    from pathlib import Path

    import jumper
    from jumper.dynamics.measured import contact_points, measured_force_dynamics
    from jumper.plots import phase_panels
    from jumper.recordings.markers_csv import read_markers_csv
    from jumper.recordings.plates import foot_wrenches
    from jumper.validation import load_points, load_trial

    markers_path = Path(markers_path)
    synthetic = False
    if markers_path.suffix.lower() == ".csv":
        t, points, support, comment = read_markers_csv(markers_path)
        synthetic = "SYNTHETIC" in comment
        estimated, feet = [], None
    elif mapping_path is None:
        raise JumperError(f"{markers_path}: --mapping is needed for a .trc/.c3d recording")
    elif forces_path is None:
        data, points, estimated, _, _ = load_points(model, markers_path, mapping_path)
        t, support, feet = data.time, None, None
    else:
        data, points, estimated, plates, support, owners = load_trial(model, markers_path, forces_path, mapping_path)
        t = data.time
        feet = (plates, owners)
    kinematic = support is None
    if kinematic:
        from jumper.recordings.contacts import support_from_kinematics

        support = support_from_kinematics(t, points)
    single = np.where(np.isin(support, ("right", "left")), support, "flight")
    if feet is None:  # no plates: p is not needed afterwards, so long records run window by window
        sol = analyze_points(model, t, points, single, cutoff, synthetic=synthetic, reserve_weight=reserve_weight)
    else:
        p, p_ddot = coordinates_from_points(model, t, points, cutoff)
        sol = jumper.inverse_dynamics(model, p, p_ddot, single, time=t, synthetic=synthetic,
                                      reserve_weight=reserve_weight)
        wrenches = foot_wrenches(feet[0], feet[1], contact_points(model, p))
        tau, residual = measured_force_dynamics(model, p, p_ddot, wrenches)
        double = support == "double"
        sol.joint_torques[double] = tau[double]
        sol.residual[double] = residual[double]
        sol.extra["measured_feet"] = wrenches
        if double.any() and model.muscles is not None:
            _double_support_muscles(model, sol, p_ddot, double, wrenches, reserve_weight)
    if kinematic:
        double = support == "double"
        for name in ("ground_reaction", "joint_torques", "muscle_forces", "joint_reactions", "residual"):
            getattr(sol, name)[double] = np.nan
        sol.status[double] = "indeterminate: double support, no plates"
    out = Path(out_dir) if out_dir else Path("out") / markers_path.stem
    out.mkdir(parents=True, exist_ok=True)
    sol.to_csv(out / "results.csv")
    sol.to_sto(out / "results.sto")
    phase_panels(sol, out / "panels.png", markers_path.name, synthetic=synthetic)
    counts = {k: int((support == k).sum()) for k in ("flight", "right", "left", "double")}
    counts["source"] = "feet kinematics" if kinematic else ("plates" if feet is not None else "file")
    lines = [f"input: {markers_path}", f"frames: {len(t)} at {1 / np.diff(t).mean():.1f} Hz; support: {counts}",
             f"estimated base points (flagged): {', '.join(estimated) or 'none'}",
             f"largest hinge opening (joint-constraint violation): {sol.constraint_violation.max() * 1e3:.1f} mm",
             f"muscle frames not solved: {int(np.isin(sol.status, ['infeasible', 'not converged']).sum())}"]
    (out / "summary.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return sol, out


def _double_support_muscles(model, sol, p_ddot, double, wrenches, reserve_weight=None):
    """Muscles and joint reactions of the more loaded leg in double support, from the measured-force torques.

    The contract fields hold one supporting leg: in double support it is the leg whose plate carries more of the
    vertical force; its status says so. The other leg is not analyzed (the 14-segment model has one muscle set).
    """
    from jumper.dynamics.determinate import segment_loads
    from jumper.dynamics.supporting_leg import analyze_leg
    from jumper.model.kinematics import point_position
    from jumper.model.names import LEG_JOINTS, LEG_SEGMENTS

    O, theta = sol.configuration()  # the configuration the solution was computed on
    F_seg, _ = segment_loads(model, p_ddot)
    right_more = wrenches["right"][:, 1] >= wrenches["left"][:, 1]
    for side in ("right", "left"):
        rows = np.flatnonzero(double & (right_more if side == "right" else ~right_more))
        if rows.size == 0:
            continue
        leg = analyze_leg(model, side, O[rows], theta[rows], sol.joint_torques[rows][:, list(LEG_JOINTS[side])],
                          F_seg[rows], wrenches[side][rows, :2], reserve_weight=reserve_weight)
        sol.muscle_forces[rows], sol.moment_arms[rows] = leg.forces, leg.geometry.moment_arms
        if sol.reserve_torques is not None:
            sol.reserve_torques[rows] = leg.optimization.reserve
        sol.joint_reactions[rows] = leg.reactions
        sol.ground_reaction[rows] = wrenches[side][rows]
        sol.contact_point[rows] = point_position(model, O[rows], theta[rows], LEG_SEGMENTS[side][2],
                                                 model.contact_xy[side])
        status = leg.optimization.status
        sol.status[rows] = np.where(status == "ok", f"double: measured forces, {side} leg", status)
