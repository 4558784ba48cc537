"""The SYNTHETIC triple jump (the committed motion): invariants, recovery of its ground truth, the motion checks."""

import numpy as np
import pytest

import jumper
from jumper.model.kinematics import angular_momentum, centre_of_mass
from jumper.model.vocabulary import Support
from jumper.synthesis.run import PHASES, synthesize


def _flights(data):
    ev, t = data["events"], data["t"]
    bounds = [("TO1", "TD2"), ("TO2", "TD3"), ("TO3", "END")]
    return [(t >= ev[a] + 1e-9) & (t < ev[b] - 1e-9) for a, b in bounds]


def test_flights_are_ballistic(model, data):
    for mask in _flights(data):
        q, v, a = data["q"][mask], data["v"][mask], data["a"][mask]
        L = angular_momentum(model, q, v)
        assert np.ptp(L) < 1e-9 * max(1.0, np.abs(L).max())  # angular momentum about the COM constant
        _, _, acc = centre_of_mass(model, q, v, a)
        assert np.abs(acc - [0.0, -9.81]).max() < 1e-9  # the COM on a parabola
        # and the velocity is the derivative of the position: the COM velocity changes by g dt
        _, vel, _ = centre_of_mass(model, q, v, a)
        dt = np.diff(data["t"][mask])
        assert np.abs(np.diff(vel[:, 1]) + 9.81 * dt).max() < 1e-9


@pytest.mark.parametrize("name", list(PHASES))
def test_peak_vertical_reaction_in_range(model, data, name):
    td, to, _ = PHASES[name]
    rows = (data["t"] >= data["events"][td]) & (data["t"] < data["events"][to])
    peak = data["truth_ground_reaction"][rows, 1].max() / model.weight
    assert 2.5 <= peak <= 8.0  # the bounds; the paper reports 3.54 / 4.62 / 5.14 BW


def test_board_speed(model, data):
    from jumper.synthesis.phases import BOARD_SPEED

    k = int(np.searchsorted(data["t"], data["events"]["TD1"]))  # the first frame of the hop's contact
    _, vel, _ = centre_of_mass(model, data["q"][k:k + 1], data["v"][k:k + 1], data["a"][k:k + 1])
    assert vel[0, 0] == pytest.approx(BOARD_SPEED, abs=0.1 + 9.81 * 0.01)  # the solver's window, one frame later


def _filter_error_bound(x, rate, cutoff=10.0):
    """Bound on max_k |(L x - x)_k| per column of x (N, m), L = the paper's smoothing and Eq. 21 on positions.

    L is the 2nd-order Butterworth run forward and backward (response H(f) = |B(f)|^2) followed by the central
    second difference, whose gain relative to d^2/dt^2 is S(f) = sinc^2(f / rate) (Eq. 21 on e^(2 pi i f t) gives
    -(2 rate sin(pi f / rate))^2). On the periodic extension of the record, Fourier inversion and the triangle
    inequality give |(L x - x)_k| <= sum over the DFT bins of |1 - H(f) S(f)| |X(f)| / N.
    """
    from scipy.signal import butter, freqz

    f = np.fft.fftfreq(len(x), 1.0 / rate)
    b, a = butter(2, cutoff / (rate / 2))
    _, h = freqz(b, a, worN=np.abs(f), fs=rate)
    gain = np.abs(h) ** 2 * np.sinc(f / rate) ** 2
    return (np.abs(1.0 - gain)[:, None] * np.abs(np.fft.fft(x, axis=0))).sum(axis=0) / len(x)


def test_analysis_recovers_ground_truth(model, data, solution):
    """Noise-free markers: everything the analysis loses is the 10 Hz filter's and Eq. 21's (the paper's Sect. 4.3
    'attenuated peaks and valleys'), so its forces and torques are those of the filtered true motion, and the
    force error is bounded by the filter's response on the true force's spectrum."""
    from jumper.model.kinematics import p_from_q
    from jumper.recordings.filtering import butterworth, second_difference, settling_samples

    G, m, t = model.weight, model.mass, data["t"]
    rate = 1.0 / np.diff(t).mean()
    c, _, c_ddot = centre_of_mass(model, data["q"], data["v"], data["a"])
    true_force = m * c_ddot + [0.0, G]  # Newton on the true motion: the ground reaction, zero in flight
    assert np.abs(true_force - data["truth_ground_reaction"][:, :2]).max() < 1e-9 * G
    flight = (data["support"] == Support.FLIGHT)[:, None]
    force = np.where(flight, solution.residual[:, :2], solution.ground_reaction[:, :2])  # the external force found
    # round-off of the accelerations: positions up to |p| carry eps |p|, Eq. 21 multiplies that by 4 rate^2, and
    # the filter's recursion, its padding and the sums over 14 segments by less than 100
    p_true = p_from_q(model, data["q"])
    da = 100 * np.finfo(float).eps * np.abs(p_true).max() * 4 * rate**2
    # 1. the COM is linear in the markers, so the force found is m (Eq. 21 of the filtered true COM) + weight
    newton = m * second_difference(butterworth(c, rate), 1.0 / rate) + [0.0, G]
    assert np.abs(force - newton).max() < m * da
    # 2. the torques are those of the filtered true coordinates (any lever arm is shorter than 2 m, the body)
    p = butterworth(p_true, rate)
    filtered = jumper.inverse_dynamics(model, p, second_difference(p, 1.0 / rate), data["support"], muscles=False)
    assert np.abs(solution.joint_torques - filtered.joint_torques).max() < da * (2.0 * m + model.inertias.sum())
    # 3. how much the filter loses. At the record's ends odd reflection pins the filtered acceleration near zero
    # (about 1 BW off at the first frame, a touch-down); that start-up error decays as r^k, r the filter's pole
    # radius, below 1e-3 of it after settling_samples(tolerance=1e-3) frames (16 at 100 Hz). The true force is
    # zero at both ends, so the interior frames see the filter as on the periodic extension of the record.
    edge = settling_samples(rate, tolerance=1e-3)
    bound = _filter_error_bound(true_force, rate)
    # and it says something: under the largest peak (0.25 and 0.52 of it, horizontal and vertical, for the
    # committed jump's contacts of 0.15-0.20 s, whose peaks the 10 Hz filter lowers by up to 11 %)
    assert (bound < true_force[:, 1].max()).all()
    err = np.abs(force - true_force)[edge:-edge]
    assert (err <= bound).all(), (err.max(axis=0) / G, bound / G)
    # 4. the peaks stay in the range (the truth's are tested above)
    for td, to, _ in PHASES.values():
        rows = (t >= data["events"][td]) & (t < data["events"][to])
        assert 2.5 <= solution.ground_reaction[rows, 1].max() / G <= 8.0


def test_everything_is_labelled_synthetic(model, solution, tmp_path):
    import csv
    import json

    from jumper.output.tables import write_results_csv, write_results_sto

    rows = list(csv.DictReader(write_results_csv(solution, tmp_path / "r.csv").read_text(encoding="utf-8").splitlines()))
    # results.csv has no comment line: its sidecar r.json says SYNTHETIC, and so does every row's synthetic column
    sidecar = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    assert sidecar["synthetic"] is True and sidecar["label"].startswith("SYNTHETIC")
    assert len(rows) == solution.n_frames and all(row["synthetic"] == "true" for row in rows)
    assert "comment=SYNTHETIC" in write_results_sto(solution, tmp_path / "r.sto").read_text(encoding="utf-8")


def test_infeasible_muscle_frames_are_flagged_not_dropped(model, data, solution):
    from jumper.model.vocabulary import Status

    assert len(solution.status) == len(data["t"])
    flagged = solution.status == Status.INFEASIBLE
    solved = solution.status == Status.OK
    assert flagged.any() and solved.any()  # both kinds occur in the synthetic contacts (40 and 19 frames today)
    assert np.isnan(solution.muscle_forces[flagged]).all() and np.isfinite(solution.muscle_forces[solved]).all()
    assert np.isfinite(solution.joint_torques).all() and np.isfinite(solution.ground_reaction).all()


def test_bad_options():
    with pytest.raises(jumper.JumperError, match="rate 5 Hz: the committed triple jump is sampled at 100 and 200"):
        synthesize(None, rate=5)
    with pytest.raises(jumper.JumperError, match="marker noise must be >= 0"):
        synthesize(None, noise_mm=-1)


@pytest.mark.parametrize(
    ("joint", "hinge", "degrees", "flagged"),
    [
        (None, None, 0.0, None),  # upright standing: every angle in range
        ("right_knee", 8, 20.0, "right_knee: -20.0 deg"),  # knee hyperextended by 20 deg (hinge +Z = extension)
        ("left_hip", 10, 135.0, "left_hip: 135.0 deg"),  # hip flexed past 130 deg
        ("right_elbow", 4, -10.0, "right_elbow: -10.0 deg"),  # elbow hyperextended
    ],
)
def test_anatomical_range_report(model, joint, hinge, degrees, flagged):
    """The range report names the joint, its extreme angle and the frame; standing is clean."""
    from jumper.model.kinematics import q_from_p
    from jumper.model.postures import standing_posture
    from jumper.synthesis.ranges import anatomical_angles, range_violations

    q, _ = q_from_p(model, standing_posture(model)[None])
    if hinge is not None:
        q[0, model.hinge_v_index[hinge]] += np.radians(degrees) * model.hinge_sign[hinge]
    angles = anatomical_angles(model, q)
    assert all(abs(a[0]) < 1e-9 for n, a in angles.items() if n != joint)  # standing is the zero of every angle
    lines = range_violations(model, q)
    if flagged is None:
        assert lines == []
    else:
        assert len(lines) == 1 and lines[0].startswith(flagged) and "at frame 0" in lines[0]



@pytest.fixture(scope="module")
def planted(model):
    """The upright posture standing on the right foot, P at the origin, sole level: 5 frames (hand-built)."""
    from jumper.model.kinematics import q_from_p
    from jumper.model.postures import p_from_angles, standing_angles
    from jumper.synthesis.contact_checks import foot_landmarks

    q, _ = q_from_p(model, p_from_angles(model, standing_angles(model)))
    q = np.repeat(q, 5, axis=0)
    q[:, :2] -= foot_landmarks(model, q[:1], "right")["P"]
    return q


def _rotated_about_P(model, q, alpha):
    """q turned by alpha [rad] (+Z, counter-clockwise: toe up) about the right foot's P at the origin."""
    out = q.copy()
    c, s = np.cos(alpha), np.sin(alpha)
    out[:, 0], out[:, 1] = c * q[:, 0] - s * q[:, 1], s * q[:, 0] + c * q[:, 1]
    out[:, 2] += alpha
    return out


@pytest.mark.parametrize(
    "alpha_deg, slide, cop, push, expected",
    [
        (0.0, 0.0, -0.10, 0.0, []),  # planted, level sole, COP 10 cm behind P: physical, nothing to report
        # toe up by 10 deg about P: the heel (|P - heel| = 0.2099 m along the sole) sinks 0.2099 sin 10 = 36 mm
        (10.0, 0.0, -0.10, 0.0, ["heel 36 mm below the runway"]),  # (the toe rises off the runway)
        (-10.0, 0.0, -0.10, 0.0, []),  # toe down (heel off): the heel rises, nothing to report
        # the whole body carried 0.25 m forward over the contact, no horizontal force: heel and toe, both on the
        # runway, slide, and no friction is needed
        (0.0, 0.25, -0.10, 0.0, ["the heel slides 250 mm along the runway while on it (a friction coefficient "
                                 "|R_x| / R_y of up to 0.00", "the toe slides 250 mm"]),
        # the same slide braked by R_x = -1.5 BW under R_y = 3 BW: the ground must supply |R_x| / R_y = 0.50
        (0.0, 0.25, -0.10, -1.5, ["the heel slides 250 mm along the runway while on it (a friction coefficient "
                                  "|R_x| / R_y of up to 0.50", "the toe slides 250 mm"]),
        (0.0, 0.0, 0.50, 0.0, ["centre of pressure off the foot in 5 of 5"]),  # COP 0.5 m ahead of P: beyond the toe
        (0.0, 0.0, -0.30, 0.0, ["centre of pressure off the foot in 5 of 5"]),  # 0.3 m behind P: beyond the heel
    ],
)
def test_contact_report_hand_cases(model, planted, alpha_deg, slide, cop, push, expected):
    from jumper.synthesis.contact_checks import contact_report

    q = _rotated_about_P(model, planted, np.radians(alpha_deg))
    q[:, 0] += np.linspace(0.0, slide, len(q))
    R_y = 3 * model.weight
    lam = np.tile([push * model.weight, R_y, cop * R_y], (len(q), 1))  # M_P = (x_COP - x_P) R_y
    lines = contact_report(model, q, ["right"] * len(q), lam)
    assert len(lines) == len(expected)
    for line, text in zip(lines, expected, strict=True):
        assert text in line and line.startswith("contact 1 (right, frame 0 to frame 4)")


@pytest.mark.parametrize(
    "beyond, reported",
    [
        (0.0, False),  # the pressure centre on the toe landmark, as in a ball sub-phase: on the foot
        (1e-7, False),  # 0.1 um past it: the round-off of M_P / R_y, not a failure
        (5e-3, True),  # 5 mm past it: off the foot
    ],
)
def test_contact_report_puts_the_pressure_centre_on_the_runway(model, planted, beyond, reported):
    # the heel lifted 20 deg about the toe (a ball sub-phase): P rises off the runway, so the reaction reduced to P
    # meets the runway at x_C = x_P + (M_P - y_P R_x) / R_y; under a forward push R_x = 1.5 BW the plain
    # x_P + M_P / R_y would put a pressure centre on the toe 0.5 y_P ahead of it
    from jumper.synthesis.contact_checks import contact_report, foot_landmarks

    toe = foot_landmarks(model, planted[:1], "right")["toe"][0]
    q = planted.copy()
    q[:, :2] -= toe
    q = _rotated_about_P(model, q, np.radians(-20.0))  # about the origin, now the toe
    q[:, :2] += toe
    marks = foot_landmarks(model, q, "right")
    assert marks["P"][:, 1].min() > 0.01 and np.abs(marks["toe"] - toe).max() < 1e-12
    R_x, R_y = 1.5 * model.weight, 3 * model.weight
    x_c = marks["toe"][:, 0] + beyond
    M_P = (x_c - marks["P"][:, 0]) * R_y + marks["P"][:, 1] * R_x
    lam = np.c_[np.full(len(q), R_x), np.full(len(q), R_y), M_P]
    lines = [line for line in contact_report(model, q, ["right"] * len(q), lam) if "centre of pressure" in line]
    assert bool(lines) is reported, lines


def test_contacts_are_runs_of_one_foot():
    from jumper.synthesis.contact_checks import contacts

    support = ["flight", "right", "right", "flight", "left", "left", "left", "right"]
    assert contacts(support) == [("right", 1, 3), ("left", 4, 7), ("right", 7, 8)]
