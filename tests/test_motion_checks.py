"""The rules of jumper.synthesis.checks on hand-made records (the committed motion's figures: test_committed_motion)."""

import numpy as np
import pytest

from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import Support
from jumper.synthesis.checks import LOADED, SIGN_SHARE, TIME_TOLERANCE, _force_checks, contact_time_check

SIGNS = "knee extension / ankle plantar flexion torque positive"


def _record(model, true_load):
    """A right contact of len(true_load) frames with the true vertical reaction ``true_load`` [BW]."""
    n = len(true_load)
    reaction = np.zeros((n, 3))
    reaction[:, 1] = np.asarray(true_load) * model.weight
    return {"q": np.zeros((n, model.pin_model.nq)), "support": np.full(n, Support.RIGHT), "truth_ground_reaction": reaction}


def _sign_check(model, data, reaction, knee):
    """The sign check of ``knee`` (N,) knee torques [N m] with a plantar-flexing ankle in every frame."""
    _, k, a = LEG_JOINTS["right"]
    tau = np.zeros((len(knee), 13))
    tau[:, k], tau[:, a] = knee, -50.0
    found = [c for c in _force_checks(model, data, reaction, tau, "test") if c["check"].startswith(SIGNS)]
    assert len(found) == 1
    return found[0]


# twelve frames: force-free touch-down and take-off instants around ten loaded ones (the committed contacts' shape)
LOAD = [0.0] + [0.5, 2.0, 3.5, 4.0, 3.8, 3.0, 2.2, 1.4, 0.8, 0.3] + [0.0]


@pytest.mark.parametrize(
    ("flexed", "passed", "share"),
    [
        ((0, 11), True, "100%"),  # both force-free instants flex the knee: not stance, not counted
        ((0, 1), True, "90%"),  # one of the ten loaded frames flexes: 90 %, the bound
        ((1, 2), False, "80%"),  # two loaded frames flex: 80 %
        ((), True, "100%"),  # nothing flexes
    ],
)
def test_torque_signs_count_the_loaded_frames_only(model, flexed, passed, share):
    data = _record(model, LOAD)
    knee = np.full(len(LOAD), 120.0)
    knee[list(flexed)] = -60.0
    check = _sign_check(model, data, data["truth_ground_reaction"], knee)
    assert check["passed"] is passed and check["value"].startswith(share), check


def test_an_analysis_is_judged_on_the_true_loaded_frames(model):
    # the filtered analysis still carries 0.3 BW at the force-free instants: which frames are stance is the plate's
    # (the truth's) fact, so its flexed knee there is not counted, while the same torques on a truly loaded
    # contact fail (2 of 12 frames = 83 %)
    data = _record(model, LOAD)
    smeared = data["truth_ground_reaction"].copy()
    smeared[[0, -1], 1] = 0.3 * model.weight
    knee = np.full(len(LOAD), 120.0)
    knee[[0, -1]] = -60.0
    assert _sign_check(model, data, smeared, knee)["passed"]
    loaded_everywhere = _record(model, [max(x, 2 * LOADED) for x in LOAD])
    assert not _sign_check(model, loaded_everywhere, smeared, knee)["passed"]
    assert SIGN_SHARE == 0.90  # Blajer 2013 Sect. 4.4 "throughout contact", one frame in ten spared


def _cop_check(model, data, reaction):
    found = [c for c in _force_checks(model, data, reaction, np.zeros((len(reaction), 13)), "test")
             if c["check"].startswith("centre of pressure")]
    assert len(found) == 1
    return found[0]


@pytest.mark.parametrize(
    ("analysed_load", "moment", "off"),
    [
        # the filtered reaction's 0.3 BW at the force-free instants, its pressure centre 2 m off the foot: those
        # frames are not the plate's contact, so they are not counted
        ((0, -1), 2.0, 0),
        # a loaded frame with its analysed pressure centre 2 m off: counted
        ((3,), 2.0, 1),
    ],
)
def test_the_analysed_centre_of_pressure_is_judged_on_the_true_loaded_frames(model, analysed_load, moment, off):
    from jumper.synthesis.contact_checks import foot_landmarks

    data = _record(model, LOAD)
    marks = foot_landmarks(model, data["q"], "right")
    reaction = data["truth_ground_reaction"].copy()
    reaction[[0, -1], 1] = 0.3 * model.weight
    # every pressure centre midway between heel and toe: M_P = (x_C - x_P) R_y + y_P R_x, R_x = 0
    middle = 0.5 * (marks["heel"][:, 0] + marks["toe"][:, 0])
    reaction[:, 2] = (middle - marks["P"][:, 0]) * reaction[:, 1]
    rows = list(analysed_load)
    reaction[rows, 2] += moment * reaction[rows, 1]  # 2 m further forward
    check = _cop_check(model, data, reaction)
    assert check["value"].startswith(f"{off} of 10 frames off"), check
    assert check["passed"] is (off == 0)


def test_an_analysed_reaction_at_or_below_zero_in_a_loaded_frame_is_off_the_foot(model):
    data = _record(model, LOAD)
    reaction = data["truth_ground_reaction"].copy()
    reaction[4, 1] = -1.0  # [N]: no pressure centre exists
    assert _cop_check(model, data, reaction)["value"].startswith("1 of 10 frames off")


def _events(times):
    ev, t = {}, 0.0
    for n, T in enumerate(times, start=1):
        ev[f"TD{n}"], ev[f"TO{n}"] = t + 0.3, t + 0.3 + T
        t = ev[f"TO{n}"]
    return ev


@pytest.mark.parametrize(
    ("times", "passed"),
    [
        ((0.18, 0.21, 0.18), True),  # the paper's contact times
        ((0.15 - 1e-8, 0.18, 0.207), True),  # the rate-bounded solve's hop: on its bound to IPOPT's 1e-6
        ((0.15 - 5e-7, 0.18, 0.21 + 5e-7), True),  # within the solver's constraint tolerance on both bounds
        ((0.15 - 2e-6, 0.18, 0.18), False),  # beyond it: short
        ((0.18, 0.18, 0.2101), False),  # 0.1 ms long
    ],
)
def test_contact_times_are_held_to_the_solvers_tolerance(times, passed):
    assert contact_time_check(_events(times))["passed"] is passed



def test_the_time_tolerance_is_the_solvers():
    # the solver's constraint tolerance, read from its source: importing jumper.synthesis.ocp would bring casadi into
    # this process, which cannot share it with OpenSim (test_ocp.test_casadi_stays_out_of_this_process)
    import ast
    from pathlib import Path

    import jumper.synthesis

    tree = ast.parse((Path(jumper.synthesis.__file__).parent / "ocp.py").read_text(encoding="utf-8"))
    settings = next(n for n in ast.walk(tree) if isinstance(n, ast.ClassDef) and n.name == "Settings")
    default = next(n.value.value for n in settings.body
                   if isinstance(n, ast.AnnAssign) and getattr(n.target, "id", "") == "constr_viol_tol")
    assert TIME_TOLERANCE == default == 1e-6


@pytest.mark.parametrize(
    ("rule_met", "said"),
    [
        (True, "the lowest cut-off (5 Hz steps from 10 Hz) whose response keeps every contact's true peak within 1 %"),
        # the committed jump's 200 Hz markers: no cut-off meets the rule, and the summary must not claim it does
        (False, "none keeps every one within 1 % at this rate"),
    ],
)
def test_the_summary_says_whether_the_checks_cutoff_meets_its_rule(rule_met, said):
    from jumper.output.triple_jump import checks_markdown

    text = " ".join(checks_markdown([], 75.0, [0.01, -0.02, 0.03], rule_met))
    assert "runs at 75 Hz" in text and said in text
    assert ("lowest cut-off" in text) is rule_met
