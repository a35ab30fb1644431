"""MoorPy 1.3.0 on a farm deck, for the ratio in `msqs bench` (its farm section, issue 14).

    python benches/moorpy_farm.py DECK [--g G] [--samples N]

Builds the deck's system in MoorPy with tests/python/moorpy_bodies.py (coupled bodies, fixed
anchors, no Connect nodes), then times what msqs bench times for msqs on the same deck: a warm
step (every body moved 0.1 m in x, out and back: Body.setPosition + System.solveEquilibrium,
line tolerance 1e-9 m as in the MoorPy check) and the analytic coupled stiffness
(getCoupledStiffnessA). Prints one JSON object: medians in microseconds, the body loads at rest
(for msqs bench to compare its own with) and MoorPy's version.
"""
import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
import moorpy_bodies as mb  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("deck")
    p.add_argument("--depth", type=float, default=320.0)
    p.add_argument("--rho", type=float, default=1025.0)
    p.add_argument("--g", type=float, default=9.81)
    p.add_argument("--samples", type=int, default=21)
    a = p.parse_args()
    import moorpy

    deck = mb.read_deck(a.deck, depth=a.depth)
    ms = mb.build_system(deck, depth=a.depth, rho=a.rho, g=a.g)
    rest = mb.r6_of(deck, {})
    moved = mb.r6_of(deck, {bid: (0.1, 0, 0, 0, 0, 0) for bid, _, _ in deck["bodies"]})
    loads = mb.solve(ms, rest)
    warm = []
    for k in range(a.samples):
        t = time.perf_counter()
        mb.solve(ms, moved if k % 2 == 0 else rest)
        warm.append(time.perf_counter() - t)
    mb.solve(ms, rest)
    stiff = []
    for _ in range(a.samples):
        t = time.perf_counter()
        mb.stiffness_analytic(ms)
        stiff.append(time.perf_counter() - t)
    print(json.dumps({
        "moorpy": moorpy.__version__ if hasattr(moorpy, "__version__") else "1.3.0",
        "bodies": len(deck["bodies"]),
        "warm_us": 1e6 * statistics.median(warm),
        "stiffness_us": 1e6 * statistics.median(stiff),
        "loads": np.asarray(loads).tolist(),
    }))


if __name__ == "__main__":
    main()
