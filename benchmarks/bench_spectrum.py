"""Throughput of compute_spectrum (batched Numba PCHIP + one rfft) against a per-interface loop.

Run from the repository root::

    python benchmarks/bench_spectrum.py                 # periodic interfaces, 100 points -> 100
    python benchmarks/bench_spectrum.py --open          # open interfaces (linear detrend)
    python benchmarks/bench_spectrum.py -m 200000 -r 5

Each interface has 100 raw points at random, non-uniform y; periodic ones are given unwrapped,
starting anywhere in the period (so the kernel wraps and rotates them).  The baseline is
``tests/naive_spectrum.py``: ``scipy.interpolate.PchipInterpolator`` and ``numpy.fft`` one
interface at a time, timed in the same run on a subset.  Prints interfaces per second with one
Numba thread and with all of them, and the speed-up.  Numba compilation (or loading from the
cache) is excluded from the timings and printed separately.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import time
from pathlib import Path

import numba
import numpy as np

from interfacelab.analysis.spectrum import compute_spectrum


def _naive_module():
    path = Path(__file__).resolve().parents[1] / "tests" / "naive_spectrum.py"
    spec = importlib.util.spec_from_file_location("naive_spectrum", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def make_interfaces(n_lines: int, n_raw: int, length: float, periodic: bool, seed: int = 0):
    """Random polylines of ``n_raw`` points each: ``(points, offsets, periods)``."""
    rng = np.random.default_rng(seed)
    gaps = rng.uniform(0.2, 1.8, (n_lines, n_raw))
    y = np.cumsum(gaps, axis=1)
    y *= (length if periodic else length * 1.02) / y[:, -1:]  # last point at L (= 0 mod L)
    if periodic:
        y += rng.uniform(-length, length, (n_lines, 1))  # unwrapped, starting anywhere
    else:
        y += rng.uniform(-0.01, 0.0, (n_lines, 1)) * length - y[:, :1]  # window ~ [0, 1.01 L]
    x = np.cumsum(rng.normal(size=(n_lines, n_raw)), axis=1) * 0.3
    points = np.column_stack([y.ravel(), x.ravel()])
    offsets = np.arange(n_lines + 1, dtype=np.int64) * n_raw
    periods = np.full(n_lines, length if periodic else np.nan)
    return points, offsets, periods


def best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("-m", "--n-interfaces", type=int, default=100_000)
    ap.add_argument("--n-naive", type=int, default=2_000, help="interfaces for the scipy loop")
    ap.add_argument("--raw-points", type=int, default=100)
    ap.add_argument("--length", type=float, default=100.0, help="L; n = round(L) samples")
    ap.add_argument("-r", "--repeats", type=int, default=3)
    ap.add_argument("--open", action="store_true", help="open interfaces instead of periodic")
    args = ap.parse_args(argv)

    periodic = not args.open
    pts, offs, per = make_interfaces(args.n_interfaces, args.raw_points, args.length, periodic)
    n_naive = min(args.n_naive, args.n_interfaces)
    sub_pts = pts[: offs[n_naive]]
    sub_offs = offs[: n_naive + 1]
    sub_per = per[:n_naive]
    naive = _naive_module()
    n = int(np.floor(args.length + 0.5))

    max_threads = numba.config.NUMBA_NUM_THREADS
    print(
        f"interfacelab spectrum benchmark: {'periodic' if periodic else 'open'} interfaces, "
        f"{args.raw_points} raw points -> n = {n} samples, "
        f"{args.n_interfaces} interfaces (scipy loop: {n_naive})"
    )
    print(
        f"python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"{os.cpu_count()} CPUs, numba threads available {max_threads}"
    )

    t0 = time.perf_counter()
    compute_spectrum(sub_pts[: offs[2]], sub_offs[:3], sub_per[:2], n_points=n)  # serial
    compute_spectrum(pts, offs, per, n_points=n)  # parallel kernels
    print(
        f"first calls (compile or load from cache, plus one full run): "
        f"{time.perf_counter() - t0:.2f} s; threading layer {numba.threading_layer()}"
    )

    # agreement on the subset
    sp = compute_spectrum(sub_pts, sub_offs, sub_per, n_points=n)
    _, hk2_ref, w2_ref, *_ = naive.naive_spectrum(sub_pts, sub_offs, sub_per, n_points=n)
    print(
        f"max |hk2 - scipy loop| = {np.max(np.abs(sp.hk2 - hk2_ref)):.2e}, "
        f"max |w2 - scipy loop| = {np.max(np.abs(sp.w2 - w2_ref)):.2e}"
    )

    t_naive = best_time(
        lambda: naive.naive_spectrum(sub_pts, sub_offs, sub_per, n_points=n),
        max(1, args.repeats // 2),
    )
    rate_naive = n_naive / t_naive
    print(f"scipy PchipInterpolator + numpy.fft loop: {rate_naive:12,.0f} interfaces/s")

    for threads in sorted({1, max_threads}):
        numba.set_num_threads(threads)
        t = best_time(lambda: compute_spectrum(pts, offs, per, n_points=n), args.repeats)
        rate = args.n_interfaces / t
        print(
            f"compute_spectrum, {threads} thread{'s' if threads > 1 else ' '}:        "
            f"{rate:12,.0f} interfaces/s   ({rate / rate_naive:5.1f}x the scipy loop, "
            f"{t * 1e3:.0f} ms per call)"
        )
    numba.set_num_threads(max_threads)


if __name__ == "__main__":
    main()
