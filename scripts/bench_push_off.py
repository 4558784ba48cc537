"""CPU time (user + sys) of building the committed triple jump's pieces: python scripts/bench_push_off.py [REPS].

``bench(reps)`` returns the per-repetition CPU seconds of :func:`jumper.synthesis.committed.build_pieces` on the
committed nodes (jumper/data/triple_jump/ocp_nodes.json), for the integrator's scripts/bench.py. Run it with another
tree on PYTHONPATH to compare (e.g. the tree before the push-off correction).
"""

import os
import sys


def bench(reps: int = 2) -> list[float]:
    """Return the CPU time [s] (user + sys of this process) of each of ``reps`` builds of the committed motion."""
    from jumper.model.loading import load_model
    from jumper.synthesis.committed import build_pieces
    from jumper.synthesis.committed_files import read_nodes

    model = load_model()
    nodes = read_nodes(model)[0]
    out = []
    for _ in range(reps):
        start = os.times()
        build_pieces(model, nodes)
        end = os.times()
        out.append((end.user - start.user) + (end.system - start.system))
    return out


if __name__ == "__main__":
    times = bench(int(sys.argv[1]) if len(sys.argv) > 1 else 2)
    print(f"build_pieces CPU s per repetition: {', '.join(f'{x:.1f}' for x in times)} (load {os.getloadavg()[0]:.2f})")
