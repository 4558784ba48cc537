"""The command line and the scripts: they run, write their outputs, and refuse bad options clearly."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import jumper
from jumper.cli import main
from jumper.model.loading import MODELS_DIR
from jumper.model.vocabulary import Support, labels
from jumper.recordings.mapping import MAPPINGS_DIR

ROOT = Path(__file__).resolve().parents[1]


def test_model_scale_writes_a_loadable_urdf(tmp_path, capsys):
    out = tmp_path / "me.urdf"
    assert main(["model", "scale", "--mass", "70", "--height", "1.8", "--sex", "female", "--out", str(out)]) == 0
    assert jumper.load_model(out).mass == pytest.approx(70.0, rel=1e-9)
    assert "conforming" in capsys.readouterr().out


def test_model_scale_with_muscles(tmp_path):
    out = tmp_path / "me.urdf"
    assert main(["model", "scale", "--mass", "60", "--height", "1.68", "--sex", "male", "--out", str(out),
                 "--with-muscles"]) == 0
    m = jumper.load_model(out)
    assert m.muscles is not None and m.muscles.keys == ("m1", "m2", "m3", "m4", "m5", "m6", "m7", "m8", "m9")
    paper = jumper.load_model()
    assert m.muscles.muscles[1].wrap.radius < paper.muscles.muscles[1].wrap.radius  # a smaller knee


def test_model_urdf_regenerates_the_bundled_file(tmp_path):
    out = tmp_path / "subject.urdf"
    assert main(["model", "urdf", str(MODELS_DIR / "blajer2013_subject.toml"), "--out", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == (MODELS_DIR / "blajer2013_subject.urdf").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["phase", "leap"], "invalid choice: 'leap'"),  # unknown phase
        (["triple-jump", "--rate", "-5"], "must be positive"),  # negative rate
        (["triple-jump", "--noise-mm", "abc"], "not a number"),  # garbage
        (["phase", "step", "--reserve-weight", "0"], "must be positive"),  # a zero penalty makes reserves free
        (["model", "scale", "--mass", "70", "--height", "1.8", "--sex", "x", "--out", "a.urdf"], "invalid choice"),
        (["analyze", "x.trc", "--cutoff", "Auto"], "not a number: 'Auto'"),  # 'auto' is spelled in lower case
        (["analyze", "x.trc", "--cutoff", "0"], "must be positive"),  # a cut-off of 0 Hz filters everything away
        (["analyze", "x.trc", "--criterion", "quartic"], "invalid choice: 'quartic'"),  # not in the CRITERIA table
        (["analyze", "x.trc", "--smoothing", "kalman"], "invalid choice: 'kalman'"),  # not in the SMOOTHINGS table
    ],
)
def test_bad_options_exit_with_a_message(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_phase_with_reserve_torques(tmp_path, capsys):
    """jumper phase step --reserve-weight: the frames the muscles cannot carry are solved with reported reserves."""
    import csv

    plain, out = tmp_path / "plain", tmp_path / "step"
    assert main(["phase", "step", "--out", str(plain)]) == 0
    flagged = json.loads((plain / "step" / "summary.json").read_text(encoding="utf-8"))["flagged_frames"]
    assert main(["phase", "step", "--out", str(out), "--reserve-weight", "0.1"]) == 0
    summary = json.loads((out / "step" / "summary.json").read_text(encoding="utf-8"))
    # the committed jump's step has a frame the nine muscles cannot carry at the paper's 10 Hz (its summary: 92 % of
    # the contact frames feasible); with reserves none is flagged, and reserves appear at least where the muscles
    # alone failed
    assert flagged > 0
    assert summary["flagged_frames"] == 0 and summary["reserve_frames"] >= flagged
    assert max(summary["peak_reserve_nm"]) > 0.0 and np.isfinite(summary["peak_vastus_bw"])
    text = (out / "summary.md").read_text(encoding="utf-8")
    assert "Reserve torques" in text and "- step: peak hip / knee / ankle" in text
    lines = (out / "results.csv").read_text(encoding="utf-8").splitlines()
    header = next(csv.reader([lines[0]]))
    assert [h for h in header if h.endswith("_reserve_moment")] == [
        "support_hip_extension_reserve_moment", "support_knee_extension_reserve_moment",
        "support_ankle_plantar_flexion_reserve_moment"]


def test_user_errors_exit_nonzero_without_traceback(tmp_path, capsys):
    assert main(["model", "scale", "--mass", "500", "--height", "1.8", "--sex", "male", "--out",
                 str(tmp_path / "x.urdf")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("jumper: error: mass 500") and "Traceback" not in err
    assert main(["view", str(tmp_path / "nothing")]) == 2


def test_phase_script_runs_and_checks_its_residual(tmp_path):
    """scripts/phase2_step.py end to end (its own assertion is on the ground reaction against the truth)."""
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "phase2_step.py"), "--out", str(tmp_path)],
                         capture_output=True, encoding="utf-8", timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    summary = json.loads((tmp_path / "step" / "summary.json").read_text(encoding="utf-8"))
    assert 2.5 <= summary["peak_vertical_bw"] <= 8.0
    assert (tmp_path / "step" / "panels.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))["synthetic"] is True
    # the joint angles that leave the anatomical ranges are printed in the summary, one line each (or "none")
    import jumper
    from jumper.synthesis.ranges import range_violations
    from jumper.synthesis.run import synthesize

    model = jumper.load_model()
    data = synthesize(model)
    text = (tmp_path / "summary.md").read_text(encoding="utf-8")
    assert "outside the anatomical ranges" in text
    assert all(f"- {line}" in text for line in range_violations(model, data["q"], data["t"]))
    # so are the contact-geometry failures (heel under the runway, P sliding, centre of pressure off the foot)
    from jumper.synthesis.contact_checks import contact_report

    feet = contact_report(model, data["q"], data["support"], data["truth_ground_reaction"], data["t"])
    assert "Contact geometry" in text and all(f"- {line}" in text for line in feet)


def test_contact_reach_study_runs():
    """scripts/contact_reach.py on few samples: the travel over the ball shrinks as the centre of mass rises, and
    it stays below the straight-line bound 2 sqrt(r^2 - h^2), r = |P - ankle| + shank + thigh + 0.25 m (hip to
    centre of mass, generous)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import contact_reach

    import jumper

    rows = contact_reach.main(["--samples", "2000"])
    travel = [behind + ahead for _, behind, ahead in rows]
    assert all(a > b for a, b in zip(travel[:-1], travel[1:], strict=True))
    model = jumper.load_model()
    r = np.linalg.norm(model.contact_xy["right"]) + np.linalg.norm(model.joint_xy[10]) + \
        np.linalg.norm(model.joint_xy[9]) + 0.25
    assert all(behind + ahead < 2 * np.sqrt(r**2 - h**2) for h, behind, ahead in rows)
    with pytest.raises(SystemExit):
        contact_reach.main(["--samples", "10"])


def test_bench_quick_runs():
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "bench.py"), "--quick"], capture_output=True,
                         encoding="utf-8", timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "ratio to rnea loop" in run.stdout


def test_bench_scaling_runs(tmp_path):
    """The scaling run on 10^2-10^3 frames: table and plot; it asserts the muscles reproduce the torques."""
    png = tmp_path / "scaling.png"
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "bench.py"), "--scaling", str(png), "--largest", "1000"],
                         capture_output=True, encoding="utf-8", timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "| 1000 |" in run.stdout and png.stat().st_size > 10_000


def _rows(path):
    """Data rows of a results.csv as dicts (comment lines starting with '#', if any, skipped)."""
    import csv

    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
    return list(csv.DictReader(lines))


DROP_JUMP = "opencap-subject4-dropjump"


def test_analyze_a_drop_jump(tmp_path, capsys, shared_data):
    trial = shared_data / DROP_JUMP
    argv = ["analyze", str(trial / "DJ1.trc"), "--mapping", str(MAPPINGS_DIR / "opencap_subject4.toml"),
            "--forces", str(trial / "DJ1_grf.mot"), "--mass", "60.03", "--height", "1.68", "--out", str(tmp_path)]
    assert main(argv) == 0
    text = (tmp_path / "summary.txt").read_text(encoding="utf-8")
    assert "estimated base points (flagged): head_top" in text and "'double': 85" in text
    assert "residual wrench on the pelvis" in text and "implied mass" in text
    report = json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))
    assert report["subject"]["mass"] == pytest.approx(60.03) and report["torques_from"] == "kinematics"
    rows = _rows(tmp_path / "results.csv")
    double = [row for row in rows if row["support"] == "double"]
    # the plates carry both feet in DJ1's landing: those frames are labelled double and solved (status ok: both
    # legs' muscles), never written as flight; one impact frame is infeasible for one leg
    assert len(double) == 85 and sum(row["status"] == "ok" for row in double) >= 84
    # both legs' muscles are columns of their own: in the solved double-support frames both vastus forces exist
    both = [row for row in double if row["status"] == "ok"]
    assert all(row["right_vastus_force"] and row["left_vastus_force"] for row in both)
    assert all(row["residual_pelvis_x"] != "" for row in rows)  # the residual wrench on the pelvis, every frame
    assert (tmp_path / "subject.urdf").is_file()  # the scaled model stays beside the result (no temporary folder)
    from jumper.recordings.readers import read_mot

    t, sto = read_mot(tmp_path / "results.sto")  # the OpenSim storage copy reads back through our own reader
    assert len(t) == len(rows)
    assert f"outputs in {tmp_path}/" in capsys.readouterr().out
    # jumper view plays the recording: its playback carries the recorded base points and both feet's plates
    from jumper.output.playback import read_playback

    playback = read_playback(tmp_path)
    assert playback["points"].shape[:2] == (len(rows), len(playback["point_names"])) and "right_ankle" in set(
        playback["point_names"].tolist())
    assert np.abs(playback["measured_forces"][:, :, 1]).max() > 500.0  # N: the landing on the plates
    _, coords = read_mot(tmp_path / "coordinates.mot")
    assert len(coords["right_knee_angle"]) == len(rows)


def test_analyze_with_a_model_file_and_torques_from_the_plates(tmp_path, shared_data):
    """--model FILE.urdf (a scaled model with its muscle file) and --torques-from plates: the report names the
    model and its hash, and the mode."""
    from jumper.analysis.quality import file_digest

    urdf = tmp_path / "s4.urdf"
    assert main(["model", "scale", "--mass", "60.03", "--height", "1.68", "--sex", "male", "--out", str(urdf),
                 "--with-muscles"]) == 0
    trial = shared_data / DROP_JUMP
    argv = ["analyze", str(trial / "DJ1.trc"), "--mapping", str(MAPPINGS_DIR / "opencap_subject4.toml"),
            "--forces", str(trial / "DJ1_grf.mot"), "--model", str(urdf), "--torques-from", "plates",
            "--out", str(tmp_path / "out")]
    assert main(argv) == 0
    report = json.loads((tmp_path / "out" / "summary.json").read_text(encoding="utf-8"))
    assert report["torques_from"] == "plates" and report["subject"]["sha256"] == file_digest(urdf)
    assert "--model" in report["subject"]["source"] and not (tmp_path / "out" / "subject.urdf").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ([], "mass and height are needed"),  # no subject for a recording: refused, not the paper's 76 kg
        (["--mass", "60"], "--mass and --height go together"),  # half a subject
        (["--model", "a.urdf", "--mass", "60", "--height", "1.7"], "not both"),  # two subjects
        (["--mass", "60", "--height", "1.68", "--torques-from", "plates"], "need a force file"),  # no plates
        (["--mass", "60", "--height", "1.68", "--forces", "{DJ2}"], "do not match the markers"),  # DJ2's plates
    ],
)
def test_analyze_refuses_inputs_that_do_not_belong_together(tmp_path, capsys, shared_data, extra, message):
    trial = shared_data / DROP_JUMP
    extra = [x.replace("{DJ2}", str(trial / "DJ2_grf.mot")) for x in extra]
    argv = ["analyze", str(trial / "DJ1.trc"), "--mapping", str(MAPPINGS_DIR / "opencap_subject4.toml"),
            "--out", str(tmp_path), *extra]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_analyze_without_plates_detects_contacts_from_the_feet(tmp_path, model, data):
    """A base-point CSV without a support column: contacts from the balls' height and speed; double support
    would be flagged indeterminate (never guessed)."""
    import csv

    from jumper.recordings.markers_csv import write_markers_csv

    path = write_markers_csv(tmp_path / "m.csv", data["t"], data["points"], comment="SYNTHETIC test")
    assert main(["analyze", str(path), "--out", str(tmp_path / "out")]) == 0
    assert "'source': 'feet kinematics'" in (tmp_path / "out" / "summary.txt").read_text(encoding="utf-8")
    lines = (tmp_path / "out" / "results.csv").read_text(encoding="utf-8").splitlines()
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    detected = np.array([r["support"] for r in rows])
    truth = labels(data["support"], Support)
    # where the detector must be right: it sees P slower than SPEED and low. The synthetic P lands sliding (docs/
    # method.md: 0.3-0.44 m of slide), so the contact frames where the true P is faster than SPEED are missed by
    # construction; and the 10 Hz filter blurs the kinks at the contact edges and at the end of the slide over its
    # impulse response, whose half-width at half maximum is 24 ms: 3 frames at 100 Hz. Everywhere else the detected
    # support must equal the true one, and no frame may be called double.
    from jumper.model.kinematics import point_kinematics
    from jumper.recordings.contacts import SPEED, intervals

    sliding = np.zeros(len(truth), dtype=bool)
    for side, foot in (("right", 10), ("left", 13)):
        on = truth == side
        vel = point_kinematics(model, data["q"][on], data["v"][on], data["a"][on], foot, model.contact_xy[side])[1]
        sliding[on] = np.linalg.norm(vel, axis=1) > SPEED
    # and where a swinging foot of the committed motion touches the runway in flight, within the runway check's
    # 1 mm (the clearance bending lifts a dipping foot to +0.5 mm: the hop flight's free left foot grazes it at
    # t = 0.47 s at 1.3 m/s), a kinematic detector rightly sees a foot on the ground
    from jumper.synthesis.checks import TOLERANCE
    from jumper.synthesis.contact_checks import foot_landmarks

    dips = np.zeros(len(truth), dtype=bool)
    for side in ("right", "left"):
        marks = foot_landmarks(model, data["q"], side)
        dips |= (truth == "flight") & (np.min([m[:, 1] for m in marks.values()], axis=0) < TOLERANCE)
    change = np.r_[False, truth[1:] != truth[:-1]] | np.r_[truth[:-1] != truth[1:], False]  # both sides of an edge
    excused = np.convolve(sliding | change | dips, np.ones(2 * 3 + 1), mode="same") > 0  # within 3 frames
    wrong = detected != truth
    assert not (wrong & ~excused).any(), np.flatnonzero(wrong & ~excused)
    assert "double" not in detected
    for start, stop in intervals(truth != "flight"):  # every contact keeps frames to check (5-7 of its 18-21)
        assert (~excused[start:stop]).any(), (start, stop)


def test_analyze_without_plates_uses_the_static_trial_too(tmp_path, shared_data):
    """The no-plates path loads markers as the plates path does (static-trial knee and ankle landmarks included)."""
    folder = shared_data / "hamner2010-treadmill-run"
    argv = ["analyze", str(folder / "subject02_running.trc"), "--mapping",
            str(MAPPINGS_DIR / "hamner2010_run.toml"), "--mass", "65.9", "--height", "1.83",
            "--out", str(tmp_path)]
    assert main(argv) == 0
    text = (tmp_path / "summary.txt").read_text(encoding="utf-8")
    assert "right_knee" in text and "'source': 'feet kinematics'" in text


def test_analyze_never_overwrites_its_input(tmp_path, model, data, capsys):
    """A base-point file named results.csv inside --out: the run is refused before anything is written."""
    from jumper.recordings.markers_csv import write_markers_csv

    path = write_markers_csv(tmp_path / "results.csv", data["t"], data["points"], labels(data["support"], Support),
                             comment="SYNTHETIC test")
    before = path.read_bytes()
    assert main(["analyze", str(path), "--out", str(tmp_path)]) == 2
    assert "would replace the input" in capsys.readouterr().err
    assert path.read_bytes() == before and not (tmp_path / "results.sto").exists()
