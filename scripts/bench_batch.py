"""Benchmark of ``jumper batch`` against one cold ``jumper analyze`` per trial, and a profile of the batch's stages.

``batch_bench`` runs, in each repetition and in this order, one fresh ``jumper analyze`` process per trial of the
manifest (the same inputs, body and options the manifest gives) and one fresh ``jumper batch`` process per number of
workers, each into a new output folder (nothing reused). Every figure is a whole process: wall time and CPU time
(user + system of the process and its reaped children, the Dask workers included); ratios are taken within one
repetition, so a change of the machine's load between repetitions does not enter them.

``stage_profile`` runs the batch in this process with timers around its stages (the real functions of
:mod:`jumper.output.batch`, wrapped): checking the manifest and scaling the models, starting the cluster, the
trials, the table, the group curves and figures, and shutting down; on the workers the CPU time of their start
(imports) and, per trial, of the analysis and of each file of the result.

Usage: python scripts/bench_batch.py [--repeat 3] [--workers 1 2] [--spawn] [--profile] [--manifest FILE]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / "examples" / "shared_trials.toml"


def _child(cmd: list[str]) -> tuple[float, float]:
    """Run ``cmd`` in a fresh process; return (wall [s], CPU [s] of it and its reaped children). Fails on exit != 0."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def analyze_commands(manifest: Path, out: Path) -> list[list[str]]:
    """One ``jumper analyze`` command line per trial of ``manifest``: its inputs, body and options, into ``out``."""
    from jumper.analysis.manifest import read_manifest

    commands = []
    for trial in read_manifest(manifest).trials:
        cmd = [sys.executable, "-m", "jumper.cli", "analyze", str(trial.markers), "--out", str(out / trial.out)]
        for flag, value in (("--forces", trial.forces), ("--mapping", trial.mapping), ("--model", trial.model),
                            ("--mass", trial.mass), ("--height", trial.height)):
            if value is not None:
                cmd += [flag, str(value)]
        options = trial.options
        cmd += ["--sex", trial.sex, "--cutoff", str(options["cutoff"]), "--smoothing", options["smoothing"],
                "--criterion", options["criterion"], "--wrapping", options["wrapping"],
                "--formulation", options["formulation"]]
        if options["reserve_weight"] is not None:
            cmd += ["--reserve-weight", str(options["reserve_weight"])]
        commands.append(cmd)
    return commands


_SPAWNED = ("import sys, jumper.output.batch as b; b.CLUSTER_CONFIG['distributed.worker.multiprocessing-method'] = "
            "'spawn'; from jumper.cli import main; sys.exit(main(sys.argv[1:]))")
"""``jumper batch`` with its workers spawned (Dask's default start) instead of forked, for the comparison."""


def batch_bench(repeat: int = 3, workers: tuple[int, ...] = (1, 2), manifest: Path = MANIFEST,
                spawn: bool = False) -> str:
    """Return a markdown table: cold ``jumper analyze`` per trial against ``jumper batch`` with each worker count.

    Parameters
    ----------
    repeat : int
        Repetitions; medians (min-max) are reported.
    workers : tuple of int
        Worker counts of the LocalCluster.
    manifest : pathlib.Path
        The manifest (default: examples/shared_trials.toml).
    spawn : bool
        Also run the batch with spawned workers (Dask's default start method) at each worker count.
    """
    load = os.getloadavg()
    runs_of = ["analyze", *(f"batch{w}" for w in workers), *(f"spawn{w}" for w in workers if spawn)]
    rows: dict[str, list[tuple[float, float]]] = {name: [] for name in runs_of}
    py = sys.executable
    _child([py, "-c", "import jumper.cli"])  # bytecode written once
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix="bench-batch-") as tmp:
            runs = [_child(cmd) for cmd in analyze_commands(manifest, Path(tmp) / "analyze")]
            rows["analyze"].append((sum(r[0] for r in runs), sum(r[1] for r in runs)))
            for w in workers:
                for name, start in (("batch", ["-m", "jumper.cli"]), ("spawn", ["-c", _SPAWNED])):
                    if f"{name}{w}" in rows:
                        rows[f"{name}{w}"].append(_child([py, *start, "batch", str(manifest), "--out",
                                                          str(Path(tmp) / f"{name}{w}"), "--workers", str(w)]))

    def spread(xs: list[float], unit: str = " s") -> str:
        return f"{statistics.median(xs):.2f}{unit} ({min(xs):.2f}-{max(xs):.2f})"

    n = len(analyze_commands(manifest, Path(".")))
    lines = [f"load average {load[0]:.1f} / {os.getloadavg()[0]:.1f} (start / end), {os.cpu_count()} cores; medians "
             f"(min-max) of {repeat} repetitions, each a fresh process", "",
             "| run | wall | CPU (user + sys) | analyze / batch, wall | analyze / batch, CPU |", "|---|---|---|---|---|",
             f"| {n} x `jumper analyze`, one cold process each | {spread([r[0] for r in rows['analyze']])} | "
             f"{spread([r[1] for r in rows['analyze']])} | | |"]
    for name, w in [(n, w) for n in ("batch", "spawn") for w in workers if f"{n}{w}" in rows]:
        mine = rows[f"{name}{w}"]
        what = "" if name == "batch" else ", workers spawned (Dask's default)"
        lines.append(f"| `jumper batch`, {w} worker(s){what} | {spread([r[0] for r in mine])} | {spread([r[1] for r in mine])}"
                     f" | {spread([a[0] / b[0] for a, b in zip(rows['analyze'], mine, strict=True)], 'x')}"
                     f" | {spread([a[1] / b[1] for a, b in zip(rows['analyze'], mine, strict=True)], 'x')} |")
    if len(workers) > 1:
        one, two = rows[f"batch{workers[0]}"], rows[f"batch{workers[1]}"]
        lines.append(f"| speed-up {workers[1]} workers / {workers[0]}, wall | "
                     f"{spread([a[0] / b[0] for a, b in zip(one, two, strict=True)], 'x')} | | | |")
    return "\n".join(lines)


# ---- the stage profile (in this process) ----

def _timed(name: str, fn, totals: dict):
    """Wrap ``fn`` so that its CPU time [s] accumulates in ``totals[name]``."""
    def wrapper(*args, **kwargs):
        c0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            totals[name] = totals.get(name, 0.0) + time.process_time() - c0
    return wrapper


def _instrument_worker() -> float:
    """On a worker: wrap the stages of a trial with CPU timers; return the worker's CPU time so far [s]."""
    import jumper.analysis.batch as analysis_batch
    import jumper.output.batch as output_batch
    import jumper.output.group_panels as group_panels
    import jumper.output.recording as recording

    if not hasattr(recording, "_bench_stages"):  # the totals live in a module of the worker, not in this script
        totals: dict[str, float] = {}
        for module, names in ((recording, ("write_results_csv", "write_results_sto", "write_results_tables",
                                           "write_coordinates_mot",
                                           "write_playback", "phase_panels", "summary_json", "summary_text")),
                              (output_batch, ("analyze_trial", "write_recording", "contact_curves",
                                              "write_contacts", "trial_figures")),
                              (group_panels, ("group_panels",))):
            for name in (n for n in names if hasattr(module, n)):  # the writers other work may rename
                setattr(module, name, _timed(name, getattr(module, name), totals))
        analysis_batch.trial_model = _timed("trial_model", analysis_batch.trial_model, totals)
        recording._bench_stages = totals  # type: ignore[attr-defined]
    return time.process_time()


def _worker_stages() -> tuple[dict, float]:
    """On a worker: its CPU time per stage and in all [s]."""
    import jumper.output.recording as recording

    return dict(getattr(recording, "_bench_stages", {})), time.process_time()


def stage_profile(workers: int = 1, manifest: Path = MANIFEST) -> str:
    """Run the batch of ``manifest`` in this process with timers per stage; return the profile as text.

    Parameters
    ----------
    workers : int
        Worker processes of the LocalCluster.
    manifest : pathlib.Path
        The manifest.
    """
    t_start, c_start = time.perf_counter(), time.process_time()
    import jumper.output.batch as b

    lines = [f"load average {os.getloadavg()[0]:.1f}; {workers} worker(s)",
             f"main: import jumper.output.batch: {time.perf_counter() - t_start:.2f} s wall, "
             f"{time.process_time() - c_start:.2f} s CPU"]
    stages: dict[str, list[float]] = {}
    clients: list = []
    marks: list[float] = []

    def wrap(name, fn):
        def wrapper(*args, **kwargs):
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                out = fn(*args, **kwargs)
            finally:
                got = stages.setdefault(name, [0.0, 0.0])
                got[0] += time.perf_counter() - t0
                got[1] += time.process_time() - c0
            if name == "cluster start":
                clients.append(out)
                worker_cpu = out.run(_instrument_worker)
                lines.append("workers: CPU at start (interpreter and imports) "
                             + ", ".join(f"{v:.2f} s" for v in worker_cpu.values()))
            if name == "group curves and figures" and clients:  # the workers' last work: read their stages
                marks.append(time.perf_counter())
                for address, (st, cpu) in clients[0].run(_worker_stages).items():
                    lines.append(f"worker {address}: CPU {cpu:.2f} s in all; per stage " +
                                 ", ".join(f"{k} {v:.2f} s" for k, v in sorted(st.items(), key=lambda i: -i[1])))
            return out
        return wrapper

    originals = {n: getattr(b, n) for n in ("read_manifest", "scaled_models", "_connect", "_run", "write_table",
                                            "_group_files")}
    names = {"read_manifest": "manifest", "scaled_models": "scaled models", "_connect": "cluster start",
             "_run": "trials", "write_table": "table", "_group_files": "group curves and figures"}
    try:
        for n, fn in originals.items():
            setattr(b, n, wrap(names[n], fn))
        with tempfile.TemporaryDirectory(prefix="bench-stages-") as tmp:
            t0, c0 = time.perf_counter(), time.process_time()
            b.batch(manifest, Path(tmp) / "out", workers=workers)
            total = (time.perf_counter() - t0, time.process_time() - c0)
            end = time.perf_counter()
    finally:
        for n, fn in originals.items():
            setattr(b, n, fn)
    lines += [f"main: {name}: {w:.2f} s wall, {c:.2f} s CPU" for name, (w, c) in stages.items()]
    if marks:
        lines.append(f"main: shutdown (after the group files): {end - marks[0]:.2f} s wall")
    lines.append(f"main: batch() in all: {total[0]:.2f} s wall, {total[1]:.2f} s CPU of this process")
    return "\n".join(lines)


def main(argv=None) -> None:
    """Command line of the benchmark (see the module's docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--manifest", type=Path, default=MANIFEST)
    parser.add_argument("--profile", action="store_true", help="the stage profile instead of the comparison")
    parser.add_argument("--spawn", action="store_true", help="also the batch with spawned workers")
    args = parser.parse_args(argv)
    if args.profile:
        for w in args.workers:
            print(stage_profile(w, args.manifest), "\n", flush=True)
    else:
        print(batch_bench(args.repeat, tuple(args.workers), args.manifest, args.spawn))


if __name__ == "__main__":
    main()
