"""Readers, gap filling, marker mappings, force plates, measured-force mode and the validation subset."""

from pathlib import Path

import numpy as np
import pytest

import jumper
from jumper.recordings.filtering import fill_gaps
from jumper.recordings.mapping import MAPPINGS_DIR, read_mapping
from jumper.recordings.readers import read_c3d, read_mot, read_trc

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
DJ = DATA / "opencap-subject4-dropjump"
SPRINT = DATA / "dorn2012-sprint"


def test_trc_reader_on_a_real_file():
    d = read_trc(DJ / "DJ1.trc")
    assert d.rate == 100.0 and len(d.time) == 269 and len(d.markers) == 51  # the data README's figures
    assert d.markers["C7"].shape == (269, 3) and 1.4 < np.nanmean(d.markers["C7"][:, 1]) < 2.0


def test_c3d_and_trc_of_the_sprint_agree():
    """Two readers, two files of the same trial: C3D (mm, Y forward, Z up) vs TRC (m, X forward, Y up)."""
    c3d, trc = read_c3d(SPRINT / "JA1Gait35.c3d"), read_trc(SPRINT / "JA1Gait35.trc")
    assert "units mm -> m" in c3d.notes[0]
    a = c3d.sagittal(("Y", "Z"))["C7"]
    b = trc.sagittal(("X", "Y"))["C7"]
    # measured: the TRC's frame k is the C3D's frame k + 2 (8 ms; the data README says about one frame), in the
    # same lab origin; the export smoothed the markers by about a millimetre
    d = a[2:322] - b[:320]
    assert np.abs(d).max() < 2e-3  # same trajectory within 2 mm


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_truncated_and_foreign_files_are_refused(tmp_path):
    lines = (DJ / "DJ1.trc").read_text(encoding="utf-8").splitlines()
    bad = lines[:8] + [lines[8][: len(lines[8]) // 2]]
    with pytest.raises(jumper.JumperError, match=r"line 9 has \d+ fields, expected 155 \(truncated file\?\)"):
        read_trc(_write(tmp_path, "cut.trc", "\n".join(bad)))
    with pytest.raises(jumper.JumperError, match="not a .trc file"):
        read_trc(_write(tmp_path, "x.trc", "hello\n" * 10))
    with pytest.raises(jumper.JumperError, match="no 'endheader' line"):
        read_mot(_write(tmp_path, "x.mot", "time\tf\n0\t1\n"))
    with pytest.raises(jumper.JumperError, match="cannot read"):
        read_trc(tmp_path / "missing.trc")
    with pytest.raises(jumper.JumperError, match="unreadable C3D"):
        read_c3d(_write(tmp_path, "x.c3d", "not a c3d"))


def test_gaps_short_filled_long_refused():
    t = np.linspace(0, 1, 101)
    x = np.column_stack((np.sin(t), np.cos(t)))
    y = x.copy()
    y[40:43] = np.nan
    filled, mask = fill_gaps(y, 5, "marker R_knee")
    assert mask.sum() == 3 and np.abs(filled - x).max() < 1e-6
    y[50:70] = np.nan
    with pytest.raises(jumper.JumperError, match="marker R_knee: gap of 20 frames at frames 50-69"):
        fill_gaps(y, 5, "marker R_knee")


def test_mapping_errors_name_point_and_marker(tmp_path, model):
    from jumper.recordings.mapping import apply_mapping

    text = (MAPPINGS_DIR / "opencap_subject4.toml").read_text(encoding="utf-8")
    with pytest.raises(jumper.JumperError, match="no rule for base points right_knee"):
        read_mapping(_write(tmp_path, "m.toml", text.replace('right_knee = { marker = "r_knee" }', "")))
    mapping = read_mapping(_write(tmp_path, "m2.toml", text.replace('"r_knee"', '"R_KNEE_LAT"')))
    markers = read_trc(DJ / "DJ1.trc").sagittal()
    with pytest.raises(jumper.JumperError, match="marker 'R_KNEE_LAT' is not in the recording"):
        apply_mapping(model, mapping, markers)


def test_plates_carry_the_feet_the_readme_says(model):
    from jumper.validation import load_trial

    _, _, estimated, plates, support, owners = load_trial(model, DJ / "DJ1.trc", DJ / "DJ1_grf.mot",
                                                          MAPPINGS_DIR / "opencap_subject4.toml")
    assert set(estimated) == {"head_top", "thorax", "lumbar", "right_hand", "left_hand"}
    assert set(owners[0][owners[0] != ""]) == {"right"} and set(owners[1][owners[1] != ""]) == {"left"}
    assert (support == "double").sum() > 50  # the drop-jump landing and rebound on both plates


def test_measured_force_mode_reproduces_the_determinate_solution(model, data, solution):
    """Feeding the determinate ground reaction back as 'measured' gives the same torques and no residual."""
    from jumper.analysis import coordinates_from_points
    from jumper.dynamics.measured import measured_force_dynamics

    p, p_ddot = coordinates_from_points(model, data["t"], data["points"])
    feet = {s: np.where((solution.support == s)[:, None], solution.ground_reaction, 0.0) for s in ("right", "left")}
    tau, residual = measured_force_dynamics(model, p, p_ddot, feet)
    contact = solution.support != "flight"
    assert np.abs(tau - solution.joint_torques).max() < 1e-9 * np.abs(solution.joint_torques).max()
    assert np.abs(residual[contact]).max() < 1e-9 * model.weight


def test_validation_subset_on_a_drop_jump():
    """DJ1 at 10 Hz (docs/validation.md has all six): measured 0.146 BW vertical RMSE, 0.165 BW flight residual."""
    import tempfile

    from jumper.model.deleva import scale_model
    from jumper.model.urdf_writer import write_urdf
    from jumper.validation import validate_trial

    with tempfile.TemporaryDirectory() as tmp:
        m = jumper.load_model(write_urdf(scale_model(60.03, 1.68, "male"), Path(tmp) / "s4.urdf"))
        v = validate_trial(m, DJ / "DJ1.trc", DJ / "DJ1_grf.mot", MAPPINGS_DIR / "opencap_subject4.toml")
    assert v.rmse_vertical < 0.2 and v.correlation_vertical > 0.9
    assert v.flight_residual < 0.2
    assert v.implied_mass == pytest.approx(60.03, rel=0.05)  # the static trial's mass (data README)


def test_sprint_single_leg_contacts_match_the_plates(tmp_path):
    """The paper's own check on the sprint (docs/validation.md): lambda_r in single support against the plates.

    Measured at 10 Hz: vertical RMSE 0.284 BW, r = 0.975, implied mass 75.8 kg (the data README: 73-77 kg).
    """
    from jumper.model.deleva import scale_model
    from jumper.model.urdf_writer import write_urdf
    from jumper.validation import load_trial, validate_trial

    runner = jumper.load_model(write_urdf(scale_model(75.0, 1.80, "male"), tmp_path / "dorn.urdf"))
    trc, mot = SPRINT / "JA1Gait35.trc", SPRINT / "JA1Gait35_grf.mot"
    mapping = MAPPINGS_DIR / "dorn2012_sprint.toml"
    data, _, estimated, _, support, _ = load_trial(runner, trc, mot, mapping)
    assert {"right_hip", "left_hip"} <= set(estimated)  # Bell et al. (1990) from the pelvis markers
    assert "cut frames 318-321: mapped markers missing there" in data.notes  # RP5MT ends early in the export
    assert (support == "right").sum() > 50 and (support == "left").sum() > 50 and not (support == "double").any()
    v = validate_trial(runner, trc, mot, mapping)
    assert v.correlation_vertical > 0.95 and v.rmse_vertical < 0.35
    assert 73.0 <= v.implied_mass <= 78.0


def test_c3d_force_plates_match_the_readme_and_the_mot():
    """Raw 1500 Hz plates through ezc3d: the stance peaks the data README lists, and the .mot's resampled forces."""
    from jumper.recordings.readers import read_c3d_plates

    t, plates = read_c3d_plates(SPRINT / "JA1Gait35.c3d", ("Y", "Z"))
    peaks = [plates[k]["force"][:, 1].max() for k in (1, 3, 6, 7)]  # plates 2, 4, 7, 8 (1-based)
    assert np.allclose(peaks, [2446, 2191, 2360, 2162], atol=1.0)  # the README's peak vertical force per stance
    t_mot, cols = read_mot(SPRINT / "JA1Gait35_grf.mot")
    assert abs(cols["ground_force_2_vy"].max() - peaks[0]) < 0.02 * peaks[0]  # resampled to 250 Hz in the .mot


def test_validation_from_c3d_equals_the_trc_path(tmp_path):
    """C3D markers + C3D plates (lab axes Y forward, Z up) give the same figures as the TRC + MOT export."""
    from jumper.model.deleva import scale_model
    from jumper.model.urdf_writer import write_urdf
    from jumper.validation import validate_trial

    runner = jumper.load_model(write_urdf(scale_model(75.0, 1.80, "male"), tmp_path / "dorn.urdf"))
    a = validate_trial(runner, SPRINT / "JA1Gait35.c3d", SPRINT / "JA1Gait35.c3d", MAPPINGS_DIR / "dorn2012_sprint_c3d.toml")
    b = validate_trial(runner, SPRINT / "JA1Gait35.trc", SPRINT / "JA1Gait35_grf.mot", MAPPINGS_DIR / "dorn2012_sprint.toml")
    assert abs(a.rmse_vertical - b.rmse_vertical) < 0.02 and abs(a.implied_mass - b.implied_mass) < 0.5


def test_isb_exact_joint_moments():
    """ISB exact 2-D stance (simulated, true moments known) in measured-force mode at its 10 kHz.

    Measured: RMS error 0.37 % (hip), 0.07 % (knee), 0.01 % (ankle) of the peak moments over the stance; the largest
    errors (16 % hip, 3 % knee) sit in the first 20 ms of contact, where second differences smear the impact;
    after it, under 0.5 % everywhere.
    """
    import tempfile

    from jumper.recordings.isb import isb_model, isb_moments, read_isb

    data = read_isb(DATA / "isb-vandenbogert-2d-running")
    with tempfile.TemporaryDirectory() as tmp:
        model = isb_model(data, Path(tmp) / "isb.urdf")
    ours, true = isb_moments(model, data, step=1)
    stance = data["force"][:, 1] > 1.0
    stance[:3] = stance[-3:] = False
    peak = np.abs(true[stance]).max(axis=0)
    rms = np.sqrt(((ours[stance] - true[stance]) ** 2).mean(axis=0))
    assert np.all(rms < 0.02 * peak)  # the goal: within 2 % of the peak
    late = stance.copy()
    late[np.argmax(stance) : np.argmax(stance) + 200] = False
    assert np.all(np.abs(ours[late] - true[late]).max(axis=0) < 0.01 * peak)


def test_treadmill_run_with_cluster_landmarks(tmp_path):
    """hamner2010 at 10 Hz (docs/validation.md): knee/ankle centres from the static trial through the clusters.

    Measured: vertical RMSE 0.127 BW, horizontal 0.065 BW, r = 0.994, implied mass 65.8 kg (65.9 kg in the setup).
    """
    from jumper.model.deleva import scale_model
    from jumper.model.urdf_writer import write_urdf
    from jumper.validation import validate_trial

    runner = jumper.load_model(write_urdf(scale_model(65.9, 1.83, "male"), tmp_path / "h.urdf"))
    folder = DATA / "hamner2010-treadmill-run"
    v = validate_trial(runner, folder / "subject02_running.trc", folder / "subject02_running_grf.mot",
                       MAPPINGS_DIR / "hamner2010_run.toml")
    assert {"right_knee", "left_ankle", "neck"} <= set(v.estimated_points)
    assert v.rmse_vertical < 0.2 and v.rmse_horizontal < 0.1 and v.correlation_vertical > 0.98
    assert v.implied_mass == pytest.approx(65.9, rel=0.03)


@pytest.mark.parametrize(
    ("path", "axes"),
    [
        (SPRINT / "JA1Gait35.c3d", ("Y", "Z")),  # the Dorn lab: Y forward, Z up (data README)
        (SPRINT / "JA1Gait35.trc", ("X", "Y")),  # the AddBiomechanics export: OpenSim frame
        (DJ / "DJ1.trc", ("X", "Y")),  # drop jump: forward is the direction of the drop
        (DATA / "hamner2010-treadmill-run" / "subject02_running.trc", ("X", "Y")),  # treadmill: the body stays put
    ],
)
def test_lab_axes_are_detected_and_reported(path, axes):
    from jumper.recordings.readers import read_markers

    data = read_markers(path)
    assert data.detect_axes() == axes
    assert f"detected lab axes: forward {axes[0]}, up {axes[1]}" in data.notes


def test_c3d_events_are_read():
    events = sorted(read_c3d(SPRINT / "JA1Gait35.c3d").events, key=lambda e: e[2])
    strikes = [round(t, 3) for side, label, t in events if label == "Foot Strike" and side == "Right"]
    assert strikes[:2] == pytest.approx([0.352, 0.812], abs=0.002)  # the README's right stances start 0.353, 0.815 s
