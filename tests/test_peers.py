"""Cross-validation with biorbd and OpenSim 4.6 (extra 'peers'): same model, same states, same answers."""

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import random_state

import jumper
from jumper.dynamics import determinate
from jumper.model.vocabulary import Status, Support

HAVE = all(importlib.util.find_spec(n) for n in ("biorbd", "opensim"))
pytestmark = pytest.mark.skipif(not HAVE and os.environ.get("CI") != "true",
                                reason="biorbd/opensim not installed (pip install -e .[peers]; CI installs them)")


def test_generalized_forces_agree_on_random_states(model, tmp_path):
    from jumper.export.peers import peer_generalized_forces

    q, v, a, p, _, p_ddot = random_state(model, 20, 31)
    ours = determinate.projected(model, p, p_ddot, np.zeros(20, dtype=int)).Q
    peers = peer_generalized_forces(model, q, v, a, tmp_path)
    scale = np.abs(ours).max()
    assert np.abs(peers["biorbd"] - ours).max() < 1e-9 * scale
    assert np.abs(peers["opensim"] - ours).max() < 1e-9 * scale


def test_ground_reaction_and_torques_on_the_synthetic_jump(model, data, tmp_path):
    """Exact synthetic (q, v, a): the peers' root forces transformed to P give our lambda_r and torques."""
    from jumper.export.peers import ground_reaction_from_root, peer_generalized_forces
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration
    from jumper.model.vocabulary import support_codes

    rows = slice(0, len(data["t"]), 4)
    q, v, a = data["q"][rows], data["v"][rows], data["a"][rows]
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    codes = support_codes(data["support"][rows], len(q))
    sol = jumper.inverse_dynamics(model, p, p_ddot, data["support"][rows], muscles=False)
    peers = peer_generalized_forces(model, q, v, a, tmp_path)
    for name in ("biorbd", "opensim"):
        lam, tau = ground_reaction_from_root(model, peers[name], p, codes)
        assert np.abs(lam - sol.ground_reaction).max() < 1e-6 * model.weight
        assert np.abs(tau - sol.joint_torques).max() < 1e-6 * np.abs(sol.joint_torques).max()


def _sweep(model, joint_segment, degrees):
    """Moment arms (ours, conditional wrapping; OpenSim's) over a sweep of one joint from standing."""
    from jumper.dynamics.muscle_paths import leg_muscle_geometry
    from jumper.export.biorbd_model import from_pinocchio_order
    from jumper.export.opensim_model import add_muscle_paths, build_opensim_model, coordinate_names
    from jumper.model.kinematics import joint_and_com_positions, q_from_angles, segment_angles
    from jumper.model.postures import standing_angles

    om = build_opensim_model(model)
    acts = add_muscle_paths(model, om)
    state = om.initSystem()
    coords = om.getCoordinateSet()
    joints = [coords.get(f"right_{j}_angle") for j in ("hip", "knee", "ankle")]
    ours, theirs = [], []
    for d in np.radians(degrees):
        theta = standing_angles(model)
        theta[model.subtree[joint_segment] > 0] += d
        q = q_from_angles(model, np.zeros((1, 2)), theta[:1], (theta[1:] - theta[model.parent[1:]])[None])
        th = segment_angles(model, q)
        O, _ = joint_and_com_positions(model, q[:, :2], th)
        ours.append(leg_muscle_geometry(model, O, th, "right", "conditional").moment_arms[0])
        for k, name in enumerate(coordinate_names(model)):
            coords.get(name).setValue(state, float(from_pinocchio_order(model, q)[0, k]), False)
        om.realizePosition(state)
        theirs.append([[acts[key].getGeometryPath().computeMomentArm(state, c) for key in model.muscles.keys]
                       for c in joints])
    return np.array(ours), np.array(theirs)


@pytest.mark.parametrize(
    ("joint_segment", "degrees"),
    [
        (9, np.linspace(0, -100, 21)),  # knee: full extension to 100 deg of flexion
        (8, np.linspace(-20, 80, 21)),  # hip: 20 deg of extension to 80 deg of flexion
        (10, np.linspace(-30, 25, 21)),  # ankle: 30 deg of plantar flexion to 25 deg of dorsiflexion
    ],
)
def test_moment_arms_match_opensim_wrap_cylinders(model, joint_segment, degrees):
    """Same geometry, same numbers (< 0.01 mm), except two documented differences in how a wrap is engaged:

    * gluteus (m9): its insertion lies inside its 60 mm hip cylinder; OpenSim then leaves the path straight, we wrap
      it from the radial projection of the insertion (26 mm instead of 60 mm at standing);
    * vastus (m2) in deep knee flexion: the straight path passes behind the knee centre, beyond the cylinder; OpenSim
      does not wrap a path that misses the cylinder, our conditional wrap still holds it on the anterior side.
    """
    ours, theirs = _sweep(model, joint_segment, degrees)
    keys = model.muscles.keys
    diff = np.abs(ours - theirs)  # (sweep, joint, muscle) [m]
    for m, key in enumerate(keys):
        if key == "m9":
            assert diff[:, 0, m].max() > 0.01  # the inside-the-cylinder case differs, as documented
            continue
        if key == "m2" and joint_segment == 9:
            far = diff[:, 1, m] > 1e-5
            assert far.any() and not far[:5].any()  # equal near extension, different once the path misses
            continue
        assert diff[:, :, m].max() < 1e-5, (key, diff[:, :, m].max())


@pytest.fixture(scope="module")
def side_by_side(model, tmp_path_factory):
    """OpenSim StaticOptimization + JointReaction and ours on 200 frames of a SYNTHETIC slow single-support motion."""
    from jumper.export.peers import smooth_single_support, static_optimization_side_by_side

    t, q, v, a = smooth_single_support(model, duration=1.0, rate=200.0, seed=1)
    return static_optimization_side_by_side(model, t, q, v, a, "right", tmp_path_factory.mktemp("opensim_so"))


def test_static_optimization_same_problem_as_opensim(model, side_by_side):
    """Our solver on OpenSim's problem (its moment arms, the torques its forces balance): same forces, cost <= its.

    Tolerances: OpenSim's Ipopt stops at its convergence criterion (1e-8 here), so its forces are near-optimal:
    ours agree within 0.1 % of each muscle's peak, and our cost (the global optimum of a convex problem) is never
    above OpenSim's by more than round-off.
    """
    from jumper.export.peers import cubic_objective

    r = side_by_side
    same = r["same_problem"]
    assert (same.status == Status.OK).all()
    F = same.sigma * model.muscles.areas
    peak = np.abs(r["forces"]).max(axis=0)
    assert (np.abs(F - r["forces"]).max(axis=0) < 1e-3 * peak).all()
    ours, theirs = cubic_objective(model, F), cubic_objective(model, r["forces"])
    assert (ours <= theirs * (1 + 1e-9)).all()
    assert ((theirs - ours) / theirs).max() < 1e-5  # and only slightly better


def test_opensim_balances_the_torques_we_compute(model, side_by_side):
    """The torques OpenSim's forces balance are our exact torques within its spline-acceleration error.

    OpenSim differentiates the 200 Hz coordinates by quintic GCV splines; on this slow motion that changes the
    hip, knee and ankle torques by < 0.5 N m (of about 100 N m).
    """
    r = side_by_side
    assert np.abs(r["tau_opensim"] - r["tau"]).max() < 0.5
    assert np.abs(r["tau"]).max() > 50


def test_our_own_solution_is_feasible_where_opensim_reports_failures(model, side_by_side):
    """Every frame converges on our side, including those where OpenSim's Ipopt reports a failure (6-7 of 200
    here, "restoration failed"): there our solution of its problem satisfies the equations to 1e-8 N m and
    costs no more than the forces OpenSim returned."""
    from jumper.export.peers import cubic_objective

    r = side_by_side
    assert (r["ours"].optimization.status == Status.OK).all()
    assert r["ours"].optimization.primal_residual.max() < 1e-8
    failed = r["opensim_failed"]
    assert failed.any()  # the premise: OpenSim reports failures on this motion (else the checks below are empty)
    same = r["same_problem"]
    assert (same.status[failed] == Status.OK).all() and (same.primal_residual[failed] < 1e-8).all()
    F = same.sigma[failed] * model.muscles.areas
    assert (cubic_objective(model, F) <= cubic_objective(model, r["forces"][failed]) * (1 + 1e-9)).all()


def test_joint_reactions_match_opensim_on_the_same_forces(model, side_by_side):
    """Eq. 20 fed with OpenSim's muscle forces = OpenSim's JointReaction (proximal on distal, ground axes).

    Within 1 N of reactions of 1-4 kN (OpenSim's inertial forces use its spline accelerations); the gluteus is
    taken straight there, as OpenSim leaves a path whose end lies inside its wrap cylinder straight.
    """
    r = side_by_side
    diff = np.abs(r["reactions_from_opensim_forces"] - r["reactions"])
    assert diff.max() < 1.0
    assert np.abs(r["reactions"]).max() > 1000


def test_frames_infeasible_for_us_fail_in_opensim_too(model, tmp_path):
    """Eight frames of the SYNTHETIC (predicted) triple jump at 1000 Hz around the first contact frame, 20 ms or
    more from a switch, where the nine muscles cannot carry the exact torques (OpenSim's splines need six or more):
    with OpenSim's muscle geometry and the exact torques, every frame our solver proves infeasible (Farkas
    certificate) is one where OpenSim reports that it could not find a solution (the converse is not claimed: next
    to the boundary OpenSim's optimizer has also given up on frames that the certificate-checked solver solves).

    The muscles are bounded at 0.5 MPa here, the predictive solver's own bound (both tools read it: OpenSim's optimal
    forces are area x bound): at 0.6 MPa the committed jump has no such frame (one infeasible frame in all, near a
    switch), at 0.5 MPa 49 (the first at 0.13 s, in the hop's flat sub-phase)."""
    import dataclasses

    from jumper.analysis.pipeline import inverse_dynamics
    from jumper.export.peers import static_optimization_side_by_side
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration
    from jumper.synthesis.committed_files import rebuild

    jump = rebuild(model, 1000.0)  # the committed nodes at 1000 Hz, so that OpenSim's spline accelerations are exact
    model = dataclasses.replace(model, muscles=dataclasses.replace(model.muscles, stress_max=0.5e6))
    t, q, v, a, s = jump["t"], jump["q"], jump["v"], jump["a"], np.asarray(jump["support"])
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    ours = inverse_dynamics(model, p_from_q(model, q), p_ddot, s).status
    # frames >= 20 ms from every switch: there the accelerations vary over tens of ms, as OpenSim's splines of the
    # coordinates assume (within a few ms of a touch-down the swinging hip's curve through the solver's 3.3 ms heel
    # nodes swings its acceleration by 3e3 rad/s^2 per ms, and OpenSim's torques then differ from the exact ones)
    events = np.array([e for name, e in jump["events"].items() if name not in ("START", "END")])
    smooth = np.abs(t[:, None] - events[None]).min(1) >= 0.020
    first = int(np.flatnonzero((ours == Status.INFEASIBLE) & smooth)[0])
    side = Support(s[first])
    contact = np.flatnonzero(s == side)
    k = contact[(contact >= first - 4) & (s[contact] == side)][:8]
    assert len(k) == 8 and np.all(np.diff(k) == 1)
    r = static_optimization_side_by_side(model, t[k], q[k], v[k], a[k], side.name.lower(), tmp_path)
    status = r["exact_on_opensim_geometry"].status
    # OpenSim's moment arms move the boundary, so the comparison is one-sided: only our infeasible frames are
    # claimed infeasible for OpenSim too
    assert (status == Status.INFEASIBLE).any()
    assert r["opensim_failed"][status == Status.INFEASIBLE].all()


def test_peers_script_runs_and_asserts_its_agreements(tmp_path):
    """scripts/peers.py on 40 frames: writes its report and ends by asserting the agreements it states."""
    import runpy
    import sys

    out = tmp_path / "peers.md"
    argv = sys.argv
    sys.argv = ["peers.py", "--frames", "40", "--markdown", str(out)]
    try:
        runpy.run_path(str(Path(__file__).resolve().parents[1] / "scripts" / "peers.py"), run_name="__main__")
    finally:
        sys.argv = argv
    text = out.read_text(encoding="utf-8")
    assert "ID → SO → JR" in text and "JointReaction" in text
