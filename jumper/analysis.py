"""From base-point trajectories to the full inverse-dynamics solution (Blajer 2013 Sect. 4.2 then Sect. 3).

markers -> p (Sect. 4.2, xi_C rescaled) -> zero-phase Butterworth (2nd order, 10 Hz) -> p_ddot by Eq. 21 ->
:func:`jumper.inverse_dynamics` (determinate, muscles, static optimization, joint reactions).
"""

from __future__ import annotations

import numpy as np

from jumper.errors import JumperError
from jumper.recordings.base_points import base_points_to_p
from jumper.recordings.filtering import butterworth, second_difference, smoothing_spline


def coordinates_from_points(model, t, points, cutoff=10.0, smoothing="butterworth"):
    """Smoothed p (N, 42) and p_ddot (N, 42) from base points {name: (N, 2)} sampled at times t [s]."""
    dt = np.diff(t)
    if np.any(np.abs(dt - dt.mean()) > 1e-6 * dt.mean()):
        raise JumperError("samples must be evenly spaced in time (resample first)")
    rate = 1.0 / dt.mean()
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

    p, p_ddot = coordinates_from_points(model, t, points, cutoff, smoothing)
    return jumper.inverse_dynamics(model, p, p_ddot, support, time=t, synthetic=synthetic, **options)
