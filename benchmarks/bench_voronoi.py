"""Speed of `simulate voronoi` (Brownian dynamics), against a naive baseline, in one run.

Settings of issue 3: dt = 0.01, kT = 0.005, p0 = 4, gamma0 = 0.2, strip types; N = 1600
and N = 10^4.  Prints, for each N:

* interfacelab steps/s and cell-steps/s on 1 thread and on all threads (target: >= 1.7e6
  cell-steps/s on one thread, 2x cellGPU's CPU path of ~8.5e5; >= 1.6x with 2 threads);
* the naive baseline timed in the same run: scipy.spatial.Delaunay of the points and their
  periodic images every step plus NumPy forces (tests/naive_voronoi.py), and the ratio
  (target >= 6x);
* peak resident memory of a run writing 10^3 frames at N = 10^4 (frames stream to disk);
* the start-up of a second `simulate voronoi` (numba cache): time to its first step.

With ``--busy`` every timing runs while a busy loop holds one core (as in
benchmarks/bench_vertex.py); ``--threads-only`` times interfacelab alone at N = 10^4, on 1
thread and on all, for the table over threading layers in docs/performance.md (the layer
as Numba picks it, ``NUMBA_THREADING_LAYER``; idle OpenMP threads sleep as in the
commands unless ``--raw-threading``).

    python benchmarks/bench_voronoi.py [--quick] [--busy] [--threads-only] [--raw-threading]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SETTINGS = dict(dt=0.01, kt=0.005, p0=4.0, gamma0=0.2)


def make_sim(n: int, seed: int = 1):
    from interfacelab.models.voronoi_dynamics import (
        VoronoiSimulation,
        random_positions,
        strip_types,
    )

    box = float(np.sqrt(n))
    pos = random_positions(n, box, seed)
    sim = VoronoiSimulation(pos, strip_types(pos, box), box, seed=seed, **SETTINGS)
    sim.relax(50)  # leave the Poisson start's near-degenerate triangles behind
    return sim


def time_interfacelab(n: int, threads: int, seconds: float) -> float:
    import numba

    numba.set_num_threads(threads)
    sim = make_sim(n)
    sim.run(20)  # warm
    steps = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        sim.run(20)
        steps += 20
    return steps / (time.perf_counter() - t0)


def busy_core(active: bool):
    """A busy loop on one core while active (benchmarks/bench_vertex.py)."""
    from benchmarks.bench_vertex import busy_core as busy

    return busy(active)


def time_naive(n: int, seconds: float) -> float:
    from benchmarks.naive_voronoi_numpy import naive_step

    sim = make_sim(n)
    pos = sim.positions.copy()
    rng = np.random.default_rng(0)
    steps = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds or steps < 2:
        pos = naive_step(
            pos,
            sim.types,
            sim.box,
            dt=SETTINGS["dt"],
            kt=SETTINGS["kt"],
            gamma0=SETTINGS["gamma0"],
            p0=SETTINGS["p0"],
            rng=rng,
        )
        steps += 1
    return steps / (time.perf_counter() - t0)


def peak_rss_run(n_frames: int, length: float) -> dict:
    code = (
        "import json, resource, sys\n"
        "from interfacelab.workflows.simulate import simulate_voronoi_file\n"
        f"r = simulate_voronoi_file(sys.argv[1], length={length}, kt=0.005, gamma0=0.2, "
        f"steps={n_frames - 1}, save_every=1, progress=False)\n"
        "r['peak_rss_mb'] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024\n"
        "print(json.dumps(r))\n"
    )
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            [sys.executable, "-c", code, os.path.join(d, "m.h5")],
            capture_output=True,
            text=True,
            check=True,
        )
        res = json.loads(out.stdout)
        res["file_mb"] = os.path.getsize(os.path.join(d, "m.h5")) / 2**20
    return res


def startup_seconds() -> list[float]:
    times = []
    with tempfile.TemporaryDirectory() as d:
        for k in range(2):
            t0 = time.perf_counter()
            subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "interfacelab",
                    "simulate",
                    "voronoi",
                    "--length",
                    "20",
                    "--steps",
                    "1",
                    "--save-every",
                    "1",
                    "-o",
                    os.path.join(d, f"s{k}.h5"),
                ],
                check=True,
                capture_output=True,
            )
            times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    import numba

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter timings, no memory run")
    ap.add_argument("--busy", action="store_true", help="time while another process spins")
    ap.add_argument(
        "--raw-threading",
        action="store_true",
        help="leave OMP_WAIT_POLICY as the environment has it (no interfacelab default)",
    )
    ap.add_argument("--threads-only", action="store_true", help="interfacelab at N = 10^4 only")
    args = ap.parse_args()
    if not args.raw_threading:  # as the commands do: idle OpenMP threads sleep
        from interfacelab.threads import configure_threading

        configure_threading()
    secs = 1.5 if args.quick else 4.0
    threads = numba.config.NUMBA_NUM_THREADS
    print(
        f"numba {numba.__version__}, {os.cpu_count()} CPUs, settings {SETTINGS}, "
        f"load average {os.getloadavg()[0]:.2f} at start"
        + (", one core held by a busy loop" if args.busy else "")
    )
    print(f"{'N':>6s} {'threads':>7s} {'steps/s':>10s} {'cell-steps/s':>13s}  note")
    for n in (10_000,) if args.threads_only else (1600, 10_000):
        with busy_core(args.busy):
            one = time_interfacelab(n, 1, secs)
            print(f"{n:6d} {1:7d} {one:10.1f} {one * n:13.3e}  interfacelab")
            if threads > 1:
                many = time_interfacelab(n, threads, secs)
                print(
                    f"{n:6d} {threads:7d} {many:10.1f} {many * n:13.3e}  interfacelab "
                    f"({many / one:.2f}x one thread)"
                )
            if not args.threads_only:
                naive = time_naive(n, secs)
                print(
                    f"{n:6d} {1:7d} {naive:10.1f} {naive * n:13.3e}  naive: scipy Delaunay "
                    f"every step + NumPy forces; interfacelab 1 thread is {one / naive:.1f}x"
                )
    numba.set_num_threads(threads)
    wait = os.environ.get("OMP_WAIT_POLICY", "unset")
    print(f"numba threading layer: {numba.threading_layer()} (OMP_WAIT_POLICY {wait})")
    if not args.quick and not args.threads_only:
        for n_frames in (100, 1000):
            r = peak_rss_run(n_frames, 100.0)
            print(
                f"memory: {r['frames']} frames at N = {r['n_cells']}: "
                f"peak RSS {r['peak_rss_mb']:.0f} MB,"
                f" file {r['file_mb']:.0f} MB, {r['cell_steps_per_second']:.3e} cell-steps/s "
                "including a frame and a checkpoint written every step"
            )
        t = startup_seconds()
        print(
            f"start-up of `simulate voronoi --steps 1` (L = 20): first {t[0]:.2f} s, "
            f"second (numba cache) {t[1]:.2f} s"
        )


if __name__ == "__main__":
    main()
