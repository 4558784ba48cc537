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
