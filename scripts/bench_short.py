"""The fixed cost per call of a short record (issue 16): the whole analysis against a Pinocchio ``rnea`` loop.

``short_record(sizes, repeat)`` returns, for each size N, the CPU time (user + sys, ``time.process_time``) of
reading a SYNTHETIC base-point CSV of N frames at 200 Hz and running :func:`jumper.analysis.coordinates.
analyze_points` on it, and of a Python loop of ``pin.rnea`` over the same N frames, interleaved in one process
(ratios taken in the same run), plus a per-stage split of one call (minimum of many).

``python scripts/bench_short.py`` prints the table; ``--save REF.npz`` stores every output array of the bench
motions (200 and 1000 frames) and of the shared drop jump DJ1, ``--compare REF.npz`` checks the current code
against such a file (largest relative difference, NaN patterns and integer codes identical).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DJ1 = Path(os.environ.get("JUMPER_SHARED", ROOT.parent / "shared")) / "data" / "opencap-subject4-dropjump"
"""The shared drop jumps (``$JUMPER_SHARED``, else the ``shared`` folder beside the clone)."""
MAPPING = ROOT / "jumper" / "models" / "mappings" / "opencap_subject4.toml"


def _bench_csv(model, n, folder):
    from jumper.export.peers import smooth_single_support
    from jumper.recordings.markers_csv import write_markers_csv
    from jumper.synthesis.truth import synthetic_markers

    t, q, v, a = smooth_single_support(model, duration=n / 200.0, rate=200.0, seed=4)
    path = write_markers_csv(f"{folder}/m{n}.csv", t, synthetic_markers(model, q), np.full(n, "right"),
                             "SYNTHETIC benchmark motion")
    return path, q, v, a


def short_record(sizes=(200, 1000), repeat=30, inner=5, clock="cpu"):
    """Ratios whole analysis / ``rnea`` loop, medians (min-max) over ``repeat`` interleaved rounds.

    Parameters
    ----------
    sizes : sequence of int
        Frame counts N of the SYNTHETIC smooth single-support motion at 200 Hz.
    repeat : int
        Interleaved rounds per size.
    inner : int
        Calls per round and per side.
    clock : str
        "cpu" (user + sys of this process, ``time.process_time``: what a shared machine's load disturbs least) or
        "wall" (``time.perf_counter``, as scripts/bench.py --fast-trial).

    Returns
    -------
    list of str
        Markdown table rows: size, analysis [ms], rnea loop [ms], ratio.
    """
    import pinocchio as pin

    import jumper
    from jumper.analysis.coordinates import analyze_points
    from jumper.model.vocabulary import Status
    from jumper.recordings.markers_csv import read_markers_csv

    model = jumper.load_model()
    pm = model.pin_model
    data = pm.createData()
    tick = time.process_time if clock == "cpu" else time.perf_counter
    rows = [f"load average {os.getloadavg()[0]:.1f}; {'CPU time (user+sys)' if clock == 'cpu' else 'wall time'}, "
            f"medians (min-max) of {repeat} rounds of {inner} calls", "",
            "| frames | analysis [ms] | rnea loop [ms] | ratio |", "|---:|---:|---:|---:|"]
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path, q, v, a = _bench_csv(model, n, tmp)
            tt, points, support, _ = read_markers_csv(path)
            analyze_points(model, tt, points, support, synthetic=True)  # warm
            ana, base = [], []
            for _ in range(repeat):
                t0 = tick()
                for _ in range(inner):
                    for k in range(n):
                        pin.rnea(pm, data, q[k], v[k], a[k])
                t1 = tick()
                for _ in range(inner):
                    tt, points, support, _ = read_markers_csv(path)
                    sol = analyze_points(model, tt, points, support, synthetic=True)
                t2 = tick()
                base.append((t1 - t0) / inner)
                ana.append((t2 - t1) / inner)
            ok = sol.status == Status.OK  # what was timed is a solution: Eq. 15's torques balance (round-off)
            assert ok.any() and np.nanmax(sol.torque_balance_error()[ok]) < 1e-6
            ratios = [x / y for x, y in zip(ana, base, strict=True)]
            rows.append(f"| {n} | {1e3 * statistics.median(ana):.2f} | {1e3 * statistics.median(base):.2f} | "
                        f"{statistics.median(ratios):.1f}x ({min(ratios):.1f}-{max(ratios):.1f}) |")
    return rows


def stages(n=200, repeat=200):
    """Per-stage wall time of one call of N frames [ms], minimum of ``repeat`` (a warm process).

    Parameters
    ----------
    n : int
        Frames of the bench motion.
    repeat : int
        Calls per stage; the minimum is reported.

    Returns
    -------
    dict
        Stage name -> minimum time [ms].
    """
    import jumper
    from jumper.analysis.coordinates import coordinates_from_points
    from jumper.analysis.pipeline import inverse_dynamics
    from jumper.dynamics import determinate
    from jumper.dynamics.supporting_leg import analyze_leg
    from jumper.model.names import LEG_JOINTS
    from jumper.model.vocabulary import support_codes
    from jumper.recordings.markers_csv import read_markers_csv

    model = jumper.load_model()
    with tempfile.TemporaryDirectory() as tmp:
        path, *_ = _bench_csv(model, n, tmp)
        t, points, support, _ = read_markers_csv(path)
        p, pdd = coordinates_from_points(model, t, points)
        codes = support_codes(support, n)
        det = determinate.projected(model, p, pdd, codes)
        legs = (det.joint_positions, det.theta, det.joint_torques[:, list(LEG_JOINTS["right"])],
                det.segment_forces, det.ground_reaction[:, :2])
        calls = {
            "read CSV": lambda: read_markers_csv(path),
            "coordinates": lambda: coordinates_from_points(model, t, points),
            "Eq. 15": lambda: determinate.projected(model, p, pdd, codes),
            "leg (muscles, SO, reactions)": lambda: analyze_leg(model, "right", *legs, "cubic", "always", None),
            "inverse_dynamics": lambda: inverse_dynamics(model, p, pdd, support, time=t),
        }
        out = {}
        for name, fn in calls.items():
            best = np.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                fn()
                best = min(best, time.perf_counter() - t0)
            out[name] = 1e3 * best
    return out


def outputs():
    """Every array output of the bench motions (200, 1000 frames) and of DJ1 with plates: {key: array}."""
    import jumper
    from jumper.analysis.coordinates import analyze_points
    from jumper.recordings.markers_csv import read_markers_csv

    model = jumper.load_model()
    found = {}

    def add(prefix, sol):
        for f in fields(sol):
            value = getattr(sol, f.name)
            if isinstance(value, np.ndarray):
                found[f"{prefix}/{f.name}"] = value
        for key, value in (sol.extra or {}).items():
            if isinstance(value, np.ndarray):
                found[f"{prefix}/extra/{key}"] = value
            elif isinstance(value, dict):
                for k, v in value.items():
                    found[f"{prefix}/extra/{key}/{k}"] = np.asarray(v)

    with tempfile.TemporaryDirectory() as tmp:
        for n in (200, 1000):
            path, *_ = _bench_csv(model, n, tmp)
            t, points, support, _ = read_markers_csv(path)
            found[f"bench{n}/points"] = np.stack([points[k] for k in sorted(points)])
            add(f"bench{n}", analyze_points(model, t, points, support, synthetic=True))
    if DJ1.is_dir():
        run = jumper.analyze(DJ1 / "DJ1.trc", mapping=MAPPING, forces=DJ1 / "DJ1_grf.mot", mass=60.03, height=1.68)
        add("DJ1", run.solution)
    return found


def compare(reference, current):
    """Largest relative difference per key, |a - b| / max(|a|, tiny) on finite entries; NaNs must match.

    The static optimization's KKT residuals (``optimality``) are round-off quantities, so they are compared to the
    record's scale instead: |a - b| / (1 + max |joint torque|).

    Parameters
    ----------
    reference, current : dict
        Key -> array, as :func:`outputs` returns.

    Returns
    -------
    dict
        Key -> largest relative difference (``inf`` for a shape, NaN-pattern or integer-code mismatch).
    """
    out = {}
    for key, ref in reference.items():
        cur = current.get(key)
        if cur is None or np.shape(cur) != np.shape(ref):
            out[key] = np.inf
            continue
        ref, cur = np.asarray(ref), np.asarray(cur)
        if ref.dtype.kind not in "fc":
            out[key] = 0.0 if np.array_equal(ref, cur) else np.inf
            continue
        if not np.array_equal(np.isnan(ref), np.isnan(cur)):
            out[key] = np.inf
            continue
        ok = np.isfinite(ref)
        if key.rsplit("/", 1)[-1].startswith("optimality"):
            # KKT residuals are round-off themselves (1e-16 .. 1e-9 N m, MPa^2): relative to the problem's scale,
            # the torques [N m] (primal) and 3 sigma_max^2 ~ 1 MPa^2 (dual), taken as 1 + their largest value
            torques = reference.get(key.split("/", 1)[0] + "/joint_torques")
            scale = 1.0 + (np.nanmax(np.abs(torques)) if torques is not None else 0.0)
        else:
            scale = np.maximum(np.abs(ref[ok]), np.finfo(float).tiny)
        out[key] = float(np.max(np.abs(ref[ok] - cur[ok]) / scale, initial=0.0))
    for key in current.keys() - reference.keys():
        out[key] = np.inf
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", help="store the outputs in this .npz")
    parser.add_argument("--compare", help="compare the outputs with this .npz")
    parser.add_argument("--stages", action="store_true", help="per-stage times of a 200-frame call")
    parser.add_argument("--repeat", type=int, default=30)
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 1000], help="frame counts")
    parser.add_argument("--wall", action="store_true", help="wall time instead of CPU time")
    args = parser.parse_args(argv)
    if args.save:
        np.savez(args.save, **outputs())
        return 0
    if args.compare:
        with np.load(args.compare) as ref:
            diff = compare(dict(ref), outputs())
        worst = max(diff.values())
        for key, d in sorted(diff.items(), key=lambda kv: -kv[1])[:8]:
            print(f"{key}: {d:.3g}")
        print(f"largest relative difference over {len(diff)} arrays: {worst:.3g}")
        return 0 if worst <= 1e-12 else 1
    if args.stages:
        for name, ms in stages().items():
            print(f"{name}: {ms:.3f} ms")
        return 0
    print("\n".join(short_record(args.sizes, repeat=args.repeat, clock="wall" if args.wall else "cpu")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
