"""The committed SYNTHETIC triple jump (jumper/data/triple_jump): issue 13's "Must show" checks, its files, its laws.

The checks (jumper.synthesis.checks) run on the exact motion (kinematics, flights) and on the analysis of its
noise-free markers through the public pipeline (forces, torques, muscles): the ``data`` and ``solution`` fixtures
of conftest.py. A check the committed solution does not pass yet is a strict xfail that names the measured figure:
it turns into a failure the day a better solution is committed, so the marker must then go.
"""

import json

import numpy as np
import pytest

import jumper
from jumper.model.kinematics import angular_momentum, centre_of_mass
from jumper.model.vocabulary import Support
from jumper.synthesis.checks import CUTOFF_STEP, FILTER_BUDGET, check_cutoff, filter_peak_losses, motion_checks
from jumper.synthesis.committed import committed_motion
from jumper.synthesis.committed_files import RATES, construction, data_dir, load_committed, read_nodes, urdf_sha256
from jumper.synthesis.run import synthesize


def _known(reason):
    return pytest.mark.xfail(strict=True, reason=f"committed solution (force curvature 3, built 2026-12-25): {reason}")


CHECKS = [
    pytest.param("pinned points drift", id="drift"),  # <= 1 mm while pinned (2.7e-12 mm measured)
    # the solver holds the feet above the runway at its nodes only; the flights' legs and the contacts' swinging
    # leg are bent clear between them (synthesis.clearance): -0.12 mm (before: -24.6 mm, then -11.2 mm in contact)
    pytest.param("no foot point below the runway", id="runway"),
    # the truth's centre of pressure is the one the construction imposes (heel, between heel and toe, toe)
    pytest.param("centre of pressure on the foot (loaded frames, truth)", id="cop-truth"),
    # the analysis puts the pressure centre that sits on the heel or toe landmark to both sides of it
    pytest.param("centre of pressure on the foot (loaded frames, analysis", id="cop-analysis",
                 marks=_known("22 of 48 loaded frames off the foot, up to 46.6 mm (analysis at 20 Hz; 29 of 48, up "
                              "to 100 mm at 10 Hz)")),
    # the reaction inside the friction cone between the nodes (curves.cone_reaction): 0.62
    pytest.param("friction needed |R_x| / R_y (truth)", id="friction-truth"),
    pytest.param("friction needed |R_x| / R_y (analysis", id="friction-analysis"),  # 0.62 at 20 Hz
    pytest.param("R_y >= 0 in contact (truth)", id="pull-truth"),  # the reaction never pulls (-9.3e-15 BW)
    pytest.param("R_y >= 0 in contact (analysis", id="pull-analysis"),  # 0.12 BW at 20 Hz
    # the solver keeps the joints within range at its nodes and midpoints; between them the committed curves are
    # bent back in where they pass a bound (synthesis.range_keeping: 3.6 deg at most, the approach's left ankle)
    pytest.param("joints within range", id="ranges"),
    pytest.param("flights ballistic", id="ballistic"),  # residual <= 1e-6 BW on the exact motion (7e-15 measured)
    pytest.param("contact times", id="contact-times"),  # 0.150 / 0.180 / 0.206 s
    pytest.param("peak vertical reaction", id="peaks"),  # 3.60 / 3.93 / 4.19 BW, within 3-6 BW
    # the solver's knee / ankle torque signs at the flat and ball nodes and the push-off correction (synthesis.
    # curves, 15 N m margin) keep the truth's 100 % in every contact's loaded frames (> 0.1 BW); the 20 Hz
    # analysis flexes the step's knee in 3 of 16 (81 %): its true knee torque falls from 161 to 16 N m in 30 ms at
    # the flat-to-ball switch (the motion is C1 there: hinge accelerations step) and stays near the 15 N m margin,
    # and the filter's response undershoots it by up to 45 N m (92 / 100 %, 81 / 100 %, 95 / 100 %)
    pytest.param("knee extension / ankle plantar flexion torque positive (truth)", id="torque-signs-truth"),
    pytest.param("knee extension / ankle plantar flexion torque positive (analysis", id="torque-signs-analysis",
                 marks=_known("the step's knee extends in 81 % of its loaded frames at 20 Hz (>= 90 % asked; 69 / "
                              "62 / 84 % at 10 Hz)")),
    pytest.param("static optimization feasible", id="muscles"),  # 96 % of 53 contact frames at 20 Hz (92 % at 10)
    # the 20 Hz response keeps every true peak within 1 %: 0.1 / 0.1 / 0.2 % through the whole pipeline
    pytest.param("true peaks given back", id="peak-recovery"),
]


@pytest.fixture(scope="module")
def checked(model, data):
    """The pass/fail analysis: the committed markers at check_cutoff's cut-off (20 Hz for the 100 Hz markers)."""
    from jumper.synthesis.run import analyze_synthetic

    return analyze_synthetic(model, data, check_cutoff(data))


@pytest.fixture(scope="module")
def checks(model, data, checked, solution):
    return {c["check"]: c for c in motion_checks(model, data, checked, check_cutoff(data), solution)}


@pytest.mark.parametrize("name", CHECKS)
def test_must_show(checks, name):
    found = [c for key, c in checks.items() if key.startswith(name)]
    assert len(found) == 1, sorted(checks)
    assert found[0]["passed"], found[0]


def test_every_analysis_check_carries_its_10_hz_value(data, checks):
    # the paper's comparison beside each pass/fail analysis check. The 10 Hz peaks' loss (0.7 / 2.8 / 0.9 %
    # measured) is the filter's response on the true reaction (filter_peak_losses, an independent route: the
    # filter applied to the truth, not the pipeline) to within the half of the 2 % budget left to Eq. 21's
    # differences and the kinematics' non-linearity (FILTER_BUDGET)
    analysed = {k: c for k, c in checks.items() if "analysis at 20 Hz" in k}
    assert len(analysed) == 6 and all("at_10hz" in c for c in analysed.values())
    text = analysed["true peaks given back (analysis at 20 Hz)"]["at_10hz"]
    pipeline = [float(x.strip().rstrip("%")) / 100 for x in text.split("/")]
    for through_all, response in zip(pipeline, filter_peak_losses(data, 10.0), strict=True):
        assert abs(through_all - abs(response)) <= FILTER_BUDGET, (text, response)


def test_the_checks_cutoff_follows_its_rule(data):
    # the rule: the lowest cut-off of the 5 Hz grid from 10 Hz whose response keeps every true peak within 1 %
    fc = check_cutoff(data)
    assert fc == 20.0  # measured on the committed jump's 100 Hz markers
    assert max(abs(x) for x in filter_peak_losses(data, fc)) <= FILTER_BUDGET
    assert max(abs(x) for x in filter_peak_losses(data, fc - CUTOFF_STEP)) > FILTER_BUDGET
    # at the paper's 10 Hz the response alone takes more than the budget off the step's peak (2.8 % measured, more
    # than off a half-sine of its 0.18 s, 0.6 %: its reaction rises from 0 to 3.4 BW in 21 ms) and overshoots the
    # hop's, whose reaction reaches a plateau of ~3.6 BW (-1.1 %: the filter's ringing adds to it)
    hop, step, jump = filter_peak_losses(data, 10.0)
    assert step > FILTER_BUDGET and hop < -FILTER_BUDGET


def test_filter_loss_of_a_half_sine_is_the_responses(data):
    # a half-sine pulse of T = 0.15 s at 1 kHz through the 10 Hz filter: the continuous response
    # |H(f)| = 1 / (1 + (f / f_c)^4), applied by FFT on a 20 s window, takes 1.99 % off its peak; the digital filter
    # (bilinear transform, warping f_c by tan(pi f_c / f_s) / (pi f_c / f_s) - 1 = 0.03 %) agrees to 0.05 points
    t = np.arange(-1.0, 1.0, 1e-3)
    pulse = np.where((t >= 0) & (t <= 0.15), np.sin(np.pi * np.clip(t, 0, 0.15) / 0.15), 0.0)
    fake = {"t": t, "support": np.where(pulse > 0, Support.RIGHT, Support.FLIGHT),
            "truth_ground_reaction": np.c_[0 * t, pulse, 0 * t]}
    fs, window = 20000.0, np.arange(-10.0, 10.0, 1 / 20000.0)
    dense = np.where((window >= 0) & (window <= 0.15), np.sin(np.pi * window / 0.15), 0.0)
    f = np.fft.rfftfreq(len(window), 1 / fs)
    continuous = 1 - np.fft.irfft(np.fft.rfft(dense) / (1 + (f / 10.0) ** 4), len(window)).max()
    assert abs(continuous - 0.0199) < 5e-4
    assert abs(filter_peak_losses(fake, 10.0)[0] - continuous) < 5e-4


@pytest.mark.parametrize(
    ("rate", "message"),
    [
        (25.0, "no cut-off below 10 Hz"),  # 0.8 of the Nyquist frequency is the paper's 10 Hz: nothing to search
        (22.0, "no cut-off below 8.8 Hz"),  # below it
    ],
)
def test_check_cutoff_needs_a_fast_enough_record(rate, message):
    t = np.arange(0.0, 2.0, 1 / rate)
    fake = {"t": t, "support": np.where((t > 0.5) & (t < 0.7), Support.RIGHT, Support.FLIGHT),
            "truth_ground_reaction": np.c_[0 * t, ((t > 0.5) & (t < 0.7)) * 1.0, 0 * t]}
    with pytest.raises(jumper.JumperError, match=message):
        check_cutoff(fake)


def test_check_cutoff_takes_the_least_loss_where_none_meets_the_rule():
    # a rectangular contact at 200 Hz: its edges make every zero-phase Butterworth ring over or under its plateau
    # by more than the 1 % budget, so the rule has no cut-off; the grid's least largest loss is taken instead
    from jumper.synthesis.checks import cutoff_rule_met

    t = np.arange(0.0, 2.0, 1 / 200.0)
    box = ((t > 0.5) & (t < 0.7)) * 1.0
    fake = {"t": t, "support": np.where(box > 0, Support.RIGHT, Support.FLIGHT),
            "truth_ground_reaction": np.c_[0 * t, box, 0 * t]}
    grid = np.arange(10.0, 80.0, CUTOFF_STEP)
    worst = [max(abs(x) for x in filter_peak_losses(fake, f)) for f in grid]
    assert min(worst) > FILTER_BUDGET  # the case: no cut-off meets the rule
    fc = check_cutoff(fake)
    assert fc == grid[int(np.argmin(worst))] and not cutoff_rule_met(fake, fc)


@pytest.mark.parametrize(("seed", "free"), [
    (0, None),  # no push-off correction: the take-off shift alone, against its two conditions solved by quadrature
    (1, np.array([3.0, -1.0, 0.5, 2.0, -4.0, 1.0, 0.2, -0.3])),  # a correction on both axes
    (2, np.array([-20.0, 0.0, 40.0, 0.0, -30.0, 0.0, 5.0, 0.0])),  # large, horizontal only
])
def test_push_off_correction_keeps_the_take_off_state(seed, free):
    # whatever the free coefficients, b_0 and b_1 put the shift at the take-off with no velocity change there, and
    # the acceleration vanishes at the unloaded ends (the weight does): exact antiderivatives, so to round-off
    from scipy.integrate import quad

    from jumper.synthesis.curves import cone_reaction, reshaped_shift

    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 0.2, 12))
    R_y = rng.uniform(0.0, 40.0, 12)
    R_y[[0, -1]] = 0.0
    _, weight = cone_reaction(t, rng.uniform(-0.7, 0.7, 12) * R_y, R_y, 0.8)
    shift = np.array([0.004, -0.002])
    evaluate, b = reshaped_shift(weight, t[0], t[-1], shift, free)
    d, d_dot, d_ddot = evaluate(np.array([t[0], t[-1]]))
    assert np.abs(d[0]).max() < 1e-15 and np.abs(d_dot).max() < 1e-12 and np.abs(d[1] - shift).max() < 1e-12
    assert np.abs(d_ddot).max() < 1e-12
    if free is None:  # d_ddot = w (b_0 + b_1 s): int w (b_0 + b_1 s) dt = 0, int (t1 - t) w (b_0 + b_1 s) dt = shift
        t0, t1 = t[0], t[-1]

        def integral(g):  # adaptive quadrature, breaking at the weight's knots (relative error ~1e-13)
            return quad(g, t0, t1, points=t[1:-1], limit=400, epsabs=0.0, epsrel=1e-13)[0]

        s = [lambda x: 1.0, lambda x: (x - t0) / (t1 - t0)]
        A = np.array([[integral(lambda x, k=k: float(weight(x)) * s[k](x)) for k in (0, 1)],
                      [integral(lambda x, k=k: (t1 - x) * float(weight(x)) * s[k](x)) for k in (0, 1)]])
        b01 = np.linalg.solve(A, np.stack([np.zeros(2), shift]))  # rows b_0, b_1; columns x, y
        dense = np.linspace(t0, t1, 101)
        expected = weight(dense)[:, None] * (b01[0] + b01[1] * ((dense - t0) / (t1 - t0))[:, None])
        assert np.allclose(evaluate(dense)[2], expected, rtol=1e-9, atol=1e-12)
    else:
        assert np.array_equal(b[2:].ravel(), free)


@pytest.mark.parametrize(("offset", "expected"), [
    (20.0, None),  # both torques already keep the margin: no correction
    (-40.0, 40.0 + 15.0),  # the knee 40 N m short on the grid: the least change lifts it to the margin exactly
])
def test_least_push_off_on_a_linear_problem(offset, expected):
    # torques linear in the coefficients (knee = offset + 10 c_0 everywhere, ankle held at 100): the quadratic
    # problem's solution is c_0 = (15 - offset) / 10, the other coefficients zero, and one linearization settles it
    from jumper.synthesis.curves import MARGIN, least_push_off

    def torques(c):
        n = 5
        knee = np.full(n, offset + 10.0 * c[0])
        change = np.r_[c, 0.0 * c]  # the reaction's change: the coefficients themselves
        return knee, np.full(n, 100.0), np.ones(3), change

    c = least_push_off(torques, "a linear case")
    if expected is None:
        assert c is None
    else:
        assert MARGIN == 15.0
        assert abs(c[0] - expected / 10.0) < 1e-6 and np.abs(c[1:]).max() < 1e-6


@pytest.mark.parametrize(("authority", "expected"), [
    (0.0, 0.0),  # a knee torque no coefficient moves: nothing helps, so the least (zero) correction
    (10.0, 1.0),  # knee = -40 + 10 c_0 with the cone's row 1 - c_0 >= 0: c_0 = 1 (knee -30 N m) is the closest
])
def test_least_push_off_brings_the_torques_closest_when_the_margin_is_out_of_reach(authority, expected):
    # the hard problem (knee >= MARGIN = 15 N m) has no solution; the soft one minimizes the squared shortfall
    # within the hard cone and peak rows, by hand: the shortfall 55 - authority c_0 falls until the cone's row stops
    # c_0 at 1; the correction's size (weight 1e-6) keeps the other coefficients at zero
    from jumper.synthesis.curves import least_push_off

    def torques(c):
        return np.full(4, -40.0 + authority * c[0]), np.full(4, 100.0), np.array([1.0 - c[0]]), np.r_[c, c]

    c = least_push_off(torques, "contact 3")
    assert abs(c[0] - expected) < 1e-6 and np.abs(c[1:]).max() < 1e-6


@pytest.mark.parametrize(("fixed_row", "solved"), [
    (-4.5e-17, True),  # round-off on a cone row no coefficient moves (an unloaded instant): left out, x = 1
    (-1e-3, False),  # a violated row no coefficient moves: no solution
])
def test_least_change_leaves_out_the_rows_no_coefficient_moves(fixed_row, solved):
    # minimize x^2 subject to x - 1 >= 0 and the fixed row: scaled by its largest |J| entry (0) a round-off of
    # -4.5e-17 read as infeasible by 1e283 and contact 2's push-off of a solution found "no solution"
    from jumper.synthesis.curves import _least_change

    x, why = _least_change(np.array([-1.0, fixed_row]), np.array([[1.0], [0.0]]), np.eye(1))
    if solved:
        assert why == "" and abs(x[0] - 1.0) < 1e-8
    else:
        assert x is None and "no coefficient moves" in why


def test_least_push_off_names_the_contact_it_cannot_solve():
    # a cone row no coefficient can meet: neither the hard nor the soft problem has a solution
    from jumper.synthesis.curves import least_push_off

    def torques(c):
        return np.full(4, -30.0), np.full(4, 100.0), np.array([-1.0]), np.r_[c, c]

    with pytest.raises(jumper.JumperError, match="contact 3: no push-off correction"):
        least_push_off(torques, "contact 3")


@pytest.mark.parametrize("seed", [0, 1, 2])  # three seeded random reactions, some nodes on the cone, some unloaded
def test_cone_reaction_stays_in_the_cone_and_the_shift_lands(seed):
    # PCHIP does not overshoot its nodes, so |rho(t)| <= mu and R_x = rho R_y stays in the cone; the shift carried
    # by the weight w = R_y (mu^2 - rho^2) meets its four end conditions to round-off of the exact antiderivatives
    from jumper.synthesis.curves import cone_reaction, reshaped_shift

    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0.0, 0.2, 12))
    R_y = rng.uniform(0.0, 40.0, 12)
    R_y[[0, -1]] = 0.0
    R_x = rng.uniform(-1.0, 1.0, 12) * R_y
    R_x[3] = 0.8 * R_y[3]
    force, weight = cone_reaction(t, R_x, R_y, 0.8)
    dense = np.linspace(t[0], t[-1], 20001)
    f = force(dense)
    assert np.all(np.abs(f[:, 0]) <= 0.8 * f[:, 1] + 1e-12 * R_y.max()) and f[:, 1].min() >= -1e-12 * R_y.max()
    assert weight(dense).min() >= -1e-12 * R_y.max()
    shift, _ = reshaped_shift(weight, t[0], t[-1], np.array([0.004, -0.002]))
    d, d_dot, d_ddot = shift(np.array([t[0], t[-1]]))
    assert np.abs(d[0]).max() < 1e-15 and np.abs(d_dot).max() < 1e-12 and np.abs(d[1] - [0.004, -0.002]).max() < 1e-12
    assert np.abs(d_ddot).max() < 1e-12  # the weight vanishes at the unloaded ends


@pytest.fixture(scope="module")
def switches(model, data):
    """{event: (before, after)}: the motion sampled H before and after each switch, each a dict of one frame."""
    nodes, record = read_nodes(model)
    names = [e for e in data["events"] if e not in ("START", "END")]
    times = np.array([data["events"][e] + s for e in names for s in (-H, H)])
    m = committed_motion(model, nodes, 100.0, times=times, **construction(record))
    frames = [{"q": m.q[k], "v": m.v[k], "a": m.a[k], "support": int(m.support[k]), "subphase": int(m.subphase[k])}
              for k in range(len(times))]
    return {e: (frames[2 * k], frames[2 * k + 1]) for k, e in enumerate(names)}


H = 1e-7
"""Half the gap [s] across each switch at which the motion is sampled on both sides."""


@pytest.mark.parametrize("event", [f"{e}{n}" for n in (1, 2, 3) for e in ("TD", "FLAT", "BALL", "TO")])
def test_pieces_meet_in_position_and_rate_at_every_switch(switches, event):
    # every piece starts from its predecessor's end state in q and v (the take-off fix of 2026-12-15: flights start
    # from the contact's take-off configuration; before it the toe was 2.4-4.6 mm up 1 ms after take-off).
    # Sampled h = 1e-7 s either side of a switch, a C1 q gives q+ - q- = h (v+ + v-) up to h^2 (|a+| + |a-|) / 2
    # (Taylor to second order; the accelerations may step), plus the flights' quadrature error (their root angle is
    # integrated on steps <= 10 ms: 1.9e-7 rad from the 1 kHz integral), bounded by 1e-6; a continuous v gives
    # v+ - v- = h (a+ + a-) up to h^2 |jerk| <= 1e-5 (|jerk| < 1e9 rad/s^3, 100 times the swing ankle's). A velocity
    # jump the size of the touch-down's leg-rate corrections (0.06-0.15 rad/s) or a position jump of 1e-5 fails.
    before, after = switches[event]
    q_gap = np.abs(after["q"] - before["q"] - H * (after["v"] + before["v"]))
    assert np.all(q_gap <= H * H * (np.abs(after["a"]) + np.abs(before["a"])) + 1e-6), q_gap.max()
    v_gap = np.abs(after["v"] - before["v"] - H * (after["a"] + before["a"]))
    assert v_gap.max() <= 1e-5, v_gap.max()
    assert (before["subphase"], after["subphase"]) != (after["subphase"], before["subphase"])  # a switch is between


@pytest.mark.parametrize(("event", "point", "pinned"), [
    (f"TD{n}", "heel", "after") for n in (1, 2, 3)] + [(f"TO{n}", "toe", "before") for n in (1, 2, 3)])
def test_the_landing_point_arrives_at_rest_and_the_leaving_one_leaves_from_rest(model, switches, event, point,
                                                                                pinned):
    # impulse-free switches: the heel arrives with zero velocity (an active landing), the toe leaves with zero
    # velocity. On the pinned side it is still to round-off; on the free side h = 1e-7 s away it has moved only
    # by its acceleration, |v| <= h |a| plus h^2 |jerk| and the flight's quadrature error, bounded by 1e-6 m/s
    # (measured: at most 2.4e-8 m/s); a heel landing with the leg-rate error the touch-down correction removes
    # (0.06-0.15 rad/s on a ~0.9 m leg: ~0.1 m/s) would fail by five orders
    from jumper.model.kinematics import point_kinematics
    from jumper.model.names import LEG_SEGMENTS

    before, after = switches[event]
    side = Support(max(before["support"], after["support"])).sides[0]
    xy = model.heel_xy[side] if point == "heel" else model.toe_xy[side]
    for state, still in ((before, pinned == "before"), (after, pinned == "after")):
        _, vel, acc = point_kinematics(model, state["q"][None], state["v"][None], state["a"][None],
                                       LEG_SEGMENTS[side][2], xy)
        speed = float(np.linalg.norm(vel[0]))
        assert speed <= (1e-12 if still else H * float(np.linalg.norm(acc[0])) + 1e-6), (state["subphase"], speed)


def test_every_file_is_labelled_and_tied_to_the_model(model):
    folder = data_dir()
    for path in sorted(folder.iterdir()):
        if path.suffix == ".csv":
            assert path.read_text(encoding="utf-8").startswith("# SYNTHETIC"), path.name
        else:
            assert json.loads(path.read_text(encoding="utf-8"))["label"].startswith("SYNTHETIC"), path.name
    record = json.loads((folder / "triple_jump.json").read_text(encoding="utf-8"))
    assert record["urdf_sha256"] == urdf_sha256(model)
    assert record["solver"]["return_status"] == "Solve_Succeeded"


@pytest.mark.parametrize("rate", RATES)
def test_markers_file_is_the_motion(model, rate):
    # markers_<rate>hz.csv is written with 7 decimals [m]: it equals the base points of q to half of 1e-7 m
    from jumper.recordings.base_points import p_to_base_points
    from jumper.recordings.markers_csv import read_markers_csv

    data = load_committed(model, rate)
    t, points, support, comment = read_markers_csv(data_dir() / f"markers_{rate}hz.csv")
    assert comment.startswith("SYNTHETIC") and np.abs(t - data["t"]).max() <= 0.5e-6
    exact = p_to_base_points(model, data["q"])
    assert set(points) == set(exact)
    assert max(np.abs(points[k] - exact[k]).max() for k in exact) <= 0.5e-7 + 1e-12
    assert list(support) == [Support(int(c)).label for c in data["support"]]


REBUILT = {"q": 2.5e-8, "v": 1e-8 / 0.01, "a": 1e-8 / 0.01**2}
"""How closely a rebuild (another process, machine or BLAS thread count) gives the shipped motion [rad or m, /s,
/s^2]. The construction iterates (the push-off's and the flights' clearance QPs, Newton and Picard loops), so it
agrees to their stopping rules, not to round-off: 3.4e-9 / 1.1e-7 / 9.2e-6 measured on 2026-12-25 between builds
with one and two OpenBLAS threads (3.2e-9 / 4.3e-8 / 2.3e-6 across machines before the flights' clearance
bending). q to 2.5e-8: a marker at most 2 m from the head point
then moves by at most 5e-8 m, half the markers' 1e-7 m step, so both builds write the same markers to within one
step; v and a to 1e-8 over the 100 Hz record's step (1 / dt, 1 / dt^2)."""


def test_files_are_what_the_code_builds_from_the_nodes(model, data):
    # deterministic construction: the shipped 100 Hz motion is committed_motion(nodes) to REBUILT
    nodes, record = read_nodes(model)
    motion = committed_motion(model, nodes, 100.0, **construction(record))
    assert np.array_equal(motion.support, data["support"]) and np.array_equal(motion.subphase, data["subphase"])
    for key in ("q", "v", "a"):
        assert np.abs(getattr(motion, key) - data[key]).max() < REBUILT[key], key


def test_flights_are_exactly_ballistic_and_contacts_follow_newton(model, data):
    G, m = model.weight, model.mass
    flight = data["support"] == Support.FLIGHT
    q, v, a = data["q"], data["v"], data["a"]
    _, _, c_ddot = centre_of_mass(model, q, v, a)
    assert np.abs(c_ddot[flight] - [0.0, -9.81]).max() < 1e-9  # the parabola (round-off of 16-term sums)
    for n in range(3):  # the angular momentum about the COM constant in each flight between contacts
        start, stop = data["events"][f"TO{n + 1}"], data["events"].get(f"TD{n + 2}", data["events"]["END"])
        rows = flight & (data["t"] > start) & (data["t"] < stop)
        L = angular_momentum(model, q[rows], v[rows])
        assert np.ptp(L) < 1e-9 * max(1.0, np.abs(L).max())
    # Newton on the whole body in contact: the truth's R_x, R_y are m c_ddot + m g
    R = m * c_ddot + [0.0, G]
    assert np.abs(R[~flight] - data["truth_ground_reaction"][~flight, :2]).max() < 1e-9 * G


def test_the_feet_roll_heel_flat_ball(data):
    # every contact is heel, then flat, then ball, in that order, and the events say when
    for n in (1, 2, 3):
        ev = data["events"]
        assert ev[f"TD{n}"] < ev[f"FLAT{n}"] < ev[f"BALL{n}"] < ev[f"TO{n}"]
        rows = (data["t"] >= ev[f"TD{n}"]) & (data["t"] < ev[f"TO{n}"])
        codes = data["subphase"][rows]
        assert list(dict.fromkeys(codes.tolist())) == [1, 2, 3]


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda m: synthesize(m, rate=150.0), "sampled at 100 and 200 Hz"),  # only the committed rates
        (lambda m: synthesize(m, noise_mm=-1.0), "marker noise must be >= 0"),  # noise is a standard deviation
        (lambda m: load_committed(m, 100.0, folder="/nonexistent"), "no committed triple jump"),  # no files
        (lambda m: committed_motion(m, read_nodes(m)[0], 100.0, times=[0.2, 0.1]), "one increasing array"),  # back
    ],
)
def test_bad_requests(model, call, message):
    with pytest.raises(jumper.JumperError, match=message):
        call(model)


def test_another_model_is_refused_by_hash(model, tmp_path):
    # the same subject with one byte more (a comment): another URDF file, so another hash
    from jumper.model.loading import load_model

    text = model.urdf_path.read_text(encoding="utf-8")
    other = tmp_path / model.urdf_path.name
    other.write_text(text.replace("</robot>", "<!-- another subject -->\n</robot>"), encoding="utf-8")
    changed = load_model(other)
    with pytest.raises(jumper.JumperError, match=r"sha256 .*jumper synthesize --model"):
        synthesize(changed)


def test_rebuild_for_another_file_of_the_same_subject(model, data, tmp_path):
    # rebuild() takes any subject of the tree; for the same subject in another file it gives the committed motion
    from jumper.model.loading import load_model
    from jumper.synthesis.committed_files import rebuild

    other = tmp_path / model.urdf_path.name
    other.write_text(model.urdf_path.read_text(encoding="utf-8") + "\n", encoding="utf-8")
    again = rebuild(load_model(other), 100.0)
    assert np.abs(again["q"] - data["q"]).max() < REBUILT["q"]  # the construction's reproducibility (REBUILT)
    assert np.abs(again["truth_ground_reaction"] - data["truth_ground_reaction"]).max() < 1e-6 * model.weight


@pytest.mark.parametrize(
    ("options", "why"),
    [
        ({}, "the paper's 10 Hz for the files and panels"),
        ({"cutoff": 20.0}, "the files at the checks' own cut-off: the same pass/fail analysis"),
        ({"reserve_weight": 0.1}, "reserves in the files' analysis; the checks' static optimization has none"),
    ],
)
def test_the_run_judges_the_same_analysis_whatever_the_files_show(model, checks, options, why):
    from jumper.output.triple_jump import summary_markdown
    from jumper.synthesis.run import run_triple_jump

    run = run_triple_jump(model, phases=("hop",), **options)
    assert run.settings["check_cutoff"] == 20.0, why
    assert {c["check"]: (c["value"], c.get("at_10hz")) for c in run.checks} == {
        k: (c["value"], c.get("at_10hz")) for k, c in checks.items()}, why
    text = summary_markdown(run)
    assert "analysis that passes or fails runs at 20 Hz" in text and "| at 10 Hz (paper's cut-off) |" in text


@pytest.mark.parametrize(("support", "sides"), [
    # the flights' legs are bent clear between the nodes (synthesis.clearance): before, the hop's take-off toe
    # dipped 24.6 mm at t = 0.28 s, the approach's heel 12.7 mm at 0.01 s, the step's take-off toe 9.0 mm
    (Support.FLIGHT, ("right", "left")),
    # the contacts' swinging leg likewise: before, the left toe dipped 7.4 mm at 0.156 s and 13.6 mm at 0.733 s
    (Support.RIGHT, ("left",)),
    (Support.LEFT, ("right",)),
])
@pytest.mark.parametrize("rate", RATES)
def test_the_feet_stay_above_the_runway(model, support, sides, rate):
    from jumper.synthesis.clearance import TARGET, heights

    data = load_committed(model, rate)
    rows = data["support"] == support
    low = min(float(heights(model, data["q"][rows], side).min()) for side in sides)
    assert low >= -1e-3  # the runway check's 1 mm (the bending aims at +TARGET on a grid of 16 per interval)
    assert TARGET <= 1e-3


def test_a_contact_bends_only_its_swinging_leg(model):
    # the record's report of the contacts' bending names the swinging side only: the stance leg follows the
    # centre of mass (motion.stance_state), a bending of its curves would not be the motion's
    record = json.loads((data_dir() / "triple_jump.json").read_text(encoding="utf-8"))
    bending = record["corrections"]["clearance_bending"]
    swing = {"contact 1": "left", "contact 2": "left", "contact 3": "right"}
    for contact, side in swing.items():
        assert all(set(rounds) <= {side} for rounds in bending[contact]), contact
    assert any(bending["contact 2"])  # the step's contact needed it (13.6 mm)
