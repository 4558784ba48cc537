"""The triple-jump analysis end to end on the SYNTHETIC jump: markers -> filter -> dynamics -> outputs per phase."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from jumper.errors import JumperError

PHASES = {"hop": ("TD1", "TO1", 1), "step": ("TD2", "TO2", 2), "jump": ("TD3", "TO3", 3)}
PAPER = {  # Blajer et al. (2013) Sect. 4.4; design section 5
    "hop": {"vertical_bw": 3.54, "resultant_bw": 3.55, "contact_s": 0.18},
    "step": {"vertical_bw": 4.62, "resultant_bw": 4.68, "contact_s": 0.21},
    "jump": {"vertical_bw": 5.14, "resultant_bw": 5.23, "contact_s": 0.18, "knee_reaction_bw": 18.0},
}
MARGIN = 0.10  # s of flight kept before and after each contact


def synthesize(model, rate=100.0, noise_mm=0.0, seed=0):
    """Build and sample the synthetic triple jump: dict with t, q, v, a, support, points, truth, events."""
    from jumper.synthesis.triple_jump import build_triple_jump, sample
    from jumper.synthesis.truth import ground_truth, synthetic_markers

    if not (20.0 <= rate <= 2000.0):
        raise JumperError(f"rate {rate!r} Hz is outside 20-2000 Hz")
    if noise_mm < 0:
        raise JumperError(f"marker noise must be >= 0 mm, got {noise_mm!r}")
    motion = build_triple_jump(model)
    t, q, v, a, support = sample(motion, model, rate)
    lam, tau = ground_truth(model, q, v, a, support)
    return {"t": t, "q": q, "v": v, "a": a, "support": support, "points": synthetic_markers(model, q, noise_mm, seed),
            "truth_ground_reaction": lam, "truth_torques": tau, "events": motion.events, "motion": motion}


def analyze_synthetic(model, data, cutoff=10.0, **options):
    """Analyze the synthetic markers with the known support schedule."""
    from jumper.analysis import analyze_points

    return analyze_points(model, data["t"], data["points"], data["support"], cutoff=cutoff, synthetic=True, **options)


def phase_window(data, name):
    """Frame mask of a phase: its contact and MARGIN seconds of flight on each side."""
    if name not in PHASES:
        raise JumperError(f"unknown phase {name!r} (expected one of {', '.join(PHASES)})")
    td, to, _ = PHASES[name]
    ev, t = data["events"], data["t"]
    return (t >= ev[td] - MARGIN) & (t <= ev[to] + MARGIN)  # phase 1 starts at touch-down: no approach flight


def _peak(x) -> float:
    """Largest finite value, NaN if there is none (no warning)."""
    x = np.asarray(x, dtype=float)
    return float(np.max(x[np.isfinite(x)])) if np.isfinite(x).any() else float("nan")


def summarize(sol, data, name):
    """Our peaks beside the paper's for one phase (body weights, seconds)."""
    td, to, _ = PHASES[name]
    ev, t = data["events"], data["t"]
    contact = (t >= ev[td]) & (t < ev[to])
    G = sol.body_weight
    R = sol.ground_reaction[contact, :2] / G
    truth = data["truth_ground_reaction"][contact, :2] / G
    keys = sol.model.muscles.keys
    knee = np.linalg.norm(sol.joint_reactions[contact, 2:4], axis=1) / G
    hip = np.linalg.norm(sol.joint_reactions[contact, 0:2], axis=1) / G
    ankle = np.linalg.norm(sol.joint_reactions[contact, 4:6], axis=1) / G
    out = {
        "phase": name,
        "contact_s": float(ev[to] - ev[td]),
        "peak_vertical_bw": float(R[:, 1].max()),
        "peak_resultant_bw": float(np.linalg.norm(R, axis=1).max()),
        "peak_horizontal_bw": float(np.abs(R[:, 0]).max()),
        "true_peak_vertical_bw": float(truth[:, 1].max()),
        "peak_vastus_bw": _peak(sol.muscle_forces[contact, keys.index("m2")]) / G,
        "peak_soleus_bw": _peak(sol.muscle_forces[contact, keys.index("m5")]) / G,
        "peak_gluteus_bw": _peak(sol.muscle_forces[contact, keys.index("m9")]) / G,
        "peak_hip_reaction_bw": _peak(hip),
        "peak_knee_reaction_bw": _peak(knee),
        "peak_ankle_reaction_bw": _peak(ankle),
        "flagged_frames": int(np.sum(~np.isin(sol.status[contact], ["ok"]))),
        "paper": PAPER[name],
    }
    if sol.reserve_torques is not None:  # how much torque the nine muscles could not give [N m], +Z
        rho = np.nan_to_num(sol.reserve_torques[contact])
        out["peak_reserve_nm"] = [float(x) for x in np.abs(rho).max(axis=0)] if len(rho) else [0.0, 0.0, 0.0]
        out["reserve_frames"] = int((np.abs(rho).max(axis=1) > 1.0).sum()) if len(rho) else 0
    return out


def write_phase(sol, data, name, out_dir: Path):
    """results.csv, panels.png and summary.json of one phase into ``out_dir``."""
    from jumper.plots import phase_panels

    out_dir.mkdir(parents=True, exist_ok=True)
    mask = phase_window(data, name)
    part = sol.take(mask)
    part.to_csv(out_dir / "results.csv")
    phase_panels(part, out_dir / "panels.png", f"phase {PHASES[name][2]} ({name})",
                 truth=data["truth_ground_reaction"][mask], synthetic=True)
    summary = summarize(sol, data, name)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return summary


def summary_table(summaries) -> str:
    """Markdown table: our peaks beside the paper's."""
    lines = ["SYNTHETIC triple jump of the paper's subject (jumper.synthesis) - not a measurement.", "",
             "| phase | contact [s] (paper) | peak R_y [BW] (paper) | peak R [BW] (paper) | peak R_x [BW] (paper 1-1.5) |"
             " vastus / soleus / gluteus [BW] | hip / knee / ankle reaction [BW] | flagged frames |",
             "|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        p = s["paper"]
        knee_paper = f" (paper ~{p['knee_reaction_bw']:.0f})" if "knee_reaction_bw" in p else ""
        lines.append(
            f"| {s['phase']} | {s['contact_s']:.2f} ({p['contact_s']:.2f}) | {s['peak_vertical_bw']:.2f} "
            f"({p['vertical_bw']:.2f}) | {s['peak_resultant_bw']:.2f} ({p['resultant_bw']:.2f}) | "
            f"{s['peak_horizontal_bw']:.2f} | {s['peak_vastus_bw']:.2f} / {s['peak_soleus_bw']:.2f} / "
            f"{s['peak_gluteus_bw']:.2f} | {s['peak_hip_reaction_bw']:.1f} / {s['peak_knee_reaction_bw']:.1f}"
            f"{knee_paper} / {s['peak_ankle_reaction_bw']:.1f} | {s['flagged_frames']} |")
    reserved = [s for s in summaries if "peak_reserve_nm" in s]
    if reserved:
        lines += ["", "Reserve torques (static optimization with penalized reserves; what the nine muscles could not "
                  "give):", ""]
        lines += [f"- {s['phase']}: peak hip / knee / ankle {' / '.join(f'{x:.0f}' for x in s['peak_reserve_nm'])} N m; "
                  f"{s['reserve_frames']} contact frames above 1 N m" for s in reserved]
    return "\n".join(lines) + "\n"


def run(out_dir, phases=("hop", "step", "jump"), rate=100.0, noise_mm=0.0, seed=0, cutoff=10.0, model=None,
        reserve_weight=None):
    """Synthesize, write the marker file, analyze, and write every phase's outputs; returns the summaries.

    ``reserve_weight``: penalty c of reserve torques in the static optimization (cost sum sigma^3 [MPa^3] +
    c sum rho^2 [N m]^2). 0.1 keeps reserves below 0.02 N m where the muscles suffice; weights of 1 or more leave
    frames with large reserves "not converged" (flagged) within the Newton iteration limit. None (default) flags
    the frames the muscles cannot carry instead.
    """
    import jumper
    from jumper.recordings.markers_csv import write_markers_csv

    model = jumper.load_model() if model is None else model
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data = synthesize(model, rate, noise_mm, seed)
    write_markers_csv(out / "markers.csv", data["t"], data["points"], data["support"],
                      comment=f"SYNTHETIC triple jump (jumper.synthesis), {rate:g} Hz, noise {noise_mm:g} mm")
    sol = analyze_synthetic(model, data, cutoff, reserve_weight=reserve_weight)
    sol.to_csv(out / "results.csv")
    sol.to_sto(out / "results.sto")
    summaries = [write_phase(sol, data, name, out / name) for name in phases]
    write_playback(model, sol, out / "playback.npz")
    from jumper.synthesis.ranges import range_violations

    violations = range_violations(model, data["q"], data["t"])
    ranges = ["", "Joint angles of the synthetic motion outside the anatomical ranges (jumper.synthesis.ranges):", ""]
    ranges += [f"- {line}" for line in violations] or ["- none"]
    from jumper.synthesis.contact_checks import contact_report

    feet = contact_report(model, data["q"], data["support"], data["truth_ground_reaction"], data["t"])
    ranges += ["", "Contact geometry of the synthetic motion (jumper.synthesis.contact_checks: heel below the runway, "
               "P sliding, centre of pressure off the foot):", ""]
    ranges += [f"- {line}" for line in feet] or ["- none"]
    (out / "summary.md").write_text(summary_table(summaries) + "\n".join(ranges) + "\n", encoding="utf-8")
    return summaries, sol, data


def write_playback(model, sol, path):
    """Arrays the meshcat viewer needs (``jumper view``): positions, angles, forces, points of application."""
    from jumper.model.names import LEG_JOINTS
    from jumper.recordings.base_points import distal_points

    O, theta = sol.configuration()
    points = np.full((sol.n_frames, 3, 2), np.nan)
    for side in ("right", "left"):
        rows = sol.support == side
        for k, j in enumerate(LEG_JOINTS[side]):
            points[rows, k] = O[rows, j + 1]
    lengths = np.linalg.norm(distal_points(model), axis=1)
    np.savez_compressed(path, time=sol.time, joint_positions=O, theta=theta, ground_reaction=sol.ground_reaction,
                        contact_point=sol.contact_point, joint_reactions=sol.joint_reactions, reaction_points=points,
                        body_weight=sol.body_weight, segment_lengths=lengths, synthetic=sol.synthetic,
                        support=sol.support)
    return path
