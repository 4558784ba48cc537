"""Benchmark of ``jumper analyze`` on a long SYNTHETIC base-point CSV (issue 16: 10^6 frames < 60 s, < 2 GB).

:func:`long_trial` writes the SYNTHETIC record (``smooth_single_support`` + ``synthetic_markers`` +
``write_markers_csv``, as ``scripts/bench.py``'s ``fast_trial(million=True)``) and times the command in fresh
processes: wall, CPU (user + system of the child) and the child's resident peak, with the load average before
and after. :func:`stages` times the API's stages in one process (CPU of this process per stage).

Run ``python scripts/bench_long.py --frames 100000 --repeat 3`` (add ``--stages`` for the per-stage table).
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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _env() -> dict:
    """Return the children's environment: this clone on the path, unless PYTHONPATH names another tree."""
    return dict(os.environ, PYTHONPATH=os.environ.get("PYTHONPATH") or str(ROOT))


def make_record(path, frames: int) -> Path:
    """Write a SYNTHETIC base-point CSV of ``frames`` frames at 200 Hz, right single support; returns its path."""
    import jumper
    from jumper.export.peers import smooth_single_support
    from jumper.recordings.markers_csv import write_markers_csv
    from jumper.synthesis.truth import synthetic_markers

    model = jumper.load_model()
    t, q, _, _ = smooth_single_support(model, duration=frames / 200.0, rate=200.0, seed=4)
    return write_markers_csv(path, t, synthetic_markers(model, q), np.full(frames, "right"),
                             "SYNTHETIC benchmark motion")


def _tree_pss(pid: int) -> int:
    """Proportional set size [bytes] of process ``pid`` and its descendants (shared pages counted once overall)."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            for line in Path(f"/proc/{p}/smaps_rollup").read_text().splitlines():
                if line.startswith("Pss:"):
                    total += int(line.split()[1]) * 1024
            for task in Path(f"/proc/{p}/task").iterdir():
                todo += [int(c) for c in (task / "children").read_text().split()]
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
    return total


def run_child(cmd, every: float = 0.2) -> tuple[float, float, float, float]:
    """Run ``cmd`` in a fresh process: (wall [s], CPU user + system [s], resident peak [bytes], memory peak [bytes]).

    CPU and the resident peak (``ru_maxrss``, the largest single process) come from the kernel's accounting of
    the finished children; the memory peak is the largest proportional set size of the process and its own
    children together, sampled every ``every`` seconds (a forked writer's shared pages are counted once).
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=_env(),
                            cwd=tempfile.gettempdir())  # not the clone: ``-m`` puts the working folder first
    pss = 0
    while proc.poll() is None:
        pss = max(pss, _tree_pss(proc.pid))
        time.sleep(every)
    err = proc.stderr.read() if proc.stderr else ""
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{err[-2000:]}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    peak = after.ru_maxrss * 1024.0 if after.ru_maxrss > before.ru_maxrss else float("nan")  # KB on Linux
    return wall, cpu, peak, float(pss)


def long_trial(frames: int = 1_000_000, repeat: int = 1, record=None, extra=()) -> list[str]:
    """Time ``jumper analyze RECORD --out DIR`` ``repeat`` times; returns markdown table lines.

    The resident peak of a child is only seen when it exceeds every earlier child's (``ru_maxrss`` of
    RUSAGE_CHILDREN is the largest so far), so each run is measured in its own ``python`` (a fresh parent).
    """
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(record) if record else make_record(Path(tmp) / f"long{frames}.csv", frames)
        rows = []
        for k in range(repeat):
            load = os.getloadavg()[0]
            probe = [sys.executable, "-c", "import sys, runpy; sys.argv = sys.argv[1:]; "
                     "from scripts.bench_long import run_child; print(*run_child(sys.argv))",
                     sys.executable, "-m", "jumper.cli", "analyze", str(path), "--out", f"{tmp}/out{k}", *extra]
            done = subprocess.run(probe, capture_output=True, text=True, check=True, cwd=ROOT,
                                  env=_env())
            wall, cpu, peak, pss = map(float, done.stdout.split()[-4:])
            rows.append((wall, cpu, peak, pss, load, os.getloadavg()[0]))
    lines = [f"`jumper analyze` of a {frames}-frame SYNTHETIC base-point CSV {' '.join(extra)}",
             "| run | wall [s] | CPU [s] | resident peak [GB] | memory peak, all processes [GB] | load before / after |",
             "|---|---:|---:|---:|---:|---:|"]
    lines += [f"| {k + 1} | {w:.1f} | {c:.1f} | {p / 1e9:.2f} | {m / 1e9:.2f} | {a:.1f} / {b:.1f} |"
              for k, (w, c, p, m, a, b) in enumerate(rows)]
    if repeat > 1:
        lines.append(f"| median | {statistics.median(r[0] for r in rows):.1f} | "
                     f"{statistics.median(r[1] for r in rows):.1f} | {statistics.median(r[2] for r in rows) / 1e9:.2f} | "
                     f"{statistics.median(r[3] for r in rows) / 1e9:.2f} | |")
    return lines


def stages(record, out, workers: int = 1) -> list[str]:
    """CPU seconds of this process per stage of ``jumper.analyze`` on ``record`` (analysis, then each writer)."""
    import jumper
    from jumper.analysis.recording import analyze_recording
    from jumper.output.coordinates import write_coordinates_mot
    from jumper.output.panels import phase_panels
    from jumper.output.playback import write_playback
    from jumper.output.tables import write_results_tables
    from jumper.recordings.readers import read_markers

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model = jumper.load_model()
    lines = [f"load average {os.getloadavg()[0]:.1f} at the start; analysis with {workers} worker(s)",
             "| stage | wall [s] | CPU [s] | resident after [GB] | resident peak so far [GB] |", "|---|---:|---:|---:|---:|"]

    def stage(name, call):
        t0, c0 = time.perf_counter(), time.process_time()
        value = call()
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
        now = int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e9
        lines.append(f"| {name} | {time.perf_counter() - t0:.2f} | {time.process_time() - c0:.2f} | {now:.2f} | "
                     f"{peak:.2f} |")
        return value

    recorded = stage("read_markers", lambda: read_markers(Path(record)))
    analysis = stage("analyze_recording", lambda: analyze_recording(model, record, workers=workers, recorded=recorded))
    sol = analysis.solution
    stage("results.csv + results.sto", lambda: write_results_tables(sol, out / "results.csv", out / "results.sto"))
    stage("coordinates.mot", lambda: write_coordinates_mot(sol, out / "coordinates.mot"))
    stage("playback.npz", lambda: write_playback(model, sol, out / "playback.npz", points=analysis.points))
    stage("panels.png", lambda: phase_panels(sol, out / "panels.png", "bench", synthetic=True))
    lines.append(f"load average {os.getloadavg()[0]:.1f} at the end")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--record", help="an existing base-point CSV (else a SYNTHETIC one is written)")
    parser.add_argument("--stages", action="store_true", help="the per-stage table (in this process)")
    parser.add_argument("--workers", type=int, default=1, help="threads of the analysis in --stages (default 1)")
    parser.add_argument("--cli-args", default="", help="more arguments of jumper analyze, e.g. '--workers 1'")
    args = parser.parse_args()
    if args.stages:
        with tempfile.TemporaryDirectory() as tmp:
            record = args.record or make_record(Path(tmp) / "long.csv", args.frames)
            print("\n".join(stages(record, Path(tmp) / "out", args.workers)))
    else:
        print("\n".join(long_trial(args.frames, args.repeat, args.record, tuple(args.cli_args.split()))))


if __name__ == "__main__":
    main()
