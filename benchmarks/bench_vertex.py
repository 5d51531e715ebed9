"""Speed of the vertex model (Brownian dynamics), against a NumPy baseline, in one run.

Settings: Brownian, dt = 0.01, kT = 0.005, p0 = 4, gamma0 = 0.2 (once per heterotypic
edge), strip types, T1 threshold 0.01 (the default); N = 1600 and N = 10^4 from a Poisson
start relaxed by 50 steepest-descent steps.  Prints, for each N (best of 3 timings):

* interfacelab (``VertexSimulation.run``: move, T1s, forces) steps/s and cell-steps/s on
  1 thread and on all threads.  Targets: >= 6e6 cell-steps/s on one thread at both sizes
  (2x cellGPU's measured CPU vertex model, 2.7e6-3.1e6); >= 1.6x with 2 threads.  Below
  ``PARALLEL_MIN_CELLS`` the forces run serially by default, so at N = 1600 the forced
  parallel kernels are timed too;
* the NumPy baseline timed in the same run (benchmarks/naive_vertex_numpy.py: vectorised
  NumPy forces and integrator, T1s by interfacelab's ``apply_t1``), and the ratio
  interfacelab 1 thread / NumPy (no numeric target set; reported);
* with ``--cellgpu BENCH``, cellGPU's CPU path timed in the same run: BENCH is the
  ``benchCPU.out`` driver of cellGPU's vertex model with the same settings (50 relaxation
  steps, 200 warm-up steps, then timed Brownian steps on one OpenMP thread; it prints one
  ``RESULT {json}`` line), run TRIALS times; the ratio interfacelab 1 thread / cellGPU
  (target >= 6x) is of the best timings of each;
* with ``--busy``, every timing runs while a busy loop holds one core (a second process
  spinning, bounded in time): how the threading layer copes with a shared machine.  The
  threading layer is chosen as Numba chooses it (``NUMBA_THREADING_LAYER``), and idle
  OpenMP threads sleep as in the commands (``interfacelab.threads.configure_threading``:
  ``OMP_WAIT_POLICY=PASSIVE`` unless set; ``--raw-threading`` leaves the environment's
  policy, or libgomp's default, alone); ``--threads-only`` times interfacelab alone at
  N = 10^4 (for the table over layers in docs/performance.md).

Timings are wall clock, best of TRIALS.

    python benchmarks/bench_vertex.py [--quick] [--cellgpu PATH] [--busy] [--threads-only]
                                      [--raw-threading]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SETTINGS = dict(dt=0.01, kt=0.005, p0=4.0, gamma0=0.2)
TARGET_ONE_THREAD = 6e6  # cell-steps/s
TARGET_SPEEDUP = 1.6
TRIALS = 3


def make_sim(n: int, seed: int = 1):
    from interfacelab.models.vertex_dynamics import VertexSimulation
    from interfacelab.models.vertex_network import vertex_network_from_points
    from interfacelab.models.voronoi_dynamics import random_positions, strip_types

    box = float(np.sqrt(n))
    pos = random_positions(n, box, seed)
    net = vertex_network_from_points(pos, box)
    sim = VertexSimulation(net, strip_types(pos, box), seed=seed, dynamics="brownian", **SETTINGS)
    sim.relax(50)  # leave the Poisson start's shortest edges behind
    return sim


def best_rate(step_chunk, chunk: int, seconds: float) -> float:
    """Best of TRIALS timings of ``step_chunk()`` (``chunk`` steps each), in steps/s."""
    best = 0.0
    for _ in range(TRIALS):
        steps = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds or steps < 2 * chunk:
            step_chunk()
            steps += chunk
        best = max(best, steps / (time.perf_counter() - t0))
    return best


@contextlib.contextmanager
def busy_core(active: bool, seconds: float = 600.0):
    """While active, a second process spins on one core (it stops by itself after
    ``seconds``, and is ended when the block ends)."""
    if not active:
        yield
        return
    code = f"import time\nt = time.time() + {seconds}\nwhile time.time() < t:\n    pass\n"
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        time.sleep(0.2)
        yield
    finally:
        proc.kill()
        proc.wait()


def time_cellgpu(bench: str, n: int, steps: int) -> float:
    """Best of TRIALS cell-steps/s of cellGPU's CPU vertex model (``benchCPU.out``)."""
    best = 0.0
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [bench, "-m", "vertex", "-n", str(n), "-r", "50", "-w", "200", "-t", str(steps)]
    cmd += ["-g", str(SETTINGS["gamma0"]), "-p", str(SETTINGS["p0"]), "-v", str(SETTINGS["kt"])]
    cmd += ["-e", str(SETTINGS["dt"]), "-c", "1"]
    for _ in range(TRIALS):
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True).stdout
        line = [row for row in out.splitlines() if row.startswith("RESULT ")][-1]
        best = max(best, json.loads(line[len("RESULT ") :])["cell_steps_per_second"])
    return best


def time_interfacelab(sim, threads: int, seconds: float, parallel: bool | None = None) -> float:
    import numba

    from interfacelab.models.vertex import PARALLEL_MIN_CELLS

    numba.set_num_threads(threads)
    default = sim.n_cells >= PARALLEL_MIN_CELLS
    sim.model.parallel = default if parallel is None else parallel
    sim.run(20)  # warm (compiles on first use)
    try:
        return best_rate(lambda: sim.run(20), 20, seconds)
    finally:
        sim.model.parallel = default


def time_numpy(sim, seconds: float) -> float:
    from benchmarks.naive_vertex_numpy import naive_vertex_step

    net = sim.network
    net = replace(
        net,
        vertices=net.vertices.copy(),
        vertex_vertices=net.vertex_vertices.copy(),
        vertex_cells=net.vertex_cells.copy(),
        cell_vertices=net.cell_vertices.copy(),
        cell_counts=net.cell_counts.copy(),
    )
    rng = np.random.default_rng(0)
    kw = dict(
        dt=SETTINGS["dt"],
        kt=SETTINGS["kt"],
        gamma0=SETTINGS["gamma0"],
        p0=SETTINGS["p0"],
        rng=rng,
        t1_length=sim.t1_length,
    )
    naive_vertex_step(net, sim.types, **kw)  # warm
    return best_rate(lambda: naive_vertex_step(net, sim.types, **kw), 1, seconds)


def main() -> None:
    import numba

    from interfacelab.models.vertex import PARALLEL_MIN_CELLS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter timings")
    ap.add_argument("--cellgpu", metavar="PATH", help="cellGPU's benchCPU.out, timed beside")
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
    secs = 0.7 if args.quick else 2.0
    threads = numba.config.NUMBA_NUM_THREADS
    sizes = (10_000,) if args.threads_only else (1600, 10_000)
    print(
        f"numba {numba.__version__}, {os.cpu_count()} CPUs, settings {SETTINGS}, "
        f"best of {TRIALS} x {secs:g} s, load average {os.getloadavg()[0]:.2f} at start"
        + (", one core held by a busy loop" if args.busy else "")
    )
    print(f"{'N':>6s} {'threads':>7s} {'steps/s':>10s} {'cell-steps/s':>13s}  note")
    for n in sizes:
        sim = make_sim(n)
        with busy_core(args.busy):
            one = time_interfacelab(sim, 1, secs)
            ok = "meets" if one * n >= TARGET_ONE_THREAD else "below"
            print(
                f"{n:6d} {1:7d} {one:10.1f} {one * n:13.3e}  interfacelab "
                f"({ok} target {TARGET_ONE_THREAD:.0e})"
            )
            if threads > 1:
                many = time_interfacelab(sim, threads, secs)
                mode = "parallel" if n >= PARALLEL_MIN_CELLS else "serial forces (default)"
                print(
                    f"{n:6d} {threads:7d} {many:10.1f} {many * n:13.3e}  interfacelab, {mode} "
                    f"({many / one:.2f}x one thread; target >= {TARGET_SPEEDUP}x)"
                )
                if n < PARALLEL_MIN_CELLS:
                    forced = time_interfacelab(sim, threads, secs, parallel=True)
                    print(
                        f"{n:6d} {threads:7d} {forced:10.1f} {forced * n:13.3e}  interfacelab, "
                        f"parallel forced ({forced / one:.2f}x one thread)"
                    )
            numba.set_num_threads(threads)
            if args.cellgpu:
                steps = max(200, int(round(one * secs)))
                cg = time_cellgpu(args.cellgpu, n, steps)
                print(
                    f"{n:6d} {1:7d} {cg / n:10.1f} {cg:13.3e}  cellGPU CPU path ({steps} steps); "
                    f"interfacelab 1 thread is {one * n / cg:.2f}x (target >= 6x)"
                )
            if not args.threads_only:
                naive = time_numpy(sim, secs)
                print(
                    f"{n:6d} {1:7d} {naive:10.1f} {naive * n:13.3e}  NumPy baseline (vectorised "
                    f"forces + apply_t1); interfacelab 1 thread is {one / naive:.1f}x"
                )
        print(f"{'':6s} {'':7s} T1s so far in the interfacelab run: {sim.n_t1}")
    numba.set_num_threads(threads)
    wait = os.environ.get("OMP_WAIT_POLICY", "unset")
    print(
        f"numba threading layer: {numba.threading_layer()} (OMP_WAIT_POLICY {wait}); "
        f"load average {os.getloadavg()[0]:.2f} at end"
    )


if __name__ == "__main__":
    main()
