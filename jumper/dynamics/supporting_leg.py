"""The muscle analysis of one supporting leg: paths, static optimization (Eqs. 18-19), joint reactions (Eq. 20)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jumper.dynamics.joint_reactions import leg_joint_reactions
from jumper.dynamics.muscle_paths import MuscleGeometry, join_geometries, leg_muscle_geometry
from jumper.dynamics.static_optimization import StaticOptimizationResult, static_optimization
from jumper.model.vocabulary import Status


@dataclass
class LegAnalysis:
    """Muscle geometry, static-optimization result, muscle forces (N, 9) [N] and joint reactions (N, 6) [N]."""

    geometry: MuscleGeometry
    optimization: StaticOptimizationResult
    forces: np.ndarray
    reactions: np.ndarray


def analyze_leg(model, side, O, theta, torques, F_seg, ground_force, criterion="cubic", wrapping="always",
                reserve_weight=None, blocks=None) -> LegAnalysis:
    """Distribute the leg's hip, knee, ankle ``torques`` (N, 3) into muscle forces and compute the reactions.

    Reactions are NaN in frames whose optimization status is not ``Status.OK`` (flagged, never filled in).
    ``model`` carries the muscle set, ``side`` is "right" or "left", ``torques`` (N, 3) are tau'' [N m];
    ``criterion``, ``wrapping`` and ``reserve_weight`` are those of
    :func:`jumper.dynamics.static_optimization.static_optimization` and
    :func:`jumper.dynamics.muscle_paths.leg_muscle_geometry`.

    Parameters
    ----------
    O, theta : (N, 14, 2) joint positions [m], (N, 14) segment angles [rad]
    F_seg : (N, 14, 2) inertial-minus-gravity segment forces [N]
    ground_force : (N, 2) ground force on the ``side`` foot [N]
    blocks : list of (start, stop), optional
        Consecutive blocks of frames covering 0..N for the paths and the reactions (kept in cache; the frames are
        independent, so the result is that of one pass); the static optimization takes all frames at once (its
        warm starts run along the whole series).
    """
    ms = model.muscles
    blocks = blocks or [(0, len(O))]
    parts = [leg_muscle_geometry(model, O[a:b], theta[a:b], side, wrapping, first_frame=a) for a, b in blocks]
    geo = join_geometries(parts)
    so = static_optimization(geo.moment_arms, torques, ms.areas, ms.stress_min, ms.stress_max, criterion,
                             reserve_weight)
    forces = so.sigma * ms.areas
    pulls = np.nan_to_num(forces)
    per_block = [leg_joint_reactions(model, side, F_seg[a:b], ground_force[a:b], part.segment_forces(pulls[a:b]))
                 for part, (a, b) in zip(parts, blocks, strict=True)]
    reactions = per_block[0] if len(per_block) == 1 else np.concatenate(per_block)
    reactions[so.status != Status.OK] = np.nan
    return LegAnalysis(geo, so, forces, reactions)
