"""Commit a predictive triple jump as package data: ``python scripts/commit_triple_jump.py SOLUTION.json``.

SOLUTION.json is ``scripts/synthesize_triple_jump.py --out DIR``'s triple_jump_ocp.json (jumper.synthesis.ocp.to_json)
solved for the bundled model. Builds the exact motion at 100 and 200 Hz (jumper.synthesis.committed) and writes
its files into jumper/data/triple_jump (jumper.synthesis.committed_files: nodes, motion, ground truth, markers,
record; each labelled SYNTHETIC), then prints what the construction changed.
"""

import argparse
import json
import sys
from pathlib import Path

from jumper.errors import JumperError
from jumper.model.loading import load_model
from jumper.synthesis.committed_files import write_committed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("solution", type=Path)
    parser.add_argument("--out", type=Path, default=None, help="folder (default: the package data)")
    parser.add_argument("--match-take-off", action="store_true",
                        help="give each contact the solver's take-off angular momentum (needed by the rate-bounded "
                             "solutions; jumper.synthesis.committed.committed_motion)")
    parser.add_argument("--keep-ranges", action="store_true",
                        help="bend the hinge curves that leave their ranges between the nodes back in "
                             "(jumper.synthesis.range_keeping)")
    args = parser.parse_args(argv)
    model = load_model()
    try:
        doc = json.loads(args.solution.read_text(encoding="utf-8"))
        record = write_committed(model, doc, args.solution.name, args.out, args.match_take_off, args.keep_ranges)
    except (OSError, json.JSONDecodeError, JumperError) as exc:
        print(f"FAILED: {exc}")
        return 1
    print(f"wrote the committed triple jump ({', '.join(f'{r} Hz' for r in record['rates'])})")
    for key, value in record["corrections"].items():
        print(f"{key}: {json.dumps(value)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
