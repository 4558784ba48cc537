"""Files of the synthetic triple-jump run: markers, results, per-phase panels and summaries, summary.md, playback."""

from __future__ import annotations

import json
from pathlib import Path

from jumper.model.vocabulary import Support, labels
from jumper.output.coordinates import write_coordinates_mot
from jumper.output.panels import phase_panels
from jumper.output.playback import FILE_NAME, write_playback
from jumper.output.tables import write_results_csv, write_results_tables
from jumper.recordings.markers_csv import write_markers_csv
from jumper.recordings.writers import write_text
from jumper.synthesis.run import PHASES, TripleJumpRun, phase_window


def write_phase(run: TripleJumpRun, name: str, out_dir) -> Path:
    """results.csv, panels.png and summary.json of one phase into ``out_dir``.

    Parameters
    ----------
    run : TripleJumpRun
        From :func:`jumper.synthesis.run.run_triple_jump`.
    name : str
        "hop", "step" or "jump" (one of ``run.phases``).
    out_dir : path
        The phase's folder (made if absent).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    mask = phase_window(run.data, name)
    part = run.solution.take(mask)
    write_results_csv(part, out_dir / "results.csv")
    phase_panels(part, out_dir / "panels.png", f"phase {PHASES[name][2]} ({name})",
                 truth=run.data["truth_ground_reaction"][mask], synthetic=True, subphase=run.data["subphase"][mask])
    summary = run.summaries[run.phases.index(name)]
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    return out_dir


def summary_table(summaries, cutoff: float = 10.0) -> str:
    """Markdown table: our peaks beside the paper's.

    Parameters
    ----------
    summaries : list of dict
        :func:`jumper.synthesis.run.summarize` of each phase.
    cutoff : float
        The Butterworth cut-off [Hz] of the analysis summarized (the paper's 10 Hz by default).
    """
    which = "the paper's 10 Hz cut-off" if cutoff == 10.0 else f"a {cutoff:g} Hz cut-off (the paper's: 10 Hz)"
    lines = ["SYNTHETIC triple jump of the paper's subject (jumper.synthesis, a committed predictive simulation) - not "
             f"a measurement. Peaks: the analysis of the markers at {which}, the ground truth in "
             "brackets [ ], the paper's in parentheses ( ).", "",
             "| phase | contact [s] (paper) | heel / flat / ball [s] | peak R_y [BW] [truth] (paper) | peak R [BW] (paper) "
             "| peak R_x [BW] (paper 1-1.5) |"
             " vastus / soleus / gluteus [BW] | hip / knee / ankle reaction [BW] | flagged frames |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        p = s["paper"]
        knee_paper = f" (paper ~{p['knee_reaction_bw']:.0f})" if "knee_reaction_bw" in p else ""
        lines.append(
            f"| {s['phase']} | {s['contact_s']:.3f} ({p['contact_s']:.2f}) | "
            f"{' / '.join(f'{x:.3f}' for x in s.get('subphase_s', {}).values()) or '-'} | {s['peak_vertical_bw']:.2f} "
            f"[{s['true_peak_vertical_bw']:.2f}] ({p['vertical_bw']:.2f}) | {s['peak_resultant_bw']:.2f} "
            f"({p['resultant_bw']:.2f}) | "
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


WHY_DIFFERENT = (
    "Why the peaks differ from the paper's: the paper's are one athlete's film analysis (Blajer 2013 Sect. 4.4); "
    "ours come from a predictive simulation of the paper's subject (effort, smoothness and technique tracking "
    "within the contact-time and take-off windows of jumper.synthesis.phases): it has no impact peak (impulse-free "
    "landings), its contact times and speed losses are the windows' and not the athlete's, and its step and "
    "jump are flatter supports than his (lower, broader peaks). The 10 Hz filter lowers and widens the peaks "
    "(Sect. 4.3: attenuated peaks and valleys): compare the analysis with the truth in brackets.")


def checks_markdown(checks, check_cutoff=None, losses=None, rule_met=True) -> list[str]:
    """Lines of the "Must show" checks table: check, figure, value, limit, pass / FAIL, value at the paper's 10 Hz.

    Parameters
    ----------
    checks : list of dict
        :func:`jumper.synthesis.checks.motion_checks`.
    check_cutoff : float, optional
        The cut-off [Hz] of the pass/fail analysis, explained above the table when given.
    losses : list of float, optional
        Share of each contact's true peak the 10 Hz filter's response alone takes
        (:func:`jumper.synthesis.checks.filter_peak_losses`), said with it.
    rule_met : bool
        Whether ``check_cutoff`` meets its rule (False: it is only the grid's closest, and the text says so).
    """
    lines = ["", "Physical checks of the committed motion (issue 13, jumper.synthesis.checks):", ""]
    if check_cutoff is not None:
        rule = ("the lowest cut-off (5 Hz steps from 10 Hz) whose response keeps every contact's true peak within 1 %"
                if rule_met else "of the cut-offs in 5 Hz steps from 10 Hz, the one whose response takes least off "
                "the contacts' true peaks: none keeps every one within 1 % at this rate")
        lines += [f"The markers are noise-free, so the analysis that passes or fails runs at {check_cutoff:g} Hz: "
                  f"{rule} (jumper.synthesis.checks.check_cutoff). The last column is the same public analysis at "
                  "the paper's 10 Hz, for the comparison with the paper, not pass / fail"
                  + (": the 10 Hz filter alone takes " + " / ".join(f"{x:.1%}" for x in losses) + " off the hop's, "
                     "step's and jump's true peaks (a negative share: its overshoot adds to one)." if losses else "."),
                  ""]
    lines += ["| check | figure | value | limit | result | at 10 Hz (paper's cut-off) |", "|---|---|---|---|---|---|"]
    lines += [f"| {c['check']} | {c['figure']} | {c['value']} | {c['limit']} | {'pass' if c['passed'] else 'FAIL'} | "
              f"{c.get('at_10hz', '')} |" for c in checks]
    return lines


def summary_markdown(run: TripleJumpRun) -> str:
    """Return the text of summary.md: the peaks table, the checks, then the motion's range and contact lines.

    Parameters
    ----------
    run : TripleJumpRun
        From :func:`jumper.synthesis.run.run_triple_jump`.
    """
    settings = run.settings
    lines = ["", WHY_DIFFERENT] + checks_markdown(run.checks, settings.get("check_cutoff"),
                                                  settings.get("filter_peak_loss_10hz"),
                                                  settings.get("check_cutoff_rule_met", True))
    lines += ["", "Joint angles of the synthetic motion outside the anatomical ranges (jumper.synthesis.ranges):", ""]
    lines += [f"- {line}" for line in run.range_lines] or ["- none"]
    lines += ["", "Contact geometry of the synthetic motion (jumper.synthesis.contact_checks: heel below the runway, "
              "a point on the runway sliding, centre of pressure off the foot):", ""]
    lines += [f"- {line}" for line in run.contact_lines] or ["- none"]
    return summary_table(run.summaries, float(settings.get("cutoff", 10.0))) + "\n".join(lines) + "\n"


def write_triple_jump(run: TripleJumpRun, out_dir) -> Path:
    """Every file of a triple-jump run into ``out_dir``: markers.csv, results.csv/.sto, per phase, summary.md/.json.

    Parameters
    ----------
    run : TripleJumpRun
        From :func:`jumper.synthesis.run.run_triple_jump`.
    out_dir : path
        The output folder (made if absent).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    data, sol, settings = run.data, run.solution, run.settings
    write_markers_csv(out / "markers.csv", data["t"], data["points"], labels(data["support"], Support),
                      comment=f"SYNTHETIC triple jump (jumper.synthesis), {settings['rate']:g} Hz, "
                              f"noise {settings['noise_mm']:g} mm")
    write_results_tables(sol, out / "results.csv", out / "results.sto")
    write_coordinates_mot(sol, out / "coordinates.mot")
    for name in run.phases:
        write_phase(run, name, out / name)
    write_playback(sol.model, sol, out / FILE_NAME, points=data["points"])
    write_text(out / "summary.md", summary_markdown(run))
    write_text(out / "summary.json", json.dumps({"label": "SYNTHETIC triple jump (jumper.synthesis) - not a measurement",
                                                 "phases": run.summaries, "checks": run.checks,
                                                 "check_cutoff_hz": settings.get("check_cutoff"),
                                                 "filter_peak_loss_10hz": settings.get("filter_peak_loss_10hz"),
                                                 "why_the_peaks_differ": WHY_DIFFERENT}, indent=2))
    return out
