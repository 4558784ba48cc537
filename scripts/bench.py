"""Benchmarks: jumper's stages in microseconds per frame, as ratios to baselines measured in the same run.

Baselines: a plain Python loop of ``pin.rnea`` over the same frames (the Pinocchio floor for one dynamics
evaluation per frame) and, for static optimization, SciPy's SLSQP on the same problems. Prints a table and, with
``--markdown FILE``, writes it. Figures are medians over ``--repeat`` runs with the spread (min-max).

Usage: python scripts/bench.py [--quick] [--markdown docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
import tracemalloc

import bench_batch  # the scripts beside this one (python scripts/bench.py puts their folder on the path)
import bench_long
import bench_short
import numpy as np

from jumper.model.vocabulary import Status


def timed(fn, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out), min(out), max(out)


def motion(model, n, seed=0):
    """Near-standing random motion on the right foot, balanced (the muscles can carry it)."""
    from jumper.model.kinematics import p_from_q, q_from_p, rigid_velocity_acceleration
    from jumper.model.postures import balance_over_contact, standing_posture

    rng = np.random.default_rng(seed)
    q0, _ = q_from_p(model, standing_posture(model)[None])
    q0 = balance_over_contact(model, q0[0])
    q = q0 + rng.normal(scale=0.02, size=(n, 16))
    v = rng.normal(scale=0.3, size=(n, 16))
    a = rng.normal(scale=0.5, size=(n, 16))
    p = p_from_q(model, q)
    _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
    return q, v, a, p, p_ddot


def uncertainty_bench(repeat=3, samples=200, frames=200):
    """Uncertainty bands of a shared trial: ``samples`` Monte Carlo samples of its first ``frames`` frames.

    The treadmill run of Hamner et al. (2010), subject 2 (60 Hz, support from its plates: flight, right, left),
    analysed once for its base points; then :func:`jumper.analysis.uncertainty.uncertainty` with and without the
    one-at-a-time sensitivity samples, median (min-max) of ``repeat`` calls after a warm-up. Returns the table's
    lines (a note when the shared data folder ``../shared/data`` beside the clone is absent).
    """
    from pathlib import Path

    import jumper
    from jumper.analysis.uncertainty import uncertainty
    from jumper.recordings.mapping import MAPPINGS_DIR

    data = Path(__file__).resolve().parents[2] / "shared" / "data" / "hamner2010-treadmill-run"
    head = ["| uncertainty bands (issue 16 goal: 200 samples of a 200-frame trial <= 5 s) | samples x frames | "
            "s (median) | spread s | muscle frames solved |", "|---|---:|---:|---:|---:|"]
    if not data.is_dir():
        return head + [f"| (no {data}: not measured) | | | | |"]
    a = jumper.analyze(data / "subject02_running.trc", mapping=MAPPINGS_DIR / "hamner2010_run.toml",
                       forces=data / "subject02_running_grf.mot", mass=65.9, height=1.83)
    t, sup = a.solution.time[:frames], a.schedule[:frames]
    points = {k: v[:frames] for k, v in a.points.items()}
    model = a.solution.model
    rows = []
    for label, m in (("bands only", 0), ("bands + sensitivity (7 groups one at a time)", None)):
        uncertainty(model, t, points, sup, samples=samples, seed=0, sensitivity_samples=m)  # warm-up
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            r = uncertainty(model, t, points, sup, samples=samples, seed=0, sensitivity_samples=m)
            times.append(time.perf_counter() - t0)
        single = (sup == 1) | (sup == 2)
        solved = r.valid[single, r.names.index("m2_force")].sum() / (samples * single.sum())
        extra = f" + {7 * r.sensitivity_samples}" if r.sensitivity_samples else ""
        rows.append(f"| {label} | {samples}{extra} x {frames} | {statistics.median(times):.2f} | "
                    f"{min(times):.2f}-{max(times):.2f} | {100 * solved:.0f} % |")
    return head + rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer frames and repetitions (CI smoke run)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--markdown", help="write the results table to this file")
    parser.add_argument("--million", action="store_true", help="also 10^6 frames (chunked), time and peak memory")
    parser.add_argument("--scaling", help="only the scaling run 10^2-10^6 frames; write its plot to this PNG")
    parser.add_argument("--largest", type=int, default=1_000_000, help="largest frame count of the scaling run")
    parser.add_argument("--workers", type=int, default=2,
                        help="threads of the scaling run (the library's default is 1; the CLI uses the cores, at most 4)")
    parser.add_argument("--batch", action="store_true",
                        help="only the batch goals (issue 16): `jumper batch` of examples/shared_trials.toml with 1 and 2 "
                             "workers against one cold `jumper analyze` per trial (scripts/bench_batch.py)")
    parser.add_argument("--fast-trial", action="store_true",
                        help="only the fast-trial goals (issue 16): cold load_model, cold `jumper analyze` of the "
                             "shared drop jumps with plots, 200 / 1000 frames against rnea; with --million, the "
                             "command on a 10^6-frame base-point CSV")
    args = parser.parse_args(argv)
    if args.fast_trial:
        return fast_trial(args.repeat, args.markdown, args.million)
    if args.batch:
        text = bench_batch.batch_bench(repeat=args.repeat)
        print(text)
        if args.markdown:
            with open(args.markdown, "a", encoding="utf-8") as fh:
                fh.write("\n## Batches (`python scripts/bench.py --batch`)\n\n" + text + "\n")
        return text
    if args.scaling:
        return scaling(args.scaling, args.largest, args.markdown, args.workers)

    import pinocchio as pin

    import jumper
    from jumper.dynamics.static_optimization import static_optimization

    model = jumper.load_model()
    pm = model.pin_model
    data = pm.createData()
    sizes = [1, 100, 1000] if args.quick else [1, 100, 10_000, 100_000]
    repeat = 2 if args.quick else args.repeat
    rows = []

    for n in sizes:
        q, v, a, p, p_ddot = motion(model, n)
        r = 1 if n >= 100_000 else repeat

        def rnea_loop(n=n, q=q, v=v, a=a):
            for k in range(n):
                pin.rnea(pm, data, q[k], v[k], a[k])

        base = timed(rnea_loop, r)
        det = timed(lambda p=p, p_ddot=p_ddot: jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False), r)
        full = timed(lambda p=p, p_ddot=p_ddot: jumper.inverse_dynamics(model, p, p_ddot, "right"), r) if n <= 10_000 else None
        tracemalloc.start()
        jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        rows.append(("determinate (Eq. 15)", n, det, base, peak))
        if full is not None:
            rows.append(("determinate + muscles + SO + reactions", n, full, base, None))
        if n == sizes[-2]:  # the other stages alone, at the largest size that also ran the full pipeline
            rows += _stages(model, n, q, v, a, p, p_ddot, base, r)

    # static optimization alone, against SLSQP on the same problems
    from scipy.optimize import minimize

    n_so = 1000 if args.quick else 10_000
    q, v, a, p, p_ddot = motion(model, n_so, seed=1)
    sol = jumper.inverse_dynamics(model, p, p_ddot, "right")
    arms, tau = sol.moment_arms, sol.joint_torques[:, [7, 8, 9]]
    ms = model.muscles
    so = timed(lambda: static_optimization(arms, tau, ms.areas, ms.stress_min, ms.stress_max), repeat)
    res = static_optimization(arms, tau, ms.areas, ms.stress_min, ms.stress_max)
    H = arms * ms.areas * 1e6
    n_slsqp = 200

    def slsqp():
        for k in range(n_slsqp):
            minimize(lambda s: np.sum(s**3), np.full(9, 0.3), jac=lambda s: 3 * s**2, method="SLSQP",
                     bounds=[(0.01, 0.6)] * 9,
                     constraints=[{"type": "eq", "fun": lambda s, k=k: H[k] @ s - tau[k], "jac": lambda s, k=k: H[k]}],
                     options={"ftol": 1e-12, "maxiter": 500})

    sl = timed(slsqp, 1)
    sl_per = sl[0] / n_slsqp

    def proxsuite_sqp():
        """SQP on the cubic cost with proxsuite QP subproblems (Newton model 3 s^2 d + 3 s d^2), 200 frames."""
        import proxsuite

        worst = 0.0
        for k in range(n_slsqp):
            s = np.full(9, 0.3)
            qp = proxsuite.proxqp.dense.QP(9, 3, 0, True)  # with box constraints
            qp.settings.eps_abs = 1e-10
            qp.settings.eps_rel = 0.0
            for it in range(50):
                P = np.diag(6.0 * s)
                g = 3.0 * s**2
                if it == 0:
                    qp.init(P, g, H[k], tau[k] - H[k] @ s, None, None, None, 0.01 - s, 0.6 - s)
                else:
                    qp.update(P, g, H[k], tau[k] - H[k] @ s, None, None, None, 0.01 - s, 0.6 - s)
                qp.solve()
                d = qp.results.x
                s = np.clip(s + d, 0.01, 0.6)
                if np.abs(d).max() < 1e-10:
                    break
            worst = max(worst, float(np.abs(s - res.sigma[k] / 1e6).max()) if np.isfinite(res.sigma[k]).all() else 0.0)
        return worst

    t0 = time.perf_counter()
    sqp_diff = proxsuite_sqp()
    sqp_per = (time.perf_counter() - t0) / n_slsqp
    unconverged = int(np.sum(res.status == Status.NOT_CONVERGED))
    infeasible = int(np.sum(res.status == Status.INFEASIBLE))

    lines = [
        f"Machine: {platform.machine()}, {platform.processor() or 'cpu'}, Python {platform.python_version()}, "
        f"numpy {np.__version__}, pin {pin.__version__}; {repeat} repetitions (median, min-max).",
        "",
        "| stage | frames | µs/frame (median) | spread µs/frame | rnea loop µs/frame | ratio to rnea loop | peak memory |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, n, t, b, peak in rows:
        mem = f"{peak / 1e6:.1f} MB" if peak is not None else ""
        lines.append(f"| {name} | {n} | {t[0] / n * 1e6:.2f} | {t[1] / n * 1e6:.2f}-{t[2] / n * 1e6:.2f} | "
                     f"{b[0] / n * 1e6:.2f} | {t[0] / b[0]:.2f} | {mem} |")
    lines += [
        "",
        "| static optimization (cubic, Eq. 19) | frames | µs/frame | SLSQP µs/frame (200 frames) | speed-up |"
        " not converged | infeasible (flagged, proven by a Farkas certificate or LP) |",
        "|---|---:|---:|---:|---:|---:|---:|",
        f"| semismooth dual Newton, vectorized | {n_so} | {so[0] / n_so * 1e6:.2f} | {sl_per * 1e6:.0f} | "
        f"{sl_per / (so[0] / n_so):.0f}x | {unconverged} | {infeasible} |",
        "",
        f"proxsuite SQP (QP subproblems with proxqp, 200 frames): {sqp_per * 1e6:.0f} µs/frame, "
        f"{sqp_per / (so[0] / n_so):.0f}x slower than ours; largest stress difference to ours {sqp_diff:.1e} MPa.",
    ]
    lines += ["", *uncertainty_bench(repeat)]
    try:
        import tempfile

        from jumper.export.peers import peer_generalized_forces

        n_peer = 200
        q, v, a, p, p_ddot = motion(model, n_peer, seed=2)
        with tempfile.TemporaryDirectory() as tmp:
            peers = peer_generalized_forces(model, q, v, a, tmp)
        ours = timed(lambda: jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False), repeat)[0] / n_peer
        lines += ["", "| inverse dynamics, same states (200 frames) | µs/frame | ours is faster by |", "|---|---:|---:|",
                  f"| jumper (Eq. 15, batch) | {ours * 1e6:.1f} | 1x |",
                  f"| biorbd 1.12 InverseDynamics (Python loop) | {peers['biorbd_us']:.1f} | "
                  f"{peers['biorbd_us'] / (ours * 1e6):.0f}x |",
                  f"| OpenSim 4.6 InverseDynamicsSolver (Python loop, incl. setting the state) | {peers['opensim_us']:.1f} | "
                  f"{peers['opensim_us'] / (ours * 1e6):.0f}x |"]
    except ImportError:
        lines += ["", "(peers not installed: pip install -e .[peers] for the biorbd / OpenSim rows)"]
    if args.million:
        n = 1_000_000
        q, v, a, p, p_ddot = motion(model, n, seed=3)
        del q, v, a
        tracemalloc.start()
        t0 = time.perf_counter()
        big = jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False)
        elapsed = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        lines += ["", f"10^6 frames, determinate (chunks of 50 000): {elapsed:.1f} s, peak traced memory "
                      f"{peak / 1e9:.2f} GB (inputs p, p_ddot: {2 * p.nbytes / 1e9:.2f} GB; results included)."]
        del big
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        from pathlib import Path

        # replace this table, keep the sections other runs appended (## Side by side ..., ## Scaling ...)
        path = Path(args.markdown)
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        rest = old[old.index("\n## ") + 1 :] if "\n## " in old else ""
        path.write_text("# Benchmarks\n\nGenerated by `python scripts/bench.py --markdown docs/benchmarks.md`.\n\n"
                        + text + "\n\n" + rest, encoding="utf-8")
    # a physical residual, so the benchmark cannot pass on garbage: muscles reproduce the torques
    assert np.nanmax(sol.torque_balance_error()) < 1e-6


def _stages(model, n, q, v, a, p, p_ddot, base, repeat):
    """Rows for p -> q, muscle geometry and joint reactions alone (same frames as the rnea baseline)."""
    from jumper.dynamics.determinate import segment_loads
    from jumper.dynamics.joint_reactions import leg_joint_reactions
    from jumper.dynamics.muscle_paths import leg_muscle_geometry
    from jumper.model.kinematics import joint_and_com_positions, q_from_p, segment_angles

    theta = segment_angles(model, q)
    O, _ = joint_and_com_positions(model, q[:, :2], theta)
    geo = leg_muscle_geometry(model, O, theta, "right")
    F_seg, _ = segment_loads(model, p_ddot)
    forces = np.full((n, 9), 100.0)
    R = np.zeros((n, 2))
    return [("p -> q (Eq. 2 inverted)", n, timed(lambda: q_from_p(model, p), repeat), base, None),
            ("muscle geometry (paths, B_sigma'')", n, timed(lambda: leg_muscle_geometry(model, O, theta, "right"), repeat),
             base, None),
            ("joint reactions (Eq. 20)", n,
             timed(lambda: leg_joint_reactions(model, "right", F_seg, R, geo.segment_forces(forces)), repeat), base, None)]


def _peak(fn, repeat=1):
    """(median s, peak traced memory [bytes], result, min s, max s): ``repeat`` timed calls, then one traced call."""
    median, lo, hi = timed(fn, repeat)
    tracemalloc.start()
    out = fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return median, peak, out, lo, hi


def scaling(png, largest, markdown=None, workers=2):
    """Time and peak memory from 10^2 to ``largest`` frames (median of 5 runs to 10^4, 3 at 10^5, 1 at 10^6) against rnea.

    Stages: the determinate solve alone; the whole pipeline from a marker file (read the CSV, base points -> p,
    Butterworth, accelerations, determinate, muscle paths, static optimization, joint reactions; chunked). One-time
    costs (imports) are paid by a warm-up call on 100 frames before timing.
    """
    import tempfile

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pinocchio as pin

    import jumper
    from jumper.analysis.coordinates import analyze_points
    from jumper.recordings.markers_csv import read_markers_csv, write_markers_csv
    from jumper.synthesis.truth import synthetic_markers

    model = jumper.load_model()
    pm = model.pin_model
    data = pm.createData()
    sizes = [n for n in (100, 1000, 10_000, 100_000, 1_000_000) if n <= largest]
    from jumper.export.peers import smooth_single_support
    from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration

    rows = []
    q, _, _, _, _ = motion(model, 100, seed=5)
    analyze_points(model, np.arange(100) / 200.0, synthetic_markers(model, q), np.full(100, "right"), synthetic=True)
    for n in sizes:
        # a smooth motion (the pipeline differentiates the markers: white noise would make every frame infeasible)
        t, q, v, a = smooth_single_support(model, duration=n / 200.0, rate=200.0, seed=4)
        p = p_from_q(model, q)
        _, p_ddot = rigid_velocity_acceleration(model, q, v, a)
        repeat = 5 if n <= 10_000 else 3 if n <= 100_000 else 1  # short runs are noisier; one run of 10^6 takes ~40 s

        def rnea_loop(n=n, q=q, v=v, a=a):
            for k in range(n):
                pin.rnea(pm, data, q[k], v[k], a[k])

        rnea = timed(rnea_loop, repeat)[0]
        det = _peak(lambda p=p, p_ddot=p_ddot: jumper.inverse_dynamics(model, p, p_ddot, "right", muscles=False,
                                                                      workers=workers), repeat)
        pts = synthetic_markers(model, q)
        del v, a, p, p_ddot
        with tempfile.TemporaryDirectory() as tmp:
            path = write_markers_csv(f"{tmp}/markers.csv", t, pts, np.full(n, "right"), "SYNTHETIC benchmark motion")
            del pts

            def from_file(path=path):
                tt, points, support, _ = read_markers_csv(path)
                return analyze_points(model, tt, points, support, synthetic=True, workers=workers)

            full = _peak(from_file, repeat)
        ok = full[2].status == Status.OK
        assert np.max(full[2].torque_balance_error()[ok]) < 1e-6  # muscles reproduce the torques in every solved frame
        flagged = {Status(k).label: int(c) for k, c in zip(*np.unique(full[2].status[~ok], return_counts=True), strict=True)}
        print(f"{n:>8} frames flagged: {flagged or 'none'}", flush=True)
        rows.append((n, rnea, det[0], det[1], full[0], full[1], int((~ok).sum()), full[3], full[4], repeat))
        print(f"{n:>8} frames: rnea loop {rnea / n * 1e6:.2f}, determinate {det[0] / n * 1e6:.2f}, "
              f"pipeline from file {full[0] / n * 1e6:.2f} µs/frame; peak {det[1] / 1e6:.0f} / {full[1] / 1e6:.0f} MB",
              flush=True)
    r = np.array([row[:7] for row in rows])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax1.loglog(r[:, 0], r[:, 1] / r[:, 0] * 1e6, "o-", label="pin.rnea Python loop (floor)")
    ax1.loglog(r[:, 0], r[:, 2] / r[:, 0] * 1e6, "o-", label="determinate (Eq. 15)")
    ax1.loglog(r[:, 0], r[:, 4] / r[:, 0] * 1e6, "o-", label="whole pipeline from a marker file")
    ax1.set_xlabel("frames")
    ax1.set_ylabel("µs / frame")
    ax1.legend(fontsize=8)
    ax2.loglog(r[:, 0], r[:, 3] / 1e6, "o-", label="determinate")
    ax2.loglog(r[:, 0], r[:, 5] / 1e6, "o-", label="whole pipeline from a marker file")
    ax2.set_xlabel("frames")
    ax2.set_ylabel("peak traced memory [MB]")
    ax2.legend(fontsize=8)
    fig.suptitle("jumper scaling (SYNTHETIC slow single-support motion, 200 Hz, median of 5 runs to 10^4, 3 at 10^5, 1 at 10^6)")
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    lines = ["", "## Scaling (`python scripts/bench.py --scaling docs/benchmarks_scaling.png`)", "",
             f"Machine: {platform.machine()}, Python {platform.python_version()}; {workers} worker thread(s) "
             "(`workers=`); medians of the runs stated; SYNTHETIC motion.",
             "", "| frames | runs | rnea loop µs/frame | determinate µs/frame | ratio | peak MB | pipeline from file "
             "µs/frame (min-max) | ratio | peak MB | flagged frames |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, rn, dt, dm, ft, fm, fl, lo, hi, reps in rows:
        lines.append(f"| {int(n)} | {reps} | {rn / n * 1e6:.2f} | {dt / n * 1e6:.2f} | {dt / rn:.2f} | {dm / 1e6:.0f} | "
                     f"{ft / n * 1e6:.2f} ({lo / n * 1e6:.1f}-{hi / n * 1e6:.1f}) | {ft / rn:.2f} | {fm / 1e6:.0f} | "
                     f"{fl} |")
    lines += ["", "![scaling](benchmarks_scaling.png)", ""]
    text = "\n".join(lines)
    print(text)
    if markdown:
        with open(markdown, "a", encoding="utf-8") as fh:
            fh.write(text)
    return rows


# ---- the fast trial end to end (issue 16 item 4) ---------------------------------------------------------------
_COLD_LOAD = ("import time; t0 = time.perf_counter(); import jumper; jumper.load_model(); "
              "print(time.perf_counter() - t0)")
# what `jumper analyze` of a shared trial cannot avoid importing: the stack's modules its path uses (the Butterworth
# filter, gap filling by cubic splines, the linear programs that prove a frame infeasible, the panels' Agg canvas)
_STACK_IMPORTS = ("import numpy, pinocchio, scipy.signal, scipy.interpolate, scipy.optimize, matplotlib.figure, "
                  "matplotlib.collections, matplotlib.backends.backend_agg")
_SHARED_TRIALS = ("DJ1", "DJAsym1")  # OpenCap subject 4 drop jumps, 2.7 and 2.5 s at 100 Hz, with plates


def _child(cmd, env=None):
    """Run ``cmd`` in a fresh process: (wall s, its largest resident set [bytes], stdout, CPU s).

    Fails on a non-zero exit. The CPU time (user + system) is what the process itself cost: on a machine shared with
    other work the wall time also holds the waits for a core.
    """
    import resource
    import subprocess

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{done.stderr[-2000:]}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # ru_maxrss: KB on Linux, the largest child so far
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    peak = after.ru_maxrss if after.ru_maxrss > before.ru_maxrss else float("nan")
    return wall, peak * 1024, done.stdout, cpu


def fast_trial(repeat=5, markdown=None, million=False):
    """Measure the goals of a fast trial, each a median (min-max) of ``repeat`` fresh processes or calls.

    * first ``load_model`` in a fresh process: from before ``import jumper`` to its return (in-process clock), and the
      whole process (interpreter start to exit);
    * ``jumper analyze`` of the shared drop jumps DJ1 and DJAsym1 with plates, mapping and de Leva model, plots
      included, one cold process each (the shared data folder ``../shared/data`` beside the clone);
    * the whole analysis of 200 and 1000 frames from a base-point CSV (read, p, filter, Eq. 21, Eq. 15, muscles,
      static optimization, reactions) against a Python loop of ``pin.rnea`` on the same frames, interleaved;
    * with ``million``: ``jumper analyze`` of a 10^6-frame SYNTHETIC base-point CSV (wall and resident peak).
    """
    import os
    import sys
    import tempfile
    from pathlib import Path


    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root))
    # a cold process, not an uncompiled package: an installed jumper has its bytecode (pip compiles it at install, an
    # editable install writes it at the first import), so the children may write theirs and one warm-up run does
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    py = sys.executable
    _child([py, "-c", "import jumper.cli"], env)
    lines = [f"Machine: {platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} cores; load "
             f"average {os.getloadavg()[0]:.1f} at the start; medians (min-max) of {repeat}.", "",
             "| goal | measured | target |", "|---|---:|---:|"]

    def spread(xs, unit="s", scale=1.0):
        xs = [x * scale for x in xs]
        return f"{statistics.median(xs):.3g} {unit} ({min(xs):.3g}-{max(xs):.3g})"

    loads = [_child([py, "-c", _COLD_LOAD], env) for _ in range(repeat)]
    lines.append(f"| first `load_model` in a fresh process (import jumper + load) | "
                 f"{spread([float(out) for _, _, out, _ in loads])} | <= 0.2 s |")
    lines.append(f"| the same, whole process (interpreter start to exit): wall; CPU | "
                 f"{spread([w for w, _, _, _ in loads])}; {spread([c for _, _, _, c in loads])} | |")
    stack = [_child([py, "-c", _STACK_IMPORTS], env) for _ in range(repeat)]
    lines.append(f"| the stack's imports alone (numpy, pinocchio, scipy.signal/interpolate/optimize, matplotlib Agg), "
                 f"whole process: wall; CPU | {spread([w for w, _, _, _ in stack])}; "
                 f"{spread([c for _, _, _, c in stack])} | (floor of the next rows) |")
    data = root.parent / "shared" / "data" / "opencap-subject4-dropjump"
    if data.is_dir():
        mapping = root / "jumper" / "models" / "mappings" / "opencap_subject4.toml"
        for name in _SHARED_TRIALS:
            with tempfile.TemporaryDirectory() as out:
                cmd = [py, "-m", "jumper.cli", "analyze", str(data / f"{name}.trc"), "--mapping", str(mapping),
                       "--forces", str(data / f"{name}_grf.mot"), "--mass", "60.03", "--height", "1.68",
                       "--out", out]
                runs = [_child(cmd, env) for _ in range(repeat)]
                assert (Path(out) / "panels.png").is_file()
            lines.append(f"| `jumper analyze {name}.trc` cold, with plots: wall; CPU | {spread([r[0] for r in runs])}; "
                         f"{spread([r[3] for r in runs])} | <= 1.0 s |")
    else:
        lines.append(f"| `jumper analyze` of the shared trials | (no {data}) | <= 1.0 s |")
    # the whole analysis against the rnea loop, CPU time, interleaved (scripts/bench_short.py)
    lines += ["", "Whole analysis of a SYNTHETIC base-point CSV (read, p, filter, Eq. 21, Eq. 15, muscles, static "
              "optimization, reactions) against a Python loop of `pin.rnea` on the same frames (goals: <= 15x at 200 "
              "frames, <= 10x from 10^3 on):", ""]
    lines += bench_short.short_record(sizes=(200, 1000, 10_000), repeat=max(repeat, 7))
    if million:  # the command on 10^6 frames, wall, CPU and memory (scripts/bench_long.py; goal < 60 s, < 2 GB)
        lines += ["", *bench_long.long_trial(1_000_000, repeat=1)]
    text = "\n".join(lines)
    print(text)
    if markdown:
        with open(markdown, "a", encoding="utf-8") as fh:
            fh.write("\n## A fast trial end to end (`python scripts/bench.py --fast-trial`)\n\n" + text + "\n")
    return lines


if __name__ == "__main__":
    main()
