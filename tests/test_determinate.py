"""Determinate inverse dynamics against hand-checkable physics and Pinocchio's forward dynamics."""

import numpy as np
import pinocchio as pin
import pytest
from conftest import p_from_angles, random_state, standing_angles
from scipy.optimize import brentq

import jumper
from jumper.analysis import chunks
from jumper.model.kinematics import p_from_q, q_from_p, rigid_velocity_acceleration
from jumper.model.vocabulary import Status, support_codes


def _balanced_posture(model, side):
    """A crouched posture rotated about T until the centre of mass is straight above P."""
    theta = standing_angles(model)
    theta[8] += 0.6
    theta[9] = theta[8] - 1.1
    theta[10] = theta[9] + np.radians(66) + 0.5
    theta[11:14] = theta[8:11] + (0.3 if side == "right" else -0.3)
    theta[4:8] += np.array([0.4, 0.9, -0.3, 0.2])

    def offset(d):
        p = p_from_angles(model, theta + d)
        sol = jumper.inverse_dynamics(model, p, np.zeros_like(p), side, muscles=False)
        com_x = (p[0, 0::3] * model.masses).sum() / model.mass
        return com_x - sol.contact_point[0, 0]

    d = brentq(offset, -0.5, 0.5, xtol=1e-14)
    return p_from_angles(model, theta + d)


@pytest.mark.parametrize("side", ["right", "left"])
def test_motionless_posture_over_P(model, side):
    p = _balanced_posture(model, side)
    sol = jumper.inverse_dynamics(model, p, np.zeros_like(p), side, muscles=False)
    G = model.mass * 9.81
    assert sol.ground_reaction[0, 0] == pytest.approx(0.0, abs=1e-10 * G)
    assert sol.ground_reaction[0, 1] == pytest.approx(G, rel=1e-12)  # R = (0, BW)
    assert sol.ground_reaction[0, 2] == pytest.approx(0.0, abs=1e-9)  # M_P = 0 [N m]


def _forward(model, q, v, tau_hinge, contact=None):
    """Pinocchio ABA: accelerations under hinge torques (+Z, paper order) and an optional ground wrench."""
    pm = model.pin_model
    data = pm.createData()
    tau = np.zeros(16)
    tau[model.hinge_v_index] = tau_hinge * model.hinge_sign
    fext = pin.StdVec_Force()
    for _ in range(pm.njoints):
        fext.append(pin.Force.Zero())
    if contact is not None:
        side, lam = contact
        fid = pm.getFrameId(model.contact_frames[side])
        pin.forwardKinematics(pm, data, q)
        pin.updateFramePlacements(pm, data)
        jid = pm.frames[fid].parentJoint
        oMi = data.oMi[jid]
        P = data.oMf[fid].translation
        f_world = np.array([lam[0], lam[1], 0.0])
        n_world = np.array([0.0, 0.0, lam[2]]) + np.cross(P - oMi.translation, f_world)
        fext[jid] = pin.Force(oMi.rotation.T @ f_world, oMi.rotation.T @ n_world)
    return pin.aba(pm, data, q, v, tau, fext)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_ballistic_flight_has_no_residual(model, seed):
    """A true flight (ABA with hinge torques only): lambda_r = 0 and the torques come back."""
    rng = np.random.default_rng(seed)
    q, v, _, _, _, _ = random_state(model, 5, seed)
    tau = rng.normal(scale=100.0, size=(5, 13))
    a = np.stack([_forward(model, q[k], v[k], tau[k]) for k in range(5)])
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "flight")
    G = model.mass * 9.81
    assert np.abs(sol.residual[:, :2]).max() < 1e-8 * G
    assert np.abs(sol.residual[:, 2]).max() < 1e-8 * G * 1.0  # moment about T, per metre
    assert np.all(sol.ground_reaction == 0.0)
    assert np.abs(sol.joint_torques - tau).max() < 1e-8
    assert np.all(sol.status == Status.FLIGHT) and np.isnan(sol.muscle_forces).all()
    # centre of mass on a parabola: its acceleration is g
    com_acc = (p_ddot[:, 0::3] * model.masses).sum(1) / model.mass, (p_ddot[:, 1::3] * model.masses).sum(1) / model.mass
    assert np.abs(com_acc[0]).max() < 1e-9 and np.abs(com_acc[1] + 9.81).max() < 1e-9


@pytest.mark.parametrize(("seed", "side"), [(0, "right"), (1, "left"), (2, "right")])
def test_support_recovers_forward_dynamics_inputs(model, seed, side):
    """ABA with a known ground wrench at P and hinge torques; inverse dynamics must return both."""
    rng = np.random.default_rng(100 + seed)
    q, v, _, _, _, _ = random_state(model, 4, seed)
    tau = rng.normal(scale=150.0, size=(4, 13))
    lam = np.column_stack((rng.normal(scale=300, size=4), rng.uniform(500, 3000, size=4), rng.normal(scale=20, size=4)))
    a = np.stack([_forward(model, q[k], v[k], tau[k], (side, lam[k])) for k in range(4)])
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    for formulation in ("projected", "full"):
        sol = jumper.inverse_dynamics(model, p, p_ddot, side, formulation=formulation, muscles=False)
        assert np.abs(sol.ground_reaction - lam).max() < 1e-8 * 3000
        assert np.abs(sol.joint_torques - tau).max() < 1e-8 * 3000


@pytest.mark.parametrize("seed", [3, 4])
def test_whole_body_momentum_balance(model, seed):
    """R = m (a_com - g), from Pinocchio's centre-of-mass acceleration."""
    q, v, a, p, _, p_ddot = random_state(model, 6, seed)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False)
    pm = model.pin_model
    data = pm.createData()
    for k in range(6):
        pin.centerOfMass(pm, data, q[k], v[k], a[k])
        expected = model.mass * (data.acom[0][:2] - np.array([0.0, -9.81]))
        assert np.abs(sol.ground_reaction[k, :2] - expected).max() < 1e-9 * (1 + np.abs(expected).max())


def test_hinge_torque_is_subtree_moment_balance(model):
    """Hand-written loop: tau_j = moment about hinge j of (inertial - gravity) loads beyond it, minus the ground."""
    q, v, a, p, _, p_ddot = random_state(model, 3, 9)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "left", muscles=False)
    from jumper.model.kinematics import joint_and_com_positions, segment_angles

    theta = segment_angles(model, q)
    O, C = joint_and_com_positions(model, q[:, :2], theta)
    R, M_P = sol.ground_reaction[:, :2], sol.ground_reaction[:, 2]
    P = sol.contact_point
    for k in range(3):
        for j in range(13):
            c = j + 1
            total = 0.0
            for i in range(14):
                if model.subtree[c, i]:
                    m = model.masses[i]
                    f = m * (p_ddot[k, 3 * i : 3 * i + 2] - np.array([0.0, -9.81]))
                    r = C[k, i] - O[k, c]
                    total += r[0] * f[1] - r[1] * f[0] + model.inertias[i] * p_ddot[k, 3 * i + 2]
            if model.subtree[c, 13]:  # the left foot is beyond this hinge: the ground acts on it
                r = P[k] - O[k, c]
                total -= r[0] * R[k, 1] - r[1] * R[k, 0] + M_P[k]
            assert sol.joint_torques[k, j] == pytest.approx(total, abs=1e-9 * (1 + abs(total)))


def test_q_fit_round_trip(model):
    q, *_ = random_state(model, 10, 12)
    q2, violation = q_from_p(model, p_from_q(model, q))
    assert np.abs(q2 - q).max() < 1e-12 and violation.max() < 1e-12


def test_q_fit_refuses_garbage(model):
    p = p_from_angles(model, standing_angles(model))
    p[0, 3 * 5] += 0.5  # a forearm centre of mass 50 cm off (a garbled file, not a length mismatch)
    with pytest.raises(jumper.JumperError, match="frame 0: p opens a hinge by"):
        jumper.inverse_dynamics(model, p, np.zeros_like(p), "right")


P42 = np.zeros(42)


@pytest.mark.parametrize(
    ("p", "p_ddot", "support", "message"),
    [
        (np.zeros((3, 41)), np.zeros((3, 41)), "right", r"p: expected shape \(N, 42\)"),  # wrong width
        (np.zeros((2, 3, 42)), np.zeros((2, 3, 42)), "right", "expected shape"),  # wrong rank
        (np.zeros((0, 42)), np.zeros((0, 42)), "right", "no frames"),  # empty
        ("abc", P42, "right", "not a numeric array"),  # not numbers
        (None, P42, "right", "p: "),  # nothing
        (P42 + 0j, P42, "right", "p: complex values are not coordinates"),  # a cast to float would drop the imaginary part
        (P42, np.full(42, 1j), "right", "p_ddot: complex values"),  # the accelerations too
    ],
)
def test_bad_shapes(model, p, p_ddot, support, message):
    with pytest.raises(jumper.JumperError, match=message):
        jumper.inverse_dynamics(model, p, p_ddot, support)


def test_nan_names_frame_and_column(model):
    p = np.tile(p_from_angles(model, standing_angles(model)), (5, 1))
    pdd = np.zeros_like(p)
    pdd[3, 31] = np.nan  # frame 3, y_C of segment 11 (right foot)
    with pytest.raises(jumper.JumperError, match=r"p_ddot: non-finite value nan at frame 3, column 31 \(y_C of segment 11\)"):
        jumper.inverse_dynamics(model, p, pdd, "right")
    p[2, 5] = np.inf
    with pytest.raises(jumper.JumperError, match=r"p: non-finite value inf at frame 2, column 5 \(theta of segment 2\)"):
        jumper.inverse_dynamics(model, p, np.zeros_like(p), "right")


@pytest.mark.parametrize(
    ("support", "message"),
    [
        ("both", r"unknown support label 'both'"),  # double support is spelled "double"
        (["right", "left"], "support has 2 labels for 4 frames"),  # wrong length
        (["right", "left", "Right", "flight"], r"frame 2: unknown support label 'Right'"),  # case matters
        (3, "support must be a label or a sequence"),  # not a label
    ],
)
def test_bad_support(model, support, message):
    p = np.tile(p_from_angles(model, standing_angles(model)), (4, 1))
    with pytest.raises(jumper.JumperError, match=message):
        jumper.inverse_dynamics(model, p, np.zeros_like(p), support)


def test_frame_count_mismatch_and_bad_options(model):
    p = np.tile(p_from_angles(model, standing_angles(model)), (4, 1))
    with pytest.raises(jumper.JumperError, match="p has 4 frames but p_ddot has 3"):
        jumper.inverse_dynamics(model, p, np.zeros((3, 42)), "right")
    with pytest.raises(jumper.JumperError, match="formulation must be one of"):
        jumper.inverse_dynamics(model, p, np.zeros_like(p), "right", formulation="lagrange")
    with pytest.raises(jumper.JumperError, match="criterion must be one of"):
        jumper.inverse_dynamics(model, p, np.zeros_like(p), "right", criterion="quartic")


def test_single_frame_input(model):
    p = p_from_angles(model, standing_angles(model))[0]
    sol = jumper.inverse_dynamics(model, p, np.zeros(42), "left", muscles=False)
    assert sol.ground_reaction.shape == (1, 3) and sol.joint_torques.shape == (1, 13)


def test_long_inputs_are_processed_in_chunks(model, monkeypatch):
    """Cutting the frames into chunks changes nothing (frames are independent); memory stays bounded."""
    from conftest import gentle_state

    _, _, _, p, _, p_ddot = gentle_state(model, 7, 40)
    support = ["right", "flight", "left", "right", "right", "flight", "left"]
    whole = jumper.inverse_dynamics(model, p, p_ddot, support, time=np.arange(7) * 0.01)
    monkeypatch.setattr(chunks, "CHUNK", 3)
    parts = jumper.inverse_dynamics(model, p, p_ddot, support, time=np.arange(7) * 0.01)
    for name in ("ground_reaction", "joint_torques", "muscle_forces", "joint_reactions", "residual", "time"):
        # equal up to round-off: batched BLAS sums in another order when the batch size changes
        assert np.allclose(getattr(whole, name), getattr(parts, name), rtol=1e-10, atol=1e-8, equal_nan=True), name
    assert np.array_equal(parts.status, whole.status) and np.array_equal(parts.support, support_codes(support, 7))


@pytest.mark.parametrize("trailing", [(), (2,)])  # moments (N, 14) and forces (N, 14, 2)
def test_subtree_sums_are_the_subtree_product_frame_by_frame(model, trailing):
    # identity: subtree_sums(x) = model.subtree @ x, to the round-off of a 14-term sum (14 eps of sum |x|);
    # and each frame's bits do not depend on the frames beside it (a slice's sums are the sums' slice)
    from jumper.dynamics.determinate import subtree_sums

    rng = np.random.default_rng(11)
    x = rng.normal(scale=500.0, size=(241, 14, *trailing))
    kept = x.copy()
    y = subtree_sums(model, x)
    assert np.array_equal(x, kept)  # the input is left as it was
    ref = np.einsum("kj,nj...->nk...", model.subtree, x)
    bound = 14 * np.finfo(float).eps * np.einsum("kj,nj...->nk...", model.subtree, np.abs(x))
    assert np.all(np.abs(y - ref) <= bound)
    for lo, hi in ((0, 1), (37, 74), (200, 241)):
        assert np.array_equal(subtree_sums(model, x[lo:hi]), y[lo:hi])


def test_a_model_whose_parents_come_after_their_children_is_refused(model):
    # the tree sums rely on parents first: a hand-built model that breaks the order is refused by name
    import dataclasses

    parent = np.array(model.parent).copy()
    parent[1] = 5
    with pytest.raises(jumper.JumperError, match="each parent must come before its child"):
        dataclasses.replace(model, parent=parent)
