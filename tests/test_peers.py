"""Cross-validation with biorbd and OpenSim 4.6 (extra 'peers'): same model, same states, same answers."""

import importlib.util
import os

import numpy as np
import pytest
from conftest import random_state

import jumper
from jumper.dynamics import determinate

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
    from jumper.pipeline import support_codes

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
