"""Figures of the paper's panels (Blajer 2013 Figs. 8-10); matplotlib with the Agg backend, files only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from jumper.model.names import LEG_JOINTS

# anatomical sign per +Z hinge torque: hip extension = -tau_hip, knee extension = +tau_knee,
# ankle plantar flexion = -tau_ankle (the subject faces +X; +Z points to the right of the subject)
ANATOMICAL = (("hip extension", -1.0), ("knee extension", 1.0), ("ankle plantar flexion", -1.0))


def supporting_torques(sol) -> np.ndarray:
    """Supporting-leg torques (N, 3) with anatomical signs (extension / plantar flexion positive) [N m]."""
    out = np.full((sol.n_frames, 3), np.nan)
    for side in ("right", "left"):
        rows = sol.support == side
        for k, j in enumerate(LEG_JOINTS[side]):
            out[rows, k] = ANATOMICAL[k][1] * sol.joint_torques[rows, j]
    return out


def phase_panels(sol, path, title: str, truth=None, synthetic: bool = False):
    """Ground reaction, supporting-leg torques, vastus/soleus/gluteus forces and joint reactions vs time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = sol.time
    G = sol.body_weight
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    ax[0, 0].plot(t, sol.ground_reaction[:, 1] / G, label="R_y computed")
    ax[0, 0].plot(t, sol.ground_reaction[:, 0] / G, label="R_x computed")
    if truth is not None:
        ax[0, 0].plot(t, truth[:, 1] / G, "k--", lw=0.8, label="R_y true")
        ax[0, 0].plot(t, truth[:, 0] / G, "k:", lw=0.8, label="R_x true")
    ax[0, 0].set_ylabel("R / G")
    tau = supporting_torques(sol)
    for k, (name, sign) in enumerate(ANATOMICAL):
        line = ax[0, 1].plot(t, tau[:, k], label=name)[0]
        if sol.reserve_torques is not None and np.abs(np.nan_to_num(sol.reserve_torques[:, k])).max() > 1.0:
            ax[0, 1].plot(t, sign * sol.reserve_torques[:, k], ":", color=line.get_color(), label=f"{name} reserve")
    ax[0, 1].set_ylabel("torque [N m]")
    keys = sol.model.muscles.keys if sol.model.muscles is not None else ()
    for key, name in (("m2", "vastus"), ("m5", "soleus"), ("m9", "gluteus")):
        if key in keys:
            ax[1, 0].plot(t, sol.muscle_forces[:, keys.index(key)] / G, label=f"{key} {name}")
    ax[1, 0].set_ylabel("F / G")
    for k, joint in enumerate(("hip", "knee", "ankle")):
        ax[1, 1].plot(t, sol.joint_reactions[:, 2 * k] / G, label=f"{joint} x")
        ax[1, 1].plot(t, sol.joint_reactions[:, 2 * k + 1] / G, "--", label=f"{joint} y")
    ax[1, 1].set_ylabel("joint reaction / G")
    bad = (sol.status != "ok") & (sol.status != "flight")
    for a in ax.ravel():
        for k in np.flatnonzero(bad).tolist():
            a.axvspan(t[k] - 0.005, t[k] + 0.005, color="red", alpha=0.15, lw=0)
        contact = sol.support != "flight"
        a.fill_between(t, 0, 1, where=contact, transform=a.get_xaxis_transform(), color="0.9", zorder=0)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("time [s]")
    label = "SYNTHETIC motion - " if synthetic else ""
    fig.suptitle(f"{label}{title} (grey: support; red: frames flagged by the muscle optimization)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
