"""Smoothing and differentiation of sampled coordinates (Blajer 2013, Sect. 4.2).

* :func:`butterworth` - zero-phase low-pass Butterworth (default 2nd order, 10 Hz, as in the paper), applied
  forward and backward (``scipy.signal.filtfilt``; the effective response is then 4th order with the cut-off
  attenuated to -6 dB). Edges: the signal is extended by odd reflection about its end values over
  ``3 * max(len(a), len(b))`` samples (filtfilt's ``padtype="odd"``), which preserves the end value and slope.
* :func:`butterworth_columns` - the same filter with a cut-off of its own for every column (e.g. the ones that
  :mod:`jumper.recordings.cutoff` chooses by residual analysis).
* :func:`butterworth_chunks` - the same filter and Eq. 21 on a long record, window by window: each window reaches
  ``settling_samples`` past its chunk on both sides, so the chunk equals the whole-record result to ~1e-14 of the
  signal (the start-up transient of a window decays as r^k, r the largest pole radius) while memory stays bounded.
* :func:`second_difference` - Eq. 21, central second differences; the first and last samples use the second-order
  one-sided formula, so no frame is dropped.
* :func:`smoothing_spline` - an alternative: cubic smoothing splines with a roughness penalty chosen by generalized
  cross-validation per column (Woltring 1986; :mod:`jumper.recordings.smoothing_splines`), differentiated
  analytically. It minimizes sum_k (x_k - s(t_k))^2 + lam int s''(t)^2 dt, which on evenly spaced
  samples (step dt) acts as the zero-phase low-pass 1 / (1 + (f / f_c)^4) - the magnitude of the paper's
  forward-backward 2nd-order Butterworth - with f_c = (lam dt)^(-1/4) / (2 pi) (:func:`spline_cutoff`). The
  spline is natural: its second derivative is 0 at the first and last sample, so accelerations near the ends
  are pulled towards 0 (Woltring's quintic splines avoid that).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.signal import butter, lfilter, lfilter_zi

from jumper.errors import JumperError
from jumper.recordings.smoothing_splines import smoothing_splines


def uneven_step(t) -> int | None:
    """Index k of the first step t[k+1] - t[k] that is not the mean step, or None when t is evenly spaced.

    Evenly spaced up to the rounding of a file's time column: a step may differ from the mean by
    max(1e-6 mean, min(1 ms, mean / 4)). The 1 ms is the rounding of times stored to the millisecond (60 Hz files
    store 0.017, 0.033, ...: steps off by up to 0.67 ms); the quarter step keeps a dropped frame visible at high
    rates, where it lengthens one step by a whole mean step (1 ms at 1 kHz, which a fixed 1 ms let through).
    Times written to a resolution of at most a quarter step pass: every shared recording does (60 Hz to 1 ms,
    600 Hz to 0.1 ms, 1500 Hz plates computed exactly).

    Parameters
    ----------
    t : array (N,)
        Increasing sample times [s], N >= 2.
    """
    step = np.diff(np.asarray(t, dtype=float))
    mean = step.mean()
    uneven = np.abs(step - mean) > max(1e-6 * mean, min(1e-3, mean / 4))
    return int(np.argmax(uneven)) if uneven.any() else None


@lru_cache(maxsize=64)
def _design(order: int, wn: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the Butterworth low-pass (b, a) at the normalized cut-off ``wn`` and its step response's steady state.

    ``scipy.signal.butter(order, wn)`` and ``scipy.signal.lfilter_zi(b, a)``, computed once per (order, wn); the
    arrays are read-only, as every caller shares them.
    """
    b, a = butter(order, wn)
    zi = lfilter_zi(b, a)
    for arr in (b, a, zi):
        arr.setflags(write=False)
    return b, a, zi


def butterworth(x: np.ndarray, rate: float, cutoff: float = 10.0, order: int = 2) -> np.ndarray:
    """Zero-phase low-pass filter along axis 0; x (N, ...) sampled at ``rate`` [Hz], ``cutoff`` [Hz].

    ``scipy.signal.filtfilt(b, a, x, axis=0, padtype="odd", padlen=3 max(len(a), len(b)))``, step for step (the
    same odd extension x_ext = [2 x_0 - x_(pad..1), x, 2 x_(N-1) - x_(N-2..N-1-pad)], the forward ``lfilter`` from
    zi x_ext[0], the backward one from zi y[-1]), so the result is the same to the bit; the filter design is
    cached (:func:`_design`) instead of recomputed per call.
    """
    x = np.asarray(x, dtype=float)
    if not (0 < cutoff < rate / 2):
        raise JumperError(f"cut-off {cutoff} Hz must lie between 0 and the Nyquist frequency {rate / 2} Hz")
    b, a, zi = _design(order, cutoff / (rate / 2))
    pad = 3 * max(len(a), len(b))
    if len(x) <= pad:
        raise JumperError(f"{len(x)} samples are too few to filter (need more than {pad})")
    ext = np.concatenate((2 * x[:1] - x[pad:0:-1], x, 2 * x[-1:] - x[-2 : -(pad + 2) : -1]))
    z = zi.reshape((len(zi),) + (1,) * (x.ndim - 1))
    y, _ = lfilter(b, a, ext, axis=0, zi=z * ext[:1])
    y, _ = lfilter(b, a, y[::-1], axis=0, zi=z * y[-1:])
    return y[::-1][pad:-pad]


def butterworth_columns(x: np.ndarray, rate: float, cutoffs, order: int = 2) -> np.ndarray:
    """:func:`butterworth` of every column of x (N, ...) at its own cut-off [Hz] (array of shape ``x.shape[1:]``).

    Parameters
    ----------
    x : array (N, ...)
        Samples along axis 0.
    rate : float
        Sampling rate [Hz].
    cutoffs : array
        One cut-off [Hz] per column, shape ``x.shape[1:]``.
    order : int
        Butterworth order of each pass.
    """
    x = np.asarray(x, dtype=float)
    flat = x.reshape(len(x), -1)
    fc = np.broadcast_to(np.asarray(cutoffs, dtype=float), x.shape[1:]).reshape(-1)
    out = np.empty_like(flat)
    for value in np.unique(fc):  # columns that share a cut-off are filtered together
        cols = fc == value
        out[:, cols] = butterworth(flat[:, cols], rate, float(value), order)
    return out.reshape(x.shape)


def settling_samples(rate: float, cutoff: float = 10.0, order: int = 2, tolerance: float = 1e-15) -> int:
    """Return the samples after which a start-up transient of the filter has decayed below ``tolerance``.

    That is log(tol) / log(r), r the largest pole radius of the digital Butterworth filter (0.80 at 10 Hz and
    200 Hz: 155 samples).
    """
    _, a, _ = _design(order, cutoff / (rate / 2))
    r = float(np.abs(np.roots(a)).max())
    return int(np.ceil(np.log(tolerance) / np.log(r)))


def butterworth_chunks(x: np.ndarray, rate: float, cutoff: float = 10.0, chunk: int = 50_000, order: int = 2):
    """Yield (start, stop, x_filtered[start:stop], x_ddot[start:stop]) over a long record x (N, ...).

    ``x_filtered`` is :func:`butterworth` of the whole record and ``x_ddot`` its :func:`second_difference`, both
    computed on windows [start - m, stop + m) with m = :func:`settling_samples` + 1 (clipped at the record's ends,
    where the window then meets the same edge padding as the whole-record filter).
    """
    n = len(x)
    m = settling_samples(rate, cutoff, order) + 1
    for start in range(0, n, chunk):
        stop = min(start + chunk, n)
        lo, hi = max(start - m, 0), min(stop + m, n)
        window = butterworth(x[lo:hi], rate, cutoff, order)
        accel = second_difference(window, 1.0 / rate)
        yield start, stop, window[start - lo : stop - lo], accel[start - lo : stop - lo]


def second_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """Eq. 21: (x[k+1] - 2 x[k] + x[k-1]) / dt^2 along axis 0; one-sided 2nd-order formulas at the ends."""
    x = np.asarray(x, dtype=float)
    if len(x) < 4:
        raise JumperError(f"{len(x)} samples are too few for second differences (need 4)")
    out = np.empty_like(x)
    inner = np.multiply(x[1:-1], 2, out=out[1:-1])  # (x[k+1] - 2 x[k] + x[k-1]) / dt^2 without temporaries
    np.subtract(x[2:], inner, out=inner)
    inner += x[:-2]
    inner /= dt**2
    out[0] = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / dt**2
    out[-1] = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / dt**2
    return out


def first_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """Central first differences along axis 0 (``numpy.gradient``, 2nd-order at the ends)."""
    return np.gradient(np.asarray(x, dtype=float), dt, axis=0, edge_order=2)


def smoothing_spline(x: np.ndarray, t: np.ndarray, lam: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed values and second derivatives along axis 0 by cubic smoothing splines (GCV if ``lam`` is None).

    Each column gets its own penalty ``lam`` [s^3] chosen by generalized cross-validation when None
    (:func:`jumper.recordings.smoothing_splines.smoothing_splines`, which also reports the penalties).
    """
    fit = smoothing_splines(x, t, lam)
    return fit.value, fit.accel


def spline_cutoff(lam: float, dt: float) -> float:
    """Cut-off [Hz] of the low-pass that a cubic smoothing spline of penalty ``lam`` [s^3] is on samples dt [s] apart.

    The penalized least squares sum_k (x_k - s_k)^2 + lam int s''^2 dt is, for a long evenly sampled record, in
    the Fourier domain (1/dt) |X - S|^2 + lam (2 pi f)^4 |S|^2, minimized by S = X / (1 + lam dt (2 pi f)^4):
    gain 1/2 at f_c = (lam dt)^(-1/4) / (2 pi).

    Parameters
    ----------
    lam : float
        The spline's penalty [s^3].
    dt : float
        Sample spacing [s].
    """
    if not (lam > 0 and dt > 0):
        raise JumperError(f"spline penalty {lam!r} and sample spacing {dt!r} s must be positive")
    return float((lam * dt) ** -0.25 / (2 * np.pi))


def fill_gaps(x: np.ndarray, max_gap: int, name: str = "signal") -> tuple[np.ndarray, np.ndarray]:
    """Fill NaN runs of at most ``max_gap`` samples by cubic interpolation along axis 0 (per column).

    Returns the filled array and a boolean mask (N,) of filled frames. A longer gap, or a gap at an end, raises
    :class:`JumperError` naming ``name`` and the frames.
    """
    x = np.array(x, dtype=float)
    flat = x.reshape(len(x), -1)
    filled = np.zeros(len(x), dtype=bool)
    missing = np.isnan(flat).any(axis=1)
    if not missing.any():
        return x, filled
    runs = np.flatnonzero(np.diff(np.r_[0, missing.astype(int), 0]))
    for start, stop in zip(runs[::2], runs[1::2], strict=True):
        if stop - start > max_gap or start == 0 or stop == len(x):
            raise JumperError(f"{name}: gap of {stop - start} frames at frames {start}-{stop - 1} "
                              f"(longest fillable gap: {max_gap} frames, not at an end)")
    good = ~missing
    t = np.arange(len(x))
    spl = CubicSpline(t[good], flat[good], axis=0)
    flat[missing] = spl(t[missing])
    filled[missing] = True
    return flat.reshape(x.shape), filled
