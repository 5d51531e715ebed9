"""Where the vertex model's Brownian step spends its time, and what a step costs besides.

For N = 1600 and 10^4 (the settings of ``bench_vertex.py``, one thread, serial forces),
prints the wall-clock ns per cell-step of, best of 20 interleaved bursts:

* ``run``: the whole step, ``VertexSimulation.run`` (compiled loop over many steps);
* ``forces``: ``VertexSimulation._compute_forces`` (areas, perimeters, vertex forces);
* ``move``: the Brownian move with its noise (``_brownian_move``, on a copy);
* ``t1 scan, every vertex`` and ``t1 scan, bounded``: ``_find_short_edges`` without and
  with the bound of the compiled loop (shortest edge at the last forces >= threshold
  + 0.06, about twice a step's largest move here), and the fraction of vertices the
  bound leaves to test.

Then the per-step cost that does not grow with N: ``run`` timed (CPU time) at N = 100,
400, 1600 and 6400, and the line through the N = 100 and 400 points extrapolated to N = 0.

    python benchmarks/profile_vertex_step.py

Not part of CI; docs/performance.md gives its output.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def _best(fns: dict, n: int, rounds: int = 20, reps: int = 30) -> dict:
    best = {k: math.inf for k in fns}
    for _ in range(rounds):
        for key, (fn, steps) in fns.items():
            t0 = time.perf_counter()
            for _ in range(reps):
                fn()
            best[key] = min(best[key], (time.perf_counter() - t0) / reps / steps * 1e9 / n)
    return best


def stages(n: int) -> None:
    from bench_vertex import make_sim

    from interfacelab.models import _t1_kernels as tk
    from interfacelab.models._integrators import _brownian_move

    sim = make_sim(n)
    sim.model.parallel = False
    sim.run(100)
    net, m = sim.network, sim.model
    pos, forces, stats = net.vertices.copy(), m.forces.copy(), sim._move_stats.copy()
    noise = math.sqrt(2.0 * sim.kt * sim.dt)
    bound = sim.t1_length + 0.06
    scan = (net.vertices, net.vertex_vertices, sim.box, sim.t1_length, m.shortest_edges)
    fns = {
        "run": (lambda: sim.run(10), 10),
        "forces": (sim._compute_forces, 1),
        "move": (
            lambda: _brownian_move(
                pos, forces, sim.box, sim.dt, noise, sim.seed, 5, sim._states, *sim._zig, stats
            ),
            1,
        ),
        "t1 scan, every vertex": (lambda: tk._find_short_edges(*scan, math.inf), 1),
        "t1 scan, bounded": (lambda: tk._find_short_edges(*scan, bound), 1),
    }
    best = _best(fns, n)
    left = float(np.mean(m.shortest_edges < bound))
    row = ", ".join(f"{k} {v:.1f}" for k, v in best.items())
    print(f"N = {n}: ns per cell-step: {row}; bound leaves {left:.1%} of the vertices")


def fixed_cost() -> None:
    from bench_vertex import make_sim

    sizes, us = (100, 400, 1600, 6400), []
    for n in sizes:
        sim = make_sim(n)
        sim.model.parallel = False
        sim.run(100)
        best = math.inf
        for _ in range(5):
            t0 = time.process_time()
            sim.run(500)
            best = min(best, (time.process_time() - t0) / 500)
        us.append(best * 1e6)
        print(f"N = {n}: {us[-1]:.1f} us per step, {best * 1e9 / n:.1f} ns per cell-step")
    # the two smallest sizes, where the fixed part weighs most (the larger ones vary with
    # the caches and the machine's load by more than the fixed part)
    slope = (us[1] - us[0]) / (sizes[1] - sizes[0])
    intercept = us[0] - slope * sizes[0]
    print(f"N = 100 to 400: {1e3 * slope:.1f} ns per cell-step + {intercept:.1f} us per step")


def main() -> None:
    import numba

    numba.set_num_threads(1)
    for n in (1600, 10_000):
        stages(n)
    fixed_cost()


if __name__ == "__main__":
    main()
