"""Shared body of the per-phase scripts: run one phase of the SYNTHETIC triple jump and check its physics."""

import argparse

import numpy as np


def main(name, argv=None):
    from jumper.synthesis.run import phase_window, run

    parser = argparse.ArgumentParser(description=f"Phase '{name}' of the SYNTHETIC triple jump (Blajer 2013 Fig. 8-10)")
    parser.add_argument("--out", default=f"out/{name}")
    parser.add_argument("--noise-mm", type=float, default=0.0)
    args = parser.parse_args(argv)
    summaries, sol, data = run(args.out, (name,), noise_mm=args.noise_mm)
    print(open(f"{args.out}/summary.md", encoding="utf-8").read())
    # physical residual: inside the contact the computed vertical reaction follows the true one
    mask = phase_window(data, name) & (sol.support != "flight")
    err = np.abs(sol.ground_reaction[mask, 1] - data["truth_ground_reaction"][mask, 1]) / sol.body_weight
    print(f"max |R_y - true R_y| in the contact: {err.max():.3f} BW")
    assert err.max() < 1.0, err.max()  # smoothing at 10 Hz rounds the peak and the edges (see docs)
    assert sol.check()["contact_base_residual"] < 1e-6 * sol.body_weight
    return summaries
