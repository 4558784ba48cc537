"""Measured-force mode (jumper.dynamics.measured): torques from the free ends, one residual wrench on the pelvis.

Known wrenches checked against Pinocchio's RNEA, the top-down upper body on DJ1, OpenSim's inverse dynamics of the
same model rooted at the pelvis (as OpenSim's usual models are) with the same plates, and what the recording
analysis makes of double support and of ``torques_from="plates"``.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import planar_fext, random_state

import jumper
from jumper.analysis.coordinates import coordinates_from_points
from jumper.analysis.recording import analyze_recording, leg_values
from jumper.dynamics.contact import GroundContact
from jumper.dynamics.determinate import segment_loads
from jumper.dynamics.measured import PELVIS, measured_dynamics, measured_force_dynamics, residual_on_pelvis
from jumper.model.deleva import scale_model
from jumper.model.kinematics import cross, fit_configuration, point_position, segment_angles
from jumper.model.names import LEG_JOINTS, LEG_SEGMENTS
from jumper.model.urdf_writer import write_urdf
from jumper.model.vocabulary import SIDES, Status, Support
from jumper.recordings.mapping import MAPPINGS_DIR
from jumper.recordings.plates import foot_wrenches
from jumper.recordings.trial import load_trial

DJ = "opencap-subject4-dropjump"
HAVE_OPENSIM = importlib.util.find_spec("opensim") is not None
UPPER = list(range(7))  # neck, thorax, lumbar, shoulders, elbows: the hinges no foot lies beyond (from the pelvis)


def _close(x, y, rel=1e-9):
    """Equal to round-off: |x - y| <= rel (1 + |y|max); the products summed differ in order only."""
    return np.abs(np.asarray(x) - np.asarray(y)).max() <= rel * (1.0 + np.abs(y).max())


def _rnea(model, q, v, a, loads):
    """Pinocchio's rnea(q, v, a, fext) in Q's layout (base x, y, moment about T; hinges in paper order, +Z)."""
    pm = model.pin_model
    data = pm.createData()
    pin.forwardKinematics(pm, data, q)
    tau = pin.rnea(pm, data, q, v, a, planar_fext(model, pm, data, loads))
    return np.r_[tau[:3], tau[model.hinge_v_index] * model.hinge_sign]


@pytest.fixture(scope="module")
def subject(tmp_path_factory):
    """The drop-jump subject: de Leva scaled to 60.03 kg, 1.68 m (opencap-subject4 README), with muscles."""
    from jumper.model.deleva import write_scaled_muscles

    scaled = scale_model(60.03, 1.68, "male")
    path = write_urdf(scaled, tmp_path_factory.mktemp("subject") / "s4.urdf")
    write_scaled_muscles(scaled, path)
    return jumper.load_model(path)


@pytest.mark.parametrize(
    ("loaded", "seed"),
    [
        (("right", "left"), 3),  # double support: both feet measured, the pelvis wrench on top
        (("right", "left"), 4),  # another random state
        (("right",), 5),  # single support on the right foot
    ],
)
def test_residual_recovers_a_known_wrench_on_the_pelvis(model, loaded, seed):
    """A known wrench W on the pelvis (at a point X of it) besides the feet: the residual is W, the torques RNEA's.

    The world: random (q, v, a), a random W on the pelvis, a random left-foot wrench when loaded; the right foot's
    wrench is whatever closes the base (rnea's base rows with the others applied), so the motion is consistent
    with exactly these loads. Given the feet as measured, the residual must be W with its moment about the lumbar
    joint, and every hinge torque that of rnea with all three loads (round-off).
    """
    rng = np.random.default_rng(seed)
    n = 4
    q, v, a, p, _, p_ddot = random_state(model, n, seed)
    _, _, O, _ = fit_configuration(model, p)
    theta = segment_angles(model, q)
    contact = GroundContact(model)
    P = {side: contact.point(side, O, theta) for side in SIDES}
    X = point_position(model, O, theta, PELVIS, np.array([0.03, -0.12]))
    W = rng.normal(scale=[150.0, 300.0, 40.0], size=(n, 3))  # force [N], moment about X [N m]
    feet = {side: np.zeros((n, 3)) for side in SIDES}
    if "left" in loaded:
        feet["left"] = rng.normal(loc=[0.0, 600.0, 0.0], scale=[150.0, 300.0, 20.0], size=(n, 3))
    truth = np.empty((n, 16))
    for k in range(n):
        loads = [(PELVIS, X[k], W[k, :2], W[k, 2])]
        if "left" in loaded:
            loads.append((LEG_SEGMENTS["left"][2], P["left"][k], feet["left"][k, :2], feet["left"][k, 2]))
        base = _rnea(model, q[k], v[k], a[k], loads)[:3]  # what the right foot must supply, at T
        feet["right"][k] = np.r_[base[:2], base[2] - cross(P["right"][k] - O[k, 0], base[:2])]
        loads.append((LEG_SEGMENTS["right"][2], P["right"][k], feet["right"][k, :2], feet["right"][k, 2]))
        truth[k] = _rnea(model, q[k], v[k], a[k], loads)
    assert _close(truth[:, :3], np.zeros((n, 3)), rel=1e-9 * np.abs(truth).max())  # the premise: consistent
    md = measured_dynamics(model, p, p_ddot, {side: feet[side] for side in loaded})
    about_lumbar = W[:, 2] + cross(X - O[:, PELVIS], W[:, :2])
    assert _close(md.residual, np.column_stack((W[:, :2], about_lumbar)))
    assert _close(md.joint_torques, truth[:, 3:])
    assert _close(md.lumbar, O[:, PELVIS])


def test_upper_body_and_each_leg_depend_only_on_their_own_free_ends(model):
    """Changing the left foot's wrench changes the left-leg torques and the residual only; the upper body's
    torques come from head and hands (top-down), the right leg's from the right foot (exactly the same numbers)."""
    rng = np.random.default_rng(12)
    _, _, _, p, _, p_ddot = random_state(model, 5, 12)
    feet = {side: rng.normal(loc=[0.0, 700.0, 0.0], scale=[100.0, 200.0, 20.0], size=(5, 3)) for side in SIDES}
    other = {"right": feet["right"], "left": feet["left"] + rng.normal(scale=[50.0, 80.0, 10.0], size=(5, 3))}
    a, b = measured_dynamics(model, p, p_ddot, feet), measured_dynamics(model, p, p_ddot, other)
    right, left = list(LEG_JOINTS["right"]), list(LEG_JOINTS["left"])
    assert _close(a.joint_torques[:, UPPER + right], b.joint_torques[:, UPPER + right], rel=1e-12)
    assert np.abs(a.joint_torques[:, left] - b.joint_torques[:, left]).min() > 1e-6  # the changed leg does change
    assert _close(a.residual[:, :2] - b.residual[:, :2], other["left"][:, :2] - feet["left"][:, :2], rel=1e-12)


def test_no_residual_leaves_the_head_rooted_torques_unchanged(model):
    """With the determinate ground reaction as 'measured' (single support), r = 0: both splits give the paper's
    torques (round-off)."""
    _, _, _, p, _, p_ddot = random_state(model, 4, 2)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False)
    md = measured_dynamics(model, p, p_ddot, {"right": sol.ground_reaction})
    assert _close(md.joint_torques, sol.joint_torques)
    assert np.abs(md.residual).max() <= 1e-9 * model.weight


def test_dj1_upper_body_torques_are_top_down(subject, shared_data):
    """DJ1 at t = 1.43 s (landing, double support, plates on both feet).

    Head-rooted (the residual on the head): neck 447, thorax 404, lumbar 338 N m, the figures of the issue. Pelvis-
    rooted: 5.7, 34.5, 41.2 N m, the top-down torques of the head, trunk and arms alone, computed here from their
    segment loads (-(moment about O_j of the loads on the head's side of j)); the residual, (351, -229) N = (0.60,
    -0.39) BW and 297 N m about the lumbar joint, is reported, not folded into a torque.
    """
    data, points, _, plates, schedule, owners = load_trial(subject, shared_data / DJ / "DJ1.trc",
                                                           shared_data / DJ / "DJ1_grf.mot",
                                                           MAPPINGS_DIR / "opencap_subject4.toml")
    p, p_ddot = coordinates_from_points(subject, data.time, points, 10.0)
    from jumper.dynamics.measured import contact_points

    wrenches = foot_wrenches(plates, owners, contact_points(subject, p))
    k = int(np.argmin(np.abs(data.time - 1.43)))
    assert schedule[k] == Support.DOUBLE
    head_rooted, _ = measured_force_dynamics(subject, p, p_ddot, wrenches)
    assert np.allclose(head_rooted[k, :3], [447.0, 404.0, 338.0], atol=0.5)  # the figures, rounded to 1 N m
    md = measured_dynamics(subject, p, p_ddot, wrenches)
    _, _, O, C = fit_configuration(subject, p)
    F, Nz = segment_loads(subject, p_ddot)
    for j in range(3):  # hinge j: the head side is every segment whose path from the head avoids j's child
        above = subject.subtree[j + 1] == 0
        moment = (cross(C[k, above] - O[k, j + 1], F[k, above]) + Nz[k, above]).sum()
        assert md.joint_torques[k, j] == pytest.approx(-moment, abs=1e-9 * (1 + abs(moment)))
    assert np.allclose(md.joint_torques[k, :3], [5.7, 34.5, 41.2], atol=0.05)
    assert np.allclose(md.residual[k], [351.1, -229.3, 296.8], atol=0.05)


def test_residual_on_pelvis_refuses_wrong_shapes(model):
    with pytest.raises(jumper.JumperError, match="residual_on_pelvis: expected"):
        residual_on_pelvis(model, np.zeros((2, 13)), np.zeros((2, 2)), np.zeros((2, 14, 2)))


# --- the recording analysis: double support, torques from the plates ------------------------------------------------


@pytest.fixture(scope="module")
def dj1(subject, shared_data):
    """DJ1 analysed in both torque modes (kinematics, the default; plates)."""
    args = (shared_data / DJ / "DJ1.trc", MAPPINGS_DIR / "opencap_subject4.toml", shared_data / DJ / "DJ1_grf.mot")
    return {mode: analyze_recording(subject, *args, torques_from=mode) for mode in ("kinematics", "plates")}


def test_double_support_solves_both_legs_from_the_plates(dj1):
    """DJ1's 85 double-support frames: support DOUBLE, both feet's plates kept, both legs' muscles solved, the
    contract fields holding the more loaded leg, the torques those of the measured-force mode."""
    sol = dj1["kinematics"].solution
    double = sol.support == Support.DOUBLE
    assert double.sum() == 85
    feet = sol.extra["measured_feet"]
    assert (feet["right"][double, 1] > 20).all() and (feet["left"][double, 1] > 20).all()  # both plates loaded
    for side in SIDES:
        status = sol.extra[f"muscle_status_{side}"][double]
        assert (status == Status.OK).sum() >= 83  # DJ1: one frame infeasible for one leg at the impact
        ok = double & (sol.extra[f"muscle_status_{side}"] == Status.OK)
        arms, forces = (leg_values(sol, side, name)[ok] for name in ("moment_arms", "muscle_forces"))
        made = np.einsum("nkm,nm->nk", arms, forces)
        assert np.abs(made - sol.joint_torques[ok][:, list(LEG_JOINTS[side])]).max() < 1e-6  # torque balance
    leg = sol.extra["muscle_leg"][double]
    more = np.where(feet["right"][double, 1] >= feet["left"][double, 1], Support.RIGHT, Support.LEFT)
    assert np.array_equal(leg, more)
    for side in SIDES:
        rows = np.flatnonzero(double)[leg == Support.of_side(side)]
        assert np.array_equal(sol.muscle_forces[rows], leg_values(sol, side, "muscle_forces")[rows], equal_nan=True)
    either_failed = (sol.extra["muscle_status_right"] != Status.OK) | (sol.extra["muscle_status_left"] != Status.OK)
    assert np.array_equal(sol.status[double] == Status.OK, ~either_failed[double])  # OK only when both legs are
    total = feet["right"][double, :2] + feet["left"][double, :2]
    assert _close(sol.ground_reaction[double, :2], total)  # the plates' total, never zero (never 'flight')
    assert _close(sol.residual[double, :2], sol.extra["kinematic_force"][double] - total)


def test_double_support_without_a_muscle_file_keeps_support_and_plates(shared_data, tmp_path):
    """A URDF from ``jumper model scale`` without --with-muscles: double support stays DOUBLE with the plates'
    reaction and the torques; its status says there is no muscle model (never flight with zero reaction)."""
    model = jumper.load_model(write_urdf(scale_model(60.03, 1.68, "male"), tmp_path / "bare.urdf"))
    assert model.muscles is None
    a = analyze_recording(model, shared_data / DJ / "DJ1.trc", MAPPINGS_DIR / "opencap_subject4.toml",
                          shared_data / DJ / "DJ1_grf.mot")
    sol = a.solution
    double = sol.support == Support.DOUBLE
    assert double.sum() == 85 and (sol.status[double] == Status.NO_MUSCLE_MODEL).all()
    assert (sol.ground_reaction[double, 1] > 2 * 20.0).all() and np.isfinite(sol.joint_torques[double]).all()


def test_torques_from_the_plates_in_single_support(dj1):
    """``torques_from="plates"``: single-support frames too take the measured foot's wrench; their residual is
    the recording's inconsistency (not zero as with the determinate ground reaction)."""
    k, pl = dj1["kinematics"].solution, dj1["plates"].solution
    single = np.isin(pl.support, (Support.RIGHT, Support.LEFT))
    assert single.sum() == 2  # DJ1: two left-foot frames as the rebound leaves the plates
    assert np.abs(k.residual[single]).max() < 1e-6 * k.body_weight  # the paper's mode: residual zero
    assert np.abs(pl.residual[single, :2]).max() > 0.01 * pl.body_weight  # the plates' mode: reported
    assert _close(pl.ground_reaction[single], pl.extra["measured_feet"]["left"][single])
    double = pl.support == Support.DOUBLE
    assert np.array_equal(k.joint_torques[double], pl.joint_torques[double])  # same mode in double support


def test_plates_mode_needs_plates(model, tmp_path, data):
    from jumper.recordings.markers_csv import write_markers_csv

    path = write_markers_csv(tmp_path / "m.csv", data["t"], data["points"], comment="SYNTHETIC test")
    with pytest.raises(jumper.JumperError, match="need a force file"):
        analyze_recording(model, path, torques_from="plates")
    with pytest.raises(jumper.JumperError, match="torques_from must be one of"):
        analyze_recording(model, path, torques_from="both")


# --- OpenSim's inverse dynamics, the same model rooted at the pelvis ------------------------------------------------


def _pelvis_rooted_opensim(osim, model):
    """The jumper in OpenSim with the pelvis as root (PlanarJoint ground -> lower_trunk, coordinates rz, tx, ty).

    Neck, thorax and lumbar are reversed (parent and child swapped: child frame at the old parent's hinge
    location, angle -phi, generalized force -tau); every other hinge as :func:`jumper.export.opensim_model.
    build_opensim_model` builds it.
    """
    om = osim.Model()
    om.setGravity(osim.Vec3(0, -9.81, 0))
    bodies = []
    for i, name in enumerate(model.segment_names):
        J = float(model.inertias[i])
        body = osim.Body(name, float(model.masses[i]), osim.Vec3(*(float(c) for c in model.com_xy[i]), 0),
                         osim.Inertia(J, J, J))
        om.addBody(body)
        bodies.append(body)
    zero = osim.Vec3(0, 0, 0)
    root = osim.PlanarJoint("root", om.getGround(), zero, zero, bodies[PELVIS], zero, zero)
    for k, suffix in enumerate(("rz", "tx", "ty")):
        root.upd_coordinates(k).setName(f"pelvis_{suffix}")
    om.addJoint(root)
    for i in range(1, len(bodies)):
        name, at = model.joint_names[i - 1], osim.Vec3(*(float(c) for c in model.joint_xy[i]), 0)
        parent = bodies[model.parent[i]]
        if i <= PELVIS:
            joint = osim.PinJoint(name, bodies[i], zero, zero, parent, at, zero)
        else:
            joint = osim.PinJoint(name, parent, at, zero, bodies[i], zero, zero)
        joint.upd_coordinates(0).setName(f"{name}_angle")
        joint.upd_coordinates(0).setRangeMin(-2 * np.pi)
        joint.upd_coordinates(0).setRangeMax(2 * np.pi)
        om.addJoint(joint)
    return om


def _opensim_id(model, t, q, v, a, loads, work: Path):
    """OpenSim's InverseDynamicsSolver on the pelvis-rooted model with ``loads`` as ExternalForces read from a file.

    loads : {name: (body, (N, 2) force [N], (N, 2) point [m], (N,) moment [N m])} in ground axes.
    Returns (torques (N, 13) paper order, +Z, parent on child; root (N, 3): force x, y [N], moment about the
    pelvis origin, the lumbar joint [N m]).
    """
    from jumper.export.biorbd_model import from_pinocchio_order
    from jumper.export.opensim_loader import import_opensim
    from jumper.model.kinematics import point_kinematics
    from jumper.recordings.writers import write_storage

    osim = import_opensim()
    n = len(t)
    names, columns = ["time"], [t]
    zeros = np.zeros(n)
    for key, (_, F, X, M) in loads.items():
        for label, c in zip(("vx", "vy", "vz", "px", "py", "pz", "mx", "my", "mz"),
                            (F[:, 0], F[:, 1], zeros, X[:, 0], X[:, 1], zeros, zeros, zeros, M), strict=True):
            names.append(f"{key}_{label}")
            columns.append(c)
    path = write_storage(work / "loads.mot", names, columns, name="loads", number="%.17g")
    om = _pelvis_rooted_opensim(osim, model)
    storage = osim.Storage(str(path))
    for key, (body, *_) in loads.items():
        ef = osim.ExternalForce()
        ef.setName(key)
        ef.set_applied_to_body(body)
        ef.set_force_expressed_in_body("ground")
        ef.set_point_expressed_in_body("ground")
        ef.set_force_identifier(f"{key}_v")
        ef.set_point_identifier(f"{key}_p")
        ef.set_torque_identifier(f"{key}_m")
        ef.setDataSource(storage)
        om.addForce(ef)
    state = om.initSystem()
    solver = osim.InverseDynamicsSolver(om)
    coords = om.getCoordinateSet()
    order = ["pelvis_rz", "pelvis_tx", "pelvis_ty"] + [f"{j}_angle" for j in model.joint_names]
    slots = []
    for name in order:  # each coordinate's mobility slot, by a unit-speed probe
        before = np.array([state.getU().get(i) for i in range(state.getNU())])
        coords.get(name).setSpeedValue(state, 1.0)
        after = np.array([state.getU().get(i) for i in range(state.getNU())])
        coords.get(name).setSpeedValue(state, 0.0)
        slots.append(int(np.argmax(np.abs(after - before))))
    qp, vp, ap = (from_pinocchio_order(model, x) for x in (q, v, a))
    X, V, A = point_kinematics(model, q, v, a, PELVIS, np.zeros(2))  # the pelvis origin: the lumbar joint
    sign = np.where(np.arange(13) < PELVIS, -1.0, 1.0)  # the reversed hinges
    tau, root = np.empty((n, 13)), np.empty((n, 3))
    for k in range(n):
        values = [np.r_[x[k, 2] + x[k, 3 : 3 + PELVIS].sum(), y[k], sign * x[k, 3:]]
                  for x, y in ((qp, X), (vp, V), (ap, A))]
        state.setTime(float(t[k]))
        for j, name in enumerate(order):
            coords.get(name).setValue(state, float(values[0][j]), False)
        for j, name in enumerate(order):
            coords.get(name).setSpeedValue(state, float(values[1][j]))
        om.realizeVelocity(state)
        udot = osim.Vector(len(order), 0.0)
        for j, slot in enumerate(slots):
            udot.set(slot, float(values[2][j]))
        out = solver.solve(state, udot)
        g = np.array([out.get(slot) for slot in slots])
        tau[k], root[k] = sign * g[3:], g[[1, 2, 0]]
    return tau, root


@pytest.mark.skipif(not HAVE_OPENSIM, reason="opensim is not installed (pip install 'jumper[peers]')")
def test_opensim_pelvis_rooted_id_agrees_on_random_states(model, tmp_path):
    """Random states, random wrenches on both feet given at P: OpenSim's torques and pelvis residuals = ours.

    OpenSim reads the loads from a file as ExternalForces (interpolated by splines that pass through the
    samples, evaluated at the sample times): agreement to round-off, far inside the 1 N m asked for.
    """
    rng = np.random.default_rng(7)
    n = 6
    q, v, a, p, _, p_ddot = random_state(model, n, 7)
    feet = {side: rng.normal(loc=[0.0, 600.0, 0.0], scale=[150.0, 300.0, 20.0], size=(n, 3)) for side in SIDES}
    _, _, O, _ = fit_configuration(model, p)
    theta = segment_angles(model, q)
    P = {side: GroundContact(model).point(side, O, theta) for side in SIDES}
    loads = {side: (f"{side}_foot", feet[side][:, :2], P[side], feet[side][:, 2]) for side in SIDES}
    tau, root = _opensim_id(model, np.arange(n) * 0.01, q, v, a, loads, tmp_path)
    md = measured_dynamics(model, p, p_ddot, feet)
    assert _close(tau, md.joint_torques) and _close(root, md.residual)


@pytest.mark.skipif(not HAVE_OPENSIM, reason="opensim is not installed (pip install 'jumper[peers]')")
def test_opensim_id_agrees_on_dj1_with_its_plates(subject, shared_data, tmp_path):
    """DJ1's fitted motion and its two plates (each force at its COP with its free moment, on the foot it
    carries): OpenSim's inverse dynamics of the pelvis-rooted model = our measured-force mode, every frame.

    The same (q, v, a) go to both (v, a by central differences of the fitted q; p_ddot the rigid motion's, so that
    both integrate the same accelerations); our side reduces each plate to the foot's P, OpenSim applies it at the
    COP. Measured: 1e-9 N m; asked: 1 N m.
    """
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration

    data, points, _, plates, schedule, owners = load_trial(subject, shared_data / DJ / "DJ1.trc",
                                                           shared_data / DJ / "DJ1_grf.mot",
                                                           MAPPINGS_DIR / "opencap_subject4.toml")
    t = data.time
    p0, _ = coordinates_from_points(subject, t, points, 10.0)
    q, _, _, _ = fit_configuration(subject, p0)
    q = np.column_stack((q[:, :2], np.unwrap(q[:, 2:], axis=0)))
    v = np.gradient(q, t, axis=0)
    a = np.gradient(v, t, axis=0)
    p = p_from_q(subject, q)
    _, p_ddot = rigid_velocity_acceleration(subject, q, v, a)
    from jumper.dynamics.measured import contact_points

    wrenches = foot_wrenches(plates, owners, contact_points(subject, p))
    loads = {}
    for plate, owner in zip(plates, owners, strict=True):
        sides = set(owner[owner != ""])
        if not sides:
            continue  # plate 3: never loaded
        assert len(sides) == 1  # DJ1: plate 1 carries the right foot, plate 2 the left (data README)
        on = (owner != "")[:, None]
        loads[f"plate{plate['name']}"] = (f"{sides.pop()}_foot", np.where(on, plate["force"], 0.0), plate["cop"],
                                          np.where(on[:, 0], plate["moment"], 0.0))
    tau, root = _opensim_id(subject, t, q, v, a, loads, tmp_path)
    md = measured_dynamics(subject, p, p_ddot, wrenches)
    assert np.abs(tau - md.joint_torques).max() < 1.0  # the target [N m]
    assert _close(tau, md.joint_torques, rel=1e-8) and _close(root, md.residual, rel=1e-8)  # in fact round-off
    assert (schedule == Support.DOUBLE).sum() == 85 and np.abs(md.residual[:, :2]).max() > 100  # a real residual
