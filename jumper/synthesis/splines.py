"""Piecewise quintic Hermite curves: C2 trajectories through keyframes of value, rate and acceleration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Keyframe:
    """A knot: time [s], value, first and second derivative (any unit, per second)."""

    t: float
    x: float
    v: float = 0.0
    a: float = 0.0


def _coefficients(t0, t1, k0, k1):
    h = t1 - t0
    x0, v0, a0 = k0
    x1, v1, a1 = k1
    # quintic in s = (t - t0) / h matching x, h v, h^2 a at both ends
    c0, c1, c2 = x0, v0 * h, a0 * h * h / 2
    d = x1 - (c0 + c1 + c2)
    e = v1 * h - (c1 + 2 * c2)
    f = a1 * h * h - 2 * c2
    c3 = 10 * d - 4 * e + f / 2
    c4 = -15 * d + 7 * e - f
    c5 = 6 * d - 3 * e + f / 2
    return np.array([c0, c1, c2, c3, c4, c5]), h


def evaluate(keyframes: list[Keyframe], t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, first and second derivative at times t (outside the knots: held at the end knots' quintic)."""
    t = np.asarray(t, dtype=float)
    ts = np.array([k.t for k in keyframes])
    if np.any(np.diff(ts) <= 0):
        raise ValueError("keyframe times must increase")
    seg = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2)
    x = np.empty_like(t)
    v = np.empty_like(t)
    a = np.empty_like(t)
    for i in np.unique(seg):
        k0, k1 = keyframes[i], keyframes[i + 1]
        c, h = _coefficients(k0.t, k1.t, (k0.x, k0.v, k0.a), (k1.x, k1.v, k1.a))
        mask = seg == i
        s = (t[mask] - k0.t) / h
        powers = np.stack([s**j for j in range(6)])
        x[mask] = c @ powers
        v[mask] = (np.arange(1, 6) * c[1:]) @ powers[:5] / h
        a[mask] = (np.array([2, 6, 12, 20]) * c[2:]) @ powers[:4] / h**2
    return x, v, a
