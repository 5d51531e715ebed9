"""Per-cell cost of the Voronoi force kernel (``VoronoiForces.compute``).

Run from the repository root::

    python benchmarks/bench_voronoi_forces.py                 # N = 1600 and 10^4
    python benchmarks/bench_voronoi_forces.py -n 400 1600 -r 7

Configuration: the square lattice plus uniform jitter of 0.3 spacings, cells numbered
row by row and typed in two strips, gamma0 = 0.2; the triangulation is built once
(``build_periodic_delaunay``).  The kernel's cost depends on N and on memory locality, so
it is timed with the triangles in scipy's (Qhull's) order and sorted by their lowest
cell index (``--order``).  Prints the best-of-``repeats`` time per call divided by N
(microseconds per cell per call) with 1 and 2 Numba threads, and the speed-up, with
``parallel=True`` (the default from ``PARALLEL_MIN_CELLS`` cells on).  Numba compilation
(or loading from the cache) is excluded from the timings and printed separately.
Timings on a machine shared with other work are meaningless for 2 threads: the load
average is printed.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numba
import numpy as np

from interfacelab.models.triangulation import build_periodic_delaunay, neighbours_from_triangles
from interfacelab.models.voronoi import VoronoiForces


def make_state(n_cells: int, seed: int = 0, jitter: float = 0.3):
    """Jittered square lattice of ``n_cells`` (a square number) cells, strip types."""
    side = round(np.sqrt(n_cells))
    if side * side != n_cells:
        raise SystemExit(f"N must be a square number; got {n_cells}")
    rng = np.random.default_rng(seed)
    g = np.arange(side) + 0.5
    pos = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    pos = (pos + rng.uniform(-jitter, jitter, pos.shape)) % side
    types = (pos[:, 0] >= side / 2).astype(np.int64)
    tri, nbr = build_periodic_delaunay(pos, float(side))
    return np.ascontiguousarray(pos), types, float(side), tri, nbr


def sort_triangles(tri):
    """Triangles sorted by their lowest cell index, and their new neighbour arrays."""
    tri = np.ascontiguousarray(tri[np.argsort(tri.min(axis=1), kind="stable")])
    return tri, neighbours_from_triangles(tri)


def time_compute(model: VoronoiForces, pos, tri, nbr, repeats: int, calls: int) -> float:
    """Best time per call over ``repeats`` batches of ``calls`` calls, in seconds."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            model.compute(pos, tri, nbr)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("-n", "--cells", type=int, nargs="+", default=[1600, 10000])
    parser.add_argument("-r", "--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--order", choices=["qhull", "sorted", "both"], default="both")
    args = parser.parse_args(argv)
    orders = ["qhull", "sorted"] if args.order == "both" else [args.order]

    print(
        f"python {platform.python_version()}, numba {numba.__version__}, "
        f"numpy {np.__version__}, {numba.config.NUMBA_NUM_THREADS} Numba threads available"
    )
    t0 = time.perf_counter()
    pos, types, box, tri, nbr = make_state(100)
    VoronoiForces(100, types, box, gamma0=0.2).compute(pos, tri, nbr)
    print(
        f"compile / cache load: {time.perf_counter() - t0:.2f} s; layer {numba.threading_layer()}"
    )

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    threads = [t for t in args.threads if t <= numba.config.NUMBA_NUM_THREADS]
    for n in args.cells:
        pos, types, box, tri0, nbr0 = make_state(n)
        model = VoronoiForces(n, types, box, gamma0=0.2, parallel=True)
        calls = max(1, 2_000_000 // n)
        for order in orders:
            tri, nbr = (tri0, nbr0) if order == "qhull" else sort_triangles(tri0)
            per_cell = {}
            for nt in threads:
                numba.set_num_threads(nt)
                model.compute(pos, tri, nbr)
                per_cell[nt] = time_compute(model, pos, tri, nbr, args.repeats, calls) / n * 1e6
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
            line = ", ".join(f"{nt} thr {v:.3f} us" for nt, v in per_cell.items())
            extra = ""
            if 1 in per_cell and len(per_cell) > 1:
                top = max(per_cell)
                extra = f"; speed-up x{per_cell[1] / per_cell[top]:.2f} with {top} threads"
            print(f"N = {n:6d}, {order:6s} triangles: per cell per call {line}{extra}")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
