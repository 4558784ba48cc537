"""Outputs of long records drawn and written cheaply, and still right: the min/max envelope of the panels, merged
flag bands, the playback file written array by array (stored, not deflated, for long records)."""

import zipfile

import numpy as np
import pytest

import jumper
from jumper.model.kinematics import joint_and_com_positions
from jumper.model.vocabulary import Status, Support
from jumper.output import panels, playback
from jumper.output.envelope import envelope, runs


def _bins(t, bins):
    """Bin of each time stamp, by the rule of envelope()'s docstring."""
    return np.minimum(((t - t[0]) * (bins / (t[-1] - t[0]))).astype(np.int64), bins - 1)


def _signals():
    rng = np.random.default_rng(16)
    n = 50_000
    t = np.arange(n) / 200.0
    noise = rng.normal(size=n).cumsum()
    spikes = rng.normal(size=n)
    spikes[rng.integers(0, n, 40)] = 1e3 * rng.choice([-1.0, 1.0], 40)
    gaps = noise.copy()
    gaps[1000:5000] = np.nan  # a gap of many bins
    gaps[rng.integers(0, n, 300)] = np.nan  # single missing frames
    irregular = np.sort(rng.uniform(0.0, 100.0, n))
    return {
        "random walk, uniform time": (t, noise),
        "isolated spikes of 1e3 in unit noise": (t, spikes),
        "gaps: one long, many single NaN frames": (t, gaps),
        "irregular time stamps": (irregular, np.sin(irregular * 7.0) + rng.normal(size=n)),
        "monotonic ramp": (t, t * 3.0),
        "a constant": (t, np.full(n, 2.5)),
    }


SIGNALS = _signals()


@pytest.mark.parametrize("name", list(SIGNALS))
@pytest.mark.parametrize("bins", [2000, 333])  # the panels' default; an odd count that does not divide N
def test_envelope_contains_every_sample(name, bins):
    t, y = SIGNALS[name]
    td, yd = envelope(t, y, bins)
    assert len(td) <= 4 * bins
    sample_bin, drawn_bin = _bins(t, bins), _bins(td, bins)
    finite = np.isfinite(y)
    for b in np.unique(sample_bin):
        inside, drawn = y[(sample_bin == b) & finite], yd[drawn_bin == b]
        if inside.size == 0:  # a bin of NaN only is a gap: only NaN drawn there
            assert drawn.size >= 1 and np.isnan(drawn).all()
            continue
        # the extremes are copied, not computed: equal exactly, so every sample lies within the drawn extent
        assert np.nanmin(drawn) == inside.min() and np.nanmax(drawn) == inside.max()
    # every drawn vertex lies at a time stamp of a sample of its bin
    assert np.isin(td, t).all()


@pytest.mark.parametrize("n", [1, 10, 8000])  # up to 4 * bins samples the line is drawn as it is
def test_envelope_leaves_short_lines_alone(n):
    t = np.arange(n, dtype=float)
    y = np.random.default_rng(n).normal(size=n)
    td, yd = envelope(t, y, 2000)
    assert np.array_equal(td, t) and np.array_equal(yd, y)


@pytest.mark.parametrize("mask, expected", [
    ([0, 0, 0], np.zeros((0, 2))),  # nothing flagged
    ([1, 1, 1], [[0, 2]]),  # everything: one run
    ([0, 1, 0, 1, 1, 0], [[1, 1], [3, 4]]),  # an isolated frame and a pair
    ([1, 0, 0, 0, 1], [[0, 0], [4, 4]]),  # runs at both ends
])
def test_runs(mask, expected):
    assert np.array_equal(runs(np.array(mask, dtype=bool)), np.array(expected).reshape(-1, 2))


@pytest.mark.parametrize("mask, half, expected", [
    ([0, 1, 0, 0, 0, 1, 0], 0.0, [[0.1, 0.1], [0.5, 0.5]]),  # no margin: one zero-width span per run
    ([0, 1, 0, 0, 0, 1, 0], 0.25, [[-0.15, 0.75]]),  # margins overlap (0.25 to 0.35): merged into one
    ([0, 1, 0, 0, 0, 1, 0], 0.2, [[-0.1, 0.7]]),  # margins touch at 0.3 (to round-off): merged
    ([0, 1, 0, 0, 0, 1, 0], 0.15, [[-0.05, 0.25], [0.35, 0.65]]),  # 0.1 s apart: two spans
    ([1, 1, 0, 0, 0, 0, 1], 0.05, [[-0.05, 0.15], [0.55, 0.65]]),  # apart: two spans
])
def test_band_spans_merge(mask, half, expected):
    t = np.arange(len(mask)) / 10.0
    spans = panels.band_spans(t, np.array(mask, dtype=bool), half)
    np.testing.assert_allclose(spans, expected, rtol=0, atol=1e-15)  # sums of two tenths: round-off only


@pytest.fixture(scope="module")
def short(model):
    """A SYNTHETIC 40-frame right stance with two frames flagged by hand."""
    from jumper.export.peers import smooth_single_support
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration

    t, q, v, a = smooth_single_support(model, duration=0.2, rate=200.0, seed=5)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    sol = jumper.inverse_dynamics(model, p_from_q(model, q), p_ddot, ["right"] * len(t), time=t, synthetic=True)
    sol.status[[3, 4, 20]] = Status.INFEASIBLE
    return sol


def _long(sol, n):
    """``sol``'s frames repeated to n frames with increasing time (every 7th frame flagged)."""
    rows = np.arange(n) % sol.n_frames
    long = sol.take(rows)
    long.time = np.arange(n) / 200.0
    long.status[::7] = Status.INFEASIBLE
    return long


def test_long_panels_draw_few_vertices_and_one_band(short, tmp_path, monkeypatch):
    drawn = {}
    monkeypatch.setattr(panels, "save_figure", lambda fig, path, dpi, margins=None: drawn.setdefault("fig", fig))
    sol = _long(short, 60_000)
    panels.phase_panels(sol, tmp_path / "panels.png", "long")
    for a in drawn["fig"].axes:
        assert all(len(line.get_xdata()) <= 4 * 2000 for line in a.lines)
        assert not a.patches  # no patch per flagged frame
        assert len(a.collections) == 2  # the flagged frames and the support, one collection each


def test_panels_of_a_short_record_draw_every_sample(short, tmp_path, monkeypatch):
    drawn = {}
    monkeypatch.setattr(panels, "save_figure", lambda fig, path, dpi, margins=None: drawn.setdefault("fig", fig))
    panels.phase_panels(short, tmp_path / "panels.png", "short")
    line = drawn["fig"].axes[0].lines[0]
    assert np.array_equal(line.get_ydata(), short.ground_reaction[:, 1] / short.body_weight)
    red = drawn["fig"].axes[0].collections[0]
    assert len(red.get_paths()) == 2  # frames 3-4 as one band, frame 20 another


def test_configuration_of_rows_equals_the_whole(short):
    O, theta = short.configuration()
    O2, theta2 = short.configuration(slice(5, 17))
    assert np.array_equal(O[5:17], O2) and np.array_equal(theta[5:17], theta2)  # per-frame formulas: bit equal


@pytest.mark.parametrize("compress_max, method", [
    (playback.COMPRESS_MAX, zipfile.ZIP_DEFLATED),  # a short record: deflated as before
    (10, zipfile.ZIP_STORED),  # as a long record: stored
])
def test_playback_written_array_by_array(model, short, tmp_path, monkeypatch, compress_max, method):
    monkeypatch.setattr(playback, "COMPRESS_MAX", compress_max)
    monkeypatch.setattr(playback, "CHUNK", 16)  # several chunks of the configuration
    path = playback.write_playback(model, short, tmp_path / "playback.npz")
    with zipfile.ZipFile(path) as archive:
        assert {i.compress_type for i in archive.infolist()} == {method}
    data = playback.read_playback(path)
    O, theta = short.configuration()
    _, C = joint_and_com_positions(model, O[:, 0], theta)
    # the one-shot formulas of the previous writer, bit for bit
    assert np.array_equal(data["joint_positions"], O) and np.array_equal(data["theta"], theta)
    assert np.array_equal(data["centre_of_mass"], (C * model.masses[:, None]).sum(1) / model.masses.sum())
    assert np.array_equal(data["ground_reaction"], short.ground_reaction)


def test_subphase_bands_one_collection_each_and_named(short, tmp_path, monkeypatch):
    drawn = {}
    monkeypatch.setattr(panels, "save_figure", lambda fig, path, dpi, margins=None: drawn.setdefault("fig", fig))
    subphase = np.repeat([1, 2, 3, 2], 10)  # heel, flat, ball, flat again: flat is two runs of one collection
    panels.phase_panels(short, tmp_path / "panels.png", "phases", subphase=subphase)
    first = drawn["fig"].axes[0]
    assert [len(c.get_paths()) for c in first.collections] == [2, 1, 2, 1]  # red (frames 3-4, 20), heel, flat, ball
    assert {"heel", "flat", "ball"} <= set(first.get_legend_handles_labels()[1])


# --- long records in bounded memory: one leg's arrays on demand, one pass for both tables, one pass over q -------

@pytest.fixture(scope="module")
def recording(model, tmp_path_factory):
    """A SYNTHETIC 300-frame right stance through analyze_recording, the pelvis pass in blocks of 64 frames;
    frame 10 turned into a double-support frame whose left leg is kept in extra["other_leg"] (by hand)."""
    from jumper.analysis import recording as rec
    from jumper.export.peers import smooth_single_support
    from jumper.recordings.markers_csv import write_markers_csv
    from jumper.synthesis.truth import synthetic_markers

    t, q, _, _ = smooth_single_support(model, duration=1.5, rate=200.0, seed=6)
    path = write_markers_csv(tmp_path_factory.mktemp("rec") / "stance.csv", t, synthetic_markers(model, q),
                             np.full(len(t), "right"), "SYNTHETIC test motion")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rec, "COM_BLOCK", 64)  # 300 frames: five blocks, the last one short
        analysis = rec.analyze_recording(model, path)
    sol = analysis.solution
    sol.support[10] = Support.DOUBLE
    other = {name: np.full(getattr(sol, name).shape, np.nan) for name in rec.LEG_FIELDS}
    for name in rec.LEG_FIELDS:
        other[name][10] = -getattr(sol, name)[10]  # any numbers: the left leg's own
    sol.extra["other_leg"] = other
    return analysis


def test_mean_centre_of_mass_height_from_the_pelvis_pass(model, recording):
    from jumper.analysis.quality import _mean_com_height

    # the same blocks, the same reductions: equal to the last bit, not only to round-off
    assert recording.quality.com_height == _mean_com_height(model, recording.solution.q, block=64)


@pytest.mark.parametrize("side, rows, source", [
    ("right", "supporting", "contract"),  # the supporting leg: the contract's values
    ("left", "supporting", "nan"),  # a leg that carries nothing: NaN
    ("left", "double", "other"),  # the less loaded leg of a double-support frame: extra["other_leg"]
    ("right", "double", "contract"),  # the more loaded one: the contract
])
@pytest.mark.parametrize("name", ["muscle_forces", "moment_arms", "joint_reactions"])
def test_leg_values_built_on_demand(recording, side, rows, source, name):
    from jumper.analysis.recording import leg_values

    sol = recording.solution
    where = np.arange(sol.n_frames) != 10 if rows == "supporting" else np.arange(sol.n_frames) == 10
    got = leg_values(sol, side, name)[where]
    expected = {"contract": getattr(sol, name)[where], "nan": np.full(got.shape, np.nan),
                "other": sol.extra["other_leg"][name][where]}[source]
    assert np.array_equal(got, expected, equal_nan=True)  # copies: bit for bit
    assert np.array_equal(leg_values(sol, side, name, 2)[where], got[:, 2], equal_nan=True)  # one column alone


@pytest.mark.parametrize("side, expected", [
    ("right", "contract"),  # the supporting leg in every frame: a view of the contract
    ("left", "nan"),  # a leg that never carries the body: NaN without a per-frame copy
])
def test_leg_values_without_a_second_leg_are_read_only_views(recording, side, expected):
    from jumper.analysis.recording import leg_values

    sol = recording.solution.take(slice(20, 80))  # no double-support frame in these
    sol.extra.pop("other_leg")
    got = leg_values(sol, side, "moment_arms")
    assert not got.flags.writeable
    if expected == "contract":
        assert np.shares_memory(got, sol.moment_arms) and np.array_equal(got, sol.moment_arms)
    else:
        assert got.shape == sol.moment_arms.shape and np.isnan(got).all() and got.strides == (0, 0, 0)


@pytest.mark.parametrize("side, name, message", [
    ("middle", "muscle_forces", "leg_values: side one of"),  # not a side
    ("right", "muscle_stresses", "'muscle_stresses'"),  # not a per-leg array
])
def test_leg_values_refuses(recording, side, name, message):
    from jumper.analysis.recording import leg_values

    with pytest.raises(jumper.JumperError, match=message):
        leg_values(recording.solution, side, name)


def _reference_tables(sol) -> tuple[str, str]:
    """results.csv and results.sto written the plain way, one value at a time (the rule of jumper.output.tables):
    the CSV "" where NaN, labels quoted by the csv module; the STO every value %.9g as a float, a group 0 where one
    of its values is not finite, its flags after the first five columns and the +Z torques last."""
    import csv
    import io

    from jumper.model.vocabulary import Support, labels
    from jumper.output import tables
    from jumper.output.conventions import opensim_coordinate_names

    cols = tables.result_table(sol)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow([c.name for c in cols])
    for k in range(sol.n_frames):
        row = []
        for c in cols:
            v = c.values[k]
            if c.kind == "flag":
                row.append("true" if v else "false")
            elif c.kind in ("support", "status"):
                row.append(labels([v], Support if c.kind == "support" else Status)[0])
            else:
                row.append("" if v != v else tables.FORMAT % v)
        writer.writerow(row)
    torques = [(f"{name}_moment", sol.joint_torques[:, j], tables._moment_group(j))
               for j, name in enumerate(opensim_coordinate_names(sol.model)[3:])]
    numbers = [(c.name, np.asarray(c.values, dtype=float), c.group) for c in cols] + torques
    groups = list(dict.fromkeys(g for _, _, g in numbers if g is not None))
    valid = {g: np.all([np.isfinite(v) for _, v, gg in numbers if gg == g], axis=0) for g in groups}
    layout = numbers[:5] + [(f"valid_{g}", valid[g].astype(float), None) for g in groups] + numbers[5:]
    lines = [f"results\nversion=1\nnRows={sol.n_frames}\nnColumns={len(layout)}\ninDegrees=no\n"
             f"comment={tables._sto_comment(sol)}\nendheader\n" + "\t".join(name for name, _, _ in layout)]
    for k in range(sol.n_frames):
        lines.append("\t".join(tables.FORMAT % (v[k] if g is None or valid[g][k] else 0.0) for _, v, g in layout))
    return text.getvalue(), "\n".join(lines) + "\n"


@pytest.mark.parametrize("block", [7, 10_000])  # many blocks, a short last one; one block for the whole record
def test_both_tables_in_one_pass_are_the_plain_writers_files(recording, tmp_path, monkeypatch, block):
    from jumper.output import tables

    monkeypatch.setattr(tables, "_BLOCK", block)
    sol = recording.solution.take(slice(0, 60))
    sol.status[[3, 4]] = Status.INFEASIBLE  # flagged frames: their muscles not computed
    sol.muscle_forces[[3, 4]] = np.nan
    sol.ground_reaction[5, 0] = np.inf  # "inf" in the CSV, its group 0 in the STO
    sol.joint_torques[6, 0], sol.joint_torques[7, 0] = 0.0, -0.0  # the neck's moment is -tau: "-0" and "0"
    csv_path, sto_path = tables.write_results_tables(sol, tmp_path / "results.csv", tmp_path / "results.sto")
    csv_text, sto_text = _reference_tables(sol)
    assert csv_path.read_text(encoding="utf-8") == csv_text
    assert sto_path.read_text(encoding="utf-8") == sto_text
    assert tables.write_results_csv(sol, tmp_path / "alone.csv").read_text(encoding="utf-8") == csv_text
    alone = tables.write_results_sto(sol, tmp_path / "results.sto").read_text(encoding="utf-8")
    assert alone == sto_text


def test_both_tables_refuse_before_writing_either(recording, tmp_path):
    from jumper.output import tables

    sol = recording.solution.take(slice(0, 20))
    sol.time = sol.time.copy()
    sol.time[4] = np.nan  # OpenSim's Storage would stop reading at this row
    with pytest.raises(jumper.JumperError, match="frame 4: column 'time' is not finite"):
        tables.write_results_tables(sol, tmp_path / "results.csv", tmp_path / "results.sto")
    assert not any(tmp_path.iterdir())  # neither file, nor a partial one


def test_second_process_writes_the_same_files(recording, tmp_path, monkeypatch):
    from dataclasses import replace

    from jumper.output import recording as out

    monkeypatch.setattr(out, "PARALLEL_FRAMES", 100)  # the 300-frame record counts as long
    # threads earlier tests leave in this process (Dask's IO loop after test_batch) would keep the writer in one
    # process; the forked child touches none of them, so they are hidden here (the guard itself: the next test)
    monkeypatch.setattr(out.threading, "active_count", lambda: 1)
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    out.write_recording(recording, serial)  # one worker asked: one process
    assert not out.two_processes(recording)
    two = replace(recording, workers=2)
    assert out.two_processes(two)
    out.write_recording(two, parallel)
    for name in out.RESULT_FILES:  # summaries included: nothing in them depends on who wrote the files
        assert (serial / name).read_bytes() == (parallel / name).read_bytes(), name


@pytest.mark.parametrize("caller_froze", [
    False,  # nothing frozen before: the writer's own freeze is undone
    True,  # the caller froze its objects: they stay frozen, the writer neither freezes nor thaws
])
def test_second_process_leaves_the_collector_as_it_found_it(recording, tmp_path, monkeypatch, caller_froze):
    import gc
    from dataclasses import replace

    from jumper.output import recording as out

    monkeypatch.setattr(out, "PARALLEL_FRAMES", 100)
    monkeypatch.setattr(out.threading, "active_count", lambda: 1)  # as above: earlier tests' threads hidden
    if caller_froze:
        gc.freeze()
    before = gc.get_freeze_count()
    try:
        out.write_recording(replace(recording, workers=2), tmp_path / "result")
        assert gc.get_freeze_count() == before and (before > 0) == caller_froze
    finally:
        gc.unfreeze()
    assert (tmp_path / "result" / "playback.npz").is_file()


def test_no_second_process_beside_another_thread(recording, monkeypatch):
    # a process forked beside a running thread may inherit a lock that thread holds: one process then
    import threading
    from dataclasses import replace

    from jumper.output import recording as out

    monkeypatch.setattr(out, "PARALLEL_FRAMES", 100)
    two = replace(recording, workers=2)
    monkeypatch.setattr(out.threading, "active_count", lambda: 1)
    assert out.two_processes(two)  # long, two workers asked, alone: two processes
    monkeypatch.undo()
    monkeypatch.setattr(out, "PARALLEL_FRAMES", 100)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert not out.two_processes(two)
    finally:
        stop.set()
        other.join()


def test_second_process_failure_is_raised_and_nothing_replaced(recording, tmp_path, monkeypatch):
    from dataclasses import replace

    from jumper.output import recording as out

    def broken(*args, **kwargs):
        raise jumper.JumperError("disk full (simulated)")

    monkeypatch.setattr(out, "PARALLEL_FRAMES", 100)
    monkeypatch.setattr(out.threading, "active_count", lambda: 1)  # as above: earlier tests' threads hidden
    monkeypatch.setattr(out, "write_playback", broken)  # inherited by the forked writer
    folder = tmp_path / "result"
    with pytest.raises(jumper.JumperError, match=r"result: writing coordinates.mot, playback.npz and panels.png "
                                                 r"\(second process\) failed: JumperError: disk full \(simulated\)"):
        out.write_recording(replace(recording, workers=2), folder)
    assert list(tmp_path.iterdir()) == []  # no result, no staging folder left
