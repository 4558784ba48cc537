"""The range keeping of the committed motion's hinge curves between their nodes (jumper.synthesis.range_keeping)."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import jumper
from jumper.synthesis.clearance import LegBending
from jumper.synthesis.limits import joint_bounds
from jumper.synthesis.range_keeping import INSIDE, keep_ranges

TIMES = np.array([0.0, 0.04, 0.09, 0.13, 0.18, 0.22])
DENSE = np.linspace(TIMES[0], TIMES[-1], 4001)


@pytest.fixture(scope="module")
def model():
    return jumper.load_model()


def _curves(model, j, offsets, rate=None):
    """Cubic splines (13 hinges) at mid-range, hinge j at ``offsets`` [rad] from its upper bound at the nodes.

    ``rate`` clamps hinge j's start rate [rad/s] (default: not-a-knot ends for every hinge).
    """
    lo, hi = joint_bounds(model)
    y = np.tile((lo + hi) / 2, (len(TIMES), 1))
    y[:, j] = hi[j] + np.asarray(offsets)
    ends = "not-a-knot" if rate is None else ((1, np.r_[np.zeros(j), rate, np.zeros(12 - j)]), (1, np.zeros(13)))
    spline = CubicSpline(TIMES, y, bc_type=ends)
    return lambda t, nu=0: spline(t, nu), hi


@pytest.mark.parametrize(
    "free, offsets",
    [
        # two interior nodes on the bound: the cubic overshoots between them (a flight between contacts)
        ((False, False), [-0.3, 0.0, 0.0, -0.3, -0.3, -0.3]),
        # the same by 0.3 deg, like the committed contacts' swinging knees (proxqp's absolute infeasibility test
        # took it for infeasible before the rows were scaled to the margin)
        ((False, False), [-0.023, 0.0, 0.0, -0.023, -0.023, -0.023]),
        # the approach: its free start node on the bound, the curve rising past it
        ((True, False), [0.0, 0.0, -0.1, -0.2, -0.25, -0.3]),
        # the last flight: its free end on the bound
        ((False, True), [-0.3, -0.25, -0.2, -0.1, 0.0, 0.0]),
    ],
)
def test_a_curve_leaving_its_range_is_brought_in_and_keeps_its_kept_ends(model, free, offsets):
    j = 11  # the left knee's hinge (paper order): its upper bound is the knee's -5 deg of hyperextension
    base, hi = _curves(model, j, offsets)
    before = base(DENSE)[:, j]
    assert before.max() > hi[j] + np.radians(0.05)  # the case: out by more than the margin
    phi, report = keep_ranges(model, LegBending(base, TIMES, free=free))
    after = phi(DENSE)
    # in range everywhere on a grid 4x finer than the one it held (frames between grid points too)
    assert after[:, j].max() <= hi[j]
    assert after[:, j].max() >= hi[j] - 2 * INSIDE  # the least bending: no further in than the margin asks
    # the other hinges are untouched, and only hinge j is reported
    others = [k for k in range(13) if k != j]
    assert np.array_equal(after[:, others], base(DENSE)[:, others])
    assert list(report) == [model.joint_names[j]] and not report[model.joint_names[j]]["kept_out"]
    # a kept end keeps value, rate and acceleration (the switch states); C2 inside (accelerations continuous)
    for end, is_free in ((0, free[0]), (-1, free[1])):
        if not is_free:
            for nu in (0, 1, 2):
                assert abs(phi(TIMES[[end]], nu)[0, j] - base(TIMES[[end]], nu)[0, j]) < 1e-12
    acc = phi(DENSE, 2)[:, j]
    assert np.abs(np.diff(acc)).max() < 0.05 * np.abs(acc).max() + 1.0  # no jump (steps of 55 us)


def test_a_curve_within_its_range_is_left_alone(model):
    base, _ = _curves(model, 11, [-0.3, -0.2, -0.1, -0.1, -0.2, -0.3])
    phi, report = keep_ranges(model, LegBending(base, TIMES))
    assert report == {} and phi.terms == []


def test_a_kept_end_on_its_bound_leaving_it_is_left_as_it_was(model):
    # the start on the bound with its rate pointing out (20 rad/s): no C2 bending that keeps the start's value and
    # rate brings the first instants in, so the hinge is reported and left alone (no large bend for a small excess)
    j = 11
    base, hi = _curves(model, j, [0.0, -0.2, -0.3, -0.3, -0.3, -0.3], rate=20.0)
    assert base(DENSE)[:, j].max() > hi[j]
    phi, report = keep_ranges(model, LegBending(base, TIMES))
    assert report[model.joint_names[j]]["kept_out"] and report[model.joint_names[j]]["largest_deg"] == 0.0
    assert np.array_equal(phi(DENSE), base(DENSE))


def test_only_the_checked_joints_are_bent(model):
    # the thorax hinge (index 1) over its assumed +-20 deg: not a checked range (ranges.RANGES), so not bent
    base, hi = _curves(model, 1, [-0.3, 0.0, 0.0, -0.3, -0.3, -0.3])
    assert base(DENSE)[:, 1].max() > hi[1]
    phi, report = keep_ranges(model, LegBending(base, TIMES))
    assert report == {} and phi.terms == []
