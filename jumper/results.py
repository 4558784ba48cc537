"""The result of an inverse-dynamics run: arrays per frame, statuses, and checks it can run on itself."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from jumper.model.loading import GRAVITY
from jumper.recordings.writers import write_rows, write_storage


@dataclass
class InverseDynamicsSolution:
    """Everything computed for N frames (design section 3). SI units; torques about +Z, parent on child.

    Attributes
    ----------
    support : (N,) str, "flight" | "right" | "left"
    ground_reaction : (N, 3) R_x, R_y [N], M_P [N m] on the supporting foot at P (zero in flight)
    residual : (N, 3) external wrench at T the motion would still need: force [N], moment about T [N m]
    joint_torques : (N, 13) [N m], ``joint_names`` order
    muscle_forces : (N, 9) [N] m1..m9 of the supporting leg (NaN in flight or without muscles)
    moment_arms : (N, 3, 9) [m] supporting hip, knee, ankle (+Z); ``moment_arms @ F`` = supporting-leg torques
    joint_reactions : (N, 6) [N] supporting hip x, y, knee x, y, ankle x, y, muscles included (force of the
        proximal on the distal segment)
    status : (N,) object array of str, per-frame status: "ok", "flight", or why the muscle problem failed
        (object, not fixed-width text: a longer status written later is never truncated, and 10^6 frames cost
        8 MB of pointers to a handful of shared strings)
    """

    model: Any
    support: np.ndarray
    ground_reaction: np.ndarray
    residual: np.ndarray
    joint_torques: np.ndarray
    muscle_forces: np.ndarray
    moment_arms: np.ndarray
    joint_reactions: np.ndarray
    status: np.ndarray
    contact_point: np.ndarray
    q: np.ndarray
    constraint_violation: np.ndarray
    time: np.ndarray | None = None
    rigid_reactions: np.ndarray | None = None
    muscle_stresses: np.ndarray | None = None
    reserve_torques: np.ndarray | None = None
    optimality: np.ndarray | None = None
    formulation: str = "projected"
    synthetic: bool = False
    extra: dict = field(default_factory=dict)

    def take(self, rows) -> InverseDynamicsSolution:
        """Restrict the solution to ``rows`` (a mask or indices): every per-frame array is sliced, extras too."""
        from dataclasses import fields, replace

        sliced = {f.name: getattr(self, f.name)[rows] for f in fields(self)
                  if isinstance(getattr(self, f.name), np.ndarray)}
        sliced["extra"] = {k: v[rows] for k, v in self.extra.items()}
        return replace(self, **sliced)

    def configuration(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions O (N, 14, 2) [m] and segment angles theta (N, 14) [rad] of the solved configuration ``q``.

        Recomputed from ``q`` (equal to the solver's to round-off, ~1e-15 m) rather than stored: that keeps the
        solution at ~0.8 KB per frame.
        """
        from jumper.model.kinematics import joint_and_com_positions, segment_angles

        theta = segment_angles(self.model, self.q)
        O, _ = joint_and_com_positions(self.model, self.q[:, :2], theta)
        return O, theta

    @property
    def n_frames(self) -> int:
        """Number of frames N."""
        return len(self.support)

    @property
    def body_weight(self) -> float:
        """G = m g [N]."""
        return self.model.mass * GRAVITY

    def ground_reaction_bw(self) -> np.ndarray:
        """R_x, R_y in body weights (N, 2)."""
        return self.ground_reaction[:, :2] / self.body_weight

    def joint_reactions_bw(self) -> np.ndarray:
        """Supporting-leg joint reactions in body weights (N, 6)."""
        return self.joint_reactions / self.body_weight

    def muscle_forces_bw(self) -> np.ndarray:
        """Muscle forces in body weights (N, 9)."""
        return self.muscle_forces / self.body_weight

    def torque_balance_error(self) -> np.ndarray:
        """|moment_arms @ F + reserve - tau''| per frame (N,) [N m]; NaN where no muscle solution exists."""
        from jumper.model.names import LEG_JOINTS

        err = np.full(self.n_frames, np.nan)
        for side in ("right", "left"):
            rows = np.flatnonzero(self.support == side)
            if rows.size == 0:
                continue
            tau = self.joint_torques[rows][:, list(LEG_JOINTS[side])]
            made = np.einsum("nkm,nm->nk", self.moment_arms[rows], self.muscle_forces[rows])
            if self.reserve_torques is not None:
                made = made + np.nan_to_num(self.reserve_torques[rows])
            err[rows] = np.abs(made - tau).max(axis=1)
        return err

    def check(self, tolerance: float = 1e-6) -> dict:
        """Self-checks: the base residual in contact frames [N, N m] and the muscle torque balance [N m].

        Returns a dict of the largest values; raises nothing. ``ok`` is True when both are below ``tolerance``
        times the body weight (times 1 m for moments).
        """
        contact = self.support != "flight"
        base = float(np.abs(self.residual[contact]).max()) if contact.any() else 0.0
        bal = self.torque_balance_error()
        balance = float(np.nanmax(bal)) if np.isfinite(bal).any() else 0.0
        limit = tolerance * self.body_weight
        return {"contact_base_residual": base, "muscle_torque_balance": balance,
                "ok": base <= limit and balance <= limit}

    def columns(self) -> dict[str, np.ndarray]:
        """Flat table of the results: name -> (N,) array, the layout of ``results.csv``."""
        from jumper.model.names import JOINT_NAMES

        cols: dict[str, np.ndarray] = {}
        cols["time"] = self.time if self.time is not None else np.arange(self.n_frames, dtype=float)
        cols["support"] = self.support
        cols["status"] = self.status
        cols["ground_reaction_x"] = self.ground_reaction[:, 0]
        cols["ground_reaction_y"] = self.ground_reaction[:, 1]
        cols["ground_reaction_moment"] = self.ground_reaction[:, 2]
        for k, name in enumerate(("x", "y", "moment")):
            cols[f"residual_{name}"] = self.residual[:, k]
        for j, name in enumerate(JOINT_NAMES):
            cols[f"{name}_torque"] = self.joint_torques[:, j]
        keys = getattr(self.model.muscles, "keys", tuple(f"m{k + 1}" for k in range(9)))
        for k, key in enumerate(keys):
            cols[f"{key}_force"] = self.muscle_forces[:, k]
        for k, name in enumerate(("hip_x", "hip_y", "knee_x", "knee_y", "ankle_x", "ankle_y")):
            cols[f"support_{name}_reaction"] = self.joint_reactions[:, k]
        if self.reserve_torques is not None:  # +Z, like the joint torques; only with reserve_weight
            for k, joint in enumerate(("hip", "knee", "ankle")):
                cols[f"support_{joint}_reserve_torque"] = self.reserve_torques[:, k]
        return cols

    def to_sto(self, path: str | Path) -> Path:
        """Write ``columns()`` as an OpenSim storage file (.sto, version 1, tab-separated; text columns coded).

        ``support`` is written as 0 flight, 1 right, 2 left and ``status`` as 1 when "ok" or "flight", else 0.
        """
        from jumper.pipeline import support_codes

        path = Path(path)
        cols = dict(self.columns())
        cols["support"] = support_codes(self.support, self.n_frames).astype(float)
        cols["status"] = np.isin(self.status, ("ok", "flight")).astype(float)
        comment = "SYNTHETIC motion (jumper.synthesis), not a measurement" if self.synthetic else None
        return write_storage(path, list(cols), list(cols.values()), comment=comment)

    def to_csv(self, path: str | Path) -> Path:
        """Write ``columns()`` to a CSV file (SI units; a first comment line says when the input is synthetic)."""
        path = Path(path)
        cols = self.columns()
        names = list(cols)
        with path.open("w", newline="", encoding="utf-8") as fh:
            if self.synthetic:
                fh.write("# SYNTHETIC motion (jumper.synthesis), not a measurement\n")
            fh.write(",".join(names) + "\n")
            write_rows(fh, [cols[n] for n in names], ",")
        return path
