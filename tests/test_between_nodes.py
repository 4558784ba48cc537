"""The Hermite midpoint of jumper.synthesis.between_nodes against cubics written out by hand (numpy only)."""

import numpy as np
import pytest

from jumper.synthesis.between_nodes import hermite_midpoint


@pytest.mark.parametrize(
    ("coefficients", "h"),
    [
        ((1.0, 0.0, 0.0, 0.0), 0.05),  # a constant: the midpoint is the value
        ((0.3, -2.0, 0.0, 0.0), 0.02),  # a line: the mean of the ends
        ((0.0, 1.0, -40.0, 0.0), 0.1),  # a parabola: the rates' difference carries the curvature
        ((-0.7, 3.0, 25.0, -300.0), 0.04),  # a full cubic: the interpolant is the cubic itself
    ],
)
def test_midpoint_of_a_cubic_is_exact(coefficients, h):
    # c0 + c1 t + c2 t^2 + c3 t^3 on [0, h]: the cubic Hermite through its end values and rates is the cubic
    c = np.polynomial.Polynomial(coefficients)
    dc = c.deriv()
    got = hermite_midpoint(c(0.0), dc(0.0), c(h), dc(h), h)
    assert abs(got - c(h / 2)) <= 1e-15 * max(1.0, abs(c(h / 2)))


def test_symmetric_mode_on_a_bound_is_seen_at_the_midpoint():
    # two nodes on a bound b with rates -V and +V (the trapezoidal rule's odd-even mode): the midpoint is b - h V / 4
    b, V, h = -0.7, 35.0, 0.05
    assert hermite_midpoint(b, -V, b, V, h) == pytest.approx(b - h * V / 4, abs=1e-15)


def test_works_on_columns():
    # (N, 16) rows at once, as the tests of the solve call it
    rng = np.random.default_rng(3)
    q0, v0, q1, v1 = (rng.normal(size=(5, 16)) for _ in range(4))
    h = rng.uniform(0.01, 0.05, size=(5, 1))
    rows = hermite_midpoint(q0, v0, q1, v1, h)
    assert rows.shape == (5, 16)
    assert np.allclose(rows[2], hermite_midpoint(q0[2], v0[2], q1[2], v1[2], h[2, 0]), atol=0, rtol=0)
