"""jumper batch: the manifest's checks, Dask against the serial run, reuse of finished trials, failures, group curves.

Time on the 2 shared cores: 22-28 s at a load of 2-4 (64 s before the workers were forked), nearly all in four
LocalCluster runs (the example manifest's eight trials on two workers; four trials, then three of them and a
failing one, for the reuse; two SYNTHETIC records that need no shared data, so CI runs the cluster too) and the 5 s
connection timeout; the manifest and group-curve tests take well under a second.
"""

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import jumper
from jumper.analysis import group_curves as gc
from jumper.analysis.batch import analyze_trial
from jumper.analysis.manifest import Trial, key_lines, read_manifest
from jumper.cli import main
from jumper.errors import JumperError
from jumper.model.vocabulary import Support
from jumper.output import batch as batch_module
from jumper.output.batch import CONNECT_TIMEOUT, STAMP, batch, run_trial, scaled_models
from jumper.output.group_panels import read_contacts, write_contacts

ROOT = Path(__file__).resolve().parents[1]
DJ = "opencap-subject4-dropjump"


@pytest.fixture
def fixed_code(monkeypatch):
    """Jumper's code digest pinned: other edits of the source tree during a test must not redo every trial."""
    monkeypatch.setattr(batch_module, "code_digest", lambda: "test-code")


def manifest(tmp_path, trials: str, data, copies=None) -> Path:
    """A manifest in tmp_path: subject 4 of OpenCap (the example's figures), {data} a folder of recordings.

    Lines: 1 [paths], 2 data, 3 copies (or blank), 4 [subjects.s4], 5-7 its keys, 8 blank, the trials from 9 on.
    """
    path = tmp_path / "trials.toml"
    path.write_text(f'[paths]\ndata = "{data}"\n' + (f'copies = "{copies}"\n' if copies else "\n") +
                    '[subjects.s4]\nmass = 60.03\nheight = 1.68\nmapping = "{mappings}/opencap_subject4.toml"\n\n'
                    f"{trials}", encoding="utf-8")
    return path


def drop_jump(name: str, root: str = "data") -> str:
    """A [trials.NAME] table of OpenCap's drop jump NAME, its files in the folder {root}/opencap-subject4-dropjump."""
    return (f'[trials.{name}]\nsubject = "s4"\nmarkers = "{{{root}}}/{DJ}/{name}.trc"\n'
            f'forces = "{{{root}}}/{DJ}/{name}_grf.mot"\n\n')


# ---- the manifest: every mistake a JumperError naming its line, before any work ----

GOOD = 'markers = "{data}/DJ1.trc"\nforces = "{data}/DJ1_grf.mot"\n'
MISTAKES = [
    # a missing markers file: the line of its key
    ('[trials.A]\nsubject = "s4"\nmarkers = "{data}/DJ9.trc"\n', 11, r"trials\.A\.markers: no file .*DJ9\.trc"),
    # an unknown option, with the nearest known one
    (f'[trials.A]\nsubject = "s4"\n{GOOD}cutof = 8\n', 13, r"trials\.A\.cutof: unknown key \(did you mean 'cutoff'"),
    # a trial without mass (nor a model): the line of its table
    (f'[trials.A]\nmapping = "{{mappings}}/opencap_subject4.toml"\n{GOOD}', 9, r"trials\.A: no body: give mass"),
    # mass without height
    (f'[trials.A]\nmapping = "{{mappings}}/opencap_subject4.toml"\nmass = 70\n{GOOD}', 9, r"trials\.A: no body"),
    # two trials writing the same folder (case-insensitive file systems too): the second one's out key
    (f'[trials.A]\nsubject = "s4"\n{GOOD}\n[trials.B]\nsubject = "s4"\n{GOOD}out = "a"\n', 18,
     r"trials\.B\.out: writes a/ like trials\.A \(line 9\)"),
    # a subject that is not defined
    (f'[trials.A]\nsubject = "s44"\n{GOOD}', 10, r"trials\.A\.subject: no \[subjects\.s44\] \(did you mean 's4'"),
    # an unknown {folder}
    ('[trials.A]\nsubject = "s4"\nmarkers = "{dat}/DJ1.trc"\n', 11, r"unknown folder \{dat\} \(did you mean 'data'"),
    # an option value out of its table
    (f'[trials.A]\nsubject = "s4"\n{GOOD}criterion = "quadratic"\n', 13, r"criterion: unknown value 'quadratic'"),
    # a negative cut-off
    (f'[trials.A]\nsubject = "s4"\n{GOOD}cutoff = -3\n', 13, r"cutoff: must be a positive number, got -3"),
    # a misspelt table
    (f'[trial.A]\nsubject = "s4"\n{GOOD}', 9, r"trial: unknown key \(did you mean 'trials'"),
    # a .trc without a mapping
    (f'[trials.A]\nmass = 60\nheight = 1.7\n{GOOD}', 9, r"trials\.A: a \.trc recording needs a mapping"),
    # a model and a scaled body at once
    (f'[trials.A]\nsubject = "s4"\nmodel = "{{models}}/blajer2013_subject.urdf"\n{GOOD}', 9,
     r"model and mass/height exclude each other"),
    # a forces file that holds no forces
    ('[trials.A]\nsubject = "s4"\nmarkers = "{data}/DJ1.trc"\nforces = "{data}/DJ2.trc"\n', 12,
     r"trials\.A\.forces: DJ2\.trc: forces are read from \.c3d, \.mot, \.sto"),
    # an output name the batch keeps for itself
    (f'[trials.A]\nsubject = "s4"\n{GOOD}out = "trials.csv"\n', 13, r"output folder 'trials\.csv' must be a name"),
    # invalid TOML: tomllib's own position
    (f'[trials.A]\nsubject = "s4\n{GOOD}', None, r"not valid TOML \(.*line 10"),
    # no trial at all
    ("", 1, r"trials: no trials: add \[trials\.NAME\] tables"),
]


@pytest.mark.parametrize("trials, line, message", MISTAKES)
def test_manifest_mistakes_name_their_line_before_any_work(tmp_path, shared_data, trials, line, message):
    path = manifest(tmp_path, trials, shared_data / DJ)
    with pytest.raises(JumperError, match=message if line is None else rf"trials\.toml:{line}: [^\n]*{message}"):
        batch(path, tmp_path / "out")
    assert not (tmp_path / "out").exists()  # nothing was written


def test_a_missing_folder_of_paths_names_its_line(tmp_path, shared_data):
    path = manifest(tmp_path, f'[trials.A]\nsubject = "s4"\n{GOOD}', shared_data / DJ, copies="nowhere")
    with pytest.raises(JumperError, match=r"trials\.toml:3: paths\.copies: no folder .*nowhere"):
        read_manifest(path)


def test_every_mistake_is_reported_at_once(tmp_path, shared_data):
    path = manifest(tmp_path, f'[trials.A]\nsubject = "s44"\n{GOOD}cutof = 8\n', shared_data / DJ)
    with pytest.raises(JumperError, match=r"(?s)2 mistake.*:10: trials\.A\.subject.*:13: trials\.A\.cutof"):
        read_manifest(path)


def test_key_lines_follows_headers_quotes_dotted_keys_and_multiline_strings():
    text = '[a]\nx = 1\n"q.k" = 2\nnote = """\ny = 3\n"""\n[ b . "c" ]\nd.e = 4\n'
    assert key_lines(text) == {("a",): 1, ("a", "x"): 2, ("a", "q.k"): 3, ("a", "note"): 4, ("b",): 7, ("b", "c"): 7,
                               ("b", "c", "d", "e"): 8}  # y = 3 sits inside a string: not a key


def test_example_manifest_lists_every_shared_trial_with_plates(shared_data):
    trials = read_manifest(ROOT / "examples" / "shared_trials.toml").trials
    assert {t.markers.relative_to(shared_data).as_posix() for t in trials} == {
        *(f"{DJ}/{n}.trc" for n in ("DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3")),
        "dorn2012-sprint/JA1Gait35.trc", "hamner2010-treadmill-run/subject02_running.trc"}
    assert all(t.forces is not None and t.forces.is_file() for t in trials)
    assert {(t.subject, t.mass, t.height) for t in trials if t.name.startswith("DJ")} == {("opencap4", 60.03, 1.68)}


# ---- Dask against the serial run, bit for bit ----

def test_local_cluster_gives_the_serial_results_bit_for_bit(tmp_path, shared_data, fixed_code):
    path = ROOT / "examples" / "shared_trials.toml"
    result = batch(path, tmp_path / "dask", workers=2)
    assert result.ok, result.failed()
    serial = tmp_path / "serial"
    models = scaled_models(read_manifest(path), tmp_path / "dask" / "_models")  # the same files, left as they are
    for trial in read_manifest(path).trials:  # the workers' function, in this process, one trial after the other
        alone = run_trial(trial, models[trial.name], serial / trial.out, "test-code")
        assert alone.ok, alone.error
        ran = next(t for t in result.trials if t.name == trial.name)
        assert ran.figures["digest"] == alone.figures["digest"]  # every per-frame array, byte for byte
        names = sorted(p.name for p in (serial / trial.out).iterdir() if p.name != STAMP)
        assert {"results.csv", "results.sto", "contacts.csv", "summary.txt"} <= set(names)
        for name in names:
            assert (tmp_path / "dask" / trial.out / name).read_bytes() == (serial / trial.out / name).read_bytes(), name
    table = (tmp_path / "dask" / "trials.csv").read_text(encoding="utf-8").splitlines()
    assert len(table) == 1 + 8 and all(",ok,false,," in row for row in table[1:])
    groups = {tuple(row.split(",")[:2]) for row in result.group_curves.read_text(encoding="utf-8").splitlines()[1:]}
    assert groups == {("opencap4", "double"), ("dorn_ja1", "right"), ("dorn_ja1", "left"), ("hamner02", "right"),
                      ("hamner02", "left")}
    assert sorted(p.name for p in result.figures) == ["group_curves_dorn_ja1.png", "group_curves_hamner02.png",
                                                      "group_curves_opencap4.png"]


# ---- re-runs: finished trials reused, touched, interrupted and incomplete ones redone; a failing trial ----

def test_rerun_reuses_finished_trials_redoes_the_others_and_survives_a_failing_one(tmp_path, shared_data, fixed_code,
                                                                                    capsys):
    copies = tmp_path / "data" / DJ
    copies.mkdir(parents=True)
    for name in ("DJ2.trc", "DJ2_grf.mot"):  # an input this test may touch: a copy of the read-only data
        shutil.copy(shared_data / DJ / name, copies / name)
    trials = drop_jump("DJ1") + drop_jump("DJ2", root="copies") + drop_jump("DJ3") + drop_jump("DJAsym1")
    path = manifest(tmp_path, trials, shared_data, copies=tmp_path / "data")
    out = tmp_path / "out"
    first = batch(path, out, workers=2)
    assert first.check() == {"trials": 4, "ran": 4, "reused": 0, "failed": 0, "ok": True}
    before = {t: (out / t / "results.csv").stat().st_mtime_ns for t in ("DJ1", "DJ2", "DJ3", "DJAsym1")}

    # nothing changed: every trial reused, no cluster started, no result rewritten (the command line this time; its
    # stderr is no terminal here, so no progress line)
    assert main(["batch", str(path), "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert "4 trials: 0 analysed, 4 up to date, 0 failed" in printed.out and "\r" not in printed.err
    assert {t: (out / t / "results.csv").stat().st_mtime_ns for t in before} == before

    (out / "DJ1" / STAMP).unlink()  # interrupted before its stamp
    stat = (copies / "DJ2.trc").stat()
    os.utime(copies / "DJ2.trc", ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))  # an input touched
    (out / "DJ3" / "panels.png").unlink()  # an output lost
    # and a trial that fails: the sprint's mapping on a drop jump, a valid mapping file naming markers the
    # recording lacks, which only the analysis finds
    bad = drop_jump("DJ2").replace("[trials.DJ2]", "[trials.bad]") + 'mapping = "{mappings}/dorn2012_sprint.toml"\n'
    path.write_text(path.read_text(encoding="utf-8") + bad, encoding="utf-8")
    seen = []
    third = batch(path, out, workers=2, progress=lambda done, total: seen.append((done, total)))
    assert {t.name: t.reused for t in third.trials} == {"DJ1": False, "DJ2": False, "DJ3": False, "DJAsym1": True,
                                                        "bad": False}
    assert (out / "DJ3" / "panels.png").is_file()
    assert seen[0] == (1, 5) and seen[-1] == (5, 5) and len(seen) == 5  # the reused one, then each trial run
    assert [t.figures["digest"] for t in third.trials[:4]] == [t.figures["digest"] for t in first.trials]
    assert not third.ok and list(third.failed()) == ["bad"] and third.check()["ran"] == 3
    assert "DJ2.trc" in third.failed()["bad"]
    rows = (out / "trials.csv").read_text(encoding="utf-8").splitlines()
    assert rows[4].startswith("DJAsym1,s4,ok,true,,") and rows[5].startswith("bad,s4,failed,false,")
    assert not (out / "bad" / STAMP).exists()  # so the next run tries it again


def test_a_trial_states_its_subject_and_default_steps_as_jumper_analyze_does(tmp_path, shared_data):
    # summary.txt of a batch trial: the subject's mass, height and scaling and every default step applied or declined
    # with its reason, the lines jumper.analyze writes for the same recording and body (the batch once said "height
    # not stated" and listed no default)
    manifest_ = read_manifest(manifest(tmp_path, drop_jump("DJ1"), shared_data))
    ours = analyze_trial(manifest_.trials[0], scaled_models(manifest_, tmp_path / "_models")["DJ1"])
    theirs = jumper.analyze(shared_data / DJ / "DJ1.trc", mapping=ROOT / "jumper/models/mappings/opencap_subject4.toml",
                            forces=shared_data / DJ / "DJ1_grf.mot", mass=60.03, height=1.68)
    assert ours.defaults == theirs.defaults and len(ours.defaults) == 3
    mine, yours = ours.quality.subject, theirs.quality.subject
    assert (mine.mass, mine.height, mine.sha256) == (yours.mass, yours.height, yours.sha256)
    assert "de Leva (1996) scaling (male)" in mine.source
    assert np.array_equal(ours.solution.joint_torques, theirs.solution.joint_torques, equal_nan=True)


def test_a_changed_code_or_option_redoes_a_trial(tmp_path, shared_data, fixed_code):
    path = manifest(tmp_path, drop_jump("DJ1"), shared_data)
    trial = read_manifest(path).trials[0]
    model = scaled_models(read_manifest(path), tmp_path / "_models")[trial.name]
    assert run_trial(trial, model, tmp_path / "DJ1", "code-a").ok
    assert batch_module.reuse(trial, model, tmp_path / "DJ1", "code-a") is not None  # the stamp matches
    assert batch_module.reuse(trial, model, tmp_path / "DJ1", "code-b") is None  # new code, new results
    path.write_text(path.read_text(encoding="utf-8") + "cutoff = 8.0\n", encoding="utf-8")
    assert batch_module.reuse(read_manifest(path).trials[0], model, tmp_path / "DJ1", "code-a") is None


# ---- an unreachable scheduler, bad cluster options ----

def test_unreachable_scheduler_errors_within_seconds(tmp_path, shared_data):
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    path = manifest(tmp_path, drop_jump("DJ1"), shared_data)
    start = time.perf_counter()
    with pytest.raises(JumperError, match=rf"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:{port} within"):
        batch(path, tmp_path / "out", scheduler=f"tcp://127.0.0.1:{port}")
    # Dask retries the refused connection until CONNECT_TIMEOUT; the rest (manifest, models, importing dask) takes
    # well under 5 s even on a loaded machine
    assert time.perf_counter() - start < CONNECT_TIMEOUT + 5.0


@pytest.mark.parametrize("options, message", [
    ({"workers": 0}, r"workers must be a whole number between 1 and 64"),  # no workers
    ({"workers": 2, "scheduler": "tcp://127.0.0.1:8786"}, r"a scheduler brings its own workers"),  # both
])
def test_bad_cluster_options(tmp_path, shared_data, options, message):
    with pytest.raises(JumperError, match=message):
        batch(manifest(tmp_path, drop_jump("DJ1"), shared_data), tmp_path / "out", **options)


# ---- group curves of records with known contacts ----

def record(n=60, rate=100.0):
    """SYNTHETIC support schedule: flight, right 10 frames, flight, left 15, flight, double 20, flight; a right
    contact cut by the start and one too short (3 frames = 0.02 s) are to be left out."""
    support = np.zeros(n, dtype=np.int8)
    support[:2] = Support.RIGHT  # cut by the record's start
    support[5:15] = Support.RIGHT
    support[18:21] = Support.LEFT  # 0.02 s < MIN_DURATION
    support[24:39] = Support.LEFT
    support[40:55] = Support.DOUBLE
    return np.arange(n) / rate, support


def test_contacts_are_the_complete_runs_of_one_support():
    t, support = record()
    assert gc.find_contacts(t, support) == [gc.Contact(5, 15, Support.RIGHT), gc.Contact(24, 39, Support.LEFT),
                                            gc.Contact(40, 55, Support.DOUBLE)]


@pytest.mark.parametrize("a, b", [
    (700.0, 0.0),  # a constant force gives back the constant, SD 0
    (-250.0, 1500.0),  # a force linear in stance gives back the line a + b s / 100
])
def test_group_curves_of_known_contacts_are_the_known_curves(a, b):
    t, support = record()
    values = np.full((len(t), len(gc.VARIABLES)), np.nan)
    for c in gc.find_contacts(t, support):
        stance = (t[c.start:c.stop] - t[c.start]) / (t[c.stop - 1] - t[c.start])
        values[c.start:c.stop] = (a + b * stance)[:, None]
    contacts, curves = gc.contact_curves(t, support, values)
    groups = gc.group_curves([("s", contacts, curves), ("s", contacts, curves)])
    assert [(g.support, g.contacts, g.trials) for g in groups] == [(Support.RIGHT, 2, 2), (Support.LEFT, 2, 2),
                                                                   (Support.DOUBLE, 2, 2)]
    line = (a + b * gc.PERCENT / 100)[:, None]
    for g in groups:
        # a few rounding steps per point (the stance fraction, the interpolation, the mean): 1e-13 of the
        # magnitude is far below any real difference and far above round-off (~1e-15)
        np.testing.assert_allclose(g.mean_contacts, np.broadcast_to(line, g.mean_contacts.shape), rtol=1e-13,
                                   atol=1e-13 * (abs(a) + abs(b)))
        np.testing.assert_allclose(g.mean_trials, g.mean_contacts, rtol=0, atol=1e-13 * (abs(a) + abs(b)))
        assert np.all(g.sd_contacts <= 1e-12 * (abs(a) + abs(b))) and np.all(g.n_contacts == 2)
        if b == 0:
            assert np.all(g.mean_contacts == a) and np.all(g.sd_contacts == 0)  # exactly, not to round-off


def test_means_across_contacts_and_across_trials():
    # trial 1: one right contact at 100 N; trial 2: three at 200 N; a flagged (NaN) point in one of trial 2's
    contacts = [gc.Contact(1, 5, Support.RIGHT)]
    one = np.full((1, 101, 2), 100.0)
    three = np.full((3, 101, 2), 200.0)
    three[0, 50, 0] = np.nan
    [g] = gc.group_curves([("s", contacts, one), ("s", contacts * 3, three)])
    assert g.mean_contacts[0, 0] == (100 + 3 * 200) / 4 and g.n_contacts[0, 0] == 4
    assert g.mean_contacts[50, 0] == 500 / 3 and g.n_contacts[50, 0] == 3  # the flagged point left out
    assert g.mean_trials[0, 0] == 150 and g.n_trials[0, 0] == 2
    np.testing.assert_allclose(g.sd_trials[0, 0], 100 / np.sqrt(2), rtol=1e-15)  # sample SD of (100, 200)
    assert np.isnan(gc.statistics(one)[1]).all()  # one contact: no SD


def test_double_support_curves_follow_the_more_loaded_foot():
    n = 4
    support = np.array([0, 3, 3, 0], dtype=np.int8)
    feet = {"right": np.tile([1.0, 400.0, 5.0], (n, 1)), "left": np.tile([2.0, 300.0, 6.0], (n, 1))}
    feet["left"][2, 1] = 500.0  # frame 2: the left foot carries more
    sol = SimpleNamespace(support=support, ground_reaction=np.zeros((n, 3)), joint_torques=np.arange(n * 13.0)
                          .reshape(n, 13), muscle_forces=np.ones((n, 9)), joint_reactions=np.ones((n, 6)),
                          extra={"measured_feet": feet})
    assert gc.supporting_leg(sol).tolist() == [Support.FLIGHT, Support.RIGHT, Support.LEFT, Support.FLIGHT]
    v = gc.contact_variables(sol)
    assert v[1, :3].tolist() == [1.0, 400.0, 5.0] and v[2, :3].tolist() == [2.0, 500.0, 6.0]
    assert v[1, 3:6].tolist() == sol.joint_torques[1, 7:10].tolist()  # right hip, knee, ankle
    assert v[2, 3:6].tolist() == sol.joint_torques[2, 10:13].tolist()  # left
    assert np.isnan(v[[0, 3]]).all()


def test_contacts_file_round_trip(tmp_path):
    t, support = record()
    values = np.arange(len(t) * len(gc.VARIABLES), dtype=float).reshape(len(t), -1)  # 9 digits hold them exactly
    contacts, curves = gc.contact_curves(t, support, values)
    back_contacts, back = read_contacts(write_contacts(tmp_path / "contacts.csv", t, contacts, curves))
    assert back_contacts == contacts
    np.testing.assert_allclose(back, curves, rtol=5e-9)  # %.9g: half a unit of the ninth digit


def test_without_dask_every_module_imports_and_batch_names_the_extra(tmp_path, shared_data):
    # a core install: dask and distributed cannot be imported; the command line still loads, the batch says why not
    path = manifest(tmp_path, drop_jump("DJ1"), shared_data)
    code = ("import sys; sys.modules['dask'] = sys.modules['distributed'] = None\n"
            "import jumper.cli, jumper.output.batch as b\n"
            "from jumper.errors import JumperError\n"
            f"try:\n    b.batch({str(path)!r}, {str(tmp_path / 'out')!r})\n"
            "except JumperError as e:\n    print(e)\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, encoding="utf-8", timeout=120)
    assert run.returncode == 0, run.stderr
    assert "install the extra 'cluster'" in run.stdout


def test_local_cluster_on_synthetic_records_equals_the_serial_run(tmp_path, model, data, fixed_code):
    # without the shared recordings (CI's fresh machine): the SYNTHETIC triple jump as base-point CSVs, exact and
    # with 1 mm of seeded noise, on the bundled model; two workers against the same function run here
    from jumper.model.vocabulary import labels
    from jumper.recordings.markers_csv import write_markers_csv

    rng = np.random.default_rng(7)
    noisy = {k: v + rng.normal(scale=1e-3, size=v.shape) for k, v in data["points"].items()}
    for name, points in (("exact", data["points"]), ("noisy", noisy)):
        write_markers_csv(tmp_path / f"{name}.csv", data["t"], points, labels(data["support"], Support),
                          comment="SYNTHETIC triple jump (jumper.synthesis)")
    path = tmp_path / "synthetic.toml"
    path.write_text('[defaults]\nmodel = "{models}/blajer2013_subject.urdf"\n\n[trials.exact]\nmarkers = "exact.csv"'
                    '\nsubject = "jumper"\n\n[trials.noisy]\nmarkers = "noisy.csv"\nsubject = "jumper"\n'
                    '\n[subjects.jumper]\n', encoding="utf-8")
    environ = dict(os.environ)
    result = batch(path, tmp_path / "dask", workers=2)
    assert result.ok, result.failed()
    # Dask's nannies write their workers' variables (OMP_NUM_THREADS, MALLOC_TRIM_THRESHOLD_, ...) into this
    # process's environment: the batch puts it back
    assert dict(os.environ) == environ
    for trial in read_manifest(path).trials:
        alone = run_trial(trial, trial.model, tmp_path / "serial" / trial.out, "test-code")
        assert alone.figures["digest"] == next(t for t in result.trials if t.name == trial.name).figures["digest"]
        for name in ("results.csv", "contacts.csv"):
            assert (tmp_path / "dask" / trial.out / name).read_bytes() == \
                (tmp_path / "serial" / trial.out / name).read_bytes()
        # the hop's, step's and jump's contacts: the record starts in the approach flight and ends in the jump's
        assert alone.figures["synthetic"] and alone.figures["contacts"] == 3
    assert [p.name for p in result.figures] == ["group_curves_jumper.png"]


# ---- the order trials are handed to the cluster ----

@pytest.mark.parametrize("trials, expected", [
    # the example manifest's shape: two one-trial subjects (largest first), then the six-trial one, largest first
    ([("DJ1", "s4", 388), ("DJ2", "s4", 389), ("run", "h2", 841), ("sprint", "ja1", 450), ("DJ3", "s4", 370)],
     ["run", "sprint", "DJ2", "DJ1", "DJ3"]),
    # equal counts: each subject's trials together (by subject name), not interleaved by size
    ([("a1", "a", 10), ("b1", "b", 30), ("a2", "a", 20), ("b2", "b", 5)], ["a2", "a1", "b1", "b2"]),
    # one subject: plain largest first
    ([("x", "s", 1), ("y", "s", 3), ("z", "s", 2)], ["y", "z", "x"]),
])
def test_run_order_small_subjects_first_largest_trial_first(tmp_path, trials, expected):
    made = []
    for name, subject, size in trials:
        markers = tmp_path / f"{name}.trc"
        markers.write_bytes(b"0" * size)
        made.append(Trial(name, 1, name, subject, markers, None, None, None, 60.0, 1.7, "male"))
    assert [t.name for t in batch_module.run_order(made)] == expected
