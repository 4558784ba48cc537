"""The figures kept between calls draw, byte for byte, the PNG a new figure draws.

phase_panels and group_panels empty and reuse one figure per thread and layout (jumper.output.panels.kept_figure).
Each case draws a first record, then a second one on the emptied figure, and compares the second PNG with the PNG
of the same record drawn on a brand-new figure (kept_figure replaced by a plain Figure): equal bytes, since nothing
of the first drawing may show (its lines, bands, legends, titles, limits, tick count or colours).
"""

import threading
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from jumper.analysis.group_curves import NAMES, PERCENT, GroupCurves
from jumper.model.vocabulary import CODE_DTYPE, Status, Support
from jumper.output import group_panels, panels


def new_figure(size, rows, columns):
    """A brand-new figure and its axes, as kept_figure lays them out, without anything kept or emptied."""
    fig = Figure(figsize=size)
    return fig, fig.subplots(rows, columns, sharex=True, squeeze=False)


def record(n=60, rate=100.0, seed=0, scale=1.0, reserves=0.0, muscles=True, flagged=(10,), start=0.0):
    """SYNTHETIC fields phase_panels reads: flight, right support, flight, left support, double support.

    ``scale`` multiplies every force and torque (other axis limits and tick labels), ``reserves`` [N m] the reserve
    torques (above 1 N m they are drawn), ``muscles`` False a model without muscles (an empty panel), ``flagged``
    the frames not solved, ``start`` [s] the first time stamp.
    """
    rng = np.random.default_rng(seed)
    support = np.full(n, Support.FLIGHT, dtype=CODE_DTYPE)
    support[n // 10: n // 3] = Support.RIGHT
    support[n // 2: 2 * n // 3] = Support.LEFT
    support[5 * n // 6:] = Support.DOUBLE
    status = np.where(support == Support.FLIGHT, Status.FLIGHT, Status.OK).astype(CODE_DTYPE)
    status[list(flagged)] = Status.INFEASIBLE
    keys = tuple(f"m{k}" for k in range(1, 10)) if muscles else ()
    return SimpleNamespace(
        n_frames=n, time=start + np.arange(n) / rate, body_weight=700.0, support=support, status=status,
        ground_reaction=rng.normal(size=(n, 3)).cumsum(0) * 100.0 * scale,
        joint_torques=rng.normal(size=(n, 13)).cumsum(0) * 20.0 * scale,
        reserve_torques=np.full((n, 3), reserves), muscle_forces=rng.uniform(0.0, 1e3, size=(n, 9)) * scale,
        joint_reactions=rng.normal(size=(n, 6)).cumsum(0) * 300.0 * scale,
        model=SimpleNamespace(muscles=SimpleNamespace(keys=keys) if muscles else None))


def draw(tmp_path, name, sol, **options) -> bytes:
    return panels.phase_panels(sol, tmp_path / f"{name}.png", "SYNTHETIC record", **options).read_bytes()


def fresh(tmp_path, name, sol, monkeypatch, **options) -> bytes:
    """The PNG of ``sol`` on a brand-new figure."""
    with monkeypatch.context() as m:
        m.setattr(panels, "kept_figure", new_figure)
        return draw(tmp_path, name, sol, **options)


CASES = [
    # a short record after a long one: other time range, other tick count on every axis
    ((record(n=400, seed=1, start=3.0), {}), (record(), {})),
    # a long record after a short one: the kept tick objects outnumbered
    ((record(), {}), (record(n=400, seed=1, start=3.0), {})),
    # forces ten times larger after small ones: other limits and tick labels
    ((record(scale=0.1), {}), (record(seed=2, scale=10.0), {})),
    # without reserves after reserves drawn (three extra lines gone, the colour cycle restarted)
    ((record(reserves=5.0), {}), (record(seed=3), {})),
    # a model without muscles (an empty panel) after one with them: no line, no legend, default limits
    ((record(), {}), (record(seed=4, muscles=False), {})),
    # with muscles again after the empty panel
    ((record(muscles=False), {}), (record(seed=5), {})),
    # the synthetic jump's drawing (true reaction dashed, sub-phase bands) after a recording's, and back
    ((record(), {}), (record(seed=6), {"truth": np.ones((60, 3)) * 500.0, "synthetic": True,
                                       "subphase": np.repeat([0, 1, 2, 3, 0, 2], 10)})),
    ((record(), {"truth": np.ones((60, 3)), "subphase": np.repeat([1, 2, 3], 20)}), (record(seed=7), {})),
    # every frame flagged after none, and none after many
    ((record(flagged=()), {}), (record(seed=8, flagged=range(60)), {})),
    ((record(flagged=range(0, 60, 3)), {}), (record(seed=9, flagged=()), {})),
]


@pytest.mark.parametrize("first, second", CASES)
def test_the_kept_figure_draws_the_bytes_of_a_new_one(tmp_path, monkeypatch, first, second):
    expected = fresh(tmp_path, "expected", second[0], monkeypatch, **second[1])
    draw(tmp_path, "first", first[0], **first[1])
    assert draw(tmp_path, "second", second[0], **second[1]) == expected


def test_the_same_record_twice_draws_the_same_bytes(tmp_path, monkeypatch):
    # the cheapest check of all: nothing of a drawing survives into the next one of the same record
    sol = record(reserves=3.0)
    assert fresh(tmp_path, "a", sol, monkeypatch) == draw(tmp_path, "b", sol) == draw(tmp_path, "c", sol)


def test_each_thread_draws_on_its_own_figure(tmp_path, monkeypatch):
    # two threads drawing at once must not empty each other's figure: each thread has its own
    expected = {k: fresh(tmp_path, f"expected{k}", record(seed=k), monkeypatch) for k in range(2)}
    got, figures = {}, {}

    def work(k):
        got[k] = [draw(tmp_path, f"t{k}_{i}", record(seed=k)) for i in range(3)]
        figures[k] = panels._KEPT.figures[(11, 7), 2, 2][0]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert figures[0] is not figures[1]
    assert all(png == expected[k] for k in range(2) for png in got[k])


def groups(columns, seed, scale=1.0):
    """SYNTHETIC group curves of ``columns`` supports (right, left, double), seeded."""
    rng = np.random.default_rng(seed)
    out = []
    for support in (Support.RIGHT, Support.LEFT, Support.DOUBLE)[:columns]:
        mean = rng.normal(size=(len(PERCENT), len(NAMES))).cumsum(0) * 100.0 * scale
        sd = rng.uniform(5.0, 50.0, size=mean.shape) * scale
        n = np.full(mean.shape, 3.0)
        out.append(GroupCurves("s", support, mean, sd, n, mean, sd, n, contacts=3, trials=1))
    return out


GROUP_CASES = [
    (2, 2),  # a two-support subject after another: other curves, limits and titles
    (1, 1),  # one support after one
    (3, 3),  # three after three
]


@pytest.mark.parametrize("first, second", GROUP_CASES)
def test_a_kept_group_figure_draws_the_bytes_of_a_new_one(tmp_path, monkeypatch, first, second):
    with monkeypatch.context() as m:
        m.setattr(group_panels, "kept_figure", new_figure)
        expected = group_panels.group_panels(groups(second, 2, 10.0), tmp_path / "expected.png", "second").read_bytes()
    group_panels.group_panels(groups(first, 1), tmp_path / "first.png", "first", synthetic=True)
    assert group_panels.group_panels(groups(second, 2, 10.0), tmp_path / "second.png", "second").read_bytes() == \
        expected
