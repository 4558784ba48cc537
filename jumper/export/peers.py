"""Side-by-side runs: our determinate solution against biorbd's and OpenSim's inverse dynamics, same frames."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from jumper.dynamics import determinate
from jumper.export.biorbd_model import from_pinocchio_order, write_biomod


def peer_generalized_forces(model, q, v, a, tmp_dir) -> dict:
    """Generalized forces (N, 16, paper order) from biorbd and OpenSim, and their µs/frame."""
    import biorbd

    from jumper.export.opensim_model import OpenSimID

    qb, vb, ab = (from_pinocchio_order(model, x) for x in (q, v, a))
    bm = biorbd.Model(str(write_biomod(model, f"{tmp_dir}/jumper.bioMod")))
    out: dict[str, Any] = {}
    t0 = time.perf_counter()
    out["biorbd"] = np.array([bm.InverseDynamics(qb[k], vb[k], ab[k]).to_array() for k in range(len(q))])
    out["biorbd_us"] = (time.perf_counter() - t0) / len(q) * 1e6
    osid = OpenSimID(model)
    t0 = time.perf_counter()
    out["opensim"] = np.array([osid.generalized_forces(qb[k], vb[k], ab[k]) for k in range(len(q))])
    out["opensim_us"] = (time.perf_counter() - t0) / len(q) * 1e6
    return out


def ground_reaction_from_root(model, Q, p, codes) -> tuple[np.ndarray, np.ndarray]:
    """Transform a peer's root generalized forces to P (lambda_r) and its hinge torques: our Eq. 15 split."""
    from jumper.model.kinematics import joint_and_com_positions, q_from_p, segment_angles

    q, _ = q_from_p(model, p)
    theta = segment_angles(model, q)
    O, _ = joint_and_com_positions(model, q[:, :2], theta)
    lam, tau, _, _ = determinate.solve_support(model, np.asarray(Q), O, theta, codes)
    return lam, tau
