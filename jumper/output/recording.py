"""Files of a recording's analysis (``jumper analyze``): results, coordinates, panels, playback and summaries.

results.csv/.json/.sto, coordinates.mot, panels.png, playback.npz (``jumper view``), summary.txt and .json.

``summary.json`` is the quality report (:meth:`jumper.analysis.quality.QualityReport.to_dict`: inputs and their
SHA-256, subject, settings, versions, residuals per phase, implied masses, hinge opening, flags, checks and
warnings; NaN written as null); ``summary.txt`` the same in words, after the run's facts.

The output folder is one result (docs/outputs.md): :func:`write_recording` builds it in a sibling staging folder
and swaps it in whole (:func:`jumper.recordings.writers.replace_folder`), so a re-run replaces the previous result
entirely and an interrupted run leaves the previous result or nothing, never a mix. :func:`check_out_folder`
refuses a folder that holds anything but a jumper result, or an input of the run.
"""

from __future__ import annotations

import ctypes
import gc
import json
import multiprocessing
import shutil
import threading
from pathlib import Path

from jumper.analysis.recording import RecordingAnalysis
from jumper.errors import JumperError
from jumper.output.coordinates import write_coordinates_mot
from jumper.output.panels import phase_panels
from jumper.output.playback import FILE_NAME as PLAYBACK
from jumper.output.playback import write_playback
from jumper.output.tables import write_results_tables
from jumper.output.uncertainty import FILES as UNCERTAINTY_FILES
from jumper.recordings.writers import replace_folder, write_text


def summary_json(analysis: RecordingAnalysis) -> str:
    """Return the text of ``summary.json``: the quality report and the run's facts.

    Facts: the schedule's source, the torque mode, the accuracy steps applied (``defaults``) and, with a
    calibration, its cross-validated flight residuals (``cross_validated``).

    Parameters
    ----------
    analysis : RecordingAnalysis
        From :func:`jumper.analysis.recording.analyze_recording`.
    """
    content = analysis.quality.to_dict() if analysis.quality is not None else {}
    content.update({"input": str(analysis.input_path), "synthetic": analysis.synthetic,
                    "support_source": analysis.schedule_source, "torques_from": analysis.torques_from,
                    "estimated_points": list(analysis.estimated_points), "defaults": list(analysis.defaults),
                    "cross_validated": analysis.cross_validated})
    return json.dumps(content, indent=2, allow_nan=False) + "\n"


def summary_text(analysis: RecordingAnalysis) -> str:
    """Return the text of ``summary.txt``: the run's facts and quality report, then each reader's note.

    The notes (frames cut, marker gaps filled and where, units converted) are written as ``note: ...`` lines
    unless the summary already holds them.

    Parameters
    ----------
    analysis : RecordingAnalysis
        From :func:`jumper.analysis.recording.analyze_recording`.
    """
    lines = list(analysis.summary_lines())
    notes = [] if analysis.quality is None else analysis.quality.notes
    lines += [f"note: {n}" for n in notes if f"note: {n}" not in lines]
    return "\n".join(lines) + "\n"


RESULT_FILES = ("results.csv", "results.json", "results.sto", "coordinates.mot", "panels.png", PLAYBACK,
                "summary.json", "summary.txt")
"""The files :func:`write_recording` writes."""

COMPANION_FILES = ("subject.urdf", "subject_muscles.toml", "subject_anthropometry.toml", "contacts.csv", "stamp.json",
                   *UNCERTAINTY_FILES)
"""Files other writers put beside a result: the model of ``jumper.analyze(out=...)`` (scaled, static-scaled or
calibrated, with the calibration's record; kept when it is the analysed model), the batch's contacts and stamp
(written again by the batch after the result) and the uncertainty bands (:data:`jumper.output.uncertainty.FILES`,
added by ``jumper.analyze(samples=...)`` after the result)."""


def _input_files(analysis) -> list:
    """Paths of the run's input files as the quality report records them ({"markers": {"path": ...}, ...})."""
    inputs = {} if analysis.quality is None else analysis.quality.to_dict().get("inputs", {})
    return [entry["path"] for entry in inputs.values() if isinstance(entry, dict) and entry.get("path")]


def check_out_folder(out_dir, inputs=()) -> Path:
    """Refuse an output folder a run may not replace; returns it as a Path (it need not exist).

    Refused, before anything is written, with a :class:`jumper.JumperError` naming the folder and the file: a
    path that is a file; the current folder or one above it; a folder holding an input of the run (it would be
    deleted with the old result); a folder holding anything but :data:`RESULT_FILES` and :data:`COMPANION_FILES`
    (a re-run replaces the folder whole, so it never deletes files it did not write).

    Parameters
    ----------
    out_dir : path
        The output folder.
    inputs : iterable of path
        The run's input files (markers, forces, mapping, static trial).
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise JumperError(f"{out}: is a file, not a folder (choose another --out)")
    if not out.exists():
        return out
    here = out.resolve()
    if Path.cwd().resolve().is_relative_to(here):
        raise JumperError(f"{out}: is the current folder or holds it: a run replaces its output folder whole "
                          "(choose a sub-folder as --out)")
    for item in inputs:
        if Path(item).resolve().is_relative_to(here):
            raise JumperError(f"{out}: holds the input {item}: writing the result there would replace the input "
                              "(a run replaces its output folder whole; choose another --out)")
    ours = set(RESULT_FILES) | set(COMPANION_FILES)
    for entry in sorted(out.iterdir()):
        if entry.name not in ours or not entry.is_file():
            raise JumperError(f"{out}: holds {entry.name}, which is not a file of a jumper result; a re-run replaces "
                              "the whole folder, so it is refused (move the file or choose another --out)")
    return out


def write_recording(analysis: RecordingAnalysis, out_dir) -> Path:
    """Write a recording's analysis into ``out_dir``, replacing a previous result whole; returns the folder.

    The folder is checked first (:func:`check_out_folder`, with the run's inputs), then the files of
    :data:`RESULT_FILES` are written into a staging folder beside it that takes its place only once every file is
    complete (:func:`jumper.recordings.writers.replace_folder`). The analysed model's URDF and muscle file are
    carried into the new result when they lie in ``out_dir`` (``jumper.analyze`` scales a subject there); every
    other file of the previous result goes.

    Parameters
    ----------
    analysis : RecordingAnalysis
        From :func:`jumper.analysis.recording.analyze_recording`.
    out_dir : path
        The output folder.
    """
    inputs = [analysis.input_path] + [Path(f) for f in _input_files(analysis)]
    out = check_out_folder(out_dir, inputs)
    carried = [] if analysis.quality is None else [analysis.quality.subject.model_file,
                                                     analysis.quality.subject.muscles_file]
    if carried and carried[0]:  # a calibrated model's record of the fit lies beside it
        carried.append(str(Path(carried[0]).with_name(Path(carried[0]).stem + "_anthropometry.toml")))
    sol = analysis.solution
    with replace_folder(out) as stage:
        for name in carried:
            if name and Path(name).is_file() and out.is_dir() and Path(name).resolve().parent == out.resolve():
                shutil.copy2(name, stage / Path(name).name)
        if two_processes(analysis):
            _with_second_process(analysis, stage, out)
        else:
            write_results_tables(sol, stage / "results.csv", stage / "results.sto")
            _other_files(analysis, stage)
        write_text(stage / "summary.json", summary_json(analysis))
        write_text(stage / "summary.txt", summary_text(analysis))
    return out


PARALLEL_FRAMES = 100_000
"""Records of more frames, analysed with more than one worker, have their files written by two processes."""


def two_processes(analysis: RecordingAnalysis) -> bool:
    """Whether :func:`write_recording` writes ``analysis``'s files in two processes.

    Only when asked (the analysis ran with ``workers`` > 1, as ``jumper analyze`` does by default), for records
    of more than :data:`PARALLEL_FRAMES` frames (10^6 frames: the tables ~18 s CPU, the other files ~13 s; a
    short record's files take less than starting a process), with ``fork`` available and no other thread
    running (a process forked beside other threads may inherit a lock one of them holds).

    Parameters
    ----------
    analysis : RecordingAnalysis
        From :func:`jumper.analysis.recording.analyze_recording`.
    """
    return (analysis.workers > 1 and analysis.solution.n_frames > PARALLEL_FRAMES and threading.active_count() == 1
            and "fork" in multiprocessing.get_all_start_methods())


def _other_files(analysis: RecordingAnalysis, stage: Path) -> None:
    """coordinates.mot, playback.npz and panels.png of ``analysis`` into ``stage``."""
    sol = analysis.solution
    write_coordinates_mot(sol, stage / "coordinates.mot")
    write_playback(sol.model, sol, stage / PLAYBACK, points=analysis.points)
    phase_panels(sol, stage / "panels.png", analysis.input_path.name, synthetic=analysis.synthetic)


def _child(send, analysis: RecordingAnalysis, stage: Path) -> None:
    """Run :func:`_other_files` (in the second process), then send None (done) or the error's text."""
    try:
        _other_files(analysis, stage)
        send.send(None)
    except BaseException as exc:  # every failure goes back to the parent, which raises it
        send.send(f"{type(exc).__name__}: {exc}")
    finally:
        send.close()


def _release_free_memory() -> None:
    """Give the heap's free pages back to the system (glibc ``malloc_trim``; elsewhere nothing) before a fork.

    Pages the analysis freed but the allocator kept would be shared with the child and then copied as soon as
    this process reuses them for the tables: at 10^6 frames that made the two processes ~0.1-0.3 GB larger.
    """
    trim = getattr(ctypes.CDLL(None), "malloc_trim", None)
    if trim is not None:
        trim(0)


def _with_second_process(analysis: RecordingAnalysis, stage: Path, out: Path) -> None:
    """results.csv and .sto here while a forked process writes the other files (it shares the solution's memory).

    A failure of either raises :class:`JumperError` (the child's names its error); the child never outlives the
    call: on an error or an interruption here it is terminated.
    """
    sol = analysis.solution
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(send, analysis, stage), daemon=True)
    _release_free_memory()
    ours = gc.get_freeze_count() == 0  # a caller's own frozen objects stay frozen: only ours are thawed
    if ours:
        gc.freeze()  # the child's collector then leaves the parent's objects (and their pages) untouched
    try:
        child.start()
    finally:
        if ours:
            gc.unfreeze()
    send.close()
    try:
        write_results_tables(sol, stage / "results.csv", stage / "results.sto")
        try:
            message = receive.recv()
        except EOFError:
            message = f"ended without finishing (exit code {child.exitcode})"
        child.join()
    finally:
        if child.is_alive():
            child.terminate()
            child.join()
        receive.close()
    if message is not None:
        raise JumperError(f"{out}: writing coordinates.mot, playback.npz and panels.png (second process) "
                          f"failed: {message}")

