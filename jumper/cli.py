"""The ``jumper`` command line: ``triple-jump``, ``phase``, ``model scale``, ``model urdf``, ``view``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from jumper.errors import JumperError


def _positive(kind):
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
        return value

    return parse


def _nonnegative(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return value


def _parser():
    parser = argparse.ArgumentParser(prog="jumper", description="Planar inverse dynamics of jumps (Blajer 2013).")
    sub = parser.add_subparsers(dest="command", required=True)

    def synth_options(p):
        p.add_argument("--out", default="out/triple_jump", help="output folder (default: %(default)s)")
        p.add_argument("--rate", type=_positive(float), default=100.0, help="marker rate [Hz] (default 100)")
        p.add_argument("--noise-mm", type=_nonnegative, default=0.0, help="marker noise [mm] (default 0)")
        p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
        p.add_argument("--cutoff", type=_positive(float), default=10.0, help="Butterworth cut-off [Hz] (default 10)")
        p.add_argument("--reserve-weight", type=_positive(float), default=None,
                       help="penalized reserve torques in the static optimization [MPa^3 per (N m)^2] (e.g. 0.1: "
                            "reserves of 0.02 N m at most where the muscles suffice; default: flag frames they cannot "
                            "carry)")

    tj = sub.add_parser("triple-jump", help="the whole SYNTHETIC triple jump: three phases, plots, CSV, summary")
    synth_options(tj)
    ph = sub.add_parser("phase", help="one phase of the SYNTHETIC triple jump")
    ph.add_argument("name", choices=("hop", "step", "jump"))
    synth_options(ph)

    model = sub.add_parser("model", help="write model files")
    msub = model.add_subparsers(dest="model_command", required=True)
    sc = msub.add_parser("scale", help="a conforming URDF from de Leva (1996) for a subject")
    sc.add_argument("--mass", type=_positive(float), required=True, help="body mass [kg]")
    sc.add_argument("--height", type=_positive(float), required=True, help="standing height [m]")
    sc.add_argument("--sex", choices=("male", "female"), required=True)
    sc.add_argument("--out", required=True, help="URDF file to write")
    sc.add_argument("--with-muscles", action="store_true",
                    help="also write <stem>_muscles.toml: the paper's muscle geometry scaled by segment lengths")
    ur = msub.add_parser("urdf", help="regenerate a URDF from an anthropometry TOML file")
    ur.add_argument("anthropometry", help="TOML file (format: models/blajer2013_subject.toml)")
    ur.add_argument("--out", required=True, help="URDF file to write")

    an = sub.add_parser("analyze", help="a recording: markers (+ plates) -> results.csv, summary, panels")
    an.add_argument("input", help=".trc / .c3d markers, or a base-point .csv")
    an.add_argument("--mapping", help="marker mapping TOML (models/mappings/)")
    an.add_argument("--forces", help="OpenSim .mot with the plates")
    an.add_argument("--mass", type=_positive(float), help="subject mass [kg] (with --height: a scaled model)")
    an.add_argument("--height", type=_positive(float), help="subject height [m]")
    an.add_argument("--sex", choices=("male", "female"), default="male")
    an.add_argument("--cutoff", type=_positive(float), default=10.0, help="Butterworth cut-off [Hz] (default 10)")
    an.add_argument("--out", help="output folder (default out/<input stem>)")
    an.add_argument("--reserve-weight", type=_positive(float), default=None,
                    help="penalized reserve torques in the static optimization (default: flag infeasible frames)")

    view = sub.add_parser("view", help="meshcat playback of a result folder (needs the 'viewer' extra)")
    view.add_argument("result_dir")
    view.add_argument("--html", help="write a self-contained HTML page instead of serving")
    return parser


def _write_muscles(scaled, urdf_path: Path):
    from jumper.model.deleva import muscle_ratios
    from jumper.model.loading import MODELS_DIR
    from jumper.model.muscle_set import write_scaled_muscle_file

    write_scaled_muscle_file(MODELS_DIR / "blajer2013_subject_muscles.toml", muscle_ratios(scaled),
                             urdf_path.with_name(urdf_path.stem + "_muscles.toml"))


def main(argv=None) -> int:
    """Entry point of the ``jumper`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except JumperError as exc:
        print(f"jumper: error: {exc}", file=sys.stderr)
        return 2


def _dispatch(args) -> int:
    if args.command in ("triple-jump", "phase"):
        from jumper.synthesis.run import run

        phases = ("hop", "step", "jump") if args.command == "triple-jump" else (args.name,)
        out = Path(args.out) if args.command == "triple-jump" or args.out != "out/triple_jump" else Path("out") / args.name
        summaries, sol, _ = run(out, phases, args.rate, args.noise_mm, args.seed, args.cutoff,
                                reserve_weight=args.reserve_weight)
        print((out / "summary.md").read_text(encoding="utf-8"))
        print(f"outputs in {out}/ (markers.csv, results.csv, <phase>/panels.png, results.csv, summary.json)")
        return 0
    if args.command == "model":
        from jumper.model.urdf_writer import write_urdf

        if args.model_command == "scale":
            from jumper.model.deleva import scale_model

            scaled = scale_model(args.mass, args.height, args.sex)
            path = write_urdf(scaled, args.out)
            if args.with_muscles:
                _write_muscles(scaled, path)
        else:
            from jumper.model.anthropometry import read_anthropometry

            path = write_urdf(read_anthropometry(args.anthropometry), args.out)
        import jumper

        m = jumper.load_model(path)
        print(f"wrote {path} ({m.mass:.2f} kg); it loads as a conforming model")
        return 0
    if args.command == "analyze":
        import tempfile

        import jumper
        from jumper.analysis import analyze_recording

        model = jumper.load_model()
        if args.mass or args.height:
            if not (args.mass and args.height):
                raise JumperError("--mass and --height go together")
            from jumper.model.deleva import scale_model
            from jumper.model.urdf_writer import write_urdf

            path = Path(tempfile.mkdtemp()) / "subject.urdf"
            scaled = scale_model(args.mass, args.height, args.sex)
            write_urdf(scaled, path)
            _write_muscles(scaled, path)
            model = jumper.load_model(path)
        _, out = analyze_recording(model, args.input, args.mapping, args.forces, args.cutoff, args.out,
                                   reserve_weight=args.reserve_weight)
        print((out / "summary.txt").read_text(encoding="utf-8") + f"outputs in {out}/")
        return 0
    if args.command == "view":
        from jumper.viewer import view_results

        return view_results(args.result_dir, args.html)
    return 1


if __name__ == "__main__":
    sys.exit(main())
