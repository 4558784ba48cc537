"""``jumper batch``: the trials of a manifest analysed in parallel on Dask, their files, one table, group curves.

Trials run on a ``dask.distributed.LocalCluster`` of worker processes on this machine (``workers`` of them), or on
the cluster of a running scheduler (``scheduler="tcp://host:port"``; its workers must see the inputs and
``out_dir`` at the same paths: a shared file system). Each worker loads a model once
(:func:`jumper.analysis.batch.trial_model`) and writes its trial's files into ``out_dir/<trial>/``: those of
``jumper analyze`` (:func:`jumper.output.recording.write_recording`), ``contacts.csv`` (its contacts normalised to
stance) and, last, ``stamp.json``. A failing trial is reported (its error in the table) and the others finish.

The stamp holds what the results depend on: jumper's code (:func:`~jumper.analysis.batch.code_digest`), the
trial's resolved values and options, and the path, size and modification time of every input (markers, plates,
mapping and its static trial, model and muscle files), plus the size of every output. A re-run reuses a trial when
its stamp matches; it is written atomically after every output, so an interrupted trial has none and is redone.

Dask (the optional extra ``cluster``) is imported inside :func:`batch` so that every module, the command line
included, imports without it.

Cost (scripts/bench_batch.py): the LocalCluster's workers are forked from this process on Linux
(:data:`START_METHOD`), so they start with its imports instead of importing the stack again; trials run subject by
subject, small subjects first (:func:`run_order`); a subject's group figure is drawn on the cluster as soon as its
trials are done, ahead of the trials still queued; each worker reuses its figures between trials
(:func:`jumper.output.panels.kept_figure`).
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from jumper.analysis.batch import (
    BatchResult,
    TrialResult,
    analyze_trial,
    code_digest,
    inputs,
    trial_figures,
)
from jumper.analysis.chunks import check_workers
from jumper.analysis.defaults import STATIC_SCALING, static_trial
from jumper.analysis.group_curves import contact_curves, contact_variables, group_curves
from jumper.analysis.manifest import Manifest, Trial, read_manifest
from jumper.errors import JumperError
from jumper.model.deleva import scale_model, write_scaled_muscles
from jumper.model.urdf_writer import write_urdf
from jumper.output.group_panels import group_panels, read_contacts, write_contacts, write_group_curves
from jumper.output.recording import write_recording
from jumper.recordings.static_scaling import scale_from_static
from jumper.recordings.writers import atomic_open, write_text

START_METHOD = "fork" if sys.platform.startswith("linux") else "spawn"
"""How the LocalCluster starts its worker processes. Forked on Linux: a worker begins with this process's modules
(jumper, NumPy, Pinocchio, Matplotlib, Dask) already imported, where a spawned one imports them again (~2 s CPU per
worker, measured on the shared trials: scripts/bench_batch.py). Spawned elsewhere (macOS: forking a process that has
loaded its system frameworks is unsafe; Windows cannot fork)."""
CLUSTER_CONFIG = {"distributed.worker.multiprocessing-method": START_METHOD, "distributed.worker.profile.enabled": False,
                  "distributed.scheduler.worker-saturation": 1.0}
"""Dask settings of the LocalCluster: the start method; no statistical profiler in the workers (it samples the
running task's stack every 10 ms for the dashboard, which a batch does not serve); one task per worker at a time
(Dask's default 1.1 hands each single-threaded worker two, so a group figure waited behind a queued trial). A
forked worker keeps this process's BLAS thread setting (Dask's OMP/OPENBLAS_NUM_THREADS=1 take effect only in a new
interpreter)."""
CONNECT_TIMEOUT = 5.0
"""Seconds to reach a scheduler before giving up (Dask's ``Client(timeout=...)``)."""
STAMP, CONTACTS, TABLE, GROUP_CSV, MODELS = "stamp.json", "contacts.csv", "trials.csv", "group_curves.csv", "_models"
"""File names: a trial's stamp and contacts; the batch's table, group curves and folder of scaled models."""


def scaled_models(manifest: Manifest, folder: Path) -> dict[str, Path]:
    """Write one scaled model (URDF and muscles) per distinct body; return each trial's URDF.

    The body follows :mod:`jumper.analysis.defaults` as ``jumper analyze`` does: segment lengths from the static
    trial the mapping names (one model per mass, sex and static trial), else de Leva by height (one per mass,
    height and sex).

    A model file is replaced only when its text changes, atomically, so that its modification time (part of the
    trials' stamps) stays put across runs.

    Parameters
    ----------
    manifest : Manifest
        The checked manifest.
    folder : pathlib.Path
        Where scaled models go (``out_dir/_models``).
    """
    paths: dict[str, Path] = {}
    written: set[str] = set()
    for trial in manifest.trials:
        if trial.model is not None:
            paths[trial.name] = trial.model
            continue
        static = static_trial(trial.markers, trial.mapping) if STATIC_SCALING else None
        stem = (f"{trial.sex}_{trial.mass:g}kg_{trial.height:g}m" if static is None else
                f"{trial.sex}_{trial.mass:g}kg_static_{static.stem}")
        paths[trial.name] = folder / f"{stem}.urdf"
        if stem in written:
            continue
        written.add(stem)
        folder.mkdir(parents=True, exist_ok=True)
        if static is None:
            scaled = scale_model(float(trial.mass or 0), float(trial.height or 0), trial.sex)  # both set: manifest
        else:  # the rule of jumper analyze (analysis/defaults.py): lengths from the mapping's static trial
            scaled = scale_from_static(static, trial.mapping, float(trial.mass or 0), trial.sex)
        with tempfile.TemporaryDirectory(prefix=".staging-", dir=folder) as staging:
            urdf = write_urdf(scaled, Path(staging) / f"{stem}.urdf")
            muscles = write_scaled_muscles(scaled, urdf)
            for staged in (muscles, urdf):
                target = folder / staged.name
                if not target.is_file() or target.read_bytes() != staged.read_bytes():
                    os.replace(staged, target)
    return paths


def _key(trial: Trial, model_path: Path, code: str) -> dict:
    """Return what a trial's results depend on, as its stamp records it (JSON-normalised)."""
    spec = {"markers": trial.markers, "forces": trial.forces, "mapping": trial.mapping, "model": model_path,
            "mass": trial.mass, "height": trial.height, "sex": trial.sex, "options": trial.options}
    key = {"jumper": code, "trial": spec, "inputs": inputs(trial, model_path)}
    return json.loads(json.dumps(key, default=str))


def reuse(trial: Trial, model_path: Path, folder: Path, code: str) -> TrialResult | None:
    """Return the trial's earlier result if its stamp matches its inputs now and its outputs are all there, else None.

    Parameters
    ----------
    trial : Trial
        The trial.
    model_path : pathlib.Path
        Its URDF.
    folder : pathlib.Path
        Its output folder.
    code : str
        :func:`~jumper.analysis.batch.code_digest`.
    """
    try:
        stamp = json.loads((folder / STAMP).read_text(encoding="utf-8"))
        if stamp["key"] != _key(trial, model_path, code):
            return None
        if any(not (folder / name).is_file() or (folder / name).stat().st_size != size
               for name, size in stamp["outputs"].items()):
            return None
        return TrialResult(trial.name, trial.subject, "ok", True, "", float(stamp["seconds"]), stamp["figures"], folder)
    except (OSError, ValueError, KeyError, TypeError):  # no stamp, or not one of ours: the trial is redone
        return None


def _error(exc: BaseException) -> str:
    text = str(exc) if isinstance(exc, JumperError) else f"{type(exc).__name__}: {exc}"
    return " | ".join(line for line in text.splitlines() if line.strip())


def run_trial(trial: Trial, model_path: Path, folder: Path, code: str) -> TrialResult:
    """Analyse one trial and write its files, the stamp last; any error becomes a failed :class:`TrialResult`.

    Parameters
    ----------
    trial : Trial
        The trial.
    model_path : pathlib.Path
        Its URDF.
    folder : pathlib.Path
        Its output folder (made if absent).
    code : str
        :func:`~jumper.analysis.batch.code_digest`.
    """
    start = time.perf_counter()
    try:
        key = _key(trial, model_path, code)  # before the work: an input changed meanwhile leaves a stale stamp
        folder.mkdir(parents=True, exist_ok=True)
        (folder / STAMP).unlink(missing_ok=True)
        analysis = analyze_trial(trial, model_path)
        write_recording(analysis, folder)
        sol = analysis.solution
        t = sol.time if sol.time is not None else np.arange(sol.n_frames, dtype=float)
        contacts, curves = contact_curves(t, sol.support, contact_variables(sol))
        write_contacts(folder / CONTACTS, t, contacts, curves)
        figures = trial_figures(analysis) | {"contacts": len(contacts)}
    except Exception as exc:  # the trial fails, the batch goes on
        return TrialResult(trial.name, trial.subject, "failed", False, _error(exc), time.perf_counter() - start,
                           folder=folder)
    seconds = time.perf_counter() - start
    outputs = {p.name: p.stat().st_size for p in sorted(folder.iterdir())
               if p.is_file() and p.name != STAMP and not p.name.startswith(".")}
    write_text(folder / STAMP, json.dumps({"key": key, "outputs": outputs, "seconds": seconds, "figures": figures},
                                          indent=1) + "\n")
    return TrialResult(trial.name, trial.subject, "ok", False, "", seconds, figures, folder)


def _restore_environ(environ: dict) -> None:
    """Put this process's environment back to ``environ`` (Dask's nannies write their workers' variables into it)."""
    for name in set(os.environ) - set(environ):
        del os.environ[name]
    for name, value in environ.items():
        if os.environ.get(name) != value:
            os.environ[name] = value


def _connect(scheduler, workers: int, stack: contextlib.ExitStack):
    """Return a Dask client on a new LocalCluster of ``workers`` processes, or on the scheduler at ``scheduler``."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise JumperError("jumper batch runs on Dask: install the extra 'cluster' (pip install 'jumper[cluster]')") \
            from None
    if scheduler is None:
        # the scheduler always serves HTTP (health, metrics): on a free local port, without the dashboard
        import dask

        environ = dict(os.environ)  # the nannies set the workers' variables here before starting them
        stack.callback(_restore_environ, environ)
        with dask.config.set(CLUSTER_CONFIG):
            cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                       dashboard_address="127.0.0.1:0",
                                                       scheduler_kwargs={"dashboard": False}))
        _restore_environ(environ)
        return stack.enter_context(Client(cluster, set_as_default=False))
    try:
        return stack.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False))
    except (OSError, ValueError) as exc:  # TimeoutError is an OSError
        raise JumperError(f"cannot reach the Dask scheduler at {scheduler} within {CONNECT_TIMEOUT:g} s: {exc}") \
            from None


def run_order(todo: list[Trial]) -> list[Trial]:
    """Return the trials in the order they are handed to the cluster.

    Subjects with fewer trials first, each subject's trials together, the largest recording (markers file
    [bytes]) first within a subject: the small subjects finish early and their group figures are drawn while the
    larger subjects' trials still run, and the long trials of a subject do not trail it.

    Parameters
    ----------
    todo : list of Trial
        The trials to run.
    """
    count = Counter(t.subject for t in todo)
    return sorted(todo, key=lambda t: (count[t.subject], t.subject, -t.markers.stat().st_size))


def _run(client, todo: list[Trial], models: dict, out: Path, code: str, done) -> None:
    """Run ``todo`` on the Dask ``client``, handing each :class:`TrialResult` to ``done`` as it arrives.

    Submitted in :func:`run_order`, with Dask priorities falling in that order (higher runs first; submitting in
    order matters too: Dask hands each worker its first tasks as they arrive).
    """
    from dask.distributed import as_completed

    ordered = run_order(todo)
    futures = {client.submit(run_trial, t, models[t.name], out / t.out, code, pure=False, priority=len(ordered) - k,
                             key=f"jumper-trial-{t.name}-{os.urandom(4).hex()}"): t for k, t in enumerate(ordered)}
    for future in as_completed(futures, loop=client.loop):
        trial = futures[future]
        try:
            result = future.result()
        except Exception as exc:  # the worker itself failed (run_trial catches the trial's own errors)
            result = TrialResult(trial.name, trial.subject, "failed", False, _error(exc), folder=out / trial.out)
        done(result)


def write_table(path: Path, trials: list[TrialResult]) -> Path:
    """Write ``trials.csv``: one row per trial (name, subject, status, reused, error, seconds, folder, figures).

    Parameters
    ----------
    path : pathlib.Path
        The CSV file, written atomically.
    trials : list of TrialResult
        In manifest order.
    """
    keys = list(dict.fromkeys(k for t in trials for k in t.figures))

    def text(value) -> str:
        if isinstance(value, bool):
            return str(value).lower()
        return f"{value:.9g}" if isinstance(value, float) else str(value)

    with atomic_open(path, newline="") as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(["trial", "subject", "status", "reused", "error", "seconds", "folder", *keys])
        for t in trials:
            writer.writerow([t.name, t.subject, t.status, text(t.reused), t.error, text(t.seconds),
                             t.folder.name, *(text(t.figures[k]) if k in t.figures else "" for k in keys)])
    return path


def _figure_job(subject: str, trials: list[TrialResult], out: Path) -> tuple:
    """Arguments of :func:`group_panels` for one subject's figure, from its ok trials' ``contacts.csv``."""
    mine = [t for t in trials if t.ok and t.subject == subject]
    groups = group_curves([(subject, *read_contacts(t.folder / CONTACTS)) for t in mine])
    return (groups, out / f"group_curves_{subject}.png", f"subject {subject}",
            any(t.figures.get("synthetic") for t in mine))


def _group_files(client, trials: list[TrialResult], out: Path, drawing: dict) -> tuple[Path, list[Path]]:
    """``group_curves.csv`` and one figure per subject from the ok trials' ``contacts.csv``.

    ``drawing`` holds the figures already submitted (subject -> future). The others are drawn on the cluster when
    there is one, and not redrawn when the table is unchanged and they exist; figures of subjects no longer in the
    batch are removed.
    """
    groups = group_curves([(t.subject, *read_contacts(t.folder / CONTACTS)) for t in trials if t.ok])
    path = out / GROUP_CSV
    before = path.read_bytes() if path.is_file() else None
    table = write_group_curves(path, groups)
    unchanged = before == table.read_bytes()
    figures, drawn = [], list(drawing.values())
    for subject in dict.fromkeys(g.subject for g in groups):
        figures.append(out / f"group_curves_{subject}.png")
        if subject in drawing or (unchanged and figures[-1].is_file()):
            continue
        job = _figure_job(subject, trials, out)
        drawn.append(client.submit(group_panels, *job, pure=False) if client is not None else group_panels(*job))
    if client is not None:
        client.gather(drawn)
    for stale in set(out.glob("group_curves_*.png")) - set(figures):
        stale.unlink()
    return table, figures


def batch(manifest_path, out_dir, scheduler=None, workers=None, progress=None) -> BatchResult:
    """Analyse every trial of a manifest on Dask; write each trial's files, ``trials.csv`` and the group curves.

    The whole manifest is checked first (:func:`jumper.analysis.manifest.read_manifest`): any mistake raises a
    :class:`JumperError` naming its line before anything is written. Trials whose stamp matches are reused, not
    recomputed; the cluster starts only when a trial needs running.

    Parameters
    ----------
    manifest_path : str or pathlib.Path
        The manifest TOML.
    out_dir : str or pathlib.Path
        The output folder (made if absent).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:port``); unreachable within :data:`CONNECT_TIMEOUT`, a
        :class:`JumperError`. Default: a LocalCluster on this machine.
    workers : int, optional
        Worker processes of the LocalCluster (default: the CPU count, at most one per trial to run).
    progress : callable, optional
        ``progress(trials_done, trials_total)``, reused trials included, after each trial.
    """
    manifest = read_manifest(manifest_path)
    if scheduler is not None and workers is not None:
        raise JumperError("workers sets the size of the local cluster; a scheduler brings its own workers")
    if workers is not None:
        check_workers(workers)
    if scheduler is not None and not isinstance(scheduler, str):
        raise JumperError(f"scheduler must be an address such as 'tcp://host:8786', got {scheduler!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    models = scaled_models(manifest, out / MODELS)
    code = code_digest()
    results: dict[str, TrialResult] = {}
    todo = []
    for trial in manifest.trials:
        earlier = reuse(trial, models[trial.name], out / trial.out, code)
        if earlier is None:
            todo.append(trial)
        else:
            results[trial.name] = earlier
    total = len(manifest.trials)
    if progress is not None:
        progress(len(results), total)

    drawing: dict = {}  # subject -> its figure on the cluster, submitted once all its trials are done
    ahead = len(todo) + 1  # above every trial's priority (_run)
    with contextlib.ExitStack() as stack:
        client = None

        def done(result: TrialResult) -> None:
            results[result.name] = result
            if progress is not None:
                progress(len(results), total)
            subject = [t.name for t in manifest.trials if t.subject == result.subject]
            if client is not None and all(name in results for name in subject):
                job = _figure_job(result.subject, [results[name] for name in subject], out)
                if job[0]:  # ahead of the trials still queued: it overlaps them instead of trailing the batch
                    drawing[result.subject] = client.submit(group_panels, *job, pure=False, priority=ahead)

        if todo:  # the cluster starts only when there is work; it draws the group figures too
            client = _connect(scheduler, workers or min(os.cpu_count() or 1, len(todo)), stack)
            _run(client, todo, models, out, code, done)
        trials = [results[t.name] for t in manifest.trials]
        table = write_table(out / TABLE, trials)
        group_table, figures = _group_files(client, trials, out, drawing)
    return BatchResult(trials, out, table, group_table, figures)
