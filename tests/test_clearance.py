"""The clearance bending of the committed motion (jumper.synthesis.clearance) and the landing bump's range box."""

import numpy as np
import pytest

from jumper.model.names import LEG_JOINTS
from jumper.synthesis.clearance import TARGET, LegBending, basis, grid, heights, least_bending

TIMES = np.array([0.0, 0.05, 0.11, 0.15, 0.21])


@pytest.mark.parametrize(
    "free",
    [
        (False, False),  # a flight between contacts: both ends kept
        (True, False),  # the approach: its start is free
        (False, True),  # the last flight: its end is free
    ],
)
def test_basis_is_c2_and_keeps_the_fixed_ends(free):
    B = basis(TIMES, TIMES, free)
    K = B.shape[2]
    assert K == (len(TIMES) - 2 + sum(free)) + (len(TIMES) - 1)
    # hats: 1 at their own node, 0 at the others; bumps 0 at every node; no acceleration at any node
    hats = B[0][:, : K - (len(TIMES) - 1)]
    nodes = [j for j in range(len(TIMES)) if 0 < j < len(TIMES) - 1 or free[j > 0]]
    assert np.array_equal(hats, np.eye(len(TIMES))[:, nodes])
    assert np.abs(B[0][:, K - (len(TIMES) - 1):]).max() == 0.0 and np.abs(B[2]).max() < 1e-9
    for end, is_free in ((0, free[0]), (-1, free[1])):
        if not is_free:  # value and rate 0 at a kept end: the take-off or touch-down state is untouched
            assert np.abs(B[:2, end]).max() == 0.0
    # value, rate and acceleration continuous across the interior nodes (1e-9 s either side)
    for tk in TIMES[1:-1]:
        left, right = basis(TIMES, [tk - 1e-9], free), basis(TIMES, [tk + 1e-9], free)
        # over 2e-9 s each moves by at most its next derivative's bound: the jerk's (384 + 60) / h^3 for the
        # acceleration (bump and hat at a node), less for value and rate
        assert np.abs(left - right).max() < 2e-9 * 444 / np.diff(TIMES).min() ** 3
    # rates and accelerations are the values' derivatives: central differences of 1e-6 s inside the intervals
    t = np.linspace(0.001, 0.209, 97)
    h = 1e-6
    for nu in (0, 1):
        fd = (basis(TIMES, t + h, free)[nu] - basis(TIMES, t - h, free)[nu]) / (2 * h)
        scale = np.abs(basis(TIMES, t, free)[nu + 1]).max()
        assert np.abs(fd - basis(TIMES, t, free)[nu + 1]).max() < 1e-6 * scale  # h^2 |b'''| / 6 and round-off


def test_grid_holds_the_ends_only_when_free():
    t = grid(TIMES)
    assert t[0] > TIMES[0] and t[-1] < TIMES[-1] and set(TIMES[1:-1]) <= set(t)
    t = grid(TIMES, (True, True))
    assert t[0] == TIMES[0] and t[-1] == TIMES[-1]


def test_leg_bending_moves_only_its_leg():
    def base(t, nu=0):
        return np.zeros((len(np.atleast_1d(t)), 13))

    C = np.arange(3 * 7, dtype=float).reshape(7, 3) / 100.0
    phi = LegBending(base, TIMES).add("left", C)
    t = np.linspace(0.0, 0.21, 50)
    for nu in range(3):
        out = phi(t, nu)
        others = [j for j in range(13) if j not in LEG_JOINTS["left"]]
        assert np.abs(out[:, others]).max() == 0.0
        assert np.allclose(out[:, list(LEG_JOINTS["left"])], basis(TIMES, t)[nu] @ C, rtol=0, atol=1e-12)


def test_least_bending_lifts_a_dipping_foot(model, data):
    # the hop flight's posture at t = 0.28 s held still and moved down so that the right foot dips 2 mm under the
    # runway around the middle node: the least bending of that leg lifts every grid point to min(dip, TARGET), to
    # the linearization's second order (a straight vertical leg could not: hip and knee move its foot sideways)
    t = grid(TIMES)
    q = np.repeat(data["q"][np.searchsorted(data["t"], 0.28)][None], len(t), axis=0)
    dip = 2e-3 * np.exp(-(((t - 0.11) / 0.04) ** 2))
    q[:, 1] -= heights(model, q, "right").min(1) + dip  # the foot's lowest point at -dip
    C = least_bending(model, TIMES, t, q, "right")
    change = basis(TIMES, t)[0] @ C  # (M, 3) on hip, knee, ankle [rad]
    bent = q.copy()
    for j, column in enumerate(LEG_JOINTS["right"]):
        bent[:, model.hinge_v_index[column]] += change[:, j] * model.hinge_sign[column]
    second_order = 1.0 * np.abs(change).max() ** 2  # |d^2 y / d phi^2| <= the leg's length (< 1 m) per rad^2
    assert (heights(model, bent, "right").min(1) >= np.minimum(dip, TARGET) - second_order - 1e-9).all()
    assert 0 < np.abs(change).max() < 0.05
    assert np.array_equal(heights(model, bent, "left"), heights(model, q, "left"))  # the other leg untouched


@pytest.mark.parametrize(
    ("sides", "bent"),
    [
        (("right", "left"), {"right", "left"}),  # a flight: both legs may be bent
        (("left",), {"left"}),  # a right contact: only the swinging left leg (the stance leg follows the body)
    ],
)
def test_lift_feet_bends_only_the_legs_asked(model, data, sides, bent):
    # the hop flight's posture at t = 0.28 s held still, its left leg posed as the right one (both feet then at the
    # same heights), lowered until both feet are 2 mm under the runway
    from jumper.synthesis.clearance import lift_feet

    t = grid(TIMES)
    q = np.repeat(data["q"][np.searchsorted(data["t"], 0.28)][None], len(t), axis=0)
    right, left = ([model.hinge_v_index[j] for j in LEG_JOINTS[s]] for s in ("right", "left"))
    q[:, left] = q[:, right]
    q[:, 1] -= heights(model, q, "right").min() + 2e-3
    for s in ("right", "left"):
        assert np.isclose(heights(model, q, s).min(), -2e-3, rtol=0, atol=1e-9)

    def evaluate(times):
        assert np.array_equal(times, t)
        return q, None, None

    phi, report = lift_feet(model, evaluate, LegBending(None, TIMES), sides)
    assert set(report) == bent and {side for side, _ in phi.terms} == bent
    assert all(report[s]["lowest_mm"] < 0 and report[s]["largest_deg"] > 0 for s in bent)


@pytest.mark.parametrize(
    ("where", "expected"),
    [
        (0.5, "box"),  # halfway inside its range: the bump may move it by the distance to either bound, less the margin
        (-1.0, "up only"),  # below its range: the bump may not push it further down (lower bound 0)
    ],
)
def test_landing_bump_bounds_keep_the_hinges_in_range(model, where, expected):
    # phi constant in time; b = 64 s^3 (1 - s)^3 peaks at 1 at s = 1/2 (on the grid), so the box on c_j is exactly
    # [lo' - phi_j, hi' - phi_j] (lo', hi' the range less BUMP_INSIDE) for a hinge inside, [0, hi' - phi_j] below it
    from jumper.synthesis.limits import joint_bounds
    from jumper.synthesis.motion import BUMP_INSIDE, bump_bounds

    lo, hi = joint_bounds(model)
    x0 = lo + 0.5 * (hi - lo)
    x0[8] = lo[8] + where * (hi[8] - lo[8]) * (1.0 if where > 0 else 0.01)  # hinge 8 (the right knee) moved

    def phi(t, nu=0):
        return np.tile(x0, (len(t), 1)) if nu == 0 else np.zeros((len(t), 13))

    low, up = bump_bounds(model, np.array([0.0, 0.5, 1.0]), phi, np.linspace(0.0, 1.0, 101))
    assert np.allclose(up, hi - BUMP_INSIDE - x0, rtol=0, atol=1e-12)
    if expected == "box":
        assert np.allclose(low, lo + BUMP_INSIDE - x0, rtol=0, atol=1e-12)
    else:
        assert low[8] == 0.0 and np.allclose(np.delete(low, 8), np.delete(lo + BUMP_INSIDE - x0, 8), atol=1e-12)


@pytest.mark.parametrize(
    ("g", "rhs", "low", "up", "expected"),
    [
        # the box has room: the least |c| on the line c1 + 2 c2 = 0.5 is 0.5 g / |g|^2 = (0.1, 0.2), inside
        ((1.0, 2.0), 0.5, (-1.0, -1.0), (1.0, 1.0), (0.1, 0.2)),
        # one hinge out of room: c2 <= 0.1, so c1 = 0.5 - 2 (0.1) = 0.3 (least |c| on the segment left)
        ((1.0, 2.0), 0.5, (-1.0, -1.0), (1.0, 0.1), (0.3, 0.1)),
        # no room: |c_j| <= 0.1 reaches g c <= 0.3 < 1. Least squared excess on c1 + 2 c2 = 1 (Lagrange:
        # c_j - 0.1 = lambda g_j, 0.3 + 5 lambda = 1): lambda = 0.14, c = (0.24, 0.38), excess (0.14, 0.28);
        # the minimum-norm step (0.2, 0.4) has more, (0.1, 0.3)
        ((1.0, 2.0), 1.0, (-0.1, -0.1), (0.1, 0.1), (0.24, 0.38)),
        # a hinge with no bound takes the whole step beyond what the bounded one can give: c2 = 0.1, c1 = 0.8
        ((1.0, 2.0), 1.0, (-np.inf, -0.1), (np.inf, 0.1), (0.8, 0.1)),
    ],
)
def test_bump_step_keeps_the_box_or_exceeds_it_least(g, rhs, low, up, expected):
    from jumper.synthesis.motion import SOFT_NORM, bump_step

    c = bump_step(np.array(g), rhs, np.array(low), np.array(up))
    assert abs(np.dot(g, c) - rhs) <= 1e-9  # the linearized landing is met exactly in every case
    # the soft fallback weighs |c|^2 by SOFT_NORM against the excess: its optimum moves by O(SOFT_NORM)
    np.testing.assert_allclose(c, expected, rtol=0, atol=10 * SOFT_NORM)
