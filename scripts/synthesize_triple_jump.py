"""Benchmark (not in CI): the whole hop-step-jump as one predictive direct-collocation problem.

Approach flight 0.10 s, hop (right; heel, flat, ball), hop flight (free, 0.30-0.70 s), step (right), step flight
(free, 0.25-0.60 s), jump (left), 0.30 s of the jump's flight (jumper.synthesis.phases.triple_jump), solved by
jumper.synthesis.ocp with IPOPT's log on stdout as progress. Prints the problem's size, iterations, wall time, the
constraint figures measured on the returned nodes with jumper's numpy code, and the peak vertical reaction per
contact beside the paper's; ``--out DIR`` also writes the solution's JSON there (atomically; nothing on failure).
The defaults are ``jumper.synthesis.ocp.triple_jump_problem`` (what ``jumper synthesize`` solves: a relaxed first
stage, then the knee, torque-sign and distance terms). The report adds the stance knee flexion, the share of each
contact with knee-extension and ankle plantar-flexion torques, the speed lost per contact, the estimated distance
and the nodes where the analysis' static optimization (wrapped paths, 0.6 MPa, no reserves) is feasible.

    python scripts/synthesize_triple_jump.py [--out DIR] [--start JSON] [--relaxed] [--report JSON]
"""

import argparse
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from jumper.analysis.pipeline import inverse_dynamics
from jumper.errors import JumperError
from jumper.model.kinematics import p_from_q, rigid_velocity_acceleration
from jumper.model.loading import load_model
from jumper.model.names import LEG_JOINTS
from jumper.model.vocabulary import SUPPORT_LABELS, Status, Support
from jumper.recordings.writers import write_text
from jumper.synthesis import phases
from jumper.synthesis.contact_checks import foot_landmarks
from jumper.synthesis.ocp import Settings, Weights, solve, to_json
from jumper.synthesis.ranges import anatomical_angles, range_violations
from jumper.synthesis.solution import solution_from_json

PAPER_PEAKS = (3.54, 4.62, 5.14)  # Blajer et al. 2013 Sect. 4.4: peak vertical reaction [BW] of phases 1-3
PAPER_DISTANCE = 14.3  # Blajer et al. 2013 Sect. 4.4: "the distance about 14.3 m"
LANDING_COM_HEIGHT = phases.LANDING_COM_HEIGHT


def positive_fraction(t, x):
    """Share of the time span of t (n,) in which the piecewise-linear x (n,) is > 0."""
    fine = np.linspace(t[0], t[-1], 2001)
    return float(np.mean(np.interp(fine, t, x) > 0))


def technique_lines(model, schedule, sol) -> list[str]:
    """Knee flexion, torque signs, speed loss, distance and static-optimization feasibility (issue 13's list)."""
    from jumper.analysis.pipeline import inverse_dynamics
    from jumper.model.kinematics import centre_of_mass

    _, p_ddot = rigid_velocity_acceleration(model, sol.q, sol.v, sol.a)
    ids = inverse_dynamics(model, p_from_q(model, sol.q), p_ddot, [SUPPORT_LABELS[c] for c in sol.support],
                           muscles=True)
    c, c_dot, _ = centre_of_mass(model, sol.q, sol.v, sol.a)
    angles = anatomical_angles(model, sol.q)
    lines, heels = [], []
    for contact in schedule.contacts:
        first, last = schedule.index(contact.subphases[0]), schedule.index(contact.subphases[-1])
        k = np.arange(schedule.start[first], schedule.start[last] + schedule.subphases[last].intervals + 1)
        _, knee, ankle = LEG_JOINTS[contact.side]
        ok = np.mean(ids.status[k] == Status.OK)
        heels.append(foot_landmarks(model, sol.q[k[:1]], contact.side)["heel"][0, 0])
        lines.append(f"{contact.kind}: knee flexion max {angles[f'{contact.side}_knee'][k].max():.1f} deg; knee "
                     f"extension torque > 0 in {100 * positive_fraction(sol.t[k], sol.tau[k, knee]):.0f} %, ankle "
                     f"plantar flexion in {100 * positive_fraction(sol.t[k], -sol.tau[k, ankle]):.0f} % of the contact; "
                     f"speed {c_dot[k[0], 0]:.2f} -> {c_dot[k[-1], 0]:.2f} m/s (lost {c_dot[k[0], 0] - c_dot[k[-1], 0]:.2f}; "
                     f"published ~1.0); static optimization feasible (no reserves) at {100 * ok:.0f} % of its nodes")
    k_to = len(sol.t) - 1
    while sol.support[k_to] == Support.FLIGHT:
        k_to -= 1
    vy, y0 = c_dot[k_to, 1], c[k_to, 1] - LANDING_COM_HEIGHT
    t_fall = (vy + np.sqrt(vy**2 + 2 * 9.81 * y0)) / 9.81
    landing = c[k_to, 0] + c_dot[k_to, 0] * t_fall
    steps = np.diff([*heels, landing])
    lines.append(f"distance ~{landing:.2f} m (paper {PAPER_DISTANCE}; centre of mass down to {LANDING_COM_HEIGHT} m "
                 f"after the last take-off); hop / step / jump {' / '.join(f'{x:.2f}' for x in steps)} m "
                 f"({' : '.join(f'{100 * x / landing:.1f}' for x in steps)} %)")
    return lines


def report(model, schedule, sol) -> list[str]:
    """Lines of figures measured on the solution's nodes (jumper's numpy kinematics and inverse dynamics)."""
    st = sol.stats
    G = model.weight
    lines = [f"status {st['return_status']}: {st['iterations']} iterations, {st['wall_seconds']:.1f} s wall "
             f"({st['build_seconds']:.1f} s to build), {st['nodes']} nodes, {st['variables']} variables, "
             f"{st['constraints']} constraints, largest violation {st['constraint_violation']:.1e}"]
    _, p_ddot = rigid_velocity_acceleration(model, sol.q, sol.v, sol.a)
    ids = inverse_dynamics(model, p_from_q(model, sol.q), p_ddot, [SUPPORT_LABELS[c] for c in sol.support],
                           muscles=False)
    stance = sol.support != Support.FLIGHT
    lines.append(f"|lambda(jumper) - lambda(OCP)| at stance nodes: "
                 f"{np.abs(ids.ground_reaction - sol.reaction)[stance].max() / G:.1e} BW; flight residual "
                 f"{np.abs(ids.residual[~stance]).max() / G:.1e} BW")
    for n, contact in enumerate(schedule.contacts):
        first, last = schedule.index(contact.subphases[0]), schedule.index(contact.subphases[-1])
        k = np.arange(schedule.start[first], schedule.start[last] + schedule.subphases[last].intervals + 1)
        marks = foot_landmarks(model, sol.q[k], contact.side)
        R = sol.reaction[k]
        loaded = R[:, 1] > 0.1 * G
        times = [sol.durations[name] for name in contact.subphases]
        drift = max(np.ptp(marks[p][[j for j, kk in enumerate(k) if p in schedule.pinned(kk)], 0])
                    for p in ("heel", "toe"))
        lines.append(f"{contact.kind} ({contact.side}): contact {sum(times):.3f} s (heel {times[0]:.3f}, flat "
                     f"{times[1]:.3f}, ball {times[2]:.3f}); peak R_y {R[:, 1].max() / G:.2f} BW (paper "
                     f"{PAPER_PEAKS[n]:.2f}); peak |R_x| {np.abs(R[:, 0]).max() / G:.2f} BW; friction needed "
                     f"{np.max(np.abs(R[loaded, 0]) / R[loaded, 1]):.2f}; pinned drift {drift * 1e3:.1e} mm")
    lowest = min(foot_landmarks(model, sol.q, side)[p][:, 1].min() for side in ("right", "left")
                 for p in ("heel", "P", "toe"))
    lines.append(f"lowest foot point {lowest * 1e3:.2e} mm; joint ranges: "
                 f"{'; '.join(range_violations(model, sol.q, sol.t)) or 'all within'}")
    lines.append("durations: " + ", ".join(f"{k} {v:.3f}" for k, v in sol.durations.items()))
    return lines + technique_lines(model, schedule, sol)


def from_json(path: Path):
    """Return the arrays and figures of a solution JSON (ocp.to_json) as attributes, for ``--report``."""
    data = json.loads(path.read_text())
    out = SimpleNamespace(**{k: np.asarray(data[k], dtype=float) for k in ("t", "q", "v", "a", "tau", "forces",
                                                                          "reaction", "stresses")})
    out.support = np.asarray(data["support"], dtype=int)
    out.durations, out.stats = data["durations"], data["stats"]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, nargs=3, default=(3, 7, 8), help="heel, flat, ball intervals")
    parser.add_argument("--flight-intervals", type=int, default=8)
    parser.add_argument("--max-iter", type=int, default=3000)
    parser.add_argument("--tracking", type=float, default=Weights.tracking, help="weight of the technique term")
    parser.add_argument("--out", type=Path, default=None, help="folder for the solution's JSON")
    parser.add_argument("--distance", type=float, nargs=2, default=phases.DISTANCE_WINDOW,
                        help="window of the estimated distance [m] (default: phases.DISTANCE_WINDOW)")
    parser.add_argument("--no-distance", action="store_true", help="without the distance term")
    parser.add_argument("--distance-weight", type=float, default=Weights.distance, help="weight of the distance term")
    parser.add_argument("--force-curvature", type=float, default=Weights.force_curvature,
                        help="weight of the node forces' curvature term (the bundled jump's solution: 3)")
    parser.add_argument("--vy-tolerance", type=float, default=phases.FULL_TAKEOFF_VY_TOLERANCE,
                        help="half-width of the take-off vertical-speed windows [m/s]")
    parser.add_argument("--single-stage", action="store_true", help="skip the relaxed first stage")
    parser.add_argument("--relaxed", action="store_true", help="without the plausibility constraints")
    parser.add_argument("--start", type=Path, default=None, help="start from this solution JSON (same schedule)")
    parser.add_argument("--report", type=Path, default=None, help="report on this solution JSON instead of solving")
    args = parser.parse_args(argv)
    model = load_model()
    schedule = phases.triple_jump(tuple(args.intervals), args.flight_intervals, args.vy_tolerance)
    if args.report is not None:
        for line in report(model, schedule, from_json(args.report)):
            print(line)
        return 0
    try:
        weights = Weights(tracking=args.tracking, distance=args.distance_weight, force_curvature=args.force_curvature)
        distance = None if args.no_distance else tuple(args.distance)
        start = None if args.start is None else solution_from_json(args.start)
        sol = solve(model, schedule, Settings(max_iter=args.max_iter, print_level=5, weights=weights,
                                              distance=distance, staged=not (args.single_stage or args.relaxed),
                                              plausible=not args.relaxed),
                    start)
    except JumperError as exc:
        print(f"FAILED: {exc}")
        return 1
    for line in report(model, schedule, sol):
        print(line)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = write_text(args.out / "triple_jump_ocp.json", json.dumps(to_json(sol, model)))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
