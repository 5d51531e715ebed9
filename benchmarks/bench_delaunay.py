"""Benchmark of the kept-Delaunay triangulation; prints figures (no assertions).

    python benchmarks/bench_delaunay.py                 # N = 1600 and 10^4
    python benchmarks/bench_delaunay.py --sizes 400 1600 --steps 5000

For each size and configuration, the points make Brownian moves of
sigma = sqrt(2 kT dt) per coordinate (kT = 0.005, dt = 0.01: 0.01 at unit density) and the
triangulation is repaired after each step with ``DelaunayState.repair``; only the repair
is timed (the moves are not).  Configurations:

``poisson``
    Free points, uniformly random (the worst case: thin triangles, many flips).
``hex-stiff``, ``hex-soft``
    Points tethered to the sites of a hexagonal lattice (a stand-in for a confluent
    sheet, solid-like and fluid-like): each step relaxes the offset from the site by a
    fraction 0.01 (rms offset 0.07 spacing) or 0.0005 (rms offset 0.32) before the
    Brownian move; the box is the nearest square (the lattice strained by a few per cent).

Figures: µs per cell per repair call (mean over the timed steps, Python call and the
rare replays included), µs per cell of the check pass alone (the kernel on points that
did not move: every triangle and edge tested, nothing flipped), flips per step per 1000
cells, replays (steps where a point jumped across an edge) and rebuilds per 1000 steps;
then the rebuild from scratch with ``build_periodic_delaunay`` (scipy.spatial.Delaunay
on the periodic images) in the same run, and its ratio to one repair.
"""

import argparse
import math
import time

import numpy as np

from interfacelab.models import _delaunay_kernels as _k
from interfacelab.models.delaunay import DelaunayState
from interfacelab.models.triangulation import build_periodic_delaunay

KT = 0.005
DT = 0.01
SIGMA = math.sqrt(2.0 * KT * DT)
#: Relaxation per step of the offset from the lattice site, per configuration.
TETHERS = {"poisson": None, "hex-stiff": 0.01, "hex-soft": 0.0005}


def hex_sites(n):
    """About n sites of a hexagonal lattice in a square box of side ~sqrt(n)."""
    ny = 2 * max(2, round(math.sqrt(n / math.sqrt(3.0) * 2.0) / 2))  # even: periodic rows
    nx = max(4, round(n / ny))
    box = float(nx)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    sites = np.column_stack([(i + 0.5 * (j % 2)).ravel(), (j * box / ny).ravel()])
    return sites, box


def _wrap(d, box):
    return d - box * np.round(d / box)


def run_case(kind, n, steps, warmup, seed):
    rng = np.random.default_rng(seed)
    tether = TETHERS[kind]
    if tether is None:
        box = math.sqrt(n)
        pos = rng.random((n, 2)) * box
        sites = None
    else:
        sites, box = hex_sites(n)
        n = sites.shape[0]
        rms = SIGMA / math.sqrt(tether * (2.0 - tether))  # stationary offset
        pos = (sites + rms * rng.standard_normal(sites.shape)) % box
    state = DelaunayState(pos, box)

    def move():
        nonlocal pos
        if sites is not None:
            pos -= tether * _wrap(pos - sites, box)
        pos += SIGMA * rng.standard_normal(pos.shape)
        pos %= box

    for _ in range(warmup):
        move()
        state.repair(pos)
    flips0, rebuilds0, replays0 = state.n_flips, state.n_rebuilds, state.n_replays
    elapsed = 0.0
    for _ in range(steps):
        move()
        t0 = time.perf_counter()
        state.repair(pos)
        elapsed += time.perf_counter() - t0
    flips = state.n_flips - flips0
    rebuilds = state.n_rebuilds - rebuilds0
    replays = state.n_replays - replays0

    # Check pass alone: the kernel on unchanged points (nothing to flip).
    reps = max(20, 200_000 // n)
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(reps):
            _k._repair(pos, box, state.triangles, state.tri_nbr, state._stack, state._in_stack)
        best = min(best, (time.perf_counter() - t0) / reps)

    # Rebuild from scratch, same points.
    t_build = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        build_periodic_delaunay(pos, box)
        t_build = min(t_build, time.perf_counter() - t0)

    per_call = elapsed / steps
    print(
        f"{kind:<10} {n:>6} {steps:>6} {1e6 * per_call / n:>10.4f} {1e6 * best / n:>10.4f} "
        f"{flips / steps / n * 1000:>11.2f} {1000 * replays / steps:>9.1f} "
        f"{1000 * rebuilds / steps:>9.2f} {1e6 * t_build / n:>10.2f} {t_build / per_call:>8.0f}"
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1600, 10_000])
    parser.add_argument("--steps", type=int, default=None, help="timed steps (default 2e7 / N)")
    parser.add_argument("--warmup", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    # Compile (or load the cache) outside the timings.
    warm = np.random.default_rng(0).random((100, 2)) * 10.0
    DelaunayState(warm, 10.0).repair(warm)
    print(
        f"Brownian moves sigma = sqrt(2 kT dt) = {SIGMA:.3g} (kT = {KT}, dt = {DT}), unit "
        "density, one thread"
    )
    print(
        f"{'config':<10} {'N':>6} {'steps':>6} {'repair':>10} {'check':>10} "
        f"{'flips/step':>11} {'replays':>9} {'rebuilds':>9} {'scipy':>10} {'ratio':>8}"
    )
    print(
        f"{'':<10} {'':>6} {'':>6} {'us/cell':>10} {'us/cell':>10} {'/1000 cells':>11} "
        f"{'/1000 st':>9} {'/1000 st':>9} {'us/cell':>10} {'scipy/rep':>8}"
    )
    for n in args.sizes:
        steps = args.steps or max(200, 20_000_000 // n)
        for kind in TETHERS:
            run_case(kind, n, steps, args.warmup, args.seed)


if __name__ == "__main__":
    main()
