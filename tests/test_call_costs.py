"""The fast paths that cut the fixed cost per call (issue 16) compute what the plain formulation computes.

Bit for bit where the arithmetic is the same (the filter, Eq. 21, the backtracking blocks, the CSV checks); to
round-off where only the order of a sum changed (the Newton curvature from pair products, the muscles' segment
forces). The whole analysis against the code before these changes is compared by ``scripts/bench_short.py
--compare`` (every output array of the bench motions and of DJ1, largest relative difference <= 1e-12).
"""

import numpy as np
import pytest
from scipy.signal import butter, filtfilt

from jumper.dynamics.criteria import cubic
from jumper.errors import JumperError
from jumper.recordings.filtering import butterworth, second_difference
from jumper.recordings.markers_csv import read_markers_csv


@pytest.mark.parametrize("shape, rate, cutoff, order", [
    ((200, 42), 200.0, 10.0, 2),  # the analysis' case: p (N, 42) at 200 Hz, the paper's filter
    ((50,), 60.0, 6.0, 2),  # one column, a marker rate
    ((120, 4, 2), 1000.0, 15.0, 4),  # more axes and a higher order (longer padding)
    ((16, 3), 100.0, 49.0, 1),  # just above the padding, cut-off near Nyquist
])
def test_butterworth_is_filtfilt_bit_for_bit(shape, rate, cutoff, order):
    x = np.cumsum(np.random.default_rng(len(shape)).normal(size=shape), axis=0)
    b, a = butter(order, cutoff / (rate / 2))
    expected = filtfilt(b, a, x, axis=0, padtype="odd", padlen=3 * max(len(a), len(b)))
    assert np.array_equal(butterworth(x, rate, cutoff, order), expected)
    assert np.array_equal(butterworth(x, rate, cutoff, order), expected)  # the cached design gives the same again


def test_butterworth_design_cache_is_read_only():
    from jumper.recordings.filtering import _design

    b, a, zi = _design(2, 0.1)
    with pytest.raises(ValueError, match="read-only"):
        b[0] = 1.0  # shared by every call: nobody may change it


@pytest.mark.parametrize("shape, dt", [
    ((200, 42), 1 / 200),  # p at 200 Hz
    ((4,), 0.01),  # the fewest samples Eq. 21 takes
])
def test_second_difference_is_the_plain_expression(shape, dt):
    x = np.random.default_rng(1).normal(size=shape)
    out = second_difference(x, dt)
    assert np.array_equal(out[1:-1], (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2)  # no temporaries, same arithmetic


def _problem(n, seed, scale=1.0):
    """Random moment arms x areas H (n, 3, 9) [N m / MPa] and torques b (n, 3) [N m] growing 15-fold over the frames."""
    rng = np.random.default_rng(seed)
    H = rng.uniform(-0.05, 0.05, (n, 3, 9)) * 40
    return H, rng.normal(size=(n, 3)) * 30 * scale * np.linspace(0.2, 3.0, n)[:, None]


@pytest.mark.parametrize("block, rows", [
    (1, cubic.BACKTRACK_ROWS),  # one halving at a time: the plain backtracking
    (3, cubic.BACKTRACK_ROWS),  # blocks that do not divide the 40 halvings
    (8, 16),  # the row cap forces one halving per batch
])
def test_backtracking_blocks_do_not_change_a_bit(block, rows, monkeypatch):
    H, b = _problem(60, 2)
    rng = np.random.default_rng(3)
    mu, step = rng.normal(size=(60, 3)) * 50, rng.normal(size=(60, 3)) * 5e4  # far too long: many halvings
    g, _ = cubic._dual_value(mu, H, b, 0.01, 0.6, None)
    reference = cubic._backtrack_terms(mu, step, g, H, b, 0.01, 0.6, None)
    monkeypatch.setattr(cubic, "BACKTRACK_ROWS", rows)
    got = cubic._backtrack_terms(mu, step, g, H, b, 0.01, 0.6, None, block=block)
    for x, y in zip(got, reference, strict=True):
        assert np.array_equal(x, y)
    # the extra terms are those of the accepted points
    assert np.array_equal(got[3], cubic._rmatvec(H, got[0]))
    assert np.array_equal(got[4], (got[0] * b).sum(axis=1))


@pytest.mark.parametrize("k", [3, 2])  # the legs' 3 x 3 systems by cofactors; any other size by LAPACK
def test_factored_solve_matches_numpy(k):
    rng = np.random.default_rng(k)
    H, w, r = rng.normal(size=(40, k, 9)), rng.uniform(0.5, 2.0, (40, 9)), rng.normal(size=(40, k))
    A = (H * w[:, None, :]) @ np.swapaxes(H, 1, 2)
    factors, det = cubic._factor(cubic._curvature(cubic._pair_products(H), w), k)
    # round-off of sums of 9 products of O(1) numbers, conditioned by A (cond < 1e3 here)
    assert np.allclose(det, np.linalg.det(A), rtol=1e-11, atol=0.0)
    assert np.allclose(cubic._solve_factored(factors, det, r), np.linalg.solve(A, r[..., None])[..., 0],
                       rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("compact", [1.01, 0.75, 0.0])  # gather at every departure, the default, never
def test_compaction_changes_no_result(compact, monkeypatch):
    """Rows that have left stay put in the arrays until gathered out, so when they go changes nothing."""
    H, b = _problem(300, 5, scale=0.01)  # 216 frames solve in 0-12 iterations, 84 are infeasible
    monkeypatch.setattr(cubic, "COMPACT", 1.01)
    reference = cubic.solve_cubic(H, b, 0.01, 0.6)
    monkeypatch.setattr(cubic, "COMPACT", compact)
    got = cubic.solve_cubic(H, b, 0.01, 0.6)
    assert len(set(reference.status.tolist())) == 2 and len(set(reference.iterations.tolist())) > 10
    for name in ("sigma", "mu", "status", "iterations", "primal_residual", "dual_residual"):
        assert np.array_equal(getattr(got, name), getattr(reference, name), equal_nan=True)


_HEADER = "time,a_x,a_y,support\n"


@pytest.mark.parametrize("rows, match", [
    # a blank line and a line with twice the fields: the commas add up, the per-line check still names line 3
    (["0.0,1,2,right\n", "\n", "0.02,1,2,right,0.03,1,2,right\n"], "line 3 has 1 fields, expected 4"),
    # a line short of its label and one with an extra field: it ends in a number, so line 2 is named
    (["0.0,1,2\n", "0.01,1,2,right,left\n"], "line 2 has 3 fields, expected 4"),
    # every line one field too many: the parser sees the same count throughout, the row width names line 2
    (["0.0,1,2,3,right\n", "0.01,1,2,3,right\n"], "line 2 has 5 fields, expected 4"),
    # a label that is not one: the fields are right, the label check names it
    (["0.0,1,2,right\n", "0.01,1,2,Right\n"], "line 3, column 4 \\(support\\): unknown support label 'Right'"),
])
def test_csv_field_checks_name_the_line(tmp_path, rows, match):
    path = tmp_path / "m.csv"
    path.write_text(_HEADER + "".join(rows), encoding="utf-8")
    with pytest.raises(JumperError, match=match):
        read_markers_csv(path)


def test_muscle_table_is_built_once_per_muscle_set():
    """The per-leg index table is cached per (frozen) muscle set, side and wrapping, and never handed to another set."""
    import dataclasses
    from types import SimpleNamespace

    import jumper
    from jumper.dynamics.muscle_paths import _muscle_table

    model = jumper.load_model()
    first = _muscle_table(model, "right", "always")
    assert _muscle_table(model, "right", "always") is first  # built once
    assert _muscle_table(model, "left", "always") is not first  # per side
    other = SimpleNamespace(muscles=dataclasses.replace(model.muscles))  # an equal set, another object
    table = _muscle_table(other, "right", "always")
    assert table is not first and all(np.array_equal(table[k], first[k]) for k in first)
    with pytest.raises(ValueError, match="read-only"):
        first["radius"][0] = 1.0  # shared by every call
    for _ in range(100):  # many sets come and go: the cache keeps only the living ones
        _muscle_table(SimpleNamespace(muscles=dataclasses.replace(model.muscles)), "right", "always")
    from jumper.dynamics.muscle_paths import _TABLES

    assert len(_TABLES) <= 65


@pytest.mark.parametrize("shape", [
    (200, 3),  # per frame over the three torques
    (8, 30, 3),  # stacked halvings x frames
    (50, 9),  # few rows of 9: numpy's own reduction
    (600, 9),  # many rows of 9 muscles: numpy's eight partial sums, written out
    (8, 369, 9),  # stacked halvings of many frames
    (1000, 17),  # another length over many rows: numpy's own reduction
])
def test_written_out_reductions_are_numpys(shape):
    x = np.random.default_rng(9).normal(size=shape) * 10.0 ** np.random.default_rng(10).uniform(-8, 8, shape)
    assert np.array_equal(cubic._max_last(x), x.max(axis=-1))  # a maximum is exact in any order
    assert np.array_equal(cubic._sum_last(x), x.sum(axis=-1))  # numpy's order: in turn below 8 terms, else pairwise


@pytest.mark.parametrize("reserve_weight", [None, 10.0])  # infeasible frames flagged; or kept solvable by reserves
def test_cubic_frames_alone_get_the_bits_of_the_batch(reserve_weight):
    """No arithmetic mixes frames (batched halvings, compaction, pair products), so one frame alone is solved alike."""
    from dataclasses import fields

    H, b = _problem(40, 11, scale=0.01)
    batch = cubic.solve_cubic(H, b, 0.01, 0.6, reserve_weight)
    assert len(set(batch.iterations.tolist())) > 3  # frames leave at different iterations
    for f in range(len(b)):
        alone = cubic.solve_cubic(H[f : f + 1], b[f : f + 1], 0.01, 0.6, reserve_weight)
        for field in fields(alone):
            assert np.array_equal(getattr(alone, field.name)[0], getattr(batch, field.name)[f], equal_nan=True)


@pytest.mark.parametrize("n", [
    0,  # no frame: the loop stops at once
    1,  # one frame
])
def test_cubic_few_frames(n):
    H, b = _problem(max(n, 1), 12, scale=0.01)
    out = cubic.solve_cubic(H[:n], b[:n], 0.01, 0.6)
    assert out.sigma.shape == (n, 9) and out.status.shape == (n,) and out.iterations.shape == (n,)
    assert np.all(out.iterations < cubic.MAX_ITERATIONS)  # solved, not run to the iteration limit


@pytest.mark.parametrize("formulation, options", [
    ("projected", {}),  # Eq. 15, the default
    ("full", {}),  # Eq. 13 with the rigid reactions
    ("projected", {"reserve_weight": 1e-3}),  # reserve torques: one more result array
    ("projected", {"muscles": False}),  # no leg solved: every muscle result NaN
])
def test_blocks_give_the_bits_of_one_pass(formulation, options, monkeypatch):
    """The per-frame stages run block by block (cache-sized): every output equals one pass over all frames."""
    from dataclasses import fields

    import jumper
    from jumper.analysis import chunks
    from jumper.export.peers import smooth_single_support
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration

    model = jumper.load_model()
    _, q, v, a = smooth_single_support(model, duration=1.2, rate=200.0, seed=4)  # SYNTHETIC, 240 frames
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    # every kind of frame, in runs that straddle the block edges: stance on either leg, flight, double support
    support = np.array(["right"] * 100 + ["flight"] * 30 + ["left"] * 50 + ["double"] * 20 + ["right"] * 40)
    one = jumper.inverse_dynamics(model, p, p_ddot, support, formulation=formulation, **options)
    monkeypatch.setattr(chunks, "BLOCK", 37)
    assert len(chunks.blocks(len(p))) == 7
    blocked = jumper.inverse_dynamics(model, p, p_ddot, support, formulation=formulation, **options)
    right = jumper.inverse_dynamics(model, p[:100], p_ddot[:100], "right", formulation=formulation, **options)
    for f in fields(one):
        x, y = getattr(one, f.name), getattr(blocked, f.name)
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=True), f.name
            # a leg that carries every frame hands its own arrays over: the same as the frames of a mixed record
            assert np.array_equal(getattr(right, f.name), x[:100], equal_nan=True), f.name
    assert (one.reserve_torques is None) == ("reserve_weight" not in options)


@pytest.mark.parametrize("n, size, expected", [
    (10, 4, [(0, 3), (3, 6), (6, 10)]),  # three blocks of nearly equal size
    (8, 8, [(0, 8)]),  # exactly one block
    (0, 8, [(0, 0)]),  # no frames: one empty block
])
def test_blocks_cover_the_frames(n, size, expected):
    from jumper.analysis.chunks import blocks

    assert blocks(n, size) == expected


@pytest.mark.parametrize("n", [
    10,  # few frames (stacked H by default)
    100,  # many frames (one einsum per halving by default)
])
def test_backtracking_stacked_or_per_halving_alike(n, monkeypatch):
    """Stacking H for one einsum or one einsum per halving: the same products in the same order, the same bits."""
    H, b = _problem(n, 13)
    rng = np.random.default_rng(14)
    mu, step = rng.normal(size=(n, 3)) * 50, rng.normal(size=(n, 3)) * 5e3
    g, _ = cubic._dual_value(mu, H, b, 0.01, 0.6, None)
    monkeypatch.setattr(cubic, "STACK_BELOW", 0)
    per_halving = cubic._backtrack_terms(mu, step, g, H, b, 0.01, 0.6, None)
    monkeypatch.setattr(cubic, "STACK_BELOW", 10**9)
    stacked = cubic._backtrack_terms(mu, step, g, H, b, 0.01, 0.6, None)
    for x, y in zip(per_halving, stacked, strict=True):
        assert np.array_equal(x, y)
